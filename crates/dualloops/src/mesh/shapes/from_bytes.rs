//! Tiny surfaces made from arbitrary bytes: what the fuzz target `pipeline_tiny`
//! (`fuzz/`) runs the pipeline on, and what its regression tests replay.

use glam::DVec3;

use super::{ellipsoid, geodesic_sphere, icosphere, sharp_box, torus};
use crate::mesh::PolygonSoup;

/// Most triangles of a decoded soup.
const MAX_FACES: usize = 300;

/// The polygon soup that `bytes` stand for, if they are enough for one (it may still be
/// refused by [`crate::TriMesh::from_soup`]). Byte 0 picks the construction:
/// - even: a small built-in closed shape of 12 to 180 triangles (byte 1 picks which),
///   its vertices moved by the following bytes, three signed bytes per vertex, cycling
///   over the vertices, scaled by 2^-(byte 2 % 16) / 127 of the shape's size (from
///   jitter that keeps the shape to moves that fold it);
/// - odd: byte 1 gives a vertex count (4 to 35), then three signed bytes per vertex (a
///   coordinate grid of step 1/16, so that coincident and collinear points are common),
///   then three bytes per triangle (indices modulo the vertex count), at most 300.
pub fn tiny_from_bytes(bytes: &[u8]) -> Option<PolygonSoup> {
    let (&mode, rest) = bytes.split_first()?;
    if mode % 2 == 0 {
        moved_shape(rest)
    } else {
        decoded(rest)
    }
}

fn signed(b: u8) -> f64 {
    f64::from(b as i8)
}

fn moved_shape(bytes: &[u8]) -> Option<PolygonSoup> {
    let (&which, rest) = bytes.split_first()?;
    let (&scale, rest) = rest.split_first().unwrap_or((&0, &[]));
    let mesh = match which % 8 {
        0 => sharp_box(DVec3::new(2.0, 1.0, 0.5), 1),
        1 => icosphere(1.0, 0),
        2 => icosphere(1.0, 1),
        3 => geodesic_sphere(1.0, 3),
        4 => sharp_box(DVec3::ONE, 2),
        5 => torus(1.0, 0.4, 6, 4),
        6 => torus(1.0, 0.3, 8, 6),
        _ => ellipsoid(2.0, 1.0, 0.5, 2),
    };
    let mut positions = mesh.positions().to_vec();
    let amplitude = 0.5f64.powi(i32::from(scale % 16)) / 127.0;
    let n = positions.len();
    for (i, d) in rest.chunks_exact(3).enumerate() {
        positions[i % n] += amplitude * DVec3::new(signed(d[0]), signed(d[1]), signed(d[2]));
    }
    Some(PolygonSoup::new(positions, mesh.triangles().to_vec()))
}

fn decoded(bytes: &[u8]) -> Option<PolygonSoup> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_byte_string_gives_a_soup_within_bounds_or_none() {
        assert!(tiny_from_bytes(&[]).is_none());
        let unmoved = tiny_from_bytes(&[0, 1]).expect("the icosahedron");
        assert_eq!(unmoved.triangles.len(), 20);
        assert_eq!(unmoved.positions, icosphere(1.0, 0).positions());
        let mut state = 0x9e37_79b9_u32;
        for len in 0..200 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    state as u8
                })
                .collect();
            if let Some(soup) = tiny_from_bytes(&bytes) {
                assert!(soup.triangles.len() <= 180.max(MAX_FACES));
                let n = soup.positions.len() as u32;
                assert!(soup.triangles.iter().flatten().all(|&i| i < n));
            }
        }
    }
}
