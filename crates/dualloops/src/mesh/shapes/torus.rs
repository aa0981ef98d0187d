//! Tori of revolution.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use super::{clamp_or_min, finish, length};
use crate::mesh::TriMesh;

/// The largest vertex count around either circle of a torus.
pub const MAX_TORUS_COUNT: usize = 2048;

/// The torus of revolution around the z axis with ring radius `major_radius` (R) and
/// tube radius `minor_radius` (r): the points
/// ((R + r cos v) cos u, (R + r cos v) sin u, r sin v). Area 4π²Rr, volume 2π²Rr².
///
/// A grid of `n_major` vertices around the z axis times `n_minor` rings around the
/// tube, 2 · `n_major` · `n_minor` triangles. The rings are spaced evenly in the
/// torus's conformal coordinate (not in v), so the grid is locally a scaled copy of
/// one grid everywhere, denser on the inside where the torus is smaller; every other
/// ring is turned by half a step, so each cell is a pair of near-equilateral triangles
/// when the counts fit the radii (`torus_auto` picks them; minimum angle about 55°).
///
/// `n_major` is clamped to `3..=MAX_TORUS_COUNT`, `n_minor` rounded up to even (the
/// staggering alternates) and clamped to `4..=MAX_TORUS_COUNT`. R is clamped like
/// every length, r to `[R / 10⁴, 0.9 R]`.
pub fn torus(major_radius: f64, minor_radius: f64, n_major: usize, n_minor: usize) -> TriMesh {
    let (big, small) = radii(major_radius, minor_radius);
    let n_major = n_major.clamp(3, MAX_TORUS_COUNT);
    let n_minor = (n_minor + n_minor % 2).clamp(4, MAX_TORUS_COUNT);
    // The conformal coordinate s(v) = ∫ r / (R + r cos v) dv has total length
    // 2π r / √(R² − r²) and inverse v = 2 atan(k tan(α)), k = √((R + r)/(R − r)),
    // α = s √(R² − r²) / (2r); atan2 keeps the branch right up to v = ±π.
    let k = ((big + small) / (big - small)).sqrt();
    let mut positions = Vec::with_capacity(n_major * n_minor);
    for j in 0..n_minor {
        // α runs evenly over [−π/2, π/2): v from −π, through the outer equator at 0.
        let alpha = -PI / 2.0 + PI * j as f64 / n_minor as f64;
        let v = 2.0 * (k * alpha.sin()).atan2(alpha.cos());
        let offset = 0.5 * (j % 2) as f64;
        for i in 0..n_major {
            let u = TAU * (i as f64 + offset) / n_major as f64;
            let ring = big + small * v.cos();
            positions.push(DVec3::new(ring * u.cos(), ring * u.sin(), small * v.sin()));
        }
    }
    let at = |i: usize, j: usize| ((j % n_minor) * n_major + i % n_major) as u32;
    let mut triangles = Vec::with_capacity(2 * n_major * n_minor);
    for j in 0..n_minor {
        for i in 0..n_major {
            // (u, v) increasing is counter-clockwise seen from outside.
            if j % 2 == 0 {
                // The upper ring is half a step ahead.
                triangles.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
                triangles.push([at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)]);
            } else {
                // The upper ring is half a step behind.
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            }
        }
    }
    finish(positions, triangles)
}

/// A [`torus`] with the vertex counts chosen for near-equilateral triangles of about
/// `target_edge_length` (exactly that length where the surface's conformal scale is
/// the geometric mean √(R² − r²) of its extremes; the inside is finer, the outside
/// coarser, by the factors √((R ∓ r)/(R ± r))).
///
/// The radii are clamped as in [`torus`]; the edge length like every length, and the
/// resulting counts as in [`torus`].
pub fn torus_auto(major_radius: f64, minor_radius: f64, target_edge_length: f64) -> TriMesh {
    let (big, small) = radii(major_radius, minor_radius);
    let (n_major, n_minor) = torus_counts(big, small, length(target_edge_length));
    torus(big, small, n_major, n_minor)
}

/// The counts [`torus_auto`] uses for radii `big`, `small` (already clamped).
fn torus_counts(big: f64, small: f64, edge: f64) -> (usize, usize) {
    let root = (big * big - small * small).sqrt();
    let n_major = (TAU * root / edge)
        .round()
        .clamp(3.0, MAX_TORUS_COUNT as f64);
    // Rings a triangle height apart: (√3/2) · 2π/n_major in the conformal coordinate,
    // whose total length is 2π r / √(R² − r²).
    let step = 3f64.sqrt() / 2.0 * TAU / n_major;
    let n_minor = (TAU * small / root / step / 2.0)
        .round()
        .clamp(2.0, MAX_TORUS_COUNT as f64 / 2.0);
    (n_major as usize, 2 * n_minor as usize)
}

/// Clamped radii (R, r).
fn radii(major: f64, minor: f64) -> (f64, f64) {
    let big = length(major);
    (big, clamp_or_min(minor, 1e-4 * big, 0.9 * big))
}
