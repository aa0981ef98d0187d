//! Dijkstra's shortest paths over any graph given by a neighbour closure, with scratch
//! reused between searches: the one implementation behind the stages' vertex and face
//! distances (the separation indicators' forests, the greedy's distances and dual paths,
//! node placement and arc tracing of the primal layout).
//!
//! Which of several nodes at the same distance is settled first is part of the result
//! (it picks among equally short paths), so it is an explicit choice ([`Ties`]) and never
//! depends on anything but the graph.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::mesh::NONE;
use crate::ord_f64::OrdF64;

/// Which node is settled first among nodes at the same distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ties {
    /// The smallest index first.
    SmallestFirst,
    /// The largest index first.
    LargestFirst,
}

impl Ties {
    /// The heap key of node `v`: the max-heap pops the largest key first.
    #[inline]
    fn key(self, v: u32) -> u32 {
        match self {
            Ties::LargestFirst => v,
            Ties::SmallestFirst => !v,
        }
    }

    /// The node of heap key `k` (the inverse of [`Ties::key`]).
    #[inline]
    fn node(self, k: u32) -> u32 {
        self.key(k)
    }
}

/// Distances and shortest-path parents from a set of sources, and the heap of the search:
/// scratch that repeated searches reuse ([`ShortestPaths::reset`] forgets only what the
/// last one reached).
#[derive(Debug, Clone)]
pub(crate) struct ShortestPaths {
    /// Per node, the distance from the nearest source; infinite where not reached.
    dist: Vec<f64>,
    /// Per node, the label of the edge it was last reached by (what the neighbour closure
    /// gave with it); [`NONE`] at the sources and where not reached.
    parent: Vec<u32>,
    /// The nodes reached since the last reset, in the order they were first reached.
    touched: Vec<u32>,
    heap: BinaryHeap<(Reverse<OrdF64>, u32)>,
    ties: Ties,
}

impl ShortestPaths {
    /// Scratch for a graph of `n` nodes.
    pub(crate) fn new(n: usize, ties: Ties) -> ShortestPaths {
        ShortestPaths {
            dist: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
            ties,
        }
    }

    /// Forgets the last searches' distances and parents, in time proportional to the
    /// nodes they reached.
    pub(crate) fn reset(&mut self) {
        for &v in &self.touched {
            self.dist[v as usize] = f64::INFINITY;
            self.parent[v as usize] = NONE;
        }
        self.touched.clear();
        self.heap.clear();
    }

    /// The distance of node `v` from the nearest source, infinite where not reached.
    #[inline]
    pub(crate) fn dist(&self, v: u32) -> f64 {
        self.dist[v as usize]
    }

    /// The label of the edge node `v` was reached by; [`NONE`] at a source or where not
    /// reached.
    #[inline]
    pub(crate) fn parent(&self, v: u32) -> u32 {
        self.parent[v as usize]
    }

    /// The nodes reached since the last reset, in the order they were first reached.
    pub(crate) fn touched(&self) -> &[u32] {
        &self.touched
    }

    /// The distances of all nodes (infinite where not reached), consuming the scratch.
    pub(crate) fn into_dist(self) -> Vec<f64> {
        self.dist
    }

    /// The parent labels and the distances of all nodes, consuming the scratch.
    pub(crate) fn into_parents_and_dist(self) -> (Vec<u32>, Vec<f64>) {
        (self.parent, self.dist)
    }

    /// Runs Dijkstra from `sources` (node, starting distance; a source already at that
    /// distance or closer is skipped). `edges(v, d, relax)` calls
    /// [`relax.reach(w, length, label)`](Relax::reach) for every edge from `v`, which was
    /// settled at distance `d`; lengths must be ≥ 0. A node's distance and parent change
    /// only on a strict improvement. The search stops at the first node settled for which
    /// `stop(v, d)` is true, and returns it; `None` when it ran out of nodes.
    pub(crate) fn run(
        &mut self,
        sources: impl IntoIterator<Item = (u32, f64)>,
        mut edges: impl FnMut(u32, f64, &mut Relax<'_>),
        mut stop: impl FnMut(u32, f64) -> bool,
    ) -> Option<u32> {
        let ties = self.ties;
        for (v, d) in sources {
            if d < self.dist[v as usize] {
                if self.dist[v as usize].is_infinite() {
                    self.touched.push(v);
                }
                self.dist[v as usize] = d;
                self.heap.push((Reverse(OrdF64(d)), ties.key(v)));
            }
        }
        while let Some((Reverse(OrdF64(d)), k)) = self.heap.pop() {
            let v = ties.node(k);
            if d > self.dist[v as usize] {
                continue; // stale: each node is pushed only on strict improvement
            }
            if stop(v, d) {
                return Some(v);
            }
            let mut relax = Relax {
                from: d,
                paths: self,
            };
            edges(v, d, &mut relax);
        }
        None
    }
}

/// What a search's neighbour closure reaches the next nodes through
/// ([`ShortestPaths::run`]): a plain struct rather than a closure, so that each
/// relaxation inlines into the caller's loop.
pub(crate) struct Relax<'a> {
    /// The distance of the node being settled.
    from: f64,
    paths: &'a mut ShortestPaths,
}

