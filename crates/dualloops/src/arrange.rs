//! The loop arrangement (paper sections 4.1 and 4.6): the regions the dual loops cut the
//! surface into, with their topology and valence, computed exactly.
//!
//! Loops are edge paths, so several of them may run along one mesh edge, and regions
//! without a single triangle exist between such parallel strands. The arrangement is
//! read off the least perturbation that puts the loops in general position, without
//! refining the mesh:
//!
//! * every mesh edge becomes a thin band holding its strands side by side, ordered left
//!   to right of the edge's canonical half-edge; the *gaps* between (and beside) them are
//!   pieces of regions;
//! * every vertex becomes a small disc; each pass of a loop through it is a chord between
//!   the strand points of its two edges on the disc's rim; the chords cut the disc into
//!   *cells*;
//! * every triangle is one piece, touching the outer gaps of its three bands.
//!
//! Strands on an edge are ordered by where they part when followed backwards from the
//! edge's tail (lexicographically, by the counter-clockwise order of the edges they
//! leave by). Strands that share an edge lie on the same M2 sheet, never cross on M2 (the
//! arrangement is M2-simple) and so keep one order along their whole common section; the
//! order then agrees at both ends. (Loops of different M2 sheets never run along one
//! another, see [`crate::propagate::Obstacles`]; they cross at single vertices, where
//! their chords cross.)
//!
//! Regions are the connected unions of pieces. Counting the pieces as open cells gives
//! each region's Euler characteristic χ = faces − gaps + cells, and a crossing of two
//! chords gives each of its four cells a corner: a disc region with k corners bounds k
//! loop segments (its valence).
//!
//! On a surface with boundary the curves may also be dual paths
//! ([`crate::propagate::BoundaryPath`]), open, from a boundary vertex to another. The
//! disc of a boundary vertex is a half-disc: its rim runs around its fan of faces, and
//! its *boundary side* closes it. A path's end is a chord from its strand's point to a
//! point on that side, which it splits in two; strands ordered along an edge part where
//! one of them leaves the surface, the outside ranking between the vertex's two
//! boundary neighbours. Walking a boundary loop, the path ends cut it into *intervals*,
//! and each region counts those it touches (a loop without ends is a whole circle):
//! the region rule becomes 4χ − 2b − k = index ([`Region::valence_matches_index`]),
//! and Σχ(R) = χ(M) + intersections + paths. A path's segments from the boundary to
//! its first intersection and from its last are [`EndSegment`]s.

use std::collections::HashMap;

use thiserror::Error;

use crate::field::Singularity;
use crate::mesh::TriMesh;
use crate::propagate::{BoundaryPath, Loop};
use crate::union_find::UnionFind;

/// Why the loops do not form an arrangement.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ArrangeError {
    /// Two consecutive vertices of a loop share no mesh edge.
    #[error("loop {loop_id}: vertices {index} and {next} share no mesh edge")]
    NotAnEdge {
        /// The loop.
        loop_id: usize,
        /// Its vertex position.
        index: usize,
        /// The next position.
        next: usize,
    },
    /// A loop turns back on itself (`… u, v, u …`) or is shorter than 3 vertices.
    #[error("loop {loop_id} is degenerate at vertex position {index}")]
    Degenerate {
        /// The loop.
        loop_id: usize,
        /// Its vertex position.
        index: usize,
    },
    /// Two strands along one edge lie on different M2 sheets: transversal loops running
    /// along each other, which the arrangement does not resolve (the loop search never
    /// builds them).
    #[error("loops {first} and {second} run along edge {edge} on different M2 sheets")]
    TransversalOverlap {
        /// The edge.
        edge: u32,
        /// One loop.
        first: u32,
        /// The other (possibly the same loop).
        second: u32,
    },
    /// A dual path whose first or last vertex is not on the boundary.
    #[error("path {loop_id}: its end at vertex {vertex} is not on the boundary")]
    PathEnd {
        /// The path (numbered after the loops).
        loop_id: usize,
        /// The end vertex.
        vertex: u32,
    },
    /// Two path ends at one boundary vertex (the search never builds them).
    #[error("two path ends at boundary vertex {vertex}")]
    SharedEnd {
        /// The vertex.
        vertex: u32,
    },
    /// More loop passes through one vertex than the arrangement can resolve.
    #[error("{passes} loop passes through vertex {vertex} (at most {MAX_CHORDS} are supported)")]
    TooManyPasses {
        /// The vertex.
        vertex: u32,
        /// Its passes.
        passes: usize,
    },
}

/// The most loop passes through one vertex ([`ArrangeError::TooManyPasses`] beyond).
pub const MAX_CHORDS: usize = 64;

/// One region of the arrangement (a dual face; a node of the primal layout).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Region {
    /// Its Euler characteristic (1 for a disc).
    pub euler: i64,
    /// Its corners at loop intersections: its valence k when it is a disc.
    pub corners: u32,
    /// The singularities inside (indices into the field's singularity list).
    pub singularities: Vec<u32>,
    /// The sum of their indices, in quarter turns.
    pub index_quarters: i32,
    /// Number of triangles in it (0 for a thin region between parallel strands).
    pub faces: u32,
    /// The boundary intervals it touches: the pieces of the surface's boundary between
    /// consecutive path ends (0 away from the boundary).
    pub boundary_intervals: u32,
    /// The boundary loops without a path end that it touches (each a whole circle).
    pub boundary_circles: u32,
}

impl Region {
    /// Whether the region is a disc that can be a layout node: a topological disc
    /// touching the boundary in at most one interval (a half-disc, whose node lies on
    /// the boundary) and along no whole boundary loop. On a closed surface: χ = 1.
    pub fn is_disc(&self) -> bool {
        self.euler == 1 && self.boundary_intervals <= 1 && self.boundary_circles == 0
    }

    /// Whether 4χ − 2b − k equals its index sum in quarter turns, for k its corners
    /// and b its boundary intervals: paper Theorem 4.1 (a disc of valence k holds
    /// singularities of total index 1 − k/4), and for a half-disc 1/2 − k/4, the
    /// boundary corners on its interval counted.
    pub fn valence_matches_index(&self) -> bool {
        4 * self.euler - 2 * i64::from(self.boundary_intervals) - i64::from(self.corners)
            == i64::from(self.index_quarters)
    }
}

