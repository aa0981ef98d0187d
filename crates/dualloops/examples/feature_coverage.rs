//! Why feature length lies on no arc: per mesh, the layout's feature coverage and the
//! uncovered length by cause ([`dualloops::primal::UncoveredCause`]), then the curves
//! with the most uncovered length.
//!
//! `cargo run --release -p dualloops --example feature_coverage -- [--angle DEG]
//! [--no-extra-loops] FILE...` (features at 60° and extra loops on by default, as
//! `--features 60 --extra-loops` on the command line).

use dualloops::mesh::io;
use dualloops::primal::UncoveredFeature;
use dualloops::{FeatureChoice, Options, layout};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut angle = 60.0;
    let mut extra = true;
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--angle" => angle = args.next().ok_or("--angle DEG")?.parse()?,
            "--no-extra-loops" => extra = false,
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        return Err("usage: feature_coverage [--angle DEG] [--no-extra-loops] FILE...".into());
    }
    let options = Options::default()
        .with_features(FeatureChoice::Angle(angle))
        .with_extra_loops(extra);
    for file in &files {
        let mesh = io::load(file.as_ref())?.mesh;
        let out = match layout(&mesh, &options) {
            Ok(out) => out,
            Err(e) => {
                println!("{file}: {e}");
                continue;
            }
        };
        let l = out.layout();
        let c = l.feature_coverage_detail();
        println!(
            "{file}: {} patches, valid {}, {} curves, coverage {:.1}%",
            l.patches.len(),
            l.checks.valid,
            l.features.curves().len(),
            100.0 * c.covered / c.total.max(f64::MIN_POSITIVE)
        );
        for (cause, length) in c.by_cause() {
            println!("  {:5.1}%  {cause:?}", 100.0 * length / c.total);
        }
        let mut worst: Vec<&UncoveredFeature> = c.uncovered.iter().collect();
        worst.sort_by(|a, b| b.length.total_cmp(&a.length).then(a.curve.cmp(&b.curve)));
        for u in worst.iter().take(8) {
            let curve = &l.features.curves()[u.curve as usize];
            let length: f64 = curve
                .segments()
                .map(|(a, b)| (l.mesh.position(a) - l.mesh.position(b)).length())
                .sum();
            println!(
                "    curve {:3} ({:.3} long, {}): {:.3} {:?}",
                u.curve,
                length,
                if curve.closed { "closed" } else { "open" },
                u.length,
                u.cause
            );
        }
    }
    Ok(())
}
