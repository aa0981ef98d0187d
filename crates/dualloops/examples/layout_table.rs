//! Prints the layout stage's numbers for mesh files (or the built-in shapes when none
//! are given): loops, nodes, arcs, patches, validity, fidelity and the stage's time.
//!
//! `cargo run --release --example layout_table -- FILE.obj...`

use dualloops::TriMesh;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io::load;
use dualloops::mesh::shapes;
use dualloops::pipeline::{PipelineOptions, loops_and_layout};
use dualloops::separate::SeparationOptions;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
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
        let name = std::path::Path::new(path)
            .file_stem()
            .map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        let mesh = load(std::path::Path::new(path))
            .map(|l| l.mesh)
            .map_err(|e| e.to_string());
        inputs.push((name, mesh));
    }
    println!(
        "| model | faces | sing. | loops | unsep. pairs | nodes | irregular | arcs | patches | χ | valid | arc dev ° | corner dev ° | subdivided | loops s | layout s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|");
    for (name, mesh) in inputs {
        let mesh = match mesh {
            Ok(m) => m,
            Err(e) => {
                println!("| {name} | error: {e} |");
                continue;
            }
        };
        let Ok(field) = cross_field(&mesh, &FieldOptions::default()) else {
            println!("| {name} | field failed |");
            continue;
        };
        let n_singularities = field.singularities().len();
        // DUALLOOPS_APART=0 lets loops run along each other, as in the paper.
        let options = PipelineOptions {
            separation: SeparationOptions {
                keep_loops_apart: std::env::var("DUALLOOPS_APART").map_or(true, |v| v != "0"),
                ..SeparationOptions::default()
            },
            ..PipelineOptions::default()
        };
        let run = match loops_and_layout(field, &options, |_| {}) {
            Ok(r) => r,
            Err(e) => {
                println!("| {name} | {} failed: {e} |", e.stage());
                continue;
            }
        };
        let (sep, layout) = (&run.separation, &run.layout);
        let c = &layout.checks;
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {} | {:.2} | {:.2} |",
            mesh.n_faces(),
            n_singularities,
            sep.loops.len(),
            sep.arrangement.unseparated_singularity_pairs(),
            layout.nodes.len(),
            layout.irregular_nodes(),
            layout.arcs.len(),
            layout.patches.len(),
            c.euler_characteristic,
            c.valid,
            layout.arc_field_deviation_deg_mean,
            layout.corner_angle_deviation_deg_mean,
            run.subdivisions,
            run.seconds.covering + run.seconds.loops,
            run.seconds.primal,
        );
        eprintln!(
            "{name}: {} attempts{}",
            run.attempts,
            if run.loops_along {
                ", loops run along each other"
            } else {
                ""
            }
        );
        for p in &c.problems {
            eprintln!("{name}: {p}");
        }
        for w in &c.warnings {
            eprintln!("{name} (warning): {w}");
        }
    }
}