/// A strand: the loop segment from vertex `seg` to vertex `seg + 1` of loop `loop_id`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Strand {
    loop_id: u32,
    seg: u32,
}

/// The loops' arrangement on the surface: regions and intersections.
#[derive(Debug, Clone)]
pub struct Arrangement {
    regions: Vec<Region>,
    /// The region of every piece: faces, then gaps, then vertex cells.
    piece_region: Vec<u32>,
    gap_base: Vec<u32>,
    cell_base: Vec<u32>,
    singularity_region: Vec<u32>,
    intersections: usize,
    /// Every intersection: its vertex and the two loops.
    crossings: Vec<(u32, u32, u32)>,
    free_loops: usize,
    /// Paths without intersections.
    free_paths: usize,
    /// Boundary intervals whose pieces are not all in one region.
    inconsistent_intervals: usize,
    /// Per edge, its strands left to right of the canonical half-edge.
    strands: Vec<Vec<Strand>>,
    /// Every intersection in full.
    details: Vec<Intersection>,
    /// Per half-edge h, the vertex cell holding the corner of face(h) at tail(h).
    corner_cell: Vec<u32>,
    /// The loop segments, and the paths' segments between two intersections.
    segment_list: Vec<Segment>,
    /// The paths' segments that end on the boundary.
    end_segments: Vec<EndSegment>,
    /// Segments whose regions read at their two ends (or along an edge) differ.
    inconsistent_segments: usize,
}

impl Arrangement {
    /// The arrangement of `loops` on `mesh`, whose field has `singularities` (for the
    /// regions' contents; loops never pass a singular vertex).
    pub fn new(
        mesh: &TriMesh,
        singularities: &[Singularity],
        loops: &[Loop],
    ) -> Result<Arrangement, ArrangeError> {
        Self::with_paths(mesh, singularities, loops, &[])
    }

    /// The arrangement of `loops` and the dual `paths` (from boundary to boundary) on a
    /// surface with boundary. Paths are numbered after the loops wherever the
    /// arrangement names a loop.
    pub fn with_paths(
        mesh: &TriMesh,
        singularities: &[Singularity],
        loops: &[Loop],
        paths: &[BoundaryPath],
    ) -> Result<Arrangement, ArrangeError> {
        let closed: Vec<&[u32]> = loops.iter().map(|l| l.vertices.as_slice()).collect();
        let open: Vec<&[u32]> = paths.iter().map(|p| p.vertices.as_slice()).collect();
        let arrangement = Self::from_curves(mesh, singularities, &closed, &open)?;
        let sheets = |c: usize| match c.checked_sub(loops.len()) {
            None => loops[c].sheets.as_slice(),
            Some(j) => paths[j].sheets.as_slice(),
        };
        // Parallel strands must share their M2 sheet (read at the canonical tail, as
        // sheet numbers are relative to each vertex).
        for (e, list) in arrangement.strands.iter().enumerate() {
            let tail = mesh.tail(mesh.edge_halfedge(e as u32));
            let sheet = |s: &Strand| {
                let c = s.loop_id as usize;
                let vertices = if c < loops.len() {
                    &closed[c]
                } else {
                    &open[c - loops.len()]
                };
                let n = vertices.len();
                let i = s.seg as usize;
                let at = if vertices[i] == tail { i } else { (i + 1) % n };
                sheets(c).get(at).map_or(0, |x| x % 2)
            };
            let Some(first) = list.first() else { continue };
            if let Some(other) = list.iter().find(|s| sheet(s) != sheet(first)) {
                return Err(ArrangeError::TransversalOverlap {
                    edge: e as u32,
                    first: first.loop_id,
                    second: other.loop_id,
                });
            }
        }
        Ok(arrangement)
    }

    /// The same from bare closed vertex paths (without sheets: strands sharing an edge
    /// are taken to be parallel, on one M2 sheet).
    pub fn from_paths(
        mesh: &TriMesh,
        singularities: &[Singularity],
        loops: &[&[u32]],
    ) -> Result<Arrangement, ArrangeError> {
        Self::from_curves(mesh, singularities, loops, &[])
    }

    /// The same from bare closed vertex paths `loops` and open ones `paths`, each from
    /// a boundary vertex to another (numbered after the loops).
    pub fn from_curves(
        mesh: &TriMesh,
        singularities: &[Singularity],
        loops: &[&[u32]],
        paths: &[&[u32]],
    ) -> Result<Arrangement, ArrangeError> {
        Builder::new(mesh, loops, paths)?.build(singularities)
    }

    /// The regions.
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// Loop intersections (transversal crossings on the surface, self crossings included).
    pub fn intersections(&self) -> usize {
        self.intersections
    }

    /// Every intersection: the vertex it is at and the two loops crossing there (the
    /// same loop twice for a self crossing).
    pub fn crossings(&self) -> &[(u32, u32, u32)] {
        &self.crossings
    }

    /// Loop segments: dual edges between intersections (a loop without intersections is
    /// one closed segment), and the paths' segments, those ending on the boundary
    /// included.
    pub fn segments(&self) -> usize {
        self.segment_list.len() + self.end_segments.len()
    }

    /// Every intersection in full, in the order of [`Arrangement::crossings`].
    pub fn intersection_list(&self) -> &[Intersection] {
        &self.details
    }

    /// Every loop segment, loop by loop in loop order.
    pub fn segment_list(&self) -> &[Segment] {
        &self.segment_list
    }

    /// Segments whose two ends (or whose edges) disagree about the regions beside them:
    /// 0 for a consistent arrangement.
    pub fn inconsistent_segments(&self) -> usize {
        self.inconsistent_segments
    }

    /// Loops without intersections.
    pub fn free_loops(&self) -> usize {
        self.free_loops
    }

    /// Dual paths without intersections (each one [`EndSegment`] from boundary to
    /// boundary).
    pub fn free_paths(&self) -> usize {
        self.free_paths
    }

    /// The paths' segments that end on the boundary, path by path, the first before
    /// the last.
    pub fn end_segments(&self) -> &[EndSegment] {
        &self.end_segments
    }

