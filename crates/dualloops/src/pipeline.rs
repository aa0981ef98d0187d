//! The loop and layout stages run together on a cross field, with the decisions that
//! span them. Loops are first kept apart ([`SeparationOptions::keep_loops_apart`]), so
//! that every region holds triangles for its node and arcs. When that gives no valid
//! layout, or one where many singularities share regions (more than a tenth of them,
//! at least 3 pairs), the surface is subdivided (each triangle in four, the field
//! carried over unchanged) and the loops are searched again, up to a budget. Only if
//! loops kept apart leave a region that is no disc at every resolution are they let run
//! along each other, on the finest surface, as in the paper. The first good attempt is
//! returned, or else the best (valid first, then fewest singularities together).
//!
//! Why subdivide: loops live on mesh edges. Where singularities are only a few edges
//! apart, or a part of the shape is only a few edges around, there is no room for loops
//! that keep apart, for a node inside each region and for disjoint arcs. Splitting the
//! triangles gives that room without changing the surface or the field: the
//! singularities are the same vertices with the same indices (see
//! [`CrossField::subdivided`]).
//!
//! [`quad_mesh_of_run`] refines a run's layout into quads. Where corners stay folded and
//! some regions hold several singularities, it lays the same loops out again with those
//! regions' nodes started elsewhere and keeps the best quad mesh.

use std::cmp::Reverse;
use std::time::Instant;

use thiserror::Error;

use crate::covering::Covering;
use crate::field::{CrossField, FieldError};
use crate::ord_f64::OrdF64;
use crate::primal::{CrowdedNode, Layout, LayoutError, LayoutOptions, NO_PATCH, build_layout};
use crate::propagate::{PropagationGraph, PropagationOptions};
use crate::quadmesh::{QuadMesh, QuadMeshError, QuadMeshOptions, quad_mesh};
use crate::separate::{SeparateError, Separation, SeparationOptions, separate};
use crate::watch::Stopped;

/// Options of [`loops_and_layout`].
#[derive(Debug, Clone)]
pub struct PipelineOptions {
    /// The propagation graph. Default: [`PropagationOptions::default`].
    pub propagation: PropagationOptions,
    /// The greedy. Default: [`SeparationOptions::default`].
    pub separation: SeparationOptions,
    /// The primal layout. Default: [`LayoutOptions::default`].
    pub layout: LayoutOptions,
    /// How many times the surface may be subdivided when its layout is not valid.
    /// Default: 1.
    pub max_subdivisions: u32,
    /// No subdivision is made that would give the surface more triangles than this
    /// (each costs about four times the time of the loops before it). Default: 200 000.
    pub max_subdivided_faces: usize,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        PipelineOptions {
            propagation: PropagationOptions::default(),
            separation: SeparationOptions::default(),
            layout: LayoutOptions::default(),
            max_subdivisions: 1,
            max_subdivided_faces: 200_000,
        }
    }
}

/// The stage [`loops_and_layout`] is starting, for progress displays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The covering, the propagation graph and the greedy.
    Loops,
    /// The primal layout.
    Layout,
    /// Subdividing the surface for another attempt.
    Subdivide,
}

