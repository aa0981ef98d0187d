//! Principal curvature per face (paper section 4.2).
//!
//! The estimate is the normal-cycle tensor of Cohen-Steiner and Morvan (2003), averaged
//! over a small geodesic neighbourhood of each face rather than its one-ring, which is
//! too noisy on scanned and irregular meshes:
//!
//! T(B) = 1/|B| Σ_e β(e) |e ∩ B| ē ēᵀ,
//!
//! with β(e) the signed dihedral angle and ē the unit edge direction. Bending across an
//! edge means curvature *across* it, so T's eigenvector of largest |eigenvalue| is the
//! direction of least curvature; for a cross field the distinction does not matter, only
//! the axis does.

use glam::DVec3;
use rayon::prelude::*;

use crate::mesh::TriMesh;

/// Options of [`principal_curvature`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvatureOptions {
    /// Radius of the averaging neighbourhood, in mean edge lengths. Default: `2.5`.
    ///
    /// The neighbourhood is never smaller than the faces sharing a vertex with the face.
    pub radius: f64,
}

impl Default for CurvatureOptions {
    fn default() -> Self {
        CurvatureOptions { radius: 2.5 }
    }
}

/// Per-face principal curvature.
#[derive(Debug, Clone, PartialEq)]
pub struct PrincipalCurvature {
    /// Unit tangent direction of maximal normal curvature (in the face's plane). The
    /// direction of minimal curvature is `normal × direction`.
    pub max_direction: Vec<DVec3>,
    /// Maximal normal curvature κ1 (1/length; positive where convex).
    pub kappa_max: Vec<f64>,
    /// Minimal normal curvature κ2 ≤ κ1.
    pub kappa_min: Vec<f64>,
    /// How clearly the directions are defined, in [0, 1): |κ1 − κ2| relative to the local
    /// curvature magnitude, (κ1 − κ2) / (|κ1| + |κ2| + 1/D) with D the bounding-box
    /// diagonal. 0 at umbilic and flat places, near 1 on a cylinder.
    pub confidence: Vec<f64>,
}

/// Estimates the principal curvature of every face.
pub fn principal_curvature(mesh: &TriMesh, options: &CurvatureOptions) -> PrincipalCurvature {
    let nf = mesh.n_faces();
    // Per-edge bending term β(e)|e| ēēᵀ, stored as β(e)|e| and ē.
    let edge_terms: Vec<(f64, DVec3)> = (0..mesh.n_edges() as u32)
        .map(|e| {
            let v = mesh.halfedge_vector(mesh.edge_halfedge(e));
            let len = v.length();
            let beta = mesh.dihedral_angle(e).unwrap_or(0.0);
            (beta * len, v / len)
        })
        .collect();
    let radius = options.radius.max(0.0) * mesh.mean_edge_length();
    let (lo, hi) = mesh.bounding_box();
    let kappa_ref = 1.0 / (hi - lo).length().max(f64::MIN_POSITIVE);

    let per_face: Vec<(DVec3, f64, f64, f64)> = (0..nf as u32)
        .into_par_iter()
        .map_init(
            || Neighbourhood::new(nf),
            |nb, f| {
                nb.collect(mesh, f, radius);
                face_curvature(mesh, f, &nb.faces, &edge_terms, kappa_ref)
            },
        )
        .collect();
    let mut out = PrincipalCurvature {
        max_direction: Vec::with_capacity(nf),
        kappa_max: Vec::with_capacity(nf),
        kappa_min: Vec::with_capacity(nf),
        confidence: Vec::with_capacity(nf),
    };
    for (d, k1, k2, c) in per_face {
        out.max_direction.push(d);
        out.kappa_max.push(k1);
        out.kappa_min.push(k2);
        out.confidence.push(c);
    }
    out
}

/// Reusable scratch for gathering a face's neighbourhood.
struct Neighbourhood {
    mark: Vec<u32>,
    stamp: u32,
    faces: Vec<u32>,
    stack: Vec<u32>,
}

impl Neighbourhood {
    fn new(nf: usize) -> Self {
        Neighbourhood {
            mark: vec![u32::MAX; nf],
            stamp: 0,
            faces: Vec::new(),
            stack: Vec::new(),
        }
    }

    /// The faces connected to `f` whose centroids lie within `radius` of its centroid,
    /// plus every face sharing a vertex with `f`.
    fn collect(&mut self, mesh: &TriMesh, f: u32, radius: f64) {
        self.stamp = self.stamp.wrapping_add(1);
        let stamp = self.stamp;
        self.faces.clear();
        self.stack.clear();
        let centre = mesh.face_centroid(f);
        let r2 = radius * radius;
        let mut push = |g: u32, faces: &mut Vec<u32>, stack: &mut Vec<u32>| {
            if self.mark[g as usize] != stamp {
                self.mark[g as usize] = stamp;
                faces.push(g);
                stack.push(g);
            }
        };
        for v in mesh.triangle(f) {
            for g in mesh.vertex_faces(v) {
                push(g, &mut self.faces, &mut self.stack);
            }
        }
        while let Some(g) = self.stack.pop() {
            for h in mesh.face_halfedges(g) {
                if let Some(t) = mesh.twin(h) {
                    let n = mesh.face(t);
                    if mesh.face_centroid(n).distance_squared(centre) <= r2 {
                        push(n, &mut self.faces, &mut self.stack);
                    }
                }
            }
        }
    }
}

/// The tensor of `faces` projected to the plane of `f`, and its eigen-decomposition.
fn face_curvature(
    mesh: &TriMesh,
    f: u32,
    faces: &[u32],
    edge_terms: &[(f64, DVec3)],
    kappa_ref: f64,
) -> (DVec3, f64, f64, f64) {
    let n = mesh.face_normal(f);
    let [a, b, _] = mesh.triangle_positions(f);
    let e1 = (b - a).normalize();
    let e2 = n.cross(e1);
    // Each edge is shared by two faces: weight each face's half of it by ½.
    let (mut txx, mut txy, mut tyy, mut area) = (0.0, 0.0, 0.0, 0.0);
    for &g in faces {
        area += mesh.face_area(g);
        for h in mesh.face_halfedges(g) {
            let (w, d) = edge_terms[mesh.edge(h) as usize];
            let weight = if mesh.is_boundary_halfedge(h) {
                w
            } else {
                0.5 * w
            };
            let (x, y) = (d.dot(e1), d.dot(e2));
            txx += weight * x * x;
            txy += weight * x * y;
            tyy += weight * y * y;
        }
    }
    let inv = 1.0 / area;
    let (txx, txy, tyy) = (txx * inv, txy * inv, tyy * inv);
    // Eigenvalues of the symmetric 2×2 tensor; λ_hi belongs to the direction at φ.
    let mean = 0.5 * (txx + tyy);
    let dev = (0.25 * (txx - tyy) * (txx - tyy) + txy * txy).sqrt();
    let (l_hi, l_lo) = (mean + dev, mean - dev);
    let phi = 0.5 * (2.0 * txy).atan2(txx - tyy);
    let dir_hi = e1 * phi.cos() + e2 * phi.sin();
    // The eigenvalue along a direction is the curvature across it: the direction of
    // maximal curvature is the one whose perpendicular carries the larger eigenvalue.
    let (kappa_max, kappa_min) = (l_hi, l_lo);
    let max_direction = n.cross(dir_hi);
    let confidence = (kappa_max - kappa_min) / (kappa_max.abs() + kappa_min.abs() + kappa_ref);
    (max_direction, kappa_max, kappa_min, confidence)
}
