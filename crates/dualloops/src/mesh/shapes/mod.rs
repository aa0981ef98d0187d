//! Procedural surfaces with known answers, for tests and the demo.
//!
//! Every function here returns a connected, orientable [`TriMesh`] with well-shaped
//! triangles, deterministically (no randomness, no hashing order): closed with outward
//! normals, except the surfaces with boundary at the end of the table (module `open`).
//!
//! | function | surface | genus | construction |
//! | --- | --- | --- | --- |
//! | [`icosphere`], [`geodesic_sphere`] | sphere | 0 | subdivided icosahedron, projected |
//! | [`ellipsoid`] | ellipsoid | 0 | geodesic sphere, scaled per axis |
//! | [`rounded_box`] | box ⊕ ball | 0 | graded cube grid, mapped to the offset surface |
//! | [`sharp_box`] | box | 0 | a regular grid on every face |
//! | [`capped_cylinder`] | capsule (segment ⊕ ball) | 0 | as [`rounded_box`] |
//! | [`extrusion`] of a [`Profile`] | right prism over a polygon with holes | holes | wall grids, refined constrained Delaunay caps |
//! | [`flat_cylinder`] | cylinder with flat caps (polygon prism) | 0 | as [`extrusion`] |
//! | [`l_extrusion`] | L-shaped prism | 0 | as [`extrusion`] |
//! | [`chamfered_box`] | box with one 45° chamfered edge | 0 | as [`extrusion`] |
//! | [`holed_box`] | box with a square through-hole | 1 | as [`extrusion`] |
//! | [`torus`], [`torus_auto`] | torus of revolution | 1 | staggered grid in conformal coordinates |
//! | [`genus2`] | double torus | 2 | Catmull–Clark limit of a voxel cage |
//! | [`demo`], [`RoundedRing`] | rounded rectangular ring | 1 | a rounded rectangle swept along a rounded rectangle |
//!
//! With boundary (χ instead of the genus):
//!
//! | function | surface | χ | construction |
//! | --- | --- | --- | --- |
//! | [`plate`] of a [`Profile`], [`square_plate`] | flat polygon with holes | 1 − holes | refined constrained Delaunay |
//! | [`annulus`] | flat ring | 0 | polar grid |
//! | [`open_cylinder`] | cylinder without caps | 0 | grid |
//! | [`hemisphere`] | half sphere | 1 | disc plate, inverse stereographic projection |
//! | [`holed_torus`] | torus with a square hole | −1 | grid with a block of cells left out |
//!
//! # Parameters
//!
//! None of these functions fails or panics: out-of-range parameters are **clamped**.
//! (The exceptions are [`extrusion`] and [`plate`] of an arbitrary [`Profile`], which
//! return a [`ProfileError`] for an invalid profile; their numeric parameters are
//! clamped too.)
//! Every length is clamped to `[MIN_LENGTH, MAX_LENGTH]` (NaN counts as
//! [`MIN_LENGTH`]); counts and resolutions are clamped to the range each function
//! documents (the upper ends only bound memory). Where a shape needs a relation between
//! its lengths (a rounding radius at most half the box, a torus tube thinner than its
//! ring), the dependent length is clamped too, as documented per function.

mod boxes;
mod extrusion;
mod from_bytes;
mod open;
mod sphere;
mod subdivision;
mod sweep;
mod torus;

pub use boxes::{MAX_BOX_RESOLUTION, capped_cylinder, rounded_box, sharp_box};
pub use extrusion::{
    MAX_EXTRUSION_RESOLUTION, Profile, ProfileError, chamfered_box, extrusion, flat_cylinder,
    holed_box, l_extrusion,
};
pub use from_bytes::tiny_from_bytes;
pub use open::{
    MAX_OPEN_RESOLUTION, annulus, grid_plate, hemisphere, holed_torus, open_cylinder, plate,
    square_plate,
};
pub use sphere::{
    MAX_GEODESIC_FREQUENCY, MAX_ICOSPHERE_SUBDIVISIONS, ellipsoid, geodesic_sphere, icosphere,
};
pub use subdivision::{MAX_GENUS2_RESOLUTION, genus2};
pub use sweep::{MAX_RING_COUNT, RoundedRing, demo, demo_name};
pub use torus::{MAX_TORUS_COUNT, torus, torus_auto};

use glam::DVec3;

use super::build::PolygonSoup;
use super::trimesh::TriMesh;

/// The smallest length any parameter is clamped to.
pub const MIN_LENGTH: f64 = 1e-6;
/// The largest length any parameter is clamped to.
pub const MAX_LENGTH: f64 = 1e6;

/// Clamps a length parameter to `[MIN_LENGTH, MAX_LENGTH]`, NaN to the minimum.
fn length(x: f64) -> f64 {
    if x.is_nan() {
        MIN_LENGTH
    } else {
        x.clamp(MIN_LENGTH, MAX_LENGTH)
    }
}

/// `x` clamped to `[lo, hi]`, NaN to `lo`; `hi` wins if `lo > hi` (never panics).
fn clamp_or_min(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        lo.min(hi)
    } else {
        x.max(lo).min(hi)
    }
}

/// Validates a constructed mesh. The constructions are valid and outward by design (the
/// builder repairs nothing), so a failure here is a bug in this module, not bad input.
fn finish(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> TriMesh {
    match TriMesh::from_soup(PolygonSoup::new(positions, triangles)) {
        Ok((mesh, repairs)) => {
            debug_assert!(repairs.is_empty(), "shape needed repairs: {repairs:?}");
            mesh
        }
        Err(e) => panic!("bug in mesh::shapes: a procedural shape is invalid: {e}"),
    }
}

/// Splits quad `[a, b, c, d]` (counter-clockwise) into two triangles along its shorter
/// diagonal; near-ties (flat regular grids) go by `parity`, which alternates the
/// diagonals like a checkerboard so that grids stay symmetric.
fn split_quad(positions: &[DVec3], q: [u32; 4], parity: bool, out: &mut Vec<[u32; 3]>) {
    let p = q.map(|i| positions[i as usize]);
    let d02 = p[0].distance(p[2]);
    let d13 = p[1].distance(p[3]);
    let use02 = if (d02 - d13).abs() > 1e-9 * (d02 + d13) {
        d02 < d13
    } else {
        parity
    };
    if use02 {
        out.push([q[0], q[1], q[2]]);
        out.push([q[0], q[2], q[3]]);
    } else {
        out.push([q[0], q[1], q[3]]);
        out.push([q[1], q[2], q[3]]);
    }
}
