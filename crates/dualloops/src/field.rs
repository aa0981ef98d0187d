//! The cross field of principal curvature directions, its matchings and singularities
//! (paper sections 4.2 and 5).
//!
//! The field is stored per face as an angle θ_f in a tangent frame of the face; the four
//! directions are θ_f + kπ/2. It is computed in the spirit of Knöppel et al. 2013
//! ("Globally optimal direction fields") as one sparse Hermitian solve for the complex
//! "power" representation u_f = e^{4iθ_f}:
//!
//! (A + M_c) u = M_c q,
//!
//! where A is the connection Laplacian of the 4-field (Dirichlet energy Σ_e w_e
//! |u_g − e^{4iρ_e} u_f|²), q_f = e^{4iφ_f} the principal direction of face f, and M_c a
//! diagonal alignment weight: face area × confidence² of the curvature / ℓ², with ℓ the
//! smoothing length. Where the curvature is clearly anisotropic the field follows it;
//! where it is umbilic (M_c ≈ 0) the field interpolates harmonically, and on a surface
//! with no reliable curvature at all the solve degenerates gracefully into inverse
//! iteration towards the smoothest field.
//!
//! Sharp feature edges, when enabled, fix the field of their faces to the edge direction
//! (hard constraints, eliminated from the system).
//!
//! Singular vertices are where the field turns, relative to the discrete Levi-Civita
//! transport, by a non-zero multiple of a quarter turn on a loop around the vertex. The
//! paper assumes no two singular vertices share an edge: such edges are split.
//!
//! # Boundaries
//!
//! The paper's surfaces are closed; ours may have a boundary, which the field follows
//! like a feature, always. The faces with a boundary edge are fixed to it as feature
//! faces are (the longest constrained edge wins), and the other faces around each
//! boundary vertex are fixed too, turning evenly relative to the transport from one
//! boundary edge to the other, by the boundary's turning minus the multiple of 90° that
//! the vertex's corner index asks for ([`crate::features::Boundary`]: round(κ_v / 90°)).
//! So a vertex where the boundary turns by less than 45° has index 0, and a corner the
//! index its angle says, whatever the solve does inside: a flat square gets four corners
//! of +¼ and no singularity inside.
//!
//! **The index of a boundary vertex**, in quarter turns, is
//!
//! I_v = (T_v + κ_v + C_v + δ_in − δ_out) / 2π,
//!
//! T_v the field's turn relative to the transport across the interior edges of v's fan
//! (as for an interior vertex, but over an open fan), κ_v = π − Σ corner angles the
//! boundary's turning (geodesic curvature), C_v what the connection's correction adds
//! there (kept at zero, see below), and δ_out, δ_in the angles (reduced to ±45°) from the
//! cross to the outgoing boundary edge in the fan's first face and to the incoming one
//! in its last. The bracket is a multiple of 90° by construction, and the sum over all
//! vertices telescopes: interior edges cancel between their two ends, each boundary
//! edge's δ once with each sign, and Σ_interior (2π − Σ angles) + Σ_boundary κ_v = 2πχ
//! (Gauss–Bonnet, exact on any triangle mesh). So **Poincaré–Hopf holds exactly:
//! interior indices plus boundary indices sum to χ**; with the field along the
//! boundary (δ = 0) a straight boundary vertex has index 0 and a square's corner +¼.
//! On a closed surface nothing changes.
//!
//! [`CrossField::singularities`] lists every vertex of non-zero index: the interior
//! singularities and the **boundary corners** (boundary vertices whose index is not 0,
//! that of a straight boundary). Both are where layout nodes of irregular valence sit
//! and what the separation must put in regions of their own; the coverings treat both
//! as branch points (no path runs through a corner; dual paths cross the boundary
//! transversally between corners). Tell them apart with
//! [`TriMesh::is_boundary_vertex`] or [`CrossField::boundary_corners`].
//!
//! On a surface with boundary the connection's correction moves no curvature onto or
//! off the boundary (C_v = 0): the interior curvature that the diffusion carries onto
//! boundary vertices is spread back over the interior by area, so the corners are those
//! of the geometry, not of the smoothing.

use std::f64::consts::{FRAC_PI_2, TAU};

use faer::c64;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use glam::DVec3;
use thiserror::Error;

use crate::curvature::{CurvatureOptions, PrincipalCurvature, principal_curvature};
use crate::features::{Boundary, FeatureOptions, Features};
use crate::mesh::TriMesh;
use crate::scale;

/// Options of [`cross_field`]. Every length is a multiple of the scale (see
/// [`crate::scale`]), so that the same shape gives the same field whatever its
/// triangulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldOptions {
    /// The scale: the feature size the field resolves, in model units, or `None` for
    /// [`scale::default_scale`] (a fraction of the bounding-box diagonal). Default:
    /// `None`.
    pub scale: Option<f64>,
    /// The Gaussian curvature that the field's connection carries is diffused over this
    /// many scales ([`scale::diffused`]), so that bumps and noise below the scale need
    /// no singularities; `0.0` keeps the surface's own (discrete Levi-Civita)
    /// connection. Default: `1.0`.
    pub curvature_smoothing: f64,
    /// The smoothing length ℓ of the field, in scales. Default: `2.5`.
    ///
    /// Curvature directions that vary on scales shorter than this are smoothed out.
    pub smoothing_length: f64,
    /// Confidence below which curvature directions are (almost) ignored, in [0, 1).
    /// Default: `0.0`. The alignment weight is confidence², so weak anisotropy already
    /// counts for little.
    pub min_confidence: f64,
    /// Most rounds of the unit-norm iteration after the linear solve (fewer once the
    /// field has settled). Default: `30`.
    ///
    /// The linear solve lets the field's magnitude fade where curvature gives no
    /// direction, which makes singularities cheap there; each round diffuses the
    /// normalised field by [`FieldOptions::unit_length`] and solves again.
    pub unit_iterations: usize,
    /// Diffusion length of one unit-norm round, in scales. Default: `1.25`.
    pub unit_length: f64,
    /// Radius of the curvature estimate's neighbourhood, in scales. Default: `0.75`.
    pub curvature_radius: f64,
    /// Dihedral angle in degrees above which edges are sharp features that the field
    /// must follow exactly, or `None` for no feature constraints (the boundary is
    /// followed either way). Default: `None`.
    /// [`cross_field`] detects them with [`FeatureOptions::at_angle`];
    /// [`cross_field_with_features`] takes the curves instead and ignores this.
    pub feature_angle_deg: Option<f64>,
}

impl Default for FieldOptions {
    fn default() -> Self {
        FieldOptions {
            scale: None,
            curvature_smoothing: 1.0,
            smoothing_length: 2.5,
            min_confidence: 0.0,
            unit_iterations: 30,
            unit_length: 1.25,
            curvature_radius: 0.75,
            feature_angle_deg: None,
        }
    }
}

impl FieldOptions {
    /// The scale in model units on `mesh`: [`FieldOptions::scale`] if it is positive,
    /// else [`scale::default_scale`].
    pub fn scale_on(&self, mesh: &TriMesh) -> f64 {
        match self.scale {
            Some(s) if s > 0.0 && s.is_finite() => s,
            _ => scale::default_scale(mesh),
        }
    }
    /// The curvature estimate's options on `mesh` (its radius in mean edge lengths).
    pub fn curvature_on(&self, mesh: &TriMesh) -> CurvatureOptions {
        let h = mesh.mean_edge_length().max(f64::MIN_POSITIVE);
        CurvatureOptions {
            radius: self.curvature_radius * self.scale_on(mesh) / h,
        }
    }
}

