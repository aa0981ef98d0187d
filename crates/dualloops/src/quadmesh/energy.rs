//! The energy of the variational untangling (module `foldover`, whose comment gives it
//! and its terms), after Garanzha et al.: every corner of a region's quads against a
//! right isosceles reference corner, finite for inverted corners and a barrier once they
//! are open ([`chi`]), with its gradient ([`Corners`]), its minimisation by L-BFGS, and
//! the rule for the next ε ([`next_eps`]).

use argmin::core::{CostFunction, Error, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::cell::{Cell, RefCell};

use glam::DVec3;

use super::geometry::quad_normal;
use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// L-BFGS's memory: how many past steps shape its model of the Hessian.
const MEMORY: usize = 7;

/// Most energy evaluations per L-BFGS iteration of [`Corners::minimise`], on average,
/// before it gives up. A step needs one or two, its line search a few more; argmin runs
/// the line search without a bound of its own, and where the energy is nearly flat or
/// rises in every direction it tries (tiny folded regions, found by fuzzing) it would
/// never end.
const EVALUATIONS_PER_ITERATION: u64 = 64;

/// The weight θ of the area term against the shape term.
const THETA: f64 = 1.0 / 128.0;

/// The paper's rule for the next ε after a round at `eps` that took the energy from
/// `before` to `after` and left `d_min` the least D: shrink it as fast as the energy went
/// down, but keep χ of the least D above a fraction of what it was. Each round only
/// approaches its minimum (its moves are capped), so while some corner is still folded ε
/// at most halves: a barrier that grows faster than the folds open stalls the line
/// search.
pub(super) fn next_eps(eps: f64, d_min: f64, before: f64, after: f64) -> f64 {
    let sigma = if before > 0.0 && after.is_finite() {
        (1.0 - after / before).max(0.1)
    } else {
        0.1
    };
    let mu = (1.0 - sigma) * chi(d_min, eps);
    let rule = if d_min < mu {
        2.0 * (mu * (mu - d_min)).sqrt()
    } else {
        1e-10
    };
    if d_min < 0.0 {
        rule.max(0.5 * eps)
    } else {
        rule
    }
}

/// χ(D, ε) = (D + √(ε² + D²)) / 2, written without cancellation for D < 0.
fn chi(d: f64, eps: f64) -> f64 {
    let s = (eps * eps + d * d).sqrt();
    if d >= 0.0 {
        0.5 * (d + s)
    } else {
        0.5 * eps * eps / (s - d)
    }
}

/// dχ/dD = (1 + D / √(ε² + D²)) / 2, without cancellation for D < 0.
fn chi_slope(d: f64, eps: f64) -> f64 {
    let s = (eps * eps + d * d).sqrt();
    if s == 0.0 {
        return 0.5;
    }
    if d >= 0.0 {
        0.5 * (1.0 + d / s)
    } else {
        0.5 * eps * eps / (s * (s - d))
    }
}

/// The vertices that move and the quads around them.
pub(super) struct Region {
    /// The quads with a vertex that moves.
    pub(super) elements: Vec<u32>,
    /// Per element, the legs of its reference corner.
    pub(super) sizes: Vec<f64>,
    /// The elements' vertices.
    pub(super) vertices: Vec<u32>,
    /// Per vertex of the quad mesh, whether it moves.
    pub(super) movable: Vec<bool>,
    /// Per vertex of the quad mesh, its index in `vertices` (or `u32::MAX`).
    pub(super) local: Vec<u32>,
}

/// The energy of one round: the region's quads in their tangent planes, the movable
/// vertices displaced along fixed directions by the parameters.
pub(super) struct Corners {
    /// Positions of the region's vertices at the round's start.
    pub(super) base: Vec<DVec3>,
    /// Per vertex: its first parameter, how many it has (0, 1 or 2), its directions.
    pub(super) offset: Vec<(usize, usize, [DVec3; 2])>,
    /// The quads, in local vertex indices, with the unit normal their corners are
    /// measured about (turned to face the surface) and 1 / h², h the legs of their
    /// reference corner.
    pub(super) quads: Vec<([u32; 4], DVec3, f64)>,
    /// How many parameters there are: the sum of the vertices' counts in `offset`.
    pub(super) n_params: usize,
    /// The ε of the barrier χ(D, ε).
    pub(super) eps: f64,
}

impl Corners {
    /// The energy of `region`'s quads in their tangent planes: each movable vertex
    /// displaced along the directions its slide allows, each quad's corners measured
    /// about the normal to its diagonals where that faces the surface (else the
    /// surface's), with reference legs `region.sizes`; ε is 1.
    pub(super) fn new(
        quad: &QuadMesh,
        surface: &TriMesh,
        slides: &Slides,
        region: &Region,
    ) -> Corners {
        let Region {
            elements,
            sizes,
            vertices,
            movable,
            local,
        } = region;
        let mut offset = Vec::with_capacity(vertices.len());
        let mut n_params = 0;
        for &v in vertices {
            let v = v as usize;
            let dirs = slides.directions(surface, v, quad.positions[v], quad.anchors[v]);
            let n = if movable[v] {
                dirs.iter().filter(|d| **d != DVec3::ZERO).count()
            } else {
                0
            };
            offset.push((n_params, n, dirs));
            n_params += n;
        }
        let quads = elements
            .iter()
            .zip(sizes)
            .map(|(&k, &size)| {
                let q = quad.quads[k as usize];
                let outward = quad
                    .anchor_normal_sum(surface, k as usize)
                    .normalize_or_zero();
                let facing = quad_normal(quad, surface, k as usize);
                // Folded quads' diagonals may face anywhere: the surface decides.
                let normal = if facing.dot(outward) > 0.5 {
                    facing
                } else {
                    outward
                };
                (q.map(|v| local[v as usize]), normal, 1.0 / (size * size))
            })
            .collect();
        Corners {
            base: vertices
                .iter()
                .map(|&v| quad.positions[v as usize])
                .collect(),
            offset,
            quads,
            n_params,
            eps: 1.0,
        }
    }

    /// The parameters where L-BFGS, started at zero (the round's start), got the energy
    /// least in at most `iterations` iterations; None if it failed.
    pub(super) fn minimise(&self, iterations: u64) -> Option<Vec<f64>> {
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), MEMORY);
        let problem = Cached {
            corners: self,
            last: RefCell::new(None),
            budget: Cell::new(EVALUATIONS_PER_ITERATION.saturating_mul(iterations.max(1))),
        };
        let result = Executor::new(problem, solver)
            .configure(|state| state.param(vec![0.0; self.n_params]).max_iters(iterations))
            .run()
            .ok()?;
        result.state().get_best_param().cloned()
    }

    /// The vertices' positions for parameters `x`.
    pub(super) fn positions(&self, x: &[f64]) -> Vec<DVec3> {
        self.base
            .iter()
            .zip(&self.offset)
            .map(|(&p, &(o, n, d))| match n {
                0 => p,
                1 => p + x[o] * d[0],
                _ => p + x[o] * d[0] + x[o + 1] * d[1],
            })
            .collect()
    }

    /// Every corner at positions `p`, through `f(quad, corner, a, b, D, normal, 1 / h²)`
    /// with `a` and `b` its edge vectors.
    fn each_corner(
        &self,
        p: &[DVec3],
        mut f: impl FnMut([u32; 4], usize, DVec3, DVec3, f64, DVec3, f64),
    ) {
        for &(q, n, s) in &self.quads {
            for i in 0..4 {
                let p0 = p[q[i] as usize];
                let a = p[q[(i + 1) % 4] as usize] - p0;
                let b = p[q[(i + 3) % 4] as usize] - p0;
                f(q, i, a, b, a.cross(b).dot(n) * s, n, s);
            }
        }
    }

    /// The longest displacement of a vertex at parameters `x`.
    pub(super) fn longest_move(&self, x: &[f64]) -> f64 {
        self.positions(x)
            .iter()
            .zip(&self.base)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    }

    /// The least D over the corners at parameters `x`.
    pub(super) fn least_det_at(&self, x: &[f64]) -> f64 {
        let p = self.positions(x);
        let mut min = f64::INFINITY;
        self.each_corner(&p, |_, _, _, _, d, _, _| min = min.min(d));
        min
    }

    /// The least D over the corners at the round's start (parameters zero).
    pub(super) fn least_det(&self) -> f64 {
        self.least_det_at(&vec![0.0; self.n_params])
    }

    /// The energy at `x`, and its gradient into `grad` if given.
    pub(super) fn energy(&self, x: &[f64], mut grad: Option<&mut Vec<f64>>) -> f64 {
        let p = self.positions(x);
        let mut gp = grad.as_ref().map(|_| vec![DVec3::ZERO; p.len()]);
        let eps = self.eps;
        let mut total = 0.0;
        self.each_corner(&p, |q, i, a, b, d, n, s| {
            let (at, bt) = (a - n * n.dot(a), b - n * n.dot(b));
            let tr = (at.length_squared() + bt.length_squared()) * s;
            let c = chi(d, eps);
            let num = (1.0 - THETA) * tr + THETA * (d * d + 1.0);
            total += num / c;
            if let Some(gp) = gp.as_mut() {
                let de_dd = (2.0 * THETA * d * c - num * chi_slope(d, eps)) / (c * c);
                let de_dtr = (1.0 - THETA) / c;
                let ga = de_dd * s * b.cross(n) + de_dtr * 2.0 * s * at;
                let gb = de_dd * s * n.cross(a) + de_dtr * 2.0 * s * bt;
                gp[q[(i + 1) % 4] as usize] += ga;
                gp[q[(i + 3) % 4] as usize] += gb;
                gp[q[i] as usize] -= ga + gb;
            }
        });
        if let (Some(grad), Some(gp)) = (grad.as_mut(), gp) {
            grad.clear();
            grad.resize(self.n_params, 0.0);
            for (&(o, n, d), g) in self.offset.iter().zip(&gp) {
                for j in 0..n {
                    grad[o + j] = d[j].dot(*g);
                }
            }
        }
        total
    }
}

