//! Surfaces with boundary: flat plates over a [`Profile`], the flat annulus, the open
//! cylinder, the hemisphere, and the torus with a hole cut out. Their answers are known
//! from Gauss–Bonnet and Poincaré–Hopf with boundary (see [`crate::field`]): χ = 1 for a
//! plate without holes and for the hemisphere, 0 for the annulus and the cylinder, −1
//! for the holed torus.

use std::f64::consts::TAU;

use glam::{DVec2, DVec3};

use super::extrusion::{cap_triangulation, checked_loops, split_loops};
use super::{MAX_EXTRUSION_RESOLUTION, Profile, ProfileError, clamp_or_min, finish, length};
use super::{split_quad, torus::MAX_TORUS_COUNT};
use crate::mesh::TriMesh;
use crate::mesh::build::PolygonSoup;

/// The largest count around or along the grids of [`annulus`], [`open_cylinder`],
/// [`hemisphere`] and [`holed_torus`].
pub const MAX_OPEN_RESOLUTION: u32 = 1024;

/// The flat plate over `profile` in the plane z = 0, normal +z: one boundary loop per
/// profile loop, χ = 1 − holes. Every profile edge is split into
/// `max(1, round(length / edge))` equal segments (the corners stay vertices, the other
/// boundary points lie exactly on their edge), and the inside is a constrained Delaunay
/// triangulation refined to no angle below 30° where the segments allow and to
/// triangles of about an equilateral one of side `edge`, without splitting the
/// boundary segments (as the caps of [`extrusion`](super::extrusion)).
///
/// `edge` is clamped to `[d / MAX_EXTRUSION_RESOLUTION, d]` with `d` the profile's size
/// (the longer side of its bounding box; NaN counts as `d`). An invalid profile (see
/// [`Profile`]) is an error, never a panic.
pub fn plate(profile: &Profile, edge: f64) -> Result<TriMesh, ProfileError> {
    let (loops, extent) = checked_loops(profile)?;
    let edge = if edge.is_nan() {
        extent
    } else {
        edge.clamp(extent / f64::from(MAX_EXTRUSION_RESOLUTION), extent)
    };
    let boundary = split_loops(&loops, edge);
    let (interior, triangles) = cap_triangulation(&boundary, edge)?;
    let positions: Vec<DVec3> = boundary
        .iter()
        .flatten()
        .chain(&interior)
        .map(|p| p.extend(0.0))
        .collect();
    let holes = profile.holes.len();
    match TriMesh::from_soup(PolygonSoup::new(positions, triangles)) {
        Ok((mesh, repairs))
            if repairs.is_empty()
                && mesh.components().count == 1
                && mesh.boundary_loops().len() == 1 + holes
                && mesh.euler_characteristic() == 1 - holes as i64 =>
        {
            Ok(mesh)
        }
        _ => Err(ProfileError::Triangulation),
    }
}

/// The flat square `[-size/2, size/2]²` in z = 0 as a [`plate`] with `resolution`
/// segments per side (clamped to `1..=MAX_EXTRUSION_RESOLUTION`): four corners of 90°.
/// `size` is clamped like every length.
pub fn square_plate(size: f64, resolution: u32) -> TriMesh {
    let h = length(size) / 2.0;
    let n = resolution.clamp(1, MAX_EXTRUSION_RESOLUTION);
    let outer = vec![
        DVec2::new(-h, -h),
        DVec2::new(h, -h),
        DVec2::new(h, h),
        DVec2::new(-h, h),
    ];
    match plate(&Profile::new(outer, vec![]), 2.0 * h / f64::from(n)) {
        Ok(mesh) => mesh,
        Err(e) => panic!("bug in mesh::shapes: the square plate is invalid: {e}"),
    }
}

/// The unit square `[0, 1]²` in z = 0, normal +z, as a regular grid of `cells` × `cells`
/// squares, each split along the diagonal from its lower left to its upper right
/// corner: vertex (i, j), at (i, j) / `cells`, is number j (`cells` + 1) + i, so that
/// rows, columns and diagonals of vertices are edge paths. `cells` is clamped to
/// `1..=MAX_OPEN_RESOLUTION`.
pub fn grid_plate(cells: u32) -> TriMesh {
    let n = cells.clamp(1, MAX_OPEN_RESOLUTION);
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(DVec3::new(f64::from(i), f64::from(j), 0.0) / f64::from(n));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    finish(positions, triangles)
}

