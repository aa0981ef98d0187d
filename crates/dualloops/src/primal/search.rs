//! The field-weighted shortest-path searches of node placement and arc tracing, inside
//! one region, with a scratch reused from search to search.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::mesh::NONE;
use crate::ord_f64::OrdF64;

use super::embed::Embedder;

/// Reusable state of the arc searches: distances and parents (reset through the list
/// of touched vertices) and blocked vertices.
pub(super) struct Scratch {
    dist: Vec<f64>,
    parent: Vec<u32>,
    pub(super) touched: Vec<u32>,
    blocked: Vec<bool>,
    blocked_list: Vec<u32>,
}

impl Scratch {
    /// For a mesh of `n` vertices: nothing reached, nothing blocked.
    pub(super) fn new(n: usize) -> Scratch {
        Scratch {
            dist: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            touched: Vec::new(),
            blocked: vec![false; n],
            blocked_list: Vec::new(),
        }
    }
    /// Forgets the last search's distances and parents (blocked vertices stay).
    pub(super) fn reset(&mut self) {
        for &v in &self.touched {
            self.dist[v as usize] = f64::INFINITY;
            self.parent[v as usize] = NONE;
        }
        self.touched.clear();
    }
    /// The distance of `v`, infinite if not reached.
    pub(super) fn dist(&self, v: u32) -> f64 {
        self.dist[v as usize]
    }
    /// Reaches `v` at distance `d` from `parent`.
    pub(super) fn set(&mut self, v: u32, d: f64, parent: u32) {
        if self.dist[v as usize].is_infinite() {
            self.touched.push(v);
        }
        self.dist[v as usize] = d;
        self.parent[v as usize] = parent;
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
        while self.parent[v as usize] != NONE {
            v = self.parent[v as usize];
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
        scratch.reset();
        let mut heap = BinaryHeap::new();
        scratch.set(source, 0.0, NONE);
        heap.push((Reverse(OrdF64(0.0)), source));
        while let Some((Reverse(OrdF64(d)), v)) = heap.pop() {
            if d > scratch.dist(v) {
                continue;
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                // Arcs leave the node radially: its neighbours are entered only from it,
                // so that no arc takes the room at the node another one needs.
                let from_source = v == source;
                if vertex_region[w as usize] != r
                    || scratch.is_blocked(w)
                    || w == source
                    || (from_source && !first.contains(&w))
                    || (radial && !from_source && ring.contains(&w))
                {
                    continue;
                }
                let nd = d + self.edge_weight[mesh.edge(h) as usize];
                if nd < scratch.dist(w) {
                    scratch.set(w, nd, v);
                    heap.push((Reverse(OrdF64(nd)), w));
                }
            }
        }
    }
}
