//! The whole pipeline, `dualloops::layout` with the default options, on tiny meshes
//! (at most a few hundred faces) built from the fuzz bytes by
//! `dualloops::mesh::shapes::tiny_from_bytes` (see `tiny.rs`). It must return `Ok` or
//! `Err`, never panic; a mesh the validation refuses is fine (nothing else runs).
//! `crates/dualloops/tests/integration/fuzz_regressions.rs` replays the inputs kept in
//! `fuzz/regressions/pipeline_tiny/` the same way.
#![no_main]

mod tiny;

use dualloops::{Options, layout};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Some(mesh) = tiny::tiny_mesh(bytes) {
        let _ = layout(&mesh, &Options::default());
    }
});
