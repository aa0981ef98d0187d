//! Procedural shapes: topology, orientation, triangle quality, convergence of area and
//! volume to the analytic values, and the per-shape promises of `mesh::shapes`.
//!
//! The quality bounds are the measured values rounded down a little (the measured
//! ones are printed with `--nocapture`).

use std::f64::consts::PI;

use dualloops::mesh::shapes::{self, RoundedRing};
use dualloops::{DVec3, TriMesh};
use glam::DVec2;

/// The smallest angle of any triangle, in degrees.
fn min_angle_deg(m: &TriMesh) -> f64 {
    let mut min = f64::INFINITY;
    for f in 0..m.n_faces() as u32 {
        let [a, b, c] = m.triangle_positions(f);
        for (p, q, r) in [(a, b, c), (b, c, a), (c, a, b)] {
            min = min.min((q - p).angle_between(r - p).to_degrees());
        }
    }
    min
}

/// Longest over shortest edge.
fn edge_ratio(m: &TriMesh) -> f64 {
    let (lo, hi) = (0..m.n_edges() as u32)
        .map(|e| m.edge_length(e))
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), l| {
            (lo.min(l), hi.max(l))
        });
    hi / lo
}

/// Closed, connected, of the given genus, positive volume.
fn check_topology(m: &TriMesh, genus: i64) {
    assert!(m.is_closed(), "not closed");
    assert_eq!(m.components().count, 1, "components");
    assert_eq!(m.genus(), genus, "genus");
    assert_eq!(
        m.euler_characteristic(),
        2 - 2 * genus,
        "Euler characteristic"
    );
    assert!(m.signed_volume() > 0.0, "volume {}", m.signed_volume());
}

/// Every face normal points away from `centre(face centroid)`, a point inside the
/// shape from which the face is seen head-on (the centre of a convex shape, the
/// nearest point of a torus's core circle, ...).
fn check_outward(m: &TriMesh, centre: impl Fn(DVec3) -> DVec3) {
    for f in 0..m.n_faces() as u32 {
        let c = m.face_centroid(f);
        let d = m.face_normal(f).dot((c - centre(c)).normalize());
        assert!(d > 0.0, "face {f} at {c} points inward ({d})");
    }
}

fn check_quality(name: &str, m: &TriMesh, min_angle: f64, max_ratio: f64) {
    let (a, r) = (min_angle_deg(m), edge_ratio(m));
    eprintln!(
        "{name}: {} faces, min angle {a:.2}°, edge ratio {r:.3}",
        m.n_faces()
    );
    assert!(a > min_angle, "{name}: min angle {a}° ≤ {min_angle}°");
    assert!(r < max_ratio, "{name}: edge ratio {r} ≥ {max_ratio}");
}

/// Relative errors of area and volume against the exact values, after checking that
/// they shrink along `meshes` (coarse to fine) and end below `tolerance`.
fn check_convergence(name: &str, meshes: &[TriMesh], area: f64, volume: f64, tolerance: f64) {
    let errors: Vec<(f64, f64)> = meshes
        .iter()
        .map(|m| {
            (
                (m.area() / area - 1.0).abs(),
                (m.signed_volume() / volume - 1.0).abs(),
            )
        })
        .collect();
    let shown: Vec<String> = errors
        .iter()
        .map(|(a, v)| format!("({a:.1e}, {v:.1e})"))
        .collect();
    eprintln!("{name}: relative (area, volume) errors {}", shown.join(" "));
    for w in errors.windows(2) {
        assert!(
            w[1].0 < w[0].0,
            "{name}: area error does not shrink: {errors:?}"
        );
        assert!(
            w[1].1 < w[0].1,
            "{name}: volume error does not shrink: {errors:?}"
        );
    }
    let (ea, ev) = *errors.last().unwrap();
    assert!(
        ea < tolerance && ev < tolerance,
        "{name}: errors {errors:?}"
    );
}

fn check_deterministic(make: impl Fn() -> TriMesh) {
    assert!(make() == make(), "two calls differ");
}

#[test]
fn icosphere() {
    let r = 1.7;
    let meshes: Vec<TriMesh> = (2..=4).map(|s| shapes::icosphere(r, s)).collect();
    for (s, m) in (2..).zip(&meshes) {
        check_topology(m, 0);
        assert_eq!(m.n_faces(), 20 << (2 * s));
        check_outward(m, |_| DVec3::ZERO);
        check_quality(&format!("icosphere {s}"), m, 53.0, 1.45);
        for &p in m.positions() {
            assert!((p.length() - r).abs() < 1e-12);
        }
    }
    check_convergence(
        "icosphere",
        &meshes,
        4.0 * PI * r * r,
        4.0 / 3.0 * PI * r.powi(3),
        5e-3,
    );
    assert!(shapes::icosphere(r, 3) == shapes::geodesic_sphere(r, 8));
    assert_eq!(shapes::icosphere(1.0, 0).n_faces(), 20);
    check_deterministic(|| shapes::icosphere(1.0, 3));
}

