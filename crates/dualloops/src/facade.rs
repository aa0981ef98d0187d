//! One call from a triangle mesh to its quad layout: the stages of the other modules
//! run in order, with the decisions that span them, and the report filled on the way.
//!
//! ```no_run
//! use dualloops::{Options, TriMesh, layout};
//!
//! let mesh: TriMesh = dualloops::mesh::io::load("bunny.obj".as_ref())?.mesh;
//! let output = layout(&mesh, &Options::default().with_quad_mesh(true))?;
//! println!("{} patches", output.layout().patches.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The order is that of the paper: the cross field ([`crate::field`], on the feature
//! curves of [`crate::features`]), the dual loops and their layout
//! ([`crate::pipeline::loops_and_layout`], which subdivides the surface when the loops
//! need room), optionally extra loops ([`crate::extra`]), the layout's optimization
//! (paper 5.4, [`crate::optimize`]), and optionally a quad mesh ([`crate::quadmesh`]).
//! [`Pipeline`] adds a name for the report and a progress callback; [`layout`] is the
//! short form.
//!
//! A layout that is not valid is still an [`Output`] (its files can show what went
//! wrong): [`Output::check`] turns it, or a quad mesh that failed, into an [`Error`](enum@Error).

use std::borrow::Cow;
use std::time::{Duration, Instant};

use thiserror::Error;

use rayon::prelude::*;

use crate::DVec3;
use crate::components::{Layouts, Part, in_component};
use crate::extra::{ExtraLoopOptions, ExtraLoops, add_extra_loops};
use crate::features::{FeatureOptions, Features};
use crate::field::{CrossField, FieldError, FieldOptions, cross_field_of_shape};
use crate::mesh::remesh::SurfaceIndex;
use crate::mesh::{SurfaceError, TriMesh};
use crate::optimize::{OptimizeOptions, OptimizedLayout, initial_fidelity, optimized_of};
use crate::pipeline::quad_mesh_of_run;
use crate::pipeline::{LayoutRun, PipelineError, PipelineOptions, Stage, loops_and_layout};
use crate::primal::{Layout, LayoutOptions, LayoutProblem, NO_PATCH};
use crate::propagate::{BoundaryPath, Loop, PropagationOptions};
use crate::proxy::{
    MIN_PROXY_FACES, Proxy, ProxyChoice, onto_surface, patch_of_input_face, quads_onto_surface,
};
use crate::quadmesh::{QuadMesh, QuadMeshError, QuadMeshOptions, default_edge_length, quad_mesh};
use crate::report::{
    ArrangementReport, FieldReport, INFO_SHARP_ANGLE_DEG, InputReport, LayoutReport, LoopsReport,
    ParamsReport, QuadMeshReport, Report, UncoveredFeatureReport, peak_memory_bytes,
};
use crate::separate::{Separation, SeparationOptions, curve_deviation};
use crate::watch::{Listener, Progress, Stopped, Watch};

/// The anisotropy α of c_α when not given (paper: 30).
pub const DEFAULT_ALPHA: f64 = 30.0;

/// The k of the k-ring propagation graph when not given (paper: 4).
pub const DEFAULT_K_RING: u32 = 4;

/// Which sharp features the field, the loops and the arcs follow.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FeatureChoice {
    /// On at the default angle if the surface has sharp edges ([`Features::auto`]).
    #[default]
    Auto,
    /// No features.
    Off,
    /// Edges with a dihedral angle above this many degrees (in (0, 180)).
    Angle(f64),
}

/// The feature size the layout resolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// A length in model units.
    Length(f64),
    /// A percentage of the bounding-box diagonal.
    Percent(f64),
}

/// A [`Scale`] or [`FeatureChoice`] written as text could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{what} must be {expected}, got {text:?}")]
pub struct ParseError {
    what: &'static str,
    expected: &'static str,
    text: String,
}

/// `"0.05"` in model units, or `"2%"` of the bounding-box diagonal; positive.
impl std::str::FromStr for Scale {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Scale, ParseError> {
        let (number, percent) = match s.trim().strip_suffix('%') {
            Some(n) => (n.trim(), true),
            None => (s.trim(), false),
        };
        match number.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 && percent => Ok(Scale::Percent(x)),
            Ok(x) if x.is_finite() && x > 0.0 => Ok(Scale::Length(x)),
            _ => Err(ParseError {
                what: "the scale",
                expected: "a positive length, or a percentage of the bounding-box diagonal \
                           such as `2%`",
                text: s.to_owned(),
            }),
        }
    }
}

/// `"auto"`, `"off"` (any case), or an angle in degrees in (0, 180) such as `"60"`.
impl std::str::FromStr for FeatureChoice {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<FeatureChoice, ParseError> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(FeatureChoice::Auto);
        }
        if t.eq_ignore_ascii_case("off") {
            return Ok(FeatureChoice::Off);
        }
        match t.parse::<f64>() {
            Ok(deg) if deg > 0.0 && deg < 180.0 => Ok(FeatureChoice::Angle(deg)),
            _ => Err(ParseError {
                what: "features",
                expected: "`auto`, `off` or an angle in degrees between 0 and 180",
                text: s.to_owned(),
            }),
        }
    }
}

impl Scale {
    /// The scale in model units on a surface whose bounding-box diagonal is `diagonal`.
    pub fn on(self, diagonal: f64) -> f64 {
        match self {
            Scale::Length(s) => s,
            Scale::Percent(p) => 0.01 * p * diagonal,
        }
    }
}