    /// Boundary intervals whose pieces lie in more than one region: 0 for a consistent
    /// arrangement.
    pub fn inconsistent_intervals(&self) -> usize {
        self.inconsistent_intervals
    }

    /// The vertex cell (a piece id) that holds the corner of face(h) at tail(h): corners
    /// of one vertex in the same cell are joined there, across the loops' chords.
    pub fn corner_cell(&self, h: u32) -> u32 {
        self.corner_cell[h as usize]
    }

    /// The region of a piece (a face, gap or vertex cell id).
    pub fn piece_region(&self, piece: u32) -> u32 {
        self.piece_region[piece as usize]
    }

    /// A vertex of `mesh` (the surface of the arrangement) on region `r`, from its
    /// smallest piece: a face's first corner, the canonical tail of a gap's edge or a
    /// vertex cell's vertex. `None` only if there is no region `r`.
    pub fn region_vertex(&self, mesh: &TriMesh, r: u32) -> Option<u32> {
        let p = self.piece_region.iter().position(|&x| x == r)? as u32;
        if p < mesh.n_faces() as u32 {
            return Some(mesh.triangle(p)[0]);
        }
        // Gaps and cells are numbered edge by edge and vertex by vertex, from the bases.
        let owner = |base: &[u32]| base.partition_point(|&b| b <= p).checked_sub(1);
        if p < *self.cell_base.first()? {
            let e = owner(&self.gap_base)? as u32;
            Some(mesh.tail(mesh.edge_halfedge(e)))
        } else {
            owner(&self.cell_base).map(|v| v as u32)
        }
    }

    /// The regions left and right of loop `loop_id`'s step from vertex `seg` to
    /// `seg + 1` of `path`, seen in the loop's direction.
    fn strand_sides(
        &self,
        mesh: &TriMesh,
        loop_id: u32,
        path: &[u32],
        seg: u32,
    ) -> Option<(u32, u32)> {
        let n = path.len();
        let (a, b) = (path[seg as usize], path[(seg as usize + 1) % n]);
        let e = mesh.edge(mesh.halfedge_between(a, b)?);
        let j = self.strands[e as usize]
            .iter()
            .position(|s| s.loop_id == loop_id && s.seg == seg)?;
        let along = mesh.tail(mesh.edge_halfedge(e)) == a;
        let (l, r) = if along { (j, j + 1) } else { (j + 1, j) };
        Some((self.gap_region(e, l), self.gap_region(e, r)))
    }

    /// The regions left and right of a segment leaving intersection `x` by pass `i`
    /// (`leaving`), or arriving at it by pass `i` (not `leaving`), seen in its curve's
    /// direction.
    fn sides_at(&self, x: u32, i: u8, leaving: bool) -> (u32, u32) {
        let it = &self.details[x as usize];
        let side = it.leaving_side(i as usize) == leaving;
        (
            it.corner_regions[Intersection::corner_index(i as usize, false, side)],
            it.corner_regions[Intersection::corner_index(i as usize, true, side)],
        )
    }

    /// Cuts every curve at its intersections into segments, with the regions beside
    /// each, and counts the segments whose two ends (or first edge) disagree. The first
    /// `n_closed` curves are loops, the others paths, whose first and last segments end
    /// on the boundary ([`EndSegment`]).
    fn build_segments(
        &mut self,
        mesh: &TriMesh,
        loops: &[&[u32]],
        n_closed: usize,
    ) -> Result<(), ArrangeError> {
        // Events along each loop: (position, along, intersection, pass).
        let mut events: Vec<Vec<(u32, f64, u32, u8)>> = vec![Vec::new(); loops.len()];
        for (x, it) in self.details.iter().enumerate() {
            for (i, pass) in it.passes.iter().enumerate() {
                events[pass.loop_id as usize].push((pass.position, it.along[i], x as u32, i as u8));
            }
        }
        let mut segments = Vec::new();
        let mut end_segments = Vec::new();
        let mut inconsistent = 0;
        for (l, list) in events.iter_mut().enumerate() {
            let path = loops[l];
            let n = path.len() as u32;
            let closed = l < n_closed;
            list.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            // The regions beside the curve's step from vertex `seg`.
            let strand_sides = |seg: u32| self.strand_sides(mesh, l as u32, path, seg);
            if list.is_empty() {
                // The builder checked that the loop's first step is an edge with its strand,
                // so this finds the regions; an error rather than a missing region id.
                let (left, right) = strand_sides(0).ok_or(ArrangeError::NotAnEdge {
                    loop_id: l,
                    index: 0,
                    next: 1,
                })?;
                if closed {
                    segments.push(Segment {
                        loop_id: l as u32,
                        ends: None,
                        first: 0,
                        interior: n,
                        left,
                        right,
                    });
                } else {
                    end_segments.push(EndSegment {
                        loop_id: l as u32,
                        intersection: None,
                        at_start: true,
                        left,
                        right,
                    });
                }
                continue;
            }
            if !closed {
                // From the boundary to the first intersection, and from the last one on.
                let (_, _, x1, i1) = list[0];
                let (left, right) = self.sides_at(x1, i1, false);
                inconsistent += usize::from(strand_sides(0) != Some((left, right)));
                end_segments.push(EndSegment {
                    loop_id: l as u32,
                    intersection: Some((x1, i1)),
                    at_start: true,
                    left,
                    right,
                });
                let (p2, _, x2, i2) = list[list.len() - 1];
                let (left, right) = self.sides_at(x2, i2, true);
                inconsistent += usize::from(strand_sides(p2) != Some((left, right)));
                end_segments.push(EndSegment {
                    loop_id: l as u32,
                    intersection: Some((x2, i2)),
                    at_start: false,
                    left,
                    right,
                });
            }
            let between = if closed { list.len() } else { list.len() - 1 };
            for k in 0..between {
                let (p1, _, x1, i1) = list[k];
                let wrap = k + 1 == list.len();
                let (p2, _, x2, i2) = list[(k + 1) % list.len()];
                let interior = if wrap {
                    p2 + n - p1 - 1
                } else if p2 > p1 {
                    p2 - p1 - 1
                } else {
                    0
                };
                let (left, right) = self.sides_at(x1, i1, true);
                let mut ok = (left, right) == self.sides_at(x2, i2, false);
                if interior > 0 || p2 != p1 {
                    ok &= strand_sides(p1) == Some((left, right));
                }
                inconsistent += usize::from(!ok);
                segments.push(Segment {
                    loop_id: l as u32,
                    ends: Some([(x1, i1), (x2, i2)]),
                    first: (p1 + 1) % n,
                    interior,
                    left,
                    right,
                });
            }
        }
        self.segment_list = segments;
        self.end_segments = end_segments;
        self.inconsistent_segments = inconsistent;
        Ok(())
    }

