//! Spheres and ellipsoids from the subdivided icosahedron.

use std::collections::HashMap;

use glam::DVec3;

use super::{finish, length};
use crate::mesh::TriMesh;

/// The largest icosphere subdivision level (20 · 4⁸ ≈ 1.3 M triangles).
pub const MAX_ICOSPHERE_SUBDIVISIONS: u32 = 8;
/// The largest geodesic frequency (20 · 256² ≈ 1.3 M triangles).
pub const MAX_GEODESIC_FREQUENCY: u32 = 256;

/// A sphere of `radius` around the origin: an icosahedron whose faces are each split
/// into 4^`subdivisions` triangles (recursive midpoint subdivision), projected onto the
/// sphere. 20 · 4^`subdivisions` triangles, near-equilateral (minimum angle 54°, edge
/// lengths within a factor 1.45).
///
/// `subdivisions` is clamped to `0..=MAX_ICOSPHERE_SUBDIVISIONS` and `radius` like
/// every length (see the [module docs](super)). Same mesh as
/// [`geodesic_sphere`]`(radius, 2^subdivisions)`.
pub fn icosphere(radius: f64, subdivisions: u32) -> TriMesh {
    geodesic_sphere(radius, 1 << subdivisions.min(MAX_ICOSPHERE_SUBDIVISIONS))
}

/// A sphere of `radius` around the origin with 20 · `frequency`² triangles: every edge
/// of an icosahedron is split into `frequency` segments, every face into the matching
/// triangular grid, and the points are projected onto the sphere.
///
/// `frequency` is clamped to `1..=MAX_GEODESIC_FREQUENCY` (1 is the icosahedron).
pub fn geodesic_sphere(radius: f64, frequency: u32) -> TriMesh {
    let r = length(radius);
    let (unit, triangles) = unit_geodesic(frequency.clamp(1, MAX_GEODESIC_FREQUENCY));
    finish(unit.into_iter().map(|p| p * r).collect(), triangles)
}

/// The ellipsoid x²/a² + y²/b² + z²/c² = 1: a [`geodesic_sphere`] of radius 1 scaled by
/// (a, b, c). It has generic curvature with four umbilics. Triangles are stretched by
/// the axis ratios, so keep them moderate: for ratios up to 2 the minimum angle stays
/// above 32°.
///
/// The semi-axes are clamped like every length, `frequency` as in [`geodesic_sphere`].
pub fn ellipsoid(a: f64, b: f64, c: f64, frequency: u32) -> TriMesh {
    let scale = DVec3::new(length(a), length(b), length(c));
    let (unit, triangles) = unit_geodesic(frequency.clamp(1, MAX_GEODESIC_FREQUENCY));
    finish(unit.into_iter().map(|p| p * scale).collect(), triangles)
}

/// The 12 vertices and 20 outward faces of a regular icosahedron on the unit sphere.
fn icosahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v = Vec::with_capacity(12);
    for s in [-1.0, 1.0] {
        for t in [-1.0, 1.0] {
            v.push(DVec3::new(0.0, s, t * phi));
            v.push(DVec3::new(s, t * phi, 0.0));
            v.push(DVec3::new(t * phi, 0.0, s));
        }
    }
    // Faces are the triples of mutually adjacent vertices (edge length 2); deriving them
    // avoids a hand-typed table that could be mis-oriented.
    let adjacent = |i: usize, j: usize| (v[i].distance(v[j]) - 2.0).abs() < 1e-9;
    let mut f = Vec::with_capacity(20);
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if adjacent(i, j) && adjacent(j, k) && adjacent(i, k) {
                    let outward = (v[j] - v[i]).cross(v[k] - v[i]).dot(v[i]) > 0.0;
                    let (a, b, c) = (i as u32, j as u32, k as u32);
                    f.push(if outward { [a, b, c] } else { [a, c, b] });
                }
            }
        }
    }
    debug_assert_eq!(f.len(), 20);
    (v.into_iter().map(DVec3::normalize).collect(), f)
}

/// The geodesic grid of frequency `n` on the unit sphere.
fn unit_geodesic(n: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let (ico, faces) = icosahedron();
    let mut positions = Vec::new();
    let mut triangles = Vec::with_capacity(20 * (n * n) as usize);
    // A grid point is identified by its barycentric weights on the icosahedron's
    // vertices, sorted by vertex, so that faces sharing an edge share its points and
    // compute them identically.
    let mut index: HashMap<[(u32, u32); 3], u32> = HashMap::new();
    let mut point = |weights: [(u32, u32); 3]| -> u32 {
        let mut key = weights.map(|(v, w)| if w == 0 { (u32::MAX, 0) } else { (v, w) });
        key.sort_unstable();
        *index.entry(key).or_insert_with(|| {
            let p = key
                .iter()
                .filter(|&&(_, w)| w > 0)
                .fold(DVec3::ZERO, |acc, &(v, w)| {
                    acc + ico[v as usize] * f64::from(w)
                });
            positions.push(p.normalize());
            (positions.len() - 1) as u32
        })
    };
    for [a, b, c] in faces {
        // Point (i, j) has weight i on b, j on c, the rest on a.
        let mut at = |i: u32, j: u32| point([(a, n - i - j), (b, i), (c, j)]);
        for j in 0..n {
            for i in 0..n - j {
                let (p, q, r) = (at(i, j), at(i + 1, j), at(i, j + 1));
                triangles.push([p, q, r]);
                if i + j + 1 < n {
                    triangles.push([q, at(i + 1, j + 1), r]);
                }
            }
        }
    }
    (positions, triangles)
}
