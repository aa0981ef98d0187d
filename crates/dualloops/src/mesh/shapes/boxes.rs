//! Boxes (sharp and rounded) and capsules, all from a grid on the faces of a cube.
//!
//! The three shapes share one construction: a rectilinear lattice with coordinates
//! `xs × ys × zs`, whose boundary quads are mapped by a point function and split into
//! triangles. Lattice points are identified by their integer indices, so the faces
//! share their boundary points exactly.

use std::collections::HashMap;
use std::f64::consts::FRAC_PI_4;

use glam::DVec3;

use super::{clamp_or_min, finish, length, split_quad};
use crate::mesh::TriMesh;

/// The largest box resolution (about 6 · 2 · 1024² triangles for a cube).
pub const MAX_BOX_RESOLUTION: u32 = 1024;

/// The box `[-size/2, size/2]` with sharp 90° edges. Every face is a grid of
/// near-square cells, split along alternating diagonals (right isosceles triangles
/// when the cells are square; minimum angle 45° for a cube, at least 33° for any box
/// whose sides are all at least a cell long).
///
/// `resolution` is the number of grid cells along the longest side, clamped to
/// `1..=MAX_BOX_RESOLUTION`; the other sides get `max(1, round(side / cell))` cells.
/// The 12 box edges are chains of mesh edges, the only edges with a non-zero dihedral
/// angle, and every vertex lies exactly on its face's plane. Sides are clamped like
/// every length and to at least 1/1000 of the longest.
pub fn sharp_box(size: DVec3, resolution: u32) -> TriMesh {
    let half = clamp_size(size) / 2.0;
    let cell = 2.0 * half.max_element() / f64::from(resolution.clamp(1, MAX_BOX_RESOLUTION));
    let axis = |h: f64| {
        let n = ((2.0 * h / cell).round() as usize).max(1);
        // Both ends exactly ±h, so the faces are exactly planar.
        let mut c: Vec<f64> = (0..=n)
            .map(|k| -h + 2.0 * h * k as f64 / n as f64)
            .collect();
        c[n] = h;
        c
    };
    let (positions, triangles) = lattice_surface([axis(half.x), axis(half.y), axis(half.z)], |p| p);
    finish(positions, triangles)
}

/// The box `[-size/2, size/2]` with edges and corners rounded by `radius`: the
/// Minkowski sum of the inner box `[-size/2 + radius, size/2 - radius]` and a ball of
/// `radius`. It is smooth (G1): flat faces, quarter-cylinders along the edges, sphere
/// octants at the corners (where a cross field has its 8 singularities).
///
/// Construction: a cube grid, graded along each axis so that the flat part is split
/// evenly by length and the rounded part evenly by angle (a `tan` spacing), and every
/// grid point `p` mapped to `c + radius · (p − c)/|p − c|` with `c` the closest point
/// of the inner box. Triangles on the flat and on the rounded parts have about the same
/// size: minimum angle about 30° at coarse resolutions, 35° at fine ones, for sensible
/// parameters.
///
/// `resolution` is about the number of edges along the longest side (clamped to
/// `1..=MAX_BOX_RESOLUTION`); the rounded parts' segments are at most that long, and
/// each quarter-circle gets at least 2. Sides are
/// clamped like every length and to at least 1/1000 of the longest, `radius` to
/// `[longest side / 10⁶, shortest side / 2]`. A flat part narrower than 10⁻⁹ of an edge
/// is treated as absent (the surface moves by less than that), a flat part much
/// narrower than an edge gives thin triangles.
///
/// Analytic values for inner box sides a, b, c: area 2(ab + bc + ca) + 2πr(a + b + c)
/// + 4πr², volume abc + 2r(ab + bc + ca) + πr²(a + b + c) + 4/3 πr³.
pub fn rounded_box(size: DVec3, radius: f64, resolution: u32) -> TriMesh {
    let half = clamp_size(size) / 2.0;
    let r = clamp_or_min(radius, 1e-6 * half.max_element(), half.min_element());
    // The surface length across the longest side, flat part plus two quarter-circles.
    let longest = 2.0 * (half.max_element() - r) + std::f64::consts::PI * r;
    let edge = longest / f64::from(resolution.clamp(1, MAX_BOX_RESOLUTION));
    offset_box(half, r, edge)
}