/// What [`layout`] computes, and how. Build it from [`Options::default`] with the
/// `with_*` methods (the struct is `#[non_exhaustive]`, so that options can be added).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// Sharp features. Default: [`FeatureChoice::Auto`].
    pub features: FeatureChoice,
    /// The feature size the layout resolves; larger gives fewer (or equal)
    /// singularities and patches. Default: `None`, the field's own
    /// ([`FieldOptions::scale`]: 2% of the bounding-box diagonal).
    pub scale: Option<Scale>,
    /// Aim at about this many patches: the scale is searched, each try a whole layout
    /// run. Exclusive with [`Options::scale`]. Default: `None`.
    pub target_patches: Option<usize>,
    /// The anisotropy α ≥ 1 of the loop cost c_α. Default: [`DEFAULT_ALPHA`].
    pub alpha: f64,
    /// The k ≥ 1 of the k-ring propagation graph. Default: [`DEFAULT_K_RING`].
    pub k_ring: u32,
    /// Add extra loops that improve alignment (paper section 6). Default: `false`.
    pub extra_loops: bool,
    /// Deliver the optimized layout (paper 5.4) rather than the initial embedding along
    /// the surface's edges. Default: `true`.
    pub optimize: bool,
    /// Also refine the layout into a quad mesh. Default: `false`.
    pub quad_mesh: bool,
    /// The quad mesh's target edge length. Default: `None`, the one that gives about
    /// half as many quads as the surface the stages run on has triangles (the input, or
    /// its working proxy, [`Options::proxy`]; [`default_edge_length`]).
    pub edge_length: Option<f64>,
    /// Stop with [`Error::Stopped`] once the run has taken this long (counted from the
    /// start of [`Pipeline::run`], polled between units of work of every stage).
    /// Default: `None`, no limit.
    pub time_limit: Option<Duration>,
    /// Whether the stages run on a remeshed proxy of the input ([`crate::proxy`]), the
    /// result carried back onto the input. Default: [`ProxyChoice::Auto`], a proxy for
    /// large inputs only.
    pub proxy: ProxyChoice,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            features: FeatureChoice::Auto,
            scale: None,
            target_patches: None,
            alpha: DEFAULT_ALPHA,
            k_ring: DEFAULT_K_RING,
            extra_loops: false,
            optimize: true,
            quad_mesh: false,
            edge_length: None,
            time_limit: None,
            proxy: ProxyChoice::Auto,
        }
    }
}

impl Options {
    /// With these sharp features.
    pub fn with_features(mut self, features: FeatureChoice) -> Self {
        self.features = features;
        self
    }
    /// With this feature size.
    pub fn with_scale(mut self, scale: Scale) -> Self {
        self.scale = Some(scale);
        self
    }
    /// Aiming at about `patches` patches.
    pub fn with_target_patches(mut self, patches: usize) -> Self {
        self.target_patches = Some(patches);
        self
    }
    /// With this anisotropy α.
    pub fn with_alpha(mut self, alpha: f64) -> Self {
        self.alpha = alpha;
        self
    }
    /// With this k of the k-ring graph.
    pub fn with_k_ring(mut self, k: u32) -> Self {
        self.k_ring = k;
        self
    }
    /// With or without extra loops.
    pub fn with_extra_loops(mut self, on: bool) -> Self {
        self.extra_loops = on;
        self
    }
    /// With or without the layout's optimization.
    pub fn with_optimize(mut self, on: bool) -> Self {
        self.optimize = on;
        self
    }
    /// With or without a quad mesh.
    pub fn with_quad_mesh(mut self, on: bool) -> Self {
        self.quad_mesh = on;
        self
    }
    /// With a time limit ([`Options::time_limit`]).
    pub fn with_time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }

    /// With this choice of working proxy ([`Options::proxy`]).
    pub fn with_proxy(mut self, proxy: ProxyChoice) -> Self {
        self.proxy = proxy;
        self
    }

    /// With a quad mesh of this target edge length (and [`Options::quad_mesh`] on).
    pub fn with_edge_length(mut self, length: f64) -> Self {
        self.edge_length = Some(length);
        self.quad_mesh = true;
        self
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |what: String| Err(Error::Options(what));
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(self.alpha.is_finite() && self.alpha >= 1.0) {
            return bad(format!("alpha must be a number ≥ 1, got {}", self.alpha));
        }
        if self.k_ring == 0 {
            return bad("k_ring must be at least 1".into());
        }
        if let FeatureChoice::Angle(deg) = self.features
            && !(deg > 0.0 && deg < 180.0)
        {
            return bad(format!(
                "the feature angle must lie between 0 and 180 degrees, got {deg}"
            ));
        }
        match self.scale {
            Some(Scale::Length(s) | Scale::Percent(s)) if !positive(s) => {
                return bad(format!("the scale must be positive, got {s}"));
            }
            Some(_) if self.target_patches.is_some() => {
                return bad("a scale and a target patch count exclude each other".into());
            }
            _ => {}
        }
        if self.target_patches == Some(0) {
            return bad("the target patch count must be at least 1".into());
        }
        if let Some(e) = self.edge_length.filter(|&e| !positive(e)) {
            return bad(format!("the edge length must be positive, got {e}"));
        }
        if let ProxyChoice::Faces(n) = self.proxy
            && n < MIN_PROXY_FACES
        {
            return bad(format!(
                "a proxy needs at least {MIN_PROXY_FACES} triangles, got {n}"
            ));
        }
        Ok(())
    }
}

/// A step of the pipeline, as it starts: for progress displays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Remeshing the input to its working proxy ([`Options::proxy`]).
    Proxy,
    /// Curvature and the cross field.
    Field,
    /// The coverings, the propagation graph and the greedy.
    Loops,
    /// The primal layout.
    Layout,
    /// Subdividing the surface for another attempt.
    Subdivide,
    /// Extra loops.
    ExtraLoops,
    /// The layout's optimization.
    Optimize,
    /// The quad mesh.
    QuadMesh,
}

impl Step {
    /// A short lower-case name: `"proxy"`, `"field"`, `"loops"`, `"layout"`, `"subdivide"`,
    /// `"extra loops"`, `"optimize"` or `"quad mesh"`.
    pub fn name(self) -> &'static str {
        match self {
            Step::Proxy => "proxy",
            Step::Field => "field",
            Step::Loops => "loops",
            Step::Layout => "layout",
            Step::Subdivide => "subdivide",
            Step::ExtraLoops => "extra loops",
            Step::Optimize => "optimize",
            Step::QuadMesh => "quad mesh",
        }
    }
}

