//! Relaxation of the quad mesh on the surface: tangential smoothing and untangling,
//! every vertex kept on the layout's triangles (anchored to one), the combinatorics
//! never changed.
//!
//! First, global smoothing steps (module `harmonic`) move all vertices at once towards
//! the least Dirichlet energy of the quads. Then each sweep moves every vertex in turn
//! (Gauss–Seidel, in index order, so the result does not depend on threads) towards
//! the centroid of its quads' centroids, within its tangent plane, then to the closest
//! point of the surface near its anchor, which becomes its new anchor. The first
//! sweeps take every move: the grids placed patch by patch are sheared where a patch is
//! far from a rectangle (a corner of almost 180° at a node), and only moving arc points
//! and nodes with the rest, through corners inverted on the way, evens them out. The
//! next sweeps refuse a move that would bring a quad corner around the vertex below
//! the worse of its current scaled Jacobian and [`MIN_JACOBIAN`]. Then the untangling
//! (module `untangle`) moves the vertices of the corners still bad to where their worst
//! corner is best. Last, where corners are still inverted, the regions around them are
//! embedded afresh through a disc where they can be (module `disc`), and the variational
//! untangling (module `foldover`) moves all vertices around them at once: in a
//! flattening of the surface under them where that is a disc, else in their tangent
//! planes.

use glam::DVec3;

use super::slide::Slides;
use super::{QuadMesh, QuadMeshOptions, disc, foldover, harmonic, untangle};
use crate::mesh::TriMesh;

/// Corners at least this good (sin of the corner angle) may get worse, down to it.
const MIN_JACOBIAN: f64 = 0.2;

/// The most passes of the variational untangling (charts, then tangent planes).
const FOLDOVER_PASSES: usize = 3;

/// Corners at most this good (sin of the corner angle, about 3° from flat or folded)
/// free the vertices around them from their feature lines: a degenerate quad is worse
/// than a crease rounded off locally. (A patch corner of 180° at a node on a straight
/// feature curve cannot be opened otherwise.)
const RELEASE_JACOBIAN: f64 = 0.05;

/// How many times vertices around corners still inverted or nearly flat are freed from
/// their feature lines and the mesh relaxed again, after each recipe.
const RELEASE_ROUNDS: usize = 8;

/// The most inverted corners the full recipe may leave for the guarded smoothing alone
/// to be tried ([`relax`]). It has won where the full recipe left a few (casting
/// without features: 13, then 1); where it left more (elk: 33, botijo: over 100) it
/// lost every time, after 20–40 s of local steps.
const FEW_INVERTED: usize = 24;

/// The most steps of the walk towards the closest triangle.
const MAX_WALK: usize = 32;

/// The phases of one way to relax the placed grid.
#[derive(Debug, Clone, Copy)]
struct Recipe {
    global: bool,
    free_sweeps: u32,
    guarded_sweeps: u32,
}

/// Relaxes the quad mesh on the surface as `options` say: global smoothing, unguarded
/// smoothing, guarded smoothing, untangling, and then rounds of freeing vertices from
/// feature lines around bad corners ([`release_and_untangle`]), and the variational
/// untangling where corners are still inverted ([`foldover_passes`]). Where that
/// leaves inverted or nearly flat corners, other recipes are tried from the placed
/// grid, and the result with fewer inverted corners (then the better worst corner) is
/// kept. Each recipe is judged after its own release rounds and untangling.
/// - Where no corner is inverted but some are nearly flat ([`RELEASE_JACOBIAN`]), the
///   global steps without the unguarded smoothing: rockerarm_5k's least corner sine
///   goes from 0.006 to 0.155 so, block's from 0.001 to 0.016.
/// - Where only a few corners are left (at most one per 500 quads, and at most
///   [`FEW_INVERTED`]), first the guarded smoothing alone (as many sweeps as both
///   smoothings): on surfaces with sharp creases the unguarded smoothing can pull a
///   region into a configuration the local untangling cannot undo (casting without
///   features: 13 inverted corners, 2 so).
///   It goes on to the variational untangling only if its local steps leave fewer
///   inverted corners than the full recipe's did.
/// - Then the global steps without the unguarded smoothing, which on long sliver
///   patches (thin parts of botijo and elk) drags grid lines past each other (elk: 292
///   inverted corners, 139 so).
pub(super) fn relax(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    options: &QuadMeshOptions,
) {
    let stars = Stars::new(quad);
    let all: Vec<u32> = (0..quad.positions.len() as u32).collect();
    let placed = (quad.positions.clone(), quad.anchors.clone());
    // A recipe's result, and how many corners its local steps left inverted. The
    // variational untangling runs only where those are fewer than `bar`.
    let run = |quad: &mut QuadMesh, recipe: Recipe, bar: usize| {
        quad.positions.clone_from(&placed.0);
        quad.anchors.clone_from(&placed.1);
        quad.refused_moves = 0;
        if recipe.global {
            harmonic::smooth_global(quad, surface, slides, &stars, options.global_steps);
        }
        smooth_free(quad, surface, slides, &stars, &all, recipe.free_sweeps);
        smooth(quad, surface, slides, &stars, &all, recipe.guarded_sweeps);
        untangle::untangle(quad, surface, slides, &stars, options.untangle_sweeps);
        // Each round frees more vertices around the corners still bad.
        let mut freed = slides.clone();
        for _ in 0..RELEASE_ROUNDS {
            release_and_untangle(quad, surface, &mut freed, &stars, options);
        }
        // What the local moves cannot undo, all the vertices around it at once.
        let local = inverted_corners(quad, surface);
        let result = if options.foldover_rounds > 0 && local.0 < bar {
            foldover_passes(
                quad,
                surface,
                &freed,
                &stars,
                options.foldover_rounds,
                local,
            )
        } else {
            local
        };
        (result, local.0)
    };
    let full = Recipe {
        global: true,
        free_sweeps: options.smooth_iterations,
        guarded_sweeps: options.relax_iterations,
    };
    let (mut best, full_local) = run(quad, full, usize::MAX);
    // Done when no corner is inverted or nearly flat.
    let good = |r: (usize, f64)| r.0 == 0 && r.1 > RELEASE_JACOBIAN;
    if good(best) || options.smooth_iterations == 0 {
        return;
    }
    let without_free = Recipe {
        free_sweeps: 0,
        ..full
    };
    let guarded_only = Recipe {
        global: false,
        free_sweeps: 0,
        guarded_sweeps: options.smooth_iterations + options.relax_iterations,
    };
    // The guarded smoothing alone is for where the unguarded one leaves a tangle the
    // local steps cannot undo: it goes on to the variational untangling only if its
    // local steps left fewer inverted corners than the full recipe's (elk: 701 against
    // 302, and 265 against 34 after it, 38 s for nothing).
    let recipes = if best.0 > 0 && best.0 <= FEW_INVERTED && best.0 * 500 <= quad.quads.len() {
        vec![(guarded_only, full_local), (without_free, usize::MAX)]
    } else {
        vec![(without_free, usize::MAX)]
    };
    let mut kept = (
        quad.positions.clone(),
        quad.anchors.clone(),
        quad.refused_moves,
    );
    for (recipe, bar) in recipes {
        let (result, _) = run(quad, recipe, bar);
        if foldover::better(result, best) {
            best = result;
            kept = (
                quad.positions.clone(),
                quad.anchors.clone(),
                quad.refused_moves,
            );
        }
        if good(best) {
            break;
        }
    }
    (quad.positions, quad.anchors, quad.refused_moves) = kept;
}

