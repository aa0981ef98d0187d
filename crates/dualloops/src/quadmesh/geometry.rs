//! Geometry queries on the surface and the quad mesh, for every stage of the relaxation:
//! the closest point of the surface near a triangle (or on one triangle), the quads
//! around each vertex ([`Stars`]) and the mean length of a vertex's edges, and which way
//! a quad and the surface under it face.

use glam::DVec3;

use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// The most steps of the walk towards the closest triangle.
const MAX_WALK: usize = 32;

/// The quads around every vertex, as compressed rows.
pub(super) struct Stars {
    start: Vec<usize>,
    star: Vec<u32>,
}

impl Stars {
    /// The stars of `quad`'s vertices: each vertex's quads in increasing order.
    pub(super) fn new(quad: &QuadMesh) -> Stars {
        let nv = quad.positions.len();
        let mut start = vec![0usize; nv + 1];
        for q in &quad.quads {
            for &v in q {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut star = vec![0u32; start[nv]];
        for (k, q) in quad.quads.iter().enumerate() {
            for &v in q {
                star[fill[v as usize]] = k as u32;
                fill[v as usize] += 1;
            }
        }
        Stars { start, star }
    }

    /// The quads with vertex `v`.
    pub(super) fn of(&self, v: usize) -> &[u32] {
        &self.star[self.start[v]..self.start[v + 1]]
    }
}

/// The mean length of the edges of `quads` at vertex `v`.
pub(super) fn star_edge(quad: &QuadMesh, quads: &[u32], v: usize) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for &k in quads {
        let q = quad.quads[k as usize];
        if let Some(i) = q.iter().position(|&w| w as usize == v) {
            for w in [q[(i + 1) % 4], q[(i + 3) % 4]] {
                sum += quad.positions[v].distance(quad.positions[w as usize]);
                n += 1;
            }
        }
    }
    if n > 0 { sum / f64::from(n) } else { 0.0 }
}

/// The plane and sign of quad `k`'s measure ([`QuadMesh::corners`]): the unit normal to
/// its diagonals, turned to face the surface's normal at its corners (on a crease the
/// diagonals' normal lies between the two sides, where one side's normal would misjudge
/// the corners), or that surface normal if the diagonals are parallel.
pub(super) fn quad_normal(quad: &QuadMesh, surface: &TriMesh, k: usize) -> DVec3 {
    let q = quad.quads[k];
    let outward = quad.anchor_normal_sum(surface, k);
    let p = q.map(|w| quad.positions[w as usize]);
    let diagonals = (p[2] - p[0]).cross(p[3] - p[1]);
    let facing = if diagonals.dot(outward) >= 0.0 {
        diagonals
    } else {
        -diagonals
    };
    facing
        .try_normalize()
        .unwrap_or_else(|| outward.normalize_or_zero())
}

impl QuadMesh {
    /// The sum of the unit normals of quad `k`'s corners' anchor triangles: which way
    /// the surface faces there.
    pub(super) fn anchor_normal_sum(&self, surface: &TriMesh, k: usize) -> DVec3 {
        self.quads[k]
            .iter()
            .map(|&v| {
                surface
                    .face_area_vector(self.anchors[v as usize])
                    .normalize_or_zero()
            })
            .sum()
    }
}

/// The closest point to `p` on `surface` near triangle `anchor`, and its triangle: a
/// walk over the triangles around the best one's vertices while it gets closer. It
/// finds the closest point of the whole surface when `p` is nearer to the anchor than
/// to any other sheet of the surface (the relaxation moves vertices by less than an
/// edge).
pub fn closest_point_near(surface: &TriMesh, anchor: u32, p: DVec3) -> (DVec3, u32) {
    closest_point_within(surface, anchor, p, |_| true)
}

/// As [`closest_point_near`], walking only over the triangles `allowed` says.
pub(super) fn closest_point_within(
    surface: &TriMesh,
    anchor: u32,
    p: DVec3,
    allowed: impl Fn(u32) -> bool,
) -> (DVec3, u32) {
    let on = |f: u32| {
        let [a, b, c] = surface.triangle_positions(f);
        closest_on_triangle(p, a, b, c)
    };
    let mut best = anchor;
    let mut best_p = on(anchor);
    let mut best_d = best_p.distance_squared(p);
    // Triangles measured already (as many as fit): one is no nearer now than when it
    // was measured, for the best distance only shrinks, so skipping it changes nothing.
    // A triangle's vertex stars share most of their triangles, and so do the stars of
    // the walk's steps.
    let mut seen = [anchor; 64];
    let mut n_seen = 1;
    for _ in 0..MAX_WALK {
        let mut improved = false;
        let tri = surface.triangle(best);
        for v in tri {
            for f in surface.vertex_faces(v).filter(|&f| allowed(f)) {
                if seen[..n_seen].contains(&f) {
                    continue;
                }
                if n_seen < seen.len() {
                    seen[n_seen] = f;
                    n_seen += 1;
                }
                let q = on(f);
                let d = q.distance_squared(p);
                if d < best_d * (1.0 - 1e-12) {
                    best_d = d;
                    best_p = q;
                    best = f;
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
    (best_p, best)
}

/// The closest point to `p` on triangle `abc` (Ericson, Real-Time Collision Detection,
/// 5.1.5).
pub(super) fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() <= f64::MIN_POSITIVE {
        return a;
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}
