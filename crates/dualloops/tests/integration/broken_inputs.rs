//! A corpus of broken (and repairable) files, each generated here, each checked for its
//! specific error variant and, where it matters, the message naming the place.

use dualloops::DVec3;
use dualloops::mesh::io::{self, Format, LoadError, LoadedMesh, ReadError};
use dualloops::mesh::{MeshError, SurfaceError, TriMesh};

// ------------------------------------------------------------------ helpers

fn load(bytes: &[u8], format: Format) -> Result<LoadedMesh, LoadError> {
    io::load_bytes(bytes, format)
}

fn load_obj(text: &str) -> Result<LoadedMesh, LoadError> {
    load(text.as_bytes(), Format::Obj)
}

fn read_error(result: Result<LoadedMesh, LoadError>) -> ReadError {
    match result {
        Err(LoadError::Read(e)) => e,
        Err(other) => panic!("expected a read error, got {other:?}"),
        Ok(m) => panic!(
            "expected a read error, got a mesh of {} faces",
            m.mesh.n_faces()
        ),
    }
}

fn mesh_error(result: Result<LoadedMesh, LoadError>) -> MeshError {
    match result {
        Err(LoadError::Mesh(e)) => e,
        Err(other) => panic!("expected a mesh error, got {other:?}"),
        Ok(m) => panic!(
            "expected a mesh error, got a mesh of {} faces",
            m.mesh.n_faces()
        ),
    }
}

/// An OBJ file from positions and 0-based triangles.
fn obj(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> String {
    let mut s = String::new();
    for p in positions {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

const TETRA_V: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];
const TETRA_F: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];

use crate::common::{OCTAHEDRON_FACES as OCTA_F, OCTAHEDRON_POSITIONS as OCTA_V};

/// A binary little-endian PLY of a tetrahedron.
fn binary_ply() -> Vec<u8> {
    let mesh = TriMesh::new(
        TETRA_V.iter().map(|p| DVec3::from_array(*p)).collect(),
        TETRA_F.to_vec(),
    )
    .unwrap();
    io::PlyWriter::new(&mesh).to_bytes().unwrap()
}

/// A binary STL of a tetrahedron.
fn binary_stl() -> Vec<u8> {
    let mut out = vec![b' '; 80];
    out.extend_from_slice(&4u32.to_le_bytes());
    for t in TETRA_F {
        out.extend_from_slice(&[0; 12]);
        for i in t {
            for c in TETRA_V[i as usize] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0; 2]);
    }
    out
}

/// Checks that every half-edge's twin runs the opposite way.
fn consistently_oriented(mesh: &TriMesh) -> bool {
    (0..mesh.n_halfedges() as u32).all(|h| {
        mesh.twin(h)
            .is_none_or(|t| mesh.tail(t) == mesh.head(h) && mesh.head(t) == mesh.tail(h))
    })
}

// ------------------------------------------------------------------ truncation, sizes

#[test]
fn truncated_binary_ply() {
    let bytes = binary_ply();
    let err = read_error(load(&bytes[..bytes.len() - 5], Format::Ply));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(err.to_string().contains("face"), "{err}");
}

#[test]
fn truncated_binary_stl() {
    let bytes = binary_stl();
    let err = read_error(load(&bytes[..bytes.len() - 10], Format::Stl));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(err.to_string().contains("declares 4 triangles"), "{err}");
}

#[test]
fn binary_stl_with_a_huge_declared_count() {
    let mut bytes = binary_stl();
    bytes[80..84].copy_from_slice(&4_000_000_000u32.to_le_bytes());
    let err = read_error(load(&bytes, Format::Stl));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(err.to_string().contains("4000000000"), "{err}");
}

#[test]
fn ply_header_with_four_billion_vertices() {
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let text = format!(
            "ply\nformat {format} 1.0\nelement vertex 4000000000\nproperty float x\n\
             property float y\nproperty float z\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n0 0 0\n"
        );
        let err = read_error(load(text.as_bytes(), Format::Ply));
        assert!(matches!(err, ReadError::Truncated(_)), "{format}: {err}");
        assert!(err.to_string().contains("4000000000 vertex"), "{err}");
    }
}

#[test]
fn ply_with_a_huge_skipped_element() {
    // An element we do not read still has to fit.
    let header = |count: &str| {
        format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n\
             property float y\nproperty float z\nelement junk {count}\n\
             property double w\nend_header\n"
        )
    };
    let err = read_error(load(header("9223372036854775807").as_bytes(), Format::Ply));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    let err = read_error(load(header("18446744073709551616").as_bytes(), Format::Ply));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
}

