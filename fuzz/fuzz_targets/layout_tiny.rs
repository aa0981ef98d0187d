//! The pipeline up to the layout (stages 1 to 5: field, coverings, loops, separation,
//! primalization) without the optimization (paper 5.4), on the same tiny meshes as
//! `pipeline_tiny` (see `tiny.rs`). The optimization refines the layout into a quad mesh
//! and relaxes it, which costs most of a `pipeline_tiny` run; without it the
//! combinatorial stages are fuzzed many times more often. It must return `Ok` or `Err`,
//! never panic.
#![no_main]

mod tiny;

use dualloops::{Options, layout};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Some(mesh) = tiny::tiny_mesh(bytes) {
        let _ = layout(&mesh, &Options::default().with_optimize(false));
    }
});
