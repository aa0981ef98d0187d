//! The genus-2 surface: Catmull–Clark subdivision of a voxel cage.

use std::collections::HashMap;

use glam::DVec3;

use super::finish;
use crate::mesh::TriMesh;

/// The largest number of subdivision steps of [`genus2`] (102 400 triangles).
pub const MAX_GENUS2_RESOLUTION: u32 = 5;

/// A closed genus-2 surface (a double torus, "pretzel"), about 4.9 × 2.9 × 0.97,
/// centred at the origin, symmetric under x ↦ −x, y ↦ −y and z ↦ −z, its two holes
/// running along z through (±1, 0, 0).
///
/// Construction: the boundary of a 5 × 3 × 1 block of unit cubes with two cubes
/// removed (50 quads) is refined by `resolution` steps of Catmull–Clark subdivision,
/// its vertices moved to their limit positions (so the mesh samples the smooth limit
/// surface, which is G1 at the 24 extraordinary vertices and C2 elsewhere), and each
/// quad split along the diagonal that gives the larger minimum angle:
/// 100 · 4^`resolution` triangles, minimum angle 35°. Catmull–Clark shrinks the rings
/// around valence-3 vertices faster than those around valence-5 ones, so the ratio of
/// the longest to the shortest edge grows with `resolution`: 2.7, 3.2, 4.1, 5.3 for 1 to 4.
///
/// `resolution` is clamped to `1..=MAX_GENUS2_RESOLUTION`.
pub fn genus2(resolution: u32) -> TriMesh {
    let (mut positions, mut quads) =
        voxel_cage([5, 3, 1], |[i, j, _]| !(j == 1 && (i == 1 || i == 3)));
    for p in &mut positions {
        *p -= DVec3::new(2.5, 1.5, 0.5);
    }
    for _ in 0..resolution.clamp(1, MAX_GENUS2_RESOLUTION) {
        (positions, quads) = catmull_clark(&positions, &quads);
    }
    let positions = limit_positions(&positions, &quads);
    let mut triangles = Vec::with_capacity(2 * quads.len());
    for q in quads {
        let p = q.map(|i| positions[i as usize]);
        let split02 = min_angle(p[0], p[1], p[2]).min(min_angle(p[0], p[2], p[3]));
        let split13 = min_angle(p[0], p[1], p[3]).min(min_angle(p[1], p[2], p[3]));
        if split02 >= split13 {
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        } else {
            triangles.push([q[0], q[1], q[3]]);
            triangles.push([q[1], q[2], q[3]]);
        }
    }
    finish(positions, triangles)
}

/// The smallest angle of a triangle, in radians.
fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let angle = |p: DVec3, q: DVec3, r: DVec3| (q - p).angle_between(r - p);
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

/// The boundary of the union of the unit cubes `[i, i+1] × [j, j+1] × [k, k+1]` of the
/// grid `0..dims` for which `filled` holds, as outward quads. The caller makes sure
/// that no two cubes touch along an edge or a corner only (which would be
/// non-manifold).
fn voxel_cage(
    dims: [usize; 3],
    filled: impl Fn([usize; 3]) -> bool,
) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let inside = |c: [isize; 3]| {
        (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < dims[a]) && filled(c.map(|x| x as usize))
    };
    let mut positions = Vec::new();
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertex = |ijk: [usize; 3]| -> u32 {
        *index.entry(ijk).or_insert_with(|| {
            positions.push(DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64));
            (positions.len() - 1) as u32
        })
    };
    let mut quads = Vec::new();
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let cell = [i, j, k];
                if !filled(cell) {
                    continue;
                }
                for a in 0..3 {
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    for side in [0, 1] {
                        let mut next = cell.map(|x| x as isize);
                        next[a] += if side == 1 { 1 } else { -1 };
                        if inside(next) {
                            continue;
                        }
                        let mut at = |db: usize, dc: usize| {
                            let mut ijk = cell;
                            ijk[a] += side;
                            ijk[b] += db;
                            ijk[c] += dc;
                            vertex(ijk)
                        };
                        // Counter-clockwise in (b, c) faces +a.
                        let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
                        quads.push(if side == 0 {
                            [q[0], q[3], q[2], q[1]]
                        } else {
                            q
                        });
                    }
                }
            }
        }
    }
    (positions, quads)
}

