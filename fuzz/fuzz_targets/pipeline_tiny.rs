//! The whole pipeline, `dualloops::layout` with the default options, on tiny meshes
//! (at most a few hundred faces) built from the fuzz bytes by
//! `dualloops::mesh::shapes::tiny_from_bytes` (which says how). It must return `Ok` or
//! `Err`, never panic; a mesh the validation refuses is fine (nothing else runs).
//! `crates/dualloops/tests/integration/fuzz_regressions.rs` replays the inputs kept in
//! `fuzz/regressions/pipeline_tiny/` the same way.
#![no_main]

use dualloops::mesh::shapes::tiny_from_bytes;
use dualloops::{Options, TriMesh, layout};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let Some(soup) = tiny_from_bytes(bytes) else {
        return;
    };
    let Ok((mesh, _repairs)) = TriMesh::from_soup(soup) else {
        return;
    };
    let _ = layout(&mesh, &Options::default());
});
