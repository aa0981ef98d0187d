//! Optimisation-based untangling of the quad mesh (after Freitag and Plassmann): each
//! vertex with a bad corner around it moves, in its tangent plane, to the point that
//! maximises the smallest of its corners' normalised areas, then back onto the surface.
//!
//! Every corner a vertex takes part in (its own, and its two neighbours' in each of its
//! quads) has a signed area that is affine in the vertex's position: the parallelogram
//! of two edge vectors, one of which ends or starts at the vertex. Divided by the
//! current edge lengths it approximates the corner's scaled Jacobian, so the best
//! position is a small linear program in two unknowns: maximise t subject to
//! t ≤ c_k + g_k · x for every corner k, x in a box of half the mean edge. Unlike
//! smoothing towards a centroid, this moves a vertex out of a fold even where every
//! neighbour is on the same side of it, and it moves arc points and nodes too (only the
//! combinatorics are fixed), which is what a patch corner of almost 180° needs.
//!
//! Sweeps visit vertices in index order (Gauss–Seidel, independent of threads); after
//! the first, only the neighbours of vertices that moved. A move is kept only if the
//! true scaled Jacobians (as [`QuadMesh::corners`] measures them, after projection to
//! the surface) of the corners at the vertex get better, and no corner of its quads
//! gets worse than the worst one was: the smallest Jacobian of the mesh never drops.

use glam::{DVec2, DVec3};

use super::geometry::{Stars, quad_normal, star_edge};
use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// Vertices whose corners are all at least this good (scaled Jacobian) stay where they
/// are: the untangling is for folds and near-folds, the smoothing does the rest.
pub(super) const TARGET: f64 = 0.2;

/// The least gain in a vertex's worst corner that counts as a move: smaller ones would
/// keep a stuck vertex (and its neighbours) in the sweeps for little.
const MIN_GAIN: f64 = 1e-6;

/// Moves the vertices around bad corners, one after the other, to where their worst
/// corner is best, for at most `sweeps` sweeps.
pub(super) fn untangle_vertex_by_vertex(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    sweeps: u32,
) {
    let nv = quad.positions.len();
    let mut todo: Vec<u32> = (0..nv as u32).collect();
    let mut next = Vec::new();
    let mut cons = Vec::new();
    for _ in 0..sweeps {
        if todo.is_empty() {
            break;
        }
        for &v in &todo {
            if !slides.is_fixed(v as usize)
                && untangle_vertex(
                    quad,
                    surface,
                    slides,
                    stars.of(v as usize),
                    v as usize,
                    &mut cons,
                )
            {
                for &k in stars.of(v as usize) {
                    next.extend_from_slice(&quad.quads[k as usize]);
                }
            }
        }
        next.sort_unstable();
        next.dedup();
        std::mem::swap(&mut todo, &mut next);
        next.clear();
    }
}

/// One vertex's move, if its corners are bad and a better position is found; whether
/// it moved. Two tangent planes are tried: the anchor triangle's, and the mean of the
/// quads' (which, on a crease, lies between its sides, where moves across it are).
fn untangle_vertex(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    quads: &[u32],
    v: usize,
    cons: &mut Vec<(DVec2, f64)>,
) -> bool {
    if quads.is_empty() {
        return false;
    }
    let (own, all) = star_minima(quad, surface, quads, v);
    if own >= TARGET {
        return false;
    }
    let (p, anchor) = (quad.positions[v], quad.anchors[v]);
    let mean_edge = star_edge(quad, quads, v);
    if mean_edge <= 0.0 || !mean_edge.is_finite() {
        return false;
    }
    let mut best: Option<(f64, DVec3, u32)> = None;
    for normal in [
        surface.face_normal(anchor),
        star_normal(quad, surface, quads),
    ] {
        let t1 = normal.any_orthonormal_vector();
        let t2 = normal.cross(t1);
        cons.clear();
        for &k in quads {
            corner_constraints(quad, surface, k as usize, v, [t1, t2], mean_edge, cons);
        }
        let (x, value) = max_min_affine(cons, 0.5 * mean_edge);
        let now = cons.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        if value <= now + 1e-9 {
            continue;
        }
        // The linear model is exact only in the tangent plane and for the current edge
        // lengths: shorter steps where the surface or the lengths disagree.
        let mut step = 1.0;
        for _ in 0..4 {
            let (to, to_anchor) =
                slides.project(surface, v, p, anchor, p + step * (x.x * t1 + x.y * t2));
            quad.positions[v] = to;
            quad.anchors[v] = to_anchor;
            let (own_after, all_after) = star_minima(quad, surface, quads, v);
            quad.positions[v] = p;
            quad.anchors[v] = anchor;
            if own_after > own + MIN_GAIN
                && all_after >= all.min(own_after)
                && best.is_none_or(|b| own_after > b.0)
            {
                best = Some((own_after, to, to_anchor));
                break;
            }
            step *= 0.5;
        }
    }
    match best {
        Some((_, to, to_anchor)) => {
            quad.positions[v] = to;
            quad.anchors[v] = to_anchor;
            true
        }
        None => false,
    }
}

