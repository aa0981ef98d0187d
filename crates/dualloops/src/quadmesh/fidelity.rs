//! How faithful the quad mesh is to the layout and its cross field: the quad edges along
//! the layout's arcs against the field's directions, and the patch corners at the nodes
//! against their ideal angles.

use glam::DVec3;

use super::types::QuadMesh;
use crate::field::CrossField;
use crate::primal::Layout;

impl QuadMesh {
    /// The layout's two fidelity measures on the quad mesh: the length-weighted mean
    /// angle between the quad edges along layout arcs and the nearest field direction,
    /// and the mean |corner angle − ideal| of the patch corners at the nodes (90°, or
    /// 360°/valence at irregular ones), both in degrees.
    ///
    /// `field` is the field on the surface the layout was refined from
    /// ([`Layout::face_parent`] maps into its faces).
    pub fn layout_fidelity(&self, layout: &Layout, field: &CrossField) -> (f64, f64) {
        let surface = &layout.mesh;
        // Edges along arcs: those between quads of different patches.
        let mut edge_quads: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::new();
        let (mut dev, mut length) = (0.0, 0.0);
        for (k, q) in self.quads.iter().enumerate() {
            for i in 0..4 {
                let (a, b) = (q[i], q[(i + 1) % 4]);
                let key = (a.min(b), a.max(b));
                match edge_quads.remove(&key) {
                    Some(other) if self.quad_patch[other as usize] != self.quad_patch[k] => {
                        let d = self.positions[b as usize] - self.positions[a as usize];
                        let ends = [a, b].map(|v| self.anchors[v as usize]);
                        let (s, n) = segment_deviation(layout, field, d, ends);
                        if n > 0.0 {
                            let l = d.length();
                            dev += l * s / n;
                            length += l;
                        }
                    }
                    Some(_) => {}
                    None => {
                        edge_quads.insert(key, k as u32);
                    }
                }
            }
        }
        let arc_dev = if length > 0.0 {
            (dev / length).to_degrees()
        } else {
            0.0
        };
        let (mut total, mut count) = (0.0, 0usize);
        for (k, q) in self.quads.iter().enumerate() {
            let corners = self.corners(surface, k);
            for i in 0..4 {
                let v = q[i] as usize;
                if v >= self.nodes {
                    continue;
                }
                let valence = layout.nodes[v].valence;
                let ideal = if valence == 4 || valence == 0 {
                    90.0
                } else {
                    360.0 / f64::from(valence)
                };
                let (_, angle) = corners[i];
                total += (angle - ideal).abs();
                count += 1;
            }
        }
        let corner_dev = if count > 0 { total / count as f64 } else { 0.0 };
        (arc_dev, corner_dev)
    }
}

/// The angle (radians) between segment `d` and the nearest field direction, measured in
/// the tangent planes of its ends' triangles `ends` (on [`Layout::mesh`], whose parents
/// carry `field`): the sum of the measures and their count (0 where `d` is normal to
/// both), for the caller to average.
pub(crate) fn segment_deviation(
    layout: &Layout,
    field: &CrossField,
    d: DVec3,
    ends: [u32; 2],
) -> (f64, f64) {
    let mut s = 0.0;
    let mut n = 0.0;
    for face in ends {
        let f = layout.face_parent[face as usize];
        let normal = field.mesh().face_normal(f);
        let t = d - normal * normal.dot(d);
        if t.length_squared() > 0.0 {
            s += field.deviation(f, t);
            n += 1.0;
        }
    }
    (s, n)
}