// ------------------------------------------------------------------ garbage

#[test]
fn garbage_bytes_in_every_format() {
    let garbage: Vec<u8> = (0..1000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let err = read_error(load(&garbage, Format::Obj));
    assert!(matches!(err, ReadError::Parse { line: 1, .. }), "{err}");
    let err = read_error(load(&garbage, Format::Off));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
    let err = read_error(load(&garbage, Format::Ply));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
    assert!(err.to_string().contains("not a PLY file"), "{err}");
    let err = read_error(load(&garbage, Format::Stl));
    assert!(
        matches!(err, ReadError::Truncated(_) | ReadError::Header(_)),
        "{err}"
    );
    let err = read_error(load(b"\x00\x01garbage", Format::Stl));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
    assert!(err.to_string().contains("not an STL file"), "{err}");
}

// ------------------------------------------------------------------ bad numbers

#[test]
fn unparsable_number_names_the_line_and_token() {
    let mut text = "# comment\n".repeat(56);
    text += "v 1.0x 2 3\n";
    let err = read_error(load_obj(&text));
    assert!(matches!(err, ReadError::Parse { line: 57, .. }), "{err}");
    assert_eq!(
        err.to_string(),
        "line 57: cannot parse \"1.0x\" as a number in vertex"
    );
}

#[test]
fn nan_coordinate() {
    let err = read_error(load_obj("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"));
    assert!(matches!(err, ReadError::Parse { line: 2, .. }), "{err}");
    assert!(
        err.to_string().contains("non-finite coordinate \"nan\""),
        "{err}"
    );
}

#[test]
fn inf_coordinate_in_obj_off_and_ascii_ply() {
    let err = read_error(load_obj("v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n"));
    assert!(matches!(err, ReadError::Parse { line: 3, .. }), "{err}");
    let err = read_error(load(
        b"OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n",
        Format::Off,
    ));
    assert!(matches!(err, ReadError::Parse { line: 4, .. }), "{err}");
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
               property double z\nend_header\n0 0 0\n1 0 0\n0 Infinity 0\n";
    let err = read_error(load(ply.as_bytes(), Format::Ply));
    assert!(matches!(err, ReadError::Parse { line: 10, .. }), "{err}");
}

#[test]
fn nan_in_binary_stl_is_refused_by_validation() {
    let mut bytes = binary_stl();
    bytes[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    let err = mesh_error(load(&bytes, Format::Stl));
    assert!(
        matches!(err, MeshError::NonFiniteCoordinate { vertex: 0, .. }),
        "{err}"
    );
}

// ------------------------------------------------------------------ bad indices

#[test]
fn out_of_range_index() {
    let err = read_error(load_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 9\n"));
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                line: 5,
                index: 9,
                vertices: 4
            }
        ),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "line 5: vertex index 9 is out of range (4 vertices)"
    );
}

#[test]
fn negative_index_before_the_first_vertex() {
    let err = read_error(load_obj("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n"));
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                line: 3,
                index: -3,
                vertices: 2
            }
        ),
        "{err}"
    );
}

#[test]
fn index_zero_in_obj() {
    let err = read_error(load_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"));
    assert!(matches!(err, ReadError::Parse { line: 4, .. }), "{err}");
    assert!(err.to_string().contains("vertex index 0"), "{err}");
}

#[test]
fn out_of_range_index_in_off_and_binary_ply() {
    let err = read_error(load(
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
        Format::Off,
    ));
    assert!(
        matches!(
            err,
            ReadError::IndexOutOfRange {
                line: 6,
                index: 3,
                vertices: 3
            }
        ),
        "{err}"
    );
    let mut bytes = binary_ply();
    let n = bytes.len();
    // The last face's last index (before nothing: no extra properties).
    bytes[n - 4..].copy_from_slice(&7i32.to_le_bytes());
    let err = read_error(load(&bytes, Format::Ply));
    assert!(
        matches!(
            err,
            ReadError::FaceIndexOutOfRange {
                face: 3,
                index: 7,
                vertices: 4
            }
        ),
        "{err}"
    );
}

#[test]
fn face_with_two_vertices() {
    let err = read_error(load_obj("v 0 0 0\nv 1 0 0\nf 1 2\n"));
    assert!(matches!(err, ReadError::Parse { line: 3, .. }), "{err}");
    assert!(
        err.to_string().contains("at least 3 vertices, found 2"),
        "{err}"
    );
    let err = read_error(load(
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
        Format::Off,
    ));
    assert!(matches!(err, ReadError::Parse { line: 6, .. }), "{err}");
}

#[test]
fn non_utf8_bytes_in_obj() {
    let err = read_error(load(
        b"v 0 0 0\nv 1 \xff\xfe 0\nv 0 1 0\nf 1 2 3\n",
        Format::Obj,
    ));
    assert!(matches!(err, ReadError::Parse { line: 2, .. }), "{err}");
    // In a comment or a name they do no harm.
    let ok = load(
        b"# caf\xe9\ng \xff\xfe\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        Format::Obj,
    );
    assert!(ok.is_ok());
}

// ------------------------------------------------------------------ topology refused

#[test]
fn non_manifold_edge_names_its_vertices() {
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let err = mesh_error(load_obj(&obj(&v, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]])));
    assert!(
        matches!(
            err,
            MeshError::NonManifoldEdge {
                a: 0,
                b: 1,
                faces: 3
            }
        ),
        "{err}"
    );
    let message = err.to_string();
    assert!(message.contains("vertices 0 and 1"), "{message}");
    assert!(message.contains("3 faces"), "{message}");
}

