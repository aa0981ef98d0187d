//! The greedy on surfaces with boundary (issue 28): loops kept inside and dual paths
//! from boundary to boundary, chosen together. Known answers on generated open shapes
//! (a plate, an annulus, an open cylinder, a hemisphere, a torus with a hole) and the
//! invariants every separation with paths satisfies, checked independently.

use crate::common::{circle, l_outline, open_saddle, setup, square};

use dualloops::DVec3;
use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::field::CrossField;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::separate::{Separation, SeparationOptions, separate};

/// The field of `mesh` and its separation with `options`.
fn separated_with(mesh: &TriMesh, options: &SeparationOptions) -> (CrossField, Separation) {
    let s = setup(mesh);
    let sep = separate(&s.field, &s.covering, &s.graph, options).expect("a separation");
    (s.field, sep)
}

fn separated(mesh: &TriMesh) -> (CrossField, Separation) {
    separated_with(mesh, &SeparationOptions::default())
}

/// The loops and paths of `sep` as crossing-checker curves (paths after the loops).
fn curves(sep: &Separation) -> Vec<PathRef<'_>> {
    let loops = sep
        .loops
        .iter()
        .map(|l| PathRef::closed(&l.vertices).with_sheets(&l.sheets));
    let paths = sep
        .paths
        .iter()
        .map(|p| PathRef::open(&p.vertices).with_sheets(&p.sheets));
    loops.chain(paths).collect()
}

/// What every separation with paths must satisfy, read off independently: no curve
/// crosses itself or another on M2, the arrangement's intersections are the checker's
/// crossings on M, loops touch no boundary vertex, paths touch it at their two ends
/// only, no two path ends share a vertex, and every region is a disc (touching at most
/// one boundary interval) whose valence matches its index, holding at most one
/// singularity, and no interior one where it touches the boundary.
fn check(name: &str, field: &CrossField, sep: &Separation) {
    let mesh = field.mesh();
    let all = curves(sep);
    let mut on_m = 0;
    for i in 0..all.len() {
        let own = count_self_crossings(mesh, all[i]).expect("a curve");
        assert_eq!(own.on_m2, 0, "{name}: curve {i} crosses itself on M2");
        on_m += own.on_m;
        for j in 0..i {
            let c = count_crossings(mesh, all[i], all[j]).expect("two curves");
            assert_eq!(c.on_m2, 0, "{name}: curves {i} and {j} cross on M2");
            on_m += c.on_m;
        }
    }
    let arr = &sep.arrangement;
    assert_eq!(arr.intersections(), on_m, "{name}: intersections");
    for (i, l) in sep.loops.iter().enumerate() {
        assert!(
            l.vertices.iter().all(|&v| !mesh.is_boundary_vertex(v)),
            "{name}: loop {i} touches the boundary"
        );
    }
    let mut ends: Vec<u32> = Vec::new();
    for (i, p) in sep.paths.iter().enumerate() {
        let n = p.vertices.len();
        assert!(n >= 2, "{name}: path {i} is too short");
        for (k, &v) in p.vertices.iter().enumerate() {
            let end = k == 0 || k + 1 == n;
            assert_eq!(
                mesh.is_boundary_vertex(v),
                end,
                "{name}: path {i} vertex {k} (boundary only at the ends)"
            );
        }
        ends.extend(p.ends());
    }
    let count = ends.len();
    ends.sort_unstable();
    ends.dedup();
    assert_eq!(ends.len(), count, "{name}: two path ends at one vertex");
    assert_eq!(arr.free_paths(), 0, "{name}: paths crossing nothing");
    assert_eq!(arr.inconsistent_intervals(), 0, "{name}: intervals");
    for (r, region) in arr.regions().iter().enumerate() {
        assert!(region.is_disc(), "{name}: region {r} {region:?}");
        assert!(
            region.valence_matches_index(),
            "{name}: region {r} {region:?}"
        );
        assert!(
            region.singularities.len() <= 1,
            "{name}: region {r} {region:?}"
        );
        let touches = region.boundary_intervals + region.boundary_circles > 0;
        for &s in &region.singularities {
            let v = field.singularities()[s as usize].vertex;
            assert!(
                !touches || mesh.is_boundary_vertex(v),
                "{name}: region {r} touches the boundary and holds interior singularity {s}"
            );
        }
    }
}

/// A flat square plate: one path per direction, crossing once; four regions, each a
/// half-disc holding one corner (a layout of one patch with a node at every corner).
#[test]
fn a_plate_gets_one_path_per_direction() {
    for (name, mesh) in [
        ("grid plate", shapes::grid_plate(12)),
        ("square plate", shapes::square_plate(1.0, 16)),
    ] {
        let (field, sep) = separated(&mesh);
        check(name, &field, &sep);
        assert_eq!(field.singularities().len(), 4, "{name}: the corners");
        assert_eq!((sep.loops.len(), sep.paths.len()), (0, 2), "{name}");
        assert_eq!(sep.arrangement.intersections(), 1, "{name}");
        let regions = sep.arrangement.regions();
        assert_eq!(regions.len(), 4, "{name}");
        for r in regions {
            assert_eq!(
                (r.singularities.len(), r.boundary_intervals, r.corners),
                (1, 1, 1),
                "{name}: {r:?}"
            );
        }
    }
}

