//! `dualloops bench`: one row per mesh, with the columns of the paper's table.

use std::time::Instant;

use dualloops::Options;
use dualloops::report::Report;

use crate::cli::BenchArgs;
use crate::error::CliError;
use crate::input;
use crate::layout::layout_surface;
use crate::output::print_json;
use crate::progress::Progress;

/// Runs `dualloops bench` (default parameters, the layout optimized as `dualloops
/// layout` delivers it) on every file. An invalid layout is a
/// `false` in the valid column, not an error. A mesh that cannot be read, or on which
/// a stage cannot finish, gets an `error` row and its message on stderr; the other
/// meshes are still run, and the run then fails with the first such error.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let mut reports: Vec<Report> = Vec::new();
    let mut first_error: Option<CliError> = None;
    // Transient: kept stage lines would interleave with the table rows on a terminal.
    let mut progress = Progress::stderr(false).transient();
    if !args.json {
        println!(
            "{:<24} {:>8} {:>13} {:>6} {:>6} {:>8} {:>6} {:>9}",
            "name", "faces", "singularities", "loops", "nodes", "patches", "valid", "seconds"
        );
    }
    for path in &args.files {
        let start = Instant::now();
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        progress.set_prefix(&format!("{name}: "));
        progress.stage("load");
        let outcome = input::load(Some(path)).and_then(|surface| {
            // As `dualloops layout` delivers it: optimized.
            let output = layout_surface(
                &surface,
                &Options::default(),
                start,
                &mut progress,
                &mut |message| eprintln!("warning: {name}: {message}"),
            )?;
            Ok((surface, output.report))
        });
        progress.finish();
        let (surface, report) = match outcome {
            Ok(done) => done,
            Err(e) => {
                // The other meshes still get their rows; the run fails at the end.
                eprintln!("error: {e}");
                if !args.json {
                    println!("{name:<24} {:>8}", "error");
                }
                first_error.get_or_insert(e);
                continue;
            }
        };
        if !args.json {
            let layout = report.layout.as_ref();
            println!(
                "{:<24} {:>8} {:>13} {:>6} {:>6} {:>8} {:>6} {:>9.2}",
                name,
                surface.mesh.n_faces(),
                report.field.as_ref().map_or(0, |f| f.singularities),
                report.loops.as_ref().map_or(0, |l| l.count),
                layout.map_or(0, |l| l.nodes),
                layout.map_or(0, |l| l.patches),
                layout.is_some_and(|l| l.valid),
                start.elapsed().as_secs_f64()
            );
        }
        reports.push(report);
    }
    if args.json {
        print_json(&reports)?;
    }
    first_error.map_or(Ok(()), Err)
}
