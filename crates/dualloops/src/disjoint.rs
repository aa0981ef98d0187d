//! Vertex-disjoint cheapest paths from one source to several targets: a min-cost flow
//! (successive shortest paths with Dijkstra on reduced costs, every vertex split into
//! an entry and an exit joined by a unit of capacity).
//!
//! The layout traces the arcs of a region from its node to the rim. A greedy that
//! traces them one after another, each avoiding the ones before, can block itself: the
//! first arc takes the only passage another one needed. The flow finds `k` disjoint
//! paths whenever they exist, and of all such sets one of least total cost.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::ord_f64::OrdF64;

/// One arc of the flow network, with its reverse at `rev` in `to`'s list.
#[derive(Clone, Copy)]
struct Edge {
    to: u32,
    rev: u32,
    cap: i32,
    /// The capacity it was made with (0 for a reverse arc).
    orig: i32,
    cost: f64,
    /// For an arc into a target, the index of its entry.
    entry: u32,
}

/// The network: nodes `2v` (entry of vertex `v`) and `2v + 1` (its exit), then one node
/// per target, then the sink.
struct Network {
    out: Vec<Vec<Edge>>,
}

impl Network {
    fn add(&mut self, from: usize, to: usize, cap: i32, cost: f64, entry: u32) {
        let rev_from = self.out[to].len() as u32;
        let rev_to = self.out[from].len() as u32;
        self.out[from].push(Edge {
            to: to as u32,
            rev: rev_from,
            cap,
            orig: cap,
            cost,
            entry,
        });
        self.out[to].push(Edge {
            to: from as u32,
            rev: rev_to,
            cap: 0,
            orig: 0,
            cost: -cost,
            entry,
        });
    }
}

