//! Additional loops (paper section 6): they never make a layout invalid or follow the
//! field worse, every candidate doubly cuts an SI that was singly cut, and a loop swap
//! improves a shape where the minimal arrangement is not the best aligned.

use dualloops::DVec3;
use dualloops::arrange::Arrangement;
use dualloops::crossing::{PathRef, count_crossings};
use dualloops::extra::{ExtraLoopOptions, ExtraLoops, add_extra_loops};
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::{TriMesh, io, shapes};
use dualloops::pipeline::{LayoutRun, PipelineOptions, loops_and_layout};
use dualloops::propagate::PropagationGraph;
use dualloops::separate::{
    LoopCut, SeparationIndicators, SeparationOptions, extra_candidates, m2_lifts_cut,
};

fn run_of(mesh: &TriMesh) -> LayoutRun {
    let field = cross_field(mesh, &FieldOptions::default()).expect("a field");
    loops_and_layout(field, &PipelineOptions::default(), |_| {}).expect("a layout")
}

/// Adds extra loops to the run of `mesh` and checks what must hold whatever they did.
fn check_extra(
    name: &str,
    mesh: &TriMesh,
    extra: &ExtraLoopOptions,
) -> (LayoutRun, LayoutRun, ExtraLoops) {
    let before = run_of(mesh);
    let mut after = before.clone();
    let outcome =
        add_extra_loops(&mut after, &PipelineOptions::default(), extra).expect("extra loops");
    let (b, a) = (&before.layout, &after.layout);
    assert_eq!(a.checks.valid, b.checks.valid, "{name}: validity changed");
    assert!(
        a.arc_field_deviation_deg_mean <= b.arc_field_deviation_deg_mean,
        "{name}: deviation {} > {}",
        a.arc_field_deviation_deg_mean,
        b.arc_field_deviation_deg_mean
    );
    assert_eq!(
        outcome.deviation_before_deg, b.arc_field_deviation_deg_mean,
        "{name}"
    );
    assert_eq!(
        outcome.deviation_after_deg, a.arc_field_deviation_deg_mean,
        "{name}"
    );
    assert_eq!(
        after.separation.loops.len(),
        before.separation.loops.len() + outcome.added - outcome.removed,
        "{name}: loop count"
    );
    let unseparated = |r: &LayoutRun| r.separation.arrangement.unseparated_singularity_pairs();
    assert!(
        unseparated(&after) <= unseparated(&before),
        "{name}: separates fewer"
    );
    // The stored arrangement is that of the loops, and every region is a disc.
    let field = &after.field;
    let arr =
        Arrangement::new(field.mesh(), field.singularities(), &after.separation.loops).unwrap();
    assert_eq!(
        arr.regions().len(),
        after.separation.arrangement.regions().len(),
        "{name}"
    );
    assert_eq!(
        arr.intersections(),
        after.separation.arrangement.intersections(),
        "{name}"
    );
    assert!(
        arr.all_regions_discs() || !b.checks.valid,
        "{name}: a region is no disc"
    );
    // No two loops cross on M2 (counted independently of the search's obstacles).
    let loops = &after.separation.loops;
    for i in 0..loops.len() {
        for j in 0..i {
            let p = PathRef::closed(&loops[i].vertices).with_sheets(&loops[i].sheets);
            let q = PathRef::closed(&loops[j].vertices).with_sheets(&loops[j].sheets);
            let c = count_crossings(field.mesh(), p, q).expect("counted");
            assert_eq!(c.on_m2, 0, "{name}: loops {i} and {j} cross on M2");
        }
    }
    if outcome.added == 0 && outcome.removed == 0 {
        assert_eq!(after.separation.loops, before.separation.loops, "{name}");
    }
    (before, after, outcome)
}

#[test]
fn m2_lifts_are_the_lines_of_the_cross() {
    // Lifts 0 and 2 lie over M2 lift 0, lifts 1 and 3 over M2 lift 1.
    assert_eq!(m2_lifts_cut([0, 0, 0, 0]), [false, false]);
    assert_eq!(m2_lifts_cut([1, 0, 0, 0]), [true, false]);
    assert_eq!(m2_lifts_cut([0, 0, 1, 0]), [true, false]);
    assert_eq!(m2_lifts_cut([0, 1, 0, 0]), [false, true]);
    assert_eq!(m2_lifts_cut([0, 0, 0, 3]), [false, true]);
    // Twice on one lift goes there and back: not cut; once on each of a line's two
    // lifts is cut.
    assert_eq!(m2_lifts_cut([2, 0, 0, 0]), [false, false]);
    assert_eq!(m2_lifts_cut([1, 0, 1, 0]), [true, false]);
    assert_eq!(m2_lifts_cut([1, 1, 0, 0]), [true, true]);
    assert_eq!(m2_lifts_cut([0, 2, 0, 2]), [false, true]);
}