/// The energy of [`Corners`] for L-BFGS, remembering the gradient of the last point
/// whose cost it gave: the line search asks for the cost and then the gradient at every
/// point it tries, and one pass over the corners yields both. (The cost is the same
/// with or without the gradient, to the bit, so nothing else changes.)
struct Cached<'a> {
    corners: &'a Corners,
    last: RefCell<Option<(Vec<f64>, Vec<f64>)>>,
    /// Evaluations left ([`EVALUATIONS_PER_ITERATION`]): at zero, an error ends the run.
    budget: Cell<u64>,
}

impl Cached<'_> {
    /// Takes one evaluation from the budget, or fails when none is left.
    fn spend(&self) -> Result<(), Error> {
        match self.budget.get().checked_sub(1) {
            Some(left) => {
                self.budget.set(left);
                Ok(())
            }
            None => Err(argmin::core::ArgminError::ConditionViolated {
                text: "the energy was evaluated too often".to_owned(),
            }
            .into()),
        }
    }
}

impl CostFunction for Cached<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, Error> {
        self.spend()?;
        let mut g = Vec::new();
        let e = self.corners.energy(x, Some(&mut g));
        *self.last.borrow_mut() = Some((x.clone(), g));
        Ok(e)
    }
}

impl Gradient for Cached<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, x: &Self::Param) -> Result<Vec<f64>, Error> {
        if let Some((at, g)) = self.last.borrow().as_ref()
            && at == x
        {
            return Ok(g.clone());
        }
        self.spend()?;
        let mut g = Vec::new();
        self.corners.energy(x, Some(&mut g));
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// χ and its slope, written without cancellation, agree with the plain formula and
    /// with a central difference.
    #[test]
    fn chi_is_stable_and_its_slope_is_right() {
        for &eps in &[1e-6, 1e-2, 1.0] {
            for &d in &[-3.0f64, -0.5, -1e-3, 0.0, 1e-3, 0.5, 3.0] {
                let plain = 0.5 * (d + (eps * eps + d * d).sqrt());
                assert!((chi(d, eps) - plain).abs() <= 1e-12 * (1.0 + plain.abs()));
                assert!(chi(d, eps) > 0.0);
                let h = 1e-6 * (1.0 + d.abs());
                let numeric = (chi(d + h, eps) - chi(d - h, eps)) / (2.0 * h);
                assert!(
                    (chi_slope(d, eps) - numeric).abs() <= 1e-5 * (1.0 + numeric.abs()),
                    "eps {eps} d {d}: {} vs {numeric}",
                    chi_slope(d, eps)
                );
            }
        }
        // Far into a fold the plain formula cancels to zero; ours stays positive.
        assert!(chi(-1.0, 1e-10) > 0.0);
    }

