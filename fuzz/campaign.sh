#!/usr/bin/env bash
# Runs the fuzz campaign: the targets one after the other, one libFuzzer job each.
# Usage: fuzz/campaign.sh [TARGET...]   (default: all six)
# Per target: RUNS_<target>, SECONDS_<target> override the run count and the time cap.
# NO_TRACE_COMPARES=1 builds without libFuzzer's comparison tracing (into
# target/notrace): coarser guidance, but the pipeline targets run faster.
# Grown corpora go to fuzz/corpus_run/<target> (not tracked; the seeds in fuzz/corpus
# are read, never written), logs to fuzz/logs/<target>.log, crashes to fuzz/artifacts.
set -u
cd "$(dirname "$0")"
mkdir -p logs corpus_run
build=(-O)
if [ -n "${NO_TRACE_COMPARES:-}" ]; then
    build+=(--no-trace-compares)
    export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target/notrace}
fi
[ -n "${SKIP_BUILD:-}" ] || cargo +nightly fuzz build "${build[@]}" || exit 1
bin=${CARGO_TARGET_DIR:-target}/x86_64-unknown-linux-gnu/release
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(obj off ply stl layout_tiny pipeline_tiny)
for t in "${targets[@]}"; do
    case $t in
        # 30 s: a tiny layout that takes a few seconds in a release build takes four
        # times that under the instrumentation; a hang still stops the campaign.
        layout_tiny | pipeline_tiny) runs=100000 secs=1200 len=1024 timeout=30 mem=(-rss_limit_mb=2048) ;;
        *) runs=10000000 secs=600 len=2048 timeout=2 mem=(-rss_limit_mb=1024 -malloc_limit_mb=256) ;;
    esac
    r=RUNS_$t; s=SECONDS_$t
    runs=${!r:-$runs}; secs=${!s:-$secs}
    # layout_tiny reads pipeline_tiny's seeds: the same bytes make the same meshes.
    seeds=corpus/$t
    [ "$t" = layout_tiny ] && seeds=corpus/pipeline_tiny
    mkdir -p "corpus_run/$t" "artifacts/$t"
    echo "$(date -u +%FT%TZ) $t: runs=$runs max_total_time=$secs max_len=$len timeout=$timeout"
    start=$(date +%s)
    # The binary of `cargo +nightly fuzz build -O`, run directly: `cargo fuzz run` would
    # first wait for the target folder's lock while another cargo command holds it.
    # One process, no -jobs (which would write fuzz-0.log in the working folder, so two
    # campaigns could not run side by side).
    RAYON_NUM_THREADS=1 "$bin/$t" -artifact_prefix="$PWD/artifacts/$t/" "corpus_run/$t" "$seeds" \
        -runs="$runs" -max_total_time="$secs" -max_len="$len" \
        -timeout="$timeout" "${mem[@]}" -print_final_stats=1 > "logs/$t.log" 2>&1
    rc=$?
    echo "$(date -u +%FT%TZ) $t: exit $rc after $(( $(date +%s) - start )) s;" \
        "$(grep -E '^(Done|stat::number_of_executed_units)' "logs/$t.log" 2>/dev/null | tr '\n' ' ')"
done