/// The smallest scaled Jacobian of the corners of `quads` that vertex `v` takes part in
/// (its own and its two neighbours' in each quad), and of all their corners.
fn star_minima(quad: &QuadMesh, surface: &TriMesh, quads: &[u32], v: usize) -> (f64, f64) {
    let (mut own, mut all) = (f64::INFINITY, f64::INFINITY);
    for &k in quads {
        let q = quad.quads[k as usize];
        let corners = quad.jacobians(surface, k as usize);
        let j = q.iter().position(|&w| w as usize == v).unwrap_or(0);
        for (i, &jac) in corners.iter().enumerate() {
            all = all.min(jac);
            if i != (j + 2) % 4 {
                own = own.min(jac);
            }
        }
    }
    (own, all)
}

/// The mean of the quads' normals around a vertex (each normal to its diagonals, turned
/// to face the surface's normal), or the anchor's normal if they cancel: the plane a
/// vertex on a crease moves in, between the crease's two sides.
fn star_normal(quad: &QuadMesh, surface: &TriMesh, quads: &[u32]) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for &k in quads {
        sum += quad_normal(quad, surface, k as usize);
    }
    sum.try_normalize()
        .unwrap_or_else(|| quad_normal(quad, surface, quads[0] as usize))
}

/// The three corners of quad `k` that vertex `v` takes part in, as affine functions
/// (gradient in the tangent frame `t`, value now) of its displacement: their signed
/// areas about the surface's normal at the quad, over the current edge lengths.
fn corner_constraints(
    quad: &QuadMesh,
    surface: &TriMesh,
    k: usize,
    v: usize,
    t: [DVec3; 2],
    h: f64,
    out: &mut Vec<(DVec2, f64)>,
) {
    let q = quad.quads[k];
    let Some(j) = q.iter().position(|&w| w as usize == v) else {
        return;
    };
    let mut p = q.map(|w| quad.positions[w as usize]);
    let normal = quad_normal(quad, surface, k);
    let p0 = p[j];
    for i in [(j + 3) % 4, j, (j + 1) % 4] {
        let area = |p: &[DVec3; 4]| {
            let (a, b) = (p[(i + 1) % 4] - p[i], p[(i + 3) % 4] - p[i]);
            a.cross(b).dot(normal)
        };
        let (a, b) = (p[(i + 1) % 4] - p[i], p[(i + 3) % 4] - p[i]);
        let (a, b) = (a - normal * normal.dot(a), b - normal * normal.dot(b));
        // A collapsed edge would make the scale infinite: floor it at a hundredth of
        // the edge length around the vertex.
        let scale = a.length().max(0.01 * h) * b.length().max(0.01 * h);
        let now = area(&p);
        p[j] = p0 + h * t[0];
        let du = (area(&p) - now) / h;
        p[j] = p0 + h * t[1];
        let dv = (area(&p) - now) / h;
        p[j] = p0;
        out.push((DVec2::new(du, dv) / scale, now / scale));
    }
}