/// Why the field could not be computed.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum FieldError {
    /// The sparse factorization failed (the system was not positive definite, e.g. on a
    /// degenerate mesh).
    #[error("the cross-field system could not be factorized: {0}")]
    Factorization(String),
    /// Subdividing the surface failed (a bug: a valid mesh always splits).
    #[error("subdividing the surface failed: {0}")]
    Subdivide(String),
    /// Singularities stay on neighbouring vertices: splitting the edges between them
    /// went on beyond one split per input face (at least [`MIN_SPLIT_BUDGET`]) or
    /// [`MAX_SPLIT_ROUNDS`] rounds. A guard: a split makes no new singularity, so this
    /// is not expected.
    #[error("singularities stay on neighbouring vertices after {splits} edge splits")]
    AdjacentSingularities {
        /// The edges split so far.
        splits: usize,
    },
}

/// Most rounds of splitting the edges between singular vertices (one split per face per
/// round, so chains of neighbouring singularities take a few, folded faces dozens).
pub const MAX_SPLIT_ROUNDS: usize = 256;

/// The fewest edge splits allowed between singular vertices, whatever the face count:
/// a 12-face cube has a singularity at every vertex.
pub const MIN_SPLIT_BUDGET: usize = 64;

/// A singular vertex of the cross field: inside, or a boundary corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Singularity {
    /// The vertex.
    pub vertex: u32,
    /// The index in quarter turns: `1` is index ¼ (a valence-3 node inside, a convex
    /// 90° corner with one patch on the boundary), `-1` is −¼ (valence 5 inside, a
    /// reflex 270° corner with three patches on the boundary).
    pub index_quarters: i32,
}

impl Singularity {
    /// The index as a number (a multiple of ¼).
    pub fn index(&self) -> f64 {
        f64::from(self.index_quarters) / 4.0
    }
}

/// A cross field on a mesh: the stage's output, owning the (possibly refined) mesh it is
/// defined on.
#[derive(Debug, Clone)]
pub struct CrossField {
    mesh: TriMesh,
    frame: Vec<DVec3>,
    angle: Vec<f64>,
    transport: Vec<f64>,
    matching: Vec<u8>,
    vertex_index: Vec<i32>,
    singularities: Vec<Singularity>,
    edges_split: usize,
    features: Features,
    boundary: Boundary,
    /// Per half-edge, what the connection adds to the surface's transport angle
    /// (antisymmetric: a half-edge's twin has the negative).
    correction: Vec<f64>,
    /// Per face, the face of the mesh the field was computed on that it lies in.
    input_face: Vec<u32>,
}

impl CrossField {
    /// The mesh the field lives on. It is the input mesh, except that edges joining two
    /// singular vertices were split (see [`CrossField::edges_split`]).
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }
    /// The unit first axis of face `f`'s tangent frame; the second is `normal × axis`.
    pub fn frame(&self, f: u32) -> DVec3 {
        self.frame[f as usize]
    }
    /// The angle θ_f ∈ [0, π/2) of the field's first direction in face `f`'s frame.
    pub fn angle(&self, f: u32) -> f64 {
        self.angle[f as usize]
    }
    /// Direction `k` ∈ 0..4 of the cross in face `f`, as a unit 3D vector.
    pub fn direction(&self, f: u32, k: u8) -> DVec3 {
        let e1 = self.frame[f as usize];
        let e2 = self.mesh.face_normal(f).cross(e1);
        let a = self.angle[f as usize] + f64::from(k % 4) * FRAC_PI_2;
        e1 * a.cos() + e2 * a.sin()
    }
    /// The transport angle ρ of half-edge `h` in the field's connection: a tangent
    /// direction at angle φ in `face(h)`'s frame is, unfolded across the edge and turned
    /// by the connection's correction (see [`FieldOptions::curvature_smoothing`]), at
    /// angle φ + ρ in the frame of the face across. 0 on boundary half-edges.
    pub fn transport(&self, h: u32) -> f64 {
        self.transport[h as usize]
    }
    /// The matching r(h) ∈ Z4 of half-edge `h`: direction k of `face(h)` corresponds to
    /// direction k + r of the face across. 0 on boundary half-edges.
    pub fn matching(&self, h: u32) -> u8 {
        self.matching[h as usize]
    }
    /// The index of every vertex in quarter turns: 0 for regular vertices and straight
    /// boundary vertices, the corner's index at a boundary corner (see the module docs
    /// for the boundary's definition).
    pub fn vertex_index_quarters(&self) -> &[i32] {
        &self.vertex_index
    }
    /// The vertices of non-zero index, in vertex order: the interior singularities and
    /// the boundary corners (see the module docs).
    pub fn singularities(&self) -> &[Singularity] {
        &self.singularities
    }
    /// The boundary vertices among [`CrossField::singularities`] (the corners the field
    /// has), in vertex order.
    pub fn boundary_corners(&self) -> impl Iterator<Item = Singularity> + '_ {
        self.singularities
            .iter()
            .copied()
            .filter(|s| self.mesh.is_boundary_vertex(s.vertex))
    }
    /// The surface's boundary: its turning and the corners it asks for, on
    /// [`CrossField::mesh`] (empty on a closed surface).
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }
    /// The sum of all indices, interior singularities and boundary corners: the Euler
    /// characteristic, by Poincaré–Hopf (exactly; see the module docs).
    pub fn index_sum(&self) -> f64 {
        // `+ 0.0` turns the empty sum's −0.0 into 0.0.
        self.singularities
            .iter()
            .map(Singularity::index)
            .sum::<f64>()
            + 0.0
    }
    /// The face of the mesh the field was computed on (the input of
    /// [`cross_field_with_features`]) that face `f` of [`CrossField::mesh`] lies in: `f`
    /// itself until edges are split or the surface is subdivided, which only ever cut
    /// faces into smaller ones in their plane.
    pub fn input_face(&self, f: u32) -> u32 {
        self.input_face[f as usize]
    }
    /// How many edges joining two singular vertices were split.
    pub fn edges_split(&self) -> usize {
        self.edges_split
    }
    /// The feature curves the field follows, on [`CrossField::mesh`] (none without
    /// feature constraints).
    pub fn features(&self) -> &Features {
        &self.features
    }
    /// The same field on the surface with every triangle split in four
    /// ([`TriMesh::split_in_four`]): each child face keeps its parent's frame and angle,
    /// being in its plane, so the singularities are the same vertices with the same
    /// indices and the new (mid-edge) vertices are regular. Face `f`'s children are faces
    /// `4f..4f + 4`. This gives loops more room where singularities are close together
    /// in mesh edges.
    pub fn subdivided(&self) -> Result<CrossField, FieldError> {
        let mesh = self
            .mesh
            .split_in_four()
            .map_err(|e| FieldError::Subdivide(e.to_string()))?;
        if mesh.n_faces() != 4 * self.mesh.n_faces()
            || mesh.n_vertices() != self.mesh.n_vertices() + self.mesh.n_edges()
        {
            return Err(FieldError::Subdivide("the elements were renumbered".into()));
        }
        let features = self
            .features
            .on_refined(&mesh)
            .map_err(|e| FieldError::Subdivide(e.to_string()))?;
        // A child half-edge on a parent edge keeps the parent's correction; the edges
        // inside a parent face get none, so every vertex keeps its holonomy.
        const ON_PARENT: [[Option<u32>; 3]; 4] = [
            [Some(0), None, Some(2)],
            [Some(0), Some(1), None],
            [None, Some(1), Some(2)],
            [None, None, None],
        ];
        let on_parent = |h: usize| {
            let (child, i) = (h / 3, h % 3);
            ON_PARENT[child % 4][i].map(|j| 3 * (child / 4) + j as usize)
        };
        let correction = (0..mesh.n_halfedges())
            .map(|h| on_parent(h).map_or(0.0, |p| self.correction[p]))
            .collect();
        // The halves of a parent edge keep its matching, so the mid-edge vertices are
        // regular (see `consistent_quarters`).
        let inherited = (0..mesh.n_halfedges())
            .map(|h| on_parent(h).map(|p| self.matching[p]))
            .collect();
        Ok(finish(
            mesh,
            Parts {
                frame: per_child(&self.frame),
                angle: per_child(&self.angle),
                correction,
                input_face: per_child(&self.input_face),
                inherited,
            },
            self.edges_split,
            features,
        ))
    }
    /// The smallest angle between `dir` (a tangent vector of face `f`) and any of the
    /// cross's four directions there, in radians, in [0, π/4].
    pub fn deviation(&self, f: u32, dir: DVec3) -> f64 {
        let a = angle_in_frame(&self.mesh, &self.frame, f, dir) - self.angle[f as usize];
        reduce_quarter(a).abs()
    }
}

