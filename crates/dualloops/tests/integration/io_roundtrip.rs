//! Writers and readers agree exactly: write → read preserves positions bitwise and
//! triangles identically (OBJ, PLY ASCII, PLY binary); OFF and STL files generated here
//! read back to the surfaces they were made from.

use std::path::{Path, PathBuf};

use dualloops::DVec3;
use dualloops::mesh::io::{self, Format, ObjWriter, PlyEncoding, PlyWriter};
use dualloops::mesh::{PolygonSoup, TriMesh};

// ------------------------------------------------------------------ shapes and helpers

fn tetrahedron() -> TriMesh {
    TriMesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    )
    .unwrap()
}

fn octahedron_positions() -> Vec<DVec3> {
    crate::common::OCTAHEDRON_POSITIONS
        .iter()
        .map(|&p| DVec3::from_array(p))
        .collect()
}

use crate::common::OCTAHEDRON_FACES as OCTAHEDRON;

/// An octahedron with awkward coordinates: thirds, tiny and huge magnitudes, subnormal
/// offsets, so that any lossy float formatting would show.
fn awkward_octahedron() -> TriMesh {
    let scale = [1.0 / 3.0, 1e-5, 7.0e4, std::f64::consts::PI, 0.1, 1e-7];
    let positions = octahedron_positions()
        .into_iter()
        .zip(scale)
        .map(|(p, s)| p * s * 1e-60 + DVec3::new(5e-324, -0.0, 1e-310))
        .collect();
    TriMesh::new(positions, OCTAHEDRON.to_vec()).unwrap()
}

fn assert_identical(a: &TriMesh, b: &TriMesh, what: &str) {
    assert_eq!(a.n_vertices(), b.n_vertices(), "{what}: vertices");
    for (v, (p, q)) in a.positions().iter().zip(b.positions()).enumerate() {
        assert_eq!(
            p.to_array().map(f64::to_bits),
            q.to_array().map(f64::to_bits),
            "{what}: vertex {v}: {p} vs {q}"
        );
    }
    assert_eq!(a.triangles(), b.triangles(), "{what}: triangles");
}

fn from_bytes(bytes: &[u8], format: Format) -> TriMesh {
    let soup = io::read_soup_bytes(bytes, format).unwrap_or_else(|e| panic!("{e}"));
    let (mesh, repairs) = TriMesh::from_soup(soup).unwrap_or_else(|e| panic!("{e}"));
    assert!(repairs.is_empty(), "{repairs:?}");
    mesh
}

fn shared_mesh(name: &str) -> Option<TriMesh> {
    let dir = match std::env::var_os("DUALLOOPS_MESHES") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes"),
    };
    let path = dir.join(name);
    if !path.is_file() {
        eprintln!("note: {} not found; skipping that part", path.display());
        return None;
    }
    Some(io::load(&path).unwrap().mesh)
}

fn meshes() -> Vec<(String, TriMesh)> {
    let mut out = vec![
        ("tetrahedron".to_string(), tetrahedron()),
        ("awkward octahedron".to_string(), awkward_octahedron()),
    ];
    if let Some(m) = shared_mesh("botijo.obj") {
        out.push(("botijo".to_string(), m));
    }
    out
}

// ------------------------------------------------------------------ OBJ and PLY

#[test]
fn obj_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    for (name, mesh) in meshes() {
        let path = dir.path().join("out.obj");
        io::write_obj(&path, &mesh).unwrap();
        let back = io::load(&path).unwrap();
        assert!(back.repairs.is_empty(), "{name}");
        assert_identical(&mesh, &back.mesh, &name);
    }
}

#[test]
fn ply_round_trips_are_exact() {
    let dir = tempfile::tempdir().unwrap();
    for (name, mesh) in meshes() {
        let patch: Vec<i32> = (0..mesh.n_faces() as i32).map(|f| f % 7 - 3).collect();
        let rgb: Vec<[u8; 3]> = (0..mesh.n_faces()).map(|f| [f as u8, 0, 255]).collect();
        for encoding in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
            let path = dir.path().join("out.ply");
            PlyWriter::new(&mesh)
                .encoding(encoding)
                .comment("round trip")
                .face_property_i32("patch", &patch)
                .face_colors(&rgb)
                .write(&path)
                .unwrap();
            let back = io::load(&path).unwrap();
            assert!(back.repairs.is_empty(), "{name} {encoding:?}");
            assert_identical(&mesh, &back.mesh, &format!("{name} {encoding:?}"));
        }
    }
}