impl Relax<'_> {
    /// Reaches node `w` over an edge of `length` (≥ 0), recording `label` as its parent if
    /// that improves its distance strictly.
    #[inline]
    pub(crate) fn reach(&mut self, w: u32, length: f64, label: u32) {
        let p = &mut *self.paths;
        let nd = self.from + length;
        if nd < p.dist[w as usize] {
            if p.dist[w as usize].is_infinite() {
                p.touched.push(w);
            }
            p.dist[w as usize] = nd;
            p.parent[w as usize] = label;
            p.heap.push((Reverse(OrdF64(nd)), p.ties.key(w)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Lcg;

    /// A random directed graph: per node, its edges (to, length).
    fn random_graph(rng: &mut Lcg, n: usize, m: usize) -> Vec<Vec<(u32, f64)>> {
        let mut out = vec![Vec::new(); n];
        for _ in 0..m {
            let (a, b) = (rng.below(n), rng.below(n) as u32);
            // Small integer lengths, so that equal distances (ties) are common.
            let length = rng.below(4) as f64;
            out[a].push((b, length));
        }
        out
    }

    /// Bellman–Ford: the slow, obviously right distances.
    fn bellman_ford(graph: &[Vec<(u32, f64)>], sources: &[(u32, f64)]) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; graph.len()];
        for &(s, d) in sources {
            dist[s as usize] = dist[s as usize].min(d);
        }
        for _ in 0..graph.len() {
            for (v, out) in graph.iter().enumerate() {
                for &(w, l) in out {
                    if dist[v] + l < dist[w as usize] {
                        dist[w as usize] = dist[v] + l;
                    }
                }
            }
        }
        dist
    }

    #[test]
    fn distances_and_parents_agree_with_bellman_ford() {
        let mut rng = Lcg(0x5eed);
        for trial in 0..200 {
            let n = 1 + rng.below(30);
            let m = rng.below(4 * n);
            let graph = random_graph(&mut rng, n, m);
            let sources: Vec<(u32, f64)> = (0..1 + rng.below(3))
                .map(|_| (rng.below(n) as u32, rng.below(3) as f64))
                .collect();
            let ties = if trial % 2 == 0 {
                Ties::SmallestFirst
            } else {
                Ties::LargestFirst
            };
            let mut sp = ShortestPaths::new(n, ties);
            let settled = sp.run(
                sources.iter().copied(),
                |v, _, relax| {
                    for (j, &(w, l)) in graph[v as usize].iter().enumerate() {
                        relax.reach(w, l, (v << 8) | j as u32);
                    }
                },
                |_, _| false,
            );
            assert_eq!(settled, None);
            let dist: Vec<f64> = (0..n as u32).map(|v| sp.dist(v)).collect();
            assert_eq!(dist, bellman_ford(&graph, &sources), "trial {trial}");
            // Touched: exactly the nodes reached, each once.
            let mut touched = sp.touched().to_vec();
            touched.sort_unstable();
            let reached: Vec<u32> = (0..n as u32).filter(|&v| sp.dist(v).is_finite()).collect();
            assert_eq!(touched, reached, "trial {trial}");
            // Every parent label names an edge that realises the node's distance.
            for w in 0..n {
                let label = sp.parent(w as u32);
                if label == NONE {
                    continue;
                }
                let (v, j) = ((label >> 8) as usize, (label & 0xff) as usize);
                let (to, l) = graph[v][j];
                assert_eq!(to as usize, w);
                assert_eq!(
                    sp.dist(v as u32) + l,
                    sp.dist(w as u32),
                    "trial {trial}, node {w}"
                );
            }
        }
    }

    #[test]
    fn ties_pick_the_smallest_or_the_largest_node_first() {
        // A star: the centre reaches 1, 2 and 3 at the same distance.
        let graph: Vec<Vec<(u32, f64)>> =
            vec![vec![(1, 1.0), (2, 1.0), (3, 1.0)], vec![], vec![], vec![]];
        for (ties, first) in [(Ties::SmallestFirst, 1), (Ties::LargestFirst, 3)] {
            let mut sp = ShortestPaths::new(4, ties);
            let stopped = sp.run(
                [(0, 0.0)],
                |v, _, relax| {
                    for &(w, l) in &graph[v as usize] {
                        relax.reach(w, l, v);
                    }
                },
                |v, _| v != 0,
            );
            assert_eq!(stopped, Some(first));
        }
    }

    #[test]
    fn reset_forgets_the_last_run() {
        let mut sp = ShortestPaths::new(3, Ties::SmallestFirst);
        let edges = |v: u32, _: f64, relax: &mut Relax<'_>| {
            if v < 2 {
                relax.reach(v + 1, 1.0, v);
            }
        };
        sp.run([(0, 0.0)], edges, |_, _| false);
        assert_eq!([sp.dist(0), sp.dist(1), sp.dist(2)], [0.0, 1.0, 2.0]);
        assert_eq!(sp.touched(), &[0, 1, 2]);
        sp.reset();
        sp.run([(2, 0.0)], edges, |_, _| false);
        assert_eq!(sp.dist(2), 0.0);
        assert!(sp.dist(0).is_infinite() && sp.dist(1).is_infinite());
        assert_eq!([sp.parent(0), sp.parent(1), sp.parent(2)], [NONE; 3]);
        assert_eq!(sp.touched(), &[2]);
    }
}
