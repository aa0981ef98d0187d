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
//! - In a chart ([`untangle_in_charts`], first): each connected region of moving vertices
//!   moves in a flattening of the surface under it ([`Chart`](super::chart::Chart): least
//!   squares conformal, so that corners keep their angles), where E is exact, and is mapped
//!   back onto the surface exactly. Where a region's surface is no disc (it reaches round a
//!   handle or round a part thinner than its quads), it is halved (up to 3 times), and the
//!   regions around the corners still inverted are tried again with fewer rings (8, then 4,
//!   then 2). A region stops after 10 rounds without a better result.
//! - In tangent planes ([`untangle_in_tangent_planes`], for what is left): the vertices
//!   move in fixed tangent directions (their tangent plane, or their feature line) and are
//!   projected back onto the surface. The tangent planes model the surface only near each
//!   vertex, so a round's moves are capped and its minimum is approached, not reached.
//!
//! A quad corner's D > 0 is the same test as its scaled Jacobian > 0 when measured about
//! the quad's normal; in a chart it is the test in the flattening. The result is kept
//! only if it has fewer inverted corners by the true measure ([`QuadMesh::corners`])
//! than before.
//!
//! The two ways alternate ([`super::relax`]), since each opens folds the other cannot.
//!
//! Limits: on the shared meshes with long thin parts some inverted corners are left
//! (also with the untangling through discs, module `disc`, before each pass). They are
//! in patches that are degenerate in the layout itself (opposite sides of very different
//! lengths), whose regions cannot be opened with their outer ring fixed, and in quads
//! bent round thin parts, which are open in the flattening but not as measured about
//! the quad's normal in space.
use std::collections::HashMap;

use glam::DVec3;

use super::chart::RegionChart;
use super::energy::{Corners, Region, next_eps};
use super::geometry::Stars;
use super::quality::{better, inverted_among};
use super::region::{around_inverted, rings};
use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// How many rings of quads around the inverted corners move (the rest stay fixed).
const RINGS: usize = 8;

/// The most L-BFGS iterations per round.
const ITERATIONS: u64 = 10;

/// A region's rounds in a chart stop after this many without a better result.
const PATIENCE: u32 = 10;

/// How many times a region whose surface is no disc is halved, at most.
const SPLITS: u32 = 3;

/// The most L-BFGS iterations per round in a chart (where moves need no cap).
const CHART_ITERATIONS: u64 = 100;

/// How far (in mean edge lengths) a vertex may move in one round.
const STEP: f64 = 0.5;

/// Moves the vertices near inverted corners (within [`RINGS`] rings of quads) to where
/// the energy of the module comment is least, in at most `rounds` rounds (a
/// minimisation at one ε, then a projection onto the surface); whether that left fewer
/// inverted corners (otherwise nothing moves).
pub(super) fn untangle_in_tangent_planes(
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

/// Like [`untangle_in_tangent_planes`], but each connected region of moving vertices moves
/// in a chart of the surface under it ([`Chart`](super::chart::Chart)), where the energy is
/// exact and the result lies on the surface without a projection. Where a region's surface
/// is no disc, its halves are tried ([`untangle_region_or_parts`]), and then the regions of
/// fewer rings around the corners still inverted (the rest is left for
/// [`untangle_in_tangent_planes`]). Only free vertices move (those on feature lines stay).
/// Each region's result is kept only if it has fewer inverted corners by the true measure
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{
        assert_kept_and_on_surface, inverted, placed_on, twisted_grid,
    };
    use super::*;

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
        super::super::untangle::untangle_vertex_by_vertex(
            &mut local, &surface, &slides, &stars, 200,
        );
        assert!(inverted(&local, &surface) > 0);
        assert!(untangle_in_tangent_planes(
            &mut quad, &surface, &slides, &stars, 40
        ));
        assert_eq!(inverted(&quad, &surface), 0);
        for &v in &rim {
            assert_eq!(quad.positions[v], before[v]);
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