/// Why [`layout`] gave no layout, or why [`Output::check`] refuses the one it gave.
#[derive(Debug, Error)]
pub enum Error {
    /// The options are out of range.
    #[error("invalid options: {0}")]
    Options(String),
    /// The surface is not one closed component, as the layout needs.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// The cross field could not be computed.
    #[error("the field stage failed: {0}")]
    Field(#[from] FieldError),
    /// The loops or the layout could not be built.
    #[error("the {stage} stage failed: {0}", stage = .0.stage())]
    Pipeline(#[from] PipelineError),
    /// The layout was built but is not valid.
    #[error("the layout stage failed: the layout is not valid: {summary}")]
    InvalidLayout {
        /// The first problems and how many there are, on one line.
        summary: String,
    },
    /// The quad mesh could not be built.
    #[error("the quad mesh stage failed: {0}")]
    QuadMesh(#[from] QuadMeshError),
    /// The run's time limit passed, or its watch was cancelled
    /// ([`Options::time_limit`], [`Pipeline::watch`]): no result.
    #[error("the {} stage {stopped}", .step.name())]
    Stopped {
        /// The step the run was in.
        step: Step,
        /// Why, and what the stage had done.
        stopped: Stopped,
    },
    /// One component of a surface of several failed ([`Pipeline::run_components`]).
    #[error("component {} of {count} ({faces} triangles): {source}", .index + 1)]
    Component {
        /// The component, from 0, in the order of its first face in the input.
        index: usize,
        /// The surface's components.
        count: usize,
        /// The component's triangles.
        faces: usize,
        /// What went wrong there.
        source: Box<Error>,
    },
}

impl Error {
    /// The stage that failed (`"field"`, `"loops"`, `"layout"`, `"quad mesh"`), or
    /// `None` for an error of the input or the options.
    pub fn stage(&self) -> Option<&'static str> {
        match self {
            Error::Options(_) | Error::Surface(_) => None,
            Error::Field(_) => Some("field"),
            Error::Pipeline(e) => Some(e.stage()),
            Error::InvalidLayout { .. } => Some("layout"),
            Error::QuadMesh(_) => Some("quad mesh"),
            Error::Stopped { step, .. } => Some(step.name()),
            Error::Component { source, .. } => source.stage(),
        }
    }

    /// The error itself, or for [`Error::Component`] the component's own error (which
    /// says what kind of failure it is).
    pub fn root(&self) -> &Error {
        match self {
            Error::Component { source, .. } => source.root(),
            e => e,
        }
    }

    /// What went wrong, without the stage: the message of the stage's own error.
    pub fn message(&self) -> String {
        match self {
            Error::Options(m) => m.clone(),
            Error::Surface(e) => e.to_string(),
            Error::Field(e) => e.to_string(),
            Error::Pipeline(e) => e.to_string(),
            Error::InvalidLayout { summary } => format!("the layout is not valid: {summary}"),
            Error::QuadMesh(e) => e.to_string(),
            Error::Stopped { stopped, .. } => stopped.to_string(),
            Error::Component {
                index,
                count,
                faces,
                source,
            } => format!(
                "on component {} of {count} ({faces} triangles): {}",
                index + 1,
                source.message()
            ),
        }
    }
}

/// Something [`layout`] noticed and worked around.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Warning {
    /// The optimization failed, and the initial embedding is delivered.
    #[error("the layout optimization failed ({reason}); the initial embedding is delivered")]
    NotOptimized {
        /// Why.
        reason: String,
    },
    /// No working proxy could be made ([`Options::proxy`]): every stage ran on the input.
    #[error("no working proxy could be made ({reason}); the input itself is laid out")]
    NoProxy {
        /// Why.
        reason: String,
    },
    /// Some vertices of the quad mesh made on the working proxy stay on it, off the
    /// input, because moving them onto the input would fold their quads.
    #[error(
        "{vertices} quad mesh vertices stay on the working proxy: moving them onto the input \
         would fold their quads"
    )]
    QuadsOffInput {
        /// How many.
        vertices: usize,
    },
}

/// What [`layout`] made.
#[derive(Debug)]
#[non_exhaustive]
pub struct Output {
    /// The field, the dual loops, their arrangement and the layout (with its checks).
    pub run: LayoutRun,
    /// The layout's optimized geometry (paper 5.4), when it was optimized.
    pub optimized: Option<OptimizedLayout>,
    /// The quad mesh, when it was asked for and the layout is valid; an error if it
    /// could not be built.
    pub quad_mesh: Option<Result<QuadMesh, QuadMeshError>>,
    /// The numbers of `report.json` (but for the load time, which the caller knows).
    pub report: Report,
    /// What was worked around.
    pub warnings: Vec<Warning>,
    /// The working proxy every stage ran on, when there was one ([`Options::proxy`]):
    /// the field, the loops and the layout live on it (and on its refinements), the quad
    /// mesh's vertices and the optimized layout's nodes and arcs were moved onto the
    /// input, and [`Output::patch_of_input_face`] reads the input's triangles off it.
    pub proxy: Option<Proxy>,
}

impl From<&Output> for Report {
    fn from(output: &Output) -> Report {
        output.report.clone()
    }
}

impl Output {
    /// The cross field the loops live on (on the surface the loops needed, see
    /// [`LayoutRun::subdivisions`]).
    pub fn field(&self) -> &CrossField {
        &self.run.field
    }
    /// The dual loops.
    pub fn loops(&self) -> &[Loop] {
        &self.run.separation.loops
    }
    /// The dual paths from boundary to boundary (empty on a closed surface).
    pub fn paths(&self) -> &[BoundaryPath] {
        &self.run.separation.paths
    }
    /// The quad layout's combinatorics and initial embedding, on its refined surface
    /// [`Layout::mesh`].
    pub fn layout(&self) -> &Layout {
        &self.run.layout
    }
    /// The quad mesh, if one was asked for and built.
    pub fn quads(&self) -> Option<&QuadMesh> {
        self.quad_mesh.as_ref().and_then(|q| q.as_ref().ok())
    }
    /// The layout as delivered: optimized if it was, else the initial embedding.
    pub fn delivered(&self) -> Delivered<'_> {
        Delivered {
            layout: &self.run.layout,
            optimized: self.optimized.as_ref(),
        }
    }
    /// Whether the layout passed all its checks.
    pub fn is_valid(&self) -> bool {
        self.run.layout.checks.valid
    }
    /// `Ok` for a valid layout whose quad mesh, if asked for, was built; else the error
    /// that says why not.
    pub fn check(&self) -> Result<(), Error> {
        if !self.is_valid() {
            return Err(Error::InvalidLayout {
                summary: problems_summary(&self.run.layout.checks.problems),
            });
        }
        match &self.quad_mesh {
            Some(Err(e)) => Err(Error::QuadMesh(e.clone())),
            _ => Ok(()),
        }
    }
    /// The singularities of the field: position and index in quarter turns.
    pub fn singularities(&self) -> Vec<(DVec3, i32)> {
        let field = &self.run.field;
        field
            .singularities()
            .iter()
            .map(|s| (field.mesh().position(s.vertex), s.index_quarters))
            .collect()
    }
    /// The delivered patch of every triangle of the input mesh, or [`NO_PATCH`]. The
    /// layout lives on a refined copy of the surface it was computed on (every triangle
    /// in four at least), whose triangles may lie in different patches: each of that
    /// surface's triangles gets the patch of most of its area (the smaller patch on a
    /// tie). With a working proxy ([`Output::proxy`]), an input triangle gets the patch
    /// of the layout's triangle nearest to its centroid, each patch made one piece
    /// ([`crate::proxy::patch_of_input_face`]).
    pub fn patch_of_input_face(&self) -> Vec<u32> {
        if let Some(proxy) = &self.proxy {
            return proxy.patch_of_input_face.clone();
        }
        let layout = &self.run.layout;
        let field = &self.run.field;
        let delivered = self.delivered();
        let face_patch = delivered.face_patch();
        let n_input = self.report.input.as_ref().map_or(0, |i| i.faces);
        // (area, patch) per input face, from the refined faces in order.
        let mut parts: Vec<Vec<(f64, u32)>> = vec![Vec::new(); n_input];
        for (f, &p) in face_patch.iter().enumerate() {
            let Some(&parent) = layout.face_parent.get(f) else {
                continue;
            };
            if (parent as usize) >= field.mesh().n_faces() {
                continue;
            }
            let input = field.input_face(parent) as usize;
            let Some(list) = parts.get_mut(input) else {
                continue;
            };
            let area = layout.mesh.face_area(f as u32);
            match list.iter_mut().find(|(_, q)| *q == p) {
                Some(entry) => entry.0 += area,
                None => list.push((area, p)),
            }
        }
        parts
            .iter()
            .map(|list| {
                list.iter()
                    .copied()
                    .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)))
                    .map_or(NO_PATCH, |(_, p)| p)
            })
            .collect()
    }
}

