//! `dualloops layout` (and `dualloops` with no subcommand): the library's pipeline
//! ([`dualloops::facade`]) on the input, and its files.

use std::path::Path;
use std::time::{Duration, Instant};

use dualloops::DVec3;
use dualloops::facade::{Error, Options, Output, Pipeline};
use dualloops::field::CrossField;
use dualloops::mesh::io::ObjWriter;
use dualloops::propagate::Loop;
use dualloops::quadmesh::QuadMesh;

use crate::cli::LayoutArgs;
use crate::error::CliError;
use crate::input::Surface;
use crate::output::{OutputDir, print_json};
use crate::progress::Progress;
use crate::view::{self, ViewScene};
use crate::{field, input, layout_files};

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

/// The library's options for the command line's.
fn options(args: &LayoutArgs) -> Options {
    let mut options = Options::default()
        .with_features(args.features)
        .with_alpha(args.alpha)
        .with_extra_loops(args.extra_loops)
        .with_optimize(!args.no_optimize)
        .with_quad_mesh(args.quad_mesh);
    if let Some(scale) = args.scale {
        options = options.with_scale(scale);
    }
    if let Some(n) = args.patches {
        options = options.with_target_patches(n as usize);
    }
    if let Some(e) = args.edge_length {
        options = options.with_edge_length(e);
    }
    // A limit too long for a `Duration` is none.
    if let Some(limit) = args
        .time_limit
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
    {
        options = options.with_time_limit(limit);
    }
    options
}

/// Runs the pipeline on `surface`, showing its steps on `progress`, and completes the
/// report with the load time; a warning goes to stderr unless `quiet`.
pub fn layout_surface(
    surface: &Surface,
    options: &Options,
    start: Instant,
    progress: &mut Progress,
    warn: &mut dyn FnMut(&str),
) -> Result<Output, CliError> {
    let detail = progress.detail();
    let mut output = Pipeline::new(options)
        .named(surface.name.as_str())
        .on_step(|step| progress.stage(step.name()))
        .on_progress(detail)
        .run(&surface.mesh)
        .map_err(|e| CliError::of_layout(&surface.name, e))?;
    for w in &output.warnings {
        warn(&w.to_string());
    }
    let timings = &mut output.report.timings_s;
    timings.load = Some(surface.load_seconds);
    timings.total = Some(start.elapsed().as_secs_f64());
    Ok(output)
}

fn pipeline(args: &LayoutArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let mut progress = Progress::stderr(args.quiet);
    progress.stage("load");
    let surface = input::load(args.input.as_deref())?;
    let quiet = args.quiet;
    let output = layout_surface(
        &surface,
        &options(args),
        start,
        &mut progress,
        &mut |message| {
            if !quiet {
                eprintln!("warning: {message}");
            }
        },
    )?;
    progress.stage("writing");
    let quad_mesh = output.quads();
    let mut files = files(&output, quad_mesh, &args.output)?;
    if let Some(q) = quad_mesh {
        files.push(("quads.obj", quads_obj(q)));
    }
    let out = OutputDir::create(&args.output)?;
    for (name, bytes) in &files {
        out.write(name, bytes)?;
    }
    // Last, so that a report.json on disk means the other files are there too.
    out.write_report(&output.report)?;
    progress.finish();
    if args.json {
        print_json(&output.report)?;
    }
    match output.check() {
        Err(Error::InvalidLayout { summary }) => {
            return Err(CliError::Stage {
                stage: "layout",
                message: format!(
                    "the layout is not valid: {summary}; all files were written to {}",
                    out.path().display()
                ),
            });
        }
        Err(e) => return Err(CliError::of_layout(&surface.name, e)),
        Ok(()) => {}
    }
    if !args.quiet && !args.json {
        let l = output.layout();
        let subdivided = match output.run.subdivisions {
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
            output.loops().len(),
            files
                .iter()
                .map(|(name, _)| *name)
                .collect::<Vec<_>>()
                .join(", "),
            out.path().display()
        );
        if let Some(layout) = &output.report.layout {
            print_feature_coverage(layout);
        }
    }
    Ok(())
}

/// With features on and some of their length off the arcs: how much, and the worst
/// curve, so the user knows to look at `layout.uncovered_features`.
fn print_feature_coverage(layout: &dualloops::report::LayoutReport) {
    let (Some(coverage), Some(uncovered)) = (layout.feature_coverage, &layout.uncovered_features)
    else {
        return;
    };
    let Some(worst) = uncovered.first() else {
        return;
    };
    let cause = serde_json::to_value(worst.cause)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default();
    eprintln!(
        "features: {:.1} % of the sharp-feature length lies on arcs; {} curve{} not wholly on \
         them (the longest part off: {}, {:.3} of its {:.3}, {cause}); see \
         layout.uncovered_features in report.json",
        100.0 * coverage,
        uncovered.len(),
        if uncovered.len() == 1 { "" } else { "s" },
        worst.name,
        worst.length,
        worst.curve_length,
    );
}

/// The name and contents of every output file but `report.json`, all computed before
/// any is written, so that a failure leaves the output folder as it was.
///
/// `view.html` shows `quads` too, and the report as it stands (complete but for the
/// writing's own time).
fn files(
    run: &Output,
    quads: Option<&QuadMesh>,
    output: &Path,
) -> Result<Vec<(&'static str, Vec<u8>)>, CliError> {
    let field = run.field();
    let delivered = run.delivered();
    let colours = layout_files::face_colours(delivered);
    let ply =
        layout_files::patches_ply(delivered, &colours).map_err(|source| CliError::Output {
            path: output.join("patches.ply"),
            source,
        })?;
    let arcs = delivered.arc_polylines();
    let nodes = delivered.node_positions();
    let singularities: Vec<(DVec3, i32)> = run.singularities();
    let view = view::view_html(&ViewScene {
        mesh: &delivered.layout.mesh,
        face_colours: &colours,
        arcs: &arcs,
        nodes: &nodes,
        singularities: &singularities,
        quads: quads.map(|q| (q.positions.as_slice(), q.quads.as_slice())),
        report: &run.report,
    })
    .map_err(|e| CliError::Stage {
        stage: "viewer",
        message: e.to_string(),
    })?;
    Ok(vec![
        ("singularities.obj", field::singularities_obj(field)),
        ("loops.obj", loops_obj(field, run.loops())),
        ("layout.obj", layout_files::layout_obj(delivered)),
        ("patches.ply", ply),
        (
            "preview.png",
            layout_files::layout_preview(delivered, field, &colours)?,
        ),
        ("view.html", view),
    ])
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
