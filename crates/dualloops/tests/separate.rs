//! Singularity separation: known answers on the rounded cube and the torus, the greedy's
//! max-first order, and the region checks on the shared meshes.

mod common;

use dualloops::DVec3;
use dualloops::covering::Covering;
use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::{TriMesh, shapes};
use dualloops::propagate::{PropagationGraph, PropagationOptions};
use dualloops::separate::{Separation, SeparationOptions, separate};

fn run(mesh: &TriMesh) -> (CrossField, Separation) {
    let field = cross_field(mesh, &FieldOptions::default()).unwrap();
    let covering = Covering::new(&field);
    let graph = PropagationGraph::new(&field, &covering, &PropagationOptions::default());
    let sep = separate(&field, &covering, &graph, &SeparationOptions::default()).unwrap();
    (field, sep)
}

/// The checks every separation must pass: M2-simple (independent checker), every region
/// a disc with at most one singularity, Theorem 4.1 on every region.
fn check(name: &str, field: &CrossField, sep: &Separation) {
    let mesh = field.mesh();
    let path = |i: usize| {
        let l = &sep.loops[i];
        PathRef::closed(&l.vertices).with_sheets(&l.sheets)
    };
    for i in 0..sep.loops.len() {
        assert_eq!(
            count_self_crossings(mesh, path(i)).unwrap().on_m2,
            0,
            "{name}: loop {i}"
        );
        for j in 0..i {
            let c = count_crossings(mesh, path(i), path(j)).unwrap();
            assert_eq!(c.on_m2, 0, "{name}: loops {i} and {j} cross on M2");
        }
    }
    let arr = &sep.arrangement;
    for (r, region) in arr.regions().iter().enumerate() {
        assert!(
            region.is_disc(),
            "{name}: region {r} has χ = {}",
            region.euler
        );
        assert!(
            region.singularities.len() <= 1,
            "{name}: region {r}: {:?}",
            region.singularities
        );
        assert!(
            region.valence_matches_index(),
            "{name}: region {r}: {region:?}"
        );
    }
}

#[test]
fn rounded_cube_three_loops_eight_triangular_regions() {
    let (field, sep) = run(&shapes::rounded_box(DVec3::ONE, 0.25, 8));
    assert_eq!(field.singularities().len(), 8);
    eprintln!("{:?}", sep.stats);
    check("rounded cube", &field, &sep);
    assert_eq!(sep.loops.len(), 3);
    let regions = sep.arrangement.regions();
    assert_eq!(regions.len(), 8);
    for r in regions {
        assert_eq!(r.singularities.len(), 1);
        assert_eq!(r.corners, 3, "each bounded by 3 loop segments");
    }
}

#[test]
fn singularity_free_torus_two_loops_one_disc() {
    let (field, sep) = run(&shapes::torus(1.0, 0.4, 48, 20));
    assert!(field.singularities().is_empty());
    eprintln!("{:?}", sep.stats);
    check("torus", &field, &sep);
    assert_eq!(sep.loops.len(), 2);
    assert_eq!(sep.arrangement.regions().len(), 1);
    assert_eq!(sep.arrangement.regions()[0].corners, 4);
}

#[test]
fn the_greedy_adds_the_largest_candidate_first() {
    let (field, sep) = run(&shapes::rounded_box(DVec3::new(1.4, 1.0, 0.7), 0.2, 8));
    check("box", &field, &sep);
    assert!(!sep.stats.picks.is_empty());
    for (k, &(cost, runner_up)) in sep.stats.picks.iter().enumerate() {
        assert!(
            cost >= runner_up,
            "pick {k}: {cost} < another candidate's {runner_up}"
        );
        assert_eq!(cost, sep.loops[k].cost);
    }
}