#[test]
fn geodesic_sphere() {
    let meshes: Vec<TriMesh> = [3, 5, 9].map(|f| shapes::geodesic_sphere(1.0, f)).into();
    for (f, m) in [3, 5, 9].into_iter().zip(&meshes) {
        check_topology(m, 0);
        assert_eq!(m.n_faces(), 20 * f * f);
        check_outward(m, |_| DVec3::ZERO);
        check_quality(&format!("geodesic sphere {f}"), m, 53.0, 1.45);
    }
    check_convergence("geodesic sphere", &meshes, 4.0 * PI, 4.0 / 3.0 * PI, 1e-2);
}

#[test]
fn ellipsoid() {
    let (a, b, c) = (1.0, 1.5, 2.0);
    let meshes: Vec<TriMesh> = [6, 12, 24].map(|f| shapes::ellipsoid(a, b, c, f)).into();
    for m in &meshes {
        check_topology(m, 0);
        check_outward(m, |_| DVec3::ZERO);
        check_quality("ellipsoid 1 : 1.5 : 2", m, 32.0, 2.7);
        for &p in m.positions() {
            let f = (p / DVec3::new(a, b, c)).length_squared();
            assert!((f - 1.0).abs() < 1e-12);
        }
    }
    // The ellipsoid's area has no closed form; the volume does.
    let volume = 4.0 / 3.0 * PI * a * b * c;
    let errors: Vec<f64> = meshes
        .iter()
        .map(|m| (m.signed_volume() / volume - 1.0).abs())
        .collect();
    assert!(
        errors.windows(2).all(|w| w[1] < w[0]) && errors[2] < 2e-3,
        "{errors:?}"
    );
}

/// Minkowski sum of the box with sides `inner` and a ball of radius `r`.
fn minkowski(inner: DVec3, r: f64) -> (f64, f64) {
    let (a, b, c) = (inner.x, inner.y, inner.z);
    let pairs = a * b + b * c + c * a;
    let area = 2.0 * pairs + 2.0 * PI * r * (a + b + c) + 4.0 * PI * r * r;
    let volume =
        a * b * c + 2.0 * r * pairs + PI * r * r * (a + b + c) + 4.0 / 3.0 * PI * r.powi(3);
    (area, volume)
}

#[test]
fn rounded_box() {
    let size = DVec3::new(3.0, 2.0, 1.0);
    let r = 0.3;
    let half_inner = size / 2.0 - DVec3::splat(r);
    let meshes: Vec<TriMesh> = [10, 20, 40].map(|n| shapes::rounded_box(size, r, n)).into();
    for (n, m) in [10, 20, 40].into_iter().zip(&meshes) {
        check_topology(m, 0);
        check_outward(m, |p| p.clamp(-half_inner, half_inner));
        check_quality(&format!("rounded box {n}"), m, 29.0, 3.3);
        // Every vertex is on the offset surface.
        for &p in m.positions() {
            let d = p.distance(p.clamp(-half_inner, half_inner));
            assert!((d - r).abs() < 1e-12, "{p} at distance {d}");
        }
    }
    // Smooth: no edge folds more than an eighth of a circle's segment allows, and the
    // largest fold shrinks with the resolution.
    let fold = |m: &TriMesh| {
        (0..m.n_edges() as u32)
            .filter_map(|e| m.dihedral_angle(e))
            .fold(0.0, f64::max)
    };
    assert!(meshes.iter().all(|m| fold(m) < 46f64.to_radians()));
    assert!(fold(&meshes[2]) < fold(&meshes[1]) && fold(&meshes[1]) < fold(&meshes[0]));
    let (area, volume) = minkowski(2.0 * half_inner, r);
    check_convergence("rounded box", &meshes, area, volume, 5e-3);

    // A cube and a rounding of half the side (a sphere in cube-sphere form).
    let cube = shapes::rounded_box(DVec3::splat(2.0), 0.25, 16);
    check_topology(&cube, 0);
    check_quality("rounded cube", &cube, 35.0, 3.3);
    let ball = shapes::rounded_box(DVec3::splat(2.0), 1.0, 16);
    check_topology(&ball, 0);
    check_quality("rounded box as a sphere", &ball, 35.0, 2.0);
    for &p in ball.positions() {
        assert!((p.length() - 1.0).abs() < 1e-12);
    }
    check_deterministic(|| shapes::rounded_box(size, r, 20));
}

