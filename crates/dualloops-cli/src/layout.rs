//! `dualloops layout` (and `dualloops` with no subcommand): the whole pipeline, as far
//! as it is built.

use std::time::Instant;

use dualloops::field::FieldOptions;
use dualloops::report::{INFO_SHARP_ANGLE_DEG, ParamsReport};

use crate::cli::{Features, LayoutArgs};
use crate::error::CliError;
use crate::output::{OutputDir, print_json};
use crate::{field, input};

/// The k of the k-ring propagation graph (paper: 4).
const K_RING: u32 = 4;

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

fn pipeline(args: &LayoutArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let surface = input::load(args.input.as_deref())?;
    surface.require_closed_connected()?;
    let feature_angle = match args.features {
        Features::Off => None,
        Features::Angle(deg) => Some(deg),
    };
    let options = FieldOptions {
        feature_angle_deg: feature_angle,
        ..FieldOptions::default()
    };
    let run = field::compute(&surface, &options)?;
    let out = OutputDir::create(&args.output)?;
    field::write_outputs(&out, &run.field, false)?;
    let mut report = field::report(
        &surface,
        &run,
        feature_angle.unwrap_or(INFO_SHARP_ANGLE_DEG),
        start,
    );
    report.params = Some(ParamsReport {
        alpha: args.alpha,
        k_ring: K_RING,
        feature_angle_deg: feature_angle,
    });
    out.write_report(&report)?;
    if args.json {
        print_json(&report)?;
    }
    Err(CliError::Partial {
        what: "the loop stage of `dualloops layout`",
        done: format!(
            "the cross field was computed and report.json, singularities.obj and \
             preview.png written to {}",
            out.path().display()
        ),
    })
}
