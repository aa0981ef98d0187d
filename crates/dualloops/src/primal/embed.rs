//! The embedding driver: places the nodes, traces the arcs region by region, cuts the
//! regions into sectors and gives every sector to its patch.

use crate::arrange::Arrangement;
use crate::features::Features;
use crate::field::CrossField;
use crate::mesh::{NONE, TriMesh};
use crate::union_find::UnionFind;

use super::boundary::{BoundaryWalk, off_the_boundary};
use super::combinatorics::{Combinatorics, SegmentEnds, Side, region_cycle};
use super::deviation::edge_deviation;
use super::search::Scratch;
use super::{LayoutOptions, LayoutProblem, LayoutWarning};

/// What the embedding produces.
pub(super) struct Embedding {
    pub(super) node_vertex: Vec<u32>,
    /// Per refined edge, whether an arc runs along it.
    pub(super) cut: Vec<bool>,
    pub(super) arc_paths: Vec<Vec<u32>>,
    pub(super) face_patch: Vec<u32>,
    pub(super) corner_deviation: f64,
}

/// Traces the arcs in every region and cuts the regions into sectors.
pub(super) struct Embedder<'a> {
    pub(super) field: &'a CrossField,
    pub(super) features: &'a Features,
    pub(super) mesh: &'a TriMesh,
    pub(super) face_parent: &'a [u32],
    pub(super) arr: &'a Arrangement,
    pub(super) paths: &'a [Vec<u32>],
    pub(super) options: &'a LayoutOptions,
    /// Per refined edge, its c: length × (1 + w · deviation / 45°).
    pub(super) edge_weight: Vec<f64>,
    pub(super) problems: Vec<LayoutProblem>,
    pub(super) warnings: Vec<LayoutWarning>,
    /// Whether every arc half was traced and every sector found its one patch.
    pub(super) complete: bool,
}