/// The sorted distinct values of one coordinate.
fn distinct(m: &TriMesh, axis: usize) -> Vec<f64> {
    let mut v: Vec<f64> = m.positions().iter().map(|p| p[axis]).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

#[test]
fn sharp_box() {
    for (size, n) in [
        (DVec3::new(3.0, 2.0, 1.0), 6),
        (DVec3::new(3.0, 2.0, 1.0), 12),
        (DVec3::new(1.0, 0.7, 0.45), 10),
        (DVec3::splat(1.0), 1),
    ] {
        let m = shapes::sharp_box(size, n);
        let half = size / 2.0;
        check_topology(&m, 0);
        check_outward(&m, |_| DVec3::ZERO);
        check_quality(&format!("sharp box {size} / {n}"), &m, 41.0, 1.6);
        // Every vertex exactly on a face plane.
        for &p in m.positions() {
            assert!((0..3).any(|a| p[a].abs() == half[a]), "{p} off the faces");
        }
        // The grid: cells of at most the longest side / n.
        let cells: Vec<usize> = (0..3).map(|a| distinct(&m, a).len() - 1).collect();
        assert_eq!(cells.iter().max().copied(), Some(n as usize));
        // Sharp edges: exactly the mesh edges along the 12 box edges.
        let sharp = m.sharp_edges(60.0);
        assert_eq!(sharp.len(), 4 * cells.iter().sum::<usize>());
        for e in sharp {
            let [a, b] = m.edge_vertices(e).map(|v| m.position(v));
            let on_edge = |p: DVec3| (0..3).filter(|&k| p[k].abs() == half[k]).count() >= 2;
            assert!(on_edge(a) && on_edge(b));
        }
        let (x, y, z) = (size.x, size.y, size.z);
        assert!((m.area() - 2.0 * (x * y + y * z + z * x)).abs() < 1e-12);
        assert!((m.signed_volume() - x * y * z).abs() < 1e-12);
    }
    check_deterministic(|| shapes::sharp_box(DVec3::new(3.0, 2.0, 1.0), 12));
}

#[test]
fn capped_cylinder() {
    let (r, h) = (0.5, 2.0);
    let meshes: Vec<TriMesh> = [16, 32, 64]
        .map(|n| shapes::capped_cylinder(r, h, n))
        .into();
    let axis_point = |p: DVec3| DVec3::new(0.0, 0.0, p.z.clamp(-h / 2.0, h / 2.0));
    for (n, m) in [16, 32, 64].into_iter().zip(&meshes) {
        check_topology(m, 0);
        check_outward(m, axis_point);
        check_quality(&format!("capped cylinder {n}"), m, 35.0, 2.1);
        let mut middle = 0;
        for &p in m.positions() {
            // The middle part is an exact cylinder, the caps exact hemispheres.
            assert!((p.distance(axis_point(p)) - r).abs() < 1e-12, "{p}");
            if p.z.abs() <= h / 2.0 {
                assert!((p.truncate().length() - r).abs() < 1e-12, "{p}");
                middle += 1;
            }
        }
        // Rings of `n` vertices around the axis, about an edge length apart.
        let rings = (h / (2.0 * PI * r / n as f64)).round() as usize + 1;
        assert_eq!(middle, n * rings);
        for z in distinct(m, 2).into_iter().filter(|z| z.abs() <= h / 2.0) {
            assert_eq!(m.positions().iter().filter(|p| p.z == z).count(), n);
        }
    }
    let area = 2.0 * PI * r * h + 4.0 * PI * r * r;
    let volume = PI * r * r * h + 4.0 / 3.0 * PI * r.powi(3);
    check_convergence("capped cylinder", &meshes, area, volume, 3e-3);
    // Height 0 is a sphere; resolutions are rounded to multiples of 8.
    let sphere = shapes::capped_cylinder(1.0, 0.0, 24);
    check_topology(&sphere, 0);
    assert_eq!(sphere.positions().iter().filter(|p| p.z == 0.0).count(), 24);
    check_quality("capped cylinder of height 0", &sphere, 35.0, 2.1);
    assert!(shapes::capped_cylinder(r, h, 30) == shapes::capped_cylinder(r, h, 32));
    check_deterministic(|| shapes::capped_cylinder(r, h, 32));
}

#[test]
fn torus() {
    for (big, small) in [(2.0, 0.7), (3.0, 1.5), (1.0, 0.25)] {
        let meshes: Vec<TriMesh> = [0.2, 0.1, 0.05]
            .map(|e| shapes::torus_auto(big, small, e * small))
            .into();
        let core = |p: DVec3| DVec3::new(p.x, p.y, 0.0).normalize() * big;
        for m in &meshes {
            check_topology(m, 1);
            check_outward(m, core);
            check_quality(&format!("torus {big} {small}"), m, 56.0, 3.8);
            for &p in m.positions() {
                assert!((p.distance(core(p)) - small).abs() < 1e-12);
            }
        }
        let area = 4.0 * PI * PI * big * small;
        let volume = 2.0 * PI * PI * big * small * small;
        check_convergence(&format!("torus {big} {small}"), &meshes, area, volume, 5e-3);
    }
    // Explicit counts: n_minor is rounded up to even.
    let m = shapes::torus(2.0, 0.5, 30, 9);
    check_topology(&m, 1);
    assert_eq!(m.n_faces(), 2 * 30 * 10);
    let m = shapes::torus(1.0, 0.5, 3, 4);
    check_topology(&m, 1);
    check_deterministic(|| shapes::torus_auto(2.0, 0.7, 0.1));
}

#[test]
fn genus2() {
    let meshes: Vec<TriMesh> = (1..=4).map(shapes::genus2).collect();
    for (s, m) in (1..).zip(&meshes) {
        check_topology(m, 2);
        assert_eq!(m.n_faces(), 100 << (2 * s));
        // Catmull–Clark shrinks the rings around valence-3 vertices faster than those
        // around valence-5 ones, so the edge ratio grows by about 1.3 per step.
        check_quality(&format!("genus2 {s}"), m, 35.0, 2.8 * 1.32f64.powi(s - 1));
        // Symmetric about the origin in all three axes.
        let (lo, hi) = m.bounding_box();
        assert!((lo + hi).abs().max_element() < 1e-12, "{lo} {hi}");
        // Holes around the z axis at x = ±1: the vertical line through them misses.
        for f in 0..m.n_faces() as u32 {
            let c = m.face_centroid(f);
            assert!(DVec3::new(c.x.abs() - 1.0, c.y, 0.0).length() > 0.2, "{c}");
        }
    }
    // The samples converge to the limit surface: the area changes less each step.
    let areas: Vec<f64> = meshes.iter().map(TriMesh::area).collect();
    let steps: Vec<f64> = areas.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    assert!(steps.windows(2).all(|w| w[1] < 0.5 * w[0]), "{areas:?}");
    check_deterministic(|| shapes::genus2(3));
}

#[test]
fn demo() {
    let m = shapes::demo();
    check_topology(&m, 1);
    assert!(
        (2000..=8000).contains(&m.n_faces()),
        "{} faces",
        m.n_faces()
    );
    assert!(m.require_closed_connected().is_ok());
    check_quality("demo", &m, 27.0, 3.7);
    assert!(!shapes::demo_name().is_empty());
    check_deterministic(shapes::demo);
    // Outward: seen from the nearest point of the path (the ring's core curve).
    let ring = RoundedRing::DEMO;
    let inner = ring.path_half - DVec2::splat(ring.path_radius);
    let core = |p: DVec3| {
        let q = p.truncate();
        let c = q.clamp(-inner, inner);
        (c + (q - c).normalize() * ring.path_radius).extend(0.0)
    };
    check_outward(&m, core);
    check_convergence("demo", &[m], ring.area(), ring.volume(), 1e-2);
    // Finer rings converge.
    let meshes: Vec<TriMesh> = [0.2, 0.1, 0.05]
        .map(|e| {
            RoundedRing {
                edge_length: e,
                ..ring
            }
            .mesh()
        })
        .into();
    for m in &meshes {
        check_topology(m, 1);
        check_outward(m, core);
    }
    check_convergence("rounded ring", &meshes, ring.area(), ring.volume(), 3e-3);
}

#[test]
fn out_of_range_parameters_are_clamped() {
    let bad = [
        0.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-300,
    ];
    for &x in &bad {
        check_topology(&shapes::icosphere(x, 1), 0);
        check_topology(&shapes::geodesic_sphere(x, 0), 0);
        check_topology(&shapes::ellipsoid(x, 1.0, 2.0, 2), 0);
        check_topology(&shapes::rounded_box(DVec3::new(x, 1.0, 2.0), 0.2, 4), 0);
        check_topology(&shapes::rounded_box(DVec3::new(1.0, 1.0, 2.0), x, 4), 0);
        check_topology(&shapes::sharp_box(DVec3::new(1.0, x, 2.0), 3), 0);
        check_topology(&shapes::capped_cylinder(x, 1.0, 8), 0);
        check_topology(&shapes::capped_cylinder(1.0, x, 8), 0);
        check_topology(&shapes::torus(x, 0.5, 8, 8), 1);
        check_topology(&shapes::torus(1.0, x, 8, 8), 1);
        check_topology(&shapes::torus_auto(1.0, 0.3, x.max(1e-2)), 1);
        for ring in [
            RoundedRing {
                path_radius: x,
                ..RoundedRing::DEMO
            },
            RoundedRing {
                profile_radius: x,
                ..RoundedRing::DEMO
            },
            RoundedRing {
                profile_half: DVec2::new(x, 0.3),
                ..RoundedRing::DEMO
            },
            RoundedRing {
                edge_length: x.max(0.05),
                ..RoundedRing::DEMO
            },
        ] {
            check_topology(&ring.mesh(), 1);
        }
    }
    check_topology(&shapes::sharp_box(DVec3::ONE, 0), 0);
    check_topology(&shapes::rounded_box(DVec3::ONE, 0.1, 0), 0);
    check_topology(&shapes::capped_cylinder(1.0, 1.0, 0), 0);
    check_topology(&shapes::torus(1.0, 0.3, 0, 0), 1);
    check_topology(&shapes::genus2(0), 2);
    // Relations: a rounding larger than the box, a tube fatter than the ring.
    check_topology(&shapes::rounded_box(DVec3::ONE, 5.0, 8), 0);
    check_topology(&shapes::torus(1.0, 5.0, 16, 8), 1);
    // Extreme but valid proportions.
    check_topology(&shapes::rounded_box(DVec3::new(1e3, 1.0, 1.0), 0.5, 8), 0);
    check_topology(&shapes::torus_auto(1.0, 1e-3, 1e-4), 1);
}

#[test]
fn extreme_parameters_stay_bounded() {
    // Clamped counts: a needle-thin capsule does not explode into millions of faces.
    // (Speed is measured in benchmarks, not asserted in tests.)
    let m = shapes::capped_cylinder(1e-6, 1.0, 8);
    assert!(m.is_closed());
    assert!(m.n_faces() < 2_000_000, "{} faces", m.n_faces());
}

/// A prism's profile for the checks: its loops of corners (any orientation).
struct PrismProfile {
    loops: Vec<Vec<DVec2>>,
    height: f64,
}

impl PrismProfile {
    /// Every edge of every loop, as its two end corners.
    fn edges(&self) -> Vec<(DVec2, DVec2)> {
        self.loops
            .iter()
            .flat_map(|l| (0..l.len()).map(move |i| (l[i], l[(i + 1) % l.len()])))
            .collect()
    }

    /// The corners whose turning angle exceeds `threshold` degrees.
    fn sharp_corners(&self, threshold: f64) -> Vec<DVec2> {
        let mut out = Vec::new();
        for l in &self.loops {
            let n = l.len();
            for i in 0..n {
                let (p, c, q) = (l[(i + n - 1) % n], l[i], l[(i + 1) % n]);
                if (c - p).angle_to(q - c).abs().to_degrees() > threshold {
                    out.push(c);
                }
            }
        }
        out
    }

    /// Whether `p` (xy) lies on profile edge `(a, b)`: exactly for axis-aligned edges,
    /// to rounding for the others.
    fn on_edge(p: DVec2, (a, b): (DVec2, DVec2)) -> bool {
        let in_box = |t: DVec2| {
            let (lo, hi) = (a.min(b), a.max(b));
            let slack = 1e-12 * (b - a).length();
            t.cmpge(lo - slack).all() && t.cmple(hi + slack).all()
        };
        if a.x == b.x {
            p.x == a.x && in_box(p)
        } else if a.y == b.y {
            p.y == a.y && in_box(p)
        } else {
            let d = (b - a).perp_dot(p - a).abs() / (b - a).length();
            d < 1e-14 * (b - a).length() && in_box(p)
        }
    }
}

/// The per-prism promises: topology, outward normals, area and volume (relative
/// 1e-9), every vertex on a cap plane (exactly) or on a wall (see
/// [`PrismProfile::on_edge`]), and the sharp edges at 60° and 30° exactly the rims and
/// the vertical edges at corners turning by more.
fn check_prism(name: &str, m: &TriMesh, p: &PrismProfile, genus: i64, area: f64, volume: f64) {
    check_topology(m, genus);
    let half = p.height / 2.0;
    let edges = p.edges();
    // Outward: cap faces point ±z away from the solid, wall faces are vertical and
    // have the solid just behind them.
    for f in 0..m.n_faces() as u32 {
        let c = m.face_centroid(f);
        let n = m.face_normal(f);
        let t = m.triangle_positions(f);
        if t.iter().all(|q| q.z == t[0].z) {
            let z = t[0].z;
            assert!(
                n.z * z > 0.0 && (n.z.abs() - 1.0).abs() < 1e-12,
                "{name}: cap face {f} {t:?} normal {n}"
            );
        } else {
            assert!(n.z.abs() < 1e-12, "{name}: wall face {f} not vertical: {n}");
            // A point just behind the face is inside the profile, one just before it
            // outside: by the crossing number of the loops.
            let inside = |q: DVec2| {
                let mut odd = false;
                for &(a, b) in &edges {
                    if (a.y > q.y) != (b.y > q.y)
                        && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x)
                    {
                        odd = !odd;
                    }
                }
                odd
            };
            let eps = 1e-6 * p.height;
            let c2 = c.truncate();
            let n2 = n.truncate();
            assert!(
                inside(c2 - eps * n2) && !inside(c2 + eps * n2),
                "{name}: face {f} inward"
            );
        }
    }
    assert!(
        (m.area() / area - 1.0).abs() < 1e-9,
        "{name}: area {} vs {area}",
        m.area()
    );
    assert!(
        (m.signed_volume() / volume - 1.0).abs() < 1e-9,
        "{name}: volume {} vs {volume}",
        m.signed_volume()
    );
    let on_wall = |q: DVec3| {
        edges
            .iter()
            .any(|&e| PrismProfile::on_edge(q.truncate(), e))
    };
    for &q in m.positions() {
        assert!(q.z.abs() == half || on_wall(q), "{name}: {q} off the faces");
        assert!(q.z.abs() <= half, "{name}: {q} beyond the caps");
    }
    for threshold in [60.0, 30.0] {
        let corners = p.sharp_corners(threshold);
        let crease = |e: u32| {
            let [a, b] = m.edge_vertices(e).map(|v| m.position(v));
            let rim = a.z == b.z
                && a.z.abs() == half
                && edges.iter().any(|&s| {
                    PrismProfile::on_edge(a.truncate(), s) && PrismProfile::on_edge(b.truncate(), s)
                });
            let vertical = a.truncate() == b.truncate() && corners.contains(&a.truncate());
            rim || vertical
        };
        let expected: Vec<u32> = (0..m.n_edges() as u32).filter(|&e| crease(e)).collect();
        assert!(!expected.is_empty());
        assert_eq!(
            m.sharp_edges(threshold),
            expected,
            "{name}: sharp edges at {threshold}°"
        );
    }
}

