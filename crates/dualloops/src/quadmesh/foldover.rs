//! Variational untangling of the corners that the local untangling leaves inverted,
//! after Garanzha, Kaporin, Kudryavtseva, Protais, Ray and Sokolov, "Foldover-free maps
//! in 50 lines of code" (SIGGRAPH 2021).
//!
//! The local untangling (module `untangle`) never lets the worst corner get worse, so it
//! is stuck where a fold can only be undone by many vertices moving together: a long
//! sliver patch whose two sides were placed on top of each other. Here every vertex
//! near the inverted corners moves at once, to a minimum of an energy that is finite for
//! inverted corners too. Each quad corner is a triangle (the corner vertex and its two
//! neighbours) compared with a right isosceles one whose legs are the quad's mean edge
//! length (so that long and short quads weigh alike); with J the 2×2 map between them
//! (in the quad's tangent plane) and D = det J,
//!
//! E = Σ ((1 − θ) tr(JᵀJ) + θ (D² + 1)) / χ(D, ε),  χ(D, ε) = (D + √(ε² + D²)) / 2.
//!
//! χ is positive for every D and tends to max(D, 0) as ε → 0, so for large ε the energy
//! is smooth across folds and its minimum has them opened, and as ε shrinks it becomes a
//! barrier that keeps them open while the corners become square. ε follows the paper's
//! rule from the least D and the energy's decrease in each round. Each round minimises E
//! by L-BFGS (`argmin`).
//!
//! Two ways to move the vertices:
//! - In a chart ([`untangle_in_charts`], first): each connected region of moving
//!   vertices moves in a flattening of the surface under it ([`Chart`]: least squares
//!   conformal, so that corners keep their angles), where E is exact, and is mapped back
//!   onto the surface exactly. Where a region's surface is no disc (it reaches round a
//!   handle or round a part thinner than its quads), it is halved (up to 3 times), and
//!   the regions around the corners still inverted are tried again with fewer rings (8,
//!   then 4, then 2). A region stops after 10 rounds without a better result.
//! - In tangent planes ([`untangle`], for what is left): the vertices move in fixed
//!   tangent directions (their tangent plane, or their feature line) and are projected
//!   back onto the surface. The tangent planes model the surface only near each vertex,
//!   so a round's moves are capped and its minimum is approached, not reached.
//!
//! A quad corner's D > 0 is the same test as its scaled Jacobian > 0 when measured about
//! the quad's normal; in a chart it is the test in the flattening. The result is kept
//! only if it has fewer inverted corners by the true measure ([`QuadMesh::corners`])
//! than before.
//!
//! The two ways alternate ([`super::relax`]), since each opens folds the other cannot.
//!
//! Limits: on elk 33 of 217 inverted corners are left, on botijo 97 of 662 (with the
//! untangling through discs, module `disc`, before each pass). They are in
//! patches that are degenerate in the layout itself (opposite sides of very different
//! lengths), whose regions cannot be opened with their outer ring fixed, and in quads
//! bent round thin parts, which are open in the flattening but not as measured about
//! the quad's normal in space.

