//! The loop arrangement: known region structures, and invariants checked against the
//! independent crossing checker on greedy loop sets.

use crate::common::{Setup, random_loops, setup};

use dualloops::DVec3;
use dualloops::arrange::{ArrangeError, Arrangement};
use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::mesh::{TriMesh, shapes};
use dualloops::propagate::Loop;

fn path(lp: &Loop) -> PathRef<'_> {
    PathRef::closed(&lp.vertices).with_sheets(&lp.sheets)
}

/// The invariants every arrangement satisfies, whatever its loops.
fn check_invariants(name: &str, setup: &Setup, loops: &[Loop]) -> Arrangement {
    let mesh = setup.field.mesh();
    let arr = Arrangement::new(mesh, setup.field.singularities(), loops).unwrap();
    // Intersections agree with the independent checker, pair by pair and self.
    let mut expected = 0;
    for (i, a) in loops.iter().enumerate() {
        expected += count_self_crossings(mesh, path(a)).unwrap().on_m;
        for b in &loops[i + 1..] {
            let c = count_crossings(mesh, path(a), path(b)).unwrap();
            assert_eq!(c.on_m2, 0, "{name}: greedy loops cross on M2");
            expected += c.on_m;
        }
    }
    assert_eq!(arr.intersections(), expected, "{name}: intersections");
    // Every crossing adds one to the total Euler characteristic and four corners.
    let chi: i64 = arr.regions().iter().map(|r| r.euler).sum();
    assert_eq!(
        chi,
        mesh.euler_characteristic() + expected as i64,
        "{name}: Σχ(R) = χ(M) + #intersections"
    );
    let corners: u32 = arr.regions().iter().map(|r| r.corners).sum();
    assert_eq!(corners as usize, 4 * expected, "{name}: corners");
    let faces: u32 = arr.regions().iter().map(|r| r.faces).sum();
    assert_eq!(faces as usize, mesh.n_faces(), "{name}: faces");
    // Faces across an edge without strands share a region.
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        if let Some(t) = mesh.twin(h).filter(|_| arr.strands_on_edge(e) == 0) {
            assert_eq!(arr.face_region(mesh.face(h)), arr.face_region(mesh.face(t)));
        }
    }
    // Singularities are where the field says, and the index sums add up.
    let index: i32 = arr.regions().iter().map(|r| r.index_quarters).sum();
    let field_index: i32 = setup
        .field
        .singularities()
        .iter()
        .map(|s| s.index_quarters)
        .sum();
    assert_eq!(index, field_index);
    // Segments: one per intersection end, each seeing the same two regions at both its
    // ends and along its edges; every region's corners are the segment sides it has.
    assert_eq!(arr.segment_list().len(), arr.segments(), "{name}: segments");
    assert_eq!(arr.inconsistent_segments(), 0, "{name}: segment sides");
    let mut sides = vec![0u32; arr.regions().len()];
    for s in arr.segment_list().iter().filter(|s| s.ends.is_some()) {
        sides[s.left as usize] += 1;
        sides[s.right as usize] += 1;
    }
    for (r, region) in arr.regions().iter().enumerate() {
        assert_eq!(
            sides[r], region.corners,
            "{name}: region {r} sides = corners"
        );
    }
    for x in arr.intersection_list() {
        // Four distinct corner cells, each in its corner region.
        let mut cells = x.corner_cells.to_vec();
        cells.sort_unstable();
        cells.dedup();
        assert_eq!(cells.len(), 4, "{name}: corner cells");
        for (c, r) in x.corner_cells.iter().zip(x.corner_regions) {
            assert_eq!(arr.piece_region(*c), r);
        }
        // Crossing is antisymmetric: if a goes to b's right, b goes to a's left.
        assert_ne!(x.to_right[0], x.to_right[1], "{name}: crossing orientation");
    }
    arr
}