/// The layout a run delivers: the combinatorics of `layout`, with the optimized
/// geometry (paper 5.4) when there is one, else the initial embedding.
#[derive(Debug, Clone, Copy)]
pub struct Delivered<'a> {
    /// The layout: its surface, combinatorics and initial embedding.
    pub layout: &'a Layout,
    /// Its optimized geometry, if it was optimized.
    pub optimized: Option<&'a OptimizedLayout>,
}

impl Delivered<'_> {
    /// The patch of every triangle of the layout's surface ([`NO_PATCH`] for none).
    pub fn face_patch(&self) -> &[u32] {
        self.optimized
            .map_or(&self.layout.face_patch, |o| &o.face_patch)
    }

    /// The patch of triangle `f` of the layout's surface, if it is in one (an id out of
    /// range counts as none, so that an inconsistent layout still gets its files).
    pub fn patch_of(&self, f: usize) -> Option<usize> {
        self.face_patch()
            .get(f)
            .copied()
            .filter(|&p| p != NO_PATCH)
            .map(|p| p as usize)
            .filter(|&p| p < self.layout.patches.len())
    }

    /// Every arc as a polyline of at least two points.
    pub fn arc_polylines(&self) -> Cow<'_, [Vec<DVec3>]> {
        match self.optimized {
            Some(o) => Cow::Borrowed(&o.arcs),
            None => Cow::Owned(
                (0..self.layout.arcs.len())
                    .map(|a| {
                        arc_vertices(self.layout, a)
                            .iter()
                            .map(|&v| self.layout.mesh.position(v))
                            .collect()
                    })
                    .collect(),
            ),
        }
    }

    /// Where every node lies.
    pub fn node_positions(&self) -> Vec<DVec3> {
        match self.optimized {
            Some(o) => o.nodes.clone(),
            None => self
                .layout
                .nodes
                .iter()
                .map(|n| self.layout.mesh.position(n.vertex))
                .collect(),
        }
    }
}

/// The surface vertices of arc `a` as a polyline of at least two vertices: its path, or
/// the straight connection of its two nodes if the path is too short to draw (so that
/// every arc has a polyline whatever the layout).
pub fn arc_vertices(layout: &Layout, a: usize) -> Vec<u32> {
    let arc = &layout.arcs[a];
    if arc.path.len() >= 2 {
        return arc.path.clone();
    }
    let node = |i: usize| layout.nodes.get(arc.nodes[i] as usize).map(|n| n.vertex);
    match (node(0), node(1), arc.path.first()) {
        (Some(u), Some(v), _) => vec![u, v],
        (_, _, Some(&v)) => vec![v, v],
        _ => vec![0, 0],
    }
}

/// The cross field of a surface with the report's `input` and `field` sections.
#[derive(Debug)]
#[non_exhaustive]
pub struct FieldOutput {
    /// The field (on the input, with edges between singular vertices split).
    pub field: CrossField,
    /// The report: `input`, `field` and their timings.
    pub report: Report,
}

/// The pipeline with a name for the report and a progress callback; [`layout`] runs it
/// without either.
pub struct Pipeline<'a> {
    options: Options,
    name: String,
    on_step: Box<dyn FnMut(Step) + 'a>,
    on_progress: Option<Listener>,
    watch: Watch,
    /// The step running, for [`Error::Stopped`].
    step: Step,
}

impl std::fmt::Debug for Pipeline<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline")
            .field("options", &self.options)
            .field("name", &self.name)
            .field("watch", &self.watch)
            .finish_non_exhaustive()
    }
}

impl<'a> Pipeline<'a> {
    /// The pipeline with `options`, no name and no progress callback.
    pub fn new(options: &Options) -> Self {
        Pipeline {
            options: options.clone(),
            name: String::new(),
            on_step: Box::new(|_| {}),
            on_progress: None,
            watch: Watch::new(),
            step: Step::Field,
        }
    }

    /// Names the input in the report (`input.path`), e.g. its file. Default: empty.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Calls `on_step` as each step starts (a step may start several times: the
    /// loops and the layout once per attempt, the whole pipeline once per try of a
    /// patch-count search).
    pub fn on_step(mut self, on_step: impl FnMut(Step) + 'a) -> Self {
        self.on_step = Box::new(on_step);
        self
    }

    /// Calls `on_progress` with what the running step has done so far, e.g. the loops
    /// the greedy has added and the indicators it has left: often (every loop search),
    /// so that it should be cheap. Default: nothing.
    pub fn on_progress(mut self, on_progress: impl FnMut(&Progress) + Send + 'static) -> Self {
        self.on_progress = Some(Box::new(on_progress));
        self
    }

    /// Runs under `watch`, which another thread may [`Watch::cancel`] (the run then
    /// ends with [`Error::Stopped`]). [`Options::time_limit`], if any, replaces the
    /// watch's own limit as the run starts. Default: a watch of the pipeline's own.
    pub fn watch(mut self, watch: Watch) -> Self {
        self.watch = watch;
        self
    }

    /// Starts `step`: tells the callback, and remembers it for [`Error::Stopped`].
    fn enter(&mut self, step: Step) {
        self.step = step;
        (self.on_step)(step);
    }

    /// Sets the watch up for a run: its time limit from now, its listener.
    fn start_watch(&mut self) {
        if let Some(limit) = self.options.time_limit {
            self.watch.set_time_limit(limit);
        }
        if let Some(listener) = self.on_progress.take() {
            self.watch.on_progress(listener);
        }
    }

