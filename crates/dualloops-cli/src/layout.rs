//! `dualloops layout` (and `dualloops` with no subcommand): the whole pipeline, from
//! the surface to the quad layout and its files.

use std::path::Path;
use std::time::Instant;

use dualloops::DVec3;
use dualloops::extra::{ExtraLoopOptions, ExtraLoops, add_extra_loops};
use dualloops::features::{FeatureOptions, Features};
use dualloops::field::{CrossField, FieldOptions};
use dualloops::mesh::io::ObjWriter;
use dualloops::optimize::{OptimizeOptions, OptimizedLayout, initial_fidelity, optimized_of};
use dualloops::pipeline::{
    LayoutRun, PipelineError, PipelineOptions, Stage, loops_and_layout, quad_mesh_of_run,
};
use dualloops::primal::{Layout, LayoutOptions, LayoutProblem};
use dualloops::propagate::{Loop, PropagationOptions};
use dualloops::quadmesh::{
    QuadMesh, QuadMeshError, QuadMeshOptions, default_edge_length, quad_mesh,
};
use dualloops::report::{
    ArrangementReport, LayoutReport, LoopsReport, ParamsReport, QuadMeshReport, Report,
    peak_memory_bytes,
};
use dualloops::separate::SeparationOptions;
use dualloops::separate::{Separation, loop_deviation};

use crate::cli::{FeatureChoice, LayoutArgs, ScaleChoice};
use crate::error::CliError;
use crate::input::Surface;
use crate::layout_files::Delivered;
use crate::output::{OutputDir, print_json};
use crate::progress::Progress;
use crate::view::{self, ViewScene};
use crate::{field, input, layout_files};

/// The k of the k-ring propagation graph (paper: 4).
const K_RING: u32 = 4;

/// The anisotropy α of c_α when not given (paper: 30).
pub const DEFAULT_ALPHA: f64 = 30.0;

/// Runs the layout pipeline on the given thread count.
pub fn run(args: &LayoutArgs) -> Result<(), CliError> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(usize::from(n));
    }
    let pool = pool.build().map_err(|e| CliError::Stage {
        stage: "setup",
        message: format!("cannot start the worker threads: {e}"),
    })?;
    pool.install(|| pipeline(args))
}

/// The stages run on one surface: the field, the dual loops and the layout (on the
/// field's surface, subdivided if the loops needed room), and the report with every
/// section they fill.
pub struct Stages {
    /// The loops, their field and the layout.
    pub run: LayoutRun,
    /// The options the layout was built with.
    pub layout_options: LayoutOptions,
    /// The report.
    pub report: Report,
    /// The layout's optimized geometry (paper 5.4), once [`optimize_stage`] made it.
    pub optimized: Option<OptimizedLayout>,
}

impl Stages {
    /// The layout as delivered: optimized if it was, else the initial embedding.
    pub fn delivered(&self) -> Delivered<'_> {
        Delivered {
            layout: &self.run.layout,
            optimized: self.optimized.as_ref(),
        }
    }
}

