//! Isotropic remeshing to a face count, with the output's quality numbers.
//!
//! ```text
//! cargo run --release -p dualloops --example remesh -- MESH [FACES] [--subdivide K] [--no-features] [--iterations N] [--out OUT.obj]
//! ```
//!
//! `MESH` is a surface file or `icosphere:N` (20·4^N faces; 8 gives 1.3M). `FACES`
//! (default 30000) sets the target edge length ([`edge_length_for_faces`]);
//! `--subdivide K` splits the input in four K times first (botijo twice: 1.3M faces);
//! `--no-features` keeps only the boundary; `--iterations N` sets the rounds (default 5).
//! Printed: faces in and out, time, edge lengths over the target L, angles, the
//! distances between the two surfaces in units of L, the topology and the sharp edges.
//! Run under `/usr/bin/time -v` for the peak memory.

use std::path::Path;
use std::time::Instant;

use dualloops::mesh::TriMesh;
use dualloops::mesh::io;
use dualloops::mesh::remesh::{RemeshOptions, SurfaceIndex, edge_length_for_faces, remesh};
use dualloops::mesh::shapes;

fn main() {
    if let Err(message) = run() {
        eprintln!("{message}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let usage = "usage: remesh MESH|icosphere:N [FACES] [--subdivide K] [--no-features] [--iterations N] [--out OUT.obj]";
    let mut args = std::env::args().skip(1);
    let mut input = None;
    let mut faces = 30_000usize;
    let mut subdivide = 0;
    let mut out = None;
    let mut features = true;
    let mut iterations = RemeshOptions::default().iterations;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--subdivide" => {
                subdivide = args
                    .next()
                    .and_then(|k| k.parse().ok())
                    .ok_or(usage.to_string())?
            }
            "--no-features" => features = false,
            "--iterations" => {
                iterations = args
                    .next()
                    .and_then(|k| k.parse().ok())
                    .ok_or(usage.to_string())?
            }
            "--out" => out = Some(args.next().ok_or(usage.to_string())?),
            _ if input.is_none() => input = Some(a),
            _ => faces = a.parse().map_err(|_| usage.to_string())?,
        }
    }
    let input = input.ok_or(usage.to_string())?;
    let mut mesh = if let Some(n) = input.strip_prefix("icosphere:") {
        shapes::icosphere(1.0, n.parse().map_err(|_| usage.to_string())?)
    } else {
        io::load(Path::new(&input)).map_err(|e| e.to_string())?.mesh
    };
    for _ in 0..subdivide {
        mesh = mesh.split_in_four().map_err(|e| e.to_string())?;
    }
    let l = edge_length_for_faces(&mesh, faces);
    let start = Instant::now();
    let options = RemeshOptions {
        feature_angle_deg: features.then_some(60.0),
        iterations,
        ..RemeshOptions::with_edge_length(l)
    };
    let result = remesh(&mesh, &options).map_err(|e| e.to_string())?;
    let seconds = start.elapsed().as_secs_f64();
    let out_mesh = &result.mesh;
    println!("input            {input} (subdivided {subdivide}×)");
    println!(
        "faces            {} → {} (asked {faces}), {seconds:.2} s, L = {l:.5}",
        mesh.n_faces(),
        out_mesh.n_faces()
    );
    edge_stats(out_mesh, l);
    angle_stats(&mesh, "input angles ");
    angle_stats(out_mesh, "output angles");
    distances(&mesh, out_mesh, l);
    println!(
        "topology         χ {} → {}, components {} → {}, boundary loops {} → {}",
        mesh.euler_characteristic(),
        out_mesh.euler_characteristic(),
        mesh.components().count,
        out_mesh.components().count,
        mesh.boundary_loops().len(),
        out_mesh.boundary_loops().len()
    );
    let sharp = |m: &TriMesh| {
        let e = m.sharp_edges(60.0);
        (e.len(), e.iter().map(|&e| m.edge_length(e)).sum::<f64>())
    };
    let (si, li) = sharp(&mesh);
    let (so, lo) = sharp(out_mesh);
    println!(
        "sharp (60°)      {si} edges, length {li:.4} → {so} edges, length {lo:.4}; area {:.5} → {:.5}",
        mesh.area(),
        out_mesh.area()
    );
    if let Some(path) = out {
        io::write_obj(Path::new(&path), out_mesh).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn edge_stats(m: &TriMesh, l: f64) {
    let lengths: Vec<f64> = (0..m.n_edges() as u32)
        .map(|e| m.edge_length(e) / l)
        .collect();
    let n = lengths.len() as f64;
    let mean = lengths.iter().sum::<f64>() / n;
    let min = lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let max = lengths.iter().copied().fold(0.0, f64::max);
    let within = lengths
        .iter()
        .filter(|&&x| (0.6..=1.6).contains(&x))
        .count() as f64
        / n;
    let sd = (lengths.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    println!(
        "edges / L        mean {mean:.3}, sd {sd:.3}, min {min:.3}, max {max:.3}, {:.1} % in [0.6, 1.6]",
        100.0 * within
    );
}

fn angle_stats(m: &TriMesh, label: &str) {
    let mut min_all = f64::INFINITY;
    let mut sum = 0.0;
    let mut below30 = 0;
    for f in 0..m.n_faces() as u32 {
        let p = m.triangle_positions(f);
        let a = (0..3)
            .map(|i| {
                let u = p[(i + 1) % 3] - p[i];
                let v = p[(i + 2) % 3] - p[i];
                u.angle_between(v).to_degrees()
            })
            .fold(f64::INFINITY, f64::min);
        min_all = min_all.min(a);
        sum += a;
        below30 += usize::from(a < 30.0);
    }
    println!(
        "{label}    min {min_all:.2}°, mean of per-face min {:.2}°, {:.2} % of faces below 30°",
        sum / m.n_faces() as f64,
        100.0 * below30 as f64 / m.n_faces() as f64
    );
}

fn distances(input: &TriMesh, output: &TriMesh, l: f64) {
    let to_input = SurfaceIndex::new(input);
    let to_output = SurfaceIndex::new(output);
    let vertex_max = (0..output.n_vertices() as u32)
        .map(|v| to_input.distance(output.position(v)))
        .fold(0.0, f64::max);
    let centroids: Vec<f64> = (0..output.n_faces() as u32)
        .map(|f| to_input.distance(output.face_centroid(f)))
        .collect();
    let centroid_max = centroids.iter().copied().fold(0.0, f64::max);
    let centroid_mean = centroids.iter().sum::<f64>() / centroids.len() as f64;
    let back = (0..input.n_vertices() as u32)
        .map(|v| to_output.distance(input.position(v)))
        .fold(0.0, f64::max);
    println!(
        "distance / L     output vertices → input max {:.2e}; output centroids → input max {:.4}, mean {:.4}; input vertices → output max {:.4}",
        vertex_max / l,
        centroid_max / l,
        centroid_mean / l,
        back / l
    );
}
