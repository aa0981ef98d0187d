//! Prints the layout stage's numbers for mesh files (or the built-in shapes when none
//! are given): loops, nodes, arcs, patches, validity, fidelity and the stage's time.
//!
//! `cargo run --release --example layout_table -- FILE.obj...`

use std::time::Instant;

use dualloops::TriMesh;
use dualloops::covering::Covering;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io::load;
use dualloops::mesh::shapes;
use dualloops::primal::{LayoutOptions, build_layout};
use dualloops::propagate::{PropagationGraph, PropagationOptions};
use dualloops::separate::{SeparationOptions, separate};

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
        "| model | faces | sing. | loops | unsep. pairs | nodes | irregular | arcs | patches | χ | valid | arc dev ° | corner dev ° | loops s | layout s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|");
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
        let t = Instant::now();
        let covering = Covering::new(&field);
        let graph = PropagationGraph::new(&field, &covering, &PropagationOptions::default());
        // DUALLOOPS_APART=0 lets loops run along each other, as in the paper.
        let options = SeparationOptions {
            keep_loops_apart: std::env::var("DUALLOOPS_APART").map_or(true, |v| v != "0"),
            ..SeparationOptions::default()
        };
        let sep = match separate(&field, &covering, &graph, &options) {
            Ok(s) => s,
            Err(e) => {
                println!("| {name} | separation failed: {e} |");
                continue;
            }
        };
        let loops_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let layout = match build_layout(&field, &sep.loops, &LayoutOptions::default()) {
            Ok(l) => l,
            Err(e) => {
                println!("| {name} | layout failed: {e} |");
                continue;
            }
        };
        let layout_s = t.elapsed().as_secs_f64();
        let c = &layout.checks;
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {loops_s:.2} | {layout_s:.2} |",
            mesh.n_faces(),
            field.singularities().len(),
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
        );
        for p in &c.problems {
            eprintln!("{name}: {p}");
        }
        for w in &c.warnings {
            eprintln!("{name} (warning): {w}");
        }
    }
}