    /// The energy's gradient matches central differences on a folded 3 × 3 grid of
    /// vertices (4 quads, one corner pulled across its neighbours), the middle row free
    /// in the plane, one vertex on a line, the rest fixed.
    #[test]
    fn gradient_matches_central_differences() {
        let mut base = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                base.push(DVec3::new(i as f64, j as f64, 0.1 * (i * j) as f64));
            }
        }
        base[4] = DVec3::new(2.3, 1.6, 0.2); // the centre, past the far corner: folded
        let (ex, ey) = (DVec3::X, DVec3::Y);
        let mut offset = Vec::new();
        let mut n_params = 0;
        for v in 0..9 {
            let n = match v {
                3..=5 => 2,
                7 => 1,
                _ => 0,
            };
            offset.push((n_params, n, [ex, (ey + 0.3 * DVec3::Z).normalize()]));
            n_params += n;
        }
        let quads = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]]
            .map(|q| (q, DVec3::new(0.1, -0.2, 1.0).normalize(), 1.0 / 1.1))
            .to_vec();
        for &eps in &[1.0, 1e-2] {
            let problem = Corners {
                base: base.clone(),
                offset: offset.clone(),
                quads: quads.clone(),
                n_params,
                eps,
            };
            assert!(problem.least_det() < 0.0, "the grid is folded");
            let x: Vec<f64> = (0..n_params).map(|i| 0.05 * (i as f64 - 3.0)).collect();
            let mut grad = Vec::new();
            problem.energy(&x, Some(&mut grad));
            assert_eq!(grad.len(), n_params);
            for i in 0..n_params {
                let h = 1e-6;
                let (mut up, mut down) = (x.clone(), x.clone());
                up[i] += h;
                down[i] -= h;
                let numeric = (problem.energy(&up, None) - problem.energy(&down, None)) / (2.0 * h);
                assert!(
                    (grad[i] - numeric).abs() <= 1e-5 * (1.0 + numeric.abs()),
                    "eps {eps}, parameter {i}: {} vs {numeric}",
                    grad[i]
                );
            }
        }
    }
}
