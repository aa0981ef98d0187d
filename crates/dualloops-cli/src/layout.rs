//! `dualloops layout` (and `dualloops` with no subcommand): the library's pipeline
//! ([`dualloops::facade`]) on the input, and its files.

use std::path::Path;
use std::time::{Duration, Instant};

use dualloops::facade::{Error, Options, Pipeline};
use dualloops::field::CrossField;
use dualloops::mesh::io::ObjWriter;
use dualloops::{DVec3, Layouts};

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

/// Runs the pipeline on `surface` (each connected component on its own), showing its
/// steps on `progress`, and completes the report with the load time; a warning goes to
/// stderr unless `quiet`.
pub fn layout_surface(
    surface: &Surface,
    options: &Options,
    start: Instant,
    progress: &mut Progress,
    warn: &mut dyn FnMut(&str),
) -> Result<Layouts, CliError> {
    let detail = progress.detail();
    let mut layouts = Pipeline::new(options)
        .named(surface.name.as_str())
        .on_step(|step| progress.stage(step.name()))
        .on_progress(detail)
        .run_components(&surface.mesh)
        .map_err(|e| CliError::of_layout(&surface.name, e))?;
    let several = layouts.parts.len() > 1;
    for (c, part) in layouts.parts.iter().enumerate() {
        for w in &part.output.warnings {
            if several {
                warn(&format!(
                    "component {} of {}: {w}",
                    c + 1,
                    layouts.parts.len()
                ));
            } else {
                warn(&w.to_string());
            }
        }
    }
    let timings = &mut layouts.report.timings_s;
    timings.load = Some(surface.load_seconds);
    timings.total = Some(start.elapsed().as_secs_f64());
    Ok(layouts)
}

