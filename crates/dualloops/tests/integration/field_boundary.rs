//! The cross field on surfaces with boundary (issue 28, item 1): Poincaré–Hopf with
//! boundary exactly (interior indices plus boundary corners sum to χ), corners where the
//! boundary turns by 45° or more with the index of their turning, and the field along
//! the boundary.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::common::{Rng, meshes_dir};
use crate::field::{check_field, field};

use dualloops::DVec3;
use dualloops::features::{BOUNDARY_CORNER_DEG, corner_quarters};
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::shapes::{self, Profile};
use dualloops::mesh::{TriMesh, io};
use glam::DVec2;

/// Poincaré–Hopf with boundary, exactly, on the field's own mesh; no two vertices of
/// non-zero index on one edge; matchings consistent; every boundary vertex's index the
/// one its turning asks for where the field could give it (see `forced_off`).
fn check_boundary_field(name: &str, f: &CrossField) {
    let mesh = f.mesh();
    let chi = mesh.euler_characteristic();
    let quarters: i32 = f.vertex_index_quarters().iter().sum();
    assert_eq!(i64::from(quarters), 4 * chi, "{name}: Σ index quarters");
    assert_eq!(f.index_sum(), chi as f64, "{name}: index sum");
    let listed: i32 = f.singularities().iter().map(|s| s.index_quarters).sum();
    assert_eq!(listed, quarters, "{name}: the singularities are all of it");
    for s in f.singularities() {
        assert_ne!(s.index_quarters, 0, "{name}");
        assert_eq!(
            f.vertex_index_quarters()[s.vertex as usize],
            s.index_quarters
        );
    }
    // The closed surfaces' guarantees: no singular neighbours, consistent matchings.
    check_field(name, f);
    let boundary = f.boundary();
    assert!(
        (boundary.total_turning()
            + (0..mesh.n_vertices() as u32)
                .filter(|&v| !mesh.is_boundary_vertex(v))
                .map(|v| angle_defect(mesh, v))
                .sum::<f64>()
            - TAU * chi as f64)
            .abs()
            < 1e-8,
        "{name}: Gauss–Bonnet"
    );
    for v in 0..mesh.n_vertices() as u32 {
        if mesh.is_boundary_vertex(v) && !forced_off(f, v) {
            assert_eq!(
                f.vertex_index_quarters()[v as usize],
                boundary.corner_quarters(v),
                "{name}: boundary vertex {v} turning {:.2}°",
                boundary.turning(v).to_degrees()
            );
        }
    }
}

/// 2π minus the corner angles at interior vertex `v`.
fn angle_defect(mesh: &TriMesh, v: u32) -> f64 {
    TAU - mesh
        .outgoing(v)
        .map(|h| {
            let a = mesh.halfedge_vector(h);
            let b = -mesh.halfedge_vector(mesh.prev(h));
            a.angle_between(b)
        })
        .sum::<f64>()
}

/// Whether boundary vertex `v`'s index is not the field's to choose: its fan has no
/// face that touches the boundary at `v` alone (every face of it holds a boundary
/// edge, so the crosses are fixed by their edges, not turned for the corner).
fn forced_off(f: &CrossField, v: u32) -> bool {
    let mesh = f.mesh();
    mesh.outgoing(v)
        .all(|h| (0..3).any(|i| mesh.is_boundary_halfedge(3 * (h / 3) + i)))
}

/// The largest angle between the cross and the boundary edge of a face with one
/// boundary edge, in degrees.
fn boundary_deviation_deg(f: &CrossField) -> f64 {
    let mesh = f.mesh();
    let mut worst = 0.0f64;
    for h in 0..mesh.n_halfedges() as u32 {
        let face = h / 3;
        let on_boundary = (0..3)
            .filter(|&i| mesh.is_boundary_halfedge(3 * face + i))
            .count();
        if mesh.is_boundary_halfedge(h) && on_boundary == 1 {
            worst = worst.max(f.deviation(face, mesh.halfedge_vector(h)).to_degrees());
        }
    }
    worst
}