/// A capsule around the z axis: the points within `radius` of the segment from
/// `(0, 0, -height/2)` to `(0, 0, height/2)`, i.e. an exact cylinder of `radius` for
/// |z| ≤ `height`/2 with a hemisphere on each end. Its total length is
/// `height + 2 radius`; area 2πrh + 4πr², volume πr²h + 4/3 πr³.
///
/// Built as a [`rounded_box`] whose inner box is the segment, so every vertex with
/// |z| ≤ `height`/2 lies at exactly `radius` from the z axis (to rounding), and the
/// middle part's mesh edges run along the axis and around it. A cross field on it is
/// aligned with the axis on the cylinder and has its 8 singularities on the caps.
///
/// `resolution` is the number of segments around the circumference, rounded to a
/// multiple of 8 and clamped to `8..=MAX_BOX_RESOLUTION`; the middle part gets rings
/// about an edge length apart, at most `MAX_BOX_RESOLUTION` segments (so a very long
/// thin capsule gets long cells). The lengths are clamped like every length; `height`
/// may also be 0 (a sphere).
pub fn capped_cylinder(radius: f64, height: f64, resolution: u32) -> TriMesh {
    let r = length(radius);
    let h = if height == 0.0 { 0.0 } else { length(height) };
    let around = (resolution.clamp(8, MAX_BOX_RESOLUTION) as f64 / 8.0)
        .round()
        .max(1.0)
        * 8.0;
    let edge = 2.0 * std::f64::consts::PI * r / around;
    offset_box(DVec3::new(r, r, h / 2.0 + r), r, edge)
}

/// Clamps box sides: lengths in range, none thinner than 1/1000 of the longest.
fn clamp_size(size: DVec3) -> DVec3 {
    let s = DVec3::new(length(size.x), length(size.y), length(size.z));
    s.max(DVec3::splat(1e-3 * s.max_element()))
}

/// The offset surface at distance `r` of the box `[-(half - r), half - r]`, with edges
/// of about `edge`.
fn offset_box(half: DVec3, r: f64, edge: f64) -> TriMesh {
    // A flat part this small is treated as absent (rather than meshed as a zero-area
    // strip); the surface moves by less than this.
    let tiny = 1e-9 * edge;
    let inner = (half - DVec3::splat(r)).max(DVec3::ZERO);
    let inner = DVec3::select(inner.cmplt(DVec3::splat(tiny)), DVec3::ZERO, inner);
    // Segments per eighth of a circle (each cube face carries half of a quarter-circle).
    let most = MAX_BOX_RESOLUTION as usize;
    // Rounded up (not to nearest): coarse roundings are where curvature is estimated.
    let m = ((FRAC_PI_4 * r / edge - 1e-9).ceil() as usize).clamp(1, most / 8);
    let axis = |h: f64| {
        // Rounded part: angles evenly spaced from 45° down to 0, where p − c makes the
        // angle atan((p − h)/r) with the face normal; then the flat part; then mirrored.
        let mut c: Vec<f64> = (0..=m)
            .map(|k| -h - r * (FRAC_PI_4 * (m - k) as f64 / m as f64).tan())
            .collect();
        c[0] = -h - r; // tan(π/4) is not exactly 1
        if h > 0.0 {
            let n = ((2.0 * h / edge).round() as usize).clamp(1, most);
            c.extend((1..n).map(|k| -h + 2.0 * h * k as f64 / n as f64));
            c.push(h);
        }
        // Mirror the rounded part (for h = 0 its end, the centre 0, is not repeated).
        for k in (0..m).rev() {
            let v = -c[k];
            c.push(v);
        }
        c
    };
    let map = |p: DVec3| {
        let c = p.clamp(-inner, inner);
        let d = p - c;
        c + d * (r / d.length())
    };
    let (positions, triangles) =
        lattice_surface([axis(inner.x), axis(inner.y), axis(inner.z)], map);
    finish(positions, triangles)
}

/// The boundary of the lattice `coords[0] × coords[1] × coords[2]`, each vertex
/// mapped by `map`, quads split by [`split_quad`]; outward for an outward `map`.
fn lattice_surface(
    coords: [Vec<f64>; 3],
    map: impl Fn(DVec3) -> DVec3,
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let n = coords.clone().map(|c| c.len() - 1);
    let mut positions = Vec::new();
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertex = |ijk: [usize; 3]| -> u32 {
        *index.entry(ijk).or_insert_with(|| {
            let p = DVec3::new(coords[0][ijk[0]], coords[1][ijk[1]], coords[2][ijk[2]]);
            positions.push(map(p));
            (positions.len() - 1) as u32
        })
    };
    let mut quads = Vec::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0, n[a]] {
            for jc in 0..n[c] {
                for jb in 0..n[b] {
                    let mut at = |db: usize, dc: usize| {
                        let mut ijk = [0; 3];
                        ijk[a] = side;
                        ijk[b] = jb + db;
                        ijk[c] = jc + dc;
                        vertex(ijk)
                    };
                    // Counter-clockwise in (b, c) faces +a, so the max side keeps this
                    // order and the min side reverses it.
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
                    let q = if side == 0 {
                        [q[0], q[3], q[2], q[1]]
                    } else {
                        q
                    };
                    quads.push((q, (jb + jc) % 2 == 0));
                }
            }
        }
    }
    let mut triangles = Vec::with_capacity(2 * quads.len());
    for (q, parity) in quads {
        split_quad(&positions, q, parity, &mut triangles);
    }
    (positions, triangles)
}