use argmin::core::{CostFunction, Error, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::cell::RefCell;
use std::collections::HashMap;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::QuadMesh;
use super::chart::Chart;
use super::relax::{Stars, inverted_among};
use super::slide::Slides;
use super::untangle::quad_normal;
use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

/// How many rings of quads around the inverted corners move (the rest stay fixed).
const RINGS: usize = 8;

/// The most L-BFGS iterations per round.
const ITERATIONS: u64 = 10;

/// A region's rounds in a chart stop after this many without a better result.
const PATIENCE: u32 = 10;

/// How many times a region whose surface is no disc is halved, at most.
const SPLITS: u32 = 3;

/// How far a chart reaches around each vertex, in lengths of the longest edge of its
/// quads: room to move in.
const REACH: f64 = 1.0;

/// The most L-BFGS iterations per round in a chart (where moves need no cap).
const CHART_ITERATIONS: u64 = 100;

/// L-BFGS's memory: how many past steps shape its model of the Hessian.
const MEMORY: usize = 7;

/// How far (in mean edge lengths) a vertex may move in one round.
const STEP: f64 = 0.5;

/// The weight θ of the area term against the shape term.
const THETA: f64 = 1.0 / 128.0;

/// Moves the vertices near inverted corners (within [`RINGS`] rings of quads) to where
/// the energy of the module comment is least, in at most `rounds` rounds (a
/// minimisation at one ε, then a projection onto the surface); whether that left fewer
/// inverted corners (otherwise nothing moves).
pub(super) fn untangle(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    rounds: u32,
) -> bool {
    let nv = quad.positions.len();
    let Some(ring) = rings(quad, surface, stars, RINGS) else {
        return false;
    };
    // The outermost ring stays fixed, so the region meets the rest of the mesh as it is.
    let movable: Vec<bool> = (0..nv)
        .map(|v| ring[v] < RINGS && slides.freedom(v) > 0)
        .collect();
    let elements: Vec<u32> = (0..quad.quads.len() as u32)
        .filter(|&k| quad.quads[k as usize].iter().any(|&v| movable[v as usize]))
        .collect();
    let mut local = vec![u32::MAX; nv];
    let mut vertices: Vec<u32> = Vec::new();
    for &k in &elements {
        for &v in &quad.quads[k as usize] {
            if local[v as usize] == u32::MAX {
                local[v as usize] = vertices.len() as u32;
                vertices.push(v);
            }
        }
    }
    // Each quad's reference corner has the quad's mean edge length (at least a tenth of
    // the region's), so that long and short quads weigh alike.
    let mean_edge = |k: u32| {
        let q = quad.quads[k as usize];
        (0..4)
            .map(|i| {
                quad.positions[q[i] as usize].distance(quad.positions[q[(i + 1) % 4] as usize])
            })
            .sum::<f64>()
            / 4.0
    };
    let sizes: Vec<f64> = elements.iter().map(|&k| mean_edge(k)).collect();
    let h = sizes.iter().sum::<f64>() / sizes.len().max(1) as f64;
    if h <= 0.0 || !h.is_finite() {
        return false;
    }
    let region = Region {
        sizes: sizes.iter().map(|&s| s.max(0.1 * h)).collect(),
        elements,
        vertices,
        movable,
        local,
    };
    let Region {
        elements, vertices, ..
    } = &region;
    let count =
        |quad: &QuadMesh| inverted_among(quad, surface, elements.iter().map(|&k| k as usize));
    let start = count(quad);
    let saved = (quad.positions.clone(), quad.anchors.clone());
    let mut best = (start, saved.clone());
    let mut eps: Option<f64> = None;
    for _ in 0..rounds {
        let mut problem = Corners::new(quad, surface, slides, &region);
        if problem.n_params == 0 {
            break;
        }
        let d_min = problem.least_det();
        let e = *eps.get_or_insert_with(|| (1e-12 + 0.04 * d_min.min(0.0).powi(2)).sqrt());
        problem.eps = e;
        let e_before = problem.energy(&vec![0.0; problem.n_params], None);
        let Some(mut x) = problem.minimise(ITERATIONS) else {
            break;
        };
        // The tangent planes are a model of the surface only near the vertices: no
        // vertex goes further than STEP mean edge lengths per round.
        let longest = problem.longest_move(&x);
        if longest > STEP * h {
            let t = STEP * h / longest;
            x.iter_mut().for_each(|xi| *xi *= t);
        }
        let e_after = problem.energy(&x, None);
        // Onto the surface, from where each vertex was at the round's start.
        let moved = problem.positions(&x);
        for (l, &v) in vertices.iter().enumerate() {
            let v = v as usize;
            if problem.offset[l].1 == 0 {
                continue;
            }
            let (p, anchor) = (quad.positions[v], quad.anchors[v]);
            let (to, to_anchor) = slides.project(surface, v, p, anchor, moved[l]);
            quad.positions[v] = to;
            quad.anchors[v] = to_anchor;
        }
        let now = count(quad);
        if better(now, best.0) {
            best = (now, (quad.positions.clone(), quad.anchors.clone()));
        }
        let d_min = problem.least_det_at(&x);
        eps = Some(next_eps(e, d_min, e_before, e_after));
        if now.0 == 0 && d_min > 0.0 && (e_before - e_after).abs() <= 1e-4 * e_after.abs() {
            break;
        }
    }
    let improved = better(best.0, start);
    let (positions, anchors) = if improved { best.1 } else { saved };
    quad.positions = positions;
    quad.anchors = anchors;
    improved
}

/// Like [`untangle`], but each connected region of moving vertices moves in a chart of
/// the surface under it ([`Chart`]), where the energy is exact and the result lies on
/// the surface without a projection. Where a region's surface is no disc, its halves
/// are tried ([`untangle_region_or_parts`]), and then the regions of fewer rings around
/// the corners still inverted (the rest is left for [`untangle`]). Only free vertices
/// move (those on feature lines stay). Each
/// region's result is kept only if it has fewer inverted corners by the true measure
/// (or as many, with a better worst one). Returns whether any region was kept.
pub(super) fn untangle_in_charts(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    rounds: u32,
) -> bool {
    // Where a region's surface is no disc (it reaches round a handle, or a part of the
    // shape thinner than its quads), smaller regions around the corners still inverted.
    around_inverted(
        quad,
        surface,
        stars,
        &[RINGS, RINGS / 2, RINGS / 4],
        |v| slides.freedom(v) == 2,
        |quad, movable, elements| {
            untangle_region_or_parts(quad, surface, movable, elements, rounds, SPLITS)
        },
    )
}

/// A vertex with its position and anchor triangle.
type Placed = (u32, DVec3, u32);

/// For each of `depths` in turn, the regions of the vertices within that many rings of
/// quads around the corners inverted now ([`rings`]) that `free` lets move, each handed
/// to `each` with the vertices that may move and its quads ([`regions`]). Returns
/// whether `each` returned true for any.
///
/// The regions of one depth are untangled in parallel, each in a copy of the mesh, and
/// their vertices copied back in order. That gives what one after the other would: a
/// region's moving vertices are in its quads only (quads that share one are joined), so
/// no other region reads them, and `each` may write only its region's vertices, the
/// fixed ones unchanged.
pub(super) fn around_inverted(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    stars: &Stars,
    depths: &[usize],
    free: impl Fn(usize) -> bool,
    each: impl Fn(&mut QuadMesh, &[bool], &[u32]) -> bool + Sync,
) -> bool {
    let nv = quad.positions.len();
    let mut kept = false;
    for &depth in depths {
        let Some(ring) = rings(quad, surface, stars, depth) else {
            break;
        };
        let movable: Vec<bool> = (0..nv).map(|v| ring[v] < depth && free(v)).collect();
        let start: &QuadMesh = quad;
        // A copy per worker serves all its regions: each region writes only vertices
        // that no other region reads.
        let results: Vec<(bool, Vec<Placed>)> = regions(start, &movable)
            .par_iter()
            .map_init(
                || start.clone(),
                |copy, elements| {
                    let changed = each(copy, &movable, elements);
                    let vertices = elements
                        .iter()
                        .flat_map(|&k| copy.quads[k as usize])
                        .map(|v| (v, copy.positions[v as usize], copy.anchors[v as usize]))
                        .collect();
                    (changed, vertices)
                },
            )
            .collect();
        for (changed, vertices) in results {
            kept |= changed;
            for (v, p, f) in vertices {
                quad.positions[v as usize] = p;
                quad.anchors[v as usize] = f;
            }
        }
    }
    kept
}

/// The quads of each region of `movable` vertices joined through their quads: the quads
/// with a vertex in the region.
fn regions(quad: &QuadMesh, movable: &[bool]) -> Vec<Vec<u32>> {
    let mut joined = UnionFind::new(quad.positions.len());
    for q in &quad.quads {
        let mut moving = q.iter().filter(|&&v| movable[v as usize]);
        if let Some(&first) = moving.next() {
            for &v in moving {
                joined.union(first, v);
            }
        }
    }
    let mut regions: Vec<Vec<u32>> = Vec::new();
    let mut region_of: HashMap<u32, usize> = HashMap::new();
    for k in 0..quad.quads.len() as u32 {
        let q = quad.quads[k as usize];
        if let Some(&v) = q.iter().find(|&&v| movable[v as usize]) {
            let root = joined.find(v);
            let r = *region_of.entry(root).or_insert_with(|| {
                regions.push(Vec::new());
                regions.len() - 1
            });
            regions[r].push(k);
        }
    }
    regions
}

/// [`untangle_region_in_chart`], or where the surface under the region is no disc (a
/// region round a thin part of the shape), its two halves in turn, each with the other
/// fixed (at most `splits` times halved). The halves are the region's moving vertices
/// nearer to and further from its first one, in quad rings: of a region round a tube,
/// two arcs.
fn untangle_region_or_parts(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    movable: &[bool],
    elements: &[u32],
    rounds: u32,
    splits: u32,
) -> bool {
    if let Some(kept) = untangle_region_in_chart(quad, surface, movable, elements, rounds) {
        return kept;
    }
    if splits == 0 {
        return false;
    }
    // Quad rings from the region's first moving vertex.
    let mut near: HashMap<u32, Vec<u32>> = HashMap::new();
    for &k in elements {
        let q = quad.quads[k as usize];
        for &v in &q {
            near.entry(v)
                .or_default()
                .extend(q.iter().filter(|&&w| w != v));
        }
    }
    let Some(start) = elements
        .iter()
        .flat_map(|&k| quad.quads[k as usize])
        .filter(|&v| movable[v as usize])
        .min()
    else {
        return false;
    };
    let mut distance: HashMap<u32, usize> = HashMap::from([(start, 0)]);
    let mut order = vec![start];
    let mut i = 0;
    while i < order.len() {
        let v = order[i];
        i += 1;
        let d = distance[&v];
        for &w in near.get(&v).map_or(&[][..], |n| n.as_slice()) {
            if movable[w as usize] && !distance.contains_key(&w) {
                distance.insert(w, d + 1);
                order.push(w);
            }
        }
    }
    if order.len() < 2 {
        return false;
    }
    let median = distance[&order[order.len() / 2]];
    let mut kept = false;
    for nearer in [true, false] {
        let mut half = vec![false; movable.len()];
        for (&v, &d) in &distance {
            half[v as usize] = (d < median) == nearer;
        }
        let part: Vec<u32> = elements
            .iter()
            .copied()
            .filter(|&k| quad.quads[k as usize].iter().any(|&v| half[v as usize]))
            .collect();
        kept |= untangle_region_or_parts(quad, surface, &half, &part, rounds, splits - 1);
    }
    kept
}

/// [`untangle_in_charts`] for one region: its quads `elements`, whose `movable` vertices
/// move. Whether that was kept; None if the surface under the region is no disc.
pub(super) fn untangle_region_in_chart(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    movable: &[bool],
    elements: &[u32],
    rounds: u32,
) -> Option<bool> {
    let RegionChart {
        vertices,
        local,
        seeds,
        chart,
        uv,
    } = RegionChart::new(quad, surface, elements)?;
    let edge =
        |q: [u32; 4], i: usize, p: &dyn Fn(u32) -> DVec3| p(q[i]).distance(p(q[(i + 1) % 4]));
    let flat = |l: u32| uv[l as usize].extend(0.0);
    let quads: Vec<[u32; 4]> = elements
        .iter()
        .map(|&k| quad.quads[k as usize].map(|v| local[&v]))
        .collect();
    let sizes: Vec<f64> = quads
        .iter()
        .map(|&q| (0..4).map(|i| edge(q, i, &flat)).sum::<f64>() / 4.0)
        .collect();
    let h = sizes.iter().sum::<f64>() / sizes.len().max(1) as f64;
    if h <= 0.0 || !h.is_finite() {
        return Some(false);
    }
    let mut n_params = 0;
    let offset = vertices
        .iter()
        .map(|&v| {
            let o = n_params;
            let n = if movable[v as usize] { 2 } else { 0 };
            n_params += n;
            (o, n, [DVec3::X, DVec3::Y])
        })
        .collect();
    let mut problem = Corners {
        base: (0..vertices.len() as u32).map(flat).collect(),
        offset,
        quads: quads
            .iter()
            .zip(&sizes)
            .map(|(&q, &size)| (q, DVec3::Z, 1.0 / size.max(0.1 * h).powi(2)))
            .collect(),
        n_params,
        eps: 1.0,
    };
    let inverse = chart.inverse(surface);
    let count =
        |quad: &QuadMesh| inverted_among(quad, surface, elements.iter().map(|&k| k as usize));
    let start = count(quad);
    let saved: Vec<(DVec3, u32)> = seeds.iter().map(|&(p, f, _)| (p, f)).collect();
    let mut best = (start, saved.clone());
    let mut eps = (1e-12 + 0.04 * problem.least_det().min(0.0).powi(2)).sqrt();
    let mut since_best = 0;
    for _ in 0..rounds {
        problem.eps = eps;
        let e_before = problem.energy(&vec![0.0; problem.n_params], None);
        let Some(mut x) = problem.minimise(CHART_ITERATIONS) else {
            break;
        };
        // Back onto the surface. Every vertex must stay in the chart: where one would
        // leave it, the step is shortened.
        let mut placed = None;
        for _ in 0..8 {
            // The vertices that do not move keep their places exactly.
            placed = problem
                .positions(&x)
                .iter()
                .zip(vertices.iter().zip(&saved))
                .map(|(p, (&v, &kept))| {
                    if movable[v as usize] {
                        inverse.locate_within(p.truncate())
                    } else {
                        Some(kept)
                    }
                })
                .collect::<Option<Vec<(DVec3, u32)>>>();
            if placed.is_some() {
                break;
            }
            x.iter_mut().for_each(|xi| *xi *= 0.5);
        }
        let Some(placed) = placed else {
            break;
        };
        let e_after = problem.energy(&x, None);
        let d_min = problem.least_det_at(&x);
        problem.base = problem.positions(&x);
        for (&v, &(p, f)) in vertices.iter().zip(&placed) {
            quad.positions[v as usize] = p;
            quad.anchors[v as usize] = f;
        }
        let now = count(quad);
        if better(now, best.0) {
            best = (now, placed);
            since_best = 0;
        } else {
            since_best += 1;
        }
        let converged = (e_before - e_after).abs() <= 1e-6 * e_after.abs();
        eps = next_eps(eps, d_min, e_before, e_after);
        if (d_min > 0.0 && converged) || since_best >= PATIENCE {
            break;
        }
    }
    let improved = better(best.0, start);
    let chosen = if improved { best.1 } else { saved };
    for (&v, &(p, f)) in vertices.iter().zip(&chosen) {
        quad.positions[v as usize] = p;
        quad.anchors[v as usize] = f;
    }
    Some(improved)
}

/// A region of quads and the chart of the surface under it.
pub(super) struct RegionChart {
    /// The region's vertices (those of its quads), in the order first met.
    pub(super) vertices: Vec<u32>,
    /// Each vertex's index in `vertices`.
    pub(super) local: HashMap<u32, u32>,
    /// Per vertex: its position, its anchor, and how far the chart reaches around it.
    pub(super) seeds: Vec<(DVec3, u32, f64)>,
    /// The chart of the surface around every vertex.
    pub(super) chart: Chart,
    /// Each vertex's place in the chart.
    pub(super) uv: Vec<DVec2>,
}

impl RegionChart {
    /// The chart under the quads `elements`, reaching [`REACH`] times the longest edge
    /// of its quads around each vertex (room to move in); None where that is no disc.
    pub(super) fn new(quad: &QuadMesh, surface: &TriMesh, elements: &[u32]) -> Option<Self> {
        let mut local: HashMap<u32, u32> = HashMap::new();
        let mut vertices: Vec<u32> = Vec::new();
        for &k in elements {
            for &v in &quad.quads[k as usize] {
                local.entry(v).or_insert_with(|| {
                    vertices.push(v);
                    vertices.len() as u32 - 1
                });
            }
        }
        let mut reach = vec![0.0f64; vertices.len()];
        for &k in elements {
            let q = quad.quads[k as usize];
            let at = |i: usize| quad.positions[q[i] as usize];
            let longest = (0..4)
                .map(|i| at(i).distance(at((i + 1) % 4)))
                .fold(0.0, f64::max);
            for v in q {
                let r = &mut reach[local[&v] as usize];
                *r = r.max(REACH * longest);
            }
        }
        let seeds: Vec<(DVec3, u32, f64)> = vertices
            .iter()
            .zip(&reach)
            .map(|(&v, &r)| (quad.positions[v as usize], quad.anchors[v as usize], r))
            .collect();
        let chart = Chart::around(surface, &seeds)?;
        let uv = seeds
            .iter()
            .map(|&(p, f, _)| chart.to_uv(surface, p, f))
            .collect::<Option<Vec<DVec2>>>()?;
        Some(RegionChart {
            vertices,
            local,
            seeds,
            chart,
            uv,
        })
    }
}

/// Whether `a` is better than `b`, both (inverted corners, least scaled Jacobian):
/// fewer inverted corners, or as many and a better worst one.
pub(crate) fn better(a: (usize, f64), b: (usize, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 > b.1)
}

/// Per quad vertex, in how many rings of quads around the inverted corners it lies (0
/// for the inverted corners' quads' vertices, up to `depth`; `usize::MAX` further out);
/// None if no corner is inverted.
pub(super) fn rings(
    quad: &QuadMesh,
    surface: &TriMesh,
    stars: &Stars,
    depth: usize,
) -> Option<Vec<usize>> {
    let nv = quad.positions.len();
    let mut ring = vec![usize::MAX; nv];
    let mut front: Vec<u32> = Vec::new();
    for k in 0..quad.quads.len() {
        if quad.jacobians(surface, k).iter().any(|&j| j <= 0.0) {
            for &v in &quad.quads[k] {
                if ring[v as usize] == usize::MAX {
                    ring[v as usize] = 0;
                    front.push(v);
                }
            }
        }
    }
    if front.is_empty() {
        return None;
    }
    for r in 1..=depth {
        let mut next = Vec::new();
        for &v in &front {
            for &k in stars.of(v as usize) {
                for &w in &quad.quads[k as usize] {
                    if ring[w as usize] == usize::MAX {
                        ring[w as usize] = r;
                        next.push(w);
                    }
                }
            }
        }
        front = next;
    }
    Some(ring)
}

/// The paper's rule for the next ε after a round at `eps` that took the energy from
/// `before` to `after` and left `d_min` the least D: shrink it as fast as the energy went
/// down, but keep χ of the least D above a fraction of what it was. Each round only
/// approaches its minimum (its moves are capped), so while some corner is still folded ε
/// at most halves: a barrier that grows faster than the folds open stalls the line
/// search.
fn next_eps(eps: f64, d_min: f64, before: f64, after: f64) -> f64 {
    let sigma = if before > 0.0 && after.is_finite() {
        (1.0 - after / before).max(0.1)
    } else {
        0.1
    };
    let mu = (1.0 - sigma) * chi(d_min, eps);
    let rule = if d_min < mu {
        2.0 * (mu * (mu - d_min)).sqrt()
    } else {
        1e-10
    };
    if d_min < 0.0 {
        rule.max(0.5 * eps)
    } else {
        rule
    }
}

/// χ(D, ε) = (D + √(ε² + D²)) / 2, written without cancellation for D < 0.
fn chi(d: f64, eps: f64) -> f64 {
    let s = (eps * eps + d * d).sqrt();
    if d >= 0.0 {
        0.5 * (d + s)
    } else {
        0.5 * eps * eps / (s - d)
    }
}

/// dχ/dD = (1 + D / √(ε² + D²)) / 2, without cancellation for D < 0.
fn chi_slope(d: f64, eps: f64) -> f64 {
    let s = (eps * eps + d * d).sqrt();
    if s == 0.0 {
        return 0.5;
    }
    if d >= 0.0 {
        0.5 * (1.0 + d / s)
    } else {
        0.5 * eps * eps / (s * (s - d))
    }
}

/// The vertices that move and the quads around them.
struct Region {
    /// The quads with a vertex that moves.
    elements: Vec<u32>,
    /// Per element, the legs of its reference corner.
    sizes: Vec<f64>,
    /// The elements' vertices.
    vertices: Vec<u32>,
    /// Per vertex of the quad mesh, whether it moves.
    movable: Vec<bool>,
    /// Per vertex of the quad mesh, its index in `vertices` (or `u32::MAX`).
    local: Vec<u32>,
}

/// The energy of one round: the region's quads in their tangent planes, the movable
/// vertices displaced along fixed directions by the parameters.
struct Corners {
    /// Positions of the region's vertices at the round's start.
    base: Vec<DVec3>,
    /// Per vertex: its first parameter, how many it has (0, 1 or 2), its directions.
    offset: Vec<(usize, usize, [DVec3; 2])>,
    /// The quads, in local vertex indices, with the unit normal their corners are
    /// measured about (turned to face the surface) and 1 / h², h the legs of their
    /// reference corner.
    quads: Vec<([u32; 4], DVec3, f64)>,
    n_params: usize,
    eps: f64,
}

impl Corners {
    fn new(quad: &QuadMesh, surface: &TriMesh, slides: &Slides, region: &Region) -> Corners {
        let Region {
            elements,
            sizes,
            vertices,
            movable,
            local,
        } = region;
        let mut offset = Vec::with_capacity(vertices.len());
        let mut n_params = 0;
        for &v in vertices {
            let v = v as usize;
            let dirs = slides.directions(surface, v, quad.positions[v], quad.anchors[v]);
            let n = if movable[v] {
                dirs.iter().filter(|d| **d != DVec3::ZERO).count()
            } else {
                0
            };
            offset.push((n_params, n, dirs));
            n_params += n;
        }
        let quads = elements
            .iter()
            .zip(sizes)
            .map(|(&k, &size)| {
                let q = quad.quads[k as usize];
                let outward = quad
                    .anchor_normal_sum(surface, k as usize)
                    .normalize_or_zero();
                let facing = quad_normal(quad, surface, k as usize);
                // Folded quads' diagonals may face anywhere: the surface decides.
                let normal = if facing.dot(outward) > 0.5 {
                    facing
                } else {
                    outward
                };
                (q.map(|v| local[v as usize]), normal, 1.0 / (size * size))
            })
            .collect();
        Corners {
            base: vertices
                .iter()
                .map(|&v| quad.positions[v as usize])
                .collect(),
            offset,
            quads,
            n_params,
            eps: 1.0,
        }
    }

    /// The parameters where L-BFGS, started at zero (the round's start), got the energy
    /// least in at most `iterations` iterations; None if it failed.
    fn minimise(&self, iterations: u64) -> Option<Vec<f64>> {
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), MEMORY);
        let problem = Cached {
            corners: self,
            last: RefCell::new(None),
        };
        let result = Executor::new(problem, solver)
            .configure(|state| state.param(vec![0.0; self.n_params]).max_iters(iterations))
            .run()
            .ok()?;
        result.state().get_best_param().cloned()
    }

    /// The vertices' positions for parameters `x`.
    fn positions(&self, x: &[f64]) -> Vec<DVec3> {
        self.base
            .iter()
            .zip(&self.offset)
            .map(|(&p, &(o, n, d))| match n {
                0 => p,
                1 => p + x[o] * d[0],
                _ => p + x[o] * d[0] + x[o + 1] * d[1],
            })
            .collect()
    }

    /// Every corner at positions `p`, through `f(quad, corner, a, b, D, normal, 1 / h²)`
    /// with `a` and `b` its edge vectors.
    fn each_corner(
        &self,
        p: &[DVec3],
        mut f: impl FnMut([u32; 4], usize, DVec3, DVec3, f64, DVec3, f64),
    ) {
        for &(q, n, s) in &self.quads {
            for i in 0..4 {
                let p0 = p[q[i] as usize];
                let a = p[q[(i + 1) % 4] as usize] - p0;
                let b = p[q[(i + 3) % 4] as usize] - p0;
                f(q, i, a, b, a.cross(b).dot(n) * s, n, s);
            }
        }
    }

    /// The longest displacement of a vertex at parameters `x`.
    fn longest_move(&self, x: &[f64]) -> f64 {
        self.positions(x)
            .iter()
            .zip(&self.base)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    }

    fn least_det_at(&self, x: &[f64]) -> f64 {
        let p = self.positions(x);
        let mut min = f64::INFINITY;
        self.each_corner(&p, |_, _, _, _, d, _, _| min = min.min(d));
        min
    }

    fn least_det(&self) -> f64 {
        self.least_det_at(&vec![0.0; self.n_params])
    }

    /// The energy at `x`, and its gradient into `grad` if given.
    fn energy(&self, x: &[f64], mut grad: Option<&mut Vec<f64>>) -> f64 {
        let p = self.positions(x);
        let mut gp = grad.as_ref().map(|_| vec![DVec3::ZERO; p.len()]);
        let eps = self.eps;
        let mut total = 0.0;
        self.each_corner(&p, |q, i, a, b, d, n, s| {
            let (at, bt) = (a - n * n.dot(a), b - n * n.dot(b));
            let tr = (at.length_squared() + bt.length_squared()) * s;
            let c = chi(d, eps);
            let num = (1.0 - THETA) * tr + THETA * (d * d + 1.0);
            total += num / c;
            if let Some(gp) = gp.as_mut() {
                let de_dd = (2.0 * THETA * d * c - num * chi_slope(d, eps)) / (c * c);
                let de_dtr = (1.0 - THETA) / c;
                let ga = de_dd * s * b.cross(n) + de_dtr * 2.0 * s * at;
                let gb = de_dd * s * n.cross(a) + de_dtr * 2.0 * s * bt;
                gp[q[(i + 1) % 4] as usize] += ga;
                gp[q[(i + 3) % 4] as usize] += gb;
                gp[q[i] as usize] -= ga + gb;
            }
        });
        if let (Some(grad), Some(gp)) = (grad.as_mut(), gp) {
            grad.clear();
            grad.resize(self.n_params, 0.0);
            for (&(o, n, d), g) in self.offset.iter().zip(&gp) {
                for j in 0..n {
                    grad[o + j] = d[j].dot(*g);
                }
            }
        }
        total
    }
}