/// Computes the curvature-aligned cross field of `mesh`, its matchings and singularities;
/// features as [`FieldOptions::feature_angle_deg`] says.
pub fn cross_field(mesh: &TriMesh, options: &FieldOptions) -> Result<CrossField, FieldError> {
    let curvature = principal_curvature(mesh, &options.curvature_on(mesh));
    cross_field_with_curvature(mesh, &curvature, options)
}

/// The cross field of `mesh` following the feature curves `features`, with the
/// curvature estimated as `options` say ([`FieldOptions::curvature_on`]).
pub fn cross_field_of_shape(
    mesh: &TriMesh,
    features: Features,
    options: &FieldOptions,
) -> Result<CrossField, FieldError> {
    let curvature = principal_curvature(mesh, &options.curvature_on(mesh));
    cross_field_with_features(mesh, &curvature, features, options)
}

/// As [`cross_field`], with a curvature estimate computed beforehand.
pub fn cross_field_with_curvature(
    mesh: &TriMesh,
    curvature: &PrincipalCurvature,
    options: &FieldOptions,
) -> Result<CrossField, FieldError> {
    let features = match options.feature_angle_deg {
        Some(deg) => Features::detect(mesh, &FeatureOptions::at_angle(deg)),
        None => Features::none(mesh),
    };
    cross_field_with_features(mesh, curvature, features, options)
}

/// As [`cross_field_with_curvature`], constrained to the given feature curves of `mesh`
/// (`options.feature_angle_deg` is not used): the faces along a curve take the
/// direction of their longest curve edge. The boundary, if any, is a constraint too,
/// whatever the features (see the module docs).
pub fn cross_field_with_features(
    mesh: &TriMesh,
    curvature: &PrincipalCurvature,
    features: Features,
    options: &FieldOptions,
) -> Result<CrossField, FieldError> {
    let frame: Vec<DVec3> = (0..mesh.n_faces() as u32)
        .map(|f| {
            let [a, b, _] = mesh.triangle_positions(f);
            (b - a).normalize()
        })
        .collect();
    let sigma = if options.curvature_smoothing > 0.0 {
        (options.curvature_smoothing * options.scale_on(mesh))
            .max(MIN_CURVATURE_SMOOTHING_EDGES * mesh.mean_edge_length())
    } else {
        0.0
    };
    let correction = connection_correction(mesh, sigma, &features);
    let transport = transport_angles(mesh, &frame, &correction);
    let fixed = constraints(mesh, &frame, &transport, &correction, &features);
    let angle = solve_angles(mesh, &frame, &transport, curvature, &fixed, options)?;
    let input_face = (0..mesh.n_faces() as u32).collect();
    let parts = Parts {
        frame,
        angle,
        correction,
        input_face,
        inherited: Vec::new(),
    };
    let mut field = finish(mesh.clone(), parts, 0, features);
    // Split edges between singular vertices. The new vertex sees the same field on both
    // halves of each face, and the halves keep their edge's matching (`consistent_quarters`), so a
    // split moves no singularity and makes none, and this ends within a few rounds (one
    // split per face per round). The budget is a guard: when the halves rounded the
    // field's 45° turns afresh, the new vertices could be singular too, and on a fuzzed
    // box the splits doubled every round without end.
    let budget = mesh.n_faces().max(MIN_SPLIT_BUDGET);
    let mut rounds = 0;
    while let Some((mesh, parts, n)) = split_singular_edges(&field) {
        rounds += 1;
        let total = field.edges_split + n;
        let features = field
            .features
            .on_refined(&mesh)
            .map_err(|e| FieldError::Subdivide(e.to_string()))?;
        field = finish(mesh, parts, total, features);
        if total > budget || rounds > MAX_SPLIT_ROUNDS {
            return Err(FieldError::AdjacentSingularities { splits: total });
        }
    }
    Ok(field)
}

/// A per-face value repeated for the four children of every face.
fn per_child<T: Copy>(values: &[T]) -> Vec<T> {
    values.iter().flat_map(|&x| [x; 4]).collect()
}

/// The field's lengths never fall below a few mean edge lengths: a mesh too coarse for
/// the scale cannot resolve it, and unit-norm rounds shorter than two edges leave ±
/// pairs on a coarse sphere (the test `sphere_has_only_positive_singularities`). Only
/// there does the field depend on the triangulation. The smoothing length's floor, in
/// mean edge lengths.
const MIN_SMOOTHING_EDGES: f64 = 4.0;
/// The floor of the unit-norm rounds' diffusion length, in mean edge lengths.
const MIN_UNIT_EDGES: f64 = 2.0;
/// The floor of the curvature smoothing length, in mean edge lengths.
const MIN_CURVATURE_SMOOTHING_EDGES: f64 = 1.0;

/// The unit-norm rounds stop once no face's cross turns by more than this (degrees).
const UNIT_TOLERANCE_DEG: f64 = 0.2;

/// Maps an angle to (−π/4, π/4] modulo π/2.
fn reduce_quarter(a: f64) -> f64 {
    a - FRAC_PI_2 * (a / FRAC_PI_2).round()
}

/// Maps an angle to [0, π/2).
fn wrap_quarter(a: f64) -> f64 {
    a.rem_euclid(FRAC_PI_2)
}

/// The angle of tangent vector `d` of face `f` in the face's frame.
fn angle_in_frame(mesh: &TriMesh, frame: &[DVec3], f: u32, d: DVec3) -> f64 {
    let e1 = frame[f as usize];
    let e2 = mesh.face_normal(f).cross(e1);
    d.dot(e2).atan2(d.dot(e1))
}

