//! Dual paths on surfaces with boundary (issue 28): the open counterpart of the minimal
//! loops of section 5.1.
//!
//! # The extension, as far as it is built
//!
//! On a surface with boundary the cross field has one direction along the boundary
//! ([`crate::features::Boundary`]), so at every boundary vertex that is not a corner
//! exactly one M4 sheet points out of the surface: its *exit* sheet
//! ([`BoundaryExits`]). Besides closed loops, the dual structure then has *paths*
//! that run from boundary to boundary and cross it transversally, as loops cross
//! feature curves. In the primal layout a path's two end segments are dual to boundary
//! arcs, and the boundary pieces between consecutive path ends are the boundary nodes.
//!
//! The minimal path through a lifted vertex (v, s) is the cheapest way out of the
//! surface from (v, s) plus the cheapest from (v, s + 2): the two halves of a curve
//! through v in direction s, each found by the loop search's front with an exit as its
//! goal instead of the start ([`LoopSearch::minimal_path`]). A path touches the
//! boundary only at its two ends: a front neither enters a boundary vertex on another
//! sheet nor takes a graph edge whose support passes one. Corners are branch points and
//! no exit.
//!
//! Paths are obstacles like loops ([`super::Obstacles::add_path`]): no later loop or
//! path crosses one on M2, their ends hold no pass, and no later path ends where one
//! does (the arrangement could not order two ends at one vertex). Loops on a surface
//! with boundary keep off it ([`LoopSearch::inside`]).
//!
//! The arrangement of loops and paths ([`crate::arrange::Arrangement::with_paths`])
//! counts the regions' boundary intervals: the pieces of the surface's boundary between
//! consecutive path ends (a boundary loop with no end on it is one interval, a
//! circle). A region with χ its Euler characteristic, b the intervals it touches and k
//! the intersections on its border is a valid layout node when it is a disc (χ = 1)
//! with b ≤ 1 and holds index 4χ − 2b − k quarter turns, the boundary corners on its
//! interval counted: Theorem 4.1 for b = 0, and 2 − k for a half-disc (a node on the
//! boundary: a 90° corner of index ¼ has one patch, a flat boundary node two, a 270°
//! corner three). A plate needs one path per direction; an annulus a radial path and a
//! loop around, which leaves two regions, each touching one circle (k = 2: the one
//! intersection twice), and one patch.
//!
//! # The rest of the extension, stage by stage
//!
//! - **Separation** ([`crate::separate`]). The indicators between two singularities
//!   (boundary corners among them) as on a closed surface, plus one per interior
//!   singularity towards the boundary: a half-disc's node lies on the boundary, so no
//!   region touching it may hold an interior singularity. The greedy's candidates are
//!   the minimal loops kept inside and the minimal paths through the starts along an
//!   indicator, the cheaper taken (a tie to the loop). The post-validation adds, per
//!   region touching the boundary, a dual path from each interior singularity in it to
//!   the boundary, and one between two of its intervals where it touches several.
//! - **The primal layout** ([`crate::primal::build_layout`], which takes loops and
//!   paths): half-disc nodes on their interval, at its corner if it has one; the end
//!   segments' arcs along the boundary; one patch per intersection, V − E + F = χ(M).
//! - **The quad mesh** ([`crate::quadmesh`]). Vertices on the boundary slide along it
//!   as feature vertices slide along their lines, and are never released from it;
//!   corners stay fixed. The quad mesh keeps every boundary loop.

use super::search::{Arrival, Goal, path_to, within_rings, without_interior_spikes};
use super::{LoopSearch, SearchScratch};
use crate::covering::Covering;
use crate::field::CrossField;
use crate::mesh::{NONE, TriMesh};

/// Where dual paths may leave the surface: per boundary vertex, its exit sheet.
#[derive(Debug, Clone)]
pub struct BoundaryExits {
    /// Per vertex: bit s set if sheet s of M4 leaves the surface there.
    exits: Vec<u8>,
    /// Per vertex: on the boundary.
    boundary: Vec<bool>,
    /// Per vertex: within the graph radius of the boundary, so that the support of an
    /// edge from it may pass a boundary vertex.
    near: Vec<bool>,
}