    /// The region of face `f`.
    pub fn face_region(&self, f: u32) -> u32 {
        self.piece_region[f as usize]
    }

    /// The region of singularity `i` (an index into the field's singularity list).
    pub fn singularity_region(&self, i: usize) -> u32 {
        self.singularity_region[i]
    }

    /// The region of gap `j` (0 = beside the left face) of edge `e`.
    pub fn gap_region(&self, e: u32, j: usize) -> u32 {
        self.piece_region[(self.gap_base[e as usize] as usize) + j]
    }

    /// The region of the single cell of a vertex no loop passes.
    pub fn vertex_region(&self, v: u32) -> Option<u32> {
        let (a, b) = (self.cell_base[v as usize], self.cell_base[v as usize + 1]);
        (b == a + 1).then(|| self.piece_region[a as usize])
    }

    /// Number of loop strands along edge `e`.
    pub fn strands_on_edge(&self, e: u32) -> usize {
        self.strands[e as usize].len()
    }

    /// The loops along edge `e`, left to right of its canonical half-edge.
    pub fn edge_strands(&self, e: u32) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.strands[e as usize].iter().map(|s| (s.loop_id, s.seg))
    }

    /// Whether every region is a disc.
    pub fn all_regions_discs(&self) -> bool {
        self.regions.iter().all(Region::is_disc)
    }

    /// Whether Theorem 4.1 holds on every region.
    pub fn valence_matches_index(&self) -> bool {
        self.regions.iter().all(Region::valence_matches_index)
    }

    /// Pairs of singularities that share a region.
    pub fn unseparated_singularity_pairs(&self) -> usize {
        self.regions
            .iter()
            .map(|r| r.singularities.len() * r.singularities.len().saturating_sub(1) / 2)
            .sum()
    }

    /// Regions whose valence is not that of a regular node: 4 corners inside, 2 for a
    /// half-disc (touching one boundary interval).
    pub fn irregular_regions(&self) -> usize {
        self.regions
            .iter()
            .filter(|r| r.corners != if r.boundary_intervals > 0 { 2 } else { 4 })
            .count()
    }
}

/// A vertex disc resolved into cells.
struct DiscCells {
    cells: u32,
    /// The crossings of its chords.
    crossings: Vec<DiscCrossing>,
}

/// One pass of a loop through a vertex: a chord of the vertex disc between the rim
/// points of its two strands.
#[derive(Debug, Clone, Copy)]
struct Chord {
    /// The smaller rim point position.
    lo: usize,
    /// The larger one.
    hi: usize,
    /// Whether the loop enters at `lo` (and leaves at `hi`).
    enters_lo: bool,
    /// The pass: its loop and the vertex's position in the loop.
    pass: Pass,
}

impl Chord {
    fn entry(&self) -> usize {
        if self.enters_lo { self.lo } else { self.hi }
    }
    fn exit(&self) -> usize {
        if self.enters_lo { self.hi } else { self.lo }
    }
    /// Whether "inside" (the side holding the rim arc from `lo` counter-clockwise to
    /// `hi`) is the right-hand side of the loop's direction.
    fn inside_is_right(&self) -> bool {
        self.enters_lo
    }
}

/// A crossing of two chords `a` < `b` of a disc.
#[derive(Debug, Clone, Copy)]
struct DiscCrossing {
    a: usize,
    b: usize,
    /// Its four corner cells, indexed by (right of a) | (right of b) << 1.
    corner_cells: [u32; 4],
    /// How far along a and b (from entry to exit, 0–1) they cross.
    along: [f64; 2],
    /// Whether a leaves on the right of b, and b on the right of a.
    to_right: [bool; 2],
}

/// One pass of a loop through a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Pass {
    /// The loop.
    pub loop_id: u32,
    /// The position of the vertex in the loop's vertex list.
    pub position: u32,
}

/// A transversal intersection of two loop passes at a vertex: a dual vertex, a patch of
/// the primal layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intersection {
    /// The vertex it is at.
    pub vertex: u32,
    /// The two passes that cross.
    pub passes: [Pass; 2],
    /// How far along each pass's chord through the vertex disc they cross (0 at the
    /// loop's entry into the disc, 1 at its exit): the order of several intersections
    /// at one vertex along a loop.
    pub along: [f64; 2],
    /// Whether pass `i` goes from the left of pass `1 − i` to its right.
    pub to_right: [bool; 2],
    /// The regions of its four corners, indexed by (right of pass 0) | (right of
    /// pass 1) << 1.
    pub corner_regions: [u32; 4],
    /// The vertex cells of its four corners (piece ids, as [`Arrangement::corner_cell`]),
    /// indexed as `corner_regions`.
    pub corner_cells: [u32; 4],
}

impl Intersection {
    /// The side (`true` = right) of pass `1 − i` on which the segment of pass `i`
    /// leaving the intersection lies.
    pub fn leaving_side(&self, i: usize) -> bool {
        self.to_right[i]
    }

    /// The corner index of the quadrant on side `right_i` of pass `i` and `right_j` of
    /// the other pass.
    pub fn corner_index(i: usize, right_i: bool, right_j: bool) -> usize {
        if i == 0 {
            usize::from(right_i) | usize::from(right_j) << 1
        } else {
            usize::from(right_j) | usize::from(right_i) << 1
        }
    }
}

/// A loop segment: a dual edge, the stretch of a loop between two consecutive
/// intersections on it (a whole loop if it has none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    /// The loop.
    pub loop_id: u32,
    /// The intersections at its start and end (indices into
    /// [`Arrangement::intersection_list`]), and which pass of each is this loop's;
    /// `None` for a loop without intersections.
    pub ends: Option<[(u32, u8); 2]>,
    /// The loop position of its first vertex strictly between the two ends.
    pub first: u32,
    /// Number of loop vertices strictly between its ends (0 when both ends are at one
    /// vertex, or at neighbouring vertices).
    pub interior: u32,
    /// The region on its left.
    pub left: u32,
    /// The region on its right.
    pub right: u32,
}