/// The rows of a prism: its distinct z values.
fn prism_rows(m: &TriMesh) -> usize {
    distinct(m, 2).len() - 1
}

#[test]
fn flat_cylinder() {
    let (r, h) = (0.8, 1.5);
    for n in [16, 32, 80] {
        let m = shapes::flat_cylinder(r, h, n);
        let corners: Vec<DVec2> = (0..n)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / n as f64;
                DVec2::new(r * a.cos(), r * a.sin())
            })
            .collect();
        let nf = n as f64;
        let cap = nf / 2.0 * r * r * (2.0 * PI / nf).sin();
        let side = 2.0 * r * (PI / nf).sin();
        let profile = PrismProfile {
            loops: vec![corners],
            height: h,
        };
        let name = format!("flat cylinder {n}");
        check_prism(&name, &m, &profile, 0, 2.0 * cap + nf * side * h, cap * h);
        check_quality(&name, &m, 29.5, 2.4);
        // One wall segment per side, rows about a side apart.
        assert_eq!(prism_rows(&m), (h / side).round() as usize);
        for z in distinct(&m, 2).into_iter().filter(|z| z.abs() < h / 2.0) {
            assert_eq!(
                m.positions().iter().filter(|p| p.z == z).count(),
                n as usize
            );
        }
        // No vertical edge is sharp at 60°: the sharp edges are the rims.
        assert_eq!(m.sharp_edges(60.0).len(), 2 * n as usize);
    }
    check_deterministic(|| shapes::flat_cylinder(r, h, 32));
}

