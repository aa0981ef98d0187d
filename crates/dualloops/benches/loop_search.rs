//! Median time of one minimal-loop search, serial and with all threads over many starts.
//!
//! `cargo bench -p dualloops --bench loop_search [-- NAME.obj ...]`; meshes come from
//! `DUALLOOPS_MESHES` or the shared folder beside the checkout (default: fertility.obj
//! and botijo.obj), and the built-in shapes at three resolutions show how the search time
//! grows with the mesh size.

use std::path::{Path, PathBuf};
use std::time::Instant;

use dualloops::DVec3;
use dualloops::TriMesh;
use dualloops::covering::Covering;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::{io, shapes};
use dualloops::propagate::{LoopSearch, PropagationGraph, PropagationOptions, SearchScratch};

fn meshes_dir() -> PathBuf {
    std::env::var_os("DUALLOOPS_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes"))
}

fn bench(name: &str, mesh: &TriMesh) {
    let t = Instant::now();
    let Ok(field) = cross_field(mesh, &FieldOptions::default()) else {
        eprintln!("{name}: field failed");
        return;
    };
    let t_field = t.elapsed().as_secs_f64();
    let covering = Covering::new(&field);
    let t = Instant::now();
    let graph = PropagationGraph::new(&field, &covering, &PropagationOptions::default());
    let t_graph = t.elapsed().as_secs_f64();
    let mesh = field.mesh();
    let search = LoopSearch::new(mesh, &covering, &graph);
    // Deterministic spread of starts over the surface, all four sheets.
    let starts: Vec<(u32, u8)> = (0..mesh.n_vertices() as u32)
        .step_by((mesh.n_vertices() / 16).max(1))
        .filter(|&v| !covering.is_branch_point(v))
        .flat_map(|v| (0..4).map(move |s| (v, s)))
        .collect();
    let mut scratch = SearchScratch::default();
    let mut times: Vec<f64> = starts
        .iter()
        .map(|&(v, s)| {
            let t = Instant::now();
            let _ = search.minimal_loop(v, s, f64::INFINITY, &mut scratch);
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let t = Instant::now();
    let found = search
        .minimal_loops(&starts, f64::INFINITY)
        .iter()
        .filter(|l| l.is_some())
        .count();
    let t_par = t.elapsed().as_secs_f64();
    println!(
        "{name:<22} {:>7} vertices  field {t_field:.2}s  graph {t_graph:.2}s ({:.0} MB)  \
         search median {:.1} ms  {} searches in parallel {t_par:.2}s ({found} loops)",
        mesh.n_vertices(),
        graph.memory_bytes() as f64 / 1e6,
        median * 1e3,
        starts.len()
    );
}

fn main() {
    let names: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".obj"))
        .collect();
    let names = if names.is_empty() {
        vec!["fertility.obj".to_string(), "botijo.obj".to_string()]
    } else {
        names
    };
    println!("threads: {}", rayon::current_num_threads());
    for res in [16, 32, 64] {
        let mesh = shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.3, res);
        bench(&format!("rounded box {res}"), &mesh);
    }
    let dir = meshes_dir();
    for name in names {
        match io::load(&dir.join(&name)) {
            Ok(m) => bench(&name, &m.mesh),
            Err(e) => eprintln!("{name}: {e}"),
        }
    }
}
