//! The demo surface: a rounded rectangle swept along a rounded rectangle.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DVec2, DVec3};

use super::{MAX_LENGTH, MIN_LENGTH, clamp_or_min, finish, length, split_quad};
use crate::mesh::TriMesh;

/// The largest vertex count along the path or around the profile of a [`RoundedRing`].
pub const MAX_RING_COUNT: usize = 4096;

/// A rounded rectangular ring: a box with rounded edges and a rounded rectangular
/// through-hole (genus 1), smooth (G1) everywhere.
///
/// It is the sweep of a *profile* (a rounded rectangle in the radial–z plane, centred
/// on the path) along a *path* (a rounded rectangle in the xy plane around the z axis):
/// the points `C(u) + X N(u) + Y ẑ` for `C` on the path, `N` its outward normal and
/// (X, Y) on the profile. So it has flat top, bottom, outer and hole walls, quarter
/// cylinders along the rims and the path's straight parts, and doubly curved patches
/// (convex outside, saddle-shaped inside the hole) at the path's corners. The hole's
/// footprint is the path offset inward by the profile's half width, the outside's the
/// path offset outward.
///
/// Meshed as a tensor grid (path samples × profile samples, straight parts split by
/// length and arcs by angle), cells split along alternating diagonals; mesh edges run
/// along the lines of curvature. On the path's corners the cells narrow towards the
/// hole; their width is matched at the geometric mean of the inner and outer radius.
///
/// Parameters are clamped: every length like every length ([`MIN_LENGTH`]), the path
/// corner radius to at most the smaller path half extent, the profile half width to
/// at most 0.9 × the path corner radius (so the hole's corners stay round), the profile
/// corner radius to `[min half extent / 1000, min half extent]`, and the vertex counts
/// to `MAX_RING_COUNT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundedRing {
    /// Half extents of the path (x, y).
    pub path_half: DVec2,
    /// Corner radius of the path.
    pub path_radius: f64,
    /// Half extents of the profile: half width (radial), half height (z).
    pub profile_half: DVec2,
    /// Corner radius of the profile: the radius of the rims.
    pub profile_radius: f64,
    /// Target edge length.
    pub edge_length: f64,
}

impl RoundedRing {
    /// The [`demo`] surface: outside 4.1 × 3.3 × 0.7, hole 2.3 × 1.5, rims of radius
    /// 0.18; 4 928 triangles.
    pub const DEMO: RoundedRing = RoundedRing {
        path_half: DVec2::new(1.6, 1.2),
        path_radius: 0.9,
        profile_half: DVec2::new(0.45, 0.35),
        profile_radius: 0.18,
        edge_length: 0.1,
    };

    /// The parameters after clamping (see [`RoundedRing`]).
    pub fn clamped(&self) -> RoundedRing {
        let path_half = DVec2::new(length(self.path_half.x), length(self.path_half.y));
        let path_radius = clamp_or_min(self.path_radius, MIN_LENGTH, path_half.min_element());
        let w = clamp_or_min(self.profile_half.x, MIN_LENGTH, 0.9 * path_radius);
        let t = length(self.profile_half.y);
        let small = w.min(t);
        let profile_radius = clamp_or_min(self.profile_radius, 1e-3 * small, small);
        // Bound the vertex counts by bounding the edge length from below.
        let extent = (path_half + DVec2::splat(w)).max_element().max(t);
        let edge_length = clamp_or_min(
            self.edge_length,
            8.0 * extent / MAX_RING_COUNT as f64,
            MAX_LENGTH,
        );
        RoundedRing {
            path_half,
            path_radius,
            profile_half: DVec2::new(w, t),
            profile_radius,
            edge_length,
        }
    }

    /// The length of the path (of the clamped parameters).
    pub fn path_length(&self) -> f64 {
        let c = self.clamped();
        rounded_rect_perimeter(c.path_half, c.path_radius)
    }

    /// The exact area of the smooth surface: path length × profile perimeter (Pappus;
    /// the profile is symmetric about the path).
    pub fn area(&self) -> f64 {
        let c = self.clamped();
        self.path_length() * rounded_rect_perimeter(c.profile_half, c.profile_radius)
    }

    /// The exact enclosed volume: path length × profile area.
    pub fn volume(&self) -> f64 {
        let c = self.clamped();
        let (h, r) = (c.profile_half, c.profile_radius);
        self.path_length() * (4.0 * h.x * h.y - (4.0 - PI) * r * r)
    }