    /// `result`, unless the watch has stopped the run: then [`Error::Stopped`], whatever
    /// the stage that saw it made of it (an error, a warning, or a result just in time).
    fn unless_stopped<T>(&self, result: Result<T, Error>) -> Result<T, Error> {
        match self.watch.check() {
            Err(stopped) => Err(Error::Stopped {
                step: self.step,
                stopped,
            }),
            Ok(()) => result,
        }
    }

    /// The cross field of `mesh` alone, with the default field options and features
    /// as [`Options::features`] and [`Options::scale`] say.
    pub fn field(mut self, mesh: &TriMesh) -> Result<FieldOutput, Error> {
        self.options.validate()?;
        self.start_watch();
        let start = Instant::now();
        let features = self.features(mesh);
        self.enter(Step::Field);
        let field = field_of(mesh, features, &self.field_options(mesh));
        let (field, seconds) = self.unless_stopped(field)?;
        let report = field_report(&self.name, mesh, &field, seconds, start);
        Ok(FieldOutput { field, report })
    }

    /// Runs every step on `mesh`, which must be one component, closed or with boundary
    /// ([`Pipeline::run_components`] takes several).
    pub fn run(mut self, mesh: &TriMesh) -> Result<Output, Error> {
        self.options.validate()?;
        mesh.require_connected()?;
        self.start_watch();
        let output = self.run_steps(mesh);
        self.unless_stopped(output)
    }