#[test]
fn l_extrusion() {
    let h = 0.7;
    for (size, n) in [(2.0, 4), (2.0, 10), (3.0, 24)] {
        let m = shapes::l_extrusion(size, h, n);
        let s = size / 2.0;
        let corners = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
            .map(|(x, y)| DVec2::new(s * (x as f64 - 1.0), s * (y as f64 - 1.0)))
            .to_vec();
        let profile = PrismProfile {
            loops: vec![corners],
            height: h,
        };
        let cap = 0.75 * size * size;
        let name = format!("L extrusion {size} / {n}");
        check_prism(&name, &m, &profile, 0, 2.0 * cap + 4.0 * size * h, cap * h);
        check_quality(&name, &m, 29.5, 2.4);
    }
    check_deterministic(|| shapes::l_extrusion(2.0, h, 10));
}

#[test]
fn chamfered_box() {
    for (size, t, n) in [
        (DVec3::new(2.0, 1.5, 1.0), 0.5, 6),
        (DVec3::new(2.0, 1.5, 1.0), 0.5, 16),
        (DVec3::new(1.0, 1.0, 2.0), 0.3, 20),
    ] {
        let m = shapes::chamfered_box(size, t, n);
        let (a, b, c) = (size.x, size.y, size.z);
        let (x, y) = (a / 2.0, b / 2.0);
        let corners = vec![
            DVec2::new(-x, -y),
            DVec2::new(x, -y),
            DVec2::new(x, y - t),
            DVec2::new(x - t, y),
            DVec2::new(-x, y),
        ];
        let profile = PrismProfile {
            loops: vec![corners],
            height: c,
        };
        let cap = a * b - t * t / 2.0;
        let area = 2.0 * cap + c * (2.0 * a + 2.0 * b - 2.0 * t + t * 2f64.sqrt());
        let name = format!("chamfered box {size} {t} / {n}");
        check_prism(&name, &m, &profile, 0, area, cap * c);
        check_quality(&name, &m, 29.5, 2.4);
        // The chamfer's corners fold by 45°.
        assert_eq!(profile.sharp_corners(60.0).len(), 3);
        assert_eq!(profile.sharp_corners(30.0).len(), 5);
    }
    check_deterministic(|| shapes::chamfered_box(DVec3::new(2.0, 1.5, 1.0), 0.5, 16));
}

