//! Which length of the feature curves lies on arcs, and why the rest does not.
//!
//! An arc runs from a region's node across one loop segment to the next region's node,
//! so a feature edge can lie on an arc only if its region's node sits on the same piece
//! of the features and the edge is on a way from the node to the region's border. Each
//! feature edge on no arc gets the first cause that applies, in the order of
//! [`UncoveredCause`]. The first three are limits of the layout's combinatorics (more
//! loops or nodes would be needed). [`UncoveredCause::ArcElsewhere`] is where the
//! embedding could have chosen otherwise, or where the features offer several ways of
//! which an arc takes one (two feature curves between the same two corners).
//!
//! A dead end is decided exactly: an edge is on a way from the node to the border when
//! it lies on a simple path from the node to the region's border vertices taken as one,
//! which the biconnected components of the region's feature graph tell in linear time.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::mesh::NONE;
use crate::union_find::UnionFind;

use super::Layout;

/// Why a feature edge lies on no arc, the first that applies. In `report.json` (key
/// `layout.uncovered_features`) a cause is its name in snake case (`not_at_node`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UncoveredCause {
    /// A loop runs along the edge (the triangles on its two sides lie in different
    /// regions), or the edge is on the surface's boundary: arcs cross loops, they do not
    /// follow them.
    AlongLoop,
    /// The region's node is not on the edge's piece of the features: the region holds
    /// several pieces (not joined inside it), or the node sits on none. One node can
    /// stand on one piece only; another would need a loop between them.
    NotAtNode,
    /// The edge is on the node's piece, but on a branch that ends inside the region
    /// (a feature curve ending in a smooth stretch, or a spur off a junction): no way
    /// from the node to the region's border passes it.
    DeadEnd,
    /// The edge is on a way from the node to the border along the features, but the
    /// arcs took another way (off the features, or along another feature way).
    ArcElsewhere,
}

/// One feature curve's length on no arc, for one cause.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncoveredFeature {
    /// The curve, an index into [`crate::features::Features::curves`] of
    /// [`Layout::features`].
    pub curve: u32,
    /// Why.
    pub cause: UncoveredCause,
    /// The length of its edges on no arc for this cause.
    pub length: f64,
}

/// The feature curves' length on arcs and off them, by curve and cause.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeatureCoverage {
    /// The total length of the feature curves.
    pub total: f64,
    /// The length on arcs.
    pub covered: f64,
    /// The length on no arc, per curve and cause, ordered by curve then cause.
    pub uncovered: Vec<UncoveredFeature>,
}

/// One feature curve's length on no arc, all causes together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncoveredCurve {
    /// The curve, as in [`UncoveredFeature::curve`].
    pub curve: u32,
    /// Its length on no arc.
    pub length: f64,
    /// The cause of most of that length (the first in [`UncoveredCause`]'s order on a
    /// tie).
    pub cause: UncoveredCause,
}

impl FeatureCoverage {
    /// Every curve with length on no arc, the longest uncovered length first (ties by
    /// curve index), with the cause of most of it.
    pub fn by_curve(&self) -> Vec<UncoveredCurve> {
        // `uncovered` is ordered by curve then cause: one run per curve, in which the
        // first longest length names the cause.
        let mut out: Vec<(UncoveredCurve, f64)> = Vec::new();
        for u in &self.uncovered {
            match out.last_mut() {
                Some((last, most)) if last.curve == u.curve => {
                    last.length += u.length;
                    if u.length > *most {
                        (last.cause, *most) = (u.cause, u.length);
                    }
                }
                _ => out.push((
                    UncoveredCurve {
                        curve: u.curve,
                        length: u.length,
                        cause: u.cause,
                    },
                    u.length,
                )),
            }
        }
        let mut out: Vec<UncoveredCurve> = out.into_iter().map(|(c, _)| c).collect();
        out.sort_by(|a, b| b.length.total_cmp(&a.length).then(a.curve.cmp(&b.curve)));
        out
    }

    /// The uncovered length of every cause.
    pub fn by_cause(&self) -> BTreeMap<UncoveredCause, f64> {
        let mut out = BTreeMap::new();
        for u in &self.uncovered {
            *out.entry(u.cause).or_insert(0.0) += u.length;
        }
        out
    }
}

