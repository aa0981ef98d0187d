//! The layout's numbers per mesh, beside the paper's table (section 7): singularities,
//! loops, patches, validity, the field fidelity of the initial and the optimized
//! embedding, and the stages' times. For mesh files, or the built-in shapes when none are
//! given. With `--markdown FILE` it also writes the table as the results document
//! (`docs/RESULTS.md` is made this way).
//!
//! `cargo run --release --example layout_table -- [--markdown docs/RESULTS.md] FILE.obj...`
//!
//! The options are the CLI's defaults ([`Options::default`]): features `auto`, the
//! default scale, α = 30, k = 4, the optimization of paper 5.4.

use std::fmt::Write as _;
use std::path::Path;

use dualloops::mesh::io::load;
use dualloops::mesh::shapes;
use dualloops::report::paper_model;
use dualloops::{Options, TriMesh, layout};

const HEADER: &str = "| model | faces | singularities | loops | patches | valid | corner dev ° initial | corner dev ° optimized | arc turning ° | arc-field dev ° | field s | loops + layout s | optimize s |\n|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|";

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let markdown = match args.iter().position(|a| a == "--markdown") {
        Some(i) if i + 1 < args.len() => {
            let file = args.remove(i + 1);
            args.remove(i);
            Some(file)
        }
        Some(_) => {
            eprintln!("--markdown needs a file");
            std::process::exit(2);
        }
        None => None,
    };
    let mut inputs: Vec<(String, Result<TriMesh, String>)> = Vec::new();
    if args.is_empty() {
        inputs.push((
            "rounded_box".into(),
            Ok(shapes::rounded_box(dualloops::DVec3::ONE, 0.25, 8)),
        ));
        inputs.push(("torus".into(), Ok(shapes::torus(1.0, 0.4, 48, 16))));
        inputs.push(("demo".into(), Ok(shapes::demo())));
    }
    for path in &args {
        let name = Path::new(path)
            .file_stem()
            .map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        let mesh = load(Path::new(path))
            .map(|l| l.mesh)
            .map_err(|e| e.to_string());
        inputs.push((name, mesh));
    }
    println!("{HEADER}");
    let mut rows = Vec::new();
    for (name, mesh) in inputs {
        let row = match mesh {
            Ok(mesh) => row(&name, &mesh),
            Err(e) => format!("| {name} | error: {e} |"),
        };
        println!("{row}");
        rows.push(row);
    }
    if let Some(file) = markdown
        && let Err(e) = std::fs::write(&file, document(&rows))
    {
        eprintln!("{file}: {e}");
        std::process::exit(1);
    }
}

/// One table row: the whole default pipeline on `mesh`.
fn row(name: &str, mesh: &TriMesh) -> String {
    // Surfaces with boundary are not supported yet: say so in the table.
    if !mesh.is_closed() {
        return format!(
            "| {name} | {} | has a boundary: not supported yet |",
            mesh.n_faces()
        );
    }
    let output = match layout(mesh, &Options::default()) {
        Ok(output) => output,
        Err(e) => {
            return format!(
                "| {name} | {} | {} failed: {} |",
                mesh.n_faces(),
                e.stage().unwrap_or("input"),
                e.message()
            );
        }
    };
    let (run, report) = (&output.run, &output.report);
    let (sep, layout) = (&run.separation, &run.layout);
    for p in &layout.checks.problems {
        eprintln!("{name}: {p}");
    }
    for w in &output.warnings {
        eprintln!("{name}: {w}");
    }
    let n_singularities = report.field.as_ref().map_or(0, |f| f.singularities);
    let layout_report = report.layout.as_ref();
    let initial = layout_report.and_then(|l| l.initial).unwrap_or_default();
    let (corner, turning, arc_dev) = match (&output.optimized, layout_report) {
        (Some(_), Some(l)) => (
            format!("{:.1}", l.corner_angle_deviation_deg_mean),
            format!("{:.1}", l.arc_turning_deg_mean),
            format!("{:.1}", l.arc_field_deviation_deg_mean),
        ),
        _ => ("failed".into(), "—".into(), "—".into()),
    };
    let field_s = report.timings_s.field.unwrap_or(0.0);
    // The optimization's time is booked under `primal`, after the layout's own.
    let optimize_s = report.timings_s.primal.unwrap_or(0.0) - run.seconds.primal;
    let paper = paper_model(name);
    let with_paper = |ours: usize, theirs: Option<usize>| match theirs {
        Some(t) => format!("{ours} ({t})"),
        None => ours.to_string(),
    };
    format!(
        "| {name} | {} | {} | {} | {} | {} | {:.1} | {corner} | {turning} | {arc_dev} | {field_s:.2} | {:.2} | {optimize_s:.2} |",
        mesh.n_faces(),
        with_paper(n_singularities, paper.map(|p| p.singularities)),
        with_paper(sep.loops.len(), paper.map(|p| p.loops)),
        with_paper(layout.patches.len(), paper.map(|p| p.patches)),
        layout.checks.valid,
        initial.corner_angle_deviation_deg_mean,
        run.seconds.covering + run.seconds.loops + run.seconds.primal,
    )
}

/// The results document around the table's rows.
fn document(rows: &[String]) -> String {
    let mut out = String::new();
    let threads = rayon::current_num_threads();
    let _ = writeln!(
        out,
        "# Results\n\n\
         Generated by `cargo run --release -p dualloops --example layout_table -- --markdown \
         docs/RESULTS.md ../shared/meshes/*.obj` (the CLI's default options; {threads} \
         threads). Do not edit by hand: regenerate it.\n\n\
         In brackets, the paper's table (section 7) where it has the model. Corner \
         deviation: the mean deviation of the patches' corners from the ideal angle (90° at \
         a regular node), for the initial embedding and for the optimized layout that the \
         program delivers. Arc turning: the mean turning angle at the optimized arcs' \
         polyline vertices. Arc-field deviation: the optimized arcs' mean angle to the \
         nearest field direction. Times are wall-clock seconds of one run.\n"
    );
    let _ = writeln!(out, "{HEADER}");
    for r in rows {
        let _ = writeln!(out, "{r}");
    }
    out
}