/// The point `x` of the box |x|∞ ≤ `r` maximising min_k (c_k + g_k · x) over the
/// constraints `(g_k, c_k)`, and that maximum. The optimum of this linear program in
/// (x, t) is at a vertex of its feasible set, where three of its constraints are tight:
/// three corners, two and a side of the box, or one and a corner of the box; all such
/// points are tried (there are a dozen or so constraints).
pub(super) fn max_min_affine(cons: &[(DVec2, f64)], r: f64) -> (DVec2, f64) {
    let eval = |x: DVec2| {
        cons.iter()
            .map(|&(g, c)| c + g.dot(x))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = (DVec2::ZERO, eval(DVec2::ZERO));
    let mut consider = |x: DVec2| {
        if !x.is_finite() || x.x.abs() > r * (1.0 + 1e-9) || x.y.abs() > r * (1.0 + 1e-9) {
            return;
        }
        let x = x.clamp(DVec2::splat(-r), DVec2::splat(r));
        let value = eval(x);
        if value > best.1 {
            best = (x, value);
        }
    };
    for sx in [-r, r] {
        for sy in [-r, r] {
            consider(DVec2::new(sx, sy));
        }
    }
    let n = cons.len();
    for i in 0..n {
        for j in i + 1..n {
            // Where corners i and j are equal: d · x = e.
            let d = cons[i].0 - cons[j].0;
            let e = cons[j].1 - cons[i].1;
            for s in [-r, r] {
                if d.y != 0.0 {
                    consider(DVec2::new(s, (e - d.x * s) / d.y));
                }
                if d.x != 0.0 {
                    consider(DVec2::new((e - d.y * s) / d.x, s));
                }
            }
            for k in j + 1..n {
                let d2 = cons[i].0 - cons[k].0;
                let e2 = cons[k].1 - cons[i].1;
                let det = d.perp_dot(d2);
                if det.abs() <= 1e-300 {
                    continue;
                }
                consider(DVec2::new(
                    (e * d2.y - d.y * e2) / det,
                    (d.x * e2 - e * d2.x) / det,
                ));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear program's answer is at least as good as the best of a fine grid over
    /// the box, and no point of the grid beats it: a slow search that is obviously right.
    #[test]
    fn max_min_matches_a_grid_search() {
        let mut rng = crate::test_rng::Lcg(12345);
        let mut unit = || rng.unit();
        for _ in 0..200 {
            let n = 1 + (unit() * 12.0) as usize;
            let cons: Vec<(DVec2, f64)> = (0..n)
                .map(|_| {
                    (
                        DVec2::new(unit() * 4.0 - 2.0, unit() * 4.0 - 2.0),
                        unit() * 2.0 - 1.0,
                    )
                })
                .collect();
            let r = 0.1 + unit();
            let (x, value) = max_min_affine(&cons, r);
            let eval = |x: DVec2| {
                cons.iter()
                    .map(|&(g, c)| c + g.dot(x))
                    .fold(f64::INFINITY, f64::min)
            };
            assert!(x.x.abs() <= r && x.y.abs() <= r);
            assert!((eval(x) - value).abs() < 1e-12);
            let steps = 200;
            let mut grid_best = f64::NEG_INFINITY;
            for a in 0..=steps {
                for b in 0..=steps {
                    let y = DVec2::new(
                        -r + 2.0 * r * a as f64 / steps as f64,
                        -r + 2.0 * r * b as f64 / steps as f64,
                    );
                    grid_best = grid_best.max(eval(y));
                }
            }
            assert!(value >= grid_best - 1e-9, "{value} < grid {grid_best}");
            // The grid comes within a step's change of every constraint of the optimum.
            let lipschitz = cons.iter().map(|c| c.0.length()).fold(0.0, f64::max);
            let cell = 2.0 * r / steps as f64;
            assert!(value <= grid_best + lipschitz * cell * 1.5 + 1e-9);
        }
    }
}
