//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The shared test meshes: `DUALLOOPS_MESHES` if set (and then it must exist: the test
/// fails rather than skips), else the folder beside the checkout if there is one.
pub fn meshes_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("DUALLOOPS_MESHES") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.is_dir(),
            "DUALLOOPS_MESHES={} is not a folder",
            dir.display()
        );
        return Some(dir);
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("note: no shared meshes found (set DUALLOOPS_MESHES); skipped");
        None
    }
}

/// The `.obj` files of the shared meshes folder, sorted by name.
pub fn obj_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("the meshes folder is readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    files
}
