//! Node placement: a regular node where its region is widest (on a feature where the
//! region holds one), a singular node at its singularity, on a feature close by, or
//! moved clear of the loops.

use crate::mesh::NONE;
use crate::ord_f64::OrdF64;
use crate::shortest_path::{ShortestPaths, Ties};

use super::CrowdedNode;
use super::embed::Embedder;
use super::search::Scratch;

impl Embedder<'_> {
    /// The vertex of every region's node, [`NONE`] where the region has no interior
    /// vertex (a thin region's node is placed later, with its arcs).
    pub(super) fn place_nodes(&self, vertex_region: &[u32], scratch: &mut Scratch) -> Vec<u32> {
        let mesh = self.mesh;
        let arr = self.arr;
        let n_regions = arr.regions().len();
        let dist_to_loops = self.distance_to_loops(vertex_region);
        let mut node_vertex = vec![NONE; n_regions];
        // A regular node sits where its region is widest, on a feature corner if the
        // region holds one, else on a feature if it holds one.
        let mut corner = vec![false; mesh.n_vertices()];
        for &c in self.features.corners() {
            corner[c as usize] = true;
        }
        let rank = |v: usize| {
            let feature = self.features.is_feature_vertex(v as u32);
            (corner[v] && feature, feature, OrdF64(dist_to_loops[v]))
        };
        for (v, &r) in vertex_region.iter().enumerate() {
            if r == NONE {
                continue;
            }
            let best = node_vertex[r as usize];
            if best == NONE || rank(v) > rank(best as usize) {
                node_vertex[r as usize] = v as u32;
            }
        }
        // A node with one singularity sits at it, or on a feature passing close by:
        // the field puts singularities a ring or two off the curves it follows, and an
        // irregular node off the feature would keep its arcs off it. Off features, it
        // moves away from the loops where the singularity is too close to them.
        let snap = self.options.feature_snap * self.field.mesh().mean_edge_length();
        let mut widest = vec![0.0f64; n_regions];
        for (v, &r) in vertex_region.iter().enumerate() {
            if r != NONE {
                widest[r as usize] = widest[r as usize].max(dist_to_loops[v]);
            }
        }
        let clearance = self.options.singular_node_clearance.clamp(0.0, 1.0);
        for (r, region) in arr.regions().iter().enumerate() {
            let r = r as u32;
            let sources: Vec<u32> = region
                .singularities
                .iter()
                .map(|&s| self.field.singularities()[s as usize].vertex)
                .filter(|&v| vertex_region[v as usize] == r)
                .collect();
            let at = match (sources.as_slice(), self.options.crowded_node) {
                ([], _) => continue,
                ([one], _) => *one,
                ([_, _, ..], CrowdedNode::Widest) => continue,
                ([first, _, ..], CrowdedNode::First) => *first,
                ([.., last], CrowdedNode::Last) => *last,
            };
            let snapped = self.nearest_feature_vertex(at, r, snap, vertex_region, &corner, scratch);
            let room = clearance * widest[r as usize];
            node_vertex[r as usize] = match snapped {
                Some(v) => v,
                None if dist_to_loops[at as usize] >= room => at,
                None => self.clear_of_loops(at, r, room, &dist_to_loops, vertex_region, scratch),
            };
        }
        node_vertex
    }

    /// The feature vertex of region `r` nearest to `from` (a corner of the curves if
    /// one is as near as the nearest vertex plus one edge), at most `radius` away along
    /// the region's edges; `None` if there is none.
    fn nearest_feature_vertex(
        &self,
        from: u32,
        r: u32,
        radius: f64,
        vertex_region: &[u32],
        corner: &[bool],
        scratch: &mut Scratch,
    ) -> Option<u32> {
        if self.features.is_empty() || radius <= 0.0 {
            return None;
        }
        let mesh = self.mesh;
        let mut found: Vec<(f64, u32)> = Vec::new();
        let paths = &mut scratch.paths;
        paths.reset();
        paths.run(
            [(from, 0.0)],
            |v, d, relax| {
                for h in mesh.outgoing(v) {
                    let w = mesh.head(h);
                    let length = mesh.edge_length(mesh.edge(h));
                    if vertex_region[w as usize] == r && d + length <= radius {
                        relax.reach(w, length, v);
                    }
                }
            },
            |v, d| {
                if self.features.is_feature_vertex(v) {
                    found.push((d, v));
                }
                false
            },
        );
        let &(nearest, _) = found.first()?;
        let slack = nearest + mesh.mean_edge_length();
        found
            .iter()
            .find(|&&(d, v)| d <= slack && corner[v as usize])
            .or(found.first())
            .map(|&(_, v)| v)
    }

    /// The vertex of region `r` nearest `from` along field-weighted paths in the region
    /// that is at least `room` from the loops (the lowest-numbered of equally near
    /// ones); `from` itself if the region has none reachable.
    fn clear_of_loops(
        &self,
        from: u32,
        r: u32,
        room: f64,
        dist_to_loops: &[f64],
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) -> u32 {
        self.shortest_paths(from, r, vertex_region, scratch);
        scratch
            .touched()
            .iter()
            .filter(|&&v| dist_to_loops[v as usize] >= room)
            .map(|&v| (OrdF64(scratch.dist(v)), v))
            .min()
            .map_or(from, |(_, v)| v)
    }

    /// Geodesic distance of every vertex to the nearest loop vertex.
    fn distance_to_loops(&self, vertex_region: &[u32]) -> Vec<f64> {
        let mesh = self.mesh;
        let mut paths = ShortestPaths::new(mesh.n_vertices(), Ties::LargestFirst);
        let loop_vertices =
            (0..mesh.n_vertices() as u32).filter(|&v| vertex_region[v as usize] == NONE);
        paths.run(
            loop_vertices.map(|v| (v, 0.0)),
            |v, _, relax| {
                for h in mesh.outgoing(v) {
                    relax.reach(mesh.head(h), mesh.edge_length(mesh.edge(h)), v);
                }
            },
            |_, _| false,
        );
        paths.into_dist()
    }
}
