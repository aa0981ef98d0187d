//! The whole pipeline on surfaces with boundary (issue 28), through the one-call
//! facade with the quad mesh: valid layouts on generated open shapes, V − E + F = χ,
//! the quad mesh's base complex (counted independently) equal to the layout's patches,
//! every boundary loop kept, and every quad-mesh vertex on the boundary lying on the
//! input's boundary.

use crate::common::quads::{base_complex_patches, quad_boundary_loops};
use crate::common::{circle, l_outline, open_saddle, square};

use dualloops::facade::Options;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::{DVec3, layout};
use glam::DVec2;

/// The distance from `p` to segment `ab`.
fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    p.distance(a + d * t)
}

/// Lays `mesh` out with its quad mesh and checks what every open shape must give;
/// returns the number of patches.
fn check(name: &str, mesh: &TriMesh) -> usize {
    let out = layout(mesh, &Options::default().with_quad_mesh(true)).expect(name);
    let l = out.layout();
    assert!(l.checks.valid, "{name}: {:?}", l.checks.problems);
    let euler = l.nodes.len() as i64 - l.arcs.len() as i64 + l.patches.len() as i64;
    assert_eq!(euler, mesh.euler_characteristic(), "{name}: V − E + F");
    let quads = out.quads().expect("a quad mesh");
    assert_eq!(
        base_complex_patches(quads),
        l.patches.len(),
        "{name}: the quad mesh's base complex"
    );
    let (loops, manifold) = quad_boundary_loops(quads);
    assert_eq!(loops, mesh.boundary_loops().len(), "{name}: boundary loops");
    assert!(
        manifold,
        "{name}: a boundary vertex on more than two boundary edges"
    );
    // The quad mesh's boundary vertices lie on the input's boundary.
    let boundary: Vec<(DVec3, DVec3)> = mesh
        .boundary_loops()
        .iter()
        .flatten()
        .map(|&h| (mesh.position(mesh.tail(h)), mesh.position(mesh.head(h))))
        .collect();
    let scale = mesh.mean_edge_length();
    let mut on_boundary = std::collections::HashMap::new();
    for q in &quads.quads {
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            *on_boundary.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    for (&(a, b), &c) in &on_boundary {
        if c != 1 {
            continue;
        }
        for v in [a, b] {
            let p = quads.positions[v as usize];
            let d = boundary
                .iter()
                .map(|&(x, y)| segment_distance(p, x, y))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-6 * scale, "{name}: boundary vertex {v} is {d} off");
        }
    }
    l.patches.len()
}

/// Known answers: a square plate is one patch, an L plate three, a hemisphere five (a
/// centre patch and one per side); an annulus and an open cylinder a ring (one patch
/// glued to itself across its path's arc).
#[test]
fn open_shapes_have_their_known_layouts_and_quad_meshes() {
    let l = shapes::Profile::new(l_outline(), Vec::new());
    assert_eq!(check("square plate", &shapes::square_plate(1.0, 16)), 1);
    assert_eq!(
        check("L plate", &shapes::plate(&l, 0.08).expect("a plate")),
        3
    );
    assert_eq!(check("hemisphere", &shapes::hemisphere(1.0, 32)), 5);
    assert_eq!(check("annulus", &shapes::annulus(0.5, 1.0, 32)), 1);
    assert_eq!(
        check("open cylinder", &shapes::open_cylinder(1.0, 3.0, 32)),
        1
    );
}

/// Plates with holes, a saddle and a torus with a hole: valid, whatever their patches.
#[test]
fn plates_with_holes_a_saddle_and_a_holed_torus_are_laid_out() {
    let one = shapes::Profile::new(square(1.0), vec![circle(DVec2::ZERO, 0.4, 24)]);
    let two = shapes::Profile::new(
        square(1.0),
        vec![
            circle(DVec2::new(-0.45, 0.0), 0.25, 20),
            circle(DVec2::new(0.45, 0.0), 0.25, 20),
        ],
    );
    let saddle = open_saddle(24);
    check(
        "plate with a hole",
        &shapes::plate(&one, 0.06).expect("a plate"),
    );
    check(
        "plate with two holes",
        &shapes::plate(&two, 0.05).expect("a plate"),
    );
    check("saddle", &saddle);
    check("holed torus", &shapes::holed_torus(1.0, 0.4, 32));
}

/// The same shape at several resolutions gives the same layout.
#[test]
fn a_hemisphere_is_five_patches_at_every_resolution() {
    for n in [24, 48, 96] {
        assert_eq!(
            check(&format!("hemisphere {n}"), &shapes::hemisphere(1.0, n)),
            5
        );
    }
}
