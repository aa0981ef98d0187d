//! The layout's own checks that need its geometry.

use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

use super::NO_PATCH;

/// The patches whose triangles, cut along the arcs (`cut` per edge), do not form a
/// disc: connected, and χ = V − E + F = 1 where a vertex counts once per fan of the
/// patch's triangles around it between cuts, and an edge twice when cut.
pub(super) fn patch_disc_failures(
    mesh: &TriMesh,
    face_patch: &[u32],
    n_patches: usize,
    cut: &[bool],
) -> Vec<usize> {
    let mut chi = vec![0i64; n_patches];
    let mut dsu = UnionFind::new(mesh.n_faces());
    for &p in face_patch {
        if p != NO_PATCH {
            chi[p as usize] += 1;
        }
    }
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        let p = face_patch[mesh.face(h) as usize];
        let t = mesh.twin(h);
        let q = t.map_or(NO_PATCH, |t| face_patch[mesh.face(t) as usize]);
        if p == q && p != NO_PATCH && !cut[e as usize] {
            chi[p as usize] -= 1;
            if let Some(t) = t {
                dsu.union(mesh.face(h), mesh.face(t));
            }
        } else {
            for x in [p, q] {
                if x != NO_PATCH {
                    chi[x as usize] -= 1;
                }
            }
        }
    }
    // Vertex copies: runs of one patch's triangles around a vertex, between edges that
    // are cut or change patch.
    for v in 0..mesh.n_vertices() as u32 {
        let fan: Vec<u32> = mesh.outgoing(v).collect();
        let joined = |h: u32| {
            // h's face and the face before it (counter-clockwise) share edge(h).
            let e = mesh.edge(h);
            let before = mesh.twin(h).map(|t| face_patch[mesh.face(t) as usize]);
            before == Some(face_patch[mesh.face(h) as usize]) && !cut[e as usize]
        };
        let mut runs: Vec<(u32, i64)> = Vec::new();
        let all_joined = fan.iter().all(|&h| joined(h));
        for &h in &fan {
            let p = face_patch[mesh.face(h) as usize];
            if p == NO_PATCH {
                continue;
            }
            if all_joined || !joined(h) {
                runs.push((p, 1));
            }
        }
        if all_joined {
            runs.truncate(1);
        }
        for (p, c) in runs {
            chi[p as usize] += c;
        }
    }
    let mut components = vec![0u32; n_patches];
    let mut counted = vec![false; mesh.n_faces()];
    for (f, &p) in face_patch.iter().enumerate() {
        if p == NO_PATCH {
            continue;
        }
        let root = dsu.find(f as u32) as usize;
        if !counted[root] {
            counted[root] = true;
            components[p as usize] += 1;
        }
    }
    (0..n_patches)
        .filter(|&p| components[p] != 1 || chi[p] != 1)
        .collect()
}