/// The energy of [`Corners`] for L-BFGS, remembering the gradient of the last point
/// whose cost it gave: the line search asks for the cost and then the gradient at every
/// point it tries, and one pass over the corners yields both. (The cost is the same
/// with or without the gradient, to the bit, so nothing else changes.)
struct Cached<'a> {
    corners: &'a Corners,
    last: RefCell<Option<(Vec<f64>, Vec<f64>)>>,
}

impl CostFunction for Cached<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, Error> {
        let mut g = Vec::new();
        let e = self.corners.energy(x, Some(&mut g));
        *self.last.borrow_mut() = Some((x.clone(), g));
        Ok(e)
    }
}

impl Gradient for Cached<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, x: &Self::Param) -> Result<Vec<f64>, Error> {
        if let Some((at, g)) = self.last.borrow().as_ref()
            && at == x
        {
            return Ok(g.clone());
        }
        let mut g = Vec::new();
        self.corners.energy(x, Some(&mut g));
        Ok(g)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// χ and its slope, written without cancellation, agree with the plain formula and
    /// with a central difference.
    #[test]
    fn chi_is_stable_and_its_slope_is_right() {
        for &eps in &[1e-6, 1e-2, 1.0] {
            for &d in &[-3.0f64, -0.5, -1e-3, 0.0, 1e-3, 0.5, 3.0] {
                let plain = 0.5 * (d + (eps * eps + d * d).sqrt());
                assert!((chi(d, eps) - plain).abs() <= 1e-12 * (1.0 + plain.abs()));
                assert!(chi(d, eps) > 0.0);
                let h = 1e-6 * (1.0 + d.abs());
                let numeric = (chi(d + h, eps) - chi(d - h, eps)) / (2.0 * h);
                assert!(
                    (chi_slope(d, eps) - numeric).abs() <= 1e-5 * (1.0 + numeric.abs()),
                    "eps {eps} d {d}: {} vs {numeric}",
                    chi_slope(d, eps)
                );
            }
        }
        // Far into a fold the plain formula cancels to zero; ours stays positive.
        assert!(chi(-1.0, 1e-10) > 0.0);
    }

