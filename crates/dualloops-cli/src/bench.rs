//! `dualloops bench`: one row per mesh, with the columns of the paper's table.

use std::time::Instant;

use dualloops::report::Report;

use crate::cli::BenchArgs;
use crate::error::CliError;
use crate::input;
use crate::layout::{DEFAULT_ALPHA, run_stages};
use crate::output::print_json;

/// Runs `dualloops bench` (default parameters): the stages that are built, on every
/// file, then says which
/// stage is missing (exit 1) so that no one mistakes the table for a finished one.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let mut reports: Vec<Report> = Vec::new();
    if !args.json {
        println!(
            "{:<24} {:>8} {:>13} {:>6} {:>6} {:>8} {:>6} {:>9}",
            "name", "faces", "singularities", "loops", "nodes", "patches", "valid", "seconds"
        );
    }
    for path in &args.files {
        let start = Instant::now();
        let surface = input::load(Some(path))?;
        surface.require_closed_connected()?;
        let report = run_stages(&surface, DEFAULT_ALPHA, None, start)?.report;
        if !args.json {
            let name = path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            println!(
                "{:<24} {:>8} {:>13} {:>6} {:>6} {:>8} {:>6} {:>9.2}",
                name,
                surface.mesh.n_faces(),
                report.field.as_ref().map_or(0, |f| f.singularities),
                report.loops.as_ref().map_or(0, |l| l.count),
                "-",
                "-",
                "-",
                start.elapsed().as_secs_f64()
            );
        }
        reports.push(report);
    }
    if args.json {
        print_json(&reports)?;
    }
    Err(CliError::Partial {
        what: "the primal layout stage of `dualloops bench`",
        done: "the columns shown as - are not computed yet".to_owned(),
    })
}
