//! The cross field: Poincaré–Hopf on every shared mesh, known answers on shapes whose
//! answer is known, alignment, determinism.

use crate::common::meshes_dir;

use dualloops::DVec3;
use dualloops::curvature::{CurvatureOptions, principal_curvature};
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::{TriMesh, io, shapes};

pub(crate) fn field(mesh: &TriMesh) -> CrossField {
    cross_field(mesh, &FieldOptions::default()).expect("field")
}

/// The structural guarantees every field must give.
pub(crate) fn check_field(name: &str, f: &CrossField) {
    let mesh = f.mesh();
    let chi = mesh.euler_characteristic() as f64;
    assert!(
        (f.index_sum() - chi).abs() < 1e-9,
        "{name}: index sum {} != χ = {chi}",
        f.index_sum()
    );
    let singular: Vec<bool> = f.vertex_index_quarters().iter().map(|&q| q != 0).collect();
    for e in 0..mesh.n_edges() as u32 {
        let [a, b] = mesh.edge_vertices(e);
        assert!(
            !(singular[a as usize] && singular[b as usize]),
            "{name}: singular vertices {a} and {b} share an edge"
        );
    }
    // Matchings are consistent from both sides: r(twin) = −r(h).
    for h in 0..mesh.n_halfedges() as u32 {
        if let Some(t) = mesh.twin(h) {
            assert_eq!(
                (f.matching(h) + f.matching(t)) % 4,
                0,
                "{name}: matching of {h}"
            );
        }
    }
}

#[test]
#[ignore = "heavy: the field of every shared mesh; run by .ci/run"]
fn poincare_hopf_on_every_shared_mesh() {
    let Some(dir) = meshes_dir() else {
        eprintln!("shared meshes not found: skipped");
        return;
    };
    for file in crate::common::obj_files(&dir) {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        // Surfaces with boundary too: Poincaré–Hopf counts their corners.
        let mesh = io::load(&file).unwrap().mesh;
        let start = std::time::Instant::now();
        let f = field(&mesh);
        let secs = start.elapsed().as_secs_f64();
        check_field(&name, &f);
        let pos = f
            .singularities()
            .iter()
            .filter(|s| s.index_quarters > 0)
            .count();
        let neg = f.singularities().len() - pos;
        eprintln!(
            "{name:<20} faces {:>6}  singularities {:>4} (+{pos} / -{neg})  split {}  {secs:.2}s",
            mesh.n_faces(),
            f.singularities().len(),
            f.edges_split()
        );
    }
}

#[test]
fn sphere_has_only_positive_singularities() {
    for subdivisions in [3, 4] {
        let mesh = shapes::icosphere(1.0, subdivisions);
        let f = field(&mesh);
        check_field("sphere", &f);
        assert!(
            f.singularities().iter().all(|s| s.index_quarters > 0),
            "{:?}",
            f.singularities()
        );
        assert!((f.index_sum() - 2.0).abs() < 1e-9);
    }
}

#[test]
fn rounded_box_has_eight_quarter_singularities_at_its_corners() {
    let size = DVec3::new(2.0, 1.5, 1.0);
    let radius = 0.25;
    let mesh = shapes::rounded_box(size, radius, 24);
    let f = field(&mesh);
    check_field("rounded box", &f);
    assert_eq!(f.singularities().len(), 8, "{:?}", f.singularities());
    let inner = size * 0.5 - DVec3::splat(radius);
    for s in f.singularities() {
        assert_eq!(s.index_quarters, 1);
        let p = f.mesh().position(s.vertex);
        // The corner sphere's centre nearest to p.
        let centre = DVec3::new(
            inner.x * p.x.signum(),
            inner.y * p.y.signum(),
            inner.z * p.z.signum(),
        );
        let d = p - centre;
        assert!(
            d.x * centre.x > 0.0 && d.y * centre.y > 0.0 && d.z * centre.z > 0.0,
            "singularity at {p} is not on a corner's spherical patch"
        );
    }
}

