//! The branched covering M4: monodromy around singular and regular vertices, and
//! consistency of the sheet transitions.

use crate::common::meshes_dir;

use dualloops::DVec3;
use dualloops::covering::Covering;
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::{io, shapes};

/// Checks monodromy around every interior vertex whose ring avoids branch points, and
/// returns how many singularities of each sign were checked.
fn check_monodromy(name: &str, field: &CrossField) -> (usize, usize) {
    let mesh = field.mesh();
    let cover = Covering::new(field);
    let (mut pos, mut neg) = (0, 0);
    for v in 0..mesh.n_vertices() as u32 {
        if mesh.is_boundary_vertex(v) {
            continue;
        }
        let ring = Covering::ring_around(mesh, v);
        if ring.iter().any(|&h| cover.is_branch_point(mesh.tail(h))) {
            continue;
        }
        let q = field.vertex_index_quarters()[v as usize];
        for s in 0..4u8 {
            let end = cover.follow(&ring, s);
            let want = (i32::from(s) + q).rem_euclid(4) as u8;
            assert_eq!(
                end, want,
                "{name}: around vertex {v} (index {q}/4), sheet {s}"
            );
        }
        match q {
            1 => pos += 1,
            -1 => neg += 1,
            _ => {}
        }
    }
    (pos, neg)
}

fn check_transitions(name: &str, field: &CrossField) {
    let mesh = field.mesh();
    let cover = Covering::new(field);
    for h in 0..mesh.n_halfedges() as u32 {
        let Some(t) = mesh.twin(h) else { continue };
        if cover.is_branch_point(mesh.tail(h)) || cover.is_branch_point(mesh.head(h)) {
            continue;
        }
        // The same edge seen from either face gives inverse transitions.
        assert_eq!(
            (cover.transition(h) + cover.transition(t)) % 4,
            0,
            "{name}: half-edge {h}"
        );
        // Sheet s at the tail is, in both faces of the edge, nearly the same direction
        // (the two faces' cross directions agree up to the fold across the edge).
        for s in 0..4u8 {
            let a = field.direction(h / 3, cover.direction_in_face(h, s));
            let n = mesh.next(t); // outgoing from tail(h) in face(t)
            let b = field.direction(t / 3, cover.direction_in_face(n, s));
            let e = mesh.halfedge_vector(h).normalize();
            // Compare angles to the shared edge, which unfolding preserves.
            let angle = |d: DVec3, f: u32| {
                let nrm = mesh.face_normal(f);
                nrm.cross(e).dot(d).atan2(e.dot(d))
            };
            let diff = (angle(a, h / 3) - angle(b, t / 3)).rem_euclid(std::f64::consts::TAU);
            let diff = diff.min(std::f64::consts::TAU - diff);
            assert!(
                diff < std::f64::consts::FRAC_PI_4 + 1e-9,
                "{name}: sheet {s} jumps by {}° across half-edge {h}",
                diff.to_degrees()
            );
        }
    }
}

#[test]
fn monodromy_on_shapes() {
    let shapes = [
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.25, 16),
        ),
        ("genus 2", shapes::genus2(2)),
        ("demo", shapes::demo()),
        ("icosphere", shapes::icosphere(1.0, 3)),
    ];
    let (mut pos, mut neg) = (0, 0);
    for (name, mesh) in shapes {
        let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
        let (p, n) = check_monodromy(name, &field);
        check_transitions(name, &field);
        pos += p;
        neg += n;
    }
    assert!(
        pos >= 8 && neg >= 1,
        "checked {pos} positive and {neg} negative singularities"
    );
}

#[test]
fn monodromy_on_shared_meshes() {
    let Some(dir) = meshes_dir() else {
        eprintln!("shared meshes not found: skipped");
        return;
    };
    for name in [
        "rockerarm_5k.obj",
        "fertility_9k.obj",
        "block.obj",
        "kitten.obj",
    ] {
        let mesh = io::load(&dir.join(name)).unwrap().mesh;
        let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
        let (p, n) = check_monodromy(name, &field);
        assert!(p + n > 0, "{name}: no singularity checked");
        check_transitions(name, &field);
    }
}
