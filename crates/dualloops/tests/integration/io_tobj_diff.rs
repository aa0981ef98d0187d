//! Differential test: our OBJ reader against `tobj` (with `use_f64`), on every shared
//! mesh and on generated files with polygons, slashes, negative indices and groups.
//!
//! `tobj` renumbers vertices per model (in order of first use), so triangles are compared
//! through their corner positions (bitwise) and through the vertex renumbering, which
//! must be one-to-one.

use crate::common::meshes_dir;

use std::collections::HashMap;

use dualloops::mesh::PolygonSoup;
use dualloops::mesh::io::{self, Format};

fn tobj_options() -> tobj::LoadOptions {
    tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    }
}

/// Asserts that `ours` and tobj's models hold the same triangles over the same positions.
fn assert_same(name: &str, ours: &PolygonSoup, models: &[tobj::Model]) {
    let mut t = 0; // our triangle counter, across tobj's models
    for model in models {
        let mesh = &model.mesh;
        let mut to_ours: HashMap<u32, u32> = HashMap::new();
        let mut from_ours: HashMap<u32, u32> = HashMap::new();
        assert_eq!(mesh.indices.len() % 3, 0, "{name}");
        for tri in mesh.indices.chunks(3) {
            let our_tri = ours.triangles[t];
            for (k, &theirs) in tri.iter().enumerate() {
                let mine = our_tri[k];
                let p = ours.positions[mine as usize];
                let q = &mesh.positions[3 * theirs as usize..3 * theirs as usize + 3];
                assert_eq!(
                    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()],
                    [q[0].to_bits(), q[1].to_bits(), q[2].to_bits()],
                    "{name}: triangle {t} corner {k}"
                );
                assert_eq!(*to_ours.entry(theirs).or_insert(mine), mine, "{name}");
                assert_eq!(*from_ours.entry(mine).or_insert(theirs), theirs, "{name}");
            }
            t += 1;
        }
    }
    assert_eq!(t, ours.triangles.len(), "{name}: triangle count");
}

#[test]
fn shared_meshes_read_exactly_like_tobj() {
    let Some(dir) = meshes_dir() else { return };
    let mut checked = 0;
    for path in crate::common::obj_files(&dir) {
        let name = path.display().to_string();
        let ours = io::read_soup(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (models, _) = tobj::load_obj(&path, &tobj_options()).expect("tobj reads it");
        assert_same(&name, &ours, &models);
        // One model and every vertex used: then tobj's numbering must be ours too.
        if let [model] = models.as_slice() {
            assert_eq!(
                model.mesh.positions.len() / 3,
                ours.positions.len(),
                "{name}"
            );
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} meshes checked");
}

#[test]
fn generated_polygon_files_read_exactly_like_tobj() {
    let text = "\
# a cube as quads, with texture and normal indices, groups and relative indices
mtllib cube.mtl
o cube
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1\r
vt 0 0
vt 1 0
vt 1 1
vn 0 0 1
g bottom
usemtl red
s off
f 1/1 4/2 3/3 2/1
f 5//1 6//1 7//1 8//1
g sides
f -8/1/1 -7/2/1 -3/3/1 -4/1/1
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
";
    let ours = io::read_soup_bytes(text.as_bytes(), Format::Obj).expect("ours reads it");
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &tobj_options(), |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .expect("tobj reads it");
    assert_eq!(ours.triangles.len(), 12);
    assert_same("generated cube", &ours, &models);
    let mesh = dualloops::TriMesh::new(ours.positions, ours.triangles).expect("a valid cube");
    assert_eq!(mesh.genus(), 0);
}