/// Runs the field, loop and layout stages on `surface`, showing each on `progress`;
/// with `min_patches` above the layout's own count, loops are added until it has that
/// many ([`SeparationOptions::min_intersections`]).
#[allow(clippy::too_many_arguments)]
pub fn run_stages(
    surface: &Surface,
    alpha: f64,
    features: FeatureChoice,
    scale: Option<ScaleChoice>,
    min_patches: usize,
    extra_loops: bool,
    start: Instant,
    progress: &mut Progress,
) -> Result<Stages, CliError> {
    let mesh = &surface.mesh;
    let features = match features {
        FeatureChoice::Auto => Features::auto(mesh),
        FeatureChoice::Off => Features::none(mesh),
        FeatureChoice::Angle(deg) => Features::detect(mesh, &FeatureOptions::at_angle(deg)),
    };
    let feature_angle = features.angle_deg();
    progress.stage("field");
    let field_options = FieldOptions {
        scale: scale.map(|s| s.on(dualloops::scale::diagonal(mesh))),
        ..FieldOptions::default()
    };
    let scale = field_options.scale_on(mesh);
    let field_run = field::compute(surface, features, &field_options)?;
    let options = PipelineOptions {
        propagation: PropagationOptions {
            alpha,
            k_ring: K_RING,
        },
        separation: SeparationOptions {
            min_intersections: min_patches,
            ..SeparationOptions::default()
        },
        ..PipelineOptions::default()
    };
    // The field section first, so that the field itself can move on to the loops.
    let mut report = field::report(surface, &field_run, start);
    report.params = Some(ParamsReport {
        alpha,
        k_ring: K_RING,
        feature_angle_deg: feature_angle,
        scale,
        target_patches: None,
        optimized: false,
    });
    let stage_error = |e: PipelineError| CliError::Stage {
        stage: e.stage(),
        message: e.to_string(),
    };
    let mut run = loops_and_layout(field_run.field, &options, |stage| {
        progress.stage(match stage {
            Stage::Loops => "loops",
            Stage::Layout => "layout",
            Stage::Subdivide => "subdivide",
        });
    })
    .map_err(stage_error)?;
    let extra = if extra_loops {
        progress.stage("extra loops");
        let t = Instant::now();
        let extra = add_extra_loops(&mut run, &options, &ExtraLoopOptions::default())
            .map_err(stage_error)?;
        run.seconds.loops += t.elapsed().as_secs_f64();
        extra
    } else {
        ExtraLoops::default()
    };
    let loops = &run.separation.loops;
    let (mean_dev, max_dev) = loop_deviation(&run.field, &run.covering, loops);
    report.loops = Some(LoopsReport {
        count: loops.len(),
        total_cost: loops.iter().map(|l| l.cost).sum(),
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

/// Optimizes the layout of `stages` (paper 5.4): refines it into the optimization's quad
/// mesh for `input_faces` triangles ([`OptimizeOptions::quads_per_triangle`], with
/// [`quad_mesh_of_run`], which may lay the same loops out again where corners fold) and
/// reads the optimized layout off it. The report's `layout` section then describes the
/// optimized layout, with the initial embedding's measures in `layout.initial`, and the
/// time goes to `primal`.
///
/// Returns the quad mesh, for `--quad-mesh` at the same edge length. When the quad mesh
/// cannot be made or folds, the initial embedding stays the delivered layout, and
/// `warn` is told why.
pub fn optimize_stage(
    stages: &mut Stages,
    input_faces: usize,
    start: Instant,
    warn: &mut dyn FnMut(&str),
) -> Option<QuadMesh> {
    if !stages.run.layout.checks.valid {
        return None;
    }
    let t = Instant::now();
    let options = OptimizeOptions::default();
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
            warn(&format!(
                "the layout optimization failed ({e}); the initial embedding is delivered"
            ));
            None
        }
    }
}

fn pipeline(args: &LayoutArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let mut progress = Progress::stderr(args.quiet);
    progress.stage("load");
    let surface = input::load(args.input.as_deref())?;
    surface.require_closed_connected()?;
    let mut stages = match args.patches {
        None => run_stages(
            &surface,
            args.alpha,
            args.features,
            args.scale,
            0,
            args.extra_loops,
            start,
            &mut progress,
        )?,
        Some(target) => {
            let mut run = |scale: ScaleChoice, min_patches: usize, progress: &mut Progress| {
                run_stages(
                    &surface,
                    args.alpha,
                    args.features,
                    Some(scale),
                    min_patches,
                    args.extra_loops,
                    start,
                    progress,
                )
            };
            let mut stages = search_patches(target as usize, &mut run, &mut progress)?;
            if let Some(p) = stages.report.params.as_mut() {
                p.target_patches = Some(target as usize);
            }
            stages
        }
    };
    let input_faces = surface.mesh.n_faces();
    let optimization_quads = if args.no_optimize {
        None
    } else {
        progress.stage("optimize");
        let quiet = args.quiet;
        optimize_stage(&mut stages, input_faces, start, &mut |message| {
            if !quiet {
                eprintln!("warning: {message}");
            }
        })
    };
    // The quad mesh of a valid layout; a failure is reported after the layout's files
    // are written.
    let quads = (args.quad_mesh && stages.run.layout.checks.valid).then(|| {
        progress.stage("quad mesh");
        let edge = args.edge_length.unwrap_or_else(|| {
            default_edge_length(&stages.run.layout, input_faces, &QuadMeshOptions::default())
        });
        match optimization_quads {
            // The optimization's quad mesh is the one asked for.
            Some(quads) if quads.edge_length == edge => {
                let t = Instant::now();
                quad_report(&mut stages, &quads, t, start);
                Ok(quads)
            }
            _ => quad_stage(&mut stages, edge, start),
        }
    });
    progress.stage("writing");
    let quad_mesh = match &quads {
        Some(Ok(q)) => Some(q),
        _ => None,
    };
    let mut files = files(&stages, quad_mesh, &args.output)?;
    if let Some(q) = quad_mesh {
        files.push(("quads.obj", quads_obj(q)));
    }
    let out = OutputDir::create(&args.output)?;
    for (name, bytes) in &files {
        out.write(name, bytes)?;
    }
    // Last, so that a report.json on disk means the other files are there too.
    out.write_report(&stages.report)?;
    progress.finish();
    if args.json {
        print_json(&stages.report)?;
    }
    let checks = &stages.run.layout.checks;
    if !checks.valid {
        return Err(CliError::Stage {
            stage: "layout",
            message: format!(
                "the layout is not valid: {}; all files were written to {}",
                problems_summary(&checks.problems),
                out.path().display()
            ),
        });
    }
    if let Some(Err(e)) = quads {
        return Err(e);
    }
    if !args.quiet && !args.json {
        let l = &stages.run.layout;
        let subdivided = match stages.run.subdivisions {
            0 => String::new(),
            1 => " (on the surface subdivided once, to give the loops room)".to_owned(),
            n => format!(" (on the surface subdivided {n} times, to give the loops room)"),
        };
        eprintln!(
            "{}: {} quad patches, {} nodes ({} irregular), {} arcs from {} dual loops{subdivided}; \
             wrote {} and report.json to {}",
            surface.name,
            l.patches.len(),
            l.nodes.len(),
            l.irregular_nodes(),
            l.arcs.len(),
            stages.run.separation.loops.len(),
            files
                .iter()
                .map(|(name, _)| *name)
                .collect::<Vec<_>>()
                .join(", "),
            out.path().display()
        );
    }
    Ok(())
}

/// The scales `--patches` tries lie between these percentages of the bounding-box
/// diagonal.
const PATCH_SEARCH_PERCENT: [f64; 2] = [0.25, 16.0];

/// Most layout runs of the `--patches` search.
const PATCH_SEARCH_RUNS: usize = 8;

/// The layout whose patch count is nearest `target` (by ratio) among up to
/// [`PATCH_SEARCH_RUNS`] runs of `run`: a bisection on the logarithm of the scale,
/// which gives fewer patches the larger it is (not strictly: the count is a step
/// function with small dips, so the best run seen is kept, not the last). Valid layouts
/// are preferred over invalid ones. When no scale gives enough patches (the field has
/// too few singularities for them at any scale), the best run's scale is run again with
/// loops added up to `target` patches ([`SeparationOptions::min_intersections`]).
fn search_patches(
    target: usize,
    run: &mut impl FnMut(ScaleChoice, usize, &mut Progress) -> Result<Stages, CliError>,
    progress: &mut Progress,
) -> Result<Stages, CliError> {
    let miss = |patches: usize| {
        let (p, t) = (patches.max(1) as f64, target.max(1) as f64);
        (p / t).ln().abs()
    };
    let [mut lo, mut hi] = PATCH_SEARCH_PERCENT.map(f64::ln);
    let mut best: Option<Stages> = None;
    let better = |a: &Stages, b: &Stages| {
        let (la, lb) = (&a.run.layout, &b.run.layout);
        (!la.checks.valid, miss(la.patches.len())) < (!lb.checks.valid, miss(lb.patches.len()))
    };
    for _ in 0..PATCH_SEARCH_RUNS {
        let mid = 0.5 * (lo + hi);
        let stages = run(ScaleChoice::Percent(mid.exp()), 0, progress)?;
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
    let best = best.ok_or_else(|| CliError::Stage {
        stage: "layout",
        message: "the patch search made no run".into(),
    })?;
    let patches = best.run.layout.patches.len();
    if (patches as f64) >= REFINE_BELOW * target as f64 {
        return Ok(best);
    }
    let scale = best.report.params.as_ref().map(|p| p.scale);
    let Some(scale) = scale else {
        return Ok(best);
    };
    let refined = run(ScaleChoice::Length(scale), target, progress)?;
    Ok(if better(&refined, &best) {
        refined
    } else {
        best
    })
}

/// `--patches` adds loops when the best scale gives fewer than this fraction of the
/// patches asked for.
const REFINE_BELOW: f64 = 0.8;

/// The name and contents of every output file but `report.json`, all computed before
/// any is written, so that a failure leaves the output folder as it was.
///
/// `view.html` shows `quads` too, and the report as it stands (complete but for the
/// writing's own time).
fn files(
    stages: &Stages,
    quads: Option<&QuadMesh>,
    output: &Path,
) -> Result<Vec<(&'static str, Vec<u8>)>, CliError> {
    let field = &stages.run.field;
    let delivered = stages.delivered();
    let colours = layout_files::face_colours(delivered);
    let ply =
        layout_files::patches_ply(delivered, &colours).map_err(|source| CliError::Output {
            path: output.join("patches.ply"),
            source,
        })?;
    let arcs = delivered.arc_polylines();
    let nodes = delivered.node_positions();
    let singularities: Vec<(DVec3, i32)> = field
        .singularities()
        .iter()
        .map(|s| (field.mesh().position(s.vertex), s.index_quarters))
        .collect();
    let view = view::view_html(&ViewScene {
        mesh: &delivered.layout.mesh,
        face_colours: &colours,
        arcs: &arcs,
        nodes: &nodes,
        singularities: &singularities,
        quads: quads.map(|q| (q.positions.as_slice(), q.quads.as_slice())),
        report: &stages.report,
    })
    .map_err(|e| CliError::Stage {
        stage: "viewer",
        message: e.to_string(),
    })?;
    Ok(vec![
        ("singularities.obj", field::singularities_obj(field)),
        ("loops.obj", loops_obj(field, &stages.run.separation.loops)),
        ("layout.obj", layout_files::layout_obj(delivered)),
        ("patches.ply", ply),
        (
            "preview.png",
            layout_files::layout_preview(delivered, field, &colours)?,
        ),
        ("view.html", view),
    ])
}

/// The first problems of an invalid layout and how many there are, on one line.
fn problems_summary(problems: &[LayoutProblem]) -> String {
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

/// Builds the quad mesh of the layout with quads of about `edge_length`, and fills the
/// report's `quad_mesh` section and timing. Where that lays the layout out again
/// ([`quad_mesh_of_run`]), the report's `layout` section is that of the new one (the
/// files are written afterwards, from it too). An optimized layout is not laid out
/// again: its geometry belongs to its own layout.
fn quad_stage(stages: &mut Stages, edge_length: f64, start: Instant) -> Result<QuadMesh, CliError> {
    let t = Instant::now();
    let options = QuadMeshOptions::default();
    let stage_error = |e: QuadMeshError| CliError::Stage {
        stage: "quad mesh",
        message: e.to_string(),
    };
    let quads = if stages.optimized.is_some() {
        quad_mesh(&stages.run.layout, edge_length, &options).map_err(stage_error)?
    } else {
        let quads = quad_mesh_of_run(
            &mut stages.run,
            &stages.layout_options,
            edge_length,
            &options,
        )
        .map_err(stage_error)?;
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

/// `quads.obj`: the quad mesh, its quads grouped `g patch_N` by layout patch.
fn quads_obj(quads: &QuadMesh) -> Vec<u8> {
    let mut obj = ObjWriter::new();
    obj.comment(&format!(
        "dualloops quad mesh: {} vertices, {} quads; the first {} vertices are the \
         layout's nodes; target edge length {}",
        quads.n_vertices(),
        quads.quads.len(),
        quads.nodes,
        quads.edge_length
    ));
    let base = obj.vertices(&quads.positions);
    let mut current = u32::MAX;
    for (q, &p) in quads.quads.iter().zip(&quads.quad_patch) {
        if p != current {
            obj.group(&format!("patch_{p}"));
            current = p;
        }
        obj.face(&q.map(|v| base + v));
    }
    obj.finish()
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

/// The loops as closed polylines, one object each.
fn loops_obj(field: &CrossField, loops: &[Loop]) -> Vec<u8> {
    let mesh = field.mesh();
    let mut obj = ObjWriter::new();
    obj.comment(&format!("{} dual loops", loops.len()));
    for (i, lp) in loops.iter().enumerate() {
        obj.object(&format!("loop_{i}"));
        obj.comment(&format!("c_alpha cost {}", lp.cost));
        let mut ids: Vec<_> = lp
            .vertices
            .iter()
            .map(|&v| obj.vertex(mesh.position(v)))
            .collect();
        if let Some(&first) = ids.first() {
            ids.push(first);
        }
        obj.polyline(&ids);
    }
    obj.finish()
}
