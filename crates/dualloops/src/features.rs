//! Sharp feature curves (paper section 6): edges whose dihedral angle exceeds a
//! threshold, chained into curves between corners.
//!
//! A *corner* is a feature vertex where the curve network does not simply continue:
//! one feature edge (an end), three or more (a junction), or two that meet at an angle
//! sharper than [`FeatureOptions::corner_angle_deg`]. Curves run from corner to corner,
//! or close on themselves. Connected pieces of the network shorter than
//! [`FeatureOptions::min_length`] are dropped: on scanned or organic surfaces a few
//! edges are sharp by noise, and a constraint there would only pin the field to it.
//!
//! The later stages see the curves on refined copies of the surface
//! ([`Features::on_refined`]): the field constrains the faces along them, the loops may
//! not cross them on the M2 sheet of their tangent ([`crate::propagate::Obstacles`]),
//! and the layout traces its arcs along them ([`crate::primal`]).
//!
//! # Boundaries
//!
//! A surface's boundary is a curve the field must follow too, always (whatever the
//! feature options): [`Boundary`] holds, per boundary vertex, the boundary's *turning*
//! κ_v = π − Σ (the corner angles of its faces at v), the discrete geodesic curvature,
//! positive where the boundary turns towards the surface (a convex corner), and the
//! *corner index* the field must have there, in quarter turns:
//! round(κ_v / 90°) ([`corner_quarters`]). A flat square's corners turn by 90° and get
//! +1, an L-shape's reflex corner −90° and −1, a cusp sharper than 45° +2; a vertex
//! where the boundary turns by less than [`BOUNDARY_CORNER_DEG`] = 45° is no corner
//! (index 0: the field turns with the boundary). 45° is the one threshold that works
//! whatever the triangulation: a face holding both boundary edges of a vertex can only
//! follow one of them, and the cross it has then meets the other edge at the turning's
//! nearest multiple of 90° off. Why the sum comes out right: Gauss–Bonnet,
//! Σ_interior K_v + Σ_boundary κ_v = 2πχ, exactly, for any triangle mesh; see
//! [`crate::field`] for the index.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::DVec3;
use thiserror::Error;

use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

/// The default feature angle, in degrees: dihedral angles above it are sharp. A
/// machined part's edges are 90° or so; on coarse meshes of smooth shapes, a few edges
/// reach 40–50° where the shape bends tightly, and very few 60°.
pub const DEFAULT_FEATURE_ANGLE_DEG: f64 = 60.0;

/// [`Features::auto`] turns features on when the curves at the default angle are at
/// least this many bounding-box diagonals long. On the shared models, the mechanical
/// parts have 6–13 diagonals of curves at 60°, the smooth ones at most 0.35.
pub const AUTO_MIN_LENGTH: f64 = 1.0;

/// Options of [`Features::detect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureOptions {
    /// Edges whose unsigned dihedral angle exceeds this many degrees are sharp.
    /// Default: [`DEFAULT_FEATURE_ANGLE_DEG`].
    pub angle_deg: f64,
    /// A connected piece of the feature network shorter than this fraction of the
    /// bounding-box diagonal is dropped. Default: `0.03`.
    pub min_length: f64,
    /// Two feature edges meeting at a vertex at a turn sharper than this many degrees
    /// make the vertex a corner, where a curve ends. Default: `50.0`.
    pub corner_angle_deg: f64,
}

impl Default for FeatureOptions {
    fn default() -> Self {
        FeatureOptions {
            angle_deg: DEFAULT_FEATURE_ANGLE_DEG,
            min_length: 0.03,
            corner_angle_deg: 50.0,
        }
    }
}

impl FeatureOptions {
    /// The default options at another feature angle.
    pub fn at_angle(angle_deg: f64) -> FeatureOptions {
        FeatureOptions {
            angle_deg,
            ..FeatureOptions::default()
        }
    }
}