impl BoundaryExits {
    /// The exits of `field`'s mesh, for a propagation graph of radius `k_ring`.
    ///
    /// The exit sheet at a boundary vertex is the one whose direction, in the vertex's
    /// reference face (that of its outgoing boundary half-edge), points out of the
    /// surface within 45° of the outward normal of that boundary edge. The field is
    /// aligned with the boundary, so there is one. Branch points (corners, and any
    /// singular boundary vertex) have none.
    pub fn new(field: &CrossField, covering: &Covering, k_ring: u32) -> BoundaryExits {
        let mesh = field.mesh();
        let n = mesh.n_vertices();
        let mut exits = vec![0u8; n];
        let boundary: Vec<bool> = (0..n as u32).map(|v| mesh.is_boundary_vertex(v)).collect();
        for v in (0..n as u32).filter(|&v| boundary[v as usize]) {
            if covering.is_branch_point(v) {
                continue;
            }
            let h = mesh.vertex_halfedge(v);
            let f = h / 3;
            let along = mesh.position(mesh.head(h)) - mesh.position(v);
            // The face lies to the left of its boundary half-edge (counter-clockwise
            // seen from outside), so along × normal points away from it.
            let outward = along.cross(mesh.face_normal(f)).normalize_or_zero();
            for s in 0..4u8 {
                let d = field.direction(f, covering.direction_in_face(h, s));
                if d.dot(outward) > std::f64::consts::FRAC_1_SQRT_2 {
                    exits[v as usize] |= 1 << s;
                }
            }
        }
        let near = within_rings(
            mesh,
            (0..n as u32).filter(|&v| boundary[v as usize]),
            k_ring,
        );
        BoundaryExits {
            exits,
            boundary,
            near,
        }
    }

    /// Whether a path leaves the surface at `v` on sheet `s`.
    #[inline]
    pub fn is_exit(&self, v: u32, s: u8) -> bool {
        self.exits
            .get(v as usize)
            .is_some_and(|&x| x & (1 << (s % 4)) != 0)
    }

    /// Whether `v` lies on the boundary.
    #[inline]
    pub fn is_boundary(&self, v: u32) -> bool {
        self.boundary.get(v as usize).copied().unwrap_or(false)
    }

    /// Whether the support of graph edge `e` from `v` passes no boundary vertex between
    /// its ends (supports of edges out of vertices far from the boundary are not walked).
    pub(super) fn support_inside(
        &self,
        search: &LoopSearch<'_>,
        v: u32,
        e: u32,
        support: &mut Vec<u32>,
    ) -> bool {
        if !self.near[v as usize] {
            return true;
        }
        support.clear();
        search.graph().support(e, support);
        let mesh = search.mesh();
        support
            .iter()
            .skip(1)
            .all(|&h| !self.boundary[mesh.tail(h) as usize])
    }

    /// The number of boundary vertices with an exit (0 on a closed surface).
    pub fn count(&self) -> usize {
        self.exits.iter().filter(|&&x| x != 0).count()
    }
}

/// A dual path: an admissible edge path on M4 from one boundary vertex to another,
/// entering the surface at its first vertex and leaving it at its last, touching the
/// boundary nowhere else.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryPath {
    /// The mesh vertices of the path in order, from boundary to boundary; consecutive
    /// vertices share a mesh edge.
    pub vertices: Vec<u32>,
    /// The M4 sheet at each vertex, in the path's direction: the last is an exit sheet
    /// ([`BoundaryExits::is_exit`]), the first plus 2 is one.
    pub sheets: Vec<u8>,
    /// The propagation-graph edges from `start` to the last vertex.
    pub forward: Vec<u32>,
    /// The propagation-graph edges from `start` on the opposite sheet (s + 2) to the
    /// first vertex.
    pub backward: Vec<u32>,
    /// The lifted vertex the path was searched through.
    pub start: (u32, u8),
    /// Its c_α cost: the weights of `forward` and `backward`.
    pub cost: f64,
}

impl BoundaryPath {
    /// The boundary vertices where the path enters and leaves the surface.
    pub fn ends(&self) -> [u32; 2] {
        [
            self.vertices.first().copied().unwrap_or(0),
            self.vertices.last().copied().unwrap_or(0),
        ]
    }

    /// The length of the embedded edge path.
    pub fn edge_path_length(&self, mesh: &TriMesh) -> f64 {
        self.vertices
            .windows(2)
            .map(|w| mesh.position(w[0]).distance(mesh.position(w[1])))
            .sum()
    }
}

/// A path's goal: an exit of the surface, touching the boundary nowhere else.
struct Exit<'a> {
    exits: &'a BoundaryExits,
    /// A boundary vertex not to end at: where the path's other half ends.
    avoid: u32,
}

