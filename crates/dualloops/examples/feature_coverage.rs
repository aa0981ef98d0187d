//! Why feature length lies on no arc: per mesh, the layout's feature coverage and the
//! uncovered length by cause ([`dualloops::primal::UncoveredCause`]), then the curves
//! with the most uncovered length (as `layout.uncovered_features` lists them). With
//! `--quad-mesh`, also how far the covered features are from the quad mesh's edges
//! ([`dualloops::quadmesh::FeatureDistance`]) and its least scaled Jacobian.
//!
//! `cargo run --release -p dualloops --example feature_coverage -- [--angle DEG]
//! [--no-extra-loops] [--quad-mesh] FILE...` (features at 60° and extra loops on by
//! default, as `--features 60 --extra-loops` on the command line).

use dualloops::mesh::io;
use dualloops::report::UncoveredFeatureReport;
use dualloops::{FeatureChoice, Options, layout};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut angle = 60.0;
    let mut extra = true;
    let mut quads = false;
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--angle" => angle = args.next().ok_or("--angle DEG")?.parse()?,
            "--no-extra-loops" => extra = false,
            "--quad-mesh" => quads = true,
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        return Err(
            "usage: feature_coverage [--angle DEG] [--no-extra-loops] [--quad-mesh] FILE...".into(),
        );
    }
    let options = Options::default()
        .with_features(FeatureChoice::Angle(angle))
        .with_extra_loops(extra)
        .with_quad_mesh(quads);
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
        if let Some(q) = out.quads() {
            let d = q.feature_distance(l);
            let quality = q.quality(&l.mesh);
            println!(
                "  quads: {} faces, least scaled Jacobian {:.3}; covered features to quad \
                 edges: max {:.3}% (at {:.4}), mean {:.4}% of the mean quad edge {:.4}",
                q.quads.len(),
                quality.scaled_jacobian_min,
                100.0 * d.max / d.mean_edge_length,
                d.at,
                100.0 * d.mean / d.mean_edge_length,
                d.mean_edge_length
            );
        }
        for (cause, length) in c.by_cause() {
            println!("  {:5.1}%  {cause:?}", 100.0 * length / c.total);
        }
        // The curves with the most length off the arcs, as the report lists them.
        for u in UncoveredFeatureReport::of(l)
            .unwrap_or_default()
            .iter()
            .take(8)
        {
            println!(
                "    {} ({:.3} long): {:.3} off the arcs, mostly {:?}",
                u.name, u.curve_length, u.length, u.cause
            );
        }
    }
    Ok(())
}
