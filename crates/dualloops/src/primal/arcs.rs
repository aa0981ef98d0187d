//! The arc halves of a region, from its node to the crossing vertices of its sides, by
//! three strategies in turn: disjoint paths traced one by one, disjoint paths as one
//! min-cost flow, or branches of one shortest-path tree; and the arcs of thin regions,
//! along the loops.

use crate::disjoint;
use crate::mesh::NONE;

use super::combinatorics::Side;
use super::embed::Embedder;
use super::search::Scratch;

/// An arc half: its path from the node to the vertex before the crossing vertex, and
/// the wedge half-edge from the crossing vertex back to that vertex.
pub(super) type Spoke = (Vec<u32>, u32);

impl Embedder<'_> {
    /// The arc halves of a region: for every target (a segment side, its crossing
    /// vertex and the wedge edges into it), a path from `node` to the vertex before the
    /// crossing vertex and the wedge half-edge used. Traced one after another, nearest
    /// first, each avoiding the vertices of those before, so that they are disjoint but
    /// for the node (disjoint paths from one point to the rim of a disc never cross and
    /// leave it in the rim's order). If every order fails, a min-cost flow finds
    /// disjoint ones wherever the region has room for them ([`Embedder::flow_spokes`]).
    /// Failing that too, all come from one shortest-path tree (never crossing, but
    /// sharing their first edges); the flag says whether they are disjoint.
    pub(super) fn region_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) -> (Vec<Option<Spoke>>, bool) {
        let mesh = self.mesh;
        // The tree: all from one search.
        scratch.unblock_all();
        self.shortest_paths(node, r, vertex_region, scratch);
        let tree: Vec<Option<(f64, u32)>> = targets
            .iter()
            .map(|t| self.best_entry(scratch, r, &t.3, vertex_region))
            .collect();
        let tree_paths: Vec<Option<(Vec<u32>, u32)>> = tree
            .iter()
            .map(|b| b.map(|(_, h)| (scratch.path_to(mesh.head(h)), h)))
            .collect();
        // Start with the nearest target, then go on counter-clockwise; failing that,
        // start with each of the others, then let arcs pass the node's neighbours.
        let k = targets.len();
        let mut starts: Vec<usize> = (0..k).collect();
        starts.sort_by(|&a, &b| {
            let dist = |i: usize| tree[i].map_or(f64::INFINITY, |x| x.0);
            dist(a).total_cmp(&dist(b)).then(a.cmp(&b))
        });
        for radial in [true, false] {
            for &first in &starts {
                let found =
                    self.disjoint_spokes(node, r, targets, vertex_region, scratch, first, radial);
                scratch.unblock_all();
                if let Some(paths) = found {
                    return (paths, true);
                }
            }
        }
        if let Some(paths) = self.flow_spokes(node, r, targets, vertex_region) {
            return (paths, true);
        }
        (tree_paths, false)
    }

    /// Disjoint arc halves of least total cost, all at once (module `disjoint`): found
    /// wherever the region has room for them, where tracing them one by one can block
    /// itself.
    fn flow_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
    ) -> Option<Vec<Option<Spoke>>> {
        let mesh = self.mesh;
        // The region's vertices reachable from the node, numbered in the order found.
        let mut local: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        let mut vertices = vec![node];
        local.insert(node, 0);
        let mut i = 0;
        while i < vertices.len() {
            let v = vertices[i];
            i += 1;
            for w in mesh.one_ring(v) {
                if vertex_region[w as usize] == r && !local.contains_key(&w) {
                    local.insert(w, vertices.len() as u32);
                    vertices.push(w);
                }
            }
        }
        let adjacency: Vec<Vec<(u32, f64)>> = vertices
            .iter()
            .map(|&v| {
                mesh.outgoing(v)
                    .filter_map(|h| {
                        let w = local.get(&mesh.head(h))?;
                        Some((*w, self.edge_weight[mesh.edge(h) as usize]))
                    })
                    .collect()
            })
            .collect();
        // Per target, the entries from the region (vertex, cost), and the wedge edges
        // they are, to name the one the flow took.
        let (entries, kept): (Vec<Vec<_>>, Vec<Vec<u32>>) = targets
            .iter()
            .map(|t| {
                t.3.iter()
                    .filter_map(|&h| {
                        let u = local.get(&mesh.head(h))?;
                        Some(((*u, self.edge_weight[mesh.edge(h) as usize]), h))
                    })
                    .unzip()
            })
            .unzip();
        let paths = disjoint::disjoint_paths(&adjacency, 0, &entries)?;
        Some(
            paths
                .into_iter()
                .zip(&kept)
                .map(|((path, entry), wedge)| {
                    let path = path.iter().map(|&v| vertices[v as usize]).collect();
                    Some((path, wedge[entry]))
                })
                .collect(),
        )
    }

    /// One attempt at disjoint arc halves, from target `first` on counter-clockwise:
    /// every arc leaves the node after the one before, leaving an edge for each still
    /// to come; `radial` keeps arcs off the node's other neighbours.
    #[allow(clippy::too_many_arguments)]
    fn disjoint_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
        scratch: &mut Scratch,
        first: usize,
        radial: bool,
    ) -> Option<Vec<Option<Spoke>>> {
        let mesh = self.mesh;
        let k = targets.len();
        let fan: Vec<u32> = mesh.outgoing(node).collect();
        let d = fan.len();
        if d < k {
            return None;
        }
        let mut paths: Vec<Option<(Vec<u32>, u32)>> = vec![None; k];
        let mut departures: Vec<usize> = Vec::new();
        for step in 0..k {
            let i = (first + step) % k;
            let allowed: Vec<u32> = match (departures.first(), departures.last()) {
                (Some(&a1), Some(&prev)) => {
                    let span = (a1 + d - prev) % d;
                    let span = if span == 0 { d } else { span };
                    let max_off = span as i64 - 1 - (k - 1 - step) as i64;
                    (1..=max_off.max(0) as usize)
                        .map(|o| mesh.head(fan[(prev + o) % d]))
                        .collect()
                }
                _ => fan.iter().map(|&h| mesh.head(h)).collect(),
            };
            self.shortest_paths_from(node, &allowed, radial, r, vertex_region, scratch);
            let (_, h) = self.best_entry(scratch, r, &targets[i].3, vertex_region)?;
            let path = scratch.path_to(mesh.head(h));
            let dep = path
                .get(1)
                .and_then(|&w| fan.iter().position(|&g| mesh.head(g) == w))?;
            departures.push(dep);
            for &v in &path[1..] {
                scratch.block(v);
            }
            paths[i] = Some((path, h));
        }
        Some(paths)
    }

    /// The cheapest way into a crossing vertex: a wedge edge from a reached, unblocked
    /// interior vertex of region `r`.
    fn best_entry(
        &self,
        scratch: &Scratch,
        r: u32,
        wedge: &[u32],
        vertex_region: &[u32],
    ) -> Option<(f64, u32)> {
        let mesh = self.mesh;
        wedge
            .iter()
            .filter_map(|&h| {
                let u = mesh.head(h);
                let d = scratch.dist(u);
                (vertex_region[u as usize] == r && d.is_finite() && !scratch.is_blocked(u))
                    .then(|| (d + self.edge_weight[mesh.edge(h) as usize], h))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// A path from `from` to `to` along the edges that border thin region `r`.
    pub(super) fn thin_path(&self, r: u32, from: u32, to: u32) -> Vec<u32> {
        let mesh = self.mesh;
        if from == NONE {
            return vec![to];
        }
        let borders =
            |e: u32| (0..=self.arr.strands_on_edge(e)).any(|j| self.arr.gap_region(e, j) == r);
        let mut parent = std::collections::HashMap::new();
        parent.insert(from, from);
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(v) = queue.pop_front() {
            if v == to {
                break;
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                if !parent.contains_key(&w) && borders(mesh.edge(h)) {
                    parent.insert(w, v);
                    queue.push_back(w);
                }
            }
        }
        if !parent.contains_key(&to) {
            return vec![from, to];
        }
        let mut path = vec![to];
        let mut v = to;
        while v != from {
            v = parent[&v];
            path.push(v);
        }
        path.reverse();
        path
    }
}
