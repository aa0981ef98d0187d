//! Build time and memory of the propagation graph on shared meshes.
//!
//! `cargo bench -p dualloops --bench propagation_graph [-- NAME.obj ...]`; the meshes
//! are looked up in `DUALLOOPS_MESHES` or the shared folder beside the checkout
//! (default: rockerarm.obj, about 10K vertices, and botijo.obj, the largest).

use std::path::{Path, PathBuf};
use std::time::Instant;

use dualloops::covering::Covering;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io;
use dualloops::propagate::{PropagationGraph, PropagationOptions};

fn meshes_dir() -> PathBuf {
    std::env::var_os("DUALLOOPS_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes"))
}

/// The process's CPU time (all threads) in seconds, from `/proc/self/stat` (Linux; 10 ms
/// ticks): wall time alone is meaningless on a machine shared with other jobs.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may contain spaces):
    // utime and stime are the 12th and 13th.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let names: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".obj"))
        .collect();
    let names = if names.is_empty() {
        vec!["rockerarm.obj".to_string(), "botijo.obj".to_string()]
    } else {
        names
    };
    let dir = meshes_dir();
    println!("threads: {}", rayon::current_num_threads());
    for name in names {
        let path = dir.join(&name);
        let mesh = match io::load(&path) {
            Ok(m) => m.mesh,
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                continue;
            }
        };
        let t = Instant::now();
        let field = match cross_field(&mesh, &FieldOptions::default()) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("{name}: {e}");
                continue;
            }
        };
        let field_time = t.elapsed();
        let cover = Covering::new(&field);
        let options = PropagationOptions::default();
        let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
        let mut graph = PropagationGraph::default();
        for _ in 0..3 {
            let (t, c) = (Instant::now(), cpu_seconds());
            graph = PropagationGraph::new(&field, &cover, &options);
            best = best.min(t.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (c, cpu_seconds()) {
                best_cpu = best_cpu.min(b - a);
            }
        }
        let n = graph.n_vertices();
        let per_sheet = graph.n_edges() as f64 / (4.0 * n as f64);
        println!(
            "{name}: {n} vertices, {} singular; field {:.2} s; graph (k = {}) best of 3 {:.3} s wall, {:.2} s CPU; \
             {} edges ({:.1}/vertex, {per_sheet:.1}/sheet, {} dropped); {:.1} MB, {:.0} B/vertex",
            field.singularities().len(),
            field_time.as_secs_f64(),
            graph.k_ring(),
            best,
            best_cpu,
            graph.n_edges(),
            graph.n_edges() as f64 / n as f64,
            graph.n_dropped_edges(),
            graph.memory_bytes() as f64 / 1e6,
            graph.memory_bytes() as f64 / n as f64,
        );
    }
}