/// One step of Catmull–Clark subdivision of a closed quad mesh; the new quads keep the
/// orientation. New vertices: the old ones, then one per edge, then one per face.
fn catmull_clark(positions: &[DVec3], quads: &[[u32; 4]]) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let nv = positions.len();
    // Edges in order of first appearance, with their two faces.
    let mut edge_of: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edges: Vec<([u32; 2], [u32; 2])> = Vec::new();
    let mut face_edges = Vec::with_capacity(quads.len());
    for (f, q) in quads.iter().enumerate() {
        let mut fe = [0u32; 4];
        for s in 0..4 {
            let (a, b) = (q[s], q[(s + 1) % 4]);
            let key = (a.min(b), a.max(b));
            let e = *edge_of.entry(key).or_insert_with(|| {
                edges.push(([key.0, key.1], [f as u32, u32::MAX]));
                (edges.len() - 1) as u32
            });
            if edges[e as usize].1[0] != f as u32 {
                edges[e as usize].1[1] = f as u32;
            }
            fe[s] = e;
        }
        face_edges.push(fe);
    }
    let face_points: Vec<DVec3> = quads
        .iter()
        .map(|q| q.iter().map(|&i| positions[i as usize]).sum::<DVec3>() / 4.0)
        .collect();
    let edge_points: Vec<DVec3> = edges
        .iter()
        .map(|&([a, b], [f, g])| {
            (positions[a as usize]
                + positions[b as usize]
                + face_points[f as usize]
                + face_points[g as usize])
                / 4.0
        })
        .collect();
    // Vertex rule (F + 2R + (n − 3) P) / n, with F the mean of the adjacent face points
    // and R of the adjacent edge midpoints; on a closed mesh both have n members.
    let mut face_sum = vec![DVec3::ZERO; nv];
    let mut mid_sum = vec![DVec3::ZERO; nv];
    let mut valence = vec![0u32; nv];
    for (q, fp) in quads.iter().zip(&face_points) {
        for &v in q {
            face_sum[v as usize] += *fp;
        }
    }
    for &([a, b], _) in &edges {
        let mid = (positions[a as usize] + positions[b as usize]) / 2.0;
        for v in [a, b] {
            mid_sum[v as usize] += mid;
            valence[v as usize] += 1;
        }
    }
    let mut out: Vec<DVec3> = (0..nv)
        .map(|v| {
            let n = f64::from(valence[v]);
            (face_sum[v] / n + 2.0 * mid_sum[v] / n + (n - 3.0) * positions[v]) / n
        })
        .collect();
    out.extend(edge_points);
    out.extend(face_points);
    let edge_vertex = |e: u32| nv as u32 + e;
    let face_vertex = |f: usize| (nv + edges.len() + f) as u32;
    let mut new_quads = Vec::with_capacity(4 * quads.len());
    for (f, (q, fe)) in quads.iter().zip(&face_edges).enumerate() {
        for s in 0..4 {
            new_quads.push([
                q[s],
                edge_vertex(fe[s]),
                face_vertex(f),
                edge_vertex(fe[(s + 3) % 4]),
            ]);
        }
    }
    (out, new_quads)
}

/// The Catmull–Clark limit positions of a closed quad mesh's vertices:
/// (n² v + 4 Σ edge neighbours + Σ diagonal neighbours) / (n (n + 5)).
fn limit_positions(positions: &[DVec3], quads: &[[u32; 4]]) -> Vec<DVec3> {
    let nv = positions.len();
    let mut edge_sum = vec![DVec3::ZERO; nv];
    let mut diagonal_sum = vec![DVec3::ZERO; nv];
    let mut valence = vec![0u32; nv];
    for q in quads {
        for s in 0..4 {
            let v = q[s] as usize;
            // Each face adds the two ends of each of its edges to each other.
            let next = q[(s + 1) % 4] as usize;
            edge_sum[v] += positions[next];
            edge_sum[next] += positions[v];
            diagonal_sum[v] += positions[q[(s + 2) % 4] as usize];
            valence[v] += 1;
        }
    }
    (0..nv)
        .map(|v| {
            let n = f64::from(valence[v]);
            // Each edge neighbour was added twice, once by each of the edge's faces.
            (n * n * positions[v] + 2.0 * edge_sum[v] + diagonal_sum[v]) / (n * (n + 5.0))
        })
        .collect()
}