/// A cheapest set of paths from `source` to every target, pairwise disjoint but for
/// `source`, or `None` if there is no such set.
///
/// The graph has vertices `0..adjacency.len()` and directed edges `adjacency[v]`
/// (`(w, cost)`, costs finite and at least 0). A target is reached from any of its
/// entries `(vertex, cost)`; the answer gives, per target, the path (from `source` to
/// the entry's vertex) and the index of the entry used. No vertex of one path is on
/// another, the entry vertices included, and no path returns to `source`.
pub(crate) fn disjoint_paths(
    adjacency: &[Vec<(u32, f64)>],
    source: usize,
    targets: &[Vec<(u32, f64)>],
) -> Option<Vec<(Vec<u32>, usize)>> {
    let n = adjacency.len();
    let k = targets.len();
    if source >= n {
        return None;
    }
    if k == 0 {
        return Some(Vec::new());
    }
    let target_node = |i: usize| 2 * n + i;
    let sink = 2 * n + k;
    let mut net = Network {
        out: vec![Vec::new(); sink + 1],
    };
    for (v, edges) in adjacency.iter().enumerate() {
        // The source's exit has room for every path; it is entered by none.
        let cap = if v == source { k as i32 } else { 1 };
        net.add(2 * v, 2 * v + 1, cap, 0.0, 0);
        for &(w, cost) in edges {
            let w = w as usize;
            if w < n && w != source && w != v {
                net.add(2 * v + 1, 2 * w, 1, cost.max(0.0), 0);
            }
        }
    }
    for (i, entries) in targets.iter().enumerate() {
        for (j, &(u, cost)) in entries.iter().enumerate() {
            if (u as usize) < n {
                net.add(
                    2 * u as usize + 1,
                    target_node(i),
                    1,
                    cost.max(0.0),
                    j as u32,
                );
            }
        }
        net.add(target_node(i), sink, 1, 0.0, 0);
    }
    let start = 2 * source;
    let total = net.out.len();
    let mut potential = vec![0.0f64; total];
    let mut dist = vec![f64::INFINITY; total];
    let mut parent: Vec<(u32, u32)> = vec![(u32::MAX, u32::MAX); total];
    for _ in 0..k {
        dist.fill(f64::INFINITY);
        dist[start] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push((Reverse(OrdF64(0.0)), start as u32));
        while let Some((Reverse(OrdF64(d)), v)) = heap.pop() {
            let v = v as usize;
            if d > dist[v] {
                continue;
            }
            for (j, e) in net.out[v].iter().enumerate() {
                if e.cap <= 0 {
                    continue;
                }
                // Reduced costs are at least 0 up to rounding: clamp, so that Dijkstra's
                // order holds.
                let reduced = (e.cost + potential[v] - potential[e.to as usize]).max(0.0);
                let nd = d + reduced;
                if nd < dist[e.to as usize] {
                    dist[e.to as usize] = nd;
                    parent[e.to as usize] = (v as u32, j as u32);
                    heap.push((Reverse(OrdF64(nd)), e.to));
                }
            }
        }
        if !dist[sink].is_finite() {
            return None;
        }
        for (p, &d) in potential.iter_mut().zip(&dist) {
            if d.is_finite() {
                *p += d;
            }
        }
        let mut v = sink;
        while v != start {
            let (u, j) = parent[v];
            let (u, j) = (u as usize, j as usize);
            let rev = net.out[u][j].rev as usize;
            net.out[u][j].cap -= 1;
            net.out[v][rev].cap += 1;
            v = u;
        }
    }
    // Each unit of flow leaves the source's exit; follow it to its target. (With costs
    // above 0 the flow has no cycles; should zero costs make one, the walk finds a
    // vertex twice and gives up.)
    let mut paths: Vec<Option<(Vec<u32>, usize)>> = vec![None; k];
    let mut seen = vec![false; n];
    seen[source] = true;
    for _ in 0..k {
        let mut path = vec![source as u32];
        let mut v = 2 * source + 1;
        loop {
            let (j, w) = net.out[v]
                .iter()
                .enumerate()
                .find(|(_, e)| e.cap < e.orig)
                .map(|(j, e)| (j, e.to as usize))?;
            net.out[v][j].cap += 1;
            if w >= 2 * n {
                let i = w - 2 * n;
                let entry = net.out[v][j].entry as usize;
                if paths[i].is_some() {
                    return None;
                }
                paths[i] = Some((path, entry));
                break;
            }
            // Through the vertex: from its entry to its exit.
            let u = w / 2;
            if seen[u] {
                return None;
            }
            seen[u] = true;
            path.push(u as u32);
            v = w + 1;
        }
    }
    paths.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every simple path from `source` in the graph, with its cost.
    fn simple_paths(adjacency: &[Vec<(u32, f64)>], source: usize) -> Vec<(Vec<u32>, f64)> {
        let mut out = Vec::new();
        let mut stack = vec![(vec![source as u32], 0.0)];
        while let Some((path, cost)) = stack.pop() {
            let last = *path.last().unwrap() as usize;
            for &(w, c) in &adjacency[last] {
                if !path.contains(&w) {
                    let mut p = path.clone();
                    p.push(w);
                    stack.push((p, cost + c));
                }
            }
            out.push((path, cost));
        }
        out
    }

    /// The least total cost of disjoint paths to every target, by trying every
    /// combination of simple paths: slow and obviously right.
    fn brute_force(
        adjacency: &[Vec<(u32, f64)>],
        source: usize,
        targets: &[Vec<(u32, f64)>],
    ) -> Option<f64> {
        let paths = simple_paths(adjacency, source);
        let options: Vec<Vec<(&[u32], f64)>> = targets
            .iter()
            .map(|entries| {
                let mut o = Vec::new();
                for (p, c) in &paths {
                    for &(u, ce) in entries {
                        if *p.last().unwrap() == u {
                            o.push((p.as_slice(), c + ce));
                        }
                    }
                }
                o
            })
            .collect();
        fn search(
            options: &[Vec<(&[u32], f64)>],
            i: usize,
            used: &mut Vec<u32>,
            cost: f64,
            best: &mut Option<f64>,
        ) {
            if i == options.len() {
                if best.is_none_or(|b| cost < b) {
                    *best = Some(cost);
                }
                return;
            }
            for &(p, c) in &options[i] {
                if p[1..].iter().any(|v| used.contains(v)) {
                    continue;
                }
                let before = used.len();
                used.extend_from_slice(&p[1..]);
                search(options, i + 1, used, cost + c, best);
                used.truncate(before);
            }
        }
        let mut best = None;
        search(&options, 0, &mut Vec::new(), 0.0, &mut best);
        best
    }

    #[test]
    fn matches_brute_force_on_small_random_graphs() {
        let mut rng = crate::test_rng::Lcg(0x9e3779b97f4a7c15);
        let mut unit = || rng.unit();
        let mut found = 0;
        for _ in 0..1500 {
            let n = 2 + (unit() * 7.0) as usize;
            let mut adjacency: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
            for a in 0..n {
                for b in a + 1..n {
                    if unit() < 0.45 {
                        // Integer costs: ties are common, as on a regular grid.
                        let c = 1.0 + (unit() * 3.0).floor();
                        adjacency[a].push((b as u32, c));
                        adjacency[b].push((a as u32, c));
                    }
                }
            }
            let source = (unit() * n as f64) as usize;
            let k = 1 + (unit() * 3.0) as usize;
            let targets: Vec<Vec<(u32, f64)>> = (0..k)
                .map(|_| {
                    (0..1 + (unit() * 2.0) as usize)
                        .map(|_| ((unit() * n as f64) as u32, (unit() * 2.0).floor()))
                        .collect()
                })
                .collect();
            let fast = disjoint_paths(&adjacency, source, &targets);
            let slow = brute_force(&adjacency, source, &targets);
            assert_eq!(
                fast.is_some(),
                slow.is_some(),
                "{adjacency:?} {source} {targets:?}"
            );
            let (Some(fast), Some(slow)) = (fast, slow) else {
                continue;
            };
            found += 1;
            // The answer is a valid set of paths, and as cheap as the best.
            let mut used = Vec::new();
            let mut cost = 0.0;
            for (i, (path, entry)) in fast.iter().enumerate() {
                assert_eq!(path[0] as usize, source);
                for w in path.windows(2) {
                    let c = adjacency[w[0] as usize]
                        .iter()
                        .find(|e| e.0 == w[1])
                        .expect("an edge of the graph")
                        .1;
                    cost += c;
                }
                let (u, ce) = targets[i][*entry];
                assert_eq!(*path.last().unwrap(), u);
                cost += ce;
                for &v in &path[1..] {
                    assert!(!used.contains(&v), "paths share vertex {v}");
                    used.push(v);
                }
            }
            assert!((cost - slow).abs() < 1e-9, "cost {cost}, best {slow}");
        }
        assert!(found > 400, "only {found} solvable cases");
    }
}