#[test]
fn bow_tie_vertex() {
    // Two tetrahedra sharing vertex 3 only.
    let mut v = TETRA_V.to_vec();
    v.extend([[1.0, 1.0, 2.0], [0.0, 1.0, 2.0], [1.0, 0.0, 2.0]]);
    let mut f = TETRA_F.to_vec();
    f.extend([[3, 4, 5], [3, 6, 4], [4, 6, 5], [3, 5, 6]]);
    let err = mesh_error(load_obj(&obj(&v, &f)));
    assert!(
        matches!(err, MeshError::NonManifoldVertex { vertex: 3, fans: 2 }),
        "{err}"
    );
}

#[test]
fn mobius_strip_is_not_orientable() {
    let n = 8;
    let mut v = Vec::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        let (s, c) = (t / 2.0).sin_cos();
        for w in [-0.3, 0.3] {
            let r = 1.0 + w * c;
            v.push([r * t.cos(), r * t.sin(), w * s]);
        }
    }
    let mut f = Vec::new();
    for i in 0..n as u32 {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad joins the ends with the rails swapped: the half twist.
        let (c, d) = if i + 1 == n as u32 {
            (1, 0)
        } else {
            (2 * i + 2, 2 * i + 3)
        };
        f.push([a, b, d]);
        f.push([a, d, c]);
    }
    let err = mesh_error(load_obj(&obj(&v, &f)));
    assert!(matches!(err, MeshError::NonOrientable { .. }), "{err}");
}

