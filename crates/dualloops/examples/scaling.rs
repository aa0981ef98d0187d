//! The cost of the whole default pipeline against the input's size (issue 27): one
//! surface split in four 0, 1, … K times (the same shape at 4^k times the triangles),
//! each laid out with its quad mesh; one table row per size, smallest first.
//!
//! ```text
//! cargo run --release -p dualloops --example scaling -- [MESH] [K]
//! ```
//!
//! Without MESH, the built-in demo surface; K defaults to 3. Peak memory is the
//! process's peak so far: the sizes grow, so it is about that of the largest run yet.

use std::path::Path;
use std::time::Instant;

use dualloops::mesh::{io, shapes};
use dualloops::{Options, layout};

fn main() {
    if let Err(message) = run() {
        eprintln!("{message}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let usage = "usage: scaling [MESH] [K]";
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut mesh, splits) = match args.as_slice() {
        [] => (shapes::demo(), 3),
        [k] if k.parse::<u32>().is_ok() => (shapes::demo(), k.parse().unwrap_or(3)),
        [path] => (load(path)?, 3),
        [path, k] => (load(path)?, k.parse().map_err(|_| usage.to_string())?),
        _ => return Err(usage.to_string()),
    };
    println!(
        "| faces | proxy faces | patches | valid | field s | loops s | primal s | quad mesh s | total s | peak MB |"
    );
    println!("|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|");
    let options = Options::default().with_quad_mesh(true);
    for k in 0..=splits {
        if k > 0 {
            mesh = mesh.split_in_four().map_err(|e| e.to_string())?;
        }
        let start = Instant::now();
        let output = layout(&mesh, &options).map_err(|e| e.to_string())?;
        let wall = start.elapsed().as_secs_f64();
        let r = &output.report;
        let t = &r.timings_s;
        let seconds = |x: Option<f64>| x.map_or("–".to_string(), |s| format!("{s:.2}"));
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |",
            mesh.n_faces(),
            r.input
                .as_ref()
                .and_then(|i| i.proxy_faces)
                .map_or("–".to_string(), |f| f.to_string()),
            r.layout.as_ref().map_or(0, |l| l.patches),
            output.is_valid(),
            seconds(t.field),
            seconds(t.loops),
            seconds(t.primal),
            seconds(t.quad_mesh),
            wall,
            r.peak_memory_bytes
                .map_or("–".to_string(), |b| format!("{:.0}", b as f64 / 1e6)),
        );
    }
    Ok(())
}

fn load(path: &str) -> Result<dualloops::mesh::TriMesh, String> {
    io::load(Path::new(path))
        .map(|l| l.mesh)
        .map_err(|e| format!("{path}: {e}"))
}