/// Every candidate cuts, on the missing line, an SI that the loops cut on one line
/// only, so adding it makes that SI doubly cut; and it may join the arrangement.
#[test]
fn candidates_doubly_cut_a_singly_cut_indicator() {
    let mesh = shapes::genus2(3);
    let run = run_of(&mesh);
    let (field, covering) = (&run.field, &run.covering);
    let options = PipelineOptions::default();
    let graph = PropagationGraph::new(field, covering, &options.propagation);
    let separation = SeparationOptions::default();
    let loops = &run.separation.loops;
    let candidates = extra_candidates(field, covering, &graph, loops, &separation, 64);
    assert!(!candidates.is_empty(), "the genus-2 shape has candidates");
    let sis = SeparationIndicators::new(field);
    let counts = |loops: &[dualloops::propagate::Loop], i: usize| {
        let path = sis.path(i);
        let mut total = [0u32; 4];
        for l in loops {
            let c = LoopCut::new(field.mesh(), covering, l).crossings(&path);
            for (t, x) in total.iter_mut().zip(c) {
                *t += x;
            }
        }
        total
    };
    for c in &candidates {
        let cut = m2_lifts_cut(counts(loops, c.indicator));
        assert!(
            cut[0] != cut[1],
            "SI {} was not singly cut: {cut:?}",
            c.indicator
        );
        let mut with = loops.clone();
        with.push(c.lp.clone());
        assert_eq!(m2_lifts_cut(counts(&with, c.indicator)), [true, true]);
        for (j, l) in loops.iter().enumerate() {
            let p = PathRef::closed(&c.lp.vertices).with_sheets(&c.lp.sheets);
            let q = PathRef::closed(&l.vertices).with_sheets(&l.sheets);
            let n = count_crossings(field.mesh(), p, q).expect("counted");
            assert_eq!(n.on_m2, 0, "a candidate crosses loop {j} on M2");
        }
    }
}

#[test]
fn extra_loops_never_make_a_layout_invalid_or_less_aligned() {
    let shapes: Vec<(&str, TriMesh)> = vec![
        ("demo", shapes::demo()),
        ("genus 2", shapes::genus2(3)),
        ("rounded box", shapes::rounded_box(DVec3::ONE, 0.25, 8)),
        ("ellipsoid", shapes::ellipsoid(1.0, 0.7, 0.5, 12)),
    ];
    for (name, mesh) in &shapes {
        let (before, after, outcome) = check_extra(name, mesh, &ExtraLoopOptions::default());
        eprintln!(
            "{name}: {} -> {} loops, {} -> {} patches, deviation {:.2} -> {:.2}",
            before.separation.loops.len(),
            after.separation.loops.len(),
            before.layout.patches.len(),
            after.layout.patches.len(),
            outcome.deviation_before_deg,
            outcome.deviation_after_deg
        );
        // Whatever lowers the deviation may be added when patches cost nothing.
        let greedy = ExtraLoopOptions {
            patch_weight: 0.0,
            ..ExtraLoopOptions::default()
        };
        check_extra(name, mesh, &greedy);
    }
    // The rounded box's 6 patches are not worth giving up for a little alignment.
    let (_, after, _) = check_extra("rounded box", &shapes[2].1, &ExtraLoopOptions::default());
    assert_eq!(after.layout.patches.len(), 6);
}

#[test]
fn extra_loops_do_not_depend_on_threads() {
    let mesh = shapes::genus2(3);
    let run = |threads: usize| {
        crate::common::with_threads(threads, || {
            let mut r = run_of(&mesh);
            // Whatever lowers the deviation, so that the shape gets extra loops.
            let options = ExtraLoopOptions {
                min_gain: 0.0,
                patch_weight: 0.0,
                ..ExtraLoopOptions::default()
            };
            let e = add_extra_loops(&mut r, &PipelineOptions::default(), &options).unwrap();
            (r.separation.loops, e)
        })
    };
    let one = run(1);
    assert!(one.1.added > 0, "the genus-2 shape gets an extra loop");
    assert_eq!(one, run(2));
}

/// On the shared genus3 the greedy's arrangement is not the best aligned: extra loops
/// (with one of the greedy's made redundant and removed: a swap) lower the arc-field
/// deviation by more than their extra patches cost ([`ExtraLoopOptions::patch_weight`]).
/// (3holes, the earlier fixture, now gets the fewest patches its singularities allow
/// from the greedy's pruning, and no extra loop pays for its patches there.)
#[test]
#[ignore = "heavy: extra loops on a shared mesh, a minute; run by .ci/run"]
fn a_loop_swap_aligns_shared_meshes_better() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let path = dir.join("genus3.obj");
    let mesh = io::load(&path).unwrap().mesh;
    let options = ExtraLoopOptions::default();
    let (before, after, outcome) = check_extra("genus3", &mesh, &options);
    let (pb, pa) = (before.layout.patches.len(), after.layout.patches.len());
    eprintln!(
        "genus3: +{} -{} loops, {pb} -> {pa} patches, deviation {:.2} -> {:.2}",
        outcome.added, outcome.removed, outcome.deviation_before_deg, outcome.deviation_after_deg
    );
    assert!(outcome.added >= 1 && outcome.removed >= 1, "{outcome:?}");
    let more_patches = (pa as f64 - pb as f64) / pb as f64;
    let gain = 1.0 - outcome.deviation_after_deg / outcome.deviation_before_deg;
    assert!(
        gain > options.min_gain + options.patch_weight * more_patches.max(0.0),
        "gain {gain} for {more_patches} more patches"
    );
}
