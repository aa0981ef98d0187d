//! The isotropic remesher (`mesh::remesh`): topology, edge lengths, angles, distance to
//! the input (by brute force), area, sharp features and boundaries kept, determinism
//! across thread counts, refused options and extreme inputs.

use dualloops::DVec3;
use dualloops::mesh::remesh::{
    RemeshError, RemeshOptions, Remeshed, SurfaceIndex, edge_length_for_faces, remesh,
};
use dualloops::mesh::shapes;
use dualloops::mesh::{NONE, TriMesh};

use crate::common::with_threads;

// ------------------------------------------------------------------ brute-force helpers

/// The distance from `p` to segment `ab`.
fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + t * ab - p).length()
}

/// The distance from `p` to triangle `abc`: to its plane if the foot lies inside, else to
/// the nearest side.
fn triangle_distance(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    let n = (b - a).cross(c - a);
    if n.length_squared() > 0.0 {
        let n = n.normalize();
        let h = (p - a).dot(n);
        let q = p - h * n;
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(u, v)| (v - u).cross(q - u).dot(n) >= 0.0);
        if inside {
            return h.abs();
        }
    }
    segment_distance(p, a, b)
        .min(segment_distance(p, b, c))
        .min(segment_distance(p, c, a))
}

/// The distance from `p` to `mesh`, over every triangle.
fn brute_distance(mesh: &TriMesh, p: DVec3) -> f64 {
    (0..mesh.n_faces() as u32)
        .map(|f| triangle_distance(p, mesh.triangle_positions(f)))
        .fold(f64::INFINITY, f64::min)
}

/// The segments of the edges sharper than `deg` (or on the boundary with `deg` = None).
fn curve_segments(mesh: &TriMesh, deg: Option<f64>) -> Vec<(DVec3, DVec3)> {
    let edges: Vec<u32> = match deg {
        Some(d) => mesh.sharp_edges(d),
        None => (0..mesh.n_edges() as u32)
            .filter(|&e| mesh.is_boundary_edge(e))
            .collect(),
    };
    edges
        .into_iter()
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            (mesh.position(a), mesh.position(b))
        })
        .collect()
}

fn distance_to_segments(p: DVec3, segments: &[(DVec3, DVec3)]) -> f64 {
    segments
        .iter()
        .map(|&(a, b)| segment_distance(p, a, b))
        .fold(f64::INFINITY, f64::min)
}

