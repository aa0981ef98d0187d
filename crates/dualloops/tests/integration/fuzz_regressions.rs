//! Inputs the fuzz targets (`fuzz/`, see its README) found, kept as tests.
//!
//! The reader targets found nothing in their campaign; the hostile headers the issue
//! asked about are in `io_hostile_headers`. The `pipeline_tiny` input below ran without
//! end in the quad mesh's variational untangling, until its evaluations were bounded
//! (the input files are in `fuzz/regressions/pipeline_tiny/`).

use std::time::{Duration, Instant};

use dualloops::mesh::shapes;
use dualloops::{DVec3, Options, TriMesh, layout};

/// What `pipeline_tiny` builds from an input whose first byte is even: `mesh` with its
/// vertices moved by the signed byte triples of `moves`, cycling over the vertices,
/// scaled by 2^-(scale % 16) / 127.
fn moved(mesh: &TriMesh, scale: u8, moves: &[u8]) -> TriMesh {
    let mut positions = mesh.positions().to_vec();
    let amplitude = 0.5f64.powi(i32::from(scale % 16)) / 127.0;
    let n = positions.len();
    for (i, d) in moves.chunks_exact(3).enumerate() {
        let delta = DVec3::new(
            f64::from(d[0] as i8),
            f64::from(d[1] as i8),
            f64::from(d[2] as i8),
        );
        positions[i % n] += amplitude * delta;
    }
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("a valid mesh")
}

/// Runs the layout, returning how long it took.
fn layout_time(mesh: &TriMesh) -> Duration {
    let start = Instant::now();
    let result = layout(mesh, &Options::default());
    let elapsed = start.elapsed();
    eprintln!(
        "layout of {} faces: {} in {elapsed:?}",
        mesh.n_faces(),
        if result.is_ok() { "Ok" } else { "Err" }
    );
    elapsed
}

/// `fuzz/regressions/pipeline_tiny/timeout-eb737d20f00fd51e5bdd2d07b515e65b7a7e3c55`:
/// the 20-face icosahedron with six vertices moved by at most 5% of its radius. The
/// fuzz build (AddressSanitizer) ran out its 10 s in the quad-mesh untangling of the
/// optimize stage (`quadmesh::foldover::untangle_in_charts`); a release build without
/// sanitizer had not finished after 300 s (one rayon thread).
#[test]
fn pipeline_tiny_timeout_on_a_moved_icosahedron() {
    let input: &[u8] = &[
        0x02, 0x01, 0x04, 0x01, 0x03, 0x04, 0x07, 0x00, 0x04, 0x02, 0x01, 0x0a, 0x00, 0x05, 0x01,
        0x02, 0x05, 0x00, 0xa3, 0x08, 0x00, 0x00, 0x08,
    ];
    assert_eq!(input[1] % 8, 1, "the icosahedron");
    let mesh = moved(&shapes::icosphere(1.0, 0), input[2], &input[3..]);
    let elapsed = layout_time(&mesh);
    // It ran on without end (argmin's line search has no bound of its own); now well
    // under a second. The bound only tells a hang from a run.
    assert!(elapsed < Duration::from_secs(120), "{elapsed:?}");
}
