//! The regions of quads around inverted corners that the untanglings work on: how many
//! rings of quads around them each vertex lies in ([`rings`]), the connected regions of
//! the vertices within some rings ([`regions`]), and their untangling in parallel, with
//! the result of one after the other ([`around_inverted`]).

use std::collections::HashMap;

use glam::DVec3;
use rayon::prelude::*;

use super::geometry::Stars;
use super::types::QuadMesh;
use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

/// A vertex with its position and anchor triangle.
type Placed = (u32, DVec3, u32);

/// For each of `depths` in turn, the regions of the vertices within that many rings of
/// quads around the corners inverted now ([`rings`]) that `free` lets move, each handed
/// to `each` with the vertices that may move and its quads ([`regions`]). Returns
/// whether `each` returned true for any.
///
/// The regions of one depth are untangled in parallel, each in a copy of the mesh, and
/// their vertices copied back in order. That gives what one after the other would: a
/// region's moving vertices are in its quads only (quads that share one are joined), so
/// no other region reads them, and `each` may write only its region's vertices, the
/// fixed ones unchanged.
pub(super) fn around_inverted(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    stars: &Stars,
    depths: &[usize],
    free: impl Fn(usize) -> bool,
    each: impl Fn(&mut QuadMesh, &[bool], &[u32]) -> bool + Sync,
) -> bool {
    let nv = quad.positions.len();
    let mut kept = false;
    for &depth in depths {
        let Some(ring) = rings(quad, surface, stars, depth) else {
            break;
        };
        let movable: Vec<bool> = (0..nv).map(|v| ring[v] < depth && free(v)).collect();
        let start: &QuadMesh = quad;
        // A copy per worker serves all its regions: each region writes only vertices
        // that no other region reads.
        let results: Vec<(bool, Vec<Placed>)> = regions(start, &movable)
            .par_iter()
            .map_init(
                || start.clone(),
                |copy, elements| {
                    let changed = each(copy, &movable, elements);
                    let vertices = elements
                        .iter()
                        .flat_map(|&k| copy.quads[k as usize])
                        .map(|v| (v, copy.positions[v as usize], copy.anchors[v as usize]))
                        .collect();
                    (changed, vertices)
                },
            )
            .collect();
        for (changed, vertices) in results {
            kept |= changed;
            for (v, p, f) in vertices {
                quad.positions[v as usize] = p;
                quad.anchors[v as usize] = f;
            }
        }
    }
    kept
}

/// The quads of each region of `movable` vertices joined through their quads: the quads
/// with a vertex in the region.
fn regions(quad: &QuadMesh, movable: &[bool]) -> Vec<Vec<u32>> {
    let mut joined = UnionFind::new(quad.positions.len());
    for q in &quad.quads {
        let mut moving = q.iter().filter(|&&v| movable[v as usize]);
        if let Some(&first) = moving.next() {
            for &v in moving {
                joined.union(first, v);
            }
        }
    }
    let mut regions: Vec<Vec<u32>> = Vec::new();
    let mut region_of: HashMap<u32, usize> = HashMap::new();
    for k in 0..quad.quads.len() as u32 {
        let q = quad.quads[k as usize];
        if let Some(&v) = q.iter().find(|&&v| movable[v as usize]) {
            let root = joined.find(v);
            let r = *region_of.entry(root).or_insert_with(|| {
                regions.push(Vec::new());
                regions.len() - 1
            });
            regions[r].push(k);
        }
    }
    regions
}

/// Per quad vertex, in how many rings of quads around the inverted corners it lies (0
/// for the inverted corners' quads' vertices, up to `depth`; `usize::MAX` further out);
/// None if no corner is inverted.
pub(super) fn rings(
    quad: &QuadMesh,
    surface: &TriMesh,
    stars: &Stars,
    depth: usize,
) -> Option<Vec<usize>> {
    let nv = quad.positions.len();
    let mut ring = vec![usize::MAX; nv];
    let mut front: Vec<u32> = Vec::new();
    for k in 0..quad.quads.len() {
        if quad.jacobians(surface, k).iter().any(|&j| j <= 0.0) {
            for &v in &quad.quads[k] {
                if ring[v as usize] == usize::MAX {
                    ring[v as usize] = 0;
                    front.push(v);
                }
            }
        }
    }
    if front.is_empty() {
        return None;
    }
    for r in 1..=depth {
        let mut next = Vec::new();
        for &v in &front {
            for &k in stars.of(v as usize) {
                for &w in &quad.quads[k as usize] {
                    if ring[w as usize] == usize::MAX {
                        ring[w as usize] = r;
                        next.push(w);
                    }
                }
            }
        }
        front = next;
    }
    Some(ring)
}