#[test]
fn square_plate_has_four_corners_and_nothing_inside() {
    for resolution in [1, 2, 7, 16] {
        let mesh = shapes::square_plate(2.0, resolution);
        let f = field(&mesh);
        let name = format!("square plate {resolution}");
        check_boundary_field(&name, &f);
        let corners: Vec<_> = f.boundary_corners().collect();
        assert_eq!(corners.len(), 4, "{name}: {corners:?}");
        assert_eq!(f.singularities().len(), 4, "{name}: nothing inside");
        for c in corners {
            assert_eq!(c.index_quarters, 1, "{name}");
            let p = f.mesh().position(c.vertex);
            assert!((p.x.abs() - 1.0).abs() < 1e-12 && (p.y.abs() - 1.0).abs() < 1e-12);
        }
        // Along the boundary everywhere, and inside too (there is nothing to turn it).
        let worst = boundary_deviation_deg(&f);
        assert!(worst < 1e-6, "{name}: {worst}° off the boundary");
        for face in 0..f.mesh().n_faces() as u32 {
            let d = f.deviation(face, DVec3::X).to_degrees();
            assert!(d < 1e-3, "{name}: face {face} {d}° off the axes");
        }
    }
}

#[test]
fn annulus_and_open_cylinder_need_no_singularity() {
    let shapes = [
        ("annulus", shapes::annulus(0.5, 1.0, 48)),
        ("thin annulus", shapes::annulus(0.9, 1.0, 96)),
        ("open cylinder", shapes::open_cylinder(1.0, 2.0, 32)),
        ("short open cylinder", shapes::open_cylinder(1.0, 0.2, 24)),
    ];
    for (name, mesh) in shapes {
        assert_eq!(mesh.euler_characteristic(), 0, "{name}");
        assert_eq!(mesh.boundary_loops().len(), 2, "{name}");
        let f = field(&mesh);
        check_boundary_field(name, &f);
        assert_eq!(f.index_sum(), 0.0, "{name}");
        assert!(
            f.singularities().is_empty(),
            "{name}: {:?}",
            f.singularities()
        );
        let worst = boundary_deviation_deg(&f);
        assert!(worst < 1e-6, "{name}: {worst}° off the boundary");
    }
}

#[test]
fn hemisphere_has_index_one_inside() {
    for resolution in [16, 40] {
        let mesh = shapes::hemisphere(1.0, resolution);
        let name = format!("hemisphere {resolution}");
        assert_eq!(mesh.euler_characteristic(), 1, "{name}");
        let f = field(&mesh);
        check_boundary_field(&name, &f);
        assert_eq!(f.index_sum(), 1.0, "{name}");
        assert_eq!(f.boundary_corners().count(), 0, "{name}: the rim is smooth");
        assert!(
            f.singularities().iter().all(|s| s.index_quarters > 0),
            "{name}: {:?}",
            f.singularities()
        );
        let worst = boundary_deviation_deg(&f);
        assert!(worst < 1e-6, "{name}: {worst}° off the boundary");
    }
}

#[test]
fn torus_with_a_hole_has_four_reflex_corners() {
    for n in [16, 32] {
        let mesh = shapes::holed_torus(1.0, 0.4, n);
        let name = format!("holed torus {n}");
        assert_eq!(mesh.euler_characteristic(), -1, "{name}");
        assert_eq!(mesh.boundary_loops().len(), 1, "{name}");
        let f = field(&mesh);
        check_boundary_field(&name, &f);
        assert_eq!(f.index_sum(), -1.0, "{name}");
        let corners: Vec<i32> = f.boundary_corners().map(|s| s.index_quarters).collect();
        assert_eq!(corners, vec![-1; 4], "{name}");
        // The corners are all of χ, and the field needs nothing inside.
        assert_eq!(
            f.singularities().len(),
            4,
            "{name}: {:?}",
            f.singularities()
        );
    }
}