/// The smallest angle of each face, in degrees.
fn min_angles(mesh: &TriMesh) -> Vec<f64> {
    (0..mesh.n_faces() as u32)
        .map(|f| {
            let p = mesh.triangle_positions(f);
            (0..3)
                .map(|i| {
                    (p[(i + 1) % 3] - p[i])
                        .angle_between(p[(i + 2) % 3] - p[i])
                        .to_degrees()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

fn scaled(mesh: &TriMesh, s: f64) -> TriMesh {
    TriMesh::new(
        mesh.positions().iter().map(|&p| p * s).collect(),
        mesh.triangles().to_vec(),
    )
    .expect("a scaled mesh")
}

/// `mesh` without the faces `drop` says.
fn without_faces(mesh: &TriMesh, drop: impl Fn(u32) -> bool) -> TriMesh {
    let tris: Vec<[u32; 3]> = (0..mesh.n_faces() as u32)
        .filter(|&f| !drop(f))
        .map(|f| mesh.triangle(f))
        .collect();
    let mut index = vec![NONE; mesh.n_vertices()];
    let mut positions = Vec::new();
    let tris = tris
        .iter()
        .map(|t| {
            t.map(|v| {
                if index[v as usize] == NONE {
                    index[v as usize] = positions.len() as u32;
                    positions.push(mesh.position(v));
                }
                index[v as usize]
            })
        })
        .collect();
    TriMesh::new(positions, tris).expect("a cut mesh")
}

fn topology(mesh: &TriMesh) -> (usize, i64, usize) {
    (
        mesh.components().count,
        mesh.genus(),
        mesh.boundary_loops().len(),
    )
}

fn run(mesh: &TriMesh, options: &RemeshOptions) -> Remeshed {
    let out = remesh(mesh, options).expect("remeshed");
    assert_eq!(topology(&out.mesh), topology(mesh), "topology kept");
    assert_eq!(out.source_face.len(), out.mesh.n_faces());
    assert!(
        out.source_face
            .iter()
            .all(|&f| (f as usize) < mesh.n_faces())
    );
    out
}

/// The quality bounds every remeshed surface meets.
fn check_quality(name: &str, input: &TriMesh, out: &Remeshed, features: bool) {
    check_quality_area(name, input, out, features, 0.02);
}

/// [`check_quality`] with the area within `area_tolerance` (relative).
fn check_quality_area(
    name: &str,
    input: &TriMesh,
    out: &Remeshed,
    features: bool,
    area_tolerance: f64,
) {
    let m = &out.mesh;
    let l = out.target_edge_length;
    let (lengths, within) = edge_lengths_within(m, l);
    let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
    let angles = min_angles(m);
    let mean_angle = angles.iter().sum::<f64>() / angles.len() as f64;
    let area = (m.area() - input.area()).abs() / input.area();
    assert!(within >= 0.9, "{name}: {within} of the edges near L");
    assert!(
        (mean - l).abs() <= 0.15 * l,
        "{name}: mean edge {mean}, L {l}"
    );
    assert!(mean_angle >= 40.0, "{name}: mean min angle {mean_angle}");
    assert!(area <= area_tolerance, "{name}: area off by {area}");
    // The output vertices lie on the input (brute force over its triangles; a spread
    // sample of about 2M vertex-triangle pairs).
    let stride = (m.n_vertices() * input.n_faces() / 2_000_000).max(1);
    let far = (0..m.n_vertices() as u32)
        .step_by(stride)
        .map(|v| brute_distance(input, m.position(v)))
        .fold(0.0, f64::max);
    assert!(
        far <= 1e-9 * l.max(1.0),
        "{name}: a vertex {far} off the input"
    );
    if features {
        // No sharp edge where the input had none: every output edge sharper than 60°
        // lies on the input's sharp edges.
        let creases = curve_segments(input, Some(60.0));
        for e in m.sharp_edges(60.0) {
            let [a, b] = m.edge_vertices(e);
            let mid = 0.5 * (m.position(a) + m.position(b));
            let d = distance_to_segments(mid, &creases);
            assert!(
                d <= 0.05 * l,
                "{name}: a sharp edge {d} off the input's creases"
            );
        }
    }
}

// ------------------------------------------------------------------ tests

fn shapes_under_test() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere", shapes::icosphere(1.0, 4)),
        ("torus", shapes::torus(2.0, 0.7, 48, 16)),
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.25, 24),
        ),
        ("flat cylinder", shapes::flat_cylinder(1.0, 0.8, 32)),
        (
            "chamfered box",
            shapes::chamfered_box(DVec3::new(2.0, 1.5, 1.0), 0.4, 12),
        ),
        ("genus 2", shapes::genus2(3)),
    ]
}

#[test]
fn generated_shapes_at_several_lengths() {
    for (name, mesh) in shapes_under_test() {
        for faces in [600, 2500, 8000] {
            let l = edge_length_for_faces(&mesh, faces);
            let out = run(&mesh, &RemeshOptions::with_edge_length(l));
            let n = out.mesh.n_faces();
            assert!(
                (faces / 2..faces * 2).contains(&n),
                "{name}: {n} faces for {faces}"
            );
            // The coarsest surfaces lose more area to their chords: on the torus's tube
            // 600 faces make polygons of about 9 sides, 2 % shorter than the circle.
            let area = if faces < 1000 { 0.03 } else { 0.02 };
            check_quality_area(&format!("{name} at {faces}"), &mesh, &out, true, area);
        }
    }
}

#[test]
fn sharp_features_kept() {
    let cases = [
        (
            "sharp box",
            shapes::sharp_box(DVec3::new(2.0, 1.5, 1.0), 10),
            60.0,
        ),
        (
            "chamfered box",
            shapes::chamfered_box(DVec3::new(2.0, 1.5, 1.0), 0.4, 12),
            30.0,
        ),
        ("flat cylinder", shapes::flat_cylinder(1.0, 0.8, 48), 60.0),
        (
            "holed box",
            shapes::holed_box(DVec3::new(2.0, 2.0, 0.6), 0.8, 16),
            60.0,
        ),
        ("L extrusion", shapes::l_extrusion(2.0, 0.7, 12), 60.0),
    ];
    for (name, mesh, angle) in cases {
        for faces in [800, 4000] {
            let l = edge_length_for_faces(&mesh, faces);
            let options = RemeshOptions {
                feature_angle_deg: Some(angle),
                ..RemeshOptions::with_edge_length(l)
            };
            let out = run(&mesh, &options);
            let m = &out.mesh;
            let input_creases = curve_segments(&mesh, Some(angle));
            let output_creases = curve_segments(m, Some(angle));
            // The input's creases are covered: samples along them lie on output creases.
            for &(a, b) in &input_creases {
                for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
                    let p = a.lerp(b, t);
                    let d = distance_to_segments(p, &output_creases);
                    // Curved creases (the cylinder's rims) are cut by chords of about L.
                    assert!(
                        d <= 0.05 * l,
                        "{name}: an input crease point {d} from the output's"
                    );
                }
            }
            // And the output's lie on the input's.
            for &(a, b) in &output_creases {
                let d = distance_to_segments(0.5 * (a + b), &input_creases);
                assert!(
                    d <= 0.05 * l,
                    "{name}: an output crease {d} off the input's"
                );
            }
            // The corners are kept exactly: box vertices where three creases meet.
            let mut degree = vec![0; mesh.n_vertices()];
            for e in mesh.sharp_edges(angle) {
                for v in mesh.edge_vertices(e) {
                    degree[v as usize] += 1;
                }
            }
            for v in (0..mesh.n_vertices() as u32).filter(|&v| degree[v as usize] >= 3) {
                let p = mesh.position(v);
                assert!(
                    m.positions().contains(&p),
                    "{name}: corner {p} is not an output vertex"
                );
            }
            check_quality(&format!("{name} at {faces}"), &mesh, &out, true);
        }
    }
}

