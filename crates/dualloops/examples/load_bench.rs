//! Load-time measurements for the mesh readers.
//!
//! ```text
//! cargo run --release --example load_bench -- PATH           # our reader + validation
//! cargo run --release --example load_bench -- PATH --tobj    # plain tobj::load_obj
//! cargo run --release --example load_bench -- --make-torus FACES PATH
//! cargo run --release --example load_bench -- --convert IN OUT   # OUT: .obj or .ply
//! ```
//!
//! Run under `/usr/bin/time -v` for the peak resident memory.

use std::path::Path;
use std::time::Instant;

use dualloops::DVec3;
use dualloops::mesh::TriMesh;
use dualloops::mesh::io::{self, Format, ObjWriter};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [flag, faces, path] if flag == "--make-torus" => make_torus(faces, Path::new(path)),
        [flag, input, output] if flag == "--convert" => {
            convert(Path::new(input), Path::new(output))
        }
        [path, flag] if flag == "--tobj" => run_tobj(Path::new(path)),
        [path] => run_ours(Path::new(path)),
        _ => Err(
            "usage: load_bench PATH [--tobj] | --make-torus FACES PATH | --convert IN OUT"
                .to_string(),
        ),
    };
    if let Err(message) = result {
        eprintln!("{message}");
        std::process::exit(2);
    }
}

fn run_ours(path: &Path) -> Result<(), String> {
    let format = Format::from_path(path).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let read = start.elapsed();
    let soup = io::read_soup_bytes(&bytes, format).map_err(|e| e.to_string())?;
    let parsed = start.elapsed();
    drop(bytes);
    let (mesh, repairs) = TriMesh::from_soup(soup).map_err(|e| e.to_string())?;
    let total = start.elapsed();
    println!(
        "ours: {} vertices, {} faces, {} edges; read {:.3} s, parse {:.3} s, validate {:.3} s, \
         total {:.3} s; repairs: {:?}",
        mesh.n_vertices(),
        mesh.n_faces(),
        mesh.n_edges(),
        read.as_secs_f64(),
        (parsed - read).as_secs_f64(),
        (total - parsed).as_secs_f64(),
        total.as_secs_f64(),
        repairs.messages()
    );
    Ok(())
}

fn run_tobj(path: &Path) -> Result<(), String> {
    let start = Instant::now();
    let options = tobj::LoadOptions {
        triangulate: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &options).map_err(|e| e.to_string())?;
    let elapsed = start.elapsed();
    let vertices: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    let faces: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    println!(
        "tobj: {vertices} vertices, {faces} faces; load {:.3} s (read + parse, no validation)",
        elapsed.as_secs_f64()
    );
    Ok(())
}

/// Loads `input` and writes it as OBJ or binary PLY, timing the write.
fn convert(input: &Path, output: &Path) -> Result<(), String> {
    let mesh = io::load(input).map_err(|e| e.to_string())?.mesh;
    let start = Instant::now();
    match Format::from_path(output).map_err(|e| e.to_string())? {
        Format::Obj => io::write_obj(output, &mesh),
        Format::Ply => io::PlyWriter::new(&mesh).write(output),
        other => return Err(format!("cannot write {other:?}")),
    }
    .map_err(|e| e.to_string())?;
    println!(
        "wrote {} in {:.3} s",
        output.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Writes a torus of about `faces` triangles (a 2:1 grid of quads split in two).
fn make_torus(faces: &str, path: &Path) -> Result<(), String> {
    let faces: usize = faces
        .parse()
        .map_err(|_| format!("bad face count {faces:?}"))?;
    let minor = ((faces as f64 / 4.0).sqrt().round() as usize).max(3);
    let major = (faces / (2 * minor)).max(3);
    let start = Instant::now();
    let mut obj = ObjWriter::new();
    obj.comment(&format!("torus {major} x {minor}"));
    for i in 0..major {
        let u = std::f64::consts::TAU * i as f64 / major as f64;
        for j in 0..minor {
            let v = std::f64::consts::TAU * j as f64 / minor as f64;
            let r = 2.0 + 0.7 * v.cos();
            obj.vertex(DVec3::new(r * u.cos(), r * u.sin(), 0.7 * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % major) * minor + j % minor) as u32;
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            obj.face(&[a, b, c]).face(&[a, c, d]);
        }
    }
    obj.write(path).map_err(|e| e.to_string())?;
    println!(
        "wrote {} ({} faces) in {:.3} s",
        path.display(),
        2 * major * minor,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
