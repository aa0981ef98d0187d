//! Inputs the fuzz targets (`fuzz/`, see its README) found, kept as tests.
//!
//! The reader targets found nothing in their campaign; the hostile headers the issue
//! asked about are in `io_hostile_headers`. The `pipeline_tiny` inputs, kept in
//! `fuzz/regressions/pipeline_tiny/`, ran without end in the quad mesh's variational
//! untangling (argmin's line search has no bound of its own) until its energy
//! evaluations were bounded; they are replayed here as the fuzz target builds them
//! ([`shapes::tiny_from_bytes`]).
//!
//! Of the `layout_tiny` inputs, kept in `fuzz/regressions/layout_tiny/`, two are moved
//! boxes (48 and 12 faces) on which the field's splitting of edges between neighbouring
//! singularities never ended (each split made a new singularity next to the old ones,
//! and the mesh grew without bound: over 10 GB in 300 s). The others (moved shapes of
//! 96 and 180 faces) are only slow: up to three attempts (kept apart, subdivided, then
//! along each other) take one to a few seconds in a release build, and exceeded the
//! campaign's timeout under AddressSanitizer on a loaded machine.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use dualloops::field::FieldError;
use dualloops::mesh::shapes;
use dualloops::{Error, Options, Output, Pipeline, TriMesh, layout};

use crate::common::Rng;

/// The kept inputs of the fuzz target `pipeline_tiny`.
fn pipeline_tiny_inputs() -> Vec<(String, Vec<u8>)> {
    kept_inputs("pipeline_tiny")
}

/// The inputs kept in `fuzz/regressions/<target>/`, by name.
fn kept_inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target);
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
        if let Some(mesh) = tiny_mesh(bytes) {
            let _ = replay(name, &mesh, &options);
        }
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

/// The mesh the pipeline targets build from `bytes`, if any.
fn tiny_mesh(bytes: &[u8]) -> Option<TriMesh> {
    let soup = shapes::tiny_from_bytes(bytes)?;
    TriMesh::from_soup(soup).ok().map(|(mesh, _)| mesh)
}

/// Runs the layout of kept input `name` with `options` (whose time limit tells a hang
/// from a run), prints how it ended, and fails if the limit stopped it.
fn replay(name: &str, mesh: &TriMesh, options: &Options) -> Result<Output, Error> {
    let start = Instant::now();
    let result = layout(mesh, options);
    eprintln!(
        "{name}: {} faces, {:.2} s: {}",
        mesh.n_faces(),
        start.elapsed().as_secs_f64(),
        match &result {
            Ok(o) => format!("{} patches", o.layout().patches.len()),
            Err(e) => e.to_string(),
        }
    );
    assert!(
        !matches!(result, Err(Error::Stopped { .. })),
        "{name} ran on"
    );
    result
}

/// Every kept `layout_tiny` input ends (under a limit that only tells a hang from a
/// run), and the moved boxes end at once in the field stage, with the error that says
/// why (their singularities cannot be kept off each other's edges), where they grew the
/// mesh without end before.
#[test]
fn the_layout_ends_on_every_kept_layout_tiny_input() {
    let inputs = kept_inputs("layout_tiny");
    assert!(inputs.len() >= 4, "{} inputs", inputs.len());
    let options = Options::default()
        .with_optimize(false)
        .with_time_limit(Duration::from_secs(120));
    let boxes = [
        "timeout-55a22bf06e91ab1d2e047ac45fa41f32b1a645a8",
        "timeout-5db63e1ab22f10b4b98d3087205b5a6793039f67",
    ];
    for (name, bytes) in &inputs {
        let mesh = tiny_mesh(bytes).expect("the input makes a valid mesh");
        let result = replay(name, &mesh, &options);
        if boxes.contains(&name.as_str()) {
            assert!(
                matches!(
                    result,
                    Err(Error::Field(FieldError::AdjacentSingularities { .. }))
                ),
                "{name}: {:?}",
                result.err()
            );
        }
    }
}

/// On tiny meshes made from random bytes (as the fuzz targets make them), the field
/// either has no two singularities on one edge (what the loops and the arrangement
/// assume) or is the error that says they could not be split apart: never a field that
/// breaks the assumption, and never a run that does not end.
#[test]
fn no_field_leaves_singularities_on_one_edge() {
    let mut rng = Rng(31);
    let (mut fields, mut refused) = (0, 0);
    for case in 0..400 {
        let len = 8 + rng.below(120);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.below(256) as u8).collect();
        // Half of them on the built-in shapes (even first byte), where fields are found.
        if case % 2 == 0 {
            bytes[0] &= !1;
        }
        let Some(mesh) = tiny_mesh(&bytes) else {
            continue;
        };
        match Pipeline::new(&Options::default()).field(&mesh) {
            Ok(out) => {
                let field = &out.field;
                let m = field.mesh();
                let singular: Vec<bool> = field
                    .vertex_index_quarters()
                    .iter()
                    .map(|&q| q != 0)
                    .collect();
                for e in 0..m.n_edges() as u32 {
                    let [a, b] = m.edge_vertices(e);
                    assert!(
                        !(singular[a as usize] && singular[b as usize]),
                        "case {case} ({bytes:?}): singular vertices {a} and {b} share an edge"
                    );
                }
                fields += 1;
            }
            Err(Error::Field(FieldError::AdjacentSingularities { .. })) => refused += 1,
            Err(_) => {}
        }
    }
    eprintln!("{fields} fields, {refused} refused for neighbouring singularities");
    assert!(fields >= 100, "only {fields} fields");
}
