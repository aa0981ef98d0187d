//! `dualloops field`: the cross field and its singularities only.

use std::time::Instant;

use dualloops::facade::FieldOutput;
use dualloops::field::CrossField;
use dualloops::mesh::io::ObjWriter;
use dualloops::preview::{PreviewOptions, Scene, render_png};
use dualloops::report::FieldReport;
use dualloops::{DVec3, Options, Pipeline};

use crate::cli::FieldArgs;
use crate::error::CliError;
use crate::input;
use crate::output::{OutputDir, print_json};

/// Writes `singularities.obj` and `preview.png` (and `field.obj` if `with_lines`).
pub fn write_outputs(
    out: &OutputDir,
    field: &CrossField,
    with_lines: bool,
) -> Result<(), CliError> {
    if with_lines {
        out.write("field.obj", &field_obj(field))?;
    }
    out.write("singularities.obj", &singularities_obj(&[field]))?;
    let png = render_png(&field_scene(field), &PreviewOptions::default()).map_err(|e| {
        CliError::Stage {
            stage: "preview",
            message: e.to_string(),
        }
    })?;
    out.write("preview.png", &png)
}

/// Runs `dualloops field`.
pub fn run(args: &FieldArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let surface = input::load(args.input.as_deref())?;
    let FieldOutput {
        field, mut report, ..
    } = Pipeline::new(&Options::default())
        .named(surface.name.as_str())
        .field(&surface.mesh)
        .map_err(|e| CliError::of_layout(&surface.name, e))?;
    report.timings_s.load = Some(surface.load_seconds);
    report.timings_s.total = Some(start.elapsed().as_secs_f64());
    let out = OutputDir::create(&args.output)?;
    write_outputs(&out, &field, true)?;
    out.write_report(&report)?;
    if args.json {
        print_json(&report)?;
    } else {
        let f = report
            .field
            .as_ref()
            .map_or_else(FieldReport::default, Clone::clone);
        eprintln!(
            "{}: {} singularities (+{} / -{}), index sum {} (Euler characteristic {}); wrote \
             field.obj, singularities.obj, preview.png and report.json to {}",
            surface.name,
            f.singularities,
            f.positive,
            f.negative,
            f.index_sum,
            surface.mesh.euler_characteristic(),
            out.path().display()
        );
    }
    Ok(())
}

/// Two short segments per face along the cross's directions, as long as the mean edge.
fn field_obj(field: &CrossField) -> Vec<u8> {
    let mesh = field.mesh();
    let half = 0.5 * mesh.mean_edge_length();
    let mut obj = ObjWriter::new();
    obj.comment("cross field: two segments per face, along directions 0 and 1");
    obj.object("field");
    for f in 0..mesh.n_faces() as u32 {
        let c = mesh.face_centroid(f);
        for k in 0..2 {
            let d = field.direction(f, k) * half;
            let a = obj.vertex(c - d);
            let b = obj.vertex(c + d);
            obj.polyline(&[a, b]);
        }
    }
    obj.finish()
}

/// The singular vertices of every field (one per component) as points, each with its
/// index in a comment (and its component, when there are several).
pub fn singularities_obj(fields: &[&CrossField]) -> Vec<u8> {
    let mut obj = ObjWriter::new();
    obj.comment(&format!(
        "{} cross-field singularities, index sum {}",
        fields
            .iter()
            .map(|f| f.singularities().len())
            .sum::<usize>(),
        fields.iter().map(|f| f.index_sum()).sum::<f64>()
    ));
    obj.object("singularities");
    for (c, field) in fields.iter().enumerate() {
        for s in field.singularities() {
            if fields.len() > 1 {
                obj.comment(&format!(
                    "component {} vertex {} index {}",
                    c + 1,
                    s.vertex,
                    s.index()
                ));
            } else {
                obj.comment(&format!("vertex {} index {}", s.vertex, s.index()));
            }
            let v = obj.vertex(field.mesh().position(s.vertex));
            obj.point(v);
        }
    }
    obj.finish()
}

/// The singularities as preview points: red for positive, blue for negative index.
pub fn singularity_points(field: &CrossField) -> Vec<(DVec3, [u8; 3], f64)> {
    field
        .singularities()
        .iter()
        .map(|s| {
            let colour = if s.index_quarters > 0 {
                [220, 40, 40]
            } else {
                [40, 80, 220]
            };
            (field.mesh().position(s.vertex), colour, 5.0)
        })
        .collect()
}

/// The surface with its singularities.
fn field_scene(field: &CrossField) -> Scene<'_> {
    let points = singularity_points(field);
    Scene {
        mesh: Some(field.mesh()),
        points,
        ..Scene::default()
    }
}