/// Why features could not be carried to a refined surface.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum FeatureError {
    /// Two consecutive curve vertices are neither joined by an edge of the refined
    /// surface nor by a path of its vertices along their segment: the surface was not a
    /// refinement of the one the features were found on.
    #[error(
        "feature curve {curve}: vertices {from} and {to} are not joined on the refined surface"
    )]
    NotARefinement {
        /// The curve.
        curve: usize,
        /// The first of the two vertices.
        from: u32,
        /// The second.
        to: u32,
    },
}

/// One feature curve: a path of mesh vertices along sharp edges.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FeatureCurve {
    /// Its vertices in order; for a closed curve the first is not repeated at the end.
    pub vertices: Vec<u32>,
    /// Whether it closes on itself (no corner on it).
    pub closed: bool,
}

impl FeatureCurve {
    /// Its edges as vertex pairs, in order.
    pub fn segments(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let n = self.vertices.len();
        let m = if self.closed { n } else { n.saturating_sub(1) };
        (0..m).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }
}

/// The feature curves of one surface, with per-edge and per-vertex lookups.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    curves: Vec<FeatureCurve>,
    /// Per edge of the surface: on a curve.
    edge: Vec<bool>,
    /// Per vertex: number of curve edges at it.
    degree: Vec<u8>,
    corners: Vec<u32>,
    sharp_edges: usize,
    angle_deg: Option<f64>,
    corner_angle_deg: f64,
}

impl Features {
    /// No features on `mesh`.
    pub fn none(mesh: &TriMesh) -> Features {
        Features {
            curves: Vec::new(),
            edge: vec![false; mesh.n_edges()],
            degree: vec![0; mesh.n_vertices()],
            corners: Vec::new(),
            sharp_edges: 0,
            angle_deg: None,
            corner_angle_deg: FeatureOptions::default().corner_angle_deg,
        }
    }

    /// Detects the sharp edges of `mesh` and chains them into curves.
    pub fn detect(mesh: &TriMesh, options: &FeatureOptions) -> Features {
        let sharp = mesh.sharp_edges(options.angle_deg);
        let (lo, hi) = mesh.bounding_box();
        let min_length = options.min_length * (hi - lo).length();
        // Connected pieces and their lengths.
        let mut pieces = UnionFind::new(mesh.n_vertices());
        for &e in &sharp {
            let [a, b] = mesh.edge_vertices(e);
            pieces.union(a, b);
        }
        let mut length = vec![0.0f64; mesh.n_vertices()];
        for &e in &sharp {
            let root = pieces.find(mesh.edge_vertices(e)[0]);
            length[root as usize] += mesh.edge_length(e);
        }
        let mut edge = vec![false; mesh.n_edges()];
        for &e in &sharp {
            let root = pieces.find(mesh.edge_vertices(e)[0]);
            if length[root as usize] >= min_length {
                edge[e as usize] = true;
            }
        }
        let mut features = Features::from_edges(mesh, edge, options.corner_angle_deg);
        features.sharp_edges = sharp.len();
        features.angle_deg = Some(options.angle_deg);
        features
    }

    /// The default: the features at [`DEFAULT_FEATURE_ANGLE_DEG`] if the surface has
    /// sharp edges, that is, if their curves (short pieces dropped) are at least
    /// [`AUTO_MIN_LENGTH`] bounding-box diagonals long; else none.
    pub fn auto(mesh: &TriMesh) -> Features {
        let features = Features::detect(mesh, &FeatureOptions::default());
        let (lo, hi) = mesh.bounding_box();
        if features.length(mesh) >= AUTO_MIN_LENGTH * (hi - lo).length() {
            features
        } else {
            Features::none(mesh)
        }
    }

