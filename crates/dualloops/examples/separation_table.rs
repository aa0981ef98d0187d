//! Prints the separation stage's numbers for OBJ files: singularities, separation
//! indicators, candidates computed, loops, regions and the stage's time.
//!
//! `cargo run --release --example separation_table -- FILE.obj...`

use std::time::Instant;

use dualloops::covering::Covering;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io::load;
use dualloops::propagate::{PropagationGraph, PropagationOptions};
use dualloops::separate::{SeparationOptions, separate};

fn main() {
    println!(
        "| model | faces | sing. | SIs (+extra) | candidates init + later | searches | odd | loops | regions | discs | unsep. pairs (distance / mean edge) | field s | loops s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|");
    for path in std::env::args().skip(1) {
        let name = std::path::Path::new(&path)
            .file_stem()
            .map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        let mesh = match load(std::path::Path::new(&path)) {
            Ok(loaded) => loaded.mesh,
            Err(e) => {
                println!("| {name} | error: {e} |");
                continue;
            }
        };
        let t = Instant::now();
        let Ok(field) = cross_field(&mesh, &FieldOptions::default()) else {
            println!("| {name} | field failed |");
            continue;
        };
        let field_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let covering = Covering::new(&field);
        let graph = PropagationGraph::new(&field, &covering, &PropagationOptions::default());
        let sep = match separate(&field, &covering, &graph, &SeparationOptions::default()) {
            Ok(s) => s,
            Err(e) => {
                println!("| {name} | separation failed: {e} |");
                continue;
            }
        };
        let loops_s = t.elapsed().as_secs_f64();
        let st = &sep.stats;
        // How far apart the singularities are that share a region.
        let m = field.mesh();
        let mut apart: Vec<String> = Vec::new();
        for r in sep.arrangement.regions() {
            for (k, &a) in r.singularities.iter().enumerate() {
                for &b in &r.singularities[k + 1..] {
                    let (sa, sb) = (
                        field.singularities()[a as usize],
                        field.singularities()[b as usize],
                    );
                    let d = m.position(sa.vertex).distance(m.position(sb.vertex))
                        / m.mean_edge_length();
                    apart.push(format!(
                        "{:+}/{:+} {d:.1}",
                        sa.index_quarters, sb.index_quarters
                    ));
                }
            }
        }
        apart.truncate(4);
        let arr = &sep.arrangement;
        let bad = arr
            .regions()
            .iter()
            .filter(|r| !r.valence_matches_index())
            .count();
        if bad > 0 {
            eprintln!("{name}: {bad} regions against Theorem 4.1");
        }
        let unseparated = format!(
            "{} ({})",
            arr.unseparated_singularity_pairs(),
            apart.join(", ")
        );
        println!(
            "| {name} | {} | {} | {} (+{}) | {} + {} | {} | {} | {} | {} | {} | {} | {field_s:.2} | {loops_s:.2} |",
            mesh.n_faces(),
            field.singularities().len(),
            st.indicators,
            st.extra_indicators,
            st.initial_candidates,
            st.recomputed_candidates,
            st.searches,
            st.odd_searches,
            sep.loops.len(),
            arr.regions().len(),
            arr.all_regions_discs(),
            unseparated,
        );
    }
}
