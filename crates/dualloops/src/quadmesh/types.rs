//! The quad mesh and its public types: the mesh itself ([`QuadMesh`]), its options, why
//! none could be made, and its quality numbers. The methods of [`QuadMesh`] that measure
//! or query it are in the modules of what they compute (`geometry`, `quality`,
//! `fidelity`).

use glam::DVec3;
use thiserror::Error;

use crate::watch::{Stopped, Watch};

/// Options of the quad mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadMeshOptions {
    /// Global smoothing steps, first: all vertices move at once within their tangent
    /// planes (or along their feature lines), by one sparse solve, to where the quads'
    /// Dirichlet energy is least, and then back onto the surface. It settles long,
    /// sheared grids that sweeps of local moves would take thousands of sweeps for.
    /// Default: `20`.
    pub global_steps: u32,
    /// Unguarded smoothing sweeps over all vertices, next: each vertex to the centroid of
    /// its quads' centroids on the surface, whatever that does to its corners. It evens
    /// out the grids across arcs and nodes (only the combinatorics are fixed), undoing
    /// the shear of patches far from rectangles, which no local move can. Default: `30`.
    pub smooth_iterations: u32,
    /// Guarded smoothing sweeps over all vertices, next: the same moves, refused where
    /// they would make a corner worse than allowed. Default: `10`.
    pub relax_iterations: u32,
    /// Untangling sweeps, last, at most: vertices with a bad corner move to where their
    /// worst corner is best, and then their neighbours. Default: `200`.
    pub untangle_sweeps: u32,
    /// Rounds of the variational untangling, after everything else and only where
    /// corners are still inverted: all vertices within a few rings of them move at
    /// once, by L-BFGS on an energy that is finite for inverted corners and a barrier
    /// once they are open, in a flattening of the surface under them where that is a
    /// disc, else in their tangent planes. `0` turns it off. Default: `40`.
    pub foldover_rounds: u32,
    /// The fewest segments per loop. Default: `1`. (Loops whose arcs would otherwise
    /// give two quad edges between the same two vertices get more.)
    pub min_resolution: u32,
    /// Polled between the relaxation's passes; the quad mesh reports its passes to it.
    /// Default: [`Watch::default`], which never stops.
    pub watch: Watch,
}

impl Default for QuadMeshOptions {
    fn default() -> Self {
        QuadMeshOptions {
            global_steps: 20,
            smooth_iterations: 30,
            relax_iterations: 10,
            untangle_sweeps: 200,
            foldover_rounds: 40,
            min_resolution: 1,
            watch: Watch::default(),
        }
    }
}

impl QuadMeshOptions {
    /// No relaxation at all: the grids where the patches' harmonic maps place them
    /// (corners may be inverted). Useful to see what the relaxation does, or when only
    /// the combinatorics and the resolution matter.
    pub fn unrelaxed() -> Self {
        QuadMeshOptions {
            global_steps: 0,
            smooth_iterations: 0,
            relax_iterations: 0,
            untangle_sweeps: 0,
            foldover_rounds: 0,
            ..QuadMeshOptions::default()
        }
    }
}

/// Why no quad mesh could be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QuadMeshError {
    /// The layout is not valid: its patches are not all discs bounded by four arcs.
    #[error("the layout is not valid, so it has no quad mesh")]
    InvalidLayout,
    /// The edge length is not a positive finite number.
    #[error("the edge length must be a positive number, not {0}")]
    EdgeLength(f64),
    /// A patch could not be cut out of the surface as a disc with four sides.
    #[error("patch {patch}: {why}")]
    Patch {
        /// The patch.
        patch: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A patch's harmonic map could not be solved.
    #[error("patch {patch}: the harmonic map failed: {why}")]
    Solve {
        /// The patch.
        patch: usize,
        /// The solver's message.
        why: String,
    },
    /// The quad mesh would need more vertices than fit in 32-bit indices.
    #[error("the quad mesh would have {0} vertices: use a longer edge length")]
    TooLarge(u64),
    /// The watch stopped the quad mesh ([`QuadMeshOptions::watch`]).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// A pure quad mesh whose base complex is the layout.
#[derive(Debug, Clone)]
pub struct QuadMesh {
    /// Vertex positions, each on the layout's surface.
    pub positions: Vec<DVec3>,
    /// The triangle of [`Layout::mesh`](crate::primal::Layout::mesh) each vertex lies on.
    pub anchors: Vec<u32>,
    /// Quads, counter-clockwise seen from outside (as the surface's triangles).
    pub quads: Vec<[u32; 4]>,
    /// The layout patch of each quad.
    pub quad_patch: Vec<u32>,
    /// Number of layout nodes: vertices `0..nodes` are the nodes, in order.
    pub nodes: usize,
    /// Segments per arc of each loop (the resolution n of its strip).
    pub loop_resolution: Vec<u32>,
    /// The target edge length it was made for.
    pub edge_length: f64,
    /// Patches whose cotangent map folded, which were mapped by Tutte's embedding.
    pub tutte_patches: usize,
    /// Relaxation moves refused because they would have made a quad worse than
    /// allowed.
    pub refused_moves: usize,
}

/// Quality numbers of a quad mesh.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QuadQuality {
    /// The smallest scaled Jacobian over all quad corners (sin of the corner angle in
    /// the tangent plane, negative for an inverted corner).
    pub scaled_jacobian_min: f64,
    /// Its mean.
    pub scaled_jacobian_mean: f64,
    /// Mean |corner angle − 90°| over all quad corners, degrees.
    pub corner_angle_deviation_deg_mean: f64,
    /// How many corners are inverted or flat (scaled Jacobian ≤ 0).
    pub inverted_corners: usize,
}

impl QuadMesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }
}