#[test]
fn no_loops_one_region_the_whole_surface() {
    let setup = setup(&shapes::rounded_box(DVec3::ONE, 0.2, 6));
    let arr = check_invariants("box", &setup, &[]);
    assert_eq!(arr.regions().len(), 1);
    assert_eq!(arr.regions()[0].euler, 2);
    assert_eq!(arr.regions()[0].singularities.len(), 8);
    assert!(!arr.all_regions_discs());
    assert_eq!(arr.unseparated_singularity_pairs(), 28);
    assert_eq!(arr.segments(), 0);
}

#[test]
fn one_circle_on_a_sphere_makes_two_discs() {
    let mesh = shapes::icosphere(1.0, 3);
    // The faces with centroid above z = 0.1: their boundary is a simple closed curve.
    let above: Vec<bool> = (0..mesh.n_faces() as u32)
        .map(|f| mesh.face_centroid(f).z > 0.1)
        .collect();
    let mut next = std::collections::HashMap::new();
    for h in 0..mesh.n_halfedges() as u32 {
        let t = mesh.twin(h).unwrap();
        if above[mesh.face(h) as usize] && !above[mesh.face(t) as usize] {
            next.insert(mesh.tail(h), mesh.head(h));
        }
    }
    let start = *next.keys().min().unwrap();
    let mut circle = vec![start];
    while let Some(&v) = next.get(circle.last().unwrap()) {
        if v == start {
            break;
        }
        circle.push(v);
    }
    assert_eq!(circle.len(), next.len(), "one boundary curve");
    let arr = Arrangement::from_paths(&mesh, &[], &[&circle]).unwrap();
    assert_eq!(arr.regions().len(), 2);
    assert!(arr.all_regions_discs());
    assert_eq!(arr.intersections(), 0);
    assert_eq!(arr.segments(), 1);
    let cap = arr.face_region(above.iter().position(|&a| a).unwrap() as u32);
    let up = arr.regions()[cap as usize].faces as usize;
    assert_eq!(up, above.iter().filter(|&&a| a).count());
    // The same circle twice: a thin annulus without triangles between the copies.
    let arr = Arrangement::from_paths(&mesh, &[], &[&circle, &circle]).unwrap();
    assert_eq!(arr.regions().len(), 3);
    let thin: Vec<_> = arr.regions().iter().filter(|r| r.faces == 0).collect();
    assert_eq!(thin.len(), 1);
    assert_eq!(thin[0].euler, 0, "an annulus");
    // Two copies on different M2 sheets would be transversal loops running along each
    // other, which the arrangement refuses rather than resolving wrongly.
    let copy = |sheet: u8| Loop {
        vertices: circle.clone(),
        sheets: vec![sheet; circle.len()],
        graph_edges: Vec::new(),
        corners: Vec::new(),
        start: (circle[0], sheet),
        cost: 0.0,
    };
    let same = Arrangement::new(&mesh, &[], &[copy(0), copy(2)]).unwrap();
    assert_eq!(same.regions().len(), 3);
    let err = Arrangement::new(&mesh, &[], &[copy(0), copy(1)]).unwrap_err();
    assert!(
        matches!(err, ArrangeError::TransversalOverlap { .. }),
        "{err}"
    );
}

#[test]
fn greedy_loop_sets_satisfy_the_invariants() {
    let shapes: Vec<(&str, TriMesh)> = vec![
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8),
        ),
        ("torus", shapes::torus(1.0, 0.4, 48, 20)),
        ("genus 2", shapes::genus2(2)),
        ("demo", shapes::demo()),
    ];
    let (mut shared, mut crossings) = (0, 0);
    for (name, mesh) in &shapes {
        let setup = setup(mesh);
        for seed in 0..4 {
            let loops = random_loops(&setup, 3 + 2 * seed as usize, seed, true);
            let arr = check_invariants(&format!("{name} seed {seed}"), &setup, &loops);
            assert!(arr.regions().len() > usize::from(!loops.is_empty()));
            let m = setup.field.mesh();
            shared += (0..m.n_edges() as u32)
                .filter(|&e| arr.strands_on_edge(e) > 1)
                .count();
            crossings += arr.intersections();
        }
    }
    eprintln!("{shared} edges with parallel strands, {crossings} intersections");
    // The checks above mean something only if both occur.
    assert!(shared > 0 && crossings > 0);
}