impl Layout {
    /// The feature curves' length on arcs, and the rest by curve and cause
    /// ([`UncoveredCause`]); all zero and empty when there are no features.
    pub fn feature_coverage_detail(&self) -> FeatureCoverage {
        let m = &self.mesh;
        let arr = &self.arrangement;
        let features = &self.features;
        let on_arc = self.arc_edges();
        let mut curve_of = vec![NONE; m.n_edges()];
        for (c, curve) in features.curves().iter().enumerate() {
            for (u, v) in curve.segments() {
                // Either way round: a feature edge on the boundary has one half-edge.
                if let Some(e) = m.edge_between(u, v) {
                    curve_of[e as usize] = c as u32;
                }
            }
        }
        // The region of a feature edge: that of the triangles on both its sides.
        let region_of = |e: u32| -> Option<u32> {
            let h = m.edge_halfedge(e);
            let a = arr.face_region(m.face(h));
            let b = arr.face_region(m.face(m.twin(h)?));
            (a == b && a != NONE).then_some(a)
        };
        let edges: Vec<u32> = features.edges().collect();
        let edge_region: Vec<Option<u32>> = edges.iter().map(|&e| region_of(e)).collect();
        let inside = |v: u32| arr.vertex_region(v).is_some();
        let mut node_of_region = vec![NONE; arr.regions().len()];
        for n in &self.nodes {
            if let Some(slot) = node_of_region.get_mut(n.region as usize) {
                *slot = n.vertex;
            }
        }
        let mut region_edges: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (i, r) in edge_region.iter().enumerate() {
            if let Some(r) = r {
                region_edges.entry(*r).or_default().push(i);
            }
        }
        // Per region, its feature edges as a graph: its vertices numbered from 1, all
        // its vertices on the loops made one terminal 0 (where an arc leaves the region,
        // not a way on). An edge is on the node's piece if it joins the node without
        // passing the terminal, and on a way from the node to the border if it lies on
        // a simple path from the node to the terminal.
        let mut cause_in_region = vec![UncoveredCause::ArcElsewhere; edges.len()];
        let mut local = vec![NONE; m.n_vertices()];
        for (&r, list) in &region_edges {
            let mut vertices = Vec::new();
            let ends: Vec<[u32; 2]> = list
                .iter()
                .map(|&i| {
                    m.edge_vertices(edges[i]).map(|v| {
                        if !inside(v) {
                            return 0;
                        }
                        if local[v as usize] == NONE {
                            vertices.push(v);
                            local[v as usize] = vertices.len() as u32;
                        }
                        local[v as usize]
                    })
                })
                .collect();
            let node = node_of_region[r as usize];
            let s = if node == NONE {
                NONE
            } else {
                local[node as usize]
            };
            for &v in &vertices {
                local[v as usize] = NONE;
            }
            if s == NONE {
                for &i in list {
                    cause_in_region[i] = UncoveredCause::NotAtNode;
                }
                continue;
            }
            let mut pieces = UnionFind::new(vertices.len() + 1);
            for &[a, b] in &ends {
                if a != 0 && b != 0 {
                    pieces.union(a, b);
                }
            }
            let on_way = on_simple_paths(vertices.len() + 1, &ends, s, 0);
            let node_piece = pieces.find(s);
            for ((&i, &[a, b]), on) in list.iter().zip(&ends).zip(on_way) {
                let end = a.max(b);
                cause_in_region[i] = if end == 0 || pieces.find(end) != node_piece {
                    UncoveredCause::NotAtNode
                } else if !on {
                    UncoveredCause::DeadEnd
                } else {
                    UncoveredCause::ArcElsewhere
                };
            }
        }
        let mut out = FeatureCoverage::default();
        let mut uncovered: BTreeMap<(u32, UncoveredCause), f64> = BTreeMap::new();
        for (i, &e) in edges.iter().enumerate() {
            let length = m.edge_length(e);
            out.total += length;
            if on_arc[e as usize] {
                out.covered += length;
                continue;
            }
            let cause = match edge_region[i] {
                None => UncoveredCause::AlongLoop,
                Some(_) => cause_in_region[i],
            };
            *uncovered
                .entry((curve_of[e as usize], cause))
                .or_insert(0.0) += length;
        }
        out.uncovered = uncovered
            .into_iter()
            .map(|((curve, cause), length)| UncoveredFeature {
                curve,
                cause,
                length,
            })
            .collect();
        out
    }
}