/// The transport angle ρ of every interior half-edge: the discrete Levi-Civita
/// connection's plus `correction`.
fn transport_angles(mesh: &TriMesh, frame: &[DVec3], correction: &[f64]) -> Vec<f64> {
    let angle_in = |f: u32, d: DVec3| angle_in_frame(mesh, frame, f, d);
    (0..mesh.n_halfedges() as u32)
        .map(|h| match mesh.twin(h) {
            Some(t) => {
                let d = mesh.halfedge_vector(h);
                angle_in(t / 3, d) - angle_in(h / 3, d) + correction[h as usize]
            }
            None => 0.0,
        })
        .collect()
}

/// The angle defect 2π − Σ corner angles of every vertex (0 on the boundary): the
/// Gaussian curvature it carries.
fn angle_defects(mesh: &TriMesh) -> Vec<f64> {
    let mut corners = vec![0.0; mesh.n_vertices()];
    for h in 0..mesh.n_halfedges() as u32 {
        let p = mesh.prev(h);
        let (a, b) = (mesh.halfedge_vector(h), -mesh.halfedge_vector(p));
        corners[mesh.tail(h) as usize] += a.angle_between(b);
    }
    (0..mesh.n_vertices() as u32)
        .map(|v| {
            if mesh.is_boundary_vertex(v) {
                0.0
            } else {
                TAU - corners[v as usize]
            }
        })
        .collect()
}

/// Per half-edge corrections c of the transport that move the connection's curvature
/// from the angle defects K to K diffused at length `sigma` (model units), in the
/// spirit of "trivial connections" (Crane et al. 2010). The effective defect of vertex
/// v becomes K_v + Σ c over the half-edges into v; the smallest such c is a gradient,
/// c(a→b) = u_a − u_b, so that Σ c into v = −(Δu)_v for the graph Laplacian Δ (degree
/// minus adjacency), and Δu = K − K_σ makes the effective defect K_σ. On a closed surface the total curvature, and so the index sum, stays
/// 2πχ. The defects of feature vertices stay where they are: a machined part's
/// curvature sits on its creases and corners, and spread onto its flat faces it would
/// turn the field there away from the creases. On a surface with boundary, the
/// boundary vertices get no correction ([`keep_off_boundary`]). All zero when `sigma`
/// is 0 or the diffusion fails.
fn connection_correction(mesh: &TriMesh, sigma: f64, features: &Features) -> Vec<f64> {
    let zero = vec![0.0; mesh.n_halfedges()];
    if sigma <= 0.0 {
        return zero;
    }
    let defects = angle_defects(mesh);
    let n = mesh.n_vertices();
    let pinned = |v: usize| features.is_feature_vertex(v as u32);
    let free: Vec<f64> = (0..n)
        .map(|v| if pinned(v) { 0.0 } else { defects[v] })
        .collect();
    let Some(mut smooth) = scale::diffused(mesh, &free, sigma) else {
        return zero;
    };
    for (v, s) in smooth.iter_mut().enumerate() {
        if pinned(v) {
            *s += defects[v];
        }
    }
    if !mesh.is_closed() {
        keep_off_boundary(mesh, &defects, &mut smooth, pinned);
    }
    let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(n + 2 * mesh.n_edges());
    let mut degree = vec![0.0f64; n];
    // Over the edges with a transport: a boundary edge carries no correction, so in
    // the Laplacian it would make the boundary vertices' sums miss their rows.
    for e in (0..mesh.n_edges() as u32).filter(|&e| !mesh.is_boundary_edge(e)) {
        let [a, b] = mesh.edge_vertices(e);
        degree[a as usize] += 1.0;
        degree[b as usize] += 1.0;
        triplets.push(Triplet::new(a as usize, b as usize, -1.0));
        triplets.push(Triplet::new(b as usize, a as usize, -1.0));
    }
    // The Laplacian's constant null space is lifted by a tiny shift; the right-hand side
    // sums to zero there anyway (up to rounding).
    for (i, d) in degree.iter().enumerate() {
        triplets.push(Triplet::new(i, i, d + 1e-9));
    }
    let Ok(matrix) = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets) else {
        return zero;
    };
    let Ok(llt) = matrix.sp_cholesky(faer::Side::Lower) else {
        return zero;
    };
    let mut u = faer::Col::<f64>::from_fn(n, |i| {
        if mesh.is_boundary_vertex(i as u32) {
            0.0
        } else {
            defects[i] - smooth[i]
        }
    });
    llt.solve_in_place(u.as_mut());
    if (0..n).any(|i| !u[i].is_finite()) {
        return zero;
    }
    (0..mesh.n_halfedges() as u32)
        .map(|h| {
            if mesh.twin(h).is_some() {
                u[mesh.tail(h) as usize] - u[mesh.head(h) as usize]
            } else {
                0.0
            }
        })
        .collect()
}

/// The power representation e^{4iθ} of angle θ.
fn power(a: f64) -> c64 {
    c64::new((4.0 * a).cos(), (4.0 * a).sin())
}

/// The angle θ ∈ [0, π/2) whose power is `u`.
fn from_power(u: c64) -> f64 {
    wrap_quarter(u.im.atan2(u.re) / 4.0)
}

/// The hard constraints, per face the fixed power e^{4iθ} or `None`: faces on a feature
/// or boundary edge take the direction of their longest such edge, and the other faces
/// around boundary vertices are fixed by [`fix_boundary_fans`].
fn constraints(
    mesh: &TriMesh,
    frame: &[DVec3],
    transport: &[f64],
    correction: &[f64],
    features: &Features,
) -> Vec<Option<c64>> {
    let nf = mesh.n_faces();
    let angle_in = |f: u32, d: DVec3| angle_in_frame(mesh, frame, f, d);
    let mut fixed: Vec<Option<c64>> = vec![None; nf];
    let mut best = vec![0.0f64; nf];
    // In edge order, as the feature edges alone were (a closed surface's field is the
    // same as before boundaries were constraints).
    let constrained = (0..mesh.n_edges() as u32)
        .filter(|&e| features.is_feature_edge(e) || mesh.is_boundary_edge(e));
    for e in constrained {
        let h = mesh.edge_halfedge(e);
        let len = mesh.edge_length(e);
        for h in [Some(h), mesh.twin(h)].into_iter().flatten() {
            let f = h / 3;
            if len > best[f as usize] {
                best[f as usize] = len;
                fixed[f as usize] = Some(power(angle_in(f, mesh.halfedge_vector(h))));
            }
        }
    }
    if !mesh.is_closed() {
        fix_boundary_fans(mesh, frame, transport, correction, &mut fixed);
    }
    fixed
}

/// The largest turn of the field relative to the transport across one edge that
/// [`fix_boundary_fans`] puts between two faces it fixes: well below the 45° at which
/// the matching's rounding would go the other way.
const MAX_FAN_TURN_PER_EDGE: f64 = 40.0 * std::f64::consts::PI / 180.0;

