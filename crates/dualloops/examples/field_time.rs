//! Times the cross field (shape smoothing, curvature and solve) on one mesh: `cargo run
//! --release --example field_time -- MESH [unit_iterations]`.
use std::time::Instant;

use dualloops::field::{FieldOptions, cross_field};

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
    let field = cross_field(&mesh, &options).expect("field");
    let tf = t.elapsed().as_secs_f64();
    println!(
        "{} faces: field {tf:.3}s, {} singularities",
        mesh.n_faces(),
        field.singularities().len()
    );
}