/// Which edges of a multigraph on `0..n` lie on some simple path from `s` to `t`
/// (`s != t`). Such a path and an extra edge (s, t) make a simple cycle, and two edges
/// lie on a common simple cycle exactly when they are in the same biconnected
/// component: so the answer is the component of the extra edge, found by Tarjan's
/// depth-first search (iterative, with a stack of edges), in linear time.
fn on_simple_paths(n: usize, edges: &[[u32; 2]], s: u32, t: u32) -> Vec<bool> {
    let virtual_edge = edges.len();
    let mut adjacent: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
    for (id, &[a, b]) in edges.iter().chain(std::iter::once(&[s, t])).enumerate() {
        // A loop at one vertex is on no simple path.
        if a != b {
            adjacent[a as usize].push((b, id));
            adjacent[b as usize].push((a, id));
        }
    }
    let mut component = vec![usize::MAX; edges.len() + 1];
    let mut discovered = vec![0u32; n];
    let mut low = vec![0u32; n];
    let mut time = 1;
    let mut edge_stack: Vec<usize> = Vec::new();
    // Frames: vertex, the edge it was reached by, the next neighbour to look at.
    let mut frames: Vec<(u32, usize, usize)> = vec![(s, usize::MAX, 0)];
    discovered[s as usize] = time;
    low[s as usize] = time;
    let mut components = 0;
    while let Some(&mut (v, parent_edge, ref mut next)) = frames.last_mut() {
        if let Some(&(w, id)) = adjacent[v as usize].get(*next) {
            *next += 1;
            if id == parent_edge {
                continue;
            }
            if discovered[w as usize] == 0 {
                time += 1;
                discovered[w as usize] = time;
                low[w as usize] = time;
                edge_stack.push(id);
                frames.push((w, id, 0));
            } else if discovered[w as usize] < discovered[v as usize] {
                // A back edge up the tree.
                edge_stack.push(id);
                low[v as usize] = low[v as usize].min(discovered[w as usize]);
            }
            continue;
        }
        frames.pop();
        let Some(&(u, _, _)) = frames.last() else {
            break;
        };
        low[u as usize] = low[u as usize].min(low[v as usize]);
        if low[v as usize] >= discovered[u as usize] {
            // u separates v's subtree: the edges pushed since (u, v) are one component.
            while let Some(id) = edge_stack.pop() {
                component[id] = components;
                if id == parent_edge {
                    break;
                }
            }
            components += 1;
        }
    }
    let target = component[virtual_edge];
    (0..edges.len())
        .map(|id| target != usize::MAX && component[id] == target)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::on_simple_paths;
    use crate::test_rng::Lcg;

    /// Every simple path from `s` to `t`, enumerated: the edges on one.
    fn brute_force(n: usize, edges: &[[u32; 2]], s: u32, t: u32) -> Vec<bool> {
        fn walk(
            v: u32,
            t: u32,
            edges: &[[u32; 2]],
            visited: &mut Vec<bool>,
            path: &mut Vec<usize>,
            on: &mut [bool],
        ) {
            if v == t {
                for &id in path.iter() {
                    on[id] = true;
                }
                return;
            }
            for (id, &[a, b]) in edges.iter().enumerate() {
                let w = match (a == v, b == v) {
                    (true, false) => b,
                    (false, true) => a,
                    _ => continue,
                };
                if !visited[w as usize] {
                    visited[w as usize] = true;
                    path.push(id);
                    walk(w, t, edges, visited, path, on);
                    path.pop();
                    visited[w as usize] = false;
                }
            }
        }
        let mut on = vec![false; edges.len()];
        let mut visited = vec![false; n];
        visited[s as usize] = true;
        walk(s, t, edges, &mut visited, &mut Vec::new(), &mut on);
        on
    }

    #[test]
    fn edges_on_simple_paths_agree_with_enumeration() {
        let mut rng = Lcg(0x5eed_c0de);
        let mut some_off = 0;
        for _ in 0..3000 {
            let n = 2 + rng.below(7);
            let m = rng.below(11);
            let edges: Vec<[u32; 2]> = (0..m)
                .map(|_| [rng.below(n) as u32, rng.below(n) as u32])
                .collect();
            let s = rng.below(n) as u32;
            let t = (s + 1 + rng.below(n - 1) as u32) % n as u32;
            let expected = brute_force(n, &edges, s, t);
            assert_eq!(
                on_simple_paths(n, &edges, s, t),
                expected,
                "{n} vertices, {edges:?}, from {s} to {t}"
            );
            some_off += usize::from(expected.iter().any(|&x| !x) && expected.iter().any(|&x| x));
        }
        // The inputs mix edges on and off the paths, not only all or nothing.
        assert!(some_off > 500, "{some_off}");
    }
}