impl Embedder<'_> {
    /// Fills [`Embedder::edge_weight`]: cheap along the field and on features, so that
    /// shortest paths follow them.
    pub(super) fn edge_weights(&mut self) {
        let mesh = self.mesh;
        self.edge_weight = (0..mesh.n_edges() as u32)
            .map(|e| {
                let h = mesh.edge_halfedge(e);
                let d = mesh.halfedge_vector(h);
                let dev = edge_deviation(mesh, self.field, self.face_parent, h, d);
                let w = d.length()
                    * (1.0 + self.options.field_weight * dev / std::f64::consts::FRAC_PI_4);
                if self.features.is_feature_edge(e) {
                    w * self.options.feature_weight
                } else {
                    w
                }
            })
            .collect();
    }

    /// Places the nodes and traces the arcs of `comb` on the refined surface, and gives
    /// every triangle its patch; what fails goes to [`Embedder::problems`].
    pub(super) fn embed(&mut self, comb: &Combinatorics) -> Embedding {
        let mesh = self.mesh;
        let arr = self.arr;
        let n_regions = arr.regions().len();
        let segments = arr.segment_list();
        // Interior vertices (no loop passes) per region.
        let vertex_region: Vec<u32> = (0..mesh.n_vertices() as u32)
            .map(|v| arr.vertex_region(v).unwrap_or(NONE))
            .collect();
        let search_region = off_the_boundary(mesh, &vertex_region);
        // Node vertices: half-discs' on their boundary interval.
        let mut scratch = Scratch::new(mesh.n_vertices());
        let mut node_vertex = self.place_nodes(&search_region, &mut scratch);
        let walk = BoundaryWalk::new(mesh);
        self.place_boundary_nodes(&walk, &vertex_region, &mut node_vertex);
        // Field-weighted distances from every node through its region (every interior
        // vertex lies in one region, so one array holds them all).
        let mut node_dist = vec![f64::INFINITY; mesh.n_vertices()];
        for (r, &node) in node_vertex.iter().enumerate() {
            if node == NONE || comb.nodes[r].thin {
                continue;
            }
            self.shortest_paths(node, r as u32, &search_region, &mut scratch);
            for &v in scratch.touched() {
                node_dist[v as usize] = scratch.dist(v);
            }
        }
        // The crossing vertex of every segment: an interior vertex clean on its sides
        // with triangles, on the shortest way between the two nodes.
        let crossing: Vec<Option<u32>> = segments
            .iter()
            .map(|s| self.crossing_position(s, &node_dist, &search_region))
            .collect();
        // Sides of every region: (segment, side), the paths' end segments numbered after
        // the segments (their arcs run along the boundary, traced below).
        let mut region_sides: Vec<Vec<(u32, Side)>> = vec![Vec::new(); n_regions];
        let sides = segments
            .iter()
            .map(|s| (s.left, s.right))
            .chain(arr.end_segments().iter().map(|s| (s.left, s.right)));
        for (id, (left, right)) in sides.enumerate() {
            region_sides[left as usize].push((id as u32, Side::Left));
            region_sides[right as usize].push((id as u32, Side::Right));
        }
        // Spokes: per segment side, the path from the node to the crossing vertex.
        let mut spokes: Vec<[Vec<u32>; 2]> = vec![[Vec::new(), Vec::new()]; segments.len()];
        let mut spoke_edge = vec![false; mesh.n_edges()];
        let mut split_cells: Vec<(u32, u32)> = Vec::new();
        let mut missing = 0usize;
        let mut no_crossing = 0usize;
        let mut shared_regions = 0usize;
        let mut not_cycles = 0usize;
        let mut no_node = 0usize;
        let ends = SegmentEnds::new(arr);
        let mut scratch = Scratch::new(mesh.n_vertices());
        for (r, sides) in region_sides.iter().enumerate() {
            let thin = comb.nodes[r].thin;
            if thin {
                // A node on the loops: the crossing vertex of its first segment.
                let v = sides
                    .iter()
                    .find_map(|&(s, _)| crossing.get(s as usize).copied().flatten())
                    .unwrap_or(NONE);
                node_vertex[r] = v;
                no_node += usize::from(v == NONE);
                for &(s, side) in sides {
                    if let Some(m) = crossing.get(s as usize).copied().flatten() {
                        spokes[s as usize][side as usize] = self.thin_path(r as u32, v, m);
                    }
                }
                continue;
            }
            let node = node_vertex[r];
            if node == NONE {
                no_node += 1;
                missing += sides.len();
                continue;
            }
            // Targets: per side in counter-clockwise order around the region, the
            // crossing vertex and the wedge edges into it.
            let cycle = match region_cycle(arr, &ends, sides) {
                Some(c) => c,
                None => {
                    not_cycles += 1;
                    sides.clone()
                }
            };
            let mut targets: Vec<(u32, Side, u32, Vec<u32>)> = Vec::new();
            for &(s, side) in &cycle {
                let Some(seg) = segments.get(s as usize) else {
                    continue; // an end segment: its arc lies on the boundary
                };
                let found = crossing[s as usize].and_then(|m| {
                    let pos = self.position_of(seg, m)?;
                    let (_, out, inc) = self.pass_halfedges(seg.loop_id, pos)?;
                    let wedge = match side {
                        Side::Left => self.wedge(out, inc),
                        Side::Right => self.wedge(inc, out),
                    };
                    Some((m, wedge))
                });
                match found {
                    Some((m, wedge)) => targets.push((s, side, m, wedge)),
                    None => no_crossing += 1,
                }
            }
            let (paths, disjoint) =
                self.region_spokes(node, r as u32, &targets, &search_region, &mut scratch);
            shared_regions += usize::from(!disjoint);
            for ((s, side, m, _), found) in targets.iter().zip(paths) {
                let Some((mut path, h)) = found else {
                    missing += 1;
                    continue;
                };
                path.push(*m);
                for w in path.windows(2) {
                    if let Some(e) = mesh.halfedge_between(w[0], w[1]) {
                        spoke_edge[mesh.edge(e) as usize] = true;
                    }
                }
                split_cells.push((*m, arr.corner_cell(h)));
                spokes[*s as usize][*side as usize] = path;
            }
        }
        let boundary_arcs = self.boundary_arcs(&walk, &vertex_region, &node_vertex);
        let no_boundary_arc = boundary_arcs.iter().filter(|a| a.is_none()).count();
        if shared_regions > 0 {
            self.warnings.push(LayoutWarning::SharedArcStarts {
                nodes: shared_regions,
            });
        }
        for (count, problem) in [
            (no_node, LayoutProblem::NoNodeVertex { regions: no_node }),
            (
                not_cycles,
                LayoutProblem::BoundaryNotCycle {
                    regions: not_cycles,
                },
            ),
            (missing, LayoutProblem::NoArcPath { halves: missing }),
            (
                no_boundary_arc,
                LayoutProblem::NoBoundaryArc {
                    arcs: no_boundary_arc,
                },
            ),
            (
                no_crossing,
                LayoutProblem::NoCrossingVertex {
                    halves: no_crossing,
                },
            ),
        ] {
            if count > 0 {
                self.problems.push(problem);
            }
        }
        // Sectors: faces joined across edges without strands or spokes, and through vertex
        // cells, except the cells a spoke ends in.
        let mut dsu = UnionFind::new(mesh.n_faces());
        for e in 0..mesh.n_edges() as u32 {
            let h = mesh.edge_halfedge(e);
            if let Some(t) = mesh
                .twin(h)
                .filter(|_| arr.strands_on_edge(e) == 0 && !spoke_edge[e as usize])
            {
                dsu.union(mesh.face(h), mesh.face(t));
            }
        }
        split_cells.sort_unstable();
        for v in 0..mesh.n_vertices() as u32 {
            if vertex_region[v as usize] != NONE {
                continue;
            }
            let mut by_cell: Vec<(u32, u32)> = mesh
                .outgoing(v)
                .map(|h| (arr.corner_cell(h), mesh.face(h)))
                .collect();
            by_cell.sort_unstable();
            for w in by_cell.windows(2) {
                if w[0].0 == w[1].0 && split_cells.binary_search(&(v, w[0].0)).is_err() {
                    dsu.union(w[0].1, w[1].1);
                }
            }
        }
        // Each sector goes to the patch of the corner it holds.
        let mut root_patch = vec![NONE; mesh.n_faces()];
        let mut thin_corners = 0usize;
        let mut claimed_twice = 0usize;
        for (x, it) in arr.intersection_list().iter().enumerate() {
            for q in 0..4 {
                let (cell, r) = (it.corner_cells[q], it.corner_regions[q]);
                if comb.nodes[r as usize].thin {
                    continue;
                }
                let face = mesh
                    .outgoing(it.vertex)
                    .find(|&h| arr.corner_cell(h) == cell)
                    .map(|h| mesh.face(h));
                let Some(f) = face else {
                    thin_corners += 1;
                    continue;
                };
                let root = dsu.find(f) as usize;
                if root_patch[root] != NONE && root_patch[root] != x as u32 {
                    claimed_twice += 1;
                }
                root_patch[root] = x as u32;
            }
        }
        self.complete = no_node == 0
            && not_cycles == 0
            && missing == 0
            && no_boundary_arc == 0
            && no_crossing == 0
            && thin_corners == 0
            && claimed_twice == 0;
        if thin_corners > 0 {
            self.problems.push(LayoutProblem::EmptyCorners {
                corners: thin_corners,
            });
        }
        if claimed_twice > 0 {
            self.problems.push(LayoutProblem::SectorsClaimedTwice {
                sectors: claimed_twice,
            });
        }
        let face_patch: Vec<u32> = (0..mesh.n_faces() as u32)
            .map(|f| root_patch[dsu.find(f) as usize])
            .collect();
        // Arc paths: from the left node to the crossing vertex, then on to the right node.
        let arc_paths: Vec<Vec<u32>> = spokes
            .into_iter()
            .map(|[mut path, right]| {
                let mut back = right.into_iter().rev();
                if path.is_empty() || path.last() == back.next().as_ref() {
                    path.extend(back);
                } else {
                    path.clear();
                }
                path
            })
            .chain(boundary_arcs.into_iter().map(Option::unwrap_or_default))
            .collect();
        let corner_deviation = self.corner_deviation(comb, &node_vertex, &face_patch, &mut dsu);
        // A node with no place of its own (counted in `no_node`) still sits on its region,
        // so that an invalid layout can be drawn: a missing vertex would be an index.
        for (r, v) in node_vertex.iter_mut().enumerate() {
            if *v == NONE
                && let Some(w) = arr.region_vertex(mesh, r as u32)
            {
                *v = w;
            }
        }
        Embedding {
            node_vertex,
            cut: spoke_edge,
            arc_paths,
            face_patch,
            corner_deviation,
        }
    }
}