#[test]
fn zero_area_face_names_its_line() {
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let err = mesh_error(load_obj(&obj(&v, &[[0, 1, 3], [0, 1, 2]])));
    assert!(
        matches!(
            err,
            MeshError::ZeroAreaFace {
                a: 0,
                b: 1,
                c: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("(line 6)"), "{err}");
}

// ------------------------------------------------------------------ repaired

#[test]
fn flipped_face_in_a_closed_octahedron_is_reoriented() {
    let mut f = OCTA_F.to_vec();
    f[3].swap(1, 2);
    let loaded = load_obj(&obj(&OCTA_V, &f)).unwrap();
    assert_eq!(loaded.repairs.faces_reoriented, 1);
    assert_eq!(loaded.repairs.components_turned_outward, 0);
    assert!(consistently_oriented(&loaded.mesh));
    assert!(loaded.mesh.signed_volume() > 0.0);
}

#[test]
fn inside_out_mesh_is_turned_outward() {
    let f: Vec<[u32; 3]> = OCTA_F.iter().map(|&[a, b, c]| [a, c, b]).collect();
    let loaded = load_obj(&obj(&OCTA_V, &f)).unwrap();
    assert_eq!(loaded.repairs.components_turned_outward, 1);
    assert_eq!(loaded.repairs.faces_reoriented, 0);
    assert!(loaded.mesh.signed_volume() > 0.0);
}

#[test]
fn duplicate_face_is_removed() {
    let mut f = TETRA_F.to_vec();
    f.push([2, 1, 0]);
    let loaded = load_obj(&obj(&TETRA_V, &f)).unwrap();
    assert_eq!(loaded.repairs.duplicate_faces_removed, 1);
    assert_eq!(loaded.mesh.n_faces(), 4);
}

#[test]
fn unreferenced_vertex_is_removed() {
    let mut v = TETRA_V.to_vec();
    v.insert(2, [5.0, 5.0, 5.0]);
    let f: Vec<[u32; 3]> = TETRA_F
        .iter()
        .map(|t| t.map(|i| if i >= 2 { i + 1 } else { i }))
        .collect();
    let loaded = load_obj(&obj(&v, &f)).unwrap();
    assert_eq!(loaded.repairs.unreferenced_vertices_removed, 1);
    assert_eq!(loaded.mesh.n_vertices(), 4);
}

#[test]
fn degenerate_repeated_index_face_is_removed() {
    let mut f = TETRA_F.to_vec();
    f.push([1, 1, 2]);
    let loaded = load_obj(&obj(&TETRA_V, &f)).unwrap();
    assert_eq!(loaded.repairs.degenerate_faces_removed, 1);
    assert_eq!(loaded.mesh.n_faces(), 4);
}

// ------------------------------------------------------------------ empty and headers

#[test]
fn empty_and_blank_files() {
    for format in [Format::Obj, Format::Off, Format::Ply, Format::Stl] {
        for bytes in [&b""[..], b"   \n\t\r\n  \n"] {
            let err = read_error(load(bytes, format));
            assert!(matches!(err, ReadError::EmptyFile), "{format:?}: {err}");
        }
    }
    let err = read_error(load_obj("# only\n# comments\n\n"));
    assert!(matches!(err, ReadError::EmptyFile), "{err}");
    let err = read_error(load(b"# nothing\n", Format::Off));
    assert!(matches!(err, ReadError::EmptyFile), "{err}");
}

#[test]
fn only_vertices_no_faces() {
    let err = mesh_error(load_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n"));
    assert!(matches!(err, MeshError::NoFaces { vertices: 3 }), "{err}");
}

#[test]
fn ply_without_end_header() {
    let text = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n";
    let err = read_error(load(text.as_bytes(), Format::Ply));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
    assert!(err.to_string().contains("end_header"), "{err}");
}

#[test]
fn ply_unknown_format() {
    let text = "ply\nformat binary_middle_endian 1.0\nend_header\n";
    let err = read_error(load(text.as_bytes(), Format::Ply));
    assert!(matches!(err, ReadError::Header(_)), "{err}");
    assert!(err.to_string().contains("line 2: unknown format"), "{err}");
}

#[test]
fn ply_face_with_two_vertices_in_binary() {
    let mut bytes = binary_ply();
    let n = bytes.len();
    bytes[n - 13] = 2; // the last face's list length
    let err = read_error(load(&bytes, Format::Ply));
    assert!(matches!(err, ReadError::BinaryData { .. }), "{err}");
    assert!(err.to_string().contains("face 3"), "{err}");
}

#[test]
fn off_with_wrong_counts() {
    // More faces announced than present.
    let err = read_error(load(
        b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        Format::Off,
    ));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(err.to_string().contains("after 1 faces"), "{err}");
    // Fewer vertices announced than present: a vertex line is read as a face.
    let err = read_error(load(
        b"OFF\n2 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        Format::Off,
    ));
    assert!(matches!(err, ReadError::Parse { line: 5, .. }), "{err}");
    // Fewer faces announced than present.
    let err = read_error(load(
        b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n",
        Format::Off,
    ));
    assert!(matches!(err, ReadError::Parse { line: 6, .. }), "{err}");
}

#[test]
fn ascii_stl_ending_inside_a_facet() {
    let text = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n";
    let err = read_error(load(text.as_bytes(), Format::Stl));
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(err.to_string().contains("line 2"), "{err}");
}

#[test]
fn unsupported_extension() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.3ds");
    std::fs::write(&path, b"whatever").unwrap();
    match io::load(&path) {
        Err(LoadError::Read(ReadError::UnsupportedFormat { extension })) => {
            assert_eq!(extension, "3ds")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn missing_file_is_an_io_error() {
    let err = read_error(io::load(std::path::Path::new("/nonexistent/dir/x.obj")));
    assert!(matches!(err, ReadError::Io(_)), "{err}");
}

// ------------------------------------------------------------------ valid, not suitable

#[test]
fn two_components() {
    let mut v = TETRA_V.to_vec();
    v.extend(TETRA_V.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut f = TETRA_F.to_vec();
    f.extend(TETRA_F.iter().map(|t| t.map(|i| i + 4)));
    let loaded = load_obj(&obj(&v, &f)).unwrap();
    assert_eq!(loaded.mesh.components().count, 2);
    assert_eq!(
        loaded.mesh.require_closed_connected(),
        Err(SurfaceError::SeveralComponents { components: 2 })
    );
}

#[test]
fn open_surface() {
    let loaded = load_obj(&obj(&TETRA_V, &TETRA_F[..3])).unwrap();
    assert_eq!(
        loaded.mesh.require_closed_connected(),
        Err(SurfaceError::HasBoundary { loops: 1, edges: 3 })
    );
}