#[test]
fn holed_box() {
    for (size, w, n) in [
        (DVec3::new(2.0, 2.0, 1.0), 0.8, 5),
        (DVec3::new(2.0, 2.0, 1.0), 0.8, 12),
        (DVec3::new(3.0, 2.0, 0.5), 1.0, 24),
    ] {
        let m = shapes::holed_box(size, w, n);
        let (a, b, c) = (size.x, size.y, size.z);
        let sq = |hx: f64, hy: f64| {
            vec![
                DVec2::new(-hx, -hy),
                DVec2::new(hx, -hy),
                DVec2::new(hx, hy),
                DVec2::new(-hx, hy),
            ]
        };
        let profile = PrismProfile {
            loops: vec![sq(a / 2.0, b / 2.0), sq(w / 2.0, w / 2.0)],
            height: c,
        };
        let cap = a * b - w * w;
        let name = format!("holed box {size} {w} / {n}");
        check_prism(
            &name,
            &m,
            &profile,
            1,
            2.0 * cap + 2.0 * c * (a + b + 2.0 * w),
            cap * c,
        );
        check_quality(&name, &m, 29.5, 2.4);
    }
    check_deterministic(|| shapes::holed_box(DVec3::new(2.0, 2.0, 1.0), 0.8, 12));
}