fn pipeline(args: &LayoutArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let mut progress = Progress::stderr(args.quiet);
    progress.stage("load");
    let surface = input::load(args.input.as_deref())?;
    let quiet = args.quiet;
    let layouts = layout_surface(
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
    let mut files = files(&layouts, &args.output)?;
    if let Some(quads) = quads_obj(&layouts) {
        files.push(("quads.obj", quads));
    }
    let out = OutputDir::create(&args.output)?;
    for (name, bytes) in &files {
        out.write(name, bytes)?;
    }
    // Last, so that a report.json on disk means the other files are there too.
    out.write_report(&layouts.report)?;
    progress.finish();
    if args.json {
        print_json(&layouts.report)?;
    }
    match layouts.check() {
        Err(e) if matches!(e.root(), Error::InvalidLayout { .. }) => {
            return Err(CliError::Stage {
                stage: "layout",
                message: format!(
                    "{}; all files were written to {}",
                    e.message(),
                    out.path().display()
                ),
            });
        }
        Err(e) => return Err(CliError::of_layout(&surface.name, e)),
        Ok(()) => {}
    }
    if !args.quiet && !args.json {
        print_summary(&surface.name, &layouts, &files, out.path());
    }
    Ok(())
}

/// The run's one-line summary (one per component when there are several), then the
/// feature coverage when some of it is off the arcs.
fn print_summary(name: &str, layouts: &Layouts, files: &[(&str, Vec<u8>)], out: &Path) {
    let several = layouts.parts.len() > 1;
    let wrote = format!(
        "wrote {} and report.json to {}",
        files
            .iter()
            .map(|(name, _)| *name)
            .collect::<Vec<_>>()
            .join(", "),
        out.display()
    );
    for (c, part) in layouts.parts.iter().enumerate() {
        let output = &part.output;
        let l = output.layout();
        let subdivided = match output.run.subdivisions {
            0 => String::new(),
            1 => " (on the surface subdivided once, to give the loops room)".to_owned(),
            n => format!(" (on the surface subdivided {n} times, to give the loops room)"),
        };
        let what = if several {
            format!("{name}, component {} of {}", c + 1, layouts.parts.len())
        } else {
            name.to_owned()
        };
        let end = if several {
            String::new()
        } else {
            format!("; {wrote}")
        };
        let paths = match output.paths().len() {
            0 => String::new(),
            1 => " and 1 dual path".to_owned(),
            n => format!(" and {n} dual paths"),
        };
        eprintln!(
            "{what}: {} quad patches, {} nodes ({} irregular), {} arcs from {} dual loops\
             {paths}{subdivided}{end}",
            l.patches.len(),
            l.nodes.len(),
            l.irregular_nodes(),
            l.arcs.len(),
            output.loops().len(),
        );
    }
    if several {
        eprintln!(
            "{name}: {} components, {} quad patches in all; {wrote}",
            layouts.parts.len(),
            layouts.patches(),
        );
    }
    if let Some(layout) = &layouts.report.layout {
        print_feature_coverage(layout);
    }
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

/// The name and contents of every output file but `report.json` and `quads.obj`, all
/// computed before any is written, so that a failure leaves the output folder as it was.
///
/// `view.html` shows the quads too, and the report as it stands (complete but for the
/// writing's own time).
fn files(layouts: &Layouts, output: &Path) -> Result<Vec<(&'static str, Vec<u8>)>, CliError> {
    let fields: Vec<&CrossField> = layouts.parts.iter().map(|p| p.output.field()).collect();
    let mesh = layouts.surface();
    let colours = layout_files::joined_face_colours(layouts);
    let ply = layout_files::patches_ply(&mesh, &layouts.face_patch(), layouts.patches(), &colours)
        .map_err(|source| CliError::Output {
            path: output.join("patches.ply"),
            source,
        })?;
    let arcs = layouts.arc_polylines();
    let nodes = layouts.node_positions();
    let singularities: Vec<(DVec3, i32)> = layouts.singularities();
    let quads = layouts.quads();
    let view = view::view_html(&ViewScene {
        mesh: &mesh,
        face_colours: &colours,
        arcs: &arcs,
        nodes: &nodes,
        singularities: &singularities,
        quads: quads
            .as_ref()
            .map(|q| (q.positions.as_slice(), q.quads.as_slice())),
        report: &layouts.report,
    })
    .map_err(|e| CliError::Stage {
        stage: "viewer",
        message: e.to_string(),
    })?;
    Ok(vec![
        ("singularities.obj", field::singularities_obj(&fields)),
        ("loops.obj", loops_obj(layouts)),
        ("layout.obj", layout_files::layout_obj(layouts)),
        ("patches.ply", ply),
        (
            "preview.png",
            layout_files::layout_preview(&mesh, &colours, &arcs, &fields)?,
        ),
        ("view.html", view),
    ])
}

/// `quads.obj`: the quad mesh (all components', [`Layouts::quads`]), its quads grouped
/// `g patch_N` by layout patch; `None` without one.
fn quads_obj(layouts: &Layouts) -> Option<Vec<u8>> {
    let quads = layouts.quads()?;
    let mut obj = ObjWriter::new();
    let edge = match quads.edge_lengths.as_slice() {
        [one] => one.to_string(),
        all => all
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    };
    obj.comment(&format!(
        "dualloops quad mesh: {} vertices, {} quads; the first {} vertices are the \
         layout's nodes; target edge length {edge}",
        quads.positions.len(),
        quads.quads.len(),
        quads.nodes,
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
    Some(obj.finish())
}

/// The loops as closed polylines, one object each, numbered on from one component to
/// the next; on a surface with boundary its dual paths follow as open polylines.
fn loops_obj(layouts: &Layouts) -> Vec<u8> {
    let mut obj = ObjWriter::new();
    let count: usize = layouts
        .parts
        .iter()
        .map(|p| p.output.loops().len() + p.output.paths().len())
        .sum();
    obj.comment(&format!("{count} dual loops"));
    let mut i = 0;
    for part in &layouts.parts {
        let mesh = part.output.field().mesh();
        let loops = part
            .output
            .loops()
            .iter()
            .map(|l| (&l.vertices, l.cost, true));
        let paths = part
            .output
            .paths()
            .iter()
            .map(|p| (&p.vertices, p.cost, false));
        for (vertices, cost, closed) in loops.chain(paths) {
            obj.object(&format!("loop_{i}"));
            i += 1;
            if closed {
                obj.comment(&format!("c_alpha cost {cost}"));
            } else {
                obj.comment(&format!(
                    "dual path, boundary to boundary; c_alpha cost {cost}"
                ));
            }
            let mut ids: Vec<_> = vertices
                .iter()
                .map(|&v| obj.vertex(mesh.position(v)))
                .collect();
            if let (true, Some(&first)) = (closed, ids.first()) {
                ids.push(first);
            }
            obj.polyline(&ids);
        }
    }
    obj.finish()
}
