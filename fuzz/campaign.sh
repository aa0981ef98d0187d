#!/usr/bin/env bash
# Runs the fuzz campaign: the targets one after the other, one libFuzzer job each.
# Usage: fuzz/campaign.sh [TARGET...]   (default: all five)
# Per target: RUNS_<target>, SECONDS_<target> override the run count and the time cap.
# Grown corpora go to fuzz/corpus_run/<target> (not tracked; the seeds in fuzz/corpus
# are read, never written), logs to fuzz/logs/<target>.log, crashes to fuzz/artifacts.
set -u
cd "$(dirname "$0")"
mkdir -p logs corpus_run
[ -n "${SKIP_BUILD:-}" ] || cargo +nightly fuzz build -O || exit 1
bin=${CARGO_TARGET_DIR:-target}/x86_64-unknown-linux-gnu/release
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(obj off ply stl pipeline_tiny)
for t in "${targets[@]}"; do
    case $t in
        pipeline_tiny) runs=100000 secs=1200 len=1024 timeout=10 mem=(-rss_limit_mb=2048) ;;
        *) runs=10000000 secs=600 len=2048 timeout=2 mem=(-rss_limit_mb=1024 -malloc_limit_mb=256) ;;
    esac
    r=RUNS_$t; s=SECONDS_$t
    runs=${!r:-$runs}; secs=${!s:-$secs}
    mkdir -p "corpus_run/$t" "artifacts/$t"
    echo "$(date -u +%FT%TZ) $t: runs=$runs max_total_time=$secs max_len=$len timeout=$timeout"
    start=$(date +%s)
    # The binary of `cargo +nightly fuzz build -O`, run directly: `cargo fuzz run` would
    # first wait for the target folder's lock while another cargo command holds it.
    RAYON_NUM_THREADS=1 "$bin/$t" -artifact_prefix="$PWD/artifacts/$t/" "corpus_run/$t" "corpus/$t" \
        -jobs=1 -workers=1 -runs="$runs" -max_total_time="$secs" -max_len="$len" \
        -timeout="$timeout" "${mem[@]}" -print_final_stats=1 > "logs/$t.out.log" 2>&1
    rc=$?
    # With -jobs, libFuzzer writes the job's output to fuzz-0.log in the working folder.
    [ -f fuzz-0.log ] && mv fuzz-0.log "logs/$t.log"
    echo "$(date -u +%FT%TZ) $t: exit $rc after $(( $(date +%s) - start )) s;" \
        "$(grep -E '^(Done|stat::number_of_executed_units)' "logs/$t.log" 2>/dev/null | tr '\n' ' ')"
done
