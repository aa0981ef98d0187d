//! Where an arc crosses its loop segment: a vertex inside the segment with nothing but
//! its region's triangles on both sides, where a feature crosses it or else as cheap to reach
//! from the two nodes as can be.

use crate::arrange::Segment;

use super::combinatorics::Side;
use super::embed::Embedder;

impl Embedder<'_> {
    /// The pass of segment `s` through its interior vertex at path position `pos`: the
    /// half-edges by which the loop leaves and enters.
    pub(super) fn pass_halfedges(&self, loop_id: u32, pos: u32) -> Option<(u32, u32, u32)> {
        let path = &self.paths[loop_id as usize];
        let n = path.len();
        let p = pos as usize;
        let v = path[p];
        let out = self.mesh.halfedge_between(v, path[(p + 1) % n])?;
        let inc = self.mesh.halfedge_between(v, path[(p + n - 1) % n])?;
        Some((v, out, inc))
    }

    /// The outgoing half-edges of `v` strictly between `from` and `to`, counter-clockwise.
    pub(super) fn wedge(&self, from: u32, to: u32) -> Vec<u32> {
        let mut out = Vec::new();
        let mut h = from;
        for _ in 0..self.mesh.valence(self.mesh.tail(from)) {
            match self.mesh.rotate_ccw(h) {
                Some(next) if next != to => {
                    out.push(next);
                    h = next;
                }
                _ => break,
            }
        }
        out
    }

    /// Whether the loop's pass at `pos` has nothing but region faces on `side`: no
    /// other strand in the wedge, and it is the outermost strand on its two edges.
    fn clean_side(&self, loop_id: u32, pos: u32, side: Side) -> bool {
        let Some((_, out, inc)) = self.pass_halfedges(loop_id, pos) else {
            return false;
        };
        let wedge = match side {
            Side::Left => self.wedge(out, inc),
            Side::Right => self.wedge(inc, out),
        };
        // An arc needs an edge into the crossing vertex from this side.
        if wedge.is_empty()
            || wedge
                .iter()
                .any(|&h| self.arr.strands_on_edge(self.mesh.edge(h)) > 0)
        {
            return false;
        }
        let n = self.paths[loop_id as usize].len() as u32;
        // On the leaving edge, travel is along `out`; on the entering edge, against `inc`.
        let outermost = |h: u32, seg: u32, along: bool| {
            let e = self.mesh.edge(h);
            let list: Vec<(u32, u32)> = self.arr.edge_strands(e).collect();
            let canonical = self.mesh.edge_halfedge(e) == h;
            // Travel-left is the list's left iff travel runs along the canonical half-edge.
            let travel_along_canonical = canonical == along;
            let want_first = (side == Side::Left) == travel_along_canonical;
            let end = if want_first {
                list.first()
            } else {
                list.last()
            };
            end == Some(&(loop_id, seg))
        };
        outermost(out, pos, true) && outermost(inc, (pos + n - 1) % n, false)
    }

    /// The path position of vertex `m` among segment `s`'s interior vertices.
    pub(super) fn position_of(&self, s: &Segment, m: u32) -> Option<u32> {
        let path = &self.paths[s.loop_id as usize];
        let n = path.len() as u32;
        (0..s.interior)
            .map(|k| (s.first + k) % n)
            .find(|&p| path[p as usize] == m)
    }

    /// The vertex where the arc of segment `s` crosses it: among the vertices inside it
    /// that are clean on their sides with triangles, a feature's crossing within
    /// [`LayoutOptions::feature_crossing_slack`](super::LayoutOptions) of the cheapest,
    /// else the one that makes the arc cheapest (distances from the nodes in
    /// `node_dist`), else the middle one.
    pub(super) fn crossing_position(
        &self,
        s: &Segment,
        node_dist: &[f64],
        vertex_region: &[u32],
    ) -> Option<u32> {
        let mesh = self.mesh;
        let path = &self.paths[s.loop_id as usize];
        let n = path.len() as u32;
        let thin = |r: u32| self.arr.regions()[r as usize].faces == 0;
        let positions: Vec<u32> = (0..s.interior).map(|k| (s.first + k) % n).collect();
        // Arc length along the segment, to aim for its middle.
        let mut along = Vec::with_capacity(positions.len());
        let mut total = 0.0;
        let mut prev = path[((s.first + n - 1) % n) as usize];
        for &p in &positions {
            let v = path[p as usize];
            total += (mesh.position(v) - mesh.position(prev)).length();
            along.push(total);
            prev = v;
        }
        let last = path[((s.first + s.interior) % n) as usize];
        total += (mesh.position(last) - mesh.position(prev)).length();
        // The cost of reaching the crossing vertex at `p` from the node on `side`, and
        // whether a feature crosses the loop there: an edge of the wedge into `p` is a
        // feature edge whose far end the node reaches.
        let entry = |p: u32, side: Side, region: u32| -> (f64, bool) {
            if thin(region) {
                return (0.0, false);
            }
            let Some((_, out, inc)) = self.pass_halfedges(s.loop_id, p) else {
                return (f64::INFINITY, false);
            };
            let wedge = match side {
                Side::Left => self.wedge(out, inc),
                Side::Right => self.wedge(inc, out),
            };
            let mut cost = f64::INFINITY;
            let mut feature = false;
            for &h in &wedge {
                let w = mesh.head(h) as usize;
                if vertex_region[w] != region {
                    continue;
                }
                let e = mesh.edge(h);
                cost = cost.min(node_dist[w] + self.edge_weight[e as usize]);
                feature |= node_dist[w].is_finite() && self.features.is_feature_edge(e);
            }
            (cost, feature)
        };
        let candidates: Vec<(u32, f64, f64, bool)> = positions
            .iter()
            .zip(&along)
            .filter(|&(&p, _)| {
                (thin(s.left) || self.clean_side(s.loop_id, p, Side::Left))
                    && (thin(s.right) || self.clean_side(s.loop_id, p, Side::Right))
            })
            .map(|(&p, &a)| {
                let (left, left_feature) = entry(p, Side::Left, s.left);
                let (right, right_feature) = entry(p, Side::Right, s.right);
                let feature = left_feature && right_feature;
                (p, left + right, (a - 0.5 * total).abs(), feature)
            })
            .collect();
        let least = candidates
            .iter()
            .map(|c| c.1)
            .filter(|c| c.is_finite())
            .fold(f64::INFINITY, f64::min);
        candidates
            .into_iter()
            .map(|(p, cost, off_middle, feature)| {
                // A feature's crossing nearly as cheap as the cheapest crossing wins:
                // the arcs then run on the feature through the loop.
                let preferred = feature && cost <= self.options.feature_crossing_slack * least;
                // Unreachable crossings last, then preferred ones, then the cheapest,
                // then the most central.
                (
                    cost.is_infinite(),
                    !preferred,
                    if cost.is_finite() { cost } else { 0.0 },
                    off_middle,
                    p,
                )
            })
            .min_by(|a, b| {
                a.0.cmp(&b.0)
                    .then(a.1.cmp(&b.1))
                    .then(a.2.total_cmp(&b.2))
                    .then(a.3.total_cmp(&b.3))
            })
            .map(|(_, _, _, _, p)| path[p as usize])
    }
}