#[test]
fn no_sharp_edges_on_smooth_shapes() {
    for (name, mesh) in [
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.3, 24),
        ),
        ("torus", shapes::torus(2.0, 0.7, 64, 24)),
        ("icosphere", shapes::icosphere(1.0, 5)),
    ] {
        // At these sizes the rounded box's quarter circles get 3 edges or more: 30° turns.
        assert!(mesh.sharp_edges(30.0).is_empty(), "{name} is smooth");
        for faces in [2000, 6000] {
            let l = edge_length_for_faces(&mesh, faces);
            let out = run(&mesh, &RemeshOptions::with_edge_length(l));
            let sharp = out.mesh.sharp_edges(60.0).len();
            assert_eq!(sharp, 0, "{name} at {faces}: {sharp} sharp edges");
        }
    }
}

#[test]
fn features_off_smooths_creases_but_keeps_the_surface() {
    let mesh = shapes::sharp_box(DVec3::ONE, 12);
    let l = edge_length_for_faces(&mesh, 1500);
    let options = RemeshOptions {
        feature_angle_deg: None,
        ..RemeshOptions::with_edge_length(l)
    };
    let out = run(&mesh, &options);
    // The creases are rounded off: a few per cent of the area goes.
    check_quality_area("box without features", &mesh, &out, false, 0.06);
}

/// An icosphere without its cap above `z`, a cylinder without its caps (two loops).
fn open_meshes() -> Vec<(&'static str, TriMesh)> {
    let sphere = shapes::icosphere(1.0, 4);
    let open_sphere = without_faces(&sphere, |f| sphere.face_centroid(f).z > 0.5);
    let cylinder = shapes::flat_cylinder(1.0, 1.5, 48);
    let tube = without_faces(&cylinder, |f| cylinder.face_normal(f).z.abs() > 0.9);
    let torus = shapes::torus(2.0, 0.7, 48, 16);
    let open_torus = without_faces(&torus, |f| {
        let c = torus.face_centroid(f);
        c.x > 1.5 && c.y.abs() < 0.4
    });
    vec![
        ("open sphere", open_sphere),
        ("tube", tube),
        ("open torus", open_torus),
    ]
}

#[test]
fn boundaries_kept() {
    for (name, mesh) in open_meshes() {
        assert!(!mesh.is_closed(), "{name} has a boundary");
        let input_boundary = curve_segments(&mesh, None);
        for faces in [500, 3000] {
            let l = edge_length_for_faces(&mesh, faces);
            let out = run(&mesh, &RemeshOptions::with_edge_length(l));
            let m = &out.mesh;
            // Every output boundary vertex lies on the input boundary.
            for v in (0..m.n_vertices() as u32).filter(|&v| m.is_boundary_vertex(v)) {
                let d = distance_to_segments(m.position(v), &input_boundary);
                assert!(
                    d <= 1e-9,
                    "{name}: boundary vertex {d} off the input boundary"
                );
            }
            // And the output boundary covers the input's, up to its zigzags (at most
            // an input edge), which are smaller than L.
            let output_boundary = curve_segments(m, None);
            let tolerance = 0.05 * l + mesh.mean_edge_length();
            for &(a, b) in &input_boundary {
                let d = distance_to_segments(0.5 * (a + b), &output_boundary);
                assert!(
                    d <= tolerance,
                    "{name}: input boundary {d} from the output's"
                );
            }
            let area = if faces < 1000 { 0.03 } else { 0.02 };
            check_quality_area(&format!("{name} at {faces}"), &mesh, &out, true, area);
        }
    }
}