#[test]
fn torus_field_follows_meridians_and_parallels() {
    let mesh = shapes::torus(2.0, 0.7, 96, 36);
    let f = field(&mesh);
    check_field("torus", &f);
    assert!(f.singularities().is_empty(), "{:?}", f.singularities());
    assert!(f.index_sum().is_sign_positive(), "0, not -0");
    let mut worst: f64 = 0.0;
    for face in 0..mesh.n_faces() as u32 {
        let c = mesh.face_centroid(face);
        // The parallel direction at c: around the z axis.
        let parallel = DVec3::new(-c.y, c.x, 0.0).normalize();
        let n = mesh.face_normal(face);
        let tangent = (parallel - n * parallel.dot(n)).normalize();
        worst = worst.max(f.deviation(face, tangent).to_degrees());
    }
    assert!(worst < 2.0, "worst deviation from the parallels: {worst}°");
}

#[test]
fn cylinder_field_follows_the_axis() {
    let (radius, height) = (1.0, 4.0);
    let mesh = shapes::capped_cylinder(radius, height, 32);
    let f = field(&mesh);
    check_field("cylinder", &f);
    let mut worst: f64 = 0.0;
    let mut counted = 0;
    for face in 0..mesh.n_faces() as u32 {
        let c = mesh.face_centroid(face);
        // Mantle faces well away from the caps.
        let on_mantle = (0..3).all(|k| {
            let p = mesh.position(mesh.triangle(face)[k]);
            ((p.x * p.x + p.y * p.y).sqrt() - radius).abs() < 1e-9
        });
        if !on_mantle || c.z.abs() > 0.5 * height - 1.5 * radius {
            continue;
        }
        counted += 1;
        let n = mesh.face_normal(face);
        let axis = DVec3::Z - n * n.z;
        worst = worst.max(f.deviation(face, axis.normalize()).to_degrees());
    }
    assert!(counted > 100, "only {counted} mantle faces");
    assert!(worst < 2.0, "worst deviation from the axis: {worst}°");
}

#[test]
fn curvature_of_known_shapes() {
    // Sphere of radius 2: both principal curvatures 1/2, no confidence.
    let sphere = shapes::icosphere(2.0, 4);
    let c = principal_curvature(&sphere, &CurvatureOptions::default());
    for f in 0..sphere.n_faces() {
        assert!(
            (c.kappa_max[f] - 0.5).abs() < 0.05,
            "κ1 = {}",
            c.kappa_max[f]
        );
        assert!(
            (c.kappa_min[f] - 0.5).abs() < 0.05,
            "κ2 = {}",
            c.kappa_min[f]
        );
        assert!(c.confidence[f] < 0.1);
    }
    // Torus (R, r): κ across the tube is 1/r, κ along the parallel cos v / (R + r cos v).
    let (big, small) = (2.0, 0.7);
    let torus = shapes::torus(big, small, 96, 36);
    let c = principal_curvature(&torus, &CurvatureOptions::default());
    for f in 0..torus.n_faces() as u32 {
        let p = torus.face_centroid(f);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let cos_v = (rho - big) / small;
        let along = cos_v / rho;
        let across = 1.0 / small;
        let (k1, k2) = (c.kappa_max[f as usize], c.kappa_min[f as usize]);
        assert!(
            (k1 - across).abs() < 0.1 * across,
            "κ1 = {k1}, want {across}"
        );
        assert!((k2 - along).abs() < 0.1 * across, "κ2 = {k2}, want {along}");
        assert!(c.confidence[f as usize] > 0.3);
    }
}

#[test]
fn field_is_deterministic_across_runs_and_thread_counts() {
    let mesh = shapes::demo();
    let run = |threads: usize| {
        crate::common::with_threads(threads, || {
            let f = field(&mesh);
            let angles: Vec<u64> = (0..f.mesh().n_faces() as u32)
                .map(|x| f.angle(x).to_bits())
                .collect();
            (angles, f.singularities().to_vec())
        })
    };
    let one = run(1);
    assert_eq!(one, run(1));
    assert_eq!(one, run(2));
}

#[test]
fn sharp_features_fix_the_field_on_a_box() {
    let size = DVec3::new(2.0, 1.0, 1.5);
    let mesh = shapes::sharp_box(size, 12);
    let options = FieldOptions {
        feature_angle_deg: Some(30.0),
        ..FieldOptions::default()
    };
    let f = cross_field(&mesh, &options).unwrap();
    check_field("sharp box", &f);
    assert_eq!(f.singularities().len(), 8, "{:?}", f.singularities());
    for s in f.singularities() {
        assert_eq!(s.index_quarters, 1);
        let p = f.mesh().position(s.vertex);
        let corner = (p.abs() - size * 0.5).abs();
        assert!(
            corner.max_element() < 1e-9,
            "singularity at {p} is not a box corner"
        );
    }
    // Every face's cross contains the box axes lying in its plane.
    let mut worst: f64 = 0.0;
    for face in 0..f.mesh().n_faces() as u32 {
        let n = f.mesh().face_normal(face);
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            if axis.dot(n).abs() < 0.5 {
                worst = worst.max(f.deviation(face, axis).to_degrees());
            }
        }
    }
    assert!(worst < 1.0, "worst deviation from the box axes: {worst}°");
}

