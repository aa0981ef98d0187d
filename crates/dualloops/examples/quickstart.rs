//! From a mesh file to its quad layout and quad mesh in one call.
//!
//! `cargo run --release --example quickstart -- [MESH]` (the built-in demo surface
//! without one) prints the layout's counts and writes `quickstart-quads.obj`.

use dualloops::mesh::{io, shapes};
use dualloops::{Options, layout};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = match std::env::args_os().nth(1) {
        Some(path) => io::load(path.as_ref())?.mesh,
        None => shapes::demo(),
    };
    let output = layout(&mesh, &Options::default().with_quad_mesh(true))?;
    output.check()?;

    let l = output.layout();
    println!(
        "{} singularities, {} loops, {} patches, {} nodes",
        output.singularities().len(),
        output.loops().len(),
        l.patches.len(),
        l.nodes.len()
    );
    if let Some(quads) = output.quads() {
        let mut obj = io::ObjWriter::new();
        let base = obj.vertices(&quads.positions);
        for q in &quads.quads {
            obj.face(&q.map(|v| base + v));
        }
        std::fs::write("quickstart-quads.obj", obj.finish())?;
        println!("wrote {} quads to quickstart-quads.obj", quads.quads.len());
    }
    Ok(())
}
