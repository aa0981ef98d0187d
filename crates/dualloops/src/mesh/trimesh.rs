//! The triangle mesh with index-based half-edge connectivity.

use glam::DVec3;

use super::build::{PolygonSoup, Repairs, build};
use super::error::{MeshError, SurfaceError};

/// Marks a missing half-edge (the twin of a boundary half-edge).
pub const NONE: u32 = u32::MAX;

/// A manifold, consistently oriented triangle mesh with half-edge connectivity.
///
/// Half-edges are implicit in the faces: half-edge `h = 3 f + i` runs from corner `i`
/// of face `f` to corner `(i + 1) % 3`, so `next`, `prev`, `face` and the end points
/// are arithmetic and only `twin` is stored. Boundary half-edges have no twin
/// ([`NONE`]); there are no explicit "outside" half-edges.
///
/// Invariants, established by [`TriMesh::from_soup`] and relied on everywhere:
/// every edge has one or two faces, twins run in opposite directions, every vertex is
/// used by a face and its faces form a single fan, all coordinates are finite, and no
/// face has zero area. Closed components have outward normals (positive volume).
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    twin: Vec<u32>,
    he_edge: Vec<u32>,
    edge_he: Vec<u32>,
    vertex_he: Vec<u32>,
}

/// The connected components of a mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Number of components.
    pub count: usize,
    /// Component label of each face, in `0..count`, numbered in order of first face.
    pub face_component: Vec<u32>,
}

impl TriMesh {
    /// Builds a mesh from a polygon soup, validating it and repairing what can be
    /// repaired safely. See [`Repairs`] for what is repaired and [`MeshError`] for what
    /// is refused.
    pub fn from_soup(soup: PolygonSoup) -> Result<(TriMesh, Repairs), MeshError> {
        build(soup)
    }

    /// Builds a mesh from positions and triangles (see [`TriMesh::from_soup`]), discarding
    /// the repair report.
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<TriMesh, MeshError> {
        build(PolygonSoup::new(positions, triangles)).map(|(m, _)| m)
    }

    /// Assembles a mesh from arrays whose invariants the caller (the builder) has
    /// established.
    pub(crate) fn from_parts(
        positions: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        twin: Vec<u32>,
        he_edge: Vec<u32>,
        edge_he: Vec<u32>,
        vertex_he: Vec<u32>,
    ) -> TriMesh {
        TriMesh {
            positions,
            triangles,
            twin,
            he_edge,
            edge_he,
            vertex_he,
        }
    }

    // ---------------------------------------------------------------- counts

