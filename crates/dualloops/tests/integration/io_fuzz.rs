//! Property tests: no input makes a reader or the validation panic, and whatever the
//! validation accepts satisfies the half-edge invariants.

use dualloops::DVec3;
use dualloops::mesh::io::{self, Format};
use dualloops::mesh::{PolygonSoup, TriMesh};
use proptest::prelude::*;

const FORMATS: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

/// Reads and validates; only panics would fail the caller.
fn read_and_build(bytes: &[u8], format: Format) {
    if let Ok(soup) = io::read_soup_bytes(bytes, format)
        && let Ok((mesh, _)) = TriMesh::from_soup(soup)
    {
        check_invariants(&mesh);
    }
}

fn check_invariants(mesh: &TriMesh) {
    let nh = mesh.n_halfedges() as u32;
    assert_eq!(nh as usize, 3 * mesh.n_faces());
    let mut per_edge = vec![0u8; mesh.n_edges()];
    for h in 0..nh {
        assert!((mesh.tail(h) as usize) < mesh.n_vertices());
        per_edge[mesh.edge(h) as usize] += 1;
        if let Some(t) = mesh.twin(h) {
            assert_eq!(mesh.twin(t), Some(h), "twin(twin({h}))");
            assert_eq!(mesh.tail(t), mesh.head(h), "twins run opposite");
            assert_eq!(mesh.head(t), mesh.tail(h), "twins run opposite");
            assert_eq!(mesh.edge(t), mesh.edge(h));
        }
    }
    assert!(
        per_edge.iter().all(|&n| n == 1 || n == 2),
        "1 or 2 faces per edge"
    );
    for v in 0..mesh.n_vertices() as u32 {
        assert_eq!(mesh.tail(mesh.vertex_halfedge(v)), v);
    }
    assert_eq!(
        mesh.n_vertices() as i64 - mesh.n_edges() as i64 + mesh.n_faces() as i64,
        mesh.euler_characteristic()
    );
}

fn format_strategy() -> impl Strategy<Value = Format> {
    prop::sample::select(FORMATS.to_vec())
}

/// Tokens that make text readers take interesting paths.
fn obj_line() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        (-3i32..4).prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        Just("nan".to_string()),
        Just("1e999".to_string()),
        Just("1.0x".to_string()),
        Just("".to_string()),
    ];
    let index = prop_oneof![
        (-12i64..12).prop_map(|i| i.to_string()),
        (-12i64..12).prop_map(|i| format!("{i}/1/1")),
        (-12i64..12).prop_map(|i| format!("{i}//2")),
        Just("99999999999999999999".to_string()),
        Just("x".to_string()),
    ];
    prop_oneof![
        3 => prop::collection::vec(number, 0..5).prop_map(|c| format!("v {}", c.join(" "))),
        3 => prop::collection::vec(index, 0..6).prop_map(|c| format!("f {}", c.join(" "))),
        1 => Just("# comment".to_string()),
        1 => Just("".to_string()),
        1 => Just("g group".to_string()),
        1 => Just("vn 0 0 1".to_string()),
        1 => Just("\u{ff}\u{fe}".to_string()),
        1 => Just("12 34".to_string()),
    ]
}

fn ply_type() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8", "float64",
        "bogus",
    ])
}

fn ply_header_line() -> impl Strategy<Value = String> {
    let count = prop_oneof![
        0u64..6,
        Just(4_000_000_000u64),
        Just(u64::MAX / 2),
        any::<u64>()
    ];
    let name = prop::sample::select(vec!["vertex", "face", "edge", "x"]);
    let prop_name = prop::sample::select(vec!["x", "y", "z", "vertex_indices", "red", "w"]);
    prop_oneof![
        (name, count).prop_map(|(n, c)| format!("element {n} {c}")),
        (ply_type(), prop_name.clone()).prop_map(|(t, n)| format!("property {t} {n}")),
        (ply_type(), ply_type(), prop_name)
            .prop_map(|(c, t, n)| format!("property list {c} {t} {n}")),
        Just("comment hello".to_string()),
    ]
}

