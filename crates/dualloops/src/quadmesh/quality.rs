//! How good the quad mesh is: the scaled Jacobians and angles of its corners (measured as
//! [`QuadMesh::corners`] says), how many corners are inverted, and which of two such
//! counts is the better.

use glam::DVec3;

use super::types::{QuadMesh, QuadQuality};
use crate::mesh::TriMesh;

impl QuadMesh {
    /// The scaled Jacobians and corner angles of all quads (see [`QuadMesh::corners`]).
    pub fn quality(&self, surface: &TriMesh) -> QuadQuality {
        let mut min = f64::INFINITY;
        let (mut sum, mut angle_sum, mut count) = (0.0, 0.0, 0usize);
        let mut inverted = 0;
        for k in 0..self.quads.len() {
            for (jac, angle) in self.corners(surface, k) {
                min = min.min(jac);
                inverted += usize::from(jac <= 0.0);
                sum += jac;
                angle_sum += (angle - 90.0).abs();
                count += 1;
            }
        }
        if count == 0 {
            return QuadQuality::default();
        }
        QuadQuality {
            scaled_jacobian_min: min,
            scaled_jacobian_mean: sum / count as f64,
            corner_angle_deviation_deg_mean: angle_sum / count as f64,
            inverted_corners: inverted,
        }
    }

    /// The scaled Jacobian and angle (degrees) of each corner of quad `k`: measured in
    /// the plane normal to the cross product of its diagonals, and negative if that
    /// normal points against the surface (`surface`, the layout's mesh, at the quad's
    /// corners' anchor triangles).
    pub fn corners(&self, surface: &TriMesh, k: usize) -> [(f64, f64); 4] {
        let normal = self.anchor_normal_sum(surface, k);
        quad_corners(self.quads[k].map(|v| self.positions[v as usize]), normal)
    }

    /// The scaled Jacobians of quad `k`'s corners, as [`QuadMesh::corners`] has them,
    /// without the angles.
    pub(super) fn jacobians(&self, surface: &TriMesh, k: usize) -> [f64; 4] {
        let normal = self.anchor_normal_sum(surface, k);
        corner_measures(
            self.quads[k].map(|v| self.positions[v as usize]),
            normal,
            false,
        )
        .map(|c| c.0)
    }
}

/// The scaled Jacobians of the four corners of a quad and their angles (degrees), in
/// the plane normal to the quad's diagonals' cross product (the usual normal of a
/// non-planar quad, which for a quad bent over a crease lies between its two halves).
/// The quad counts as inverted, all its Jacobians negated, when that normal points
/// against `surface_normal`, the surface's normal at its corners.
pub(super) fn quad_corners(p: [DVec3; 4], surface_normal: DVec3) -> [(f64, f64); 4] {
    corner_measures(p, surface_normal, true)
}

/// [`quad_corners`], with the angles only if `angles` (else 0): the untangling counts
/// inverted corners often and needs no angle.
fn corner_measures(p: [DVec3; 4], surface_normal: DVec3, angles: bool) -> [(f64, f64); 4] {
    let n = (p[2] - p[0]).cross(p[3] - p[1]);
    let len = n.length();
    if len <= 0.0 || !len.is_finite() {
        return [(-1.0, 0.0); 4];
    }
    let n = n / len;
    let sign = if n.dot(surface_normal) < 0.0 {
        -1.0
    } else {
        1.0
    };
    std::array::from_fn(|i| {
        let (a, b) = (p[(i + 1) % 4] - p[i], p[(i + 3) % 4] - p[i]);
        let (a, b) = (a - n * n.dot(a), b - n * n.dot(b));
        let (la, lb) = (a.length(), b.length());
        if la <= 0.0 || lb <= 0.0 {
            return (-1.0, 0.0);
        }
        let jac = a.cross(b).dot(n) / (la * lb);
        if !angles {
            return (sign * jac, 0.0);
        }
        let angle = jac.atan2(a.dot(b) / (la * lb)).to_degrees();
        let angle = if angle < 0.0 { angle + 360.0 } else { angle };
        (sign * jac, angle)
    })
}

/// How many quad corners are inverted (scaled Jacobian ≤ 0), and the smallest scaled
/// Jacobian.
pub(super) fn inverted_corners(quad: &QuadMesh, surface: &TriMesh) -> (usize, f64) {
    inverted_among(quad, surface, 0..quad.quads.len())
}

/// [`inverted_corners`] among the corners of `quads` only.
pub(super) fn inverted_among(
    quad: &QuadMesh,
    surface: &TriMesh,
    quads: impl IntoIterator<Item = usize>,
) -> (usize, f64) {
    let (mut count, mut min) = (0, f64::INFINITY);
    for k in quads {
        for jac in quad.jacobians(surface, k) {
            count += usize::from(jac <= 0.0);
            min = min.min(jac);
        }
    }
    (count, min)
}

/// Whether `a` is better than `b`, both (inverted corners, least scaled Jacobian):
/// fewer inverted corners, or as many and a better worst one.
pub(crate) fn better(a: (usize, f64), b: (usize, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 > b.1)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::grid_surface;
    use super::*;

    /// The relaxation reads corners through [`QuadMesh::jacobians`] where it needs no
    /// angle, and must see exactly what [`QuadMesh::corners`] reports: the same bits on
    /// random quads, folded, bent and degenerate ones among them.
    #[test]
    fn jacobians_are_the_corners_scaled_jacobians_bit_for_bit() {
        let mut rng = crate::test_rng::Lcg(0x2545f4914f6cdd1d);
        let mut unit = || rng.unit();
        // A bumpy grid of triangles to anchor the quads on.
        let surface = grid_surface(6, |i, j| {
            DVec3::new(f64::from(i), f64::from(j), unit() - 0.5)
        });
        let nf = surface.n_faces() as f64;
        let mut positions = Vec::new();
        let mut anchors = Vec::new();
        let mut quads = Vec::new();
        for k in 0..500u32 {
            for c in 0..4 {
                let p = DVec3::new(unit() * 6.0, unit() * 6.0, unit() - 0.5);
                // Some quads with two corners at one point, to reach the degenerate case.
                let p = if k % 25 == 0 && c == 3 {
                    positions[positions.len() - 1]
                } else {
                    p
                };
                positions.push(p);
                anchors.push(((unit() * nf) as u32).min(nf as u32 - 1));
            }
            quads.push([4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3]);
        }
        let quad = QuadMesh::bare(positions, anchors, quads);
        let (mut inverted, mut open) = (0, 0);
        for k in 0..quad.quads.len() {
            let fast = quad.jacobians(&surface, k);
            let full = quad.corners(&surface, k);
            for i in 0..4 {
                assert_eq!(
                    fast[i].to_bits(),
                    full[i].0.to_bits(),
                    "quad {k} corner {i}"
                );
                if fast[i] <= 0.0 {
                    inverted += 1;
                } else {
                    open += 1;
                }
            }
        }
        assert!(
            inverted > 100 && open > 100,
            "{inverted} inverted, {open} open"
        );
    }
}