/// The flat annulus between the circles of radius `inner` and `outer` around the origin
/// in z = 0, normal +z: a polar grid of `segments` vertices around (a vertex on the +x
/// axis) and rings about a segment apart, each cell split along its shorter diagonal.
/// Its two boundary loops are regular polygons (turning 360°/`segments` at every
/// vertex, no corner); χ = 0.
///
/// `segments` is clamped to `8..=MAX_OPEN_RESOLUTION`, the ring count to
/// `1..=MAX_OPEN_RESOLUTION`. `outer` is clamped like every length, `inner` to
/// `[outer / 1000, 0.999 outer]`.
pub fn annulus(inner: f64, outer: f64, segments: u32) -> TriMesh {
    let big = length(outer);
    let small = clamp_or_min(inner, 1e-3 * big, 0.999 * big);
    let n = segments.clamp(8, MAX_OPEN_RESOLUTION) as usize;
    let mid = 0.5 * (big + small);
    let rings = (((big - small) / (TAU * mid / n as f64)).round() as usize)
        .clamp(1, MAX_OPEN_RESOLUTION as usize);
    let mut positions = Vec::with_capacity(n * (rings + 1));
    for j in 0..=rings {
        let r = small + (big - small) * j as f64 / rings as f64;
        for k in 0..n {
            let a = TAU * k as f64 / n as f64;
            positions.push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
        }
    }
    let at = |k: usize, j: usize| (j * n + k % n) as u32;
    let mut triangles = Vec::with_capacity(2 * n * rings);
    for j in 0..rings {
        for k in 0..n {
            // Outwards, then counter-clockwise around: counter-clockwise seen from +z.
            let q = [at(k, j), at(k, j + 1), at(k + 1, j + 1), at(k + 1, j)];
            split_quad(&positions, q, (j + k) % 2 == 0, &mut triangles);
        }
    }
    finish(positions, triangles)
}

