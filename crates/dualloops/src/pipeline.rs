//! The loop and layout stages run together on a cross field, with the one decision that
//! spans them: when the loops found on the surface give no valid layout, the surface is
//! subdivided (each triangle in four, the field carried over unchanged) and both stages
//! run again.
//!
//! Why: loops live on mesh edges. Where singularities are only a few edges apart, or a
//! part of the shape is only a few edges around, there is no room for loops that keep
//! apart, for a node inside each region and for disjoint arcs. Splitting the triangles
//! gives that room without changing the surface or the field: the singularities are the
//! same vertices with the same indices (see [`CrossField::subdivided`]).

use std::time::Instant;

use thiserror::Error;

use crate::covering::Covering;
use crate::field::{CrossField, FieldError};
use crate::primal::{Layout, LayoutError, LayoutOptions, build_layout};
use crate::propagate::{PropagationGraph, PropagationOptions};
use crate::separate::{SeparateError, Separation, SeparationOptions, separate};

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
}

impl PipelineError {
    /// The stage that failed: `"loops"` or `"layout"`.
    pub fn stage(&self) -> &'static str {
        match self {
            PipelineError::Separate(_) | PipelineError::Subdivide(_) => "loops",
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

/// The result of [`loops_and_layout`]: the last attempt's field, loops and layout.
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
    /// How many times the surface was subdivided before this attempt.
    pub subdivisions: u32,
    /// Time per stage.
    pub seconds: StageSeconds,
}

/// Runs the loop and layout stages on `field`; while the layout is not valid and the
/// budget of [`PipelineOptions`] allows, subdivides the surface and runs them again.
/// `on_stage` is told each stage as it starts.
pub fn loops_and_layout(
    field: CrossField,
    options: &PipelineOptions,
    mut on_stage: impl FnMut(Stage),
) -> Result<LayoutRun, PipelineError> {
    let mut seconds = StageSeconds::default();
    let mut field = field;
    let mut subdivisions = 0;
    loop {
        on_stage(Stage::Loops);
        let t = Instant::now();
        let covering = Covering::new(&field);
        seconds.covering += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let graph = PropagationGraph::new(&field, &covering, &options.propagation);
        let separation = separate(&field, &covering, &graph, &options.separation)?;
        drop(graph);
        seconds.loops += t.elapsed().as_secs_f64();
        on_stage(Stage::Layout);
        let t = Instant::now();
        let layout = build_layout(&field, &separation.loops, &options.layout)?;
        seconds.primal += t.elapsed().as_secs_f64();
        let room = 4 * field.mesh().n_faces() <= options.max_subdivided_faces;
        if layout.checks.valid || subdivisions >= options.max_subdivisions || !room {
            return Ok(LayoutRun {
                field,
                covering,
                separation,
                layout,
                subdivisions,
                seconds,
            });
        }
        on_stage(Stage::Subdivide);
        let t = Instant::now();
        field = field.subdivided()?;
        subdivisions += 1;
        seconds.loops += t.elapsed().as_secs_f64();
    }
}