/// Fixes the free faces around every boundary vertex (in vertex order, so that a face
/// shared by two fans belongs to the first), so that the vertex gets the index its
/// corner asks for ([`Boundary::corner_quarters`]).
///
/// The fan's fixed faces (the two on its boundary edges, those on feature edges, those
/// of earlier fans) are anchors. Between two anchors the field turns relative to the
/// transport by the reduced difference of their angles; the turn the index asks for
/// (see the module docs) differs from the sum of those by whole quarter turns, which go
/// to the runs of free faces that can take them with at most [`MAX_FAN_TURN_PER_EDGE`]
/// per edge (the longest first). The free faces then turn evenly from anchor to anchor.
/// Where no run can take what is asked (every face of the fan already fixed), the index
/// is what the anchors give, and Poincaré–Hopf still holds.
fn fix_boundary_fans(
    mesh: &TriMesh,
    frame: &[DVec3],
    transport: &[f64],
    correction: &[f64],
    fixed: &mut [Option<c64>],
) {
    let angle_in = |f: u32, d: DVec3| angle_in_frame(mesh, frame, f, d);
    for v in 0..mesh.n_vertices() as u32 {
        if !mesh.is_boundary_vertex(v) {
            continue;
        }
        let fan: Vec<u32> = mesh.outgoing(v).collect();
        let (Some(&first), Some(&last)) = (fan.first(), fan.last()) else {
            continue;
        };
        let faces: Vec<u32> = fan.iter().map(|&h| h / 3).collect();
        if faces.iter().all(|&f| fixed[f as usize].is_some()) {
            continue;
        }
        let corner_angles: f64 = fan
            .iter()
            .map(|&h| {
                let (a, b) = (mesh.halfedge_vector(h), -mesh.halfedge_vector(mesh.prev(h)));
                a.angle_between(b)
            })
            .sum();
        let turning = std::f64::consts::PI - corner_angles;
        let target = crate::features::corner_quarters(turning);
        // The anchors' angles; the fan's two boundary faces are always fixed.
        let anchor: Vec<Option<f64>> = faces
            .iter()
            .map(|&f| fixed[f as usize].map(from_power))
            .collect();
        let alpha = |i: usize| anchor[i];
        let (Some(a_first), Some(a_last)) = (alpha(0), alpha(fan.len() - 1)) else {
            continue;
        };
        let out_dir = mesh.halfedge_vector(first);
        let in_dir = mesh.halfedge_vector(mesh.prev(last));
        let delta_out = reduce_quarter(angle_in(faces[0], out_dir) - a_first);
        let delta_in = reduce_quarter(angle_in(faces[fan.len() - 1], in_dir) - a_last);
        // Across interior edge i (prev of fan[i]) from face i to face i + 1.
        let rho = |i: usize| transport[mesh.prev(fan[i]) as usize];
        let corrected: f64 = (0..fan.len() - 1)
            .map(|i| correction[mesh.prev(fan[i]) as usize])
            .sum();
        let wanted = f64::from(target) * FRAC_PI_2 - turning - corrected - delta_in + delta_out;
        // Runs between consecutive anchors: (from, to, turn).
        let anchors: Vec<usize> = (0..fan.len()).filter(|&i| alpha(i).is_some()).collect();
        let mut runs: Vec<(usize, usize, f64)> = anchors
            .windows(2)
            .filter_map(|w| {
                let (a, b) = (w[0], w[1]);
                let (x, y) = (alpha(a)?, alpha(b)?);
                let carried: f64 = (a..b).map(rho).sum();
                Some((a, b, reduce_quarter(y - x - carried)))
            })
            .collect();
        let base: f64 = runs.iter().map(|r| r.2).sum();
        let mut excess = ((wanted - base) / FRAC_PI_2).round() as i64;
        while excess != 0 {
            let step = FRAC_PI_2 * excess.signum() as f64;
            // The free run that takes the step with the least turn per edge.
            let best = runs
                .iter()
                .enumerate()
                .filter(|(_, r)| r.1 - r.0 >= 2)
                .map(|(i, r)| (i, (r.2 + step).abs() / (r.1 - r.0) as f64))
                .filter(|&(_, per_edge)| per_edge <= MAX_FAN_TURN_PER_EDGE)
                .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
            let Some((i, _)) = best else { break };
            runs[i].2 += step;
            excess -= excess.signum();
        }
        for (a, b, turn) in runs {
            let Some(mut angle) = alpha(a) else { continue };
            let per_edge = turn / (b - a) as f64;
            for i in a + 1..b {
                angle += rho(i - 1) + per_edge;
                fixed[faces[i] as usize] = Some(power(angle));
            }
        }
    }
}

/// On a surface with boundary: moves the diffused curvature that `smooth` puts on
/// boundary vertices (where the correction may not put any: a boundary vertex's
/// holonomy is its turning, which decides its corner index) back onto the interior
/// vertices that are not `pinned`, in proportion to their area, so that the interior
/// keeps its total curvature and the correction's system has a solution with no
/// correction at the boundary. Without such vertices, onto every interior vertex.
fn keep_off_boundary(
    mesh: &TriMesh,
    defects: &[f64],
    smooth: &mut [f64],
    pinned: impl Fn(usize) -> bool,
) {
    let n = mesh.n_vertices();
    let interior = |v: usize| !mesh.is_boundary_vertex(v as u32);
    // Summed directly rather than as the boundary vertices' share, so that the system's
    // right-hand side sums to zero up to rounding.
    let lost: f64 = (0..n)
        .filter(|&v| interior(v))
        .map(|v| defects[v] - smooth[v])
        .sum();
    let mut area = vec![0.0f64; n];
    for f in 0..mesh.n_faces() as u32 {
        let third = mesh.face_area(f) / 3.0;
        for v in mesh.triangle(f) {
            area[v as usize] += third;
        }
    }
    let weight = |v: usize, with_pinned: bool| {
        if interior(v) && (with_pinned || !pinned(v)) {
            area[v]
        } else {
            0.0
        }
    };
    for with_pinned in [false, true] {
        let total: f64 = (0..n).map(|v| weight(v, with_pinned)).sum();
        if total > 0.0 {
            for (v, s) in smooth.iter_mut().enumerate() {
                *s += lost * weight(v, with_pinned) / total;
            }
            return;
        }
    }
}