/// The open cylinder of `radius` around the z axis from z = −`height`/2 to `height`/2,
/// without caps, normals outward: a grid of `segments` vertices around (a vertex on the
/// +x axis) and rows about a segment apart. Two boundary loops (the rims, regular
/// polygons, geodesic: no turning on the surface), no curvature; χ = 0.
///
/// `segments` is clamped to `8..=MAX_OPEN_RESOLUTION`, the row count to
/// `1..=MAX_OPEN_RESOLUTION`; `radius` and `height` are clamped like every length.
pub fn open_cylinder(radius: f64, height: f64, segments: u32) -> TriMesh {
    let r = length(radius);
    let h = length(height);
    let n = segments.clamp(8, MAX_OPEN_RESOLUTION) as usize;
    let side = TAU * r / n as f64;
    let rows = ((h / side).round() as usize).clamp(1, MAX_OPEN_RESOLUTION as usize);
    let mut positions = Vec::with_capacity(n * (rows + 1));
    for j in 0..=rows {
        let z = -h / 2.0 + h * j as f64 / rows as f64;
        for k in 0..n {
            let a = TAU * k as f64 / n as f64;
            positions.push(DVec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let at = |k: usize, j: usize| (j * n + k % n) as u32;
    let mut triangles = Vec::with_capacity(2 * n * rows);
    for j in 0..rows {
        for k in 0..n {
            // Around, then up: counter-clockwise seen from outside.
            let q = [at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1)];
            split_quad(&positions, q, (j + k) % 2 == 0, &mut triangles);
        }
    }
    finish(positions, triangles)
}

/// The upper hemisphere of `radius` around the origin (z ≥ 0), normals outward, its
/// rim the regular polygon of `resolution` vertices on the equator (z = 0 exactly, a
/// vertex on the +x axis). χ = 1; the rim is geodesic up to the polygon's chords, so
/// the interior's curvature, about 2π, asks for index +1 inside.
///
/// The construction: a [`plate`] over the unit `resolution`-gon with edges as long as
/// its sides, mapped onto the sphere by the inverse stereographic projection from the
/// south pole (conformal, so the triangles keep their shapes; they are about twice as
/// large at the pole as at the rim). `resolution` is clamped to
/// `8..=MAX_OPEN_RESOLUTION`, `radius` like every length.
pub fn hemisphere(radius: f64, resolution: u32) -> TriMesh {
    let r = length(radius);
    let n = resolution.clamp(8, MAX_OPEN_RESOLUTION);
    let outer: Vec<DVec2> = (0..n)
        .map(|k| {
            let a = TAU * f64::from(k) / f64::from(n);
            DVec2::new(a.cos(), a.sin())
        })
        .collect();
    let side = 2.0 * (std::f64::consts::PI / f64::from(n)).sin();
    let disc = match plate(&Profile::new(outer, vec![]), side) {
        Ok(mesh) => mesh,
        Err(e) => panic!("bug in mesh::shapes: the hemisphere's disc is invalid: {e}"),
    };
    let on_rim: Vec<bool> = (0..disc.n_vertices() as u32)
        .map(|v| disc.is_boundary_vertex(v))
        .collect();
    let (positions, triangles) = disc.into_parts();
    let positions = positions
        .into_iter()
        .zip(on_rim)
        .map(|(p, rim)| {
            let rho = p.truncate().length();
            let dir = if rho > 0.0 {
                p.truncate() / rho
            } else {
                DVec2::X
            };
            if rim {
                // Exactly on the equator, whatever the rounding of the polygon.
                return (dir * r).extend(0.0);
            }
            // Polar angle φ = 2 atan ρ: the unit circle goes to the equator.
            let phi = 2.0 * rho.atan();
            (dir * (r * phi.sin())).extend(r * phi.cos())
        })
        .collect();
    finish(positions, triangles)
}

/// The torus of revolution of [`torus`](super::torus) (ring radius `major_radius` R,
/// tube radius `minor_radius` r, around the z axis) with a rectangular hole cut out on
/// its outer equator: χ = −1, one boundary loop with four corners of 270° (turning
/// −90°, index −¼ each, which is the whole −1: no singularity is needed inside).
///
/// A grid of `n_major` vertices around the z axis times rings around the tube evenly in
/// v (as many as keep the cells near square on the outer equator, at least 4), each
/// cell split along its shorter diagonal; the hole is the block of `max(1, n_major / 8)`
/// cells along u from u = 0 times as many cells along v as make it near square (at
/// most half the tube), centred on v = 0. `n_major` is clamped to
/// `8..=MAX_OPEN_RESOLUTION`; R is clamped like every length, r to `[R / 100, 0.9 R]`.
pub fn holed_torus(major_radius: f64, minor_radius: f64, n_major: u32) -> TriMesh {
    let big = length(major_radius);
    let small = clamp_or_min(minor_radius, 1e-2 * big, 0.9 * big);
    let nu = n_major.clamp(8, MAX_OPEN_RESOLUTION) as usize;
    // Cells near square on the outer equator: (R + r) du ≈ r dv.
    let nv = ((TAU * small / (TAU * (big + small) / nu as f64)).round() as usize)
        .clamp(4, MAX_TORUS_COUNT.min(MAX_OPEN_RESOLUTION as usize));
    let mut positions = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        let v = TAU * j as f64 / nv as f64;
        for i in 0..nu {
            let u = TAU * i as f64 / nu as f64;
            let ring = big + small * v.cos();
            positions.push(DVec3::new(ring * u.cos(), ring * u.sin(), small * v.sin()));
        }
    }
    let hole_u = (nu / 8).max(1);
    // The same length along v, at least one cell, at most half the tube.
    let cell_u = TAU * (big + small) / nu as f64;
    let cell_v = TAU * small / nv as f64;
    let hole_v = ((hole_u as f64 * cell_u / cell_v).round() as usize).clamp(1, nv / 2);
    let in_hole = |i: usize, j: usize| {
        // Cells j in [nv − hole_v / 2, nv) ∪ [0, hole_v − hole_v / 2): centred on v = 0.
        let jj = (j + hole_v / 2) % nv;
        i < hole_u && jj < hole_v
    };
    let at = |i: usize, j: usize| ((j % nv) * nu + i % nu) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            if in_hole(i, j) {
                continue;
            }
            // (u, v) increasing is counter-clockwise seen from outside.
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            split_quad(&positions, q, (i + j) % 2 == 0, &mut triangles);
        }
    }
    let (positions, triangles) = used_only(positions, triangles);
    finish(positions, triangles)
}

/// The vertices some triangle uses, renumbered in order (a hole cut out of a grid
/// leaves the vertices inside it unused).
fn used_only(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut index = vec![u32::MAX; positions.len()];
    for t in &triangles {
        for &v in t {
            index[v as usize] = 0;
        }
    }
    let mut kept = Vec::with_capacity(positions.len());
    for (i, p) in positions.into_iter().enumerate() {
        if index[i] == 0 {
            index[i] = kept.len() as u32;
            kept.push(p);
        }
    }
    let triangles = triangles
        .into_iter()
        .map(|t| t.map(|v| index[v as usize]))
        .collect();
    (kept, triangles)
}