/// A dual path's segment that ends on the boundary: from the path's start to its first
/// intersection, or from its last intersection to its end (the whole path if it has
/// none). Its primal arc runs along the boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EndSegment {
    /// The path (numbered after the loops).
    pub loop_id: u32,
    /// The intersection at its inner end (an index into
    /// [`Arrangement::intersection_list`]) and which pass of it is this path's; `None`
    /// for a path without intersections.
    pub intersection: Option<(u32, u8)>,
    /// Whether it starts at the path's start (else it ends at the path's end).
    pub at_start: bool,
    /// The region on its left, in the path's direction.
    pub left: u32,
    /// The region on its right.
    pub right: u32,
}

/// The angle of rim point `i` of `n`: evenly spaced, with a fixed jitter so that no three
/// chords meet in a point.
fn rim_angle(i: usize, n: usize) -> f64 {
    let jitter = ((i as f64 + 1.0) * 0.618_033_988_749_895).fract() - 0.5;
    std::f64::consts::TAU * (i as f64 + 0.5 + 0.3 * jitter) / n as f64
}

/// Cuts the disc of a vertex with its chords: numbers its cells from `base`, unites every
/// rim piece with the cell it touches, and records each chord crossing's four corners.
///
/// Chords are straight segments between points on a circle, so every cell is convex and
/// is the set of points on one given side of every chord: a cell is its side vector.
fn resolve_disc(
    rim: &[Rim],
    chords: &[Chord],
    base: u32,
    unions: &mut Vec<(u32, u32)>,
    rim_cells: &mut Vec<u32>,
) -> DiscCells {
    rim_cells.clear();
    rim_cells.resize(rim.len(), u32::MAX);
    let mut cells: HashMap<u64, u32> = HashMap::new();
    let cell_of = |sides: u64, cells: &mut HashMap<u64, u32>| {
        let n = cells.len() as u32;
        base + *cells.entry(sides).or_insert(n)
    };
    let n_points = rim.iter().filter(|r| r.is_point()).count();
    if n_points == 0 {
        for (i, r) in rim.iter().enumerate() {
            match r {
                Rim::Piece(p) => {
                    unions.push((*p, base));
                    rim_cells[i] = base;
                }
                Rim::Outside(_) => rim_cells[i] = base,
                Rim::Point(_) | Rim::Exit(_) => {}
            }
        }
        return DiscCells {
            cells: 1,
            crossings: Vec::new(),
        };
    }
    // Arc j runs from point j to point j + 1; it lies inside chord (p, q) iff p ≤ j < q.
    let sides_of_arc = |j: usize| {
        chords.iter().enumerate().fold(0u64, |acc, (c, ch)| {
            acc | (u64::from(ch.lo <= j && j < ch.hi) << c)
        })
    };
    // Start just after point 0 so that the wrap-around arc comes last.
    let first = rim.iter().position(Rim::is_point).unwrap_or(0);
    let mut arc = 0usize;
    let mut cell = cell_of(sides_of_arc(0), &mut cells);
    for k in 1..=rim.len() {
        let i = (first + k) % rim.len();
        match rim[i] {
            Rim::Point(_) | Rim::Exit(_) => {
                arc += 1;
                if arc < n_points {
                    cell = cell_of(sides_of_arc(arc), &mut cells);
                }
            }
            Rim::Piece(p) => {
                unions.push((p, cell));
                rim_cells[i] = cell;
            }
            Rim::Outside(_) => rim_cells[i] = cell,
        }
    }
    // Crossings: chords whose ends interleave.
    let point = |i: usize| {
        let a = rim_angle(i, n_points);
        (a.cos(), a.sin())
    };
    let mut crossings = Vec::new();
    for (a, ca) in chords.iter().enumerate() {
        for (b, cb) in chords.iter().enumerate().skip(a + 1) {
            let (p1, q1, p2, q2) = (ca.lo, ca.hi, cb.lo, cb.hi);
            let interleaved = (p1 < p2 && p2 < q1 && q1 < q2) || (p2 < p1 && p1 < q2 && q2 < q1);
            if !interleaved {
                continue;
            }
            let x = intersect(point(p1), point(q1), point(p2), point(q2));
            let mut sides = 0u64;
            for (c, ch) in chords.iter().enumerate() {
                if c != a && c != b && inside(point(ch.lo), point(ch.hi), x) {
                    sides |= 1 << c;
                }
            }
            let mut corner_cells = [0u32; 4];
            for (index, cell) in corner_cells.iter_mut().enumerate() {
                let right_a = index & 1 == 1;
                let right_b = index & 2 == 2;
                let in_a = u64::from(right_a == ca.inside_is_right());
                let in_b = u64::from(right_b == cb.inside_is_right());
                *cell = cell_of(sides | (in_a << a) | (in_b << b), &mut cells);
            }
            let along = |c: &Chord| {
                let (e, f) = (point(c.entry()), point(c.exit()));
                let len = ((f.0 - e.0).powi(2) + (f.1 - e.1).powi(2)).sqrt();
                ((x.0 - e.0).powi(2) + (x.1 - e.1).powi(2)).sqrt() / len
            };
            // A chord's exit point is inside the other chord iff it leaves on that side.
            let right_of = |c: &Chord, of: &Chord| {
                inside(point(of.lo), point(of.hi), point(c.exit())) == of.inside_is_right()
            };
            crossings.push(DiscCrossing {
                a,
                b,
                corner_cells,
                along: [along(ca), along(cb)],
                to_right: [right_of(ca, cb), right_of(cb, ca)],
            });
        }
    }
    DiscCells {
        cells: cells.len() as u32,
        crossings,
    }
}