    /// The triangle mesh.
    pub fn mesh(&self) -> TriMesh {
        let c = self.clamped();
        let e = c.edge_length;
        let w = c.profile_half.x;
        // Path corners: cells are (ρ + X)/ρ times as wide at profile offset X; matching
        // the width at the geometric mean radius √(ρ² − w²) balances the narrowest (at
        // the hole) and the widest (outside) cells.
        let rho = c.path_radius;
        let mean_radius = (rho * rho - w * w).sqrt();
        let path = sample_rounded_rect(
            c.path_half,
            rho,
            |len| len / e,
            |angle| angle * mean_radius / e,
        );
        let profile = sample_rounded_rect(
            c.profile_half,
            c.profile_radius,
            |len| len / e,
            |angle| angle * c.profile_radius / e,
        );
        let (nu, nv) = (path.len(), profile.len());
        let mut positions = Vec::with_capacity(nu * nv);
        for &(point, normal) in &path {
            for &(q, _) in &profile {
                let n = DVec3::new(normal.x, normal.y, 0.0);
                positions.push(DVec3::new(point.x, point.y, 0.0) + q.x * n + DVec3::Z * q.y);
            }
        }
        let at = |i: usize, k: usize| ((i % nu) * nv + k % nv) as u32;
        let mut triangles = Vec::with_capacity(2 * nu * nv);
        for i in 0..nu {
            for k in 0..nv {
                // (path, profile) increasing is counter-clockwise seen from outside.
                let q = [at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k + 1)];
                split_quad(&positions, q, (i + k) % 2 == 0, &mut triangles);
            }
        }
        finish(positions, triangles)
    }
}

/// The built-in demo surface used when `dualloops` runs without an input file:
/// [`RoundedRing::DEMO`], a rounded box with a rounded through-hole (genus 1, 4 928
/// triangles, minimum angle 27°, edge lengths within a factor 3.6). Deterministic.
pub fn demo() -> TriMesh {
    RoundedRing::DEMO.mesh()
}

/// A one-line description of [`demo`].
pub fn demo_name() -> &'static str {
    "demo: rounded rectangular ring (a rounded box with a rounded through-hole, genus 1)"
}

/// The perimeter of a rounded rectangle.
fn rounded_rect_perimeter(half: DVec2, radius: f64) -> f64 {
    4.0 * (half.x - radius) + 4.0 * (half.y - radius) + 2.0 * PI * radius
}

/// Samples the rounded rectangle with half extents `half` and corner `radius`,
/// counter-clockwise from its lower right, as (point, outward normal) pairs. A straight
/// side of length `len` gets `line_count(len)` segments (rounded, at least 1; none if
/// it has no length), a quarter arc `arc_count(π/2)` (rounded, at least 1).
fn sample_rounded_rect(
    half: DVec2,
    radius: f64,
    line_count: impl Fn(f64) -> f64,
    arc_count: impl Fn(f64) -> f64,
) -> Vec<(DVec2, DVec2)> {
    let count = |x: f64| (x.round().max(1.0) as usize).min(MAX_RING_COUNT / 8);
    let inner = half - DVec2::splat(radius);
    let mut out = Vec::new();
    // The four corners' centres, counter-clockwise from the upper right, each preceded
    // by the side leading up to it.
    let corners = [
        DVec2::new(inner.x, inner.y),
        DVec2::new(-inner.x, inner.y),
        DVec2::new(-inner.x, -inner.y),
        DVec2::new(inner.x, -inner.y),
    ];
    for (c, &centre) in corners.iter().enumerate() {
        let start_angle = FRAC_PI_2 * c as f64;
        // The side ends where the arc starts, and starts where the previous arc ends.
        let prev = corners[(c + 3) % 4];
        let normal = DVec2::from_angle(start_angle);
        let (from, to) = (prev + radius * normal, centre + radius * normal);
        let len = from.distance(to);
        if len > 1e-12 * radius.max(len) {
            let n = count(line_count(len));
            out.extend((0..n).map(|k| (from.lerp(to, k as f64 / n as f64), normal)));
        }
        let n = count(arc_count(FRAC_PI_2));
        out.extend((0..n).map(|k| {
            let normal = DVec2::from_angle(start_angle + FRAC_PI_2 * k as f64 / n as f64);
            (centre + radius * normal, normal)
        }));
    }
    out
}