    /// The energy's gradient matches central differences on a folded 3 × 3 grid of
    /// vertices (4 quads, one corner pulled across its neighbours), the middle row free
    /// in the plane, one vertex on a line, the rest fixed.
    #[test]
    fn gradient_matches_central_differences() {
        let mut base = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                base.push(DVec3::new(i as f64, j as f64, 0.1 * (i * j) as f64));
            }
        }
        base[4] = DVec3::new(2.3, 1.6, 0.2); // the centre, past the far corner: folded
        let (ex, ey) = (DVec3::X, DVec3::Y);
        let mut offset = Vec::new();
        let mut n_params = 0;
        for v in 0..9 {
            let n = match v {
                3..=5 => 2,
                7 => 1,
                _ => 0,
            };
            offset.push((n_params, n, [ex, (ey + 0.3 * DVec3::Z).normalize()]));
            n_params += n;
        }
        let quads = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]]
            .map(|q| (q, DVec3::new(0.1, -0.2, 1.0).normalize(), 1.0 / 1.1))
            .to_vec();
        for &eps in &[1.0, 1e-2] {
            let problem = Corners {
                base: base.clone(),
                offset: offset.clone(),
                quads: quads.clone(),
                n_params,
                eps,
            };
            assert!(problem.least_det() < 0.0, "the grid is folded");
            let x: Vec<f64> = (0..n_params).map(|i| 0.05 * (i as f64 - 3.0)).collect();
            let mut grad = Vec::new();
            problem.energy(&x, Some(&mut grad));
            assert_eq!(grad.len(), n_params);
            for i in 0..n_params {
                let h = 1e-6;
                let (mut up, mut down) = (x.clone(), x.clone());
                up[i] += h;
                down[i] -= h;
                let numeric = (problem.energy(&up, None) - problem.energy(&down, None)) / (2.0 * h);
                assert!(
                    (grad[i] - numeric).abs() <= 1e-5 * (1.0 + numeric.abs()),
                    "eps {eps}, parameter {i}: {} vs {numeric}",
                    grad[i]
                );
            }
        }
    }

    /// A quad mesh of `quads` on `surface`, its points moved onto the surface near their
    /// `anchors`, with every vertex free but those of `fixed`.
    fn placed_on(
        surface: &TriMesh,
        positions: Vec<DVec3>,
        anchors: Vec<u32>,
        quads: Vec<[u32; 4]>,
        fixed: &[usize],
    ) -> (QuadMesh, Slides) {
        use super::super::slide::Slide;
        use crate::features::Features;
        let mut quad = QuadMesh::bare(positions, anchors, quads);
        for v in 0..quad.positions.len() {
            let (p, f) = super::super::relax::closest_point_near(
                surface,
                quad.anchors[v],
                quad.positions[v],
            );
            quad.positions[v] = p;
            quad.anchors[v] = f;
        }
        let mut slides = Slides::free(quad.positions.len(), surface, &Features::none(surface), &[]);
        for &v in fixed {
            slides.set(v, Slide::Fixed);
        }
        (quad, slides)
    }

    /// A 7 × 7 grid of quads on a square bent by `bend` (z = bend · x²), the grid's
    /// rim fixed and its middle 3 × 3 vertices turned half a turn about the centre (a
    /// tangle of inverted corners): the surface, the quads, their slides and the rim.
    pub(in super::super) fn twisted_grid(bend: f64) -> (TriMesh, QuadMesh, Slides, Vec<usize>) {
        let n = 7u32;
        let lift = |x: f64, y: f64| DVec3::new(x, y, bend * (x - 3.5).powi(2));
        let surface = super::super::grid_surface(n, |i, j| lift(i as f64, j as f64));
        let points: Vec<DVec3> = (0..surface.n_vertices() as u32)
            .map(|v| surface.position(v))
            .collect();
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let quads: Vec<[u32; 4]> = (0..n)
            .flat_map(|j| {
                (0..n).map(move |i| [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)])
            })
            .collect();
        let anchors: Vec<u32> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| 2 * (j.min(n - 1) * n + i.min(n - 1))))
            .collect();
        let mut positions = points;
        for j in 3..=5 {
            for i in 3..=5 {
                let v = at(i, j) as usize;
                let p = positions[v];
                positions[v] = lift(7.0 - p.x + 0.1, 7.0 - p.y + 0.05);
            }
        }
        let rim: Vec<usize> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| (i, j)))
            .filter(|&(i, j)| i == 0 || j == 0 || i == n || j == n)
            .map(|(i, j)| at(i, j) as usize)
            .collect();
        let (quad, slides) = placed_on(&surface, positions, anchors, quads, &rim);
        (surface, quad, slides, rim)
    }

    pub(in super::super) fn inverted(quad: &QuadMesh, surface: &TriMesh) -> usize {
        (0..quad.quads.len())
            .flat_map(|k| quad.corners(surface, k))
            .filter(|c| c.0 <= 0.0)
            .count()
    }

    /// The twisted grid on a flat square: the local untangling leaves corners inverted,
    /// the variational one none, and it does not move the rim.
    #[test]
    fn untangles_a_twisted_grid() {
        let (surface, mut quad, slides, rim) = twisted_grid(0.0);
        assert!(
            inverted(&quad, &surface) >= 8,
            "the twist inverts corners: {}",
            inverted(&quad, &surface)
        );
        let before = quad.positions.clone();
        let stars = Stars::new(&quad);
        // The case this module is for: the local untangling alone is stuck.
        let mut local = quad.clone();
        super::super::untangle::untangle(&mut local, &surface, &slides, &stars, 200);
        assert!(inverted(&local, &surface) > 0);
        assert!(untangle(&mut quad, &surface, &slides, &stars, 40));
        assert_eq!(inverted(&quad, &surface), 0);
        for &v in &rim {
            assert_eq!(quad.positions[v], before[v]);
        }
    }

    /// Asserts that the vertices `fixed` are where `before` has them and that every
    /// vertex lies on the surface (within 1e-9 of it near its anchor).
    pub(in super::super) fn assert_kept_and_on_surface(
        quad: &QuadMesh,
        surface: &TriMesh,
        fixed: &[usize],
        before: &[DVec3],
    ) {
        for &v in fixed {
            assert_eq!(quad.positions[v], before[v], "fixed vertex {v} moved");
        }
        for (p, &f) in quad.positions.iter().zip(&quad.anchors) {
            let (q, _) = super::super::relax::closest_point_near(surface, f, *p);
            assert!(q.distance(*p) < 1e-9, "{p} is off the surface");
        }
    }

    /// The twisted grid on flat and bent squares: the untangling in a chart leaves no
    /// corner inverted, does not move the rim, and leaves every vertex on the surface
    /// (on its anchor triangle).
    #[test]
    fn untangles_a_twisted_grid_in_a_chart() {
        for bend in [0.0, 0.15] {
            let (surface, mut quad, slides, rim) = twisted_grid(bend);
            assert!(inverted(&quad, &surface) >= 8, "bend {bend}");
            let before = quad.positions.clone();
            let stars = Stars::new(&quad);
            assert!(untangle_in_charts(&mut quad, &surface, &slides, &stars, 40));
            assert_eq!(inverted(&quad, &surface), 0, "bend {bend}");
            assert_kept_and_on_surface(&quad, &surface, &rim, &before);
        }
    }

    /// A grid round an open cylinder, its rims fixed and five vertices of its middle row
    /// mirrored about the middle one: the region of 8 rings around the inverted corners
    /// runs all the way round, so the surface under it is an annulus, no disc. Its halves
    /// are discs, and the untangling in them opens the corners, every vertex staying on
    /// the surface and the rims in place.
    #[test]
    fn untangles_round_a_cylinder_in_halves() {
        let (around, rows) = (16u32, 8u32);
        let step = std::f64::consts::TAU / f64::from(around);
        let point = |t: f64, z: f64| DVec3::new(t.cos(), t.sin(), z);
        let at = |i: u32, j: u32| j * around + i % around;
        let mut points = Vec::new();
        for j in 0..=rows {
            for i in 0..around {
                points.push(point(f64::from(i) * step, f64::from(j) * 0.4));
            }
        }
        let mut triangles = Vec::new();
        let mut quads = Vec::new();
        for j in 0..rows {
            for i in 0..around {
                let [a, b, c, d] = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
                quads.push([a, b, c, d]);
            }
        }
        let surface = TriMesh::new(points.clone(), triangles).expect("a cylinder");
        // Each vertex anchored on a triangle of the cell above it (below, on the top rim).
        let anchor =
            |i: u32, j: u32| 2 * (j.min(rows - 1) * around + i % around) + u32::from(j == rows);
        let mut positions = points;
        let mut anchors: Vec<u32> = (0..=rows)
            .flat_map(|j| (0..around).map(move |i| anchor(i, j)))
            .collect();
        for i in 6..=10 {
            let v = at(i, 4) as usize;
            positions[v] = point(f64::from(16 - i) * step, 1.6);
            anchors[v] = anchor(16 - i, 4);
        }
        let rims: Vec<usize> = (0..around)
            .flat_map(|i| [at(i, 0) as usize, at(i, rows) as usize])
            .collect();
        let (mut quad, slides) = placed_on(&surface, positions, anchors, quads, &rims);
        let before = inverted(&quad, &surface);
        assert!(before >= 8, "the mirror inverts corners: {before}");
        let kept = quad.positions.clone();
        let stars = Stars::new(&quad);
        assert!(untangle_in_charts(&mut quad, &surface, &slides, &stars, 40));
        assert_eq!(inverted(&quad, &surface), 0, "{before} before");
        assert_kept_and_on_surface(&quad, &surface, &rims, &kept);
    }
}
