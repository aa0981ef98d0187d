//! Singularity counts of the cross field on the paper's models for given options, to
//! tune the field's defaults: `cargo run --release --example field_sweep -- MESHDIR
//! [smoothing_length unit_length unit_iterations curvature_radius min_confidence
//! curvature_smoothing scale_fraction]` (lengths in scales; the scale as a fraction of the
//! bounding-box diagonal).

use std::path::PathBuf;
use std::time::Instant;

use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(args.get(1).map_or("../shared/meshes", String::as_str));
    let num = |i: usize, default: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let mut options = FieldOptions::default();
    options.smoothing_length = num(2, options.smoothing_length);
    options.unit_length = num(3, options.unit_length);
    options.unit_iterations = num(4, options.unit_iterations as f64) as usize;
    options.curvature_radius = num(5, options.curvature_radius);
    options.min_confidence = num(6, options.min_confidence);
    options.curvature_smoothing = num(7, options.curvature_smoothing);
    let fraction = num(8, dualloops::scale::DEFAULT_SCALE_FRACTION);
    // The paper's models that are shared meshes.
    let paper = [
        "fertility",
        "rockerarm",
        "botijo",
        "3holes",
        "block",
        "joint",
        "elk",
    ]
    .map(|m| {
        let row = dualloops::report::paper_model(m).expect("a model of the paper's table");
        (format!("{m}.obj"), row.singularities)
    });
    let mut total = 0;
    for (name, expected) in paper {
        let Ok(loaded) = io::load(&dir.join(&name)) else {
            eprintln!("{name}: cannot load");
            continue;
        };
        options.scale = Some(fraction * dualloops::scale::diagonal(&loaded.mesh));
        let start = Instant::now();
        let Ok(field) = cross_field(&loaded.mesh, &options) else {
            eprintln!("{name}: field failed");
            continue;
        };
        let n = field.singularities().len();
        total += n;
        // Opposite-sign pairs closer than 3 mean edge lengths: likely noise.
        let mesh = field.mesh();
        let h = mesh.mean_edge_length();
        let s = field.singularities();
        let mut close = 0;
        for (i, a) in s.iter().enumerate() {
            for b in &s[i + 1..] {
                let d = mesh.position(a.vertex).distance(mesh.position(b.vertex));
                if a.index_quarters * b.index_quarters < 0 && d < 3.0 * h {
                    close += 1;
                }
            }
        }
        println!(
            "{name:<16} {n:>4} (paper {expected:>3})  close ± pairs {close:>3}  {:.2}s",
            start.elapsed().as_secs_f64()
        );
    }
    println!("total {total} (paper 290)");
}
