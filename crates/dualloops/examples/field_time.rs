//! Times the curvature and the cross field on one mesh: `cargo run --release --example
//! field_time -- MESH [unit_iterations]`.
use std::time::Instant;

use dualloops::curvature::principal_curvature;
use dualloops::field::{FieldOptions, cross_field_with_curvature};

fn main() {
    let path = std::env::args().nth(1).expect("a mesh path");
    let mesh = dualloops::mesh::io::load(std::path::Path::new(&path))
        .expect("loads")
        .mesh;
    let mut options = FieldOptions::default();
    if let Some(n) = std::env::args().nth(2).and_then(|s| s.parse().ok()) {
        options.unit_iterations = n;
    }
    let t = Instant::now();
    let curvature = principal_curvature(&mesh, &options.curvature);
    let tc = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let field = cross_field_with_curvature(&mesh, &curvature, &options).expect("field");
    let tf = t.elapsed().as_secs_f64();
    println!(
        "{} faces: curvature {tc:.3}s, field {tf:.3}s, {} singularities",
        mesh.n_faces(),
        field.singularities().len()
    );
}
