//! `dualloops layout` (and `dualloops` with no subcommand): the whole pipeline, as far
//! as it is built.

use std::time::Instant;

use dualloops::covering::Covering;
use dualloops::field::{CrossField, FieldOptions};
use dualloops::mesh::io::ObjWriter;
use dualloops::preview::{PreviewOptions, Scene, render_png};
use dualloops::propagate::{Loop, PropagationGraph, PropagationOptions};
use dualloops::report::{
    ArrangementReport, INFO_SHARP_ANGLE_DEG, LoopsReport, ParamsReport, Report, peak_memory_bytes,
};
use dualloops::separate::{Separation, SeparationOptions, loop_deviation, separate};

use crate::cli::{Features, LayoutArgs};
use crate::error::CliError;
use crate::input::Surface;
use crate::output::{OutputDir, print_json};
use crate::{field, input};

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

/// The stages that are built, run on one surface: the field, the dual loops, and the
/// report with every section they fill.
pub struct Stages {
    /// The cross field (on the possibly refined mesh).
    pub field: CrossField,
    /// The dual loops and their arrangement.
    pub separation: Separation,
    /// The report so far.
    pub report: Report,
}

/// Runs the field and the loop stage on `surface`.
pub fn run_stages(
    surface: &Surface,
    alpha: f64,
    feature_angle: Option<f64>,
    start: Instant,
) -> Result<Stages, CliError> {
    let options = FieldOptions {
        feature_angle_deg: feature_angle,
        ..FieldOptions::default()
    };
    let run = field::compute(surface, &options)?;
    let t = Instant::now();
    let covering = Covering::new(&run.field);
    let covering_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let propagation = PropagationOptions {
        alpha,
        k_ring: K_RING,
    };
    let graph = PropagationGraph::new(&run.field, &covering, &propagation);
    let separation = separate(&run.field, &covering, &graph, &SeparationOptions::default())
        .map_err(|e| CliError::Stage {
            stage: "loops",
            message: e.to_string(),
        })?;
    let loops_seconds = t.elapsed().as_secs_f64();
    let mut report = field::report(
        surface,
        &run,
        feature_angle.unwrap_or(INFO_SHARP_ANGLE_DEG),
        start,
    );
    report.params = Some(ParamsReport {
        alpha,
        k_ring: K_RING,
        feature_angle_deg: feature_angle,
    });
    let (mean_dev, max_dev) = loop_deviation(&run.field, &covering, &separation.loops);
    report.loops = Some(LoopsReport {
        count: separation.loops.len(),
        total_cost: separation.loops.iter().map(|l| l.cost).sum(),
        extra_added: 0,
        extra_removed: 0,
        mean_abs_deviation_deg: mean_dev,
        max_abs_deviation_deg: max_dev,
    });
    report.arrangement = Some(arrangement_report(&separation));
    report.timings_s.covering = Some(covering_seconds);
    report.timings_s.loops = Some(loops_seconds);
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    report.peak_memory_bytes = peak_memory_bytes();
    Ok(Stages {
        field: run.field,
        separation,
        report,
    })
}

fn pipeline(args: &LayoutArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let surface = input::load(args.input.as_deref())?;
    surface.require_closed_connected()?;
    let feature_angle = match args.features {
        Features::Off => None,
        Features::Angle(deg) => Some(deg),
    };
    let stages = run_stages(&surface, args.alpha, feature_angle, start)?;
    let (field, separation) = (&stages.field, &stages.separation);
    let out = OutputDir::create(&args.output)?;
    field::write_outputs(&out, field, false)?;
    out.write("loops.obj", &loops_obj(field, &separation.loops))?;
    out.write("preview.png", &loops_preview(field, &separation.loops)?)?;
    out.write_report(&stages.report)?;
    if args.json {
        print_json(&stages.report)?;
    }
    let a = stages.report.arrangement.clone().unwrap_or_default();
    Err(CliError::Partial {
        what: "the primal layout stage of `dualloops layout`",
        done: format!(
            "{} dual loops separate {} singularities into {} regions (all discs: {}, \
             unseparated pairs: {}); report.json, loops.obj, singularities.obj and \
             preview.png written to {}",
            separation.loops.len(),
            field.singularities().len(),
            a.regions,
            a.all_regions_discs,
            a.unseparated_singularity_pairs,
            out.path().display()
        ),
    })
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

/// The surface with its loops (a colour per loop) and singularities.
fn loops_preview(field: &CrossField, loops: &[Loop]) -> Result<Vec<u8>, CliError> {
    let mesh = field.mesh();
    let polylines = loops
        .iter()
        .enumerate()
        .map(|(i, lp)| {
            let mut points: Vec<_> = lp.vertices.iter().map(|&v| mesh.position(v)).collect();
            if let Some(&first) = points.first() {
                points.push(first);
            }
            (points, palette(i), 2.0)
        })
        .collect();
    let points = field::singularity_points(field);
    let scene = Scene {
        mesh: Some(mesh),
        polylines,
        points,
        ..Scene::default()
    };
    render_png(&scene, &PreviewOptions::default()).map_err(|e| CliError::Stage {
        stage: "preview",
        message: e.to_string(),
    })
}

/// Distinct dark colours for lines.
fn palette(i: usize) -> [u8; 3] {
    const COLOURS: [[u8; 3]; 8] = [
        [31, 119, 180],
        [214, 39, 40],
        [44, 160, 44],
        [148, 103, 189],
        [255, 127, 14],
        [23, 190, 207],
        [140, 86, 75],
        [188, 189, 34],
    ];
    COLOURS[i % COLOURS.len()]
}