    /// Runs every step on each connected component of `mesh` on its own, the
    /// components in parallel, each as if it were alone (its own field, scale and quad
    /// density; a target patch count is shared out by area): see [`crate::components`].
    /// A component that fails fails the run, with an
    /// [`Error::Component`] that names it (the first by index, when several fail).
    ///
    /// The step callback hears the steps of every component as they start, without
    /// repeats of the step just heard; the progress listener hears all of them.
    pub fn run_components(mut self, mesh: &TriMesh) -> Result<Layouts, Error> {
        self.options.validate()?;
        if mesh.components().count <= 1 {
            let name = self.name.clone();
            let output = self.run(mesh)?;
            return Ok(Layouts::new(&name, mesh, vec![Part::whole(output, mesh)]));
        }
        self.start_watch();
        let start = Instant::now();
        let components = mesh.split_components();
        let count = components.len();
        let area = mesh.area();
        let options: Vec<Options> = components
            .iter()
            .map(|c| {
                let mut options = self.options.clone();
                // The watch carries the limit, from the start of the whole run.
                options.time_limit = None;
                options.target_patches = self.options.target_patches.map(|n| {
                    let share = if area > 0.0 {
                        c.mesh.area() / area
                    } else {
                        0.0
                    };
                    ((n as f64 * share).round() as usize).max(1)
                });
                options
            })
            .collect();
        let (watch, name) = (&self.watch, self.name.as_str());
        let (components_ref, options_ref) = (&components, &options);
        let (steps, heard) = std::sync::mpsc::channel::<Step>();
        // The components run on a thread of their own, so that this one can pass their
        // steps on, in a pool as large as the one this run was called in (which may be
        // a pool of the caller's, as with the CLI's `--threads`).
        let threads = rayon::current_num_threads();
        let results: Vec<Result<Output, Error>> = std::thread::scope(|scope| {
            let worker = scope.spawn(move || {
                // Owned here, so that the channel closes when the last component is done.
                let steps = steps;
                let run = || {
                    components_ref
                        .par_iter()
                        .zip(options_ref)
                        .map(|(c, options)| {
                            let steps = steps.clone();
                            Pipeline::new(options)
                                .named(name)
                                .watch(watch.clone())
                                .on_step(move |step| {
                                    // Nobody listens once the run is over: nothing to tell.
                                    let _ = steps.send(step);
                                })
                                .run(&c.mesh)
                        })
                        .collect()
                };
                match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                    Ok(pool) => pool.install(run),
                    // No new threads to be had: the global pool's.
                    Err(_) => run(),
                }
            });
            // The step callback need not be `Send`: it hears the steps on this thread.
            let mut last = None;
            for step in heard {
                if last != Some(step) {
                    last = Some(step);
                    self.step = step;
                    (self.on_step)(step);
                }
            }
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        });
        let mut parts = Vec::with_capacity(count);
        for (index, (result, c)) in results.into_iter().zip(components).enumerate() {
            let output = self
                .unless_stopped(result)
                .map_err(|e| in_component(index, count, c.faces.len(), e))?;
            parts.push(Part {
                output,
                faces: c.faces,
                vertices: c.vertices,
            });
        }
        let mut layouts = Layouts::new(&self.name, mesh, parts);
        layouts.report.timings_s.total = Some(start.elapsed().as_secs_f64());
        if let Some(params) = layouts.report.params.as_mut() {
            // The count asked for the whole, not a component's share of it.
            params.target_patches = self.options.target_patches;
        }
        Ok(layouts)
    }

    fn run_steps(&mut self, mesh: &TriMesh) -> Result<Output, Error> {
        let start = Instant::now();
        let mut warnings = Vec::new();
        let proxy = self.proxy(mesh, &mut warnings)?;
        // The surface every stage runs on.
        let surface = proxy.as_ref().map_or(mesh, |p| &p.mesh);
        let mut stages = match self.options.target_patches {
            None => self.stages(surface, self.options.scale, 0, start)?,
            Some(target) => {
                let mut stages = self.search_patches(surface, target, start)?;
                if let Some(p) = stages.report.params.as_mut() {
                    p.target_patches = Some(target);
                }
                stages
            }
        };
        let input_faces = surface.n_faces();
        let optimization_quads = if self.options.optimize {
            self.enter(Step::Optimize);
            let quads = optimize_stage(&mut stages, input_faces, start, &self.watch, &mut warnings);
            // A stopped optimization is no warning but the end of the run.
            self.unless_stopped(Ok(()))?;
            quads
        } else {
            None
        };
        let quads = (self.options.quad_mesh && stages.run.layout.checks.valid).then(|| {
            self.enter(Step::QuadMesh);
            let edge = self.options.edge_length.unwrap_or_else(|| {
                default_edge_length(&stages.run.layout, input_faces, &QuadMeshOptions::default())
            });
            match optimization_quads {
                // The optimization's quad mesh is the one asked for.
                Some(quads) if quads.edge_length == edge => {
                    quad_report(&mut stages, &quads, Instant::now(), start);
                    Ok(quads)
                }
                _ => quad_stage(&mut stages, edge, start, &self.watch),
            }
        });
        let mut output = Output {
            run: stages.run,
            optimized: stages.optimized,
            quad_mesh: quads,
            report: stages.report,
            warnings,
            proxy: None,
        };
        if let Some(proxy) = proxy {
            let input = input_report(&self.name, mesh, &self.features(mesh));
            carry_back(&mut output, proxy, mesh, input);
            output.report.timings_s.total = Some(start.elapsed().as_secs_f64());
            output.report.peak_memory_bytes = peak_memory_bytes();
        }
        Ok(output)
    }

    /// The working proxy of `mesh`, if [`Options::proxy`] asks for one; `None`, with a
    /// warning, when it cannot be made. Its features are kept at the feature angle asked
    /// for, else at the default one (also with features off, so that the proxy keeps
    /// the input's creases). [`Error::Stopped`] if the watch stopped the run meanwhile.
    fn proxy(
        &mut self,
        mesh: &TriMesh,
        warnings: &mut Vec<Warning>,
    ) -> Result<Option<Proxy>, Error> {
        let Some(faces) = self.options.proxy.faces_for(mesh) else {
            return Ok(None);
        };
        self.enter(Step::Proxy);
        let angle = match self.options.features {
            FeatureChoice::Angle(deg) => Some(deg),
            FeatureChoice::Auto | FeatureChoice::Off => None,
        };
        let proxy = match Proxy::new(mesh, faces, angle) {
            Ok(proxy) => Some(proxy),
            Err(e) => {
                warnings.push(Warning::NoProxy {
                    reason: e.to_string(),
                });
                None
            }
        };
        self.unless_stopped(Ok(proxy))
    }

    fn features(&self, mesh: &TriMesh) -> Features {
        match self.options.features {
            FeatureChoice::Auto => Features::auto(mesh),
            FeatureChoice::Off => Features::none(mesh),
            FeatureChoice::Angle(deg) => Features::detect(mesh, &FeatureOptions::at_angle(deg)),
        }
    }

    fn field_options(&self, mesh: &TriMesh) -> FieldOptions {
        field_options_at(mesh, self.options.scale)
    }

    /// The field, loop and layout stages at `scale`; with `min_patches` above the
    /// layout's own count, loops are added until it has that many
    /// ([`SeparationOptions::min_intersections`]).
    fn stages(
        &mut self,
        mesh: &TriMesh,
        scale: Option<Scale>,
        min_patches: usize,
        start: Instant,
    ) -> Result<Stages, Error> {
        let features = self.features(mesh);
        let feature_angle = features.angle_deg();
        self.enter(Step::Field);
        let field_options = field_options_at(mesh, scale);
        let scale = field_options.scale_on(mesh);
        let (field, field_seconds) = field_of(mesh, features, &field_options)?;
        self.unless_stopped(Ok(()))?;
        let options = PipelineOptions {
            propagation: PropagationOptions {
                alpha: self.options.alpha,
                k_ring: self.options.k_ring,
            },
            separation: SeparationOptions {
                min_intersections: min_patches,
                watch: self.watch.clone(),
                ..SeparationOptions::default()
            },
            ..PipelineOptions::default()
        };
        // The field section first, so that the field itself can move on to the loops.
        let mut report = field_report(&self.name, mesh, &field, field_seconds, start);
        report.params = Some(ParamsReport {
            alpha: self.options.alpha,
            k_ring: self.options.k_ring,
            feature_angle_deg: feature_angle,
            scale,
            target_patches: None,
            optimized: false,
        });
        let (on_step, current) = (&mut self.on_step, &mut self.step);
        let mut run = loops_and_layout(field, &options, |stage| {
            *current = match stage {
                Stage::Loops => Step::Loops,
                Stage::Layout => Step::Layout,
                Stage::Subdivide => Step::Subdivide,
            };
            on_step(*current);
        })?;
        let extra = if self.options.extra_loops {
            self.enter(Step::ExtraLoops);
            let t = Instant::now();
            let extra = add_extra_loops(&mut run, &options, &ExtraLoopOptions::default())?;
            run.seconds.loops += t.elapsed().as_secs_f64();
            extra
        } else {
            ExtraLoops::default()
        };
        // The report counts the dual paths of a surface with boundary as loops: both
        // are the dual curves whose intersections are the patches.
        let (loops, paths) = (&run.separation.loops, &run.separation.paths);
        let (mean_dev, max_dev) = curve_deviation(&run.field, &run.covering, loops, paths);
        report.loops = Some(LoopsReport {
            count: loops.len() + paths.len(),
            total_cost: loops.iter().map(|l| l.cost).sum::<f64>()
                + paths.iter().map(|p| p.cost).sum::<f64>(),
            extra_added: extra.added,
            extra_removed: extra.removed,
            mean_abs_deviation_deg: mean_dev,
            max_abs_deviation_deg: max_dev,
        });
        report.arrangement = Some(arrangement_report(&run.separation));
        report.layout = Some(layout_report(&run.layout, None));
        report.timings_s.covering = Some(run.seconds.covering);
        report.timings_s.loops = Some(run.seconds.loops);
        // The arrangement is rebuilt inside `build_layout`, so its time is in `primal`.
        report.timings_s.primal = Some(run.seconds.primal);
        report.timings_s.total = Some(start.elapsed().as_secs_f64());
        report.peak_memory_bytes = peak_memory_bytes();
        Ok(Stages {
            run,
            layout_options: options.layout,
            report,
            optimized: None,
        })
    }

    /// The layout whose patch count is nearest `target` (by ratio) among up to
    /// [`PATCH_SEARCH_RUNS`] runs: a bisection on the logarithm of the scale, which
    /// gives fewer patches the larger it is (not strictly: the count is a step function
    /// with small dips, so the best run seen is kept, not the last). Valid layouts are
    /// preferred over invalid ones. When no scale gives enough patches (the field has
    /// too few singularities for them at any scale), the best run's scale is run again
    /// with loops added up to `target` patches
    /// ([`SeparationOptions::min_intersections`]).
    fn search_patches(
        &mut self,
        mesh: &TriMesh,
        target: usize,
        start: Instant,
    ) -> Result<Stages, Error> {
        let miss = |patches: usize| {
            let (p, t) = (patches.max(1) as f64, target.max(1) as f64);
            (p / t).ln().abs()
        };
        let better = |a: &Stages, b: &Stages| {
            let (la, lb) = (&a.run.layout, &b.run.layout);
            (!la.checks.valid, miss(la.patches.len())) < (!lb.checks.valid, miss(lb.patches.len()))
        };
        let [mut lo, mut hi] = PATCH_SEARCH_PERCENT.map(f64::ln);
        let mut best: Option<Stages> = None;
        for _ in 0..PATCH_SEARCH_RUNS {
            let mid = 0.5 * (lo + hi);
            let stages = self.stages(mesh, Some(Scale::Percent(mid.exp())), 0, start)?;
            let patches = stages.run.layout.patches.len();
            if patches > target {
                lo = mid;
            } else {
                hi = mid;
            }
            let done = patches == target;
            if best.as_ref().is_none_or(|b| better(&stages, b)) {
                best = Some(stages);
            }
            if done {
                break;
            }
        }
        // Never `None` (the search makes at least one run); the field's own scale else.
        let best = match best {
            Some(best) => best,
            None => self.stages(mesh, None, 0, start)?,
        };
        let patches = best.run.layout.patches.len();
        if (patches as f64) >= REFINE_BELOW * target as f64 {
            return Ok(best);
        }
        let Some(scale) = best.report.params.as_ref().map(|p| p.scale) else {
            return Ok(best);
        };
        let refined = self.stages(mesh, Some(Scale::Length(scale)), target, start)?;
        Ok(if better(&refined, &best) {
            refined
        } else {
            best
        })
    }
}