    /// The features of a surface given its feature edges: chained between corners.
    fn from_edges(mesh: &TriMesh, edge: Vec<bool>, corner_angle_deg: f64) -> Features {
        let nv = mesh.n_vertices();
        let mut degree = vec![0u8; nv];
        for e in (0..mesh.n_edges() as u32).filter(|&e| edge[e as usize]) {
            for v in mesh.edge_vertices(e) {
                degree[v as usize] = degree[v as usize].saturating_add(1);
            }
        }
        let feature_out = |v: u32| {
            mesh.outgoing(v)
                .filter(|&h| edge[mesh.edge(h) as usize])
                .collect::<Vec<u32>>()
        };
        let cos_corner = corner_angle_deg.to_radians().cos();
        let is_corner = |v: u32| match degree[v as usize] {
            0 => false,
            2 => {
                let out = feature_out(v);
                let a = mesh.halfedge_vector(out[0]).normalize_or_zero();
                let b = mesh.halfedge_vector(out[1]).normalize_or_zero();
                // Straight on is a = −b; the turn is the angle between a and −b.
                (-a).dot(b) < cos_corner
            }
            _ => true,
        };
        let corners: Vec<u32> = (0..nv as u32).filter(|&v| is_corner(v)).collect();
        let mut corner = vec![false; nv];
        for &c in &corners {
            corner[c as usize] = true;
        }
        let mut used = vec![false; mesh.n_edges()];
        let mut curves = Vec::new();
        // Walks from `v` along feature half-edge `h` until a corner or back at `stop`.
        let walk = |mut h: u32, used: &mut Vec<bool>, stop: u32| {
            let mut vertices = vec![mesh.tail(h)];
            loop {
                used[mesh.edge(h) as usize] = true;
                let w = mesh.head(h);
                if w == stop || corner[w as usize] {
                    if w != stop || corner[w as usize] {
                        vertices.push(w);
                    }
                    return (vertices, w == stop && !corner[w as usize]);
                }
                vertices.push(w);
                let next = mesh.outgoing(w).find(|&g| {
                    let e = mesh.edge(g);
                    edge[e as usize] && !used[e as usize]
                });
                match next {
                    Some(g) => h = g,
                    // A closed chain through a corner-free vertex whose edges are all
                    // used: it came back around.
                    None => return (vertices, false),
                }
            }
        };
        for &c in &corners {
            for h in feature_out(c) {
                if !used[mesh.edge(h) as usize] {
                    let (vertices, closed) = walk(h, &mut used, u32::MAX);
                    curves.push(FeatureCurve { vertices, closed });
                }
            }
        }
        // What is left are closed curves without corners.
        for v in 0..nv as u32 {
            if let Some(h) = feature_out(v)
                .into_iter()
                .find(|&h| !used[mesh.edge(h) as usize])
            {
                let (vertices, closed) = walk(h, &mut used, v);
                curves.push(FeatureCurve { vertices, closed });
            }
        }
        Features {
            curves,
            edge,
            degree,
            corners,
            sharp_edges: 0,
            angle_deg: None,
            corner_angle_deg,
        }
    }

    /// The same curves on `refined`, a surface that keeps this one's vertices (same
    /// indices and positions) and splits some of its edges at new vertices (as
    /// [`TriMesh::split_in_four`] and the field's splitting of edges between
    /// singularities do).
    pub fn on_refined(&self, refined: &TriMesh) -> Result<Features, FeatureError> {
        let mut edge = vec![false; refined.n_edges()];
        let n_coarse = self.degree.len() as u32;
        for (i, curve) in self.curves.iter().enumerate() {
            for (a, b) in curve.segments() {
                let mut path = Vec::new();
                if !thread(refined, n_coarse, a, b, &mut path) {
                    return Err(FeatureError::NotARefinement {
                        curve: i,
                        from: a,
                        to: b,
                    });
                }
                for h in path {
                    edge[refined.edge(h) as usize] = true;
                }
            }
        }
        // A refinement keeps straight curves straight, so the corners are the same.
        let mut features = Features::from_edges(refined, edge, self.corner_angle_deg);
        features.sharp_edges = self.sharp_edges;
        features.angle_deg = self.angle_deg;
        Ok(features)
    }

    /// The curves.
    pub fn curves(&self) -> &[FeatureCurve] {
        &self.curves
    }

    /// Whether there is no feature curve.
    pub fn is_empty(&self) -> bool {
        self.curves.is_empty()
    }

    /// The feature angle they were detected at; `None` for [`Features::none`].
    pub fn angle_deg(&self) -> Option<f64> {
        self.angle_deg
    }

    /// How many edges were sharp before short pieces were dropped (on the surface they
    /// were detected on).
    pub fn sharp_edges(&self) -> usize {
        self.sharp_edges
    }

