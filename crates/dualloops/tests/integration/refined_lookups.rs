//! Issue 31: no missing index ([`NONE`]) may reach a lookup on a refined surface. The
//! panic (`TriMesh::position(NONE)` on the layout's surface) came from a node whose
//! region had no vertex for it, drawn while writing an invalid layout's files; and a
//! duplicated vertex position broke the feature curves' transfer to refined surfaces.

use std::collections::HashMap;

use dualloops::facade::{Delivered, arc_vertices};
use dualloops::features::{FeatureOptions, Features};
use dualloops::field::{FieldOptions, cross_field, cross_field_of_shape};
use dualloops::mesh::{NONE, TriMesh, shapes};
use dualloops::primal::{LayoutOptions, LayoutProblem, build_layout};
use dualloops::{DVec3, Options, layout};

use crate::common::bare_loop;

/// The boundary of a union of unit cubes (`voxels`, face-connected, no two meeting
/// only at an edge or a corner), each square face a grid of `n` × `n` cells split
/// into two triangles along alternating diagonals: every edge of the cubes a sharp
/// 90° crease, convex or concave.
fn voxel_surface(voxels: &[[i32; 3]], n: i32) -> TriMesh {
    let mut sorted = voxels.to_vec();
    sorted.sort_unstable();
    let filled = |p: [i32; 3]| sorted.binary_search(&p).is_ok();
    let mut index: HashMap<[i32; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut vertex = |p: [i32; 3]| {
        *index.entry(p).or_insert_with(|| {
            positions.push(DVec3::new(p[0].into(), p[1].into(), p[2].into()) / f64::from(n));
            positions.len() as u32 - 1
        })
    };
    for &cube in &sorted {
        for (k, d) in [(0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)] {
            let mut beside = cube;
            beside[k] += d;
            if filled(beside) {
                continue;
            }
            // The face's two other axes, in order; (x, z) is the one left-handed pair.
            let (u, v) = [(1, 2), (0, 2), (0, 1)][k];
            let outward = d * if k == 1 { -1 } else { 1 };
            let mut base = cube.map(|c| c * n);
            if d > 0 {
                base[k] += n;
            }
            for i in 0..n {
                for j in 0..n {
                    let mut at = |a: i32, b: i32| {
                        let mut p = base;
                        p[u] += a;
                        p[v] += b;
                        vertex(p)
                    };
                    let mut q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                    if outward < 0 {
                        q.reverse();
                    }
                    if (i + j) % 2 == 1 {
                        triangles.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
                    } else {
                        triangles.extend([[q[1], q[2], q[3]], [q[1], q[3], q[0]]]);
                    }
                }
            }
        }
    }
    TriMesh::new(positions, triangles).expect("a closed voxel surface")
}

/// A stepped pyramid of three layers (5 × 5, 3 × 3 and 1 × 1 cubes): genus 0, with
/// creases all over.
fn ziggurat(n: i32) -> TriMesh {
    let mut voxels = Vec::new();
    for (z, (lo, hi)) in [(0, 5), (1, 4), (2, 3)].into_iter().enumerate() {
        for x in lo..hi {
            for y in lo..hi {
                voxels.push([x, y, z as i32]);
            }
        }
    }
    voxel_surface(&voxels, n)
}

/// A plus-shaped prism: a cross of 9 cubes, two layers high.
fn plus_prism(n: i32) -> TriMesh {
    let mut voxels = Vec::new();
    for x in 0..5 {
        for y in 0..5 {
            if x == 2 || y == 2 {
                voxels.extend([[x, y, 0], [x, y, 1]]);
            }
        }
    }
    voxel_surface(&voxels, n)
}

/// `mesh` with vertex `moved` put at the exact position of vertex `onto`; `None` if
/// that makes a face without area (the builder refuses it).
fn with_duplicate(mesh: &TriMesh, moved: u32, onto: u32) -> Option<TriMesh> {
    let mut positions = mesh.positions().to_vec();
    positions[moved as usize] = positions[onto as usize];
    TriMesh::new(positions, mesh.triangles().to_vec()).ok()
}

/// A loop round one triangle leaves that triangle's region without an interior vertex
/// even on the refined surface (its vertices and edge midpoints all lie on the loop):
/// the layout is invalid and says why, and every node still sits on a vertex, so that
/// the files of an invalid layout can be drawn.
#[test]
fn a_region_without_an_interior_vertex_still_has_a_node_vertex() {
    let mesh = shapes::icosphere(1.0, 2);
    let field = cross_field(&mesh, &FieldOptions::default()).expect("a field");
    let singular: Vec<u32> = field.singularities().iter().map(|s| s.vertex).collect();
    let f = (0..mesh.n_faces() as u32)
        .find(|&f| mesh.triangle(f).iter().all(|v| !singular.contains(v)))
        .expect("a face without singular corners");
    let lp = bare_loop(mesh.triangle(f).to_vec());
    let layout = build_layout(&field, &[lp], &[], &LayoutOptions::default()).expect("a layout");
    assert!(!layout.checks.valid);
    assert!(
        layout
            .checks
            .problems
            .iter()
            .any(|p| matches!(p, LayoutProblem::NoNodeVertex { .. })),
        "{:?}",
        layout.checks.problems
    );
    let nv = layout.mesh.n_vertices() as u32;
    for n in &layout.nodes {
        assert!(n.vertex != NONE && n.vertex < nv, "{n:?}");
    }
    let delivered = Delivered {
        layout: &layout,
        optimized: None,
    };
    assert_eq!(delivered.node_positions().len(), layout.nodes.len());
    assert_eq!(delivered.arc_polylines().len(), layout.arcs.len());
    for a in 0..layout.arcs.len() {
        assert!(arc_vertices(&layout, a).iter().all(|&v| v < nv));
    }
}

/// The pairs (p, q) of vertices on sharp edges of `mesh` two edges apart and not
/// joined by one, in vertex order.
fn crease_pairs(mesh: &TriMesh) -> Vec<(u32, u32)> {
    let mut on_crease = vec![false; mesh.n_vertices()];
    for e in mesh.sharp_edges(60.0) {
        for v in mesh.edge_vertices(e) {
            on_crease[v as usize] = true;
        }
    }
    let mut pairs = Vec::new();
    for p in (0..mesh.n_vertices() as u32).filter(|&p| on_crease[p as usize]) {
        let ring: Vec<u32> = mesh.one_ring(p).collect();
        let mut second: Vec<u32> = ring
            .iter()
            .flat_map(|&w| mesh.one_ring(w))
            .filter(|&q| q != p && on_crease[q as usize] && !ring.contains(&q))
            .collect();
        second.sort_unstable();
        second.dedup();
        pairs.extend(second.into_iter().map(|q| (p, q)));
    }
    pairs
}

/// Issue 31: with a vertex moved onto another's exact position, the split vertices of
/// two edges at a shared neighbour coincide too (or another lies on the segment
/// before the right one): the feature curves' transfer to the refined surface took the
/// nearest one and found no way on ("not joined on the refined surface").
#[test]
fn a_duplicated_position_keeps_the_feature_curves_on_the_refined_surface() {
    let base = ziggurat(3);
    let mut cases = 0;
    for (p, q) in crease_pairs(&base) {
        let Some(mesh) = with_duplicate(&base, p, q) else {
            continue;
        };
        let features = Features::detect(&mesh, &FeatureOptions::default());
        let fine = mesh.split_in_four().expect("a split");
        let carried = features
            .on_refined(&fine)
            .unwrap_or_else(|e| panic!("vertex {p} onto {q}: {e}"));
        assert_eq!(
            carried.edges().count(),
            2 * features.edges().count(),
            "vertex {p} onto {q}"
        );
        cases += 1;
    }
    assert!(cases > 500, "{cases} meshes");
}

/// Issue 31, end to end: the whole pipeline on the stepped pyramid with a vertex of a
/// crease (at (1, 3, 1)) moved onto its second neighbour along it, (1, 7/3, 1). The
/// layout stage failed on it ("feature curve 13: vertices 96 and 124 are not joined on
/// the refined surface"); every node and arc of the result must be drawable.
#[test]
fn the_pipeline_lays_out_a_creased_surface_with_a_duplicated_position() {
    let base = ziggurat(3);
    let (moved, onto) = (96, 94);
    assert_eq!(base.position(moved), DVec3::new(1.0, 3.0, 1.0));
    assert_eq!(base.position(onto), DVec3::new(1.0, 7.0 / 3.0, 1.0));
    assert!(base.halfedge_between(moved, onto).is_none());
    let mesh = with_duplicate(&base, moved, onto).expect("a valid mesh");
    let output =
        layout(&mesh, &Options::default().with_optimize(false)).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !output.field().features().is_empty(),
        "the creases are features"
    );
    let delivered = output.delivered();
    assert_eq!(
        delivered.node_positions().len(),
        output.layout().nodes.len()
    );
    assert_eq!(delivered.arc_polylines().len(), output.layout().arcs.len());
    output.check().unwrap_or_else(|e| panic!("{e}"));
}