/// Solves for the field angle of every face, the faces of `fixed` held at their power.
fn solve_angles(
    mesh: &TriMesh,
    frame: &[DVec3],
    transport: &[f64],
    curvature: &PrincipalCurvature,
    fixed: &[Option<c64>],
    options: &FieldOptions,
) -> Result<Vec<f64>, FieldError> {
    let nf = mesh.n_faces();
    let angle_in = |f: u32, d: DVec3| angle_in_frame(mesh, frame, f, d);
    // Unknowns: the free faces.
    let mut unknown = vec![u32::MAX; nf];
    let mut n = 0usize;
    for f in 0..nf {
        if fixed[f].is_none() {
            unknown[f] = n as u32;
            n += 1;
        }
    }
    let mut angle: Vec<f64> = fixed.iter().map(|c| c.map_or(0.0, from_power)).collect();
    if n == 0 {
        return Ok(angle);
    }

    let length_scale = options.scale_on(mesh);
    let h = mesh.mean_edge_length();
    let ell = (options.smoothing_length * length_scale)
        .max(MIN_SMOOTHING_EDGES * h)
        .max(f64::MIN_POSITIVE);
    let inv_ell2 = 1.0 / (ell * ell);
    let mut triplets: Vec<Triplet<usize, usize, c64>> = Vec::with_capacity(n + 2 * mesh.n_edges());
    let mut diag = vec![0.0f64; n];
    let mut rhs = vec![c64::new(0.0, 0.0); n];
    let centroid: Vec<DVec3> = (0..nf as u32).map(|f| mesh.face_centroid(f)).collect();
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        let Some(t) = mesh.twin(h) else { continue };
        let (f, g) = (h / 3, t / 3);
        // Dirichlet weight: edge length over the dual edge through the edge midpoint,
        // positive on any triangle shape.
        let mid = 0.5 * (mesh.position(mesh.tail(h)) + mesh.position(mesh.head(h)));
        let dual = centroid[f as usize].distance(mid) + centroid[g as usize].distance(mid);
        let w = mesh.edge_length(e) / dual.max(f64::MIN_POSITIVE);
        // u_g ≈ z u_f with z = e^{4iρ}.
        let z = power(transport[h as usize]);
        let (uf, ug) = (unknown[f as usize], unknown[g as usize]);
        match (uf != u32::MAX, ug != u32::MAX) {
            (true, true) => {
                diag[uf as usize] += w;
                diag[ug as usize] += w;
                triplets.push(Triplet::new(ug as usize, uf as usize, -z * w));
                triplets.push(Triplet::new(uf as usize, ug as usize, -z.conj() * w));
            }
            (true, false) => {
                diag[uf as usize] += w;
                let value = fixed[g as usize].unwrap_or_default();
                rhs[uf as usize] += z.conj() * value * w;
            }
            (false, true) => {
                diag[ug as usize] += w;
                let value = fixed[f as usize].unwrap_or_default();
                rhs[ug as usize] += z * value * w;
            }
            (false, false) => {}
        }
    }
    // Alignment: confidence² weight (with a tiny floor that keeps the system definite
    // on a torus-like flat connection) towards the principal direction.
    for f in 0..nf as u32 {
        let i = unknown[f as usize];
        if i == u32::MAX {
            continue;
        }
        let c = curvature.confidence[f as usize];
        let c = if c < options.min_confidence { 0.0 } else { c };
        let weight = mesh.face_area(f) * inv_ell2 * (c * c).max(1e-6);
        diag[i as usize] += weight;
        let q = power(angle_in(f, curvature.max_direction[f as usize]));
        rhs[i as usize] += q * weight;
    }
    let ell_u = (options.unit_length * length_scale)
        .max(MIN_UNIT_EDGES * h)
        .max(f64::MIN_POSITIVE);
    let mut unit_weight = vec![0.0; n];
    if options.unit_iterations > 0 {
        for f in 0..nf as u32 {
            let i = unknown[f as usize];
            if i != u32::MAX {
                unit_weight[i as usize] = mesh.face_area(f) / (ell_u * ell_u);
                diag[i as usize] += unit_weight[i as usize];
            }
        }
    }
    for (i, &d) in diag.iter().enumerate() {
        triplets.push(Triplet::new(i, i, c64::new(d, 0.0)));
    }
    let matrix = SparseColMat::<usize, c64>::try_new_from_triplets(n, n, &triplets)
        .map_err(|e| FieldError::Factorization(format!("{e:?}")))?;
    let llt = matrix
        .sp_cholesky(faer::Side::Lower)
        .map_err(|e| FieldError::Factorization(format!("{e:?}")))?;
    let mut x = faer::Col::<c64>::from_fn(n, |i| rhs[i]);
    llt.solve_in_place(x.as_mut());
    // Pull towards a unit field: each round is an implicit diffusion step of length ℓ_u
    // from the normalised previous field, so nearly-zero regions (where singularities are
    // cheap and noise makes ± pairs) take the direction their neighbourhood agrees on.
    // Stop early once no face turns by more than UNIT_TOLERANCE_DEG.
    let tolerance = (4.0 * UNIT_TOLERANCE_DEG.to_radians()).cos();
    let mut previous: Vec<c64> = vec![c64::new(0.0, 0.0); n];
    for _ in 0..options.unit_iterations {
        for i in 0..n {
            let u = x[i];
            let norm = u.norm();
            let unit = if norm > 0.0 {
                u / norm
            } else {
                c64::new(0.0, 0.0)
            };
            previous[i] = unit;
            x[i] = rhs[i] + unit * unit_weight[i];
        }
        llt.solve_in_place(x.as_mut());
        // The cosine of the change of 4θ: Re(conj(u_old) u_new) / |u_new|.
        let settled = (0..n).all(|i| {
            let u = x[i];
            let norm = u.norm();
            norm == 0.0 || (previous[i].conj() * u).re >= tolerance * norm
        });
        if settled {
            break;
        }
    }
    for f in 0..nf {
        let i = unknown[f];
        if i != u32::MAX {
            let u = x[i as usize];
            angle[f] = wrap_quarter(u.im.atan2(u.re) / 4.0);
        }
    }
    Ok(angle)
}

/// The per-face and per-half-edge data of a field on a mesh, before [`finish`] derives
/// the rest.
struct Parts {
    frame: Vec<DVec3>,
    angle: Vec<f64>,
    correction: Vec<f64>,
    input_face: Vec<u32>,
    /// Per half-edge of a refined mesh, the parent's matching where the half-edge lies
    /// on a parent half-edge (see [`consistent_quarters`]); empty on an unrefined one.
    inherited: Vec<Option<u8>>,
}

/// The turn of the field across half-edge `h` rounded to quarter turns: direction k of
/// `face(h)` is direction k + r (modulo 4) of the face across.
fn rounded_quarters(mesh: &TriMesh, angle: &[f64], transport: &[f64], h: u32) -> i32 {
    match mesh.twin(h) {
        Some(t) => {
            let r = (angle[(h / 3) as usize] + transport[h as usize] - angle[(t / 3) as usize])
                / FRAC_PI_2;
            r.round() as i32
        }
        None => 0,
    }
}

/// `q` moved by the fewest quarter turns to be `matching` modulo 4.
fn nearest_with_matching(q: i32, matching: u8) -> i32 {
    q + match (i32::from(matching) - q).rem_euclid(4) {
        0 => 0,
        1 => 1,
        3 => -1,
        _ => 2,
    }
}

/// Per half-edge, the field's turn across it rounded to quarter turns (its matching
/// modulo 4), decided once per edge.
///
/// Rounded per half-edge, the two half-edges of an edge where the field turns by about
/// 45° (transport angles equal and opposite up to rounding noise) could round apart.
/// Then the edge's ends disagree about it, a spurious index appears at one of them, and
/// the covering's sheets do not close; so the second is moved by a quarter turn to agree
/// with the first. The halves of a split edge keep their parent's matching (`inherited`)
/// for the same reason, or the new mid-edge vertex gets that index: splitting edges
/// between singularities then made new ones next to them, round after round. Each is
/// the nearest such integer to the half-edge's own rounding, so that the turn it leaves
/// stays within about ±45° whatever multiple of 2π the transport angle carries.
fn consistent_quarters(
    mesh: &TriMesh,
    angle: &[f64],
    transport: &[f64],
    inherited: &[Option<u8>],
) -> Vec<i32> {
    let inherited_at = |h: usize| inherited.get(h).copied().flatten();
    let mut quarters: Vec<i32> = (0..mesh.n_halfedges())
        .map(|h| {
            let q = rounded_quarters(mesh, angle, transport, h as u32);
            inherited_at(h).map_or(q, |m| nearest_with_matching(q, m))
        })
        .collect();
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        let Some(t) = mesh.twin(h) else { continue };
        let (h, t) = (h as usize, t as usize);
        // A half-edge without an inherited matching gives way, else the second one.
        let (keep, give) = if inherited_at(h).is_none() && inherited_at(t).is_some() {
            (t, h)
        } else {
            (h, t)
        };
        let wanted = (-quarters[keep]).rem_euclid(4) as u8;
        quarters[give] = nearest_with_matching(quarters[give], wanted);
    }
    quarters
}

