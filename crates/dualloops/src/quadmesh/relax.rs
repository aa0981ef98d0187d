//! Relaxation of the quad mesh on the surface: the schedule of tangential smoothing and
//! untangling, every vertex kept on the layout's triangles (anchored to one), the
//! combinatorics never changed.
//!
//! First, global smoothing steps (module `global_smooth`) move all vertices at once
//! towards the least Dirichlet energy of the quads. Then sweeps of local smoothing
//! (module `smooth`) move every vertex in turn (Gauss–Seidel, in index order, so the
//! result does not depend on threads) towards the centroid of its quads' centroids: the
//! first sweeps take every move, the next refuse a move that would bring a quad corner
//! around the vertex below the worse of its current scaled Jacobian and `MIN_JACOBIAN`
//! (module `smooth`). Then the untangling vertex by vertex (module `untangle`) moves the
//! vertices of the corners still bad to where their worst corner is best. Last, where
//! corners are still inverted, the regions around them are embedded afresh through a
//! disc where they can be (module `disc`), and the variational untangling (module
//! `foldover`) moves all vertices around them at once: in a flattening of the surface
//! under them where that is a disc, else in their tangent planes.

use super::geometry::Stars;
use super::quality::{better, inverted_corners};
use super::slide::Slides;
use super::smooth::{smooth, smooth_free};
use super::types::{QuadMesh, QuadMeshOptions};
use super::{disc, foldover, global_smooth, untangle};
use crate::mesh::TriMesh;
use crate::watch::{Progress, Watch};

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
/// to be tried ([`relax`]). It has won where the full recipe left a few; where it left
/// more it lost every time, after many seconds of local steps.
const FEW_INVERTED: usize = 24;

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
///   global steps without the unguarded smoothing, which open nearly flat corners the
///   unguarded smoothing made.
/// - Where only a few corners are left (at most one per 500 quads, and at most
///   [`FEW_INVERTED`]), first the guarded smoothing alone (as many sweeps as both
///   smoothings): on surfaces with sharp creases the unguarded smoothing can pull a
///   region into a configuration the local untangling cannot undo.
///   It goes on to the variational untangling only if its local steps leave fewer
///   inverted corners than the full recipe's did.
/// - Then the global steps without the unguarded smoothing, which on long sliver
///   patches (thin parts) drags grid lines past each other.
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
    let watch = &options.watch;
    let mut passes = 0;
    let mut run = |quad: &mut QuadMesh, recipe: Recipe, bar: usize| {
        passes += 1;
        watch.report(|| Progress {
            what: "relaxation",
            counts: vec![(quad.quads.len(), "quads"), (passes, "passes")],
        });
        quad.positions.clone_from(&placed.0);
        quad.anchors.clone_from(&placed.1);
        quad.refused_moves = 0;
        if recipe.global {
            global_smooth::smooth_global(quad, surface, slides, &stars, options.global_steps);
        }
        smooth_free(quad, surface, slides, &stars, &all, recipe.free_sweeps);
        smooth(quad, surface, slides, &stars, &all, recipe.guarded_sweeps);
        untangle::untangle_vertex_by_vertex(quad, surface, slides, &stars, options.untangle_sweeps);
        // Each round frees more vertices around the corners still bad.
        let mut freed = slides.clone();
        for _ in 0..RELEASE_ROUNDS {
            if watch.is_stopped() {
                break;
            }
            release_and_untangle(quad, surface, &mut freed, &stars, options);
        }
        // What the local moves cannot undo, all the vertices around it at once.
        let local = inverted_corners(quad, surface);
        let result = if options.foldover_rounds > 0 && local.0 < bar && !watch.is_stopped() {
            foldover_passes(
                quad,
                surface,
                &freed,
                &stars,
                options.foldover_rounds,
                local,
                watch,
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
    // local steps left fewer inverted corners than the full recipe's (where they left
    // more, the variational untangling after them never caught up, at great cost).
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
        if watch.is_stopped() {
            break;
        }
        let (result, _) = run(quad, recipe, bar);
        if better(result, best) {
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
    untangle::untangle_vertex_by_vertex(quad, surface, slides, stars, options.untangle_sweeps);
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
    watch: &Watch,
) -> (usize, f64) {
    for _ in 0..FOLDOVER_PASSES {
        if count.0 == 0 || watch.is_stopped() {
            break;
        }
        let before = count.0;
        disc::untangle_through_discs(quad, surface, slides, stars, rounds);
        foldover::untangle_in_charts(quad, surface, slides, stars, rounds);
        count = inverted_corners(quad, surface);
        if count.0 > 0 {
            foldover::untangle_in_tangent_planes(quad, surface, slides, stars, rounds);
            count = inverted_corners(quad, surface);
        }
        if count.0 >= before {
            break;
        }
    }
    count
}