/// Where corners are still inverted or nearly flat ([`RELEASE_JACOBIAN`]) after
/// [`relax`], frees the vertices of their quads and of the quads around those from their
/// feature lines (a quad mesh with a crease rounded off locally is better than one with
/// an inverted or degenerate quad), and relaxes and untangles those vertices again.
fn release_and_untangle(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &mut Slides,
    stars: &Stars,
    options: &QuadMeshOptions,
) {
    if !slides.any_constrained() {
        return;
    }
    let bad: Vec<usize> = (0..quad.quads.len())
        .filter(|&k| {
            quad.jacobians(surface, k)
                .iter()
                .any(|&jac| jac <= RELEASE_JACOBIAN)
        })
        .collect();
    if bad.is_empty() {
        return;
    }
    let mut release = Vec::new();
    for &k in &bad {
        for &v in &quad.quads[k] {
            for &j in stars.of(v as usize) {
                release.extend_from_slice(&quad.quads[j as usize]);
            }
        }
    }
    release.sort_unstable();
    release.dedup();
    for &v in &release {
        slides.release(v as usize);
    }
    // Only the freed vertices move: a local relaxation, cheap enough for many rounds.
    smooth_free(
        quad,
        surface,
        slides,
        stars,
        &release,
        options.smooth_iterations,
    );
    smooth(
        quad,
        surface,
        slides,
        stars,
        &release,
        options.relax_iterations,
    );
    untangle::untangle(quad, surface, slides, stars, options.untangle_sweeps);
}

/// The untangling where corners are inverted: through discs ([`disc`]), then the
/// variational untangling in charts, then in tangent planes for what is left, and so on
/// while a pass removes inverted corners (at most [`FOLDOVER_PASSES`] passes). Each way
/// moves vertices the others cannot: the discs undo a whole region's tangle at once
/// where its surface is a disc and its rim a simple polygon in it; the charts where the
/// surface under a region is a disc, exactly; the tangent planes anywhere,
/// approximately. `count` is [`inverted_corners`] now; the same after is returned.
fn foldover_passes(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    rounds: u32,
    mut count: (usize, f64),
) -> (usize, f64) {
    for _ in 0..FOLDOVER_PASSES {
        if count.0 == 0 {
            break;
        }
        let before = count.0;
        disc::untangle_through_discs(quad, surface, slides, stars, rounds);
        foldover::untangle_in_charts(quad, surface, slides, stars, rounds);
        count = inverted_corners(quad, surface);
        if count.0 > 0 {
            foldover::untangle(quad, surface, slides, stars, rounds);
            count = inverted_corners(quad, surface);
        }
        if count.0 >= before {
            break;
        }
    }
    count
}

/// How many quad corners are inverted (scaled Jacobian ≤ 0), and the smallest scaled
/// Jacobian.
fn inverted_corners(quad: &QuadMesh, surface: &TriMesh) -> (usize, f64) {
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

/// The quads around every vertex, as compressed rows.
pub(super) struct Stars {
    start: Vec<usize>,
    star: Vec<u32>,
}

impl Stars {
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

/// Unguarded tangential smoothing: every vertex of `vertices` to the centroid of its
/// quads' centroids (in its tangent plane, then onto the surface), whatever that does to
/// its corners.
fn smooth_free(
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
fn smooth(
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