    /// Whether edge `e` lies on a curve.
    #[inline]
    pub fn is_feature_edge(&self, e: u32) -> bool {
        self.edge.get(e as usize).copied().unwrap_or(false)
    }

    /// Whether vertex `v` lies on a curve.
    #[inline]
    pub fn is_feature_vertex(&self, v: u32) -> bool {
        self.degree.get(v as usize).is_some_and(|&d| d > 0)
    }

    /// The corners: curve ends, junctions and sharp turns, in vertex order.
    pub fn corners(&self) -> &[u32] {
        &self.corners
    }

    /// The edges on curves.
    pub fn edges(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.edge.len() as u32).filter(|&e| self.edge[e as usize])
    }

    /// The total length of the curves on `mesh` (the surface they are on).
    pub fn length(&self, mesh: &TriMesh) -> f64 {
        self.edges().map(|e| mesh.edge_length(e)).sum()
    }
}

/// Appends to `path` the half-edges from `a` to `b` on `mesh`, a refinement of a surface
/// on which they are joined by an edge and whose `n_coarse` vertices it keeps: that edge,
/// or a chain through new vertices (index `n_coarse` or more) on the segment between
/// them, each further along than the one before; false if there is none.
///
/// The chain is searched breadth first, not taken from the nearest vertex on the
/// segment: where two coarse vertices share a position and a neighbour, the vertices
/// splitting their edges to it share positions too, and only one leads on to `b`.
fn thread(mesh: &TriMesh, n_coarse: u32, a: u32, b: u32, path: &mut Vec<u32>) -> bool {
    if let Some(h) = mesh.halfedge_between(a, b) {
        path.push(h);
        return true;
    }
    let (pa, pb) = (mesh.position(a), mesh.position(b));
    let d = pb - pa;
    // A split vertex's rounding is relative to its coordinates, not to the segment: on a
    // segment shorter than ~10⁻⁶ of them (an edge split again and again) the second
    // term is the larger.
    let ulps = 8.0 * f64::EPSILON * pa.abs().max(pb.abs()).max_element();
    let tolerance = (1e-9 * d.length() + ulps).max(f64::MIN_POSITIVE);
    // How far along the segment `p` lies, if it lies on it strictly between the ends.
    let along = |p: DVec3| {
        let t = (p - pa).dot(d) / d.length_squared().max(f64::MIN_POSITIVE);
        (t > 0.0 && t < 1.0 && (pa + d * t).distance(p) <= tolerance).then_some(t)
    };
    // The chain's vertices found so far: (vertex, along, index of the one before, the
    // half-edge from it).
    let mut found: Vec<(u32, f64, usize, u32)> = vec![(a, 0.0, 0, 0)];
    let mut i = 0;
    while i < found.len() {
        let (v, t, _, _) = found[i];
        for h in mesh.outgoing(v) {
            let w = mesh.head(h);
            if w == b {
                let start = path.len();
                path.push(h);
                let mut k = i;
                while k != 0 {
                    path.push(found[k].3);
                    k = found[k].2;
                }
                path[start..].reverse();
                return true;
            }
            if w < n_coarse || found.iter().any(|x| x.0 == w) {
                continue;
            }
            if let Some(s) = along(mesh.position(w)).filter(|&s| s > t) {
                found.push((w, s, i, h));
            }
        }
        i += 1;
    }
    false
}

/// The boundary turning (degrees) from which a boundary vertex is a corner: the field
/// turns with the boundary where it turns by less, and keeps its direction (turning by
/// the difference to the nearest multiple of 90°) where it turns by more. Not an
/// option: see the module docs for why only 45° works on every triangulation. A turn of
/// exactly 45° rounds away from zero, to a corner.
pub const BOUNDARY_CORNER_DEG: f64 = 45.0;

/// The field index in quarter turns that a boundary vertex turning by `turning`
/// radians ([`Boundary::turning`]) must have: its nearest multiple of 90°, in quarter
/// turns (ties away from zero). 0 (no corner) below [`BOUNDARY_CORNER_DEG`]; a NaN
/// turning (not from a valid mesh) gives 0.
pub fn corner_quarters(turning: f64) -> i32 {
    let q = (turning / FRAC_PI_2).round();
    if q.is_finite() { q as i32 } else { 0 }
}

