//! Global tangential smoothing of the quad mesh: each step moves every vertex within its
//! tangent plane (or along its feature line) so as to minimise the mesh's Dirichlet
//! energy, one sparse solve for all vertices at once, and then back onto the surface.
//!
//! The energy is the sum over quads of the squared distances between all six pairs of
//! their corners (edges and diagonals), whose stationary point puts every vertex at the
//! centroid of its quads' centroids: the target of the local smoothing sweeps. A sweep
//! moves information one vertex at a time, so a grid n vertices wide needs about n² of
//! them to settle; a solve settles it at once, up to the change of tangent planes, which
//! a few steps absorb. That matters on long, thin patches (slivers between nearly
//! parallel loops), whose grids as placed are sheared along their whole length.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat};
use glam::DVec3;

use super::QuadMesh;
use super::relax::{Stars, star_edge};
use super::slide::Slides;
use crate::mesh::TriMesh;

/// The damping of a step, relative to a vertex's own energy weight: it keeps the system
/// definite (a free mesh may slide along flat parts) and each step near the tangent
/// planes it is linearised in.
const DAMPING: f64 = 0.05;

/// The longest move of a vertex in one step, in lengths of its star's edges: the
/// projection back onto the surface follows the surface from the vertex's anchor, which
/// is only reliable over short distances.
const MAX_STEP: f64 = 1.0;

/// The vertex pairs of the energy, each once, with how many quads hold them.
struct Pairs {
    pairs: Vec<(u32, u32, f64)>,
    /// Per vertex, the sum of the weights of its pairs.
    weight: Vec<f64>,
}

impl Pairs {
    fn new(quad: &QuadMesh) -> Pairs {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(quad.quads.len() * 6);
        for q in &quad.quads {
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (q[i], q[j]);
                    pairs.push((a.min(b), a.max(b)));
                }
            }
        }
        pairs.sort_unstable();
        let mut out: Vec<(u32, u32, f64)> = Vec::with_capacity(pairs.len() / 2);
        for (a, b) in pairs {
            match out.last_mut() {
                Some(last) if (last.0, last.1) == (a, b) => last.2 += 1.0,
                _ => out.push((a, b, 1.0)),
            }
        }
        let mut weight = vec![0.0; quad.positions.len()];
        for &(a, b, w) in &out {
            weight[a as usize] += w;
            weight[b as usize] += w;
        }
        Pairs { pairs: out, weight }
    }
}

/// `steps` global smoothing steps over all vertices (as far as their slides let them
/// move).
pub(super) fn smooth_global(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    steps: u32,
) {
    if steps == 0 || quad.quads.is_empty() {
        return;
    }
    let pairs = Pairs::new(quad);
    let nv = quad.positions.len();
    // The unknowns: up to two tangent coordinates per vertex, the same in every step,
    // so that the matrix keeps its pattern and is analysed once.
    let mut first = vec![0usize; nv + 1];
    for v in 0..nv {
        first[v + 1] = first[v] + slides.freedom(v);
    }
    let n = first[nv];
    if n == 0 {
        return;
    }
    let dof = |v: usize| first[v]..first[v + 1];
    // The entries of the lower triangle, in the order their values are computed below:
    // the diagonal, then each pair's block.
    let mut entries: Vec<Pair<usize, usize>> = (0..n).map(|i| Pair::new(i, i)).collect();
    for &(a, b, _) in &pairs.pairs {
        for i in dof(a as usize) {
            for j in dof(b as usize) {
                entries.push(Pair::new(i.max(j), i.min(j)));
            }
        }
    }
    let Ok((pattern, order)) = SymbolicSparseColMat::try_new_from_indices(n, n, &entries) else {
        return;
    };
    let Ok(analysis) = SymbolicLlt::try_new(pattern.as_ref(), faer::Side::Lower) else {
        return;
    };
    // The diagonal does not depend on the frames: each unknown's own weight, damped.
    let mut values = vec![0.0; entries.len()];
    for v in 0..nv {
        for i in dof(v) {
            values[i] = pairs.weight[v] * (1.0 + DAMPING);
        }
    }
    for _ in 0..steps {
        let basis: Vec<[DVec3; 2]> = (0..nv)
            .map(|v| slides.directions(surface, v, quad.positions[v], quad.anchors[v]))
            .collect();
        // The energy's gradient at the current positions, and the pairs' blocks.
        let mut gradient = vec![DVec3::ZERO; nv];
        let mut k = n;
        for &(a, b, w) in &pairs.pairs {
            let (a, b) = (a as usize, b as usize);
            let d = quad.positions[a] - quad.positions[b];
            gradient[a] += w * d;
            gradient[b] -= w * d;
            for ta in &basis[a][..first[a + 1] - first[a]] {
                for tb in &basis[b][..first[b + 1] - first[b]] {
                    values[k] = -w * ta.dot(*tb);
                    k += 1;
                }
            }
        }
        let mut rhs = faer::Col::<f64>::zeros(n);
        for v in 0..nv {
            for (i, t) in dof(v).zip(&basis[v]) {
                rhs[i] = -t.dot(gradient[v]);
            }
        }
        let Ok(matrix) = SparseColMat::new_from_argsort(pattern.clone(), &order, &values) else {
            return;
        };
        let Ok(llt) =
            Llt::try_new_with_symbolic(analysis.clone(), matrix.as_ref(), faer::Side::Lower)
        else {
            return;
        };
        llt.solve_in_place(rhs.as_mut());
        // Every step is measured against the positions before any of them moves.
        let moves: Vec<DVec3> = (0..nv)
            .map(|v| {
                let mut step = DVec3::ZERO;
                for (i, t) in dof(v).zip(&basis[v]) {
                    step += rhs[i] * *t;
                }
                let limit = MAX_STEP * star_edge(quad, stars.of(v), v);
                if step.is_finite() && step.length() > limit {
                    step *= limit / step.length();
                }
                step
            })
            .collect();
        for (v, &step) in moves.iter().enumerate() {
            if step == DVec3::ZERO || !step.is_finite() {
                continue;
            }
            let (p, anchor) = (quad.positions[v], quad.anchors[v]);
            let (moved, anchor) = slides.project(surface, v, p, anchor, p + step);
            quad.positions[v] = moved;
            quad.anchors[v] = anchor;
        }
    }
}