#[test]
fn several_components_each_kept() {
    let a = shapes::icosphere(1.0, 3);
    let b = TriMesh::new(
        shapes::torus(2.0, 0.5, 32, 12)
            .positions()
            .iter()
            .map(|&p| p + DVec3::new(5.0, 0.0, 0.0))
            .collect(),
        shapes::torus(2.0, 0.5, 32, 12).triangles().to_vec(),
    )
    .expect("a torus");
    let mesh = TriMesh::disjoint_union([&a, &b]);
    let l = edge_length_for_faces(&mesh, 3000);
    run(&mesh, &RemeshOptions::with_edge_length(l));
    // Far coarser than either piece: each collapses as far as its topology lets it.
    let out = run(&mesh, &RemeshOptions::with_edge_length(10.0));
    assert!(out.mesh.n_faces() >= 4 + 14, "{} faces", out.mesh.n_faces());
}

#[test]
fn source_faces_are_the_nearest() {
    let mesh = shapes::torus(2.0, 0.7, 24, 10);
    let out = run(&mesh, &RemeshOptions::with_edge_length(0.3));
    let m = &out.mesh;
    for f in 0..m.n_faces() as u32 {
        let c = m.face_centroid(f);
        let best = brute_distance(&mesh, c);
        let d = triangle_distance(c, mesh.triangle_positions(out.source_face[f as usize]));
        assert!(
            d <= best + 1e-12,
            "face {f}: its source is {d} away, the nearest {best}"
        );
    }
}

#[test]
fn surface_index_matches_brute_force() {
    let mesh = shapes::genus2(2);
    let index = SurfaceIndex::new(&mesh);
    let (lo, hi) = mesh.bounding_box();
    let mut rng = crate::common::Rng(11);
    for _ in 0..300 {
        let t = DVec3::new(rng.unit(), rng.unit(), rng.unit());
        let p = lo + (hi - lo) * (1.6 * t - 0.3);
        let d = index.distance(p);
        let brute = brute_distance(&mesh, p);
        assert!((d - brute).abs() <= 1e-9, "{d} vs {brute}");
    }
}

#[test]
fn refines_a_coarse_mesh() {
    // Upsampling: every edge of an icosahedron is about 1.05; L is a tenth of that.
    let mesh = shapes::icosphere(1.0, 0);
    let out = run(&mesh, &RemeshOptions::with_edge_length(0.1));
    check_quality("refined icosahedron", &mesh, &out, true);
    assert!(out.mesh.n_faces() > 1000);
}

#[test]
fn downsamples_a_fine_mesh() {
    let mesh = shapes::icosphere(1.0, 6); // 81 920 faces
    let l = edge_length_for_faces(&mesh, 2000);
    let out = run(&mesh, &RemeshOptions::with_edge_length(l));
    assert!((1500..3000).contains(&out.mesh.n_faces()));
    check_quality("icosphere 6 to 2000", &mesh, &out, true);
}

#[test]
#[ignore = "heavy: 1.3M faces"]
fn downsamples_a_million_faces() {
    let mesh = shapes::icosphere(1.0, 8); // 1 310 720 faces
    let l = edge_length_for_faces(&mesh, 30_000);
    let out = run(&mesh, &RemeshOptions::with_edge_length(l));
    let n = out.mesh.n_faces();
    assert!((25_000..45_000).contains(&n), "{n} faces");
    let m = &out.mesh;
    let (_, within) = edge_lengths_within(m, l);
    assert!(within >= 0.95, "{within}");
    let angles = min_angles(m);
    assert!(angles.iter().sum::<f64>() / angles.len() as f64 >= 45.0);
    // On the input: checked with the index (brute force over 1.3M faces is too slow).
    let index = SurfaceIndex::new(&mesh);
    let far = (0..m.n_vertices() as u32)
        .map(|v| index.distance(m.position(v)))
        .fold(0.0, f64::max);
    assert!(far <= 1e-9);
    assert!((m.area() - mesh.area()).abs() <= 0.01 * mesh.area());
}

