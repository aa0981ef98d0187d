//! How closely the quad mesh's edges follow the layout's feature curves: the one-sided
//! Hausdorff distance from the feature edges on arcs to the quad mesh's edge network.
//!
//! Quad vertices on an arc over a feature slide along the feature, so the quad edges
//! there are chords of the feature polyline: the distance is what the chords cut off
//! (on a curved feature, about edge² / 8 radius) plus whatever the relaxation let slip.

use std::collections::HashMap;

use glam::DVec3;

use super::types::QuadMesh;
use crate::primal::Layout;

/// The samples per mean quad edge length along a feature. The distance is 1-Lipschitz
/// along a feature edge, so sampling this densely misses the maximum by at most half a
/// spacing, 1/2000 of the mean quad edge.
const SAMPLES_PER_EDGE_LENGTH: f64 = 1000.0;

/// The distances from the layout's covered features (feature edges on arcs) to the
/// nearest quad edge ([`QuadMesh::feature_distance`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FeatureDistance {
    /// The largest distance from a point on a covered feature to the quad edges: the
    /// one-sided Hausdorff distance, sampled (low by at most `mean_edge_length / 2000`).
    pub max: f64,
    /// The sample point on a covered feature where `max` is attained (the origin when
    /// there is none).
    pub at: DVec3,
    /// The length-weighted mean of that distance over the covered features.
    pub mean: f64,
    /// The covered feature length it was measured on; 0 when there is none.
    pub length: f64,
    /// The quad mesh's mean edge length, the scale to read the distances against.
    pub mean_edge_length: f64,
}

impl QuadMesh {
    /// The distances from the feature edges of `layout` (the layout this mesh was built
    /// from) that lie on arcs to the nearest edge of this quad mesh. Feature edges on no
    /// arc are left out: no quad edge is meant to follow them (see
    /// [`Layout::feature_coverage_detail`]).
    pub fn feature_distance(&self, layout: &Layout) -> FeatureDistance {
        let edges = self.unique_edges();
        if edges.is_empty() {
            return FeatureDistance::default();
        }
        let p = &self.positions;
        let mean_edge_length = edges
            .iter()
            .map(|&[a, b]| p[a as usize].distance(p[b as usize]))
            .sum::<f64>()
            / edges.len() as f64;
        let mut out = FeatureDistance {
            mean_edge_length,
            ..FeatureDistance::default()
        };
        if mean_edge_length.is_nan() || mean_edge_length <= 0.0 {
            return out;
        }
        let segments: Vec<[DVec3; 2]> = edges
            .iter()
            .map(|&[a, b]| [p[a as usize], p[b as usize]])
            .collect();
        let grid = SegmentGrid::new(&segments, mean_edge_length);
        let on_arc = layout.arc_edges();
        let m = &layout.mesh;
        let spacing = mean_edge_length / SAMPLES_PER_EDGE_LENGTH;
        let mut weighted = 0.0;
        for e in layout.features.edges() {
            if !on_arc[e as usize] {
                continue;
            }
            let [a, b] = m.edge_vertices(e).map(|v| m.position(v));
            let length = a.distance(b);
            let n = ((length / spacing).ceil() as usize).max(1);
            // Samples at both ends and n − 1 between: the mean by the trapezoid rule.
            let mut sum = 0.0;
            for i in 0..=n {
                let x = a.lerp(b, i as f64 / n as f64);
                let d = grid.distance(x);
                if d > out.max {
                    (out.max, out.at) = (d, x);
                }
                sum += if i == 0 || i == n { d / 2.0 } else { d };
            }
            weighted += sum / n as f64 * length;
            out.length += length;
        }
        if out.length > 0.0 {
            out.mean = weighted / out.length;
        }
        out
    }

    /// Every edge of the quads once, as its two vertices (smaller first), sorted.
    fn unique_edges(&self) -> Vec<[u32; 2]> {
        let mut edges: Vec<[u32; 2]> = self
            .quads
            .iter()
            .flat_map(|q| (0..4).map(move |i| [q[i], q[(i + 1) % 4]]))
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }
}

