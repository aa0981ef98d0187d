//! Inputs the fuzz targets (`fuzz/`, see its README) found, kept as tests.
//!
//! The reader targets found nothing in their campaign; the hostile headers the issue
//! asked about are in `io_hostile_headers`. The `pipeline_tiny` inputs, kept in
//! `fuzz/regressions/pipeline_tiny/`, ran without end in the quad mesh's variational
//! untangling (argmin's line search has no bound of its own) until its energy
//! evaluations were bounded; they are replayed here as the fuzz target builds them
//! ([`shapes::tiny_from_bytes`]).

use std::path::PathBuf;
use std::time::Duration;

use dualloops::mesh::shapes;
use dualloops::{Error, Options, TriMesh, layout};

/// The kept inputs of the fuzz target `pipeline_tiny`.
fn pipeline_tiny_inputs() -> Vec<(String, Vec<u8>)> {
    let dir =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/pipeline_tiny");
    let mut inputs: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let path = e.expect("a directory entry").path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            (
                name.unwrap_or_default(),
                std::fs::read(&path).expect("a readable input"),
            )
        })
        .collect();
    inputs.sort();
    inputs
}

#[test]
fn the_pipeline_ends_on_every_kept_pipeline_tiny_input() {
    let inputs = pipeline_tiny_inputs();
    assert!(inputs.len() >= 5, "{} inputs", inputs.len());
    // The limit only tells a hang from a run (each takes about a second at most).
    let options = Options::default().with_time_limit(Duration::from_secs(120));
    for (name, bytes) in &inputs {
        let soup = shapes::tiny_from_bytes(bytes).expect("each input makes a soup");
        let Ok((mesh, _)) = TriMesh::from_soup(soup) else {
            continue;
        };
        let result = layout(&mesh, &options);
        eprintln!(
            "{name}: {} faces, {}",
            mesh.n_faces(),
            match &result {
                Ok(o) => format!("{} patches", o.layout().patches.len()),
                Err(e) => e.to_string(),
            }
        );
        assert!(
            !matches!(result, Err(Error::Stopped { .. })),
            "{name} ran on"
        );
    }
}

/// The first of them: the 20-face icosahedron with six vertices moved by at most 5% of
/// its radius, which ran on for more than 300 s in a plain release build.
#[test]
fn the_moved_icosahedron_is_one_of_them() {
    let inputs = pipeline_tiny_inputs();
    let (_, bytes) = inputs
        .iter()
        .find(|(name, _)| name == "timeout-eb737d20f00fd51e5bdd2d07b515e65b7a7e3c55")
        .expect("the icosahedron's input");
    let soup = shapes::tiny_from_bytes(bytes).expect("a soup");
    assert_eq!(soup.triangles.len(), 20);
}
