//! The OBJ reader, then validation: what `dualloops::mesh::io::load` (the CLI's
//! entry point) does with a file's bytes. Any result is fine; a panic, a hang or a
//! large allocation is a bug.
#![no_main]

use dualloops::mesh::io::{self, Format};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let _ = io::load_bytes(bytes, Format::Obj);
});