#[test]
fn bunny_with_holes_follows_poincare_hopf() {
    // Only with the shared meshes asked for: the default folder may be absent.
    if std::env::var_os("DUALLOOPS_MESHES").is_none() {
        eprintln!("DUALLOOPS_MESHES not set: skipped");
        return;
    }
    let Some(dir) = meshes_dir() else { return };
    let mesh = io::load(&dir.join("bunny_boundary.obj")).unwrap().mesh;
    assert!(!mesh.is_closed());
    let chi = mesh.euler_characteristic();
    let f = field(&mesh);
    check_boundary_field("bunny_boundary", &f);
    assert_eq!(f.index_sum(), chi as f64);
    let corners = f.boundary_corners().count();
    eprintln!(
        "bunny_boundary: χ {chi}, {} singularities, {corners} on the boundary",
        f.singularities().len()
    );
}

/// The polygon's turning at every corner (counter-clockwise polygon: left turns are
/// positive), in radians.
fn turnings(points: &[DVec2]) -> Vec<f64> {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i] - points[(i + n - 1) % n];
            let b = points[(i + 1) % n] - points[i];
            a.perp_dot(b).atan2(a.dot(b))
        })
        .collect()
}

/// A random star-shaped polygon around the origin (every other point pulled in, so
/// mostly non-convex) or, with
/// `convex`, a random polygon inscribed in an ellipse; counter-clockwise, with no
/// turning within 6° of an odd multiple of 45° (where the corner or not is a tie) and
/// no interior angle below 25°, or `None`.
fn random_polygon(rng: &mut Rng, convex: bool) -> Option<Vec<DVec2>> {
    let n = 3 + rng.below(8);
    let mut angles: Vec<f64> = (0..n).map(|_| rng.unit() * TAU).collect();
    angles.sort_by(f64::total_cmp);
    let (ax, ay) = (0.6 + rng.unit(), 0.6 + rng.unit());
    let points: Vec<DVec2> = angles
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            // Star-shaped: every other point pulled in, for reflex corners.
            let r = match (convex, i % 2) {
                (true, _) => 1.0,
                (false, 0) => 0.8 + 0.2 * rng.unit(),
                (false, _) => 0.3 + 0.4 * rng.unit(),
            };
            DVec2::new(ax * r * a.cos(), ay * r * a.sin())
        })
        .collect();
    // Sorted angles with gaps below π make a simple counter-clockwise polygon around
    // the origin (a larger gap leaves the origin outside, and edges may cross).
    let gap = (0..n)
        .map(|i| (angles[(i + 1) % n] - angles[i]).rem_euclid(TAU))
        .fold(0.0, f64::max);
    if gap >= 0.8 * PI {
        return None;
    }
    // No two points too close, so that the plate's edge length resolves every side.
    for i in 0..n {
        if points[i].distance(points[(i + 1) % n]) < 0.15 {
            return None;
        }
    }
    for t in turnings(&points) {
        let from_tie = (t.abs() - PI / 4.0).rem_euclid(FRAC_PI_2);
        let from_tie = from_tie.min(FRAC_PI_2 - from_tie);
        if from_tie < 6f64.to_radians() || PI - t < 25f64.to_radians() {
            return None;
        }
    }
    Some(points)
}