/// Why the stages could not finish.
#[derive(Debug, Error)]
pub enum PipelineError {
    /// The greedy's loops form no arrangement.
    #[error(transparent)]
    Separate(#[from] SeparateError),
    /// The layout could not be built.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// The surface could not be subdivided.
    #[error(transparent)]
    Subdivide(#[from] FieldError),
    /// The watch stopped the stages ([`SeparationOptions::watch`]).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

impl PipelineError {
    /// The stage that failed: `"loops"` or `"layout"`.
    pub fn stage(&self) -> &'static str {
        match self {
            PipelineError::Separate(_)
            | PipelineError::Subdivide(_)
            | PipelineError::Stopped(_) => "loops",
            PipelineError::Layout(_) => "layout",
        }
    }
}

/// Seconds spent per stage, summed over all attempts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageSeconds {
    /// Building the coverings.
    pub covering: f64,
    /// The propagation graph and the greedy (and subdividing).
    pub loops: f64,
    /// The primal layout.
    pub primal: f64,
}

/// The result of [`loops_and_layout`]: the chosen attempt's field, loops and layout.
#[derive(Debug, Clone)]
pub struct LayoutRun {
    /// The field the loops live on: the input field, subdivided
    /// [`LayoutRun::subdivisions`] times.
    pub field: CrossField,
    /// Its coverings.
    pub covering: Covering,
    /// The dual loops and their arrangement.
    pub separation: Separation,
    /// The quad layout (on `field`'s surface refined once more, see [`Layout::mesh`]).
    pub layout: Layout,
    /// How many times the surface was subdivided for this attempt.
    pub subdivisions: u32,
    /// Whether its loops were let run along each other (loops kept apart left a
    /// region that is no disc at every resolution tried).
    pub loops_along: bool,
    /// How many attempts (loops and layout) were made in all.
    pub attempts: u32,
    /// Time per stage, over all attempts.
    pub seconds: StageSeconds,
}

/// Runs the loop and layout stages on `field`, subdividing the surface or letting loops
/// run along each other while the layout is not good (see the module documentation).
/// `on_stage` is told each stage as it starts. The watch of
/// [`SeparationOptions::watch`] is polled between stages too.
pub fn loops_and_layout(
    field: CrossField,
    options: &PipelineOptions,
    mut on_stage: impl FnMut(Stage),
) -> Result<LayoutRun, PipelineError> {
    let mut seconds = StageSeconds::default();
    let apart = options.separation.keep_loops_apart;
    let mut run = attempt(field, 0, apart, options, &mut on_stage, &mut seconds)?;
    let mut attempts = 1;
    let mut best: Option<LayoutRun> = None;
    loop {
        if good(&run) {
            return Ok(LayoutRun {
                attempts,
                seconds,
                ..run
            });
        }
        let room = 4 * run.field.mesh().n_faces() <= options.max_subdivided_faces;
        if run.subdivisions >= options.max_subdivisions || !room {
            break;
        }
        on_stage(Stage::Subdivide);
        let t = Instant::now();
        let finer = run.field.subdivided()?;
        seconds.loops += t.elapsed().as_secs_f64();
        let subdivisions = run.subdivisions + 1;
        best = Some(better(best, run));
        run = attempt(
            finer,
            subdivisions,
            apart,
            options,
            &mut on_stage,
            &mut seconds,
        )?;
        attempts += 1;
    }
    let whole = |r: &LayoutRun| rank(r).1;
    if apart && !whole(&run) && !best.as_ref().is_some_and(whole) {
        // Loops kept apart left a region that is no disc at every resolution: let them
        // run along each other on the finest surface, as in the paper.
        let field = run.field.clone();
        let along = attempt(
            field,
            run.subdivisions,
            false,
            options,
            &mut on_stage,
            &mut seconds,
        )?;
        attempts += 1;
        run = better(Some(run), along);
    }
    let chosen = better(best, run);
    Ok(LayoutRun {
        attempts,
        seconds,
        ..chosen
    })
}

/// One run of the loop and layout stages.
fn attempt(
    field: CrossField,
    subdivisions: u32,
    apart: bool,
    options: &PipelineOptions,
    on_stage: &mut impl FnMut(Stage),
    seconds: &mut StageSeconds,
) -> Result<LayoutRun, PipelineError> {
    let watch = &options.separation.watch;
    watch.check()?;
    on_stage(Stage::Loops);
    let t = Instant::now();
    let covering = Covering::new(&field);
    seconds.covering += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let graph = PropagationGraph::new(&field, &covering, &options.propagation);
    let separation_options = SeparationOptions {
        keep_loops_apart: apart,
        ..options.separation.clone()
    };
    watch.check()?;
    let separation =
        separate(&field, &covering, &graph, &separation_options).map_err(|e| match e {
            SeparateError::Stopped(s) => PipelineError::Stopped(s),
            e => e.into(),
        })?;
    drop(graph);
    seconds.loops += t.elapsed().as_secs_f64();
    on_stage(Stage::Layout);
    let t = Instant::now();
    let layout = build_layout(
        &field,
        &separation.loops,
        &separation.paths,
        &options.layout,
    )?;
    seconds.primal += t.elapsed().as_secs_f64();
    watch.check()?;
    Ok(LayoutRun {
        field,
        covering,
        separation,
        layout,
        subdivisions,
        loops_along: !apart,
        attempts: 1,
        seconds: StageSeconds::default(),
    })
}

/// Whether an attempt is taken as it is: a valid layout with few singularities left
/// together (at most a tenth of them, or 2 pairs), else a finer surface may do better.
fn good(run: &LayoutRun) -> bool {
    let singularities = run.field.singularities().len();
    let crowded = run.separation.arrangement.unseparated_singularity_pairs();
    run.layout.checks.valid && crowded <= (singularities / 10).max(2)
}

/// How good an attempt is, best last: valid, then with a complete combinatorial layout
/// (dual to the arrangement, all quads, the surface's χ), then with fewer singularity
/// pairs in one region, then with a smaller share of triangles in no patch.
fn rank(r: &LayoutRun) -> (bool, bool, Reverse<usize>, Reverse<OrdF64>) {
    let c = &r.layout.checks;
    let chi = r.field.mesh().euler_characteristic();
    let whole = c.dual_consistent && c.all_patches_quads && c.euler_characteristic == chi;
    let n = r.layout.face_patch.len().max(1);
    let stray = r
        .layout
        .face_patch
        .iter()
        .filter(|&&p| p == NO_PATCH)
        .count();
    (
        c.valid,
        whole,
        Reverse(r.separation.arrangement.unseparated_singularity_pairs()),
        Reverse(OrdF64(stray as f64 / n as f64)),
    )
}

/// The better of two attempts by [`rank`] (`best` the earlier, if any; kept on a tie).
fn better(best: Option<LayoutRun>, run: LayoutRun) -> LayoutRun {
    match best {
        Some(best) if rank(&best) >= rank(&run) => best,
        _ => run,
    }
}

/// The quad mesh of `run`'s layout, with quads of about `edge_length`.
///
/// Where its corners fold and the layout has regions that hold several singularities,
/// the same loops are laid out again with those regions' nodes started the other ways
/// ([`CrowdedNode`]; same combinatorics, other arcs), and the quad mesh with the fewest
/// inverted corners is kept (then the one with the best worst corner; the first on a
/// tie). `run.layout` becomes the layout it was refined from. `layout_options` are those
/// `run` was built with. Where such a node starts decides, in no way we could predict,
/// whether the relaxation opens the quads round it: a search is the robust way.
pub fn quad_mesh_of_run(
    run: &mut LayoutRun,
    layout_options: &LayoutOptions,
    edge_length: f64,
    options: &QuadMeshOptions,
) -> Result<QuadMesh, QuadMeshError> {
    let first = quad_mesh(&run.layout, edge_length, options)?;
    let score = |q: &QuadMesh, layout: &Layout| {
        let quality = q.quality(&layout.mesh);
        (quality.inverted_corners, quality.scaled_jacobian_min)
    };
    let mut best = (score(&first, &run.layout), first, None);
    let crowded = run.layout.arrangement.unseparated_singularity_pairs() > 0;
    if best.0.0 == 0 || !crowded {
        return Ok(best.1);
    }
    for crowded_node in [CrowdedNode::Last, CrowdedNode::Widest, CrowdedNode::First] {
        options.watch.check()?;
        if crowded_node == layout_options.crowded_node {
            continue;
        }
        let other = LayoutOptions {
            crowded_node,
            ..layout_options.clone()
        };
        // An embedding that fails is no candidate: the first one stands.
        let separation = &run.separation;
        let Ok(layout) = build_layout(&run.field, &separation.loops, &separation.paths, &other)
        else {
            continue;
        };
        if !layout.checks.valid {
            continue;
        }
        let Ok(quads) = quad_mesh(&layout, edge_length, options) else {
            continue;
        };
        let s = score(&quads, &layout);
        if crate::quadmesh::better(s, best.0) {
            best = (s, quads, Some(layout));
            if s.0 == 0 {
                break;
            }
        }
    }
    // A search cut short is no result.
    options.watch.check()?;
    if let Some(layout) = best.2 {
        run.layout = layout;
    }
    Ok(best.1)
}