fn ply_file() -> impl Strategy<Value = Vec<u8>> {
    let format = prop::sample::select(vec!["ascii", "binary_little_endian", "binary_big_endian"]);
    (
        format,
        prop::collection::vec(ply_header_line(), 0..10),
        prop::collection::vec(any::<u8>(), 0..200),
        any::<bool>(),
    )
        .prop_map(|(format, lines, body, ascii_body)| {
            let mut out = format!(
                "ply\nformat {format} 1.0\n{}\nend_header\n",
                lines.join("\n")
            )
            .into_bytes();
            if ascii_body {
                out.extend(body.iter().map(|b| b"0123 -.\n"[(*b % 8) as usize]));
            } else {
                out.extend(body);
            }
            out
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600), format in format_strategy()) {
        read_and_build(&bytes, format);
    }

    #[test]
    fn random_bytes_after_a_real_header_never_panic(
        tail in prop::collection::vec(any::<u8>(), 0..400),
        which in 0usize..5,
    ) {
        let (head, format): (&[u8], Format) = match which {
            0 => (b"OFF\n4 4 6\n", Format::Off),
            1 => (b"solid x\nfacet normal 0 0 1\nouter loop\n", Format::Stl),
            2 => (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n", Format::Ply),
            3 => (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n", Format::Ply),
            _ => (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", Format::Obj),
        };
        let mut bytes = head.to_vec();
        bytes.extend(tail);
        read_and_build(&bytes, format);
    }

    #[test]
    fn binary_stl_of_any_records_never_panics(
        records in prop::collection::vec(prop::collection::vec(any::<u8>(), 50), 0..20),
        lie in any::<bool>(),
    ) {
        let mut bytes = b"solid lying header".to_vec();
        bytes.resize(80, 0);
        let n = if lie { records.len() as u32 + 1 } else { records.len() as u32 };
        bytes.extend_from_slice(&n.to_le_bytes());
        for r in &records {
            bytes.extend_from_slice(r);
        }
        read_and_build(&bytes, Format::Stl);
    }

    #[test]
    fn structured_obj_text_never_panics(lines in prop::collection::vec(obj_line(), 0..30)) {
        read_and_build(lines.join("\n").as_bytes(), Format::Obj);
    }

    #[test]
    fn structured_ply_headers_never_panic(bytes in ply_file()) {
        read_and_build(&bytes, Format::Ply);
    }

    #[test]
    fn small_face_lists_validate_or_fail_cleanly(
        grid in prop::collection::vec((0i8..3, 0i8..3, 0i8..3), 0..8),
        triangles in prop::collection::vec([0u32..10, 0u32..10, 0u32..10], 0..12),
    ) {
        let positions = grid
            .iter()
            .map(|&(x, y, z)| DVec3::new(f64::from(x), f64::from(y), f64::from(z)))
            .collect();
        if let Ok((mesh, _)) = TriMesh::from_soup(PolygonSoup::new(positions, triangles)) {
            check_invariants(&mesh);
        }
    }

    #[test]
    fn closed_shapes_with_random_faces_flipped_or_duplicated(
        flips in prop::collection::vec(any::<bool>(), 8),
        extra in prop::collection::vec(0usize..8, 0..3),
    ) {
        let positions = vec![DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
        let base = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        let mut tris: Vec<[u32; 3]> = base
            .iter()
            .zip(&flips)
            .map(|(&[a, b, c], &flip)| if flip { [a, c, b] } else { [a, b, c] })
            .collect();
        tris.extend(extra.iter().map(|&f| base[f]));
        let (mesh, _) = TriMesh::from_soup(PolygonSoup::new(positions, tris)).expect("repairable");
        check_invariants(&mesh);
        prop_assert_eq!(mesh.n_faces(), 8);
        prop_assert!(mesh.signed_volume() > 0.0);
    }
}

/// Headers announcing billions of elements are refused at once, before any allocation.
#[test]
fn huge_declared_counts_return_errors() {
    let off = b"OFF\n4000000000 4000000000 0\n0 0 0\n".to_vec();
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
        property float x\nproperty float y\nproperty float z\nelement face 4000000000\n\
        property list uchar int vertex_indices\nend_header\n\0\0\0\0"
        .to_vec();
    let ply_ascii = b"ply\nformat ascii 1.0\nelement face 4000000000\n\
        property list uint uint vertex_indices\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nend_header\n4000000000 1 2 3\n"
        .to_vec();
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&u32::MAX.to_le_bytes());
    stl.extend_from_slice(&[0; 50]);
    // A face announcing four billion corners.
    let mut ply_list = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n\
        property float x\nproperty float y\nproperty float z\nelement face 1\n\
        property list uint int vertex_indices\nend_header\n"
        .to_vec();
    ply_list.extend_from_slice(&[0; 36]);
    ply_list.extend_from_slice(&4_000_000_000u32.to_le_bytes());
    ply_list.extend_from_slice(&[0; 12]);
    for (bytes, format) in [
        (off, Format::Off),
        (ply, Format::Ply),
        (ply_ascii, Format::Ply),
        (stl, Format::Stl),
        (ply_list, Format::Ply),
    ] {
        let result = io::read_soup_bytes(&bytes, format);
        assert!(result.is_err(), "{format:?} accepted a huge count");
    }
}
