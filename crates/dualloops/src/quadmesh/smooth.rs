//! Local tangential smoothing of the quad mesh: sweeps that move every vertex in turn
//! (Gauss–Seidel, in index order, so the result does not depend on threads) towards the
//! centroid of its quads' centroids, within its tangent plane, then to the closest point
//! of the surface near its anchor, which becomes its new anchor.
//!
//! The unguarded sweeps ([`smooth_free`]) take every move: the grids placed patch by
//! patch are sheared where a patch is far from a rectangle (a corner of almost 180° at a
//! node), and only moving arc points and nodes with the rest, through corners inverted
//! on the way, evens them out. The guarded sweeps ([`smooth`]) refuse a move that would
//! bring a quad corner around the vertex below the worse of its current scaled Jacobian
//! and [`MIN_JACOBIAN`].

use glam::DVec3;

use super::geometry::{Stars, star_edge};
use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// Corners at least this good (sin of the corner angle) may get worse, down to it.
const MIN_JACOBIAN: f64 = 0.2;

/// Unguarded tangential smoothing: every vertex of `vertices` to the centroid of its
/// quads' centroids (in its tangent plane, then onto the surface), whatever that does to
/// its corners.
pub(super) fn smooth_free(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    vertices: &[u32],
    iterations: u32,
) {
    for _ in 0..iterations {
        for v in vertices.iter().map(|&v| v as usize) {
            let quads = stars.of(v);
            if quads.is_empty() {
                continue;
            }
            let p = quad.positions[v];
            let normal = surface.face_normal(quad.anchors[v]);
            let d = centroid(quad, quads) - p;
            let (moved, anchor) = slides.project(
                surface,
                v,
                p,
                quad.anchors[v],
                p + d - normal * normal.dot(d),
            );
            quad.positions[v] = moved;
            quad.anchors[v] = anchor;
        }
    }
}

/// Guarded tangential smoothing sweeps over `vertices` (see the module's comment).
pub(super) fn smooth(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    vertices: &[u32],
    iterations: u32,
) {
    for _ in 0..iterations {
        for v in vertices.iter().map(|&v| v as usize) {
            let quads = stars.of(v);
            if quads.is_empty() {
                continue;
            }
            let p = quad.positions[v];
            let normal = surface.face_normal(quad.anchors[v]);
            let d = centroid(quad, quads) - p;
            let d = d - normal * normal.dot(d);
            let (before, before_soft) = star_quality(quad, surface, quads);
            let (old_p, old_anchor) = (quad.positions[v], quad.anchors[v]);
            let try_move = |quad: &mut QuadMesh, to: DVec3| {
                let (moved, anchor) = slides.project(surface, v, old_p, old_anchor, to);
                quad.positions[v] = moved;
                quad.anchors[v] = anchor;
                let after = star_quality(quad, surface, quads);
                quad.positions[v] = old_p;
                quad.anchors[v] = old_anchor;
                (after, moved, anchor)
            };
            let mut best: Option<(f64, DVec3, u32)> = None;
            if d.length_squared() > 1e-30 * (1.0 + p.length_squared()) {
                let ((after, _), moved, anchor) = try_move(quad, p + d);
                if after >= before.min(MIN_JACOBIAN) {
                    best = Some((after, moved, anchor));
                }
            }
            if before < 0.0 && best.is_none_or(|b| b.0 < 0.0) {
                // An inverted corner: search around (steps of 1, ½ and ¼ of the mean
                // edge in 8 directions, and shorter steps towards the centroid) for
                // the position with the best sum of corner Jacobians capped at
                // MIN_JACOBIAN (a sum untangles where the worst corner alone gets stuck),
                // without a corner worse than the worst one now.
                let mean_edge = star_edge(quad, quads, v);
                let t1 = normal.any_orthonormal_vector();
                let t2 = normal.cross(t1);
                let mut candidates = vec![p + 0.5 * d, p + 0.25 * d];
                for step in [1.0, 0.5, 0.25] {
                    for k in 0..8 {
                        let a = std::f64::consts::FRAC_PI_4 * f64::from(k);
                        candidates.push(p + step * mean_edge * (a.cos() * t1 + a.sin() * t2));
                    }
                }
                let mut best_soft = before_soft;
                for c in candidates {
                    let ((after, soft), moved, anchor) = try_move(quad, c);
                    if soft > best_soft + 1e-12 && after >= before.min(0.0) {
                        best_soft = soft;
                        best = Some((after, moved, anchor));
                    }
                }
            }
            match best {
                Some((_, moved, anchor)) => {
                    quad.positions[v] = moved;
                    quad.anchors[v] = anchor;
                }
                None => quad.refused_moves += 1,
            }
        }
    }
}

/// The centroid of the centroids of `quads`: where smoothing moves their common vertex.
fn centroid(quad: &QuadMesh, quads: &[u32]) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for &k in quads {
        let q = quad.quads[k as usize];
        sum += q.iter().map(|&w| quad.positions[w as usize]).sum::<DVec3>();
    }
    sum / (4.0 * quads.len() as f64)
}

/// The smallest scaled Jacobian over the corners of `quads`, and the sum of their
/// Jacobians capped at [`MIN_JACOBIAN`].
fn star_quality(quad: &QuadMesh, surface: &TriMesh, quads: &[u32]) -> (f64, f64) {
    let (mut min, mut soft) = (f64::INFINITY, 0.0);
    for &k in quads {
        for jac in quad.jacobians(surface, k as usize) {
            min = min.min(jac);
            soft += jac.min(MIN_JACOBIAN);
        }
    }
    (min, soft)
}