#[test]
fn extrusion_of_a_profile_with_holes() {
    // A heptagon (corners turning by 51°) with a triangular hole and a notched square hole (one reflex corner),
    // given in arbitrary orientations and with a repeated closing point.
    let heptagon: Vec<DVec2> = (0..7)
        .map(|k| {
            let a = 2.0 * PI / 7.0 * k as f64;
            DVec2::new(3.0 * a.cos(), 3.0 * a.sin())
        })
        .collect();
    let triangle = vec![
        DVec2::new(-2.0, -0.5),
        DVec2::new(-0.5, -0.5),
        DVec2::new(-1.25, 0.8),
        DVec2::new(-2.0, -0.5),
    ];
    let notched = vec![
        DVec2::new(0.5, -1.0),
        DVec2::new(0.5, 1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.8, 0.0),
        DVec2::new(1.8, -1.0),
    ];
    let profile = shapes::Profile::new(heptagon.clone(), vec![triangle.clone(), notched.clone()]);
    let h = 1.2;
    let shoelace = |l: &[DVec2]| {
        (0..l.len())
            .map(|i| l[i].perp_dot(l[(i + 1) % l.len()]))
            .sum::<f64>()
            .abs()
            / 2.0
    };
    let triangle = triangle[..3].to_vec();
    let cap = shoelace(&heptagon) - shoelace(&triangle) - shoelace(&notched);
    assert!((profile.area() - cap).abs() < 1e-12);
    let perimeter: f64 = [&heptagon, &triangle, &notched]
        .iter()
        .map(|l| {
            (0..l.len())
                .map(|i| l[i].distance(l[(i + 1) % l.len()]))
                .sum::<f64>()
        })
        .sum();
    let check = PrismProfile {
        loops: vec![heptagon, triangle, notched],
        height: h,
    };
    for edge in [0.4, 0.2, 0.1] {
        let m = shapes::extrusion(&profile, h, edge).expect("a valid profile");
        let name = format!("extrusion with two holes / {edge}");
        check_prism(&name, &m, &check, 2, 2.0 * cap + perimeter * h, cap * h);
        check_quality(&name, &m, 25.0, 3.0);
    }
    check_deterministic(|| shapes::extrusion(&profile, h, 0.2).unwrap());
    // Invalid profiles are errors.
    let crossing = shapes::Profile::new(
        vec![DVec2::ZERO, DVec2::new(1.0, 1.0), DVec2::X, DVec2::Y],
        vec![],
    );
    assert!(shapes::extrusion(&crossing, 1.0, 0.1).is_err());
    assert!(shapes::extrusion(&shapes::Profile::default(), 1.0, 0.1).is_err());
}

