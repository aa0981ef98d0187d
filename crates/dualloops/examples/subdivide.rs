//! Splits every triangle of a surface in four, K times, and writes the result: large
//! inputs for the working proxy's measurements (botijo twice: 1.3M faces).
//!
//! ```text
//! cargo run --release -p dualloops --example subdivide -- MESH K OUT.obj
//! ```

use std::path::Path;

use dualloops::mesh::io;

fn main() {
    if let Err(message) = run() {
        eprintln!("{message}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let usage = "usage: subdivide MESH K OUT.obj";
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, k, out] = args.as_slice() else {
        return Err(usage.to_string());
    };
    let k: u32 = k.parse().map_err(|_| usage.to_string())?;
    let mut mesh = io::load(Path::new(input)).map_err(|e| e.to_string())?.mesh;
    for _ in 0..k {
        mesh = mesh.split_in_four().map_err(|e| e.to_string())?;
    }
    io::write_obj(Path::new(out), &mesh).map_err(|e| e.to_string())?;
    println!(
        "{input} split in four {k}×: {} faces, written to {out}",
        mesh.n_faces()
    );
    Ok(())
}
