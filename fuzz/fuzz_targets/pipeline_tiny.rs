//! The whole pipeline, `dualloops::layout` with the default options, on tiny meshes
//! (at most a few hundred faces) built from the fuzz bytes. It must return `Ok` or
//! `Err`, never panic; a mesh the validation refuses is fine (nothing else runs).
//!
//! Byte 0 picks the construction:
//! - even: a small built-in closed shape (byte 1 picks which), its vertices moved by
//!   the following bytes, three signed bytes per vertex, cycling over the vertices,
//!   scaled by 2^-(byte 2 % 16) of the shape's size (so from tiny jitter that keeps the
//!   shape to moves that fold it);
//! - odd: a vertex list and a face list decoded from the bytes: byte 1 gives the vertex
//!   count (4 to 35), then three signed bytes per vertex (a coordinate grid of step
//!   1/16, so coincident and collinear points are common), then three bytes per face
//!   (indices modulo the vertex count), at most 300 faces.
#![no_main]

use dualloops::mesh::{PolygonSoup, shapes};
use dualloops::{DVec3, Options, TriMesh, layout};
use libfuzzer_sys::fuzz_target;

const MAX_FACES: usize = 300;

/// The built-in shape `which` (between 12 and 180 faces).
fn base_shape(which: u8) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mesh = match which % 8 {
        0 => shapes::sharp_box(DVec3::new(2.0, 1.0, 0.5), 1),
        1 => shapes::icosphere(1.0, 0),
        2 => shapes::icosphere(1.0, 1),
        3 => shapes::geodesic_sphere(1.0, 3),
        4 => shapes::sharp_box(DVec3::ONE, 2),
        5 => shapes::torus(1.0, 0.4, 6, 4),
        6 => shapes::torus(1.0, 0.3, 8, 6),
        _ => shapes::ellipsoid(2.0, 1.0, 0.5, 2),
    };
    (mesh.positions().to_vec(), mesh.triangles().to_vec())
}

fn signed(b: u8) -> f64 {
    f64::from(b as i8)
}

fn perturbed_shape(bytes: &[u8]) -> Option<PolygonSoup> {
    let (&which, rest) = bytes.split_first()?;
    let (&scale, rest) = rest.split_first().unwrap_or((&0, &[]));
    let (mut positions, faces) = base_shape(which);
    let amplitude = 0.5f64.powi(i32::from(scale % 16)) / 127.0;
    let n = positions.len();
    for (i, d) in rest.chunks_exact(3).enumerate() {
        let delta = DVec3::new(signed(d[0]), signed(d[1]), signed(d[2]));
        positions[i % n] += amplitude * delta;
    }
    Some(PolygonSoup::new(positions, faces))
}

fn decoded_soup(bytes: &[u8]) -> Option<PolygonSoup> {
    let (&count, rest) = bytes.split_first()?;
    let n = 4 + usize::from(count % 32);
    if rest.len() < 3 * n {
        return None;
    }
    let (coordinates, rest) = rest.split_at(3 * n);
    let positions = coordinates
        .chunks_exact(3)
        .map(|c| DVec3::new(signed(c[0]), signed(c[1]), signed(c[2])) / 16.0)
        .collect();
    let faces = rest
        .chunks_exact(3)
        .take(MAX_FACES)
        .map(|f| [f[0], f[1], f[2]].map(|i| u32::from(i) % n as u32))
        .collect();
    Some(PolygonSoup::new(positions, faces))
}

fuzz_target!(|bytes: &[u8]| {
    let Some((&mode, rest)) = bytes.split_first() else {
        return;
    };
    let soup = if mode % 2 == 0 {
        perturbed_shape(rest)
    } else {
        decoded_soup(rest)
    };
    let Some(soup) = soup else {
        return;
    };
    let Ok((mesh, _repairs)) = TriMesh::from_soup(soup) else {
        return;
    };
    let _ = layout(&mesh, &Options::default());
});