/// Issue 31: on the plus-shaped prism with a crease vertex (at (3, 5, 2)) moved onto a
/// vertex diagonally two cells off, (3, 13/3, 5/3), the folded faces make the field
/// split the edges between singular vertices dozens of times, down to edges 10⁻⁷
/// long. The split vertices' rounding (relative to their coordinates) then exceeded the
/// feature transfer's tolerance (relative to the segment's length): the field stage
/// failed with "feature curve 31: vertices 383 and 572 are not joined on the refined
/// surface". Those splits came from the halves of split edges rounding the field's
/// 45° turns afresh, each round adding singularities; since the halves keep their
/// edge's matching, a few splits separate the singularities and make none, and the
/// edges stay long.
#[test]
fn feature_curves_follow_edges_split_to_tiny_lengths() {
    let base = plus_prism(3);
    let (moved, onto) = (386, 379);
    assert_eq!(base.position(moved), DVec3::new(3.0, 5.0, 2.0));
    assert_eq!(base.position(onto), DVec3::new(3.0, 13.0 / 3.0, 5.0 / 3.0));
    let mesh = with_duplicate(&base, moved, onto).expect("a valid mesh");
    let field = cross_field_of_shape(&mesh, Features::auto(&mesh), &FieldOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!field.features().is_empty(), "the creases are features");
    let (split, singular) = (field.edges_split(), field.singularities().len());
    eprintln!("{split} edges split, {singular} singularities");
    assert!(
        split <= singular,
        "{split} edges split for {singular} singularities"
    );
    field.subdivided().unwrap_or_else(|e| panic!("{e}"));
}
