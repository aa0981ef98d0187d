//! `dualloops info`: mesh statistics and validation.

use std::io::Write;
use std::time::Instant;

use dualloops::mesh::Repairs;
use dualloops::report::{self, INFO_SHARP_ANGLE_DEG, InputReport, Report};
use serde::Serialize;

use crate::cli::InfoArgs;
use crate::error::CliError;
use crate::input::{self, Surface};
use crate::output::print_json;

/// What `info` adds to the contract's `input` section.
#[derive(Debug, Serialize)]
struct MeshInfo {
    components: usize,
    closed: bool,
    bounding_box: BoundingBox,
    mean_edge_length: f64,
    surface_area: f64,
    repairs: Repairs,
    repair_messages: Vec<String>,
}

#[derive(Debug, Serialize)]
struct BoundingBox {
    min: [f64; 3],
    max: [f64; 3],
}

/// The JSON printed by `info --json`: the report, plus an `info` section.
#[derive(Debug, Serialize)]
struct InfoJson {
    #[serde(flatten)]
    report: Report,
    info: MeshInfo,
}

/// Runs `dualloops info`.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let surface = input::load(args.input.as_deref())?;
    let mesh = &surface.mesh;
    let (lo, hi) = mesh.bounding_box();
    let info = MeshInfo {
        components: mesh.components().count,
        closed: mesh.is_closed(),
        bounding_box: BoundingBox {
            min: lo.to_array(),
            max: hi.to_array(),
        },
        mean_edge_length: mesh.mean_edge_length(),
        surface_area: mesh.area(),
        repairs: surface.repairs,
        repair_messages: surface.repairs.messages(),
    };
    let mut report = Report::new();
    report.input = Some(InputReport::from_mesh(
        &surface.name,
        mesh,
        INFO_SHARP_ANGLE_DEG,
    ));
    report.timings_s.load = Some(surface.load_seconds);
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    report.peak_memory_bytes = report::peak_memory_bytes();
    if args.json {
        print_json(&InfoJson { report, info })
    } else {
        let stdout = std::io::stdout();
        match print_human(&mut stdout.lock(), &surface, &report, &info) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output {
                path: "<stdout>".into(),
                source: e,
            }),
            _ => Ok(()),
        }
    }
}

fn print_human(
    out: &mut impl Write,
    surface: &Surface,
    report: &Report,
    info: &MeshInfo,
) -> std::io::Result<()> {
    let Some(input) = &report.input else {
        return Ok(());
    };
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let [x0, y0, z0] = info.bounding_box.min;
    let [x1, y1, z1] = info.bounding_box.max;
    writeln!(out, "{}", surface.name)?;
    writeln!(out, "  vertices              {}", input.vertices)?;
    writeln!(out, "  faces                 {}", input.faces)?;
    writeln!(out, "  edges                 {}", input.edges)?;
    writeln!(
        out,
        "  euler characteristic  {}",
        input.euler_characteristic
    )?;
    writeln!(out, "  genus                 {}", input.genus)?;
    writeln!(out, "  components            {}", info.components)?;
    writeln!(out, "  boundary loops        {}", input.boundary_loops)?;
    writeln!(out, "  closed                {}", yes_no(info.closed))?;
    writeln!(
        out,
        "  sharp edges (> {INFO_SHARP_ANGLE_DEG}°)   {}",
        input.sharp_edges
    )?;
    let g = |x: f64| format!("{x:.6}");
    writeln!(
        out,
        "  bounding box          [{}, {}, {}] to [{}, {}, {}]",
        g(x0),
        g(y0),
        g(z0),
        g(x1),
        g(y1),
        g(z1)
    )?;
    writeln!(
        out,
        "  size                  {} x {} x {}",
        g(x1 - x0),
        g(y1 - y0),
        g(z1 - z0)
    )?;
    writeln!(out, "  surface area          {}", g(info.surface_area))?;
    writeln!(out, "  mean edge length      {}", g(info.mean_edge_length))?;
    if info.repair_messages.is_empty() {
        writeln!(out, "  repaired              nothing")?;
    } else {
        for (i, m) in info.repair_messages.iter().enumerate() {
            let label = if i == 0 { "repaired" } else { "" };
            writeln!(out, "  {label:<22}{m}")?;
        }
    }
    Ok(())
}