/// The cross field from its parts: transport, matchings, vertex indices and
/// singularities.
fn finish(mesh: TriMesh, parts: Parts, edges_split: usize, features: Features) -> CrossField {
    let Parts {
        frame,
        angle,
        correction,
        input_face,
        inherited,
    } = parts;
    let transport = transport_angles(&mesh, &frame, &correction);
    let quarters = consistent_quarters(&mesh, &angle, &transport, &inherited);
    let matching: Vec<u8> = quarters.iter().map(|&q| q.rem_euclid(4) as u8).collect();
    let vertex_index: Vec<i32> = (0..mesh.n_vertices() as u32)
        .map(|v| {
            let field = FieldOnMesh {
                mesh: &mesh,
                frame: &frame,
                angle: &angle,
                transport: &transport,
                correction: &correction,
                quarters: &quarters,
            };
            vertex_index_quarters(&field, v)
        })
        .collect();
    let boundary = Boundary::of(&mesh);
    let singularities = vertex_index
        .iter()
        .enumerate()
        .filter(|&(_, &q)| q != 0)
        .map(|(v, &q)| Singularity {
            vertex: v as u32,
            index_quarters: q,
        })
        .collect();
    CrossField {
        mesh,
        frame,
        angle,
        transport,
        matching,
        vertex_index,
        singularities,
        edges_split,
        features,
        boundary,
        correction,
        input_face,
    }
}

/// What [`vertex_index_quarters`] reads: a field's per-face and per-half-edge arrays on
/// its mesh.
struct FieldOnMesh<'a> {
    mesh: &'a TriMesh,
    frame: &'a [DVec3],
    angle: &'a [f64],
    transport: &'a [f64],
    correction: &'a [f64],
    quarters: &'a [i32],
}

/// The index of vertex `v` in quarter turns: the field's rotation relative to parallel
/// transport on a small loop around `v`, plus the holonomy of the transport (the angle
/// defect, plus what the connection's correction adds to it), over 2π. On the
/// boundary, [`boundary_index_quarters`].
fn vertex_index_quarters(field: &FieldOnMesh, v: u32) -> i32 {
    let FieldOnMesh {
        mesh,
        angle,
        transport,
        correction,
        quarters,
        ..
    } = *field;
    if mesh.is_boundary_vertex(v) {
        return boundary_index_quarters(field, v);
    }
    let mut turn = 0.0;
    let mut corner_angles = 0.0;
    let mut corrected = 0.0;
    for h in mesh.outgoing(v) {
        // From face(h) across prev(h) to the next face counter-clockwise.
        let p = mesh.prev(h);
        let Some(t) = mesh.twin(p) else { return 0 };
        let (f, g) = ((h / 3) as usize, (t / 3) as usize);
        // The turn reduced by the edge's rounded matching, not rounded here again: the
        // edge's two ends must agree on it (see `consistent_quarters`).
        turn += angle[g] - angle[f] - transport[p as usize]
            + FRAC_PI_2 * f64::from(quarters[p as usize]);
        corrected += correction[p as usize];
        let (a, b) = (mesh.halfedge_vector(h), -mesh.halfedge_vector(p));
        corner_angles += a.angle_between(b);
    }
    let defect = TAU - corner_angles + corrected;
    let index = (turn + defect) / TAU;
    (4.0 * index).round() as i32
}

/// The index of boundary vertex `v` in quarter turns, (T + κ + C + δ_in − δ_out) / 2π
/// (see the module docs): the field's turn relative to the transport across the fan's
/// interior edges, the boundary's turning, the correction's part of the holonomy, and
/// the cross's angles to the two boundary edges.
fn boundary_index_quarters(field: &FieldOnMesh, v: u32) -> i32 {
    let FieldOnMesh {
        mesh,
        frame,
        angle,
        transport,
        correction,
        quarters,
    } = *field;
    let mut turn = 0.0;
    let mut corner_angles = 0.0;
    let mut corrected = 0.0;
    let mut first = None;
    let mut last = mesh.vertex_halfedge(v);
    for h in mesh.outgoing(v) {
        first.get_or_insert(h);
        last = h;
        let p = mesh.prev(h);
        let (a, b) = (mesh.halfedge_vector(h), -mesh.halfedge_vector(p));
        corner_angles += a.angle_between(b);
        // The fan's last face ends on the incoming boundary edge.
        let Some(t) = mesh.twin(p) else { continue };
        let (f, g) = ((h / 3) as usize, (t / 3) as usize);
        turn += angle[g] - angle[f] - transport[p as usize]
            + FRAC_PI_2 * f64::from(quarters[p as usize]);
        corrected += correction[p as usize];
    }
    let Some(first) = first else { return 0 };
    let offset = |h: u32| {
        let f = h / 3;
        reduce_quarter(angle_in_frame(mesh, frame, f, mesh.halfedge_vector(h)) - angle[f as usize])
    };
    let (delta_out, delta_in) = (offset(first), offset(mesh.prev(last)));
    let turning = std::f64::consts::PI - corner_angles;
    let index = (turn + turning + corrected + delta_in - delta_out) / TAU;
    (4.0 * index).round() as i32
}