/// The boundary of a surface as curves the field follows: per vertex its turning and
/// corner index, the corners, and the boundary loops cut at them (see the module docs).
/// Empty on a closed surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// Per vertex, κ_v = π − Σ corner angles on the boundary, 0 inside.
    turning: Vec<f64>,
    /// The boundary vertices with a non-zero [`corner_quarters`], in vertex order.
    corners: Vec<u32>,
    /// The boundary loops cut at the corners.
    curves: Vec<FeatureCurve>,
    /// Number of boundary edges.
    edges: usize,
}

impl Boundary {
    /// The boundary of `mesh`.
    pub fn of(mesh: &TriMesh) -> Boundary {
        let nv = mesh.n_vertices();
        let mut turning = vec![0.0; nv];
        for v in 0..nv as u32 {
            if mesh.is_boundary_vertex(v) {
                turning[v as usize] = boundary_turning(mesh, v);
            }
        }
        let corners: Vec<u32> = (0..nv as u32)
            .filter(|&v| corner_quarters(turning[v as usize]) != 0)
            .collect();
        let is_corner = |v: u32| corner_quarters(turning[v as usize]) != 0;
        let mut curves = Vec::new();
        let mut edges = 0;
        for lp in mesh.boundary_loops() {
            edges += lp.len();
            let vertices: Vec<u32> = lp.iter().map(|&h| mesh.tail(h)).collect();
            // Start at the loop's first corner, so that every curve runs corner to corner.
            let Some(start) = vertices.iter().position(|&v| is_corner(v)) else {
                curves.push(FeatureCurve {
                    vertices,
                    closed: true,
                });
                continue;
            };
            let n = vertices.len();
            let mut current = vec![vertices[start]];
            for i in 1..=n {
                let v = vertices[(start + i) % n];
                current.push(v);
                if is_corner(v) {
                    curves.push(FeatureCurve {
                        vertices: std::mem::replace(&mut current, vec![v]),
                        closed: false,
                    });
                }
            }
        }
        Boundary {
            turning,
            corners,
            curves,
            edges,
        }
    }

    /// Whether the surface has no boundary.
    pub fn is_empty(&self) -> bool {
        self.edges == 0
    }

    /// The boundary's turning at vertex `v` in radians, κ_v = π − Σ its corner angles
    /// (positive where the boundary turns towards the surface); 0 for an interior vertex.
    pub fn turning(&self, v: u32) -> f64 {
        self.turning.get(v as usize).copied().unwrap_or(0.0)
    }

    /// The field index vertex `v` must have as a boundary corner, in quarter turns
    /// ([`corner_quarters`] of its turning); 0 off the corners.
    pub fn corner_quarters(&self, v: u32) -> i32 {
        corner_quarters(self.turning(v))
    }

    /// The corners: boundary vertices that turn by at least [`BOUNDARY_CORNER_DEG`], in
    /// vertex order.
    pub fn corners(&self) -> &[u32] {
        &self.corners
    }

    /// The boundary loops cut at the corners, in the order of
    /// [`TriMesh::boundary_loops`], each running with the surface on its left: a loop
    /// without corners is one closed curve, else each piece runs from corner to corner
    /// (both included).
    pub fn curves(&self) -> &[FeatureCurve] {
        &self.curves
    }

    /// The sum of the turning over the boundary, which is 2πχ minus the surface's
    /// total Gaussian curvature (Gauss–Bonnet).
    pub fn total_turning(&self) -> f64 {
        self.turning.iter().sum()
    }
}

/// The turning κ_v = π − Σ corner angles of boundary vertex `v`.
fn boundary_turning(mesh: &TriMesh, v: u32) -> f64 {
    let corner_angles: f64 = mesh
        .outgoing(v)
        .map(|h| {
            let (a, b) = (mesh.halfedge_vector(h), -mesh.halfedge_vector(mesh.prev(h)));
            a.angle_between(b)
        })
        .sum();
    PI - corner_angles
}