#[test]
fn ply_header_lists_the_face_properties_in_order() {
    let mesh = tetrahedron();
    let ids = [1, 2, 3, 4];
    let rgb = [[1, 2, 3]; 4];
    let bytes = PlyWriter::new(&mesh)
        .ascii()
        .face_property_i32("patch", &ids)
        .face_colors(&rgb)
        .to_bytes()
        .unwrap();
    let text = String::from_utf8(bytes).unwrap();
    assert!(text.contains(
        "element face 4\nproperty list uchar int vertex_indices\nproperty int patch\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    ));
    assert!(text.ends_with("3 0 3 2 4 1 2 3\n"), "{text}");
}

#[test]
fn ply_writer_refuses_mismatched_properties() {
    let mesh = tetrahedron();
    let short = [1, 2];
    let err = PlyWriter::new(&mesh)
        .face_property_i32("patch", &short)
        .to_bytes()
        .unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert!(
        err.to_string()
            .contains("2 values but the mesh has 4 faces")
    );
    let ids = [0; 4];
    let err = PlyWriter::new(&mesh)
        .face_property_i32("my patch", &ids)
        .to_bytes()
        .unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    let err = PlyWriter::new(&mesh)
        .face_property_i32("red", &ids)
        .face_colors(&[[0; 3]; 4])
        .to_bytes()
        .unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
}

/// Every finite f64 bit pattern (sampled) survives the text formats' formatting.
#[test]
fn text_coordinates_round_trip_bitwise() {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut points = Vec::new();
    while points.len() < 3000 {
        let p = DVec3::new(
            f64::from_bits(next()),
            f64::from_bits(next()),
            f64::from_bits(next() >> (next() % 64)),
        );
        if p.is_finite() {
            points.push(p);
        }
    }
    let mut obj = ObjWriter::new();
    obj.vertices(&points);
    obj.face(&[0, 1, 2]);
    let soup = io::read_soup_bytes(&obj.finish(), Format::Obj).unwrap();
    for (p, q) in points.iter().zip(&soup.positions) {
        assert_eq!(
            p.to_array().map(f64::to_bits),
            q.to_array().map(f64::to_bits)
        );
    }
}

#[test]
fn obj_writer_writes_groups_objects_polylines_points_and_comments() {
    let mesh = tetrahedron();
    let mut obj = ObjWriter::new();
    obj.comment("layout\nsecond line");
    let base = obj.vertices(mesh.positions());
    obj.group("patch 0");
    obj.triangles(base, &mesh.triangles()[..2]);
    obj.group("patch_1");
    obj.triangles(base, &mesh.triangles()[2..]);
    obj.object("arcs").polyline(&[0, 1, 2, 0]);
    obj.object("singularities").comment("index 1/4").point(3);
    let text = String::from_utf8(obj.clone().finish()).unwrap();
    let expected_tail = "g patch_0\nf 1 3 2\nf 1 2 4\ng patch_1\nf 2 3 4\nf 1 4 3\n\
                         o arcs\nl 1 2 3 1\no singularities\n# index 1/4\np 4\n";
    assert!(
        text.starts_with("# layout\n# second line\nv 0.0 0.0 0.0\n"),
        "{text}"
    );
    assert!(text.ends_with(expected_tail), "{text}");
    // Our reader takes the faces and ignores the rest.
    let back = from_bytes(text.as_bytes(), Format::Obj);
    assert_identical(&mesh, &back, "grouped tetrahedron");
    let tobj_ok = tobj::load_obj_buf(
        &mut text.as_bytes(),
        &tobj::LoadOptions {
            triangulate: true,
            ignore_lines: true,
            ignore_points: true,
            ..Default::default()
        },
        |_| Err(tobj::LoadError::OpenFileFailed),
    );
    assert!(tobj_ok.is_ok(), "tobj reads our output too");
}

#[test]
fn obj_accepts_the_usual_extras() {
    let text = "# header\r\n\
                mtllib a.mtl\r\n\
                f 1 3 2 # faces before their vertices\r\n\
                v 0 0 0 1.0\r\n\
                v\t1 0 0 0.5 0.5 0.5\r\n\
                v 0 1 0 1 0.2 0.2 0.2\r\n\
                vp 0.5\n\
                curv 0 1 1 2\n\
                c_interp off\n\
                \n\
                v 0 0 1\n\
                f -4/1 -3/2 -1/3\n\
                f 2//1 3//1 4//1\n\
                f 1/1/1 4/1/1 3/1/1";
    let soup = io::read_soup_bytes(text.as_bytes(), Format::Obj).unwrap();
    assert_eq!(soup.positions[1], DVec3::X);
    assert_eq!(
        soup.triangles,
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    );
    assert_eq!(soup.origins[1].line, Some(12));
    assert_eq!(soup.origins[3].face, 3);
    let (mesh, repairs) = TriMesh::from_soup(soup).unwrap();
    assert!(repairs.is_empty(), "{repairs:?}");
    assert!(mesh.is_closed());
    assert_eq!(mesh.genus(), 0);
}

// ------------------------------------------------------------------ OFF

/// A test-only OFF serializer with the variations real files have.
fn off_text(
    positions: &[DVec3],
    faces: &[Vec<u32>],
    counts_on_header: bool,
    colour: bool,
) -> String {
    let mut s = String::new();
    s += if colour { "COFF" } else { "OFF" };
    if counts_on_header {
        s += &format!(" {} {} 0\n", positions.len(), faces.len());
    } else {
        s += &format!(
            "\n# made by a test\n\n{} {} 0\n",
            positions.len(),
            faces.len()
        );
    }
    for p in positions {
        s += &format!("{:?} {:?} {:?}", p.x, p.y, p.z);
        s += if colour { " 255 128 0 255\r\n" } else { "\n" };
    }
    for f in faces {
        s += &f.len().to_string();
        for i in f {
            s += &format!(" {i}");
        }
        s += if colour {
            " 0.5 0.5 0.5 # grey\n"
        } else {
            "\n"
        };
    }
    s
}

#[test]
fn off_reads_triangles_and_polygons_in_every_layout() {
    let mesh = awkward_octahedron();
    let tris: Vec<Vec<u32>> = mesh.triangles().iter().map(|t| t.to_vec()).collect();
    for (counts_on_header, colour) in [(false, false), (true, false), (false, true), (true, true)] {
        let text = off_text(mesh.positions(), &tris, counts_on_header, colour);
        let back = from_bytes(text.as_bytes(), Format::Off);
        assert_identical(&mesh, &back, &format!("OFF {counts_on_header} {colour}"));
    }
    // A cube as six quads, fan-triangulated into twelve triangles.
    let corners: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let quads = vec![
        vec![0, 2, 3, 1],
        vec![4, 5, 7, 6],
        vec![0, 1, 5, 4],
        vec![2, 6, 7, 3],
        vec![0, 4, 6, 2],
        vec![1, 3, 7, 5],
    ];
    let text = off_text(&corners, &quads, false, false);
    let soup = io::read_soup_bytes(text.as_bytes(), Format::Off).unwrap();
    assert_eq!(soup.triangles.len(), 12);
    assert_eq!(soup.triangles[0], [0, 2, 3]);
    assert_eq!(soup.triangles[1], [0, 3, 1]);
    assert_eq!(soup.origins[1].face, 0);
    assert_eq!(soup.origins[2].face, 1);
    let (cube, _) = TriMesh::from_soup(soup).unwrap();
    assert_eq!(cube.genus(), 0);
    assert!(cube.signed_volume() > 0.0);
}

// ------------------------------------------------------------------ STL

/// Positions exactly representable in f32, so STL (f32) loses nothing.
fn f32_octahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let positions = octahedron_positions()
        .into_iter()
        .map(|p| p * 1.5 + DVec3::new(0.25, -0.125, 3.0))
        .collect();
    (positions, OCTAHEDRON.to_vec())
}

fn stl_binary(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<u8> {
    // A header that starts with "solid" must not make the reader take it for ASCII.
    let mut out = b"solid but actually binary".to_vec();
    out.resize(80, b' ');
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend_from_slice(&[0u8; 12]);
        for &i in t {
            for c in positions[i as usize].to_array() {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

fn stl_ascii(positions: &[DVec3], triangles: &[[u32; 3]]) -> String {
    let mut s = String::from("solid octa\n");
    for t in triangles {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for &i in t {
            let p = positions[i as usize];
            s += &format!(
                "      vertex {:e} {} {}\n",
                p.x as f32, p.y as f32, p.z as f32
            );
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid octa\n"
}

fn check_welded_octahedron(soup: PolygonSoup, positions: &[DVec3], triangles: &[[u32; 3]]) {
    assert_eq!(soup.welded_vertices, 3 * 8 - 6);
    let (mesh, repairs) = TriMesh::from_soup(soup).unwrap();
    assert_eq!(repairs.vertices_welded, 18);
    assert_eq!(mesh.n_vertices(), 6);
    assert_eq!(mesh.n_faces(), 8);
    assert_eq!(mesh.genus(), 0);
    for (f, t) in triangles.iter().enumerate() {
        assert_eq!(
            mesh.triangle_positions(f as u32),
            t.map(|i| positions[i as usize])
        );
    }
}

#[test]
fn stl_binary_and_ascii_weld_exactly() {
    let (positions, triangles) = f32_octahedron();
    let binary = stl_binary(&positions, &triangles);
    let soup = io::read_soup_bytes(&binary, Format::Stl).unwrap();
    assert!(soup.origins.is_empty());
    check_welded_octahedron(soup, &positions, &triangles);

    let ascii = stl_ascii(&positions, &triangles);
    let soup = io::read_soup_bytes(ascii.as_bytes(), Format::Stl).unwrap();
    assert_eq!(soup.origins[1].line, Some(9));
    check_welded_octahedron(soup, &positions, &triangles);
}

#[test]
fn stl_welds_negative_zero_with_zero() {
    let positions = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(-0.0, 0.0, 1.0)];
    let triangles = [[0, 1, 2], [3, 1, 0]];
    let mut binary = stl_binary(&positions, &triangles);
    // Write the first corner of the second face's third vertex as -0.0.
    let at = 84 + 50 + 12 + 24;
    binary[at..at + 4].copy_from_slice(&(-0.0f32).to_le_bytes());
    let soup = io::read_soup_bytes(&binary, Format::Stl).unwrap();
    assert_eq!(soup.positions.len(), 4);
    assert_eq!(soup.triangles[1][2], 0);
}

// ------------------------------------------------------------------ PLY variants

/// A big-endian PLY with unusual types, extra properties and elements to skip.
#[test]
fn ply_big_endian_with_odd_types_and_extra_elements() {
    let mut out = b"ply\r\nformat binary_big_endian 1.0\r\ncomment odd\r\n\
        element material 2\r\nproperty list ushort float weights\r\nproperty uchar id\r\n\
        element vertex 4\r\nproperty float nx\r\nproperty short x\r\nproperty double y\r\n\
        property uchar red\r\nproperty float z\r\n\
        element face 2\r\nproperty int flags\r\nproperty list uint short vertex_index\r\n\
        element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
        .to_vec();
    // materials: a 2-weight list and a 0-weight list
    out.extend_from_slice(&2u16.to_be_bytes());
    out.extend_from_slice(&1.0f32.to_be_bytes());
    out.extend_from_slice(&2.0f32.to_be_bytes());
    out.push(7);
    out.extend_from_slice(&0u16.to_be_bytes());
    out.push(8);
    let corners = [
        (0i16, 0.0f64, 0.0f32),
        (1, 0.0, 0.0),
        (0, 1.0, 0.0),
        (0, 0.0, 1.0),
    ];
    for (x, y, z) in corners {
        out.extend_from_slice(&9.5f32.to_be_bytes());
        out.extend_from_slice(&x.to_be_bytes());
        out.extend_from_slice(&y.to_be_bytes());
        out.push(200);
        out.extend_from_slice(&z.to_be_bytes());
    }
    for (flags, face) in [(-1i32, vec![0i16, 2, 1]), (5, vec![0, 1, 3, 2])] {
        out.extend_from_slice(&flags.to_be_bytes());
        out.extend_from_slice(&(face.len() as u32).to_be_bytes());
        for i in face {
            out.extend_from_slice(&i.to_be_bytes());
        }
    }
    out.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 1]);
    let soup = io::read_soup_bytes(&out, Format::Ply).unwrap();
    assert_eq!(
        soup.positions,
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]
    );
    assert_eq!(soup.triangles, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2]]);
    assert_eq!(soup.origins[2].face, 1);
}

#[test]
fn ply_ascii_with_extra_properties() {
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                property float z\nproperty list uchar float uv\nelement face 4\n\
                property list uchar uint vertex_indices\nproperty uchar red\nend_header\n\
                0 0 0 2 0.5 0.5\n1 0 0 0\n0 1 0 1 9\n0 0 1 0\n\
                3 0 2 1 1\n3 0 1 3 2\n3 1 2 3 3\n3 0 3 2\n4\n";
    let soup = io::read_soup_bytes(text.as_bytes(), Format::Ply).unwrap();
    assert_eq!(
        soup.triangles,
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    );
    assert_eq!(soup.origins[3].line, Some(19));
    let (mesh, _) = TriMesh::from_soup(soup).unwrap();
    assert_identical(&tetrahedron(), &mesh, "ASCII PLY tetrahedron");
}

// ------------------------------------------------------------------ atomic writes

#[test]
fn write_atomic_replaces_and_leaves_no_temporary_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    io::write_atomic(&path, b"first").unwrap();
    io::write_atomic(&path, b"second").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"second");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("report.json")]);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        assert_ne!(
            mode & 0o044,
            0,
            "readable by others as with File::create (umask permitting)"
        );
    }
}

#[test]
fn write_atomic_failure_keeps_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no such dir").join("x.obj");
    assert!(io::write_atomic(&missing, b"data").is_err());
    // Renaming onto a directory fails: the directory and the folder stay as they were.
    let target = dir.path().join("taken");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"old").unwrap();
    assert!(io::write_atomic(&target, b"new").is_err());
    assert_eq!(std::fs::read(target.join("keep")).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
