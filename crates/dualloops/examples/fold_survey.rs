//! Which small shared meshes fold a quad corner with each crowded-node start (a survey
//! to pick test fixtures): `cargo run --release --example fold_survey -- FILE.obj...`

use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io::load;
use dualloops::pipeline::{PipelineOptions, loops_and_layout};
use dualloops::primal::{CrowdedNode, LayoutOptions};
use dualloops::quadmesh::{QuadMeshOptions, quad_mesh};

fn main() {
    for path in std::env::args().skip(1) {
        let Ok(loaded) = load(std::path::Path::new(&path)) else {
            continue;
        };
        let mesh = loaded.mesh;
        let edge = (2.0 * mesh.area() / mesh.n_faces() as f64).sqrt();
        for crowded_node in [CrowdedNode::Last, CrowdedNode::Widest, CrowdedNode::First] {
            let Ok(field) = cross_field(&mesh, &FieldOptions::default()) else {
                continue;
            };
            let options = PipelineOptions {
                layout: LayoutOptions {
                    crowded_node,
                    ..LayoutOptions::default()
                },
                ..PipelineOptions::default()
            };
            let Ok(run) = loops_and_layout(field, &options, |_| {}) else {
                continue;
            };
            let unseparated = run.separation.arrangement.unseparated_singularity_pairs();
            let folded = quad_mesh(&run.layout, edge, &QuadMeshOptions::default())
                .map(|q| q.quality(&run.layout.mesh).inverted_corners);
            println!("{path} {crowded_node:?}: unseparated {unseparated}, folded {folded:?}");
        }
    }
}
