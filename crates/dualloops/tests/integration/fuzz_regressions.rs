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

use dualloops::field::{CrossField, FieldError};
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
/// run). The moved boxes grew the mesh without end, and then ended with the field's
/// error for singularities it could not keep apart: splitting an edge made a singular
/// midpoint, from the two halves rounding the field's 45° turn apart. Their fields now
/// split a few edges and end, with every singularity on a vertex of the input.
#[test]
fn the_layout_ends_on_every_kept_layout_tiny_input() {
    let inputs = kept_inputs("layout_tiny");
    assert!(inputs.len() >= 4, "{} inputs", inputs.len());
    let options = Options::default()
        .with_optimize(false)
        .with_time_limit(Duration::from_secs(120));
    for (name, bytes) in &inputs {
        let mesh = tiny_mesh(bytes).expect("the input makes a valid mesh");
        let result = replay(name, &mesh, &options);
        assert!(
            !matches!(
                result,
                Err(Error::Field(FieldError::AdjacentSingularities { .. }))
            ),
            "{name}: {:?}",
            result.err()
        );
        let field = Pipeline::new(&options).field(&mesh).expect("a field");
        check_split_field(name, &mesh, &field.field);
    }
}

/// What splitting edges must keep: no singularity on a split midpoint (each sees the
/// field of one face on either side, so it is regular), the matchings of every edge
/// inverse to each other, the indices summing to 4χ on a closed mesh (Poincaré–Hopf, in
/// quarter turns),
/// and no two singularities on one edge.
fn check_split_field(name: &str, input: &TriMesh, field: &CrossField) {
    let m = field.mesh();
    let index = field.vertex_index_quarters();
    for (v, &q) in index.iter().enumerate().skip(input.n_vertices()) {
        assert_eq!(q, 0, "{name}: split midpoint {v} is singular");
    }
    for h in 0..m.n_halfedges() as u32 {
        if let Some(t) = m.twin(h) {
            assert_eq!(
                (field.matching(h) + field.matching(t)) % 4,
                0,
                "{name}: half-edges {h} and {t} disagree"
            );
        }
    }
    let closed = (0..m.n_halfedges() as u32).all(|h| m.twin(h).is_some());
    let sum: i32 = index.iter().sum();
    if closed {
        assert_eq!(
            i64::from(sum),
            4 * m.euler_characteristic(),
            "{name}: index sum"
        );
    }
    for e in 0..m.n_edges() as u32 {
        let [a, b] = m.edge_vertices(e);
        assert!(
            index[a as usize] == 0 || index[b as usize] == 0,
            "{name}: singular vertices {a} and {b} share an edge"
        );
    }
}

/// On tiny meshes made from random bytes (as the fuzz targets make them), the field
/// keeps what splitting edges must keep ([`check_split_field`]), and is never refused
/// for singularities it could not keep apart: never a field that breaks the loops'
/// assumptions, and never a run that does not end.
#[test]
fn no_field_leaves_singularities_on_one_edge() {
    let mut rng = Rng(31);
    let (mut fields, mut refused, mut split) = (0, 0, 0);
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
                check_split_field(&format!("case {case} ({bytes:?})"), &mesh, &out.field);
                fields += 1;
                split += usize::from(out.field.edges_split() > 0);
            }
            Err(Error::Field(FieldError::AdjacentSingularities { .. })) => refused += 1,
            Err(_) => {}
        }
    }
    eprintln!(
        "{fields} fields ({split} with edges split), {refused} refused for neighbouring singularities"
    );
    assert_eq!(refused, 0, "fields refused for neighbouring singularities");
    assert!(split >= 20, "only {split} fields split edges");
    assert!(fields >= 100, "only {fields} fields");
}
