use dualloops::features::Features;
use dualloops::field::{FieldOptions, cross_field_of_shape};
use dualloops::mesh::io;
use dualloops::pipeline::{PipelineOptions, loops_and_layout};
fn main() {
    for p in std::env::args().skip(1) {
        let mesh = io::load(std::path::Path::new(&p)).unwrap().mesh;
        let _ = 0; let d = dualloops::scale::diagonal(&mesh);
        let h = mesh.mean_edge_length();
        println!("h/diag {:.4}", h / d);
        for (label, o) in [
            ("unit 1.25", FieldOptions::default()),
            ("unit 3", FieldOptions { unit_length: 3.0, ..FieldOptions::default() }),
        ] {
            let f = cross_field_of_shape(&mesh, Features::auto(&mesh), &o).unwrap();
            let s = f.singularities().len();
            let run = loops_and_layout(f, &PipelineOptions::default(), |_| {}).unwrap();
            println!("{p} {label}: {s} sing, {} patches, coverage {:?}, dev {:.2}, valid {}", run.layout.patches.len(), run.layout.feature_coverage(), run.layout.arc_field_deviation_deg_mean, run.layout.checks.valid);
        }
    }
}
