//! Singularity counts of the cross field on meshes as given, split in four (the same
//! shape with 4× the triangles) and with seeded noise along the normals, to check that
//! the field follows the shape rather than the triangulation:
//! `cargo run --release --example field_invariance -- [--scale F] [--noise F] FILE...`
//! (no file: the generated shapes). `--noise F` displaces each vertex along its normal
//! by a uniform amount in ±F mean edge lengths (default 0.15); `--scale F` sets the scale
//! to F bounding-box diagonals, and `--smoothing-length`, `--unit-length`, `--radius` and
//! `--curvature-smoothing` the field's lengths in scales.

use std::time::Instant;

use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io::load;
use dualloops::mesh::shapes;
use dualloops::{DVec3, TriMesh};

/// A small seeded generator (the example must not depend on `rand`).
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `mesh` with every vertex moved along its normal by up to ±`amount` mean edge lengths.
fn noisy(mesh: &TriMesh, amount: f64, seed: u64) -> TriMesh {
    let mut normals = vec![DVec3::ZERO; mesh.n_vertices()];
    for f in 0..mesh.n_faces() as u32 {
        let n = mesh.face_area_vector(f);
        for v in mesh.triangle(f) {
            normals[v as usize] += n;
        }
    }
    let h = mesh.mean_edge_length();
    let mut rng = Lcg(seed);
    let positions: Vec<DVec3> = mesh
        .positions()
        .iter()
        .zip(&normals)
        .map(|(&p, n)| p + n.normalize_or_zero() * (2.0 * rng.uniform() - 1.0) * amount * h)
        .collect();
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("same connectivity")
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut options = FieldOptions::default();
    let mut noise = 0.15;
    let mut take = |flag: &str| -> Option<f64> {
        let i = args.iter().position(|a| a == flag)?;
        let value = args.get(i + 1)?.parse().ok();
        args.drain(i..i + 2);
        value
    };
    // --scale is a fraction of the bounding-box diagonal here; the others in scales.
    let scale_fraction = take("--scale");
    if let Some(x) = take("--smoothing-length") {
        options.smoothing_length = x;
    }
    if let Some(x) = take("--radius") {
        options.curvature_radius = x;
    }
    if let Some(x) = take("--unit-length") {
        options.unit_length = x;
    }
    if let Some(x) = take("--curvature-smoothing") {
        options.curvature_smoothing = x;
    }
    if let Some(x) = take("--iterations") {
        options.unit_iterations = x as usize;
    }
    if let Some(n) = take("--noise") {
        noise = n;
    }
    let mut inputs: Vec<(String, TriMesh)> = Vec::new();
    if args.is_empty() {
        inputs.push((
            "rounded_box".into(),
            shapes::rounded_box(DVec3::ONE, 0.25, 12),
        ));
        inputs.push(("torus".into(), shapes::torus(1.0, 0.4, 96, 32)));
        inputs.push(("demo".into(), shapes::demo()));
        inputs.push(("genus2".into(), shapes::genus2(3)));
    }
    for path in &args {
        let name = std::path::Path::new(path)
            .file_stem()
            .map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        match load(std::path::Path::new(path)) {
            Ok(l) => inputs.push((name, l.mesh)),
            Err(e) => eprintln!("{name}: {e}"),
        }
    }
    println!("| model | faces | sing. 1× | sing. 4× | sing. noisy | field s (1×) |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, mesh) in inputs {
        let (lo, hi) = mesh.bounding_box();
        options.scale = scale_fraction.map(|x| x * (hi - lo).length());
        let count = |m: &TriMesh| -> (String, f64) {
            let start = Instant::now();
            match cross_field(m, &options) {
                Ok(f) => (
                    f.singularities().len().to_string(),
                    start.elapsed().as_secs_f64(),
                ),
                Err(e) => (format!("error: {e}"), 0.0),
            }
        };
        let (one, seconds) = count(&mesh);
        let four = match mesh.split_in_four() {
            Ok(m) => count(&m).0,
            Err(e) => format!("error: {e}"),
        };
        let rough = count(&noisy(&mesh, noise, 7)).0;
        println!(
            "| {name} | {} | {one} | {four} | {rough} | {seconds:.2} |",
            mesh.n_faces()
        );
    }
}
