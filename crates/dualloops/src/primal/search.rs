//! The field-weighted shortest-path searches of node placement and arc tracing, inside
//! one region, with a scratch reused from search to search.

use crate::mesh::NONE;
use crate::shortest_path::{ShortestPaths, Ties};

use super::embed::Embedder;

/// Reusable state of the arc searches: distances and parents (parents are vertices;
/// reset through the vertices the last search reached) and blocked vertices.
pub(super) struct Scratch {
    pub(super) paths: ShortestPaths,
    blocked: Vec<bool>,
    blocked_list: Vec<u32>,
}

impl Scratch {
    /// For a mesh of `n` vertices: nothing reached, nothing blocked.
    pub(super) fn new(n: usize) -> Scratch {
        Scratch {
            paths: ShortestPaths::new(n, Ties::LargestFirst),
            blocked: vec![false; n],
            blocked_list: Vec::new(),
        }
    }
    /// The vertices the last search reached, in the order first reached.
    pub(super) fn touched(&self) -> &[u32] {
        self.paths.touched()
    }
    /// The distance of `v`, infinite if not reached.
    pub(super) fn dist(&self, v: u32) -> f64 {
        self.paths.dist(v)
    }
    /// Whether searches must avoid `v`.
    pub(super) fn is_blocked(&self, v: u32) -> bool {
        self.blocked[v as usize]
    }
    /// Keeps later searches off `v`.
    pub(super) fn block(&mut self, v: u32) {
        if !self.blocked[v as usize] {
            self.blocked[v as usize] = true;
            self.blocked_list.push(v);
        }
    }
    /// Lifts every block.
    pub(super) fn unblock_all(&mut self) {
        for &v in &self.blocked_list {
            self.blocked[v as usize] = false;
        }
        self.blocked_list.clear();
    }
    /// The path from the last search's source to `v`, along the parents.
    pub(super) fn path_to(&self, v: u32) -> Vec<u32> {
        let mut path = vec![v];
        let mut v = v;
        while self.paths.parent(v) != NONE {
            v = self.paths.parent(v);
            path.push(v);
        }
        path.reverse();
        path
    }
}

impl Embedder<'_> {
    /// Field-weighted shortest paths from `source` through the unblocked interior
    /// vertices of region `r`, into `scratch`.
    pub(super) fn shortest_paths(
        &self,
        source: u32,
        r: u32,
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) {
        let all: Vec<u32> = self.mesh.one_ring(source).collect();
        self.shortest_paths_from(source, &all, false, r, vertex_region, scratch);
    }

    /// The same, leaving `source` only towards the neighbours in `first`, and with
    /// `radial`, entering no other neighbour of `source` later.
    pub(super) fn shortest_paths_from(
        &self,
        source: u32,
        first: &[u32],
        radial: bool,
        r: u32,
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) {
        let mesh = self.mesh;
        let ring: Vec<u32> = mesh.one_ring(source).collect();
        let Scratch { paths, blocked, .. } = scratch;
        paths.reset();
        paths.run(
            [(source, 0.0)],
            |v, _, relax| {
                for h in mesh.outgoing(v) {
                    let w = mesh.head(h);
                    // Arcs leave the node radially: its neighbours are entered only from
                    // it, so that no arc takes the room at the node another one needs.
                    let from_source = v == source;
                    if vertex_region[w as usize] != r
                        || blocked[w as usize]
                        || w == source
                        || (from_source && !first.contains(&w))
                        || (radial && !from_source && ring.contains(&w))
                    {
                        continue;
                    }
                    relax.reach(w, self.edge_weight[mesh.edge(h) as usize], v);
                }
            },
            |_, _| false,
        );
    }
}
