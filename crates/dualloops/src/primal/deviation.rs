//! How well the layout follows the field: the arcs' deviation from its directions, and
//! its corners' from right angles (360°/valence at irregular nodes).

use crate::DVec3;
use crate::field::CrossField;
use crate::mesh::{NONE, TriMesh};
use crate::union_find::UnionFind;

use super::Layout;
use super::combinatorics::Combinatorics;
use super::embed::Embedder;

impl Embedder<'_> {
    /// Mean |corner angle − ideal| over the corners of the nodes in regions with
    /// triangles: a corner's angle is the sum of its sector's triangle angles at the node.
    pub(super) fn corner_deviation(
        &self,
        comb: &Combinatorics,
        node_vertex: &[u32],
        face_patch: &[u32],
        dsu: &mut UnionFind,
    ) -> f64 {
        let mesh = self.mesh;
        let mut total = 0.0;
        let mut count = 0usize;
        for (r, node) in comb.nodes.iter().enumerate() {
            let v = node_vertex[r];
            if node.thin || v == NONE || node.valence == 0 {
                continue;
            }
            let ideal = if node.valence == 4 {
                90.0
            } else {
                360.0 / f64::from(node.valence)
            };
            let mut sectors: Vec<(u32, f64)> = Vec::new();
            for h in mesh.outgoing(v) {
                let f = mesh.face(h);
                if face_patch[f as usize] == NONE {
                    continue;
                }
                let a = mesh.halfedge_vector(h);
                let b = -mesh.halfedge_vector(mesh.prev(h));
                let angle = a.angle_between(b).to_degrees();
                let root = dsu.find(f);
                match sectors.iter_mut().find(|s| s.0 == root) {
                    Some(s) => s.1 += angle,
                    None => sectors.push((root, angle)),
                }
            }
            // Corners whose sector does not reach the node have angle 0. On the
            // boundary the node's corners share the angle inside the surface.
            let k = node.valence as usize;
            let ideal = if mesh.is_boundary_vertex(v) {
                sectors.iter().map(|s| s.1).sum::<f64>() / k as f64
            } else {
                ideal
            };
            for i in 0..k {
                let angle = sectors.get(i).map_or(0.0, |s| s.1);
                total += (angle - ideal).abs();
                count += 1;
            }
        }
        if count == 0 {
            0.0
        } else {
            total / count as f64
        }
    }
}

/// The mean deviation (radians) of direction `d` along refined half-edge `h` from the
/// field of the input faces on its two sides.
pub(super) fn edge_deviation(
    mesh: &TriMesh,
    field: &CrossField,
    face_parent: &[u32],
    h: u32,
    d: DVec3,
) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for g in std::iter::once(h).chain(mesh.twin(h)) {
        let f = face_parent[mesh.face(g) as usize];
        let normal = field.mesh().face_normal(f);
        let t = d - normal * normal.dot(d);
        if t.length_squared() > 0.0 {
            sum += field.deviation(f, t);
            n += 1.0;
        }
    }
    if n > 0.0 { sum / n } else { 0.0 }
}

/// Length-weighted mean deviation of the arcs from the field, degrees.
pub(super) fn arc_field_deviation(layout: &Layout, field: &CrossField) -> f64 {
    let mesh = &layout.mesh;
    let (mut sum, mut length) = (0.0, 0.0);
    for arc in &layout.arcs {
        for w in arc.path.windows(2) {
            let Some(h) = super::step_halfedge(mesh, w[0], w[1]) else {
                continue;
            };
            let d = mesh.halfedge_vector(h);
            let l = d.length();
            sum += l * edge_deviation(mesh, field, &layout.face_parent, h, d);
            length += l;
        }
    }
    if length > 0.0 {
        (sum / length).to_degrees()
    } else {
        0.0
    }
}
