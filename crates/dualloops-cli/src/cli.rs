//! Command-line arguments, as specified in `CONTRACT.md`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use dualloops::facade::{DEFAULT_ALPHA, FeatureChoice, ParseError, Scale};

/// Coarse quad layouts that follow principal curvature (Dual Loops Meshing).
///
/// With no subcommand, `dualloops [INPUT]` is `dualloops layout [INPUT]`; with no INPUT
/// it runs on the built-in demo surface and writes to ./dualloops-out/.
#[derive(Debug, Parser)]
#[command(
    name = "dualloops",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    /// The command; `layout` when omitted.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of the default `layout` command.
    #[command(flatten)]
    pub layout: LayoutArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build the quad layout of a surface (the default command).
    Layout(LayoutArgs),
    /// Mesh statistics and validation, nothing else.
    Info(InfoArgs),
    /// The cross field and its singularities only.
    Field(FieldArgs),
    /// One table row per mesh, like the paper's table.
    Bench(BenchArgs),
}

/// Arguments of `dualloops layout`.
#[derive(Debug, Args, Clone)]
pub struct LayoutArgs {
    /// Input surface (.obj, .off, .ply, .stl); the built-in demo surface when omitted.
    pub input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "dualloops-out")]
    pub output: PathBuf,
    /// Anisotropy α ≥ 1 of the loop cost c_α.
    #[arg(long, default_value_t = DEFAULT_ALPHA, value_parser = parse_alpha)]
    pub alpha: f64,
    /// Sharp features: edges with a dihedral angle above DEG degrees become feature
    /// curves that the field, the loops and the arcs follow; `off` for none. By default
    /// (`auto`) features are on at 60° when the surface has sharp edges: when its
    /// curves at 60° (pieces shorter than 3% of the bounding-box diagonal dropped) are
    /// at least one bounding-box diagonal long.
    #[arg(long, default_value = "auto", value_name = "DEG|off", value_parser = parse_features)]
    pub features: FeatureChoice,
    /// The feature size the layout resolves: in model units, or with `%` as a
    /// percentage of the bounding-box diagonal (e.g. `2%`). Larger gives fewer (or
    /// equal) singularities and patches. Default: 2% of the diagonal.
    #[arg(long, value_name = "S|S%", value_parser = parse_scale, conflicts_with = "patches")]
    pub scale: Option<Scale>,
    /// Aim at about N patches: the scale is searched (each try is a whole layout run, so
    /// this takes several times as long). Exclusive with `--scale`.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub patches: Option<u32>,
    /// Add extra loops that improve alignment (paper section 6).
    #[arg(long)]
    pub extra_loops: bool,
    /// Deliver the layout's initial embedding (arcs along the surface's edges), without
    /// the optimization of paper 5.4 that moves the nodes and smooths the arcs on a quad
    /// mesh refined from the layout: faster.
    #[arg(long)]
    pub no_optimize: bool,
    /// Also refine the layout into a quad mesh (quads.obj).
    #[arg(long)]
    pub quad_mesh: bool,
    /// Target edge length of the quad mesh; implies `--quad-mesh` (default: the one
    /// that gives about half as many quads as the input has triangles).
    #[arg(long, value_parser = parse_positive)]
    pub edge_length: Option<f64>,
    /// Stop after this many seconds with exit 1 and a message that names the stage
    /// and what it had done (e.g. the loops added so far); no files are written.
    /// Default: no limit.
    #[arg(long, value_name = "SECONDS", value_parser = parse_positive)]
    pub time_limit: Option<f64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Print report.json to stdout and nothing else there.
    #[arg(long)]
    pub json: bool,
    /// No progress or messages on stderr (errors are still printed).
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `dualloops info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Input surface; the built-in demo surface when omitted.
    pub input: Option<PathBuf>,
    /// Print the report as JSON to stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `dualloops field`.
#[derive(Debug, Args)]
pub struct FieldArgs {
    /// Input surface; the built-in demo surface when omitted.
    pub input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "dualloops-out")]
    pub output: PathBuf,
    /// Print report.json to stdout and nothing else there.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `dualloops bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The meshes to run.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print a JSON array of the reports.
    #[arg(long)]
    pub json: bool,
}

fn parse_scale(s: &str) -> Result<Scale, String> {
    s.parse().map_err(|e: ParseError| e.to_string())
}

fn parse_features(s: &str) -> Result<FeatureChoice, String> {
    s.parse().map_err(|e: ParseError| e.to_string())
}

fn parse_alpha(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a.is_finite() && a >= 1.0 => Ok(a),
        _ => Err(format!("expected a number α ≥ 1, got {s:?}")),
    }
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a positive number, got {s:?}")),
    }
}
