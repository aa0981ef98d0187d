//! `dualloops bench`: one row per mesh, with the columns of the paper's table.

use std::time::Instant;

use dualloops::report::Report;

use crate::cli::BenchArgs;
use crate::error::CliError;
use crate::input;
use crate::layout::{DEFAULT_ALPHA, run_stages};
use crate::output::print_json;
use crate::progress::Progress;

/// Runs `dualloops bench` (default parameters) on every file. An invalid layout is a
/// `false` in the valid column, not an error: the run fails only if a mesh cannot be
/// read or a stage cannot finish on it.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let mut reports: Vec<Report> = Vec::new();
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
        let surface = input::load(Some(path))?;
        surface.require_closed_connected()?;
        let report = run_stages(&surface, DEFAULT_ALPHA, None, start, &mut progress)?.report;
        progress.finish();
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
    Ok(())
}