/// The distance from `p` to the segment `[a, b]`.
fn point_segment_distance(p: DVec3, [a, b]: [DVec3; 2]) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + d * t)
}

/// Segments bucketed by the cubic cells their bounding boxes overlap, for nearest-segment
/// queries.
struct SegmentGrid<'a> {
    segments: &'a [[DVec3; 2]],
    cell: f64,
    buckets: HashMap<[i64; 3], Vec<u32>>,
}

impl<'a> SegmentGrid<'a> {
    /// The grid of `segments` with cells of side `cell` (> 0).
    fn new(segments: &'a [[DVec3; 2]], cell: f64) -> Self {
        let mut buckets: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (s, &[a, b]) in segments.iter().enumerate() {
            let (lo, hi) = (Self::key(a.min(b), cell), Self::key(a.max(b), cell));
            // A segment far longer than a cell would fill many; a few such are cheap,
            // and their count is bounded by the total length over the cell size.
            for i in lo[0]..=hi[0] {
                for j in lo[1]..=hi[1] {
                    for k in lo[2]..=hi[2] {
                        buckets.entry([i, j, k]).or_default().push(s as u32);
                    }
                }
            }
        }
        Self {
            segments,
            cell,
            buckets,
        }
    }

    /// The cell of point `p`.
    fn key(p: DVec3, cell: f64) -> [i64; 3] {
        (p / cell).floor().to_array().map(|x| x as i64)
    }

    /// The distance from `p` to the nearest segment. Exact: every segment within one
    /// cell of `p` overlaps one of the 27 cells around `p`'s, so a nearest one found
    /// there within that distance is the nearest of all; otherwise all are looked at.
    fn distance(&self, p: DVec3) -> f64 {
        let c = Self::key(p, self.cell);
        let mut best = f64::INFINITY;
        for i in -1..=1 {
            for j in -1..=1 {
                for k in -1..=1 {
                    let key = [c[0] + i, c[1] + j, c[2] + k];
                    for &s in self.buckets.get(&key).map_or(&[][..], Vec::as_slice) {
                        best = best.min(point_segment_distance(p, self.segments[s as usize]));
                    }
                }
            }
        }
        if best <= self.cell {
            return best;
        }
        self.segments
            .iter()
            .map(|&s| point_segment_distance(p, s))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::{SegmentGrid, point_segment_distance};
    use crate::test_rng::Lcg;
    use glam::DVec3;

    /// The grid's nearest distance is the brute-force minimum over all segments, for
    /// points near the segments and far from them.
    #[test]
    fn grid_distances_agree_with_brute_force() {
        let mut rng = Lcg(0x0d15_7a9c);
        let mut point = |scale: f64| {
            DVec3::new(rng.unit(), rng.unit(), rng.unit()) * scale - DVec3::splat(scale / 2.0)
        };
        for round in 0..200 {
            let n = 1 + round % 40;
            let segments: Vec<[DVec3; 2]> = (0..n)
                .map(|_| {
                    let a = point(4.0);
                    [a, a + point(if round % 3 == 0 { 3.0 } else { 0.5 })]
                })
                .collect();
            let cell = 0.1 + 0.05 * (round % 7) as f64;
            let grid = SegmentGrid::new(&segments, cell);
            for _ in 0..50 {
                let p = point(6.0);
                let expected = segments
                    .iter()
                    .map(|&s| point_segment_distance(p, s))
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(grid.distance(p), expected, "round {round}, {p}");
            }
        }
    }

    #[test]
    fn distance_to_a_segment_and_to_a_point() {
        let s = [DVec3::ZERO, DVec3::X * 2.0];
        assert_eq!(point_segment_distance(DVec3::new(1.0, 3.0, 4.0), s), 5.0);
        assert_eq!(point_segment_distance(DVec3::new(-3.0, 4.0, 0.0), s), 5.0);
        assert_eq!(point_segment_distance(DVec3::new(5.0, 0.0, 4.0), s), 5.0);
        let p = [DVec3::ONE, DVec3::ONE];
        assert_eq!(point_segment_distance(DVec3::new(1.0, 1.0, 3.0), p), 2.0);
    }
}