/// Brute force over random polygons: a flat plate's index sum is exactly 1, and its
/// boundary corners are the polygon's corners turning by 45° or more, each with the
/// index of its turning; no other boundary vertex has an index.
#[test]
fn random_polygon_plates_have_the_polygons_corners() {
    let mut rng = Rng(2028);
    let (mut tried, mut convex_count, mut corners_seen, mut reflex_seen) = (0, 0, 0, 0);
    while tried < 40 {
        let convex = tried % 2 == 0;
        let Some(points) = random_polygon(&mut rng, convex) else {
            continue;
        };
        tried += 1;
        convex_count += usize::from(convex);
        let edge = 0.06 + 0.06 * rng.unit();
        let mesh = shapes::plate(&Profile::new(points.clone(), vec![]), edge).expect("plate");
        let name = format!("polygon {tried} ({} corners, edge {edge:.3})", points.len());
        assert_eq!(mesh.euler_characteristic(), 1, "{name}");
        let f = field(&mesh);
        check_boundary_field(&name, &f);
        assert_eq!(f.index_sum(), 1.0, "{name}");
        // The expected corners: the polygon's, by position (the plate keeps them exactly).
        let mut expected: Vec<(DVec2, i32)> = points
            .iter()
            .zip(turnings(&points))
            .filter(|&(_, t)| t.abs().to_degrees() >= BOUNDARY_CORNER_DEG)
            .map(|(&p, t)| (p, corner_quarters(t)))
            .collect();
        let mut found: Vec<(DVec2, i32)> = f
            .boundary_corners()
            .map(|s| (f.mesh().position(s.vertex).truncate(), s.index_quarters))
            .collect();
        let key = |x: &(DVec2, i32)| (x.0.x, x.0.y);
        expected.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        found.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        assert_eq!(found, expected, "{name}: {points:?}");
        // The field's corners are the boundary's own.
        let geometric: Vec<u32> = f.boundary().corners().to_vec();
        let field_corners: Vec<u32> = f.boundary_corners().map(|s| s.vertex).collect();
        assert_eq!(geometric, field_corners, "{name}");
        corners_seen += expected.len();
        reflex_seen += expected.iter().filter(|c| c.1 < 0).count();
        let worst = boundary_deviation_deg(&f);
        assert!(worst < 1e-6, "{name}: {worst}° off the boundary");
    }
    eprintln!(
        "{tried} polygons ({convex_count} convex), {corners_seen} corners, {reflex_seen} reflex"
    );
    // The sample has what it is meant to test.
    assert!(convex_count >= 15 && reflex_seen >= 5 && corners_seen >= 60);
}

/// The field split in four keeps the boundary's corners and the interior singularities
/// (same vertices, same indices), and the new boundary vertices are straight.
#[test]
fn subdivided_field_keeps_the_corners() {
    for (name, mesh) in [
        ("square plate", shapes::square_plate(1.0, 5)),
        ("holed torus", shapes::holed_torus(1.0, 0.4, 16)),
        ("hemisphere", shapes::hemisphere(1.0, 12)),
    ] {
        let f = field(&mesh);
        let g = f.subdivided().expect("subdivided");
        check_boundary_field(name, &g);
        assert_eq!(f.singularities(), g.singularities(), "{name}");
        assert_eq!(f.boundary().corners(), g.boundary().corners(), "{name}");
    }
}

/// Features and boundary together: a box without its top (a tray), with the feature
/// constraints on. Its rim does not turn on the surface where two 90° walls meet, so it
/// has no corner; the four bottom corners carry the curvature (index ¼ each), which is
/// χ = 1; and the field follows the rim and the creases.
#[test]
fn open_box_follows_rim_and_creases() {
    let closed = shapes::sharp_box(DVec3::ONE, 6);
    // Drop the faces of the top (z = +½).
    let (positions, triangles) = closed.clone().into_parts();
    let kept: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| t.iter().any(|&v| positions[v as usize].z < 0.5 - 1e-9))
        .collect();
    let mesh = TriMesh::new(positions, kept).expect("open box");
    assert_eq!(mesh.euler_characteristic(), 1);
    let options = FieldOptions {
        feature_angle_deg: Some(60.0),
        ..FieldOptions::default()
    };
    let f = cross_field(&mesh, &options).expect("field");
    check_boundary_field("open box", &f);
    assert_eq!(
        f.boundary_corners().count(),
        0,
        "the rim is straight on the surface"
    );
    let mut inside: Vec<i32> = f.singularities().iter().map(|s| s.index_quarters).collect();
    inside.sort_unstable();
    assert_eq!(inside, vec![1; 4], "the bottom's corners");
    assert!(boundary_deviation_deg(&f) < 1e-6);
    let mesh = f.mesh();
    for e in f.features().edges() {
        let h = mesh.edge_halfedge(e);
        let d = f.deviation(h / 3, mesh.halfedge_vector(h)).to_degrees();
        assert!(d < 1e-6, "crease edge {e}: {d}°");
    }
}
