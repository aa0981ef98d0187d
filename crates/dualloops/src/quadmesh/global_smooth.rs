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

use glam::DVec3;

use super::geometry::{Stars, star_edge};
use super::slide::Slides;
use super::types::QuadMesh;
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
    // so that the matrix keeps its pattern.
    let mut first = vec![0usize; nv + 1];
    for v in 0..nv {
        first[v + 1] = first[v] + slides.freedom(v);
    }
    let n = first[nv];
    if n == 0 {
        return;
    }
    let dof = |v: usize| first[v]..first[v + 1];
    // The matrix: its diagonal, then each pair's block (row, column, in the lower
    // triangle), in the order their values are computed below.
    let mut diagonal = vec![0.0; n];
    for v in 0..nv {
        for i in dof(v) {
            // Each unknown's own weight, damped: it does not depend on the frames.
            diagonal[i] = pairs.weight[v] * (1.0 + DAMPING);
        }
    }
    let mut blocks: Vec<(u32, u32)> = Vec::new();
    for &(a, b, _) in &pairs.pairs {
        for i in dof(a as usize) {
            for j in dof(b as usize) {
                blocks.push((i as u32, j as u32));
            }
        }
    }
    let mut values = vec![0.0; blocks.len()];
    let mut cg = Cg::new(n);
    for _ in 0..steps {
        let basis: Vec<[DVec3; 2]> = (0..nv)
            .map(|v| slides.directions(surface, v, quad.positions[v], quad.anchors[v]))
            .collect();
        // The energy's gradient at the current positions, and the pairs' blocks.
        let mut gradient = vec![DVec3::ZERO; nv];
        let mut k = 0;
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
        let mut rhs = vec![0.0; n];
        for v in 0..nv {
            for (i, t) in dof(v).zip(&basis[v]) {
                rhs[i] = -t.dot(gradient[v]);
            }
        }
        let x = cg.solve(&diagonal, &blocks, &values, &rhs);
        // Every step is measured against the positions before any of them moves.
        let moves: Vec<DVec3> = (0..nv)
            .map(|v| {
                let mut step = DVec3::ZERO;
                for (i, t) in dof(v).zip(&basis[v]) {
                    step += x[i] * *t;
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

/// How far the conjugate gradients go: until the residual is this fraction of the
/// right-hand side's.
const CG_TOLERANCE: f64 = 1e-8;

/// The most conjugate-gradient iterations per step. The damping bounds the system's
/// condition number by about (2 + DAMPING) / DAMPING, so far fewer are needed.
const CG_MAX_ITERATIONS: usize = 500;

/// Jacobi-preconditioned conjugate gradients for the symmetric system of a step, its
/// lower triangle given as a diagonal and off-diagonal entries; vectors kept between
/// steps. The damping keeps the system well conditioned, so a few dozen iterations
/// solve it, where a sparse Cholesky factorisation of the same matrix in every step
/// costs far more on large meshes. The products run in a fixed order: the result does
/// not depend on threads.
struct Cg {
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
}

impl Cg {
    fn new(n: usize) -> Cg {
        Cg {
            x: vec![0.0; n],
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            ap: vec![0.0; n],
        }
    }

    /// The solution of A x = `rhs`, A the symmetric matrix with `diagonal` and the
    /// entries `values` at `blocks` (row, column) and their mirror images.
    fn solve(
        &mut self,
        diagonal: &[f64],
        blocks: &[(u32, u32)],
        values: &[f64],
        rhs: &[f64],
    ) -> &[f64] {
        let multiply = |x: &[f64], y: &mut [f64]| {
            for ((y, d), x) in y.iter_mut().zip(diagonal).zip(x) {
                *y = d * x;
            }
            for (&(i, j), &v) in blocks.iter().zip(values) {
                let (i, j) = (i as usize, j as usize);
                y[i] += v * x[j];
                y[j] += v * x[i];
            }
        };
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
        let precondition = |r: &[f64], z: &mut [f64]| {
            for ((z, r), d) in z.iter_mut().zip(r).zip(diagonal) {
                *z = r / d;
            }
        };
        self.x.fill(0.0);
        self.r.copy_from_slice(rhs);
        let goal = CG_TOLERANCE * CG_TOLERANCE * dot(rhs, rhs);
        precondition(&self.r, &mut self.z);
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        for _ in 0..CG_MAX_ITERATIONS {
            if dot(&self.r, &self.r) <= goal {
                break;
            }
            multiply(&self.p, &mut self.ap);
            let pap = dot(&self.p, &self.ap);
            if pap.is_nan() || pap <= 0.0 {
                break;
            }
            let alpha = rz / pap;
            for ((x, r), (p, ap)) in self
                .x
                .iter_mut()
                .zip(self.r.iter_mut())
                .zip(self.p.iter().zip(&self.ap))
            {
                *x += alpha * p;
                *r -= alpha * ap;
            }
            precondition(&self.r, &mut self.z);
            let rz_next = dot(&self.r, &self.z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (p, z) in self.p.iter_mut().zip(&self.z) {
                *p = z + beta * *p;
            }
        }
        &self.x
    }
}