/// A flat annulus and an open cylinder have no singularity; each needs a path across
/// and a loop around: one intersection, two regions, each touching one boundary loop.
#[test]
fn an_annulus_and_an_open_cylinder_get_a_path_across_and_a_loop_around() {
    for (name, mesh) in [
        ("annulus", shapes::annulus(0.5, 1.0, 32)),
        ("open cylinder", shapes::open_cylinder(1.0, 3.0, 32)),
    ] {
        let (field, sep) = separated(&mesh);
        check(name, &field, &sep);
        assert!(field.singularities().is_empty(), "{name}");
        assert_eq!((sep.loops.len(), sep.paths.len()), (1, 1), "{name}");
        assert_eq!(sep.arrangement.intersections(), 1, "{name}");
        assert_eq!(sep.arrangement.regions().len(), 2, "{name}");
        let [a, b] = sep.paths[0].ends().map(|v| field.mesh().position(v));
        let apart = match name {
            "annulus" => (a.truncate().length() - b.truncate().length()).abs(),
            _ => (a.z - b.z).abs(),
        };
        assert!(
            apart > 0.45,
            "{name}: the path runs from one rim to the other"
        );
    }
}

/// A hemisphere's four singularities of index ¼ (the rim has no corner) are kept off
/// the boundary by a loop inside it, crossed by two paths: five patches, the centre
/// one and one per side, as a disc's simplest layout.
#[test]
fn a_hemisphere_gets_a_loop_inside_and_two_paths() {
    let (field, sep) = separated(&shapes::hemisphere(1.0, 32));
    check("hemisphere", &field, &sep);
    let mesh = field.mesh();
    let interior = field
        .singularities()
        .iter()
        .filter(|s| !mesh.is_boundary_vertex(s.vertex))
        .count();
    assert_eq!(
        interior,
        field.singularities().len(),
        "no corner on the rim"
    );
    assert_eq!((sep.loops.len(), sep.paths.len()), (1, 2));
    assert_eq!(sep.arrangement.intersections(), 5);
}

/// A torus with a hole cut out: valid with loops and paths together.
#[test]
fn a_holed_torus_is_separated_by_loops_and_paths() {
    let (field, sep) = separated(&shapes::holed_torus(1.0, 0.4, 32));
    check("holed torus", &field, &sep);
    assert!(!sep.paths.is_empty(), "the hole needs a path");
}

/// Without the search cache, and with one thread, the same curves.
#[test]
fn separation_with_paths_is_deterministic() {
    let mesh = shapes::hemisphere(1.0, 24);
    let (_, a) = separated(&mesh);
    let (_, b) = crate::common::with_threads(1, || {
        separated_with(
            &mesh,
            &SeparationOptions {
                reuse_searches: false,
                ..SeparationOptions::default()
            },
        )
    });
    let key = |s: &Separation| {
        (
            s.loops
                .iter()
                .map(|l| l.vertices.clone())
                .collect::<Vec<_>>(),
            s.paths
                .iter()
                .map(|p| p.vertices.clone())
                .collect::<Vec<_>>(),
        )
    };
    assert_eq!(key(&a), key(&b));
}

/// A closed surface gets no paths.
#[test]
fn a_closed_surface_gets_no_paths() {
    let (field, sep) = separated(&shapes::rounded_box(DVec3::ONE, 0.25, 8));
    assert!(sep.paths.is_empty());
    check("rounded box", &field, &sep);
}

/// An L-shaped plate (five convex corners and a reflex one) is three patches: the
/// paths along the two arms, one of them crossing the other's pair at the bend.
#[test]
fn an_l_plate_is_three_patches_at_every_resolution() {
    let outline: Vec<glam::DVec2> = l_outline();
    let profile = shapes::Profile::new(outline, Vec::new());
    for edge in [0.08, 0.04] {
        let mesh = shapes::plate(&profile, edge).expect("an L plate");
        let name = format!("L plate, edge {edge}");
        let (field, sep) = separated(&mesh);
        check(&name, &field, &sep);
        assert_eq!(field.singularities().len(), 6, "{name}: the corners");
        assert_eq!(sep.arrangement.intersections(), 3, "{name}");
    }
}

/// Plates with one and two holes, and a saddle: valid separations with paths between
/// the holes and the outer boundary.
#[test]
fn plates_with_holes_and_a_saddle_are_separated() {
    let one = shapes::Profile::new(square(1.0), vec![circle(glam::DVec2::ZERO, 0.4, 24)]);
    let two = shapes::Profile::new(
        square(1.0),
        vec![
            circle(glam::DVec2::new(-0.45, 0.0), 0.25, 20),
            circle(glam::DVec2::new(0.45, 0.0), 0.25, 20),
        ],
    );
    let saddle = open_saddle(24);
    for (name, mesh) in [
        (
            "plate with a hole",
            shapes::plate(&one, 0.08).expect("a plate"),
        ),
        // At edge 0.08 some singularities lie a ring from a hole, where no curve passes
        // between: they stay in the boundary's regions (valid, but not separated).
        (
            "plate with two holes",
            shapes::plate(&two, 0.04).expect("a plate"),
        ),
        ("saddle", saddle),
    ] {
        let (field, sep) = separated(&mesh);
        check(name, &field, &sep);
        let holes = mesh.boundary_loops().len() - 1;
        let ends: Vec<u32> = sep.paths.iter().flat_map(|p| p.ends()).collect();
        for lp in mesh.boundary_loops().iter().skip(1) {
            assert!(
                lp.iter().any(|&h| ends.contains(&mesh.tail(h))),
                "{name}: every hole has a path end ({holes} holes)"
            );
        }
    }
}