/// The index by an independent method: project the one-ring and the cross directions
/// of its faces onto the vertex's tangent plane, and count how often the cross winds
/// around in that plane. Where the projection of the ring is star-shaped this is the
/// topological index; the field's own computation (transport angles plus angle defect)
/// must agree with it. Steep vertices (projection far from isometric) and ambiguous
/// jumps of the cross near 45° are left out.
fn planar_winding_index(f: &CrossField, v: u32) -> Option<i32> {
    let mesh = f.mesh();
    if mesh.is_boundary_vertex(v) {
        return None;
    }
    let faces: Vec<u32> = mesh.vertex_faces(v).collect();
    let normal = faces
        .iter()
        .map(|&x| mesh.face_area_vector(x))
        .sum::<DVec3>()
        .normalize();
    // Only where the projection is nearly isometric (a gently curved vertex).
    if faces
        .iter()
        .any(|&x| mesh.face_normal(x).angle_between(normal) > 15f64.to_radians())
    {
        return None;
    }
    let e1 = normal.any_orthonormal_vector();
    let e2 = normal.cross(e1);
    let angle = |d: DVec3| d.dot(e2).atan2(d.dot(e1));
    // Star-shaped: projected neighbours wind exactly once, each corner positive.
    let ring: Vec<u32> = mesh.one_ring(v).collect();
    let p = mesh.position(v);
    let mut total = 0.0;
    for i in 0..ring.len() {
        let a = angle(mesh.position(ring[i]) - p);
        let b = angle(mesh.position(ring[(i + 1) % ring.len()]) - p);
        let d = (b - a).rem_euclid(std::f64::consts::TAU);
        if d <= 0.0 || d >= std::f64::consts::PI {
            return None;
        }
        total += d;
    }
    if (total - std::f64::consts::TAU).abs() > 1e-6 {
        return None;
    }
    let quarter = std::f64::consts::FRAC_PI_2;
    let mut turn = 0.0;
    for i in 0..faces.len() {
        let a = angle(f.direction(faces[i], 0));
        let b = angle(f.direction(faces[(i + 1) % faces.len()], 0));
        let d = b - a;
        let reduced = d - quarter * (d / quarter).round();
        // A jump near 45° is ambiguous for any method: skip such vertices.
        if reduced.abs() > 30f64.to_radians() {
            return None;
        }
        turn += reduced;
    }
    Some((4.0 * turn / std::f64::consts::TAU).round() as i32)
}

#[test]
fn indices_agree_with_planar_winding() {
    let mut meshes = vec![
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.25, 16),
        ),
        ("genus 2", shapes::genus2(2)),
        ("demo", shapes::demo()),
        ("icosphere", shapes::icosphere(1.0, 3)),
    ];
    if let Some(dir) = meshes_dir() {
        for name in [
            "rockerarm_5k.obj",
            "fertility_9k.obj",
            "kitten.obj",
            "spot.obj",
        ] {
            meshes.push((name, io::load(&dir.join(name)).unwrap().mesh));
        }
    }
    let mut singular = 0;
    for (name, mesh) in meshes {
        let f = field(&mesh);
        let mut checked = 0;
        for v in 0..f.mesh().n_vertices() as u32 {
            if let Some(q) = planar_winding_index(&f, v) {
                let ours = f.vertex_index_quarters()[v as usize];
                assert_eq!(ours, q, "{name}: vertex {v}");
                checked += 1;
                singular += usize::from(q != 0);
            }
        }
        assert!(
            checked > f.mesh().n_vertices() / 3,
            "{name}: only {checked} checked"
        );
    }
    assert!(singular >= 10, "only {singular} singular vertices checked");
}

