//! The mesh that `layout_tiny` and `pipeline_tiny` build from the fuzz bytes, as
//! `crates/dualloops/tests/integration/fuzz_regressions.rs` does.

use dualloops::TriMesh;
use dualloops::mesh::shapes::tiny_from_bytes;

/// The mesh of `bytes` (see [`tiny_from_bytes`]), or `None` when they make no soup or
/// one the validation refuses (that is fine: nothing else runs).
pub fn tiny_mesh(bytes: &[u8]) -> Option<TriMesh> {
    let soup = tiny_from_bytes(bytes)?;
    TriMesh::from_soup(soup).ok().map(|(mesh, _repairs)| mesh)
}