/// The intersection of segments ab and cd (which cross).
fn intersect(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> (f64, f64) {
    let r = (b.0 - a.0, b.1 - a.1);
    let s = (d.0 - c.0, d.1 - c.1);
    let denom = r.0 * s.1 - r.1 * s.0;
    let t = ((c.0 - a.0) * s.1 - (c.1 - a.1) * s.0) / denom;
    (a.0 + t * r.0, a.1 + t * r.1)
}

/// Whether `x` lies on the side of chord pq that holds the rim arc from p
/// counter-clockwise to q (its right side).
fn inside(p: (f64, f64), q: (f64, f64), x: (f64, f64)) -> bool {
    (q.0 - p.0) * (x.1 - p.1) - (q.1 - p.1) * (x.0 - p.0) < 0.0
}

/// One item of the rim of a vertex disc, counter-clockwise.
#[derive(Debug, Clone, Copy)]
enum Rim {
    /// Where a strand meets the disc.
    Point(Strand),
    /// A piece (face or gap) the rim runs along.
    Piece(u32),
    /// Where a path's end strand leaves the surface, on the boundary side of a boundary
    /// vertex's disc.
    Exit(Strand),
    /// The boundary side of a boundary vertex's disc (0: towards the previous boundary
    /// vertex, 1: after a path end, towards the next).
    Outside(u8),
}

impl Rim {
    /// Whether a chord may end here.
    fn is_point(&self) -> bool {
        matches!(self, Rim::Point(_) | Rim::Exit(_))
    }
}

struct Builder<'a> {
    mesh: &'a TriMesh,
    /// The closed loops, then the open paths.
    loops: Vec<&'a [u32]>,
    /// How many of `loops` are closed.
    n_closed: usize,
    strands: Vec<Vec<Strand>>,
    ring_rank: Vec<u32>,
    /// Per vertex, the path end there (at most one): the path's strand at it.
    ends: HashMap<u32, Strand>,
}

/// What a backward walk along a path finds beyond its end: the outside of the surface.
const OUTSIDE: u32 = u32::MAX;