impl Goal for Exit<'_> {
    #[inline]
    fn may_lead(
        &self,
        search: &LoopSearch<'_>,
        v: u32,
        e: u32,
        t: u32,
        _: u8,
        support: &mut Vec<u32>,
    ) -> bool {
        // No path ends where another one does, or where its own other half does (the
        // arrangement could not order two ends at one vertex).
        if self.exits.is_boundary(t)
            && (t == self.avoid || search.obstacles().is_some_and(|o| o.is_path_end(t)))
        {
            return false;
        }
        self.exits.support_inside(search, v, e, support)
    }

    #[inline]
    fn arrives(&self, _: u32, t: u32, ts: u8) -> Arrival {
        if !self.exits.boundary[t as usize] {
            Arrival::Passes
        } else if self.exits.is_exit(t, ts) {
            Arrival::Arrives
        } else {
            Arrival::Refused
        }
    }
}

impl LoopSearch<'_> {
    /// The c_α-minimal dual path through lifted vertex (`vertex`, `sheet`) that leaves
    /// the surface at two of `exits`, if there is one cheaper than `bound` (no bound:
    /// `f64::INFINITY`). The backward half does not end where the forward one does, nor
    /// either where a path among the obstacles ends. The obstacles apply as to loops; the parity constraint
    /// ([`LoopSearch::crossing_odd`]) and the return classes do not: with the former
    /// there is no path. `None` for a start on the boundary or at a branch point.
    pub fn minimal_path(
        &self,
        vertex: u32,
        sheet: u8,
        exits: &BoundaryExits,
        bound: f64,
        scratch: &mut SearchScratch,
    ) -> Option<BoundaryPath> {
        let n = self.graph().n_vertices();
        if self.has_parity()
            || vertex as usize >= n
            || sheet > 3
            || exits.boundary.len() != n
            || exits.is_boundary(vertex)
            || self.covering().is_branch_point(vertex)
            || self.refuses_start(vertex, sheet)
        {
            return None;
        }
        let half = |s: u8, avoid: u32, bound: f64, scratch: &mut SearchScratch| {
            scratch.prepare(4 * n);
            let start = 4 * vertex + u32::from(s);
            let goal = Exit { exits, avoid };
            let (edge, from, _) = self.front(start, &goal, bound, false, scratch)?;
            let mut edges = path_to(start, from, scratch);
            edges.push(edge);
            Some(edges)
        };
        let forward = half(sheet, NONE, bound, scratch)?;
        let end = forward.last().map_or(NONE, |&e| self.graph().target(e));
        let forward_cost: f64 = forward
            .iter()
            .map(|&e| f64::from(self.graph().weight(e)))
            .sum();
        let backward = half((sheet + 2) % 4, end, bound - forward_cost, scratch)?;
        Some(self.embed_path(vertex, sheet, forward, backward, &mut scratch.support))
    }

    /// The mesh edge path of a path's two halves: the backward one reversed (its sheets
    /// turned by 2, as it is walked the other way), then the forward one.
    fn embed_path(
        &self,
        vertex: u32,
        sheet: u8,
        forward: Vec<u32>,
        backward: Vec<u32>,
        support: &mut Vec<u32>,
    ) -> BoundaryPath {
        let graph = self.graph();
        let mut corners = Vec::new();
        let (mut back_vertices, mut back_sheets) = (Vec::new(), Vec::new());
        let (end_sheet, back_cost) = self.expand(
            (sheet + 2) % 4,
            &backward,
            support,
            &mut back_vertices,
            &mut back_sheets,
            &mut corners,
        );
        if let Some(&e) = backward.last() {
            back_vertices.push(graph.target(e));
            back_sheets.push(end_sheet);
        }
        let mut vertices: Vec<u32> = back_vertices.iter().rev().copied().collect();
        let mut sheets: Vec<u8> = back_sheets.iter().rev().map(|&s| (s + 2) % 4).collect();
        // The forward half starts again at `vertex`.
        vertices.pop();
        sheets.pop();
        let (end_sheet, forward_cost) = self.expand(
            sheet,
            &forward,
            support,
            &mut vertices,
            &mut sheets,
            &mut corners,
        );
        if let Some(&e) = forward.last() {
            vertices.push(graph.target(e));
            sheets.push(end_sheet);
        }
        // The two halves may retrace each other from the start on.
        let keep = without_interior_spikes(&vertices);
        if keep.len() != vertices.len() {
            vertices = keep.iter().map(|&i| vertices[i]).collect();
            sheets = keep.iter().map(|&i| sheets[i]).collect();
        }
        BoundaryPath {
            vertices,
            sheets,
            forward,
            backward,
            start: (vertex, sheet),
            cost: forward_cost + back_cost,
        }
    }
}