/// Splits every edge whose two ends are singular (one per face per round). Returns the
/// refined mesh with the field's parts carried over and the number of splits, or `None`
/// when there is none.
fn split_singular_edges(field: &CrossField) -> Option<(TriMesh, Parts, usize)> {
    let mesh = &field.mesh;
    let singular = |v: u32| field.vertex_index[v as usize] != 0;
    let mut face_used = vec![false; mesh.n_faces()];
    let mut splits = Vec::new();
    for e in 0..mesh.n_edges() as u32 {
        let [a, b] = mesh.edge_vertices(e);
        if !(singular(a) && singular(b)) {
            continue;
        }
        let h = mesh.edge_halfedge(e);
        let faces: Vec<u32> = [Some(h), mesh.twin(h)].into_iter().flatten().collect();
        if faces.iter().any(|&x| face_used[(x / 3) as usize]) {
            continue;
        }
        for &x in &faces {
            face_used[(x / 3) as usize] = true;
        }
        splits.push(faces);
    }
    if splits.is_empty() {
        return None;
    }
    let (mut positions, mut triangles) = mesh.clone().into_parts();
    let mut frame = field.frame.clone();
    let mut angle = field.angle.clone();
    let mut correction = field.correction.clone();
    let mut input_face = field.input_face.clone();
    // Every half-edge of an unsplit face keeps its matching; so do the halves of split
    // edges and the other edges of split faces. Only the new edges inside a parent face
    // are rounded (a turn of 0: both sides have the parent's frame and angle).
    let mut inherited: Vec<Option<u8>> = field.matching.iter().map(|&q| Some(q)).collect();
    let n = splits.len();
    for halfedges in splits {
        let h = halfedges[0];
        let m = positions.len() as u32;
        positions.push(0.5 * (mesh.position(mesh.tail(h)) + mesh.position(mesh.head(h))));
        for x in halfedges {
            // Face (a, b, c) with the split edge a→b becomes (a, m, c) and (m, b, c); the
            // children keep the parent's frame and angle, being in its plane.
            let f = (x / 3) as usize;
            let a = mesh.tail(x);
            let b = mesh.head(x);
            let c = mesh.tail(mesh.prev(x));
            triangles[f] = [a, m, c];
            triangles.push([m, b, c]);
            // The halves of the split edge keep its correction, the new edges get none:
            // (a, m, c) has a→m, m→c, c→a; (m, b, c) has m→b, b→c, c→m.
            let cx = field.correction[x as usize];
            let (cn, cp) = (
                field.correction[mesh.next(x) as usize],
                field.correction[mesh.prev(x) as usize],
            );
            correction[3 * f..3 * f + 3].copy_from_slice(&[cx, 0.0, cp]);
            correction.extend_from_slice(&[cx, cn, 0.0]);
            let q = |y: u32| Some(field.matching[y as usize]);
            let (qx, qn, qp) = (q(x), q(mesh.next(x)), q(mesh.prev(x)));
            inherited[3 * f..3 * f + 3].copy_from_slice(&[qx, None, qp]);
            inherited.extend_from_slice(&[qx, qn, None]);
            frame.push(frame[f]);
            angle.push(angle[f]);
            input_face.push(input_face[f]);
        }
    }
    // Midpoint splits keep a valid, consistently oriented mesh.
    let refined = TriMesh::new(positions, triangles).ok()?;
    let parts = Parts {
        frame,
        angle,
        correction,
        input_face,
        inherited,
    };
    Some((refined, parts, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    /// The corrected connection's curvature at each vertex, summed by walking the dual
    /// cycle (the corrections of the half-edges into the vertex, from their own face), is
    /// the diffused angle defect: the target, checked against `scale::diffused` itself.
    #[test]
    fn connection_carries_the_diffused_curvature() {
        use crate::test_rng::Lcg;
        let sphere = crate::mesh::shapes::icosphere(1.0, 3);
        let mut rng = Lcg(5);
        let h = sphere.mean_edge_length();
        let bumpy: Vec<DVec3> = sphere
            .positions()
            .iter()
            .map(|&p| p * (1.0 + 0.2 * h * (2.0 * rng.unit() - 1.0)))
            .collect();
        let mesh = TriMesh::new(bumpy, sphere.triangles().to_vec()).unwrap();
        let sigma = 0.2;
        let correction = connection_correction(&mesh, sigma, &Features::none(&mesh));
        let defects = angle_defects(&mesh);
        let target = scale::diffused(&mesh, &defects, sigma).unwrap();
        for v in 0..mesh.n_vertices() as u32 {
            let into: f64 = mesh
                .outgoing(v)
                .map(|h| correction[mesh.prev(h) as usize])
                .sum();
            let effective = defects[v as usize] + into;
            assert!(
                (effective - target[v as usize]).abs() < 1e-7,
                "vertex {v}: {effective} != {}",
                target[v as usize]
            );
        }
        // Antisymmetric, and nothing without smoothing.
        for h in 0..mesh.n_halfedges() as u32 {
            let t = mesh.twin(h).unwrap();
            assert!((correction[h as usize] + correction[t as usize]).abs() < 1e-12);
        }
        let none = Features::none(&mesh);
        assert!(
            connection_correction(&mesh, 0.0, &none)
                .iter()
                .all(|&c| c == 0.0)
        );
        // The defects of a sphere sum to 4π, and so do the diffused ones.
        let total: f64 = target.iter().sum();
        assert!((total - 2.0 * TAU).abs() < 1e-9, "{total}");
    }

    /// The boundary index makes Poincaré–Hopf exact for any field, not only for one
    /// along the boundary: random angles per face, with a connection correction that
    /// carries curvature (so C_v and the δ terms are all at work), sum to 4χ quarters on
    /// surfaces with one, two and no boundary loops.
    #[test]
    fn any_field_sums_to_the_euler_characteristic() {
        use crate::mesh::shapes;
        use crate::test_rng::Lcg;
        let meshes = [
            shapes::square_plate(1.0, 6),
            shapes::hemisphere(1.0, 12),
            shapes::annulus(0.4, 1.0, 16),
            shapes::open_cylinder(1.0, 1.0, 12),
            shapes::holed_torus(1.0, 0.4, 16),
            shapes::icosphere(1.0, 2),
        ];
        let mut rng = Lcg(28);
        for mesh in meshes {
            let chi = mesh.euler_characteristic();
            let frame: Vec<DVec3> = (0..mesh.n_faces() as u32)
                .map(|f| {
                    let [a, b, _] = mesh.triangle_positions(f);
                    (b - a).normalize()
                })
                .collect();
            let correction = connection_correction(&mesh, 0.3, &Features::none(&mesh));
            for round in 0..5 {
                let angle = (0..mesh.n_faces())
                    .map(|_| rng.unit() * FRAC_PI_2)
                    .collect();
                let parts = Parts {
                    frame: frame.clone(),
                    angle,
                    correction: correction.clone(),
                    input_face: (0..mesh.n_faces() as u32).collect(),
                    inherited: Vec::new(),
                };
                let field = finish(mesh.clone(), parts, 0, Features::none(&mesh));
                let sum: i32 = field.vertex_index_quarters().iter().sum();
                assert_eq!(i64::from(sum), 4 * chi, "round {round}, χ = {chi}");
                assert_eq!(field.index_sum(), chi as f64);
            }
        }
    }

    /// On a surface with boundary the correction moves no curvature onto or off the
    /// boundary (its vertices keep their turning, so their corners) and keeps the
    /// interior's total.
    #[test]
    fn correction_keeps_curvature_off_the_boundary() {
        use crate::mesh::shapes;
        for mesh in [
            shapes::hemisphere(1.0, 16),
            shapes::holed_torus(1.0, 0.4, 16),
        ] {
            let correction = connection_correction(&mesh, 0.3, &Features::none(&mesh));
            assert!(correction.iter().any(|&c| c.abs() > 1e-3));
            let defects = angle_defects(&mesh);
            let mut interior_total = 0.0;
            let mut effective_total = 0.0;
            for v in 0..mesh.n_vertices() as u32 {
                let into: f64 = mesh
                    .outgoing(v)
                    .filter(|&h| mesh.twin(mesh.prev(h)).is_some())
                    .map(|h| correction[mesh.prev(h) as usize])
                    .sum();
                if mesh.is_boundary_vertex(v) {
                    assert!(into.abs() < 1e-6, "vertex {v}: {into}");
                } else {
                    interior_total += defects[v as usize];
                    effective_total += defects[v as usize] + into;
                }
            }
            assert!((interior_total - effective_total).abs() < 1e-6);
        }
    }

    #[test]
    fn reduce_quarter_maps_into_range() {
        for k in -20..20 {
            let a = f64::from(k) * 0.37;
            let r = reduce_quarter(a);
            assert!(r > -FRAC_PI_4 - 1e-12 && r <= FRAC_PI_4 + 1e-12);
            let q = (a - r) / FRAC_PI_2;
            assert!((q - q.round()).abs() < 1e-9);
        }
    }
}