impl<'a> Builder<'a> {
    fn new(
        mesh: &'a TriMesh,
        loops: &[&'a [u32]],
        paths: &[&'a [u32]],
    ) -> Result<Self, ArrangeError> {
        let mut strands: Vec<Vec<Strand>> = vec![Vec::new(); mesh.n_edges()];
        let mut ends = HashMap::new();
        let all: Vec<&[u32]> = loops.iter().chain(paths).copied().collect();
        for (l, path) in all.iter().enumerate() {
            let closed = l < loops.len();
            let n = path.len();
            if n < 3 {
                return Err(ArrangeError::Degenerate {
                    loop_id: l,
                    index: 0,
                });
            }
            if !closed {
                for (i, at_start) in [(0, true), (n - 1, false)] {
                    let v = path[i];
                    if (v as usize) >= mesh.n_vertices() || !mesh.is_boundary_vertex(v) {
                        return Err(ArrangeError::PathEnd {
                            loop_id: l,
                            vertex: v,
                        });
                    }
                    let seg = if at_start { 0 } else { n as u32 - 2 };
                    let strand = Strand {
                        loop_id: l as u32,
                        seg,
                    };
                    if ends.insert(v, strand).is_some() {
                        return Err(ArrangeError::SharedEnd { vertex: v });
                    }
                }
            }
            let steps = if closed { n } else { n - 1 };
            for i in 0..steps {
                let (a, b) = (path[i], path[(i + 1) % n]);
                if (closed || i + 2 < n) && path[(i + 2) % n] == a {
                    return Err(ArrangeError::Degenerate {
                        loop_id: l,
                        index: (i + 1) % n,
                    });
                }
                let h = mesh.halfedge_between(a, b).ok_or(ArrangeError::NotAnEdge {
                    loop_id: l,
                    index: i,
                    next: (i + 1) % n,
                })?;
                strands[mesh.edge(h) as usize].push(Strand {
                    loop_id: l as u32,
                    seg: i as u32,
                });
            }
        }
        let mut ring_rank = vec![0u32; mesh.n_halfedges()];
        for v in 0..mesh.n_vertices() as u32 {
            for (i, h) in mesh.outgoing(v).enumerate() {
                ring_rank[h as usize] = i as u32;
            }
        }
        let mut builder = Builder {
            mesh,
            loops: all,
            n_closed: loops.len(),
            strands,
            ring_rank,
            ends,
        };
        builder.order_strands();
        Ok(builder)
    }

    /// Whether curve `l` is a closed loop (else a path).
    fn is_closed(&self, l: u32) -> bool {
        (l as usize) < self.n_closed
    }

    /// Sorts every edge's strands left to right of its canonical half-edge.
    fn order_strands(&mut self) {
        let mut strands = std::mem::take(&mut self.strands);
        for (e, list) in strands.iter_mut().enumerate() {
            if list.len() > 1 {
                let h = self.mesh.edge_halfedge(e as u32);
                list.sort_by(|a, b| self.compare(h, *a, *b));
            }
        }
        self.strands = strands;
    }

    /// The backward walk of strand `s` from the tail of `h`: the vertex after `k` steps
    /// beyond it (k = 0 is the tail itself), [`OUTSIDE`] beyond a path's end.
    fn walk(&self, h: u32, s: Strand, k: usize) -> u32 {
        let path = self.loops[s.loop_id as usize];
        let n = path.len();
        let seg = s.seg as usize;
        let forward = self.mesh.tail(h) == path[seg];
        if !self.is_closed(s.loop_id) {
            let at = if forward {
                seg.checked_sub(k)
            } else {
                Some(seg + 1 + k).filter(|&i| i < n)
            };
            return at.map_or(OUTSIDE, |i| path[i]);
        }
        if forward {
            // Tail is vertex seg: walk backwards along the loop.
            path[(seg + n - k % n) % n]
        } else {
            // Tail is vertex seg + 1: walk forwards.
            path[(seg + 1 + k) % n]
        }
    }

    /// Left-to-right order of two strands on the edge of canonical half-edge `h`: the one
    /// that parts more counter-clockwise (seen walking away from the edge) is left.
    fn compare(&self, h: u32, a: Strand, b: Strand) -> std::cmp::Ordering {
        let na = self.loops[a.loop_id as usize].len();
        let nb = self.loops[b.loop_id as usize].len();
        let (mut prev, mut cur) = (self.mesh.head(h), self.mesh.tail(h));
        for k in 1..=na.max(nb) {
            let (xa, xb) = (self.walk(h, a, k), self.walk(h, b, k));
            if xa != xb {
                return self
                    .rank_from(cur, prev, xa)
                    .cmp(&self.rank_from(cur, prev, xb));
            }
            if xa == OUTSIDE {
                break; // two ends at one vertex, refused by the builder
            }
            prev = cur;
            cur = xa;
        }
        // The same closed path: the first strand keeps to the left of its own direction,
        // which is one order along the whole coincidence.
        let (ka, kb) = ((a.loop_id, a.seg), (b.loop_id, b.seg));
        let first = if ka <= kb { a } else { b };
        let path = self.loops[first.loop_id as usize];
        let along = self.mesh.tail(h) == path[first.seg as usize];
        if along { ka.cmp(&kb) } else { kb.cmp(&ka) }
    }

    /// The counter-clockwise rank of neighbour `x` of `c`, counted from neighbour `p`;
    /// [`OUTSIDE`] ranks between the two boundary neighbours of a boundary vertex (the
    /// last and the first in its ring). Ranks are doubled to make room for it.
    fn rank_from(&self, c: u32, p: u32, x: u32) -> u32 {
        let valence = self.mesh.valence(c) as u32;
        let rank = |w: u32| {
            if w == OUTSIDE {
                return 2 * valence.max(1) - 1;
            }
            2 * match self.mesh.halfedge_between(c, w) {
                Some(h) => self.ring_rank[h as usize],
                // The other boundary neighbour, last in the ring.
                None => valence.saturating_sub(1),
            }
        };
        (rank(x) + 2 * valence - rank(p)) % (2 * valence).max(1)
    }

    /// The rim of the disc of `v`, counter-clockwise: per edge its gaps and strand
    /// points, then the face up to the next edge.
    fn rim(&self, v: u32, gap_base: &[u32], rim: &mut Vec<Rim>) {
        rim.clear();
        let mesh = self.mesh;
        let push_edge = |rim: &mut Vec<Rim>, h: u32| {
            let e = mesh.edge(h);
            let list = &self.strands[e as usize];
            let g = gap_base[e as usize];
            let m = list.len() as u32;
            if mesh.edge_halfedge(e) == h {
                // Leaving along the canonical half-edge: its right side comes first.
                rim.push(Rim::Piece(g + m));
                for (j, s) in list.iter().enumerate().rev() {
                    rim.push(Rim::Point(*s));
                    rim.push(Rim::Piece(g + j as u32));
                }
            } else {
                rim.push(Rim::Piece(g));
                for (j, s) in list.iter().enumerate() {
                    rim.push(Rim::Point(*s));
                    rim.push(Rim::Piece(g + j as u32 + 1));
                }
            }
        };
        let mut last = None;
        for h in mesh.outgoing(v) {
            push_edge(rim, h);
            rim.push(Rim::Piece(mesh.face(h)));
            last = Some(h);
        }
        if let Some(h) = last.filter(|_| mesh.is_boundary_vertex(v)) {
            // The incoming boundary edge closes the fan; the boundary side of the disc
            // follows, split by a path end into the side towards the previous boundary
            // vertex and the side towards the next.
            push_edge(rim, mesh.prev(h));
            rim.push(Rim::Outside(0));
            if let Some(&strand) = self.ends.get(&v) {
                rim.push(Rim::Exit(strand));
                rim.push(Rim::Outside(1));
            }
        }
    }

    /// The chords of the loop passes through `v`: pairs of rim point positions, with the
    /// pass's loop. A path end's chord joins its strand's point to its exit point.
    fn chords(&self, v: u32, rim: &[Rim], chords: &mut Vec<Chord>) {
        chords.clear();
        let points: Vec<Rim> = rim.iter().copied().filter(Rim::is_point).collect();
        let position = |r: Rim| {
            points.iter().position(|t| match (t, r) {
                (Rim::Point(a), Rim::Point(b)) | (Rim::Exit(a), Rim::Exit(b)) => *a == b,
                _ => false,
            })
        };
        for (p, r) in points.iter().enumerate() {
            let Rim::Point(s) = *r else { continue };
            let path = self.loops[s.loop_id as usize];
            let n = path.len() as u32;
            let closed = self.is_closed(s.loop_id);
            // The pass at v: entered by `entry` (at q), left by the strand at p; or, at a
            // path's last vertex, entered by the strand at p and left by its exit.
            let (q, enters_at_q, position_at_v) = if path[s.seg as usize] == v {
                let entry = if closed || s.seg > 0 {
                    Rim::Point(Strand {
                        loop_id: s.loop_id,
                        seg: (s.seg + n - 1) % n,
                    })
                } else {
                    Rim::Exit(s)
                };
                (position(entry), true, s.seg)
            } else if !closed && s.seg + 2 == n {
                (position(Rim::Exit(s)), false, n - 1)
            } else {
                continue; // the pass is recorded at the other strand
            };
            if let Some(q) = q {
                // With the entry at q and the exit at p, or the other way round.
                let (entry, exit) = if enters_at_q { (q, p) } else { (p, q) };
                chords.push(Chord {
                    lo: entry.min(exit),
                    hi: entry.max(exit),
                    enters_lo: entry < exit,
                    pass: Pass {
                        loop_id: s.loop_id,
                        position: position_at_v,
                    },
                });
            }
        }
    }

    fn build(self, singularities: &[Singularity]) -> Result<Arrangement, ArrangeError> {
        let mesh = self.mesh;
        let n_faces = mesh.n_faces() as u32;
        // Piece numbering: faces, gaps, cells.
        let mut gap_base = Vec::with_capacity(mesh.n_edges() + 1);
        let mut next = n_faces;
        for list in &self.strands {
            gap_base.push(next);
            next += list.len() as u32 + 1;
        }
        gap_base.push(next);
        let n_gaps = next - n_faces;
        // Vertex discs: rim, chords, cells. Cells are numbered as they are found.
        let mut cell_base = Vec::with_capacity(mesh.n_vertices() + 1);
        let mut unions: Vec<(u32, u32)> = Vec::new();
        let mut corners: Vec<u32> = Vec::new(); // one entry per corner: its cell
        let mut rim: Vec<Rim> = Vec::new();
        let mut rim_cells: Vec<u32> = Vec::new();
        let mut chords: Vec<Chord> = Vec::new();
        let mut loop_crossed = vec![false; self.loops.len()];
        let mut crossing_list = Vec::new();
        let mut details: Vec<Intersection> = Vec::new();
        let mut corner_cell = vec![u32::MAX; mesh.n_halfedges()];
        // Per boundary vertex, the cells of its disc's boundary side (see Rim::Outside).
        let mut outside: HashMap<u32, [u32; 2]> = HashMap::new();
        for v in 0..mesh.n_vertices() as u32 {
            cell_base.push(next);
            self.rim(v, &gap_base, &mut rim);
            self.chords(v, &rim, &mut chords);
            if chords.len() > MAX_CHORDS {
                return Err(ArrangeError::TooManyPasses {
                    vertex: v,
                    passes: chords.len(),
                });
            }
            let disc = resolve_disc(&rim, &chords, next, &mut unions, &mut rim_cells);
            // Face pieces come in the order of the outgoing half-edges.
            let face_cells = rim
                .iter()
                .zip(&rim_cells)
                .filter(|(r, _)| matches!(r, Rim::Piece(p) if *p < n_faces))
                .map(|(_, &c)| c);
            for (h, c) in mesh.outgoing(v).zip(face_cells) {
                corner_cell[h as usize] = c;
            }
            for (r, &c) in rim.iter().zip(&rim_cells) {
                if let Rim::Outside(j) = r {
                    outside.entry(v).or_insert([u32::MAX; 2])[usize::from(*j)] = c;
                }
            }
            for x in &disc.crossings {
                let (a, b) = (chords[x.a].pass, chords[x.b].pass);
                loop_crossed[a.loop_id as usize] = true;
                loop_crossed[b.loop_id as usize] = true;
                crossing_list.push((v, a.loop_id, b.loop_id));
                corners.extend_from_slice(&x.corner_cells);
                details.push(Intersection {
                    vertex: v,
                    passes: [a, b],
                    along: x.along,
                    to_right: x.to_right,
                    corner_regions: [0; 4],
                    corner_cells: x.corner_cells,
                });
            }
            next += disc.cells;
        }
        cell_base.push(next);
        let mut dsu = UnionFind::new(next as usize);
        for (a, b) in unions {
            dsu.union(a, b);
        }
        // Regions, numbered by their smallest piece.
        let mut region_of_root: HashMap<u32, u32> = HashMap::new();
        let mut piece_region = vec![0u32; next as usize];
        let mut regions: Vec<Region> = Vec::new();
        for p in 0..next {
            let r = dsu.find(p);
            let id = *region_of_root.entry(r).or_insert_with(|| {
                regions.push(Region::default());
                regions.len() as u32 - 1
            });
            piece_region[p as usize] = id;
            let region = &mut regions[id as usize];
            if p < n_faces {
                region.euler += 1;
                region.faces += 1;
            } else if p < n_faces + n_gaps {
                region.euler -= 1;
            } else {
                region.euler += 1;
            }
        }
        for c in corners {
            regions[piece_region[c as usize] as usize].corners += 1;
        }
        let mut singularity_region = Vec::with_capacity(singularities.len());
        for (i, s) in singularities.iter().enumerate() {
            let r = piece_region[cell_base[s.vertex as usize] as usize];
            singularity_region.push(r);
            let region = &mut regions[r as usize];
            region.singularities.push(i as u32);
            region.index_quarters += s.index_quarters;
        }
        let inconsistent_intervals = self.boundary_intervals(&outside, &piece_region, &mut regions);
        let free_loops = loop_crossed[..self.n_closed]
            .iter()
            .filter(|&&c| !c)
            .count();
        let free_paths = loop_crossed[self.n_closed..]
            .iter()
            .filter(|&&c| !c)
            .count();
        for x in &mut details {
            x.corner_regions = x.corner_cells.map(|c| piece_region[c as usize]);
        }
        let mut arrangement = Arrangement {
            regions,
            piece_region,
            gap_base,
            cell_base,
            singularity_region,
            intersections: details.len(),
            crossings: crossing_list,
            free_loops,
            free_paths,
            inconsistent_intervals,
            strands: self.strands,
            details,
            corner_cell,
            segment_list: Vec::new(),
            end_segments: Vec::new(),
            inconsistent_segments: 0,
        };
        arrangement.build_segments(mesh, &self.loops, self.n_closed)?;
        Ok(arrangement)
    }

    /// Counts every region's boundary intervals and circles (see [`Region`]) from the
    /// cells of the boundary vertices' discs: walking each boundary loop, a path end
    /// closes an interval, and the vertices between two ends are on the same one.
    /// Returns the intervals whose cells lie in more than one region (0 for a
    /// consistent arrangement).
    fn boundary_intervals(
        &self,
        outside: &HashMap<u32, [u32; 2]>,
        piece_region: &[u32],
        regions: &mut [Region],
    ) -> usize {
        let mesh = self.mesh;
        let region = |v: u32, j: usize| {
            outside
                .get(&v)
                .map(|c| c[j])
                .filter(|&c| c != u32::MAX)
                .map(|c| piece_region[c as usize])
        };
        let mut inconsistent = 0;
        for boundary in mesh.boundary_loops() {
            let vertices: Vec<u32> = boundary.iter().map(|&h| mesh.tail(h)).collect();
            let exits: Vec<usize> = (0..vertices.len())
                .filter(|&i| self.ends.contains_key(&vertices[i]))
                .collect();
            if exits.is_empty() {
                if let Some(r) = region(vertices[0], 0) {
                    regions[r as usize].boundary_circles += 1;
                }
                continue;
            }
            for (k, &i) in exits.iter().enumerate() {
                let j = exits[(k + 1) % exits.len()];
                let Some(r) = region(vertices[i], 1) else {
                    inconsistent += 1;
                    continue;
                };
                // The vertices after i up to and including j, on side 0.
                let span = (j + vertices.len() - i - 1) % vertices.len() + 1;
                let agree =
                    (1..=span).all(|d| region(vertices[(i + d) % vertices.len()], 0) == Some(r));
                inconsistent += usize::from(!agree);
                regions[r as usize].boundary_intervals += 1;
            }
        }
        inconsistent
    }
}
