//! Every shared mesh loads with the statistics of `shared/meshes/MANIFEST.md`.
//!
//! The folder comes from `DUALLOOPS_MESHES`; without it, `../../../shared/meshes` beside
//! the workspace is used if it exists, else the tests are skipped with a note. A variable
//! naming a missing folder is an error (a misconfigured CI must not pass silently).

use crate::common::{meshes_dir, obj_files};

use dualloops::mesh::io::{self, Format};

/// One row of MANIFEST.md's table.
struct Expected {
    file: &'static str,
    faces: usize,
    vertices: usize,
    edges: usize,
    genus: i64,
    boundary_loops: usize,
}

const fn row(
    file: &'static str,
    faces: usize,
    vertices: usize,
    edges: usize,
    genus: i64,
    boundary_loops: usize,
) -> Expected {
    Expected {
        file,
        faces,
        vertices,
        edges,
        genus,
        boundary_loops,
    }
}

/// MANIFEST.md's table, copied by hand (more robust than parsing Markdown at test time).
const MANIFEST: &[Expected] = &[
    row("fertility.obj", 35666, 17827, 53499, 4, 0),
    row("fertility_9k.obj", 9000, 4494, 13500, 4, 0),
    row("rockerarm.obj", 20088, 10044, 30132, 1, 0),
    row("rockerarm_5k.obj", 5000, 2500, 7500, 1, 0),
    row("botijo.obj", 82332, 41158, 123498, 5, 0),
    row("3holes.obj", 7200, 3596, 10800, 3, 0),
    row("joint.obj", 41808, 20902, 62712, 2, 0),
    row("block.obj", 4272, 2132, 6408, 3, 0),
    row("elk.obj", 48026, 24013, 72039, 1, 0),
    row("fandisk.obj", 14454, 7229, 21681, 0, 0),
    row("bunny.obj", 22490, 11247, 33735, 0, 0),
    row("bunny_boundary.obj", 9999, 5051, 15053, 0, 5),
    row("spot.obj", 5856, 2930, 8784, 0, 0),
    row("kitten.obj", 3700, 1850, 5550, 1, 0),
    row("torus.obj", 1536, 768, 2304, 1, 0),
    row("cube.obj", 12, 8, 18, 0, 0),
    row("bumpy_cube.obj", 39936, 19970, 59904, 0, 0),
    row("eight.obj", 11092, 5544, 16638, 2, 0),
    row("double_torus.obj", 3424, 1710, 5136, 2, 0),
    row("genus3.obj", 13312, 6652, 19968, 3, 0),
    row("casting.obj", 10224, 5096, 15336, 9, 0),
];

#[test]
fn every_shared_mesh_matches_the_manifest() {
    let Some(dir) = meshes_dir() else { return };
    let files = obj_files(&dir);
    assert!(!files.is_empty(), "no .obj files in {}", dir.display());
    for path in &files {
        let name = path.file_name().unwrap().to_str().unwrap();
        let expected = MANIFEST
            .iter()
            .find(|e| e.file == name)
            .unwrap_or_else(|| panic!("{name} has no entry in the test's copy of MANIFEST.md"));
        let loaded = io::load(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mesh = &loaded.mesh;
        assert_eq!(loaded.format, Format::Obj);
        assert_eq!(mesh.n_faces(), expected.faces, "{name}: faces");
        assert_eq!(mesh.n_vertices(), expected.vertices, "{name}: vertices");
        assert_eq!(mesh.n_edges(), expected.edges, "{name}: edges");
        assert_eq!(mesh.genus(), expected.genus, "{name}: genus");
        assert_eq!(
            mesh.boundary_loops().len(),
            expected.boundary_loops,
            "{name}: boundary loops"
        );
        let chi = expected.vertices as i64 - expected.edges as i64 + expected.faces as i64;
        assert_eq!(mesh.euler_characteristic(), chi, "{name}: chi");
        assert_eq!(
            chi,
            2 - 2 * expected.genus - expected.boundary_loops as i64,
            "{name}: the manifest's own numbers"
        );
        // MANIFEST.md: every file was already clean, closed ones outward and connected.
        assert!(loaded.repairs.is_empty(), "{name}: {:?}", loaded.repairs);
        if expected.boundary_loops == 0 {
            assert_eq!(mesh.components().count, 1, "{name}: components");
            assert!(mesh.signed_volume() > 0.0, "{name}: outward");
        }
    }
    for e in MANIFEST {
        assert!(
            files.iter().any(|p| p.ends_with(e.file)),
            "{} is listed in MANIFEST.md but missing from {}",
            e.file,
            dir.display()
        );
    }
}

#[test]
fn bunny_loads_without_repairs() {
    let Some(dir) = meshes_dir() else { return };
    let loaded = io::load(&dir.join("bunny.obj")).expect("bunny.obj loads");
    assert!(loaded.repairs.is_empty(), "{:?}", loaded.repairs);
    assert!(loaded.mesh.require_closed_connected().is_ok());
}

#[test]
fn the_open_bunny_is_valid_but_not_closed() {
    let Some(dir) = meshes_dir() else { return };
    let loaded = io::load(&dir.join("bunny_boundary.obj")).expect("bunny_boundary.obj loads");
    let err = loaded.mesh.require_closed_connected().unwrap_err();
    assert!(
        matches!(
            err,
            dualloops::mesh::SurfaceError::HasBoundary { loops: 5, .. }
        ),
        "{err}"
    );
}