/// Runs every step on `mesh` with `options`: see the module documentation.
///
/// ```
/// use dualloops::{DVec3, Options, layout, mesh::shapes};
///
/// let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
/// let output = layout(&mesh, &Options::default().with_quad_mesh(true))?;
/// output.check()?; // a valid layout, and its quad mesh
/// assert_eq!(output.layout().patches.len(), 6);
/// assert_eq!(output.patch_of_input_face().len(), mesh.n_faces());
/// println!("{} quads", output.quads().map_or(0, |q| q.quads.len()));
/// # Ok::<(), dualloops::Error>(())
/// ```
pub fn layout(mesh: &TriMesh, options: &Options) -> Result<Output, Error> {
    Pipeline::new(options).run(mesh)
}

/// Runs every step on each connected component of `mesh` on its own
/// ([`Pipeline::run_components`]); on a surface of one component, the same layout as
/// [`layout`].
///
/// ```
/// use dualloops::{DVec3, Options, TriMesh, layout_components, mesh::shapes};
///
/// let a = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
/// let b = shapes::rounded_box(DVec3::new(0.6, 0.6, 0.6), 0.2, 8);
/// let moved: Vec<DVec3> = b.positions().iter().map(|&p| p + 3.0 * DVec3::X).collect();
/// let b = TriMesh::new(moved, b.triangles().to_vec())?;
/// let both = TriMesh::disjoint_union([&a, &b]);
/// let layouts = layout_components(&both, &Options::default())?;
/// layouts.check()?;
/// assert_eq!(layouts.parts.len(), 2);
/// assert_eq!(layouts.patches(), 12); // six for each box
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn layout_components(mesh: &TriMesh, options: &Options) -> Result<Layouts, Error> {
    Pipeline::new(options).run_components(mesh)
}

/// The scales the patch-count search tries lie between these percentages of the
/// bounding-box diagonal.
const PATCH_SEARCH_PERCENT: [f64; 2] = [0.25, 16.0];

/// Most layout runs of the patch-count search.
const PATCH_SEARCH_RUNS: usize = 8;

/// The patch-count search adds loops when the best scale gives fewer than this fraction
/// of the patches asked for.
const REFINE_BELOW: f64 = 0.8;

/// The stages run on one surface so far, with the report of every section they fill.
struct Stages {
    run: LayoutRun,
    layout_options: LayoutOptions,
    report: Report,
    optimized: Option<OptimizedLayout>,
}

/// The field options of the layout at `scale` (the field's own when `None`).
fn field_options_at(mesh: &TriMesh, scale: Option<Scale>) -> FieldOptions {
    FieldOptions {
        scale: scale.map(|s| s.on(crate::scale::diagonal(mesh))),
        ..FieldOptions::default()
    }
}

/// The cross field of `mesh` on `features`, and the seconds it took.
fn field_of(
    mesh: &TriMesh,
    features: Features,
    options: &FieldOptions,
) -> Result<(CrossField, f64), Error> {
    let t = Instant::now();
    let field = cross_field_of_shape(mesh, features, options)?;
    Ok((field, t.elapsed().as_secs_f64()))
}

/// The report's `input` ([`input_report`]) and `field` sections and timings.
fn field_report(
    name: &str,
    mesh: &TriMesh,
    field: &CrossField,
    seconds: f64,
    start: Instant,
) -> Report {
    let mut report = Report::new();
    report.input = Some(input_report(name, mesh, field.features()));
    report.field = Some(FieldReport::from_field(field));
    report.timings_s.field = Some(seconds);
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    report.peak_memory_bytes = peak_memory_bytes();
    report
}

/// The report's `input` section of `mesh` with `features`. Sharp edges are counted at
/// the feature angle, or at the `info` angle with features off.
fn input_report(name: &str, mesh: &TriMesh, features: &Features) -> InputReport {
    let mut input = InputReport::from_mesh(
        name,
        mesh,
        features.angle_deg().unwrap_or(INFO_SHARP_ANGLE_DEG),
    );
    input.feature_curves = features.angle_deg().map(|_| features.curves().len());
    input
}

/// Carries `output`, computed on `proxy`, back onto `input`: the optimized layout's
/// nodes and arcs move to the nearest points of the input (the proxy keeps the input's
/// features and boundary, so that the nearest point is the corresponding one), the quad
/// mesh's vertices too ([`quads_onto_surface`]) and its quality is measured again there,
/// every input triangle gets its patch ([`patch_of_input_face`]), and the report's
/// `input` section becomes `input_report`, of the input, with the proxy's size.
fn carry_back(output: &mut Output, mut proxy: Proxy, input: &TriMesh, input_report: InputReport) {
    let layout_surface = SurfaceIndex::new(&output.run.layout.mesh);
    proxy.patch_of_input_face =
        patch_of_input_face(input, &layout_surface, output.delivered().face_patch());
    let index = SurfaceIndex::new(input);
    if let Some(optimized) = output.optimized.as_mut() {
        onto_surface(&index, &mut optimized.nodes);
        for arc in &mut optimized.arcs {
            onto_surface(&index, arc);
        }
    }
    if let Some(Ok(quads)) = output.quad_mesh.as_mut() {
        let layout_mesh = &output.run.layout.mesh;
        let kept = quads_onto_surface(&index, quads, layout_mesh);
        if kept > 0 {
            output
                .warnings
                .push(Warning::QuadsOffInput { vertices: kept });
        }
        if let Some(section) = output.report.quad_mesh.as_mut() {
            let quality = quads.quality(layout_mesh);
            section.scaled_jacobian_min = quality.scaled_jacobian_min;
            section.scaled_jacobian_mean = quality.scaled_jacobian_mean;
        }
    }
    output.report.input = Some(InputReport {
        proxy_faces: Some(proxy.mesh.n_faces()),
        ..input_report
    });
    output.proxy = Some(proxy);
}

