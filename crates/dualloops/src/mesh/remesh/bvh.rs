//! Closest points on the input surface and on its feature curves: a bounding-volume
//! hierarchy over triangles or segments, queried by branch and bound.

use glam::DVec3;

/// Leaves hold at most this many primitives.
const LEAF_SIZE: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Inner node: index of the first child (the second follows it). Leaf: index of the
    /// first primitive in `order`.
    first: u32,
    /// Number of primitives of a leaf; 0 for an inner node.
    count: u32,
}

/// A bounding-volume hierarchy over primitives given by their boxes, built by median
/// splits along the longest axis of the centroids' box. Deterministic: the same boxes
/// give the same tree.
#[derive(Debug, Clone)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    /// Primitive indices, leaves' ranges into it.
    order: Vec<u32>,
}

/// The squared distance from `p` to the box `[lo, hi]`.
#[inline]
fn box_distance2(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - p).max(DVec3::ZERO).max(p - hi);
    d.length_squared()
}

impl Bvh {
    /// A hierarchy over the primitives whose boxes are `boxes` (`(lo, hi)` each).
    pub(crate) fn new(boxes: &[(DVec3, DVec3)]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let centroids: Vec<DVec3> = boxes.iter().map(|&(lo, hi)| 0.5 * (lo + hi)).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1);
        nodes.push(Node {
            lo: DVec3::ZERO,
            hi: DVec3::ZERO,
            first: 0,
            count: 0,
        });
        // (node, start, end) still to build.
        let mut stack = vec![(0usize, 0usize, order.len())];
        while let Some((node, start, end)) = stack.pop() {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            let (mut clo, mut chi) = (lo, hi);
            for &i in &order[start..end] {
                let (blo, bhi) = boxes[i as usize];
                lo = lo.min(blo);
                hi = hi.max(bhi);
                clo = clo.min(centroids[i as usize]);
                chi = chi.max(centroids[i as usize]);
            }
            if start == end {
                lo = DVec3::ZERO;
                hi = DVec3::ZERO;
            }
            nodes[node].lo = lo;
            nodes[node].hi = hi;
            if end - start <= LEAF_SIZE {
                nodes[node].first = start as u32;
                nodes[node].count = (end - start) as u32;
                continue;
            }
            let extent = chi - clo;
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let mid = start + (end - start) / 2;
            order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let child = nodes.len();
            let empty = Node {
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
                first: 0,
                count: 0,
            };
            nodes.push(empty);
            nodes.push(empty);
            nodes[node].first = child as u32;
            nodes[node].count = 0;
            stack.push((child, start, mid));
            stack.push((child + 1, mid, end));
        }
        Bvh { nodes, order }
    }

    /// The primitive nearest to `p` and its nearest point: `distance(i)` gives primitive
    /// `i`'s squared distance to `p` and nearest point, or `None` to skip it. Ties go to
    /// the primitive visited first, which depends only on the tree and `p`.
    pub(crate) fn closest(
        &self,
        p: DVec3,
        mut distance: impl FnMut(u32) -> Option<(f64, DVec3)>,
    ) -> Option<(u32, f64, DVec3)> {
        let mut best: Option<(u32, f64, DVec3)> = None;
        let mut best_d2 = f64::INFINITY;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        if self.order.is_empty() {
            return None;
        }
        stack.push((0, box_distance2(p, self.nodes[0].lo, self.nodes[0].hi)));
        while let Some((n, d2)) = stack.pop() {
            if d2 >= best_d2 {
                continue;
            }
            let node = self.nodes[n as usize];
            if node.count > 0 {
                let range = node.first as usize..(node.first + node.count) as usize;
                for &i in &self.order[range] {
                    if let Some((d, q)) = distance(i)
                        && d < best_d2
                    {
                        best_d2 = d;
                        best = Some((i, d, q));
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let na = self.nodes[a as usize];
            let nb = self.nodes[b as usize];
            let da = box_distance2(p, na.lo, na.hi);
            let db = box_distance2(p, nb.lo, nb.hi);
            // The nearer child is popped first.
            if da <= db {
                stack.push((b, db));
                stack.push((a, da));
            } else {
                stack.push((a, da));
                stack.push((b, db));
            }
        }
        best
    }
}

/// The point of triangle `abc` nearest to `p` (Ericson, Real-Time Collision Detection,
/// 5.1.5).
pub(crate) fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + v * ab;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + w * ac;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + w * (c - b);
    }
    let denom = va + vb + vc;
    if denom.abs() <= f64::MIN_POSITIVE || !denom.is_finite() {
        // A degenerate triangle: the nearest of its edges' points.
        return [
            closest_on_segment(p, a, b),
            closest_on_segment(p, b, c),
            closest_on_segment(p, c, a),
        ]
        .into_iter()
        .min_by(|x, y| {
            (*x - p)
                .length_squared()
                .total_cmp(&(*y - p).length_squared())
        })
        .unwrap_or(a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

/// The point of segment `ab` nearest to `p`.
pub(crate) fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
    a + t * ab
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Lcg;

    fn random_point(rng: &mut Lcg, scale: f64) -> DVec3 {
        DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * (2.0 * scale)
    }

    #[test]
    fn closest_triangle_matches_brute_force() {
        let mut rng = Lcg(7);
        let tris: Vec<[DVec3; 3]> = (0..500)
            .map(|_| {
                let c = random_point(&mut rng, 1.0);
                [
                    c + random_point(&mut rng, 0.1),
                    c + random_point(&mut rng, 0.1),
                    c + random_point(&mut rng, 0.1),
                ]
            })
            .collect();
        let boxes: Vec<(DVec3, DVec3)> = tris
            .iter()
            .map(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])))
            .collect();
        let bvh = Bvh::new(&boxes);
        for _ in 0..300 {
            let p = random_point(&mut rng, 1.5);
            let dist = |i: u32| {
                let [a, b, c] = tris[i as usize];
                let q = closest_on_triangle(p, a, b, c);
                Some(((q - p).length_squared(), q))
            };
            let (_, d, _) = bvh.closest(p, dist).expect("a triangle");
            let brute = (0..tris.len() as u32)
                .filter_map(dist)
                .map(|(d, _)| d)
                .fold(f64::INFINITY, f64::min);
            assert!((d - brute).abs() <= 1e-12, "{d} vs {brute}");
        }
    }

    #[test]
    fn closest_on_triangle_is_nearest_sample() {
        // The nearest point is no farther than any barycentric sample of the triangle.
        let mut rng = Lcg(3);
        for _ in 0..200 {
            let (a, b, c) = (
                random_point(&mut rng, 1.0),
                random_point(&mut rng, 1.0),
                random_point(&mut rng, 1.0),
            );
            let p = random_point(&mut rng, 2.0);
            let q = closest_on_triangle(p, a, b, c);
            let d = (q - p).length();
            for i in 0..=10 {
                for j in 0..=(10 - i) {
                    let (u, v) = (i as f64 / 10.0, j as f64 / 10.0);
                    let s = a + u * (b - a) + v * (c - a);
                    assert!(d <= (s - p).length() + 1e-12);
                }
            }
        }
    }

    #[test]
    fn filtered_query_skips_primitives() {
        let segs = [
            (DVec3::ZERO, DVec3::X),
            (DVec3::Y * 5.0, DVec3::new(1.0, 5.0, 0.0)),
        ];
        let boxes: Vec<_> = segs.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
        let bvh = Bvh::new(&boxes);
        let p = DVec3::new(0.5, 0.1, 0.0);
        let (i, _, _) = bvh
            .closest(p, |i| {
                (i == 1).then(|| {
                    let (a, b) = segs[i as usize];
                    let q = closest_on_segment(p, a, b);
                    ((q - p).length_squared(), q)
                })
            })
            .expect("segment 1");
        assert_eq!(i, 1);
    }
}