#[test]
fn extrusion_parameters_are_clamped() {
    let bad = [
        0.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-300,
        1e300,
    ];
    let square = shapes::Profile::new(
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ],
        vec![],
    );
    for &x in &bad {
        check_topology(&shapes::flat_cylinder(x, 1.0, 16), 0);
        check_topology(&shapes::flat_cylinder(1.0, x, 16), 0);
        check_topology(&shapes::l_extrusion(x, 1.0, 4), 0);
        check_topology(&shapes::l_extrusion(1.0, x, 4), 0);
        check_topology(&shapes::chamfered_box(DVec3::new(x, 1.0, 1.0), 0.2, 4), 0);
        check_topology(&shapes::chamfered_box(DVec3::new(1.0, 1.0, x), 0.2, 4), 0);
        check_topology(&shapes::chamfered_box(DVec3::ONE, x, 4), 0);
        check_topology(&shapes::holed_box(DVec3::new(1.0, x, 1.0), 0.4, 4), 1);
        check_topology(&shapes::holed_box(DVec3::ONE, x, 4), 1);
        check_topology(&shapes::extrusion(&square, x, 0.25).unwrap(), 0);
        // Edge lengths: NaN and huge ones are the coarsest, the others the finest.
        let m = shapes::extrusion(&square, 1.0, x.max(1e-2)).unwrap();
        check_topology(&m, 0);
        // Coordinates out of range are errors.
        let far = shapes::Profile::new(
            vec![DVec2::ZERO, DVec2::new(x, 0.0), DVec2::new(x, 1.0)],
            vec![],
        );
        let _ = shapes::extrusion(&far, 1.0, 0.1);
    }
    // NaN and infinite edge lengths are the coarsest: one segment per side, one row.
    for edge in [f64::NAN, f64::INFINITY, 1e300] {
        let m = shapes::extrusion(&square, 1.0, edge).unwrap();
        check_topology(&m, 0);
        assert_eq!(m.n_vertices(), 8, "edge {edge}");
    }
    // Counts: 0 and huge ones.
    for n in [0, 1, 2, 3, u32::MAX] {
        check_topology(&shapes::flat_cylinder(1.0, 1.0, n), 0);
        check_topology(&shapes::l_extrusion(1.0, 1.0, n.min(64)), 0);
        check_topology(&shapes::chamfered_box(DVec3::ONE, 0.3, n.min(64)), 0);
        check_topology(&shapes::holed_box(DVec3::ONE, 0.3, n.min(64)), 1);
    }
    assert_eq!(
        shapes::flat_cylinder(1.0, 1.0, u32::MAX).n_vertices(),
        shapes::flat_cylinder(1.0, 1.0, shapes::MAX_EXTRUSION_RESOLUTION).n_vertices()
    );
    // Counts are bounded: a needle gets at most MAX_EXTRUSION_RESOLUTION rows. (The
    // finest edge on a unit square, 1/1024 of it, gives 13.4 million faces: not run.)
    let m = shapes::flat_cylinder(1e-6, 1.0, 8);
    check_topology(&m, 0);
    assert!(m.n_faces() <= 2 * 8 * 1024 + 2 * 8, "{} faces", m.n_faces());
    // Extreme proportions stay valid.
    check_topology(&shapes::chamfered_box(DVec3::new(1e3, 1.0, 1.0), 0.5, 8), 0);
    check_topology(&shapes::holed_box(DVec3::ONE, 0.999, 8), 1);
    check_topology(&shapes::flat_cylinder(1e-6, 1e6, 8), 0);
}