/// Optimizes the layout of `stages` (paper 5.4): refines it into the optimization's quad
/// mesh for `input_faces` triangles ([`OptimizeOptions::quads_per_triangle`], with
/// [`quad_mesh_of_run`], which may lay the same loops out again where corners fold) and
/// reads the optimized layout off it. The report's `layout` section then describes the
/// optimized layout, with the initial embedding's measures in `layout.initial`, and the
/// time goes to `primal`.
///
/// Returns the quad mesh, for a quad mesh asked for at the same edge length. When the
/// quad mesh cannot be made or folds, the initial embedding stays the delivered layout,
/// and a warning says why.
fn optimize_stage(
    stages: &mut Stages,
    input_faces: usize,
    start: Instant,
    watch: &Watch,
    warnings: &mut Vec<Warning>,
) -> Option<QuadMesh> {
    if !stages.run.layout.checks.valid {
        return None;
    }
    let t = Instant::now();
    let mut options = OptimizeOptions::default();
    options.quad_mesh.watch = watch.clone();
    let edge = options.edge_length_for(&stages.run.layout, input_faces);
    let outcome = quad_mesh_of_run(
        &mut stages.run,
        &stages.layout_options,
        edge,
        &options.quad_mesh,
    )
    .map_err(Into::into)
    .and_then(|quads| optimized_of(&stages.run.layout, quads, &stages.run.field, &options));
    let seconds = t.elapsed().as_secs_f64();
    let report = &mut stages.report;
    if let Some(p) = report.timings_s.primal.as_mut() {
        *p += seconds;
    }
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    report.peak_memory_bytes = peak_memory_bytes();
    match outcome {
        Ok((optimized, quads)) => {
            report.layout = Some(layout_report(&stages.run.layout, Some(&optimized)));
            if let Some(p) = report.params.as_mut() {
                p.optimized = true;
            }
            stages.optimized = Some(optimized);
            Some(quads)
        }
        Err(e) => {
            // The layout may have been laid out again: its report is that of the new one.
            report.layout = Some(layout_report(&stages.run.layout, None));
            warnings.push(Warning::NotOptimized {
                reason: e.to_string(),
            });
            None
        }
    }
}

/// Builds the quad mesh of the layout with quads of about `edge_length`, and fills the
/// report's `quad_mesh` section and timing. Where that lays the layout out again
/// ([`quad_mesh_of_run`]), the report's `layout` section is that of the new one. An
/// optimized layout is not laid out again: its geometry belongs to its own layout.
fn quad_stage(
    stages: &mut Stages,
    edge_length: f64,
    start: Instant,
    watch: &Watch,
) -> Result<QuadMesh, QuadMeshError> {
    let t = Instant::now();
    let options = QuadMeshOptions {
        watch: watch.clone(),
        ..QuadMeshOptions::default()
    };
    let quads = if stages.optimized.is_some() {
        quad_mesh(&stages.run.layout, edge_length, &options)?
    } else {
        let quads = quad_mesh_of_run(
            &mut stages.run,
            &stages.layout_options,
            edge_length,
            &options,
        )?;
        stages.report.layout = Some(layout_report(&stages.run.layout, None));
        quads
    };
    quad_report(stages, &quads, t, start);
    Ok(quads)
}

/// Fills the report's `quad_mesh` section for `quads`, made since `t`, and the timings.
fn quad_report(stages: &mut Stages, quads: &QuadMesh, t: Instant, start: Instant) {
    let layout = &stages.run.layout;
    let quality = quads.quality(&layout.mesh);
    let (arc_dev, corner_dev) = quads.layout_fidelity(layout, &stages.run.field);
    let report = &mut stages.report;
    report.quad_mesh = Some(QuadMeshReport {
        vertices: quads.n_vertices(),
        faces: quads.quads.len(),
        scaled_jacobian_min: quality.scaled_jacobian_min,
        scaled_jacobian_mean: quality.scaled_jacobian_mean,
        arc_field_deviation_deg_mean: arc_dev,
        corner_angle_deviation_deg_mean: corner_dev,
    });
    report.timings_s.quad_mesh = Some(t.elapsed().as_secs_f64());
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    report.peak_memory_bytes = peak_memory_bytes();
}

/// The `layout` section: of the optimized layout when there is one, with the initial
/// embedding's measures in `initial` either way.
fn layout_report(layout: &Layout, optimized: Option<&OptimizedLayout>) -> LayoutReport {
    let initial = initial_fidelity(layout);
    let delivered = optimized.map_or(initial, |o| o.fidelity);
    LayoutReport {
        nodes: layout.nodes.len(),
        irregular_nodes: layout.irregular_nodes(),
        arcs: layout.arcs.len(),
        patches: layout.patches.len(),
        all_patches_quads: layout.checks.all_patches_quads,
        euler_characteristic: layout.checks.euler_characteristic,
        valid: layout.checks.valid,
        arc_field_deviation_deg_mean: delivered.arc_field_deviation_deg_mean,
        corner_angle_deviation_deg_mean: delivered.corner_angle_deviation_deg_mean,
        arc_turning_deg_mean: delivered.arc_turning_deg_mean,
        feature_coverage: layout.feature_coverage(),
        uncovered_features: UncoveredFeatureReport::of(layout),
        initial: Some(initial),
    }
}

/// The `arrangement` section from the greedy's last flood fill.
fn arrangement_report(separation: &Separation) -> ArrangementReport {
    let arr = &separation.arrangement;
    ArrangementReport {
        intersections: arr.intersections(),
        segments: arr.segments(),
        regions: arr.regions().len(),
        irregular_regions: arr.irregular_regions(),
        all_regions_discs: arr.all_regions_discs(),
        valence_matches_index: arr.valence_matches_index(),
        unseparated_singularity_pairs: arr.unseparated_singularity_pairs(),
    }
}

/// The first problems of an invalid layout and how many there are, on one line.
pub fn problems_summary(problems: &[LayoutProblem]) -> String {
    const SHOWN: usize = 2;
    let one_line = |p: &LayoutProblem| {
        p.to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    match problems.len() {
        0 => "its checks failed without naming a problem".to_owned(),
        n => {
            let shown: Vec<String> = problems.iter().take(SHOWN).map(one_line).collect();
            let more = if n > SHOWN {
                format!(" (and {} more)", n - SHOWN)
            } else {
                String::new()
            };
            let noun = if n == 1 { "problem" } else { "problems" };
            format!("{n} {noun}: {}{more}", shown.join("; "))
        }
    }
}