    /// Number of vertices.
    #[inline]
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }
    /// Number of triangles.
    #[inline]
    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }
    /// Number of undirected edges.
    #[inline]
    pub fn n_edges(&self) -> usize {
        self.edge_he.len()
    }
    /// Number of half-edges (three per face).
    #[inline]
    pub fn n_halfedges(&self) -> usize {
        self.twin.len()
    }

    // ---------------------------------------------------------------- elements

    /// All vertex positions.
    #[inline]
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }
    /// The position of vertex `v`.
    #[inline]
    pub fn position(&self, v: u32) -> DVec3 {
        self.positions[v as usize]
    }
    /// All triangles, counter-clockwise seen from outside.
    #[inline]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
    /// The three vertices of face `f`.
    #[inline]
    pub fn triangle(&self, f: u32) -> [u32; 3] {
        self.triangles[f as usize]
    }
    /// The three corner positions of face `f`.
    #[inline]
    pub fn triangle_positions(&self, f: u32) -> [DVec3; 3] {
        let [a, b, c] = self.triangle(f);
        [self.position(a), self.position(b), self.position(c)]
    }

    // ---------------------------------------------------------------- half-edges

    /// The next half-edge in the same face.
    #[inline]
    pub fn next(&self, h: u32) -> u32 {
        if h % 3 == 2 { h - 2 } else { h + 1 }
    }
    /// The previous half-edge in the same face.
    #[inline]
    pub fn prev(&self, h: u32) -> u32 {
        if h.is_multiple_of(3) { h + 2 } else { h - 1 }
    }
    /// The opposite half-edge, or `None` on the boundary.
    #[inline]
    pub fn twin(&self, h: u32) -> Option<u32> {
        let t = self.twin[h as usize];
        (t != NONE).then_some(t)
    }
    /// The raw twin array ([`NONE`] on the boundary), for tight loops.
    #[inline]
    pub fn twins(&self) -> &[u32] {
        &self.twin
    }
    /// The three half-edges of face `f`, in order (the first starts at its first
    /// vertex).
    #[inline]
    pub fn face_halfedges(&self, f: u32) -> [u32; 3] {
        [3 * f, 3 * f + 1, 3 * f + 2]
    }
    /// The faces sharing an edge with face `f` (fewer than three on the boundary).
    pub fn face_neighbours(&self, f: u32) -> impl Iterator<Item = u32> + '_ {
        self.face_halfedges(f)
            .into_iter()
            .filter_map(|h| self.twin(h).map(|t| self.face(t)))
    }
    /// The face of half-edge `h`.
    #[inline]
    pub fn face(&self, h: u32) -> u32 {
        h / 3
    }
    /// The vertex half-edge `h` starts at.
    #[inline]
    pub fn tail(&self, h: u32) -> u32 {
        self.triangles[(h / 3) as usize][(h % 3) as usize]
    }
    /// The vertex half-edge `h` points to.
    #[inline]
    pub fn head(&self, h: u32) -> u32 {
        self.tail(self.next(h))
    }
    /// The vector from the tail to the head of `h`.
    #[inline]
    pub fn halfedge_vector(&self, h: u32) -> DVec3 {
        self.position(self.head(h)) - self.position(self.tail(h))
    }
    /// The undirected edge of half-edge `h`.
    #[inline]
    pub fn edge(&self, h: u32) -> u32 {
        self.he_edge[h as usize]
    }
    /// A half-edge of edge `e` (the one with a face on its left; on the boundary the
    /// only one).
    #[inline]
    pub fn edge_halfedge(&self, e: u32) -> u32 {
        self.edge_he[e as usize]
    }
    /// The two end vertices of edge `e`.
    #[inline]
    pub fn edge_vertices(&self, e: u32) -> [u32; 2] {
        let h = self.edge_halfedge(e);
        [self.tail(h), self.head(h)]
    }
    /// Whether `h` lies on the boundary (has no twin).
    #[inline]
    pub fn is_boundary_halfedge(&self, h: u32) -> bool {
        self.twin[h as usize] == NONE
    }
    /// Whether edge `e` lies on the boundary.
    #[inline]
    pub fn is_boundary_edge(&self, e: u32) -> bool {
        self.is_boundary_halfedge(self.edge_halfedge(e))
    }

    // ---------------------------------------------------------------- vertices

    /// The first outgoing half-edge of `v` in counter-clockwise order; for a boundary
    /// vertex, the outgoing boundary half-edge.
    #[inline]
    pub fn vertex_halfedge(&self, v: u32) -> u32 {
        self.vertex_he[v as usize]
    }
    /// Whether `v` lies on the boundary.
    #[inline]
    pub fn is_boundary_vertex(&self, v: u32) -> bool {
        self.is_boundary_halfedge(self.vertex_halfedge(v))
    }
    /// The outgoing half-edge after `h` counter-clockwise around its tail, if any.
    #[inline]
    pub fn rotate_ccw(&self, h: u32) -> Option<u32> {
        self.twin(self.prev(h))
    }
    /// The outgoing half-edges of `v` in counter-clockwise order (seen from outside).
    pub fn outgoing(&self, v: u32) -> Outgoing<'_> {
        let start = self.vertex_halfedge(v);
        Outgoing {
            mesh: self,
            start,
            current: Some(start),
        }
    }
    /// The half-edge from `v` to `w`, if they are neighbours (a scan of `v`'s ring).
    pub fn halfedge_between(&self, v: u32, w: u32) -> Option<u32> {
        self.outgoing(v).find(|&h| self.head(h) == w)
    }
    /// The edge joining `v` and `w`, either way round (on the boundary only one of its
    /// half-edges exists, which [`TriMesh::halfedge_between`] finds from its tail only).
    pub fn edge_between(&self, v: u32, w: u32) -> Option<u32> {
        self.halfedge_between(v, w)
            .or_else(|| self.halfedge_between(w, v))
            .map(|h| self.edge(h))
    }
    /// The neighbours of `v` in counter-clockwise order. For a boundary vertex the
    /// list runs from one boundary neighbour to the other.
    pub fn one_ring(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let tail = self
            .is_boundary_vertex(v)
            .then(|| {
                // The last outgoing half-edge's face closes with the other boundary neighbour.
                let last = self.outgoing(v).last().unwrap_or(self.vertex_halfedge(v));
                self.tail(self.prev(last))
            })
            .into_iter();
        self.outgoing(v).map(|h| self.head(h)).chain(tail)
    }
    /// The faces around `v` in counter-clockwise order.
    pub fn vertex_faces(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.outgoing(v).map(|h| h / 3)
    }
    /// Number of edges at `v`.
    pub fn valence(&self, v: u32) -> usize {
        self.outgoing(v).count() + usize::from(self.is_boundary_vertex(v))
    }

    // ---------------------------------------------------------------- topology

    /// Number of boundary edges.
    pub fn n_boundary_edges(&self) -> usize {
        self.twin.iter().filter(|&&t| t == NONE).count()
    }
    /// Whether the surface has no boundary.
    pub fn is_closed(&self) -> bool {
        !self.twin.contains(&NONE)
    }

    /// The boundary loops, each as its boundary half-edges in order (the surface on
    /// their left), starting with the smallest half-edge index of the loop.
    pub fn boundary_loops(&self) -> Vec<Vec<u32>> {
        let mut seen = vec![false; self.n_halfedges()];
        let mut loops = Vec::new();
        for h in 0..self.n_halfedges() as u32 {
            if !self.is_boundary_halfedge(h) || seen[h as usize] {
                continue;
            }
            let mut lp = Vec::new();
            let mut cur = h;
            while !seen[cur as usize] {
                seen[cur as usize] = true;
                lp.push(cur);
                cur = self.next_boundary_halfedge(cur);
            }
            loops.push(lp);
        }
        loops
    }

    /// The boundary half-edge that follows boundary half-edge `h` along its loop.
    fn next_boundary_halfedge(&self, h: u32) -> u32 {
        // Rotate clockwise around head(h), starting from the half-edge after h in its face,
        // until the outgoing half-edge has no twin.
        let mut cur = self.next(h);
        while let Some(t) = self.twin(cur) {
            cur = self.next(t);
        }
        cur
    }

    /// V − E + F.
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices() as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }

    /// The connected components (faces connected through edges; bow-ties are refused at
    /// construction, so this is also connectivity through vertices).
    pub fn components(&self) -> Components {
        let mut label = vec![NONE; self.n_faces()];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for seed in 0..self.n_faces() {
            if label[seed] != NONE {
                continue;
            }
            label[seed] = count;
            stack.push(seed as u32);
            while let Some(f) = stack.pop() {
                for h in 3 * f..3 * f + 3 {
                    if let Some(t) = self.twin(h) {
                        let g = (t / 3) as usize;
                        if label[g] == NONE {
                            label[g] = count;
                            stack.push(t / 3);
                        }
                    }
                }
            }
            count += 1;
        }
        Components {
            count: count as usize,
            face_component: label,
        }
    }

    /// The genus, summed over components: (2C − χ − b) / 2 for C components and b
    /// boundary loops.
    pub fn genus(&self) -> i64 {
        let c = self.components().count as i64;
        let b = self.boundary_loops().len() as i64;
        (2 * c - self.euler_characteristic() - b) / 2
    }

    /// Checks what the layout pipeline needs beyond validity: one closed component.
    pub fn require_closed_connected(&self) -> Result<(), SurfaceError> {
        self.require_closed()?;
        self.require_connected()
    }

    /// Checks that the surface is one component (closed or with boundary), as one run
    /// of the layout pipeline needs.
    pub fn require_connected(&self) -> Result<(), SurfaceError> {
        let components = self.components().count;
        if components != 1 {
            return Err(SurfaceError::SeveralComponents { components });
        }
        Ok(())
    }

    /// Checks that the surface has no boundary, as the layout pipeline needs (on every
    /// component).
    pub fn require_closed(&self) -> Result<(), SurfaceError> {
        let loops = self.boundary_loops();
        if !loops.is_empty() {
            return Err(SurfaceError::HasBoundary {
                loops: loops.len(),
                edges: loops.iter().map(Vec::len).sum(),
            });
        }
        Ok(())
    }

    // ---------------------------------------------------------------- geometry

    /// The (non-normalised) normal of face `f`, with length twice its area.
    #[inline]
    pub fn face_area_vector(&self, f: u32) -> DVec3 {
        let [a, b, c] = self.triangle_positions(f);
        (b - a).cross(c - a)
    }
    /// The unit normal of face `f`.
    #[inline]
    pub fn face_normal(&self, f: u32) -> DVec3 {
        self.face_area_vector(f).normalize_or_zero()
    }
    /// The area of face `f`.
    #[inline]
    pub fn face_area(&self, f: u32) -> f64 {
        0.5 * self.face_area_vector(f).length()
    }
    /// The centroid of face `f`.
    #[inline]
    pub fn face_centroid(&self, f: u32) -> DVec3 {
        let [a, b, c] = self.triangle_positions(f);
        (a + b + c) / 3.0
    }
    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.n_faces() as u32).map(|f| self.face_area(f)).sum()
    }
    /// The length of edge `e`.
    #[inline]
    pub fn edge_length(&self, e: u32) -> f64 {
        self.halfedge_vector(self.edge_halfedge(e)).length()
    }
    /// The mean edge length.
    pub fn mean_edge_length(&self) -> f64 {
        if self.n_edges() == 0 {
            return 0.0;
        }
        let sum: f64 = (0..self.n_edges() as u32)
            .map(|e| self.edge_length(e))
            .sum();
        sum / self.n_edges() as f64
    }
    /// The dihedral angle of edge `e` in radians: the angle between the normals of its
    /// two faces, 0 where the surface is flat, up to π for a folded edge. `None` on the
    /// boundary. Positive on convex edges, negative on concave ones.
    pub fn dihedral_angle(&self, e: u32) -> Option<f64> {
        let h = self.edge_halfedge(e);
        let t = self.twin(h)?;
        let n1 = self.face_normal(h / 3);
        let n2 = self.face_normal(t / 3);
        let axis = self.halfedge_vector(h).normalize_or_zero();
        // Signed angle from n1 to n2 about the edge direction: convex edges turn the normal
        // the same way as the edge's tangent frame (n × axis points into face 2).
        let sin = n1.cross(n2).dot(axis);
        let cos = n1.dot(n2).clamp(-1.0, 1.0);
        Some(sin.atan2(cos))
    }
    /// The edges whose unsigned dihedral angle exceeds `threshold_deg` degrees.
    pub fn sharp_edges(&self, threshold_deg: f64) -> Vec<u32> {
        let threshold = threshold_deg.to_radians();
        (0..self.n_edges() as u32)
            .filter(|&e| self.dihedral_angle(e).is_some_and(|a| a.abs() > threshold))
            .collect()
    }
    /// The axis-aligned bounding box as (min, max).
    pub fn bounding_box(&self) -> (DVec3, DVec3) {
        self.positions.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }
    /// The signed enclosed volume (meaningful for closed surfaces; positive when the
    /// normals point outward).
    pub fn signed_volume(&self) -> f64 {
        (0..self.n_faces() as u32)
            .map(|f| {
                let [a, b, c] = self.triangle_positions(f);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// The mesh with every triangle split in four at its edge midpoints (flat: the
    /// surface is unchanged). Vertices `0..V` are this mesh's and the midpoint of edge
    /// `e` is vertex `V + e`; the children of face `f` are faces `4f..4f + 4`: the
    /// corners at its first, second and third vertex, then the middle one.
    ///
    /// Errors only if the builder refused or renumbered the result, which a valid mesh
    /// never causes (callers check the counts if they rely on the numbering).
    pub fn split_in_four(&self) -> Result<TriMesh, MeshError> {
        let n_old = self.n_vertices() as u32;
        let mut positions = self.positions.clone();
        positions.reserve(self.n_edges());
        for e in 0..self.n_edges() as u32 {
            let [a, b] = self.edge_vertices(e);
            positions.push(0.5 * (self.position(a) + self.position(b)));
        }
        let mut triangles = Vec::with_capacity(4 * self.n_faces());
        for f in 0..self.n_faces() as u32 {
            let [a, b, c] = self.triangle(f);
            let mid = |i: u32| n_old + self.edge(3 * f + i);
            let (ab, bc, ca) = (mid(0), mid(1), mid(2));
            triangles.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        TriMesh::new(positions, triangles)
    }

    /// Consumes the mesh, returning its positions and triangles.
    pub fn into_parts(self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        (self.positions, self.triangles)
    }
}

/// Iterator over the outgoing half-edges of a vertex, counter-clockwise.
#[derive(Debug, Clone)]
pub struct Outgoing<'a> {
    mesh: &'a TriMesh,
    start: u32,
    current: Option<u32>,
}

impl Iterator for Outgoing<'_> {
    type Item = u32;
    #[inline]
    fn next(&mut self) -> Option<u32> {
        let h = self.current?;
        self.current = self.mesh.rotate_ccw(h).filter(|&n| n != self.start);
        Some(h)
    }
}
