//! The scale of the shape: the feature size the layout resolves, in model units, and
//! diffusion of vertex quantities to it.
//!
//! The cross field must follow the shape, not the triangulation: the same surface at 4×
//! the triangles, or with noise along its normals, should give the same singularities.
//! Every length of the field stage is therefore a multiple of the scale, never of the
//! edge length; and what the triangles resolve below the scale (noise, fine detail) is
//! smoothed out of the curvature the field sees ([`diffused`], used by
//! [`crate::field`]).

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};

use crate::mesh::TriMesh;

/// The default scale as a fraction of the bounding-box diagonal.
pub const DEFAULT_SCALE_FRACTION: f64 = 0.02;

/// The default scale of `mesh`, in model units: [`DEFAULT_SCALE_FRACTION`] of its
/// bounding-box diagonal.
pub fn default_scale(mesh: &TriMesh) -> f64 {
    DEFAULT_SCALE_FRACTION * diagonal(mesh)
}

/// The length of `mesh`'s bounding-box diagonal.
pub fn diagonal(mesh: &TriMesh) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    (hi - lo).length()
}

/// Per-vertex amounts `integrated` (a quantity summed over each vertex's area, such as
/// the angle defect) diffused over the surface at length `sigma` (model units): the
/// densities x solve (M + σ² L) x = integrated, with M the lumped vertex areas and L the
/// cotangent Laplacian (negative weights clamped to 0, so that the system is positive
/// definite on any triangulation), and the result is M x. The total is kept (up to
/// rounding). `None` if the factorization fails or `sigma` is not positive.
pub fn diffused(mesh: &TriMesh, integrated: &[f64], sigma: f64) -> Option<Vec<f64>> {
    let n = mesh.n_vertices();
    if !(sigma > 0.0 && sigma.is_finite()) || integrated.len() != n || n == 0 {
        return None;
    }
    let s2 = sigma * sigma;
    let mut mass = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(7 * n);
    for f in 0..mesh.n_faces() as u32 {
        let t = mesh.triangle(f);
        let p = mesh.triangle_positions(f);
        let third = mesh.face_area(f) / 3.0;
        for i in 0..3 {
            mass[t[i] as usize] += third;
            // The corner at i weighs the opposite edge (j, k).
            let (u, v) = (p[(i + 1) % 3] - p[i], p[(i + 2) % 3] - p[i]);
            let sine = u.cross(v).length();
            let cot = if sine > 0.0 { u.dot(v) / sine } else { 0.0 };
            let w = (0.5 * cot).max(0.0) * s2;
            if w > 0.0 {
                let (j, k) = (t[(i + 1) % 3] as usize, t[(i + 2) % 3] as usize);
                diag[j] += w;
                diag[k] += w;
                triplets.push(Triplet::new(j, k, -w));
                triplets.push(Triplet::new(k, j, -w));
            }
        }
    }
    for i in 0..n {
        // A vertex of zero area (only degenerate faces) still gets a definite row.
        let m = if mass[i] > 0.0 {
            mass[i]
        } else {
            f64::MIN_POSITIVE
        };
        mass[i] = m;
        triplets.push(Triplet::new(i, i, diag[i] + m));
    }
    let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).ok()?;
    let llt = matrix.sp_cholesky(faer::Side::Lower).ok()?;
    let mut x = faer::Col::<f64>::from_fn(n, |i| integrated[i]);
    llt.solve_in_place(x.as_mut());
    let out: Vec<f64> = (0..n).map(|i| mass[i] * x[i]).collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::test_rng::Lcg;

    #[test]
    fn diffusion_keeps_the_total_and_evens_out_noise() {
        let sphere = shapes::icosphere(1.0, 4);
        let n = sphere.n_vertices();
        let mut rng = Lcg(11);
        let values: Vec<f64> = (0..n).map(|_| 2.0 * rng.unit() - 1.0).collect();
        let total: f64 = values.iter().sum();
        let spread = |v: &[f64]| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let out = diffused(&sphere, &values, 0.3).unwrap();
        let out_total: f64 = out.iter().sum();
        assert!((out_total - total).abs() < 1e-9, "{total} -> {out_total}");
        assert!(spread(&out) < 0.2 * spread(&values));
        // A constant density stays constant: M·1 is a fixed point.
        let areas = diffused(&sphere, &vec![0.0; n], 0.3).unwrap();
        assert!(areas.iter().all(|&a| a == 0.0));
        assert!(diffused(&sphere, &values, 0.0).is_none());
        assert!(diffused(&sphere, &values, f64::NAN).is_none());
        assert!(diffused(&sphere, &values[1..], 0.3).is_none());
    }
}