/// Subdividing keeps the field: the same singular vertices with the same indices, every
/// child face with its parent's cross, and no new singularity at the mid-edge vertices.
#[test]
fn subdivided_field_keeps_singularities_and_crosses() {
    for (name, mesh) in [
        ("demo", shapes::demo()),
        ("rounded box", shapes::rounded_box(DVec3::ONE, 0.25, 6)),
    ] {
        let f = field(&mesh);
        let s = f.subdivided().unwrap();
        check_field(name, &s);
        assert_eq!(s.singularities(), f.singularities(), "{name}");
        let (m, n) = (f.mesh(), s.mesh());
        assert_eq!(n.n_faces(), 4 * m.n_faces());
        assert_eq!(n.n_vertices(), m.n_vertices() + m.n_edges());
        for face in 0..n.n_faces() as u32 {
            let parent = face / 4;
            for k in 0..4 {
                let (a, b) = (s.direction(face, k), f.direction(parent, k));
                assert!(
                    (a - b).length() < 1e-12,
                    "{name}: face {face} direction {k}"
                );
            }
            // The child lies in its parent: its centroid has barycentric coordinates
            // in [0, 1] there.
            let [p, q, r] = m.triangle_positions(parent);
            let c = n.face_centroid(face);
            let total = (q - p).cross(r - p).length();
            let w = [(q, r), (r, p), (p, q)].map(|(x, y)| (x - c).cross(y - c).length() / total);
            assert!(
                (w.iter().sum::<f64>() - 1.0).abs() < 1e-9,
                "{name}: face {face}"
            );
        }
        let area = |t: &TriMesh| t.area();
        assert!((area(n) - area(m)).abs() < 1e-12 * area(m));
    }
}

/// The field follows the shape, not the triangulation (issue 25): the same surface at 4×
/// the triangles (every triangle split in four) and with seeded noise of 15 % of the
/// mean edge length along the normals has singularity counts within 15 % of the
/// original's, and every variant keeps Poincaré–Hopf.
#[test]
fn singularities_follow_the_shape_not_the_triangulation() {
    let mut meshes = vec![
        ("rounded box", shapes::rounded_box(DVec3::ONE, 0.25, 12)),
        ("genus 2", shapes::genus2(3)),
        ("demo", shapes::demo()),
    ];
    if let Some(dir) = meshes_dir() {
        // Meshes whose edges resolve the default scale (on coarser ones the field's
        // lengths have floors in edge lengths, and the 1× and 4× fields differ more).
        for name in ["fertility_9k", "rockerarm", "3holes", "bunny"] {
            let mesh = io::load(&dir.join(format!("{name}.obj"))).unwrap().mesh;
            meshes.push((name, mesh));
        }
    }
    for (name, mesh) in meshes {
        let f = field(&mesh);
        check_field(name, &f);
        let n = f.singularities().len() as f64;
        let finer = field(&mesh.split_in_four().unwrap());
        let rough = field(&crate::common::noisy(&mesh, 0.15, 17));
        for (what, g) in [("4x", &finer), ("noisy", &rough)] {
            check_field(name, g);
            let m = g.singularities().len() as f64;
            eprintln!("{name}: {n} singularities, {m} {what}");
            assert!(
                (m - n).abs() <= 0.15 * n,
                "{name}: {n} singularities, {m} {what}"
            );
        }
    }
}

/// A larger scale resolves less: the singularity count does not grow with it.
#[test]
fn a_larger_scale_gives_no_more_singularities() {
    let Some(dir) = meshes_dir() else {
        return;
    };
    for name in ["fertility_9k", "rockerarm_5k", "spot", "bunny"] {
        let mesh = io::load(&dir.join(format!("{name}.obj"))).unwrap().mesh;
        let diagonal = dualloops::scale::diagonal(&mesh);
        let counts: Vec<usize> = [0.01, 0.02, 0.04, 0.08]
            .iter()
            .map(|fraction| {
                let options = FieldOptions {
                    scale: Some(fraction * diagonal),
                    ..FieldOptions::default()
                };
                let f = cross_field(&mesh, &options).unwrap();
                check_field(name, &f);
                f.singularities().len()
            })
            .collect();
        eprintln!("{name}: singularities at 1, 2, 4, 8 % of the diagonal: {counts:?}");
        assert!(
            counts.windows(2).all(|w| w[1] <= w[0]),
            "{name}: {counts:?}"
        );
        assert!(counts[3] < counts[0], "{name}: the scale changes nothing");
    }
}