#[test]
fn deterministic_across_runs_and_threads() {
    let cases = [
        shapes::chamfered_box(DVec3::new(2.0, 1.5, 1.0), 0.4, 12),
        shapes::torus(2.0, 0.7, 48, 16),
        open_meshes().remove(1).1,
    ];
    for mesh in cases {
        let options = RemeshOptions::with_edge_length(edge_length_for_faces(&mesh, 3000));
        let one = with_threads(1, || remesh(&mesh, &options).expect("remeshed"));
        let three = with_threads(3, || remesh(&mesh, &options).expect("remeshed"));
        let again = with_threads(3, || remesh(&mesh, &options).expect("remeshed"));
        assert_eq!(one, three);
        assert_eq!(three, again);
    }
}

#[test]
fn bad_options_are_refused() {
    let mesh = shapes::icosphere(1.0, 2);
    let with = |f: &dyn Fn(&mut RemeshOptions)| {
        let mut o = RemeshOptions::with_edge_length(0.2);
        f(&mut o);
        remesh(&mesh, &o)
    };
    assert!(matches!(
        with(&|o| o.target_edge_length = f64::NAN),
        Err(RemeshError::BadEdgeLength(_))
    ));
    assert!(matches!(
        with(&|o| o.target_edge_length = -1.0),
        Err(RemeshError::BadEdgeLength(_))
    ));
    assert!(matches!(
        with(&|o| o.target_edge_length = f64::INFINITY),
        Err(RemeshError::BadEdgeLength(_))
    ));
    assert!(matches!(
        with(&|o| o.feature_angle_deg = Some(0.0)),
        Err(RemeshError::BadFeatureAngle(_))
    ));
    assert!(matches!(
        with(&|o| o.feature_angle_deg = Some(f64::NAN)),
        Err(RemeshError::BadFeatureAngle(_))
    ));
    assert!(matches!(
        with(&|o| o.corner_angle_deg = 270.0),
        Err(RemeshError::BadCornerAngle(_))
    ));
    assert!(matches!(
        with(&|o| o.target_edge_length = 1e-6),
        Err(RemeshError::TooManyFaces { .. })
    ));
    // Zero means the input's mean edge length; no iterations gives the input back.
    let same = with(&|o| o.target_edge_length = 0.0).expect("remeshed");
    assert!((same.target_edge_length - mesh.mean_edge_length()).abs() < 1e-12);
    let none = with(&|o| o.iterations = 0).expect("remeshed");
    assert_eq!(none.mesh.triangles(), mesh.triangles());
}

#[test]
fn extreme_inputs_do_not_panic() {
    let triangle =
        TriMesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]).expect("a triangle");
    let tetrahedron = TriMesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    )
    .expect("a tetrahedron");
    // Long thin slivers: a strip of 1 × 0.001 triangles.
    let n = 20u32;
    let mut positions = Vec::new();
    for i in 0..=n {
        positions.push(DVec3::new(0.0, 0.001 * f64::from(i), 0.0));
        positions.push(DVec3::new(1.0, 0.001 * f64::from(i), 0.0));
    }
    let mut tris = Vec::new();
    for i in 0..n {
        let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        tris.push([a, b, d]);
        tris.push([a, d, c]);
    }
    let slivers = TriMesh::new(positions, tris).expect("a strip");
    let sphere = shapes::icosphere(1.0, 1);
    let cases = [
        ("triangle", triangle),
        ("tetrahedron", tetrahedron),
        ("slivers", slivers),
        ("tiny sphere", scaled(&sphere, 1e-12)),
        ("huge sphere", scaled(&sphere, 1e12)),
        ("enormous sphere", scaled(&sphere, 1e140)),
        ("box", shapes::sharp_box(DVec3::ONE, 3)),
    ];
    for (name, mesh) in cases {
        let mean = mesh.mean_edge_length();
        for factor in [0.0, 0.05, 0.3, 1.0, 3.0, 100.0] {
            let options = RemeshOptions::with_edge_length(factor * mean);
            match remesh(&mesh, &options) {
                Ok(out) => assert_eq!(topology(&out.mesh), topology(&mesh), "{name} at {factor}"),
                Err(RemeshError::TooManyFaces { .. }) => {}
                Err(e) => panic!("{name} at {factor}: {e}"),
            }
        }
    }
}

/// Every edge length of `m`, and the share of them within [0.6 L, 1.6 L].
fn edge_lengths_within(m: &TriMesh, l: f64) -> (Vec<f64>, f64) {
    let lengths: Vec<f64> = (0..m.n_edges() as u32).map(|e| m.edge_length(e)).collect();
    let within = lengths
        .iter()
        .filter(|&&x| (0.6 * l..=1.6 * l).contains(&x))
        .count() as f64
        / lengths.len() as f64;
    (lengths, within)
}
