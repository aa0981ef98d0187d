//! The quad mesh Q′ refined from the layout (paper section 5.4): one resolution per dual
//! loop, each patch an n_a × n_b grid placed by a harmonic map to the unit square, then
//! relaxed on the surface.
//!
//! Each dual loop is one ring of patches, and the arcs crossing it are the sides of that
//! ring's patches that the loop passes through. Giving every arc crossing loop a the same
//! number of segments n_a makes the opposite sides of every patch agree: a patch where
//! loops a and b cross is an n_a × n_b grid, and neighbouring patches share their grid
//! points on the arc between them. There are no T-junctions, by construction, and the
//! quad mesh's irregular vertices are exactly the layout's irregular nodes.
//!
//! Grid points are computed once per arc (at arc-length fractions) and once per node, so
//! that patches share them exactly; inside a patch they come from the inverse of its
//! harmonic map. Every vertex lies on a triangle of the layout's surface (its anchor),
//! and stays on the surface through the relaxation.
//!
//! Figures quoted in this module's comments (inverted corners on elk, botijo, casting)
//! were measured with the edge length √(2A / F) the program used by default before
//! [`default_edge_length`], which gave 0.85 to 1.34 times F quads instead of F / 2.

mod chart;
mod disc;
mod foldover;
mod harmonic;
mod patch;
mod relax;
mod slide;
mod untangle;

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use thiserror::Error;

use crate::field::CrossField;
use crate::mesh::TriMesh;
use crate::primal::{Layout, NO_PATCH};
pub(crate) use foldover::better;
use patch::{EdgeArcs, PatchDisc};
pub use relax::closest_point_near;
use slide::{Slide, Slides};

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
}

/// A pure quad mesh whose base complex is the layout.
#[derive(Debug, Clone)]
pub struct QuadMesh {
    /// Vertex positions, each on the layout's surface.
    pub positions: Vec<DVec3>,
    /// The triangle of [`Layout::mesh`] each vertex lies on.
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

/// The default target edge length: the one at which `layout`'s quad mesh has about half
/// as many quads as the input surface has triangles (`input_faces`), by
/// [`edge_length_for_quads`] with `options.min_resolution`.
///
/// `input_faces` is the input's count, not that of [`Layout::mesh`], which may be a
/// subdivision of it. (An edge length from the area alone, √(2A / F), gave 0.74 to 1.34
/// times F quads instead of F / 2: a loop has one resolution, from its arcs' mean length,
/// so strips of uneven width get more than their area's share.)
pub fn default_edge_length(layout: &Layout, input_faces: usize, options: &QuadMeshOptions) -> f64 {
    edge_length_for_quads(layout, input_faces / 2, options.min_resolution)
}

/// The edge length at which `layout`'s quad mesh has about `quads` quads, with the
/// resolutions [`quad_mesh`] gives it (and `min_resolution`).
///
/// A patch where loops a and b cross has n_a × n_b quads, so the count follows from the
/// loops' resolutions alone, and those from the arcs' lengths: the search costs no
/// embedding. It bisects on the logarithm of the edge length between one that gives at
/// least `quads` and one that gives at most, and returns whichever of the two ends has
/// the count nearer to `quads` (by ratio). The count is a step function of the edge
/// length, so it is met only approximately, and not at all below the fewest quads the
/// layout can have (every loop at `min_resolution`).
pub fn edge_length_for_quads(layout: &Layout, quads: usize, min_resolution: u32) -> f64 {
    let mean = loop_mean_arc_length(layout);
    let count = |l: f64| {
        quad_count(
            layout,
            &resolution_of_means(layout, &mean, l, min_resolution),
        )
    };
    let target = quads.max(1) as f64;
    // A start from the area: quads of side L cover the patches' area with A / L² quads.
    let area: f64 = layout.patches.iter().map(|p| p.area).sum();
    let start = (area / target).sqrt();
    let longest = mean.iter().copied().fold(0.0, f64::max);
    // No area or no arcs to count by: nothing to search.
    if !(start.is_finite() && start > 0.0) {
        return 1.0;
    }
    if longest <= 0.0 {
        return start;
    }
    let (mut lo, mut hi) = (start, start);
    // Every loop is at its fewest segments once the edge length is twice its arcs'
    // length; no coarser edge length changes the count.
    while count(hi) > target && hi < 2.0 * longest {
        hi *= 2.0;
    }
    // Resolutions stop at 2^20 segments, so a length below the shortest loop's arcs'
    // over 2^20 changes nothing either.
    let shortest = mean.iter().copied().fold(f64::INFINITY, f64::min);
    while count(lo) < target && lo > shortest / f64::from(1u32 << 20) {
        lo /= 2.0;
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if mid <= lo || mid >= hi {
            break;
        }
        if count(mid) >= target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let off = |l: f64| (count(l) / target).ln().abs();
    if off(lo) <= off(hi) { lo } else { hi }
}

/// Builds the quad mesh of a valid layout with quads of about `edge_length`.
pub fn quad_mesh(
    layout: &Layout,
    edge_length: f64,
    options: &QuadMeshOptions,
) -> Result<QuadMesh, QuadMeshError> {
    if !layout.checks.valid {
        return Err(QuadMeshError::InvalidLayout);
    }
    if !(edge_length.is_finite() && edge_length > 0.0) {
        return Err(QuadMeshError::EdgeLength(edge_length));
    }
    let mesh = &layout.mesh;
    let edge_arcs = EdgeArcs::new(layout);
    let mut patch_faces: Vec<Vec<u32>> = vec![Vec::new(); layout.patches.len()];
    for (f, &p) in layout.face_patch.iter().enumerate() {
        if p != NO_PATCH {
            patch_faces[p as usize].push(f as u32);
        }
    }
    let discs: Vec<PatchDisc> = (0..layout.patches.len())
        .into_par_iter()
        .map(|p| PatchDisc::new(layout, &edge_arcs, p as u32, &patch_faces[p]))
        .collect::<Result<_, _>>()?;
    let resolution = loop_resolution(layout, edge_length, options.min_resolution);
    // Vertices: the nodes, then the inner points of every arc, then of every patch.
    let arc_n = |a: usize| resolution[layout.arcs[a].loop_id as usize] as usize;
    let mut arc_base = Vec::with_capacity(layout.arcs.len());
    let mut count = layout.nodes.len() as u64;
    for a in 0..layout.arcs.len() {
        arc_base.push(count);
        count += arc_n(a) as u64 - 1;
    }
    let mut patch_base = Vec::with_capacity(discs.len());
    for d in &discs {
        patch_base.push(count);
        let (nu, nv) = (arc_n(d.side_arc[0] as usize), arc_n(d.side_arc[1] as usize));
        count += ((nu - 1) * (nv - 1)) as u64;
    }
    if count > u64::from(u32::MAX / 2) {
        return Err(QuadMeshError::TooLarge(count));
    }
    let mut positions = Vec::with_capacity(count as usize);
    let mut anchors = Vec::with_capacity(count as usize);
    // Nodes at corners of the feature curves stay put, nodes and arc points on a curve
    // slide along it.
    let features = &layout.features;
    let arc_paths: Vec<&[u32]> = layout.arcs.iter().map(|a| a.path.as_slice()).collect();
    let mut slides = Slides::free(count as usize, mesh, features, &arc_paths);
    let mut curve_of = vec![u32::MAX; mesh.n_vertices()];
    let mut corner = vec![false; mesh.n_vertices()];
    for &c in features.corners() {
        corner[c as usize] = true;
    }
    for (k, c) in features.curves().iter().enumerate() {
        for &v in &c.vertices {
            curve_of[v as usize] = k as u32;
        }
    }
    let mut curve_slide: Vec<Option<Slide>> = vec![None; features.curves().len()];
    for node in &layout.nodes {
        let v = node.vertex as usize;
        if corner[v] {
            slides.set(positions.len(), Slide::Fixed);
        } else if curve_of[v] != u32::MAX {
            let k = curve_of[v] as usize;
            let slide = *curve_slide[k].get_or_insert_with(|| {
                let c = &features.curves()[k];
                let mut line = c.vertices.clone();
                if c.closed {
                    line.push(c.vertices[0]);
                }
                slides.line(mesh, &line)
            });
            slides.set(positions.len(), slide);
        }
        positions.push(mesh.position(node.vertex));
        anchors.push(mesh.face(mesh.vertex_halfedge(node.vertex)));
    }
    let on_feature = |a: u32, b: u32| {
        mesh.halfedge_between(a, b)
            .is_some_and(|h| features.is_feature_edge(mesh.edge(h)))
    };
    for (a, arc) in layout.arcs.iter().enumerate() {
        let path = &arc.path;
        // The runs of feature edges along the arc, each one polyline.
        let mut run_of: Vec<Option<Slide>> = vec![None; path.len().saturating_sub(1)];
        let mut i = 0;
        while i + 1 < path.len() {
            if !on_feature(path[i], path[i + 1]) {
                i += 1;
                continue;
            }
            let start = i;
            while i + 1 < path.len() && on_feature(path[i], path[i + 1]) {
                i += 1;
            }
            let slide = slides.line(mesh, &path[start..=i]);
            for r in &mut run_of[start..i] {
                *r = Some(slide);
            }
        }
        for (p, f, segment) in arc_points(mesh, path, arc_n(a)) {
            if let Some(Some(slide)) = run_of.get(segment) {
                slides.set(positions.len(), *slide);
            }
            positions.push(p);
            anchors.push(f);
        }
    }
    let maps: Vec<_> = discs
        .par_iter()
        .enumerate()
        .map(|(p, d)| d.map_to_square(mesh, p as u32))
        .collect::<Result<_, _>>()?;
    let tutte_patches = maps.iter().filter(|m| m.folded).count();
    let inner: Vec<Vec<(DVec3, u32)>> = discs
        .par_iter()
        .zip(&maps)
        .map(|(d, map)| {
            let (nu, nv) = (arc_n(d.side_arc[0] as usize), arc_n(d.side_arc[1] as usize));
            let mut out = Vec::with_capacity((nu - 1) * (nv - 1));
            for j in 1..nv {
                for i in 1..nu {
                    out.push(map.locate(DVec2::new(i as f64 / nu as f64, j as f64 / nv as f64)));
                }
            }
            out
        })
        .collect();
    for pts in inner {
        for (p, f) in pts {
            positions.push(p);
            anchors.push(f);
        }
    }
    // The quads of every patch, from its grid of vertex ids.
    let mut quads = Vec::new();
    let mut quad_patch = Vec::new();
    for (p, d) in discs.iter().enumerate() {
        let grid = patch_grid(layout, d, p, &arc_base, patch_base[p], &arc_n)?;
        let (nu, nv) = (grid.nu, grid.nv);
        for j in 0..nv {
            for i in 0..nu {
                quads.push([
                    grid.at(i, j),
                    grid.at(i + 1, j),
                    grid.at(i + 1, j + 1),
                    grid.at(i, j + 1),
                ]);
                quad_patch.push(p as u32);
            }
        }
    }
    let mut quad = QuadMesh {
        positions,
        anchors,
        quads,
        quad_patch,
        nodes: layout.nodes.len(),
        loop_resolution: resolution,
        edge_length,
        tutte_patches,
        refused_moves: 0,
    };
    relax::relax(&mut quad, mesh, &slides, options);
    Ok(quad)
}

/// The quads of a quad mesh of `layout` whose loops have resolutions `n`: n_a × n_b per
/// patch (as a float: at the finest resolutions it would not fit an integer).
fn quad_count(layout: &Layout, n: &[u32]) -> f64 {
    let n_of = |a: u32| f64::from(n[layout.arcs[a as usize].loop_id as usize]);
    layout
        .patches
        .iter()
        .map(|p| n_of(p.arcs[0]) * n_of(p.arcs[1]))
        .sum()
}

/// The mean length of the arcs crossing each loop, on the layout's surface.
fn loop_mean_arc_length(layout: &Layout) -> Vec<f64> {
    let n_loops = layout
        .arcs
        .iter()
        .map(|a| a.loop_id as usize + 1)
        .max()
        .unwrap_or(0);
    let mut length = vec![0.0f64; n_loops];
    let mut arcs = vec![0usize; n_loops];
    for arc in &layout.arcs {
        let len: f64 = arc
            .path
            .windows(2)
            .map(|w| {
                layout
                    .mesh
                    .position(w[0])
                    .distance(layout.mesh.position(w[1]))
            })
            .sum();
        length[arc.loop_id as usize] += len;
        arcs[arc.loop_id as usize] += 1;
    }
    for (l, a) in length.iter_mut().zip(arcs) {
        *l /= a.max(1) as f64;
    }
    length
}

/// The segments per arc of every loop: the mean length of the arcs crossing it over the
/// edge length, rounded, at least `min`; raised where two quad edges would join the same
/// two vertices (to 3 for an arc from a node to itself, to 2 for arcs of one segment
/// between the same two nodes).
fn loop_resolution(layout: &Layout, edge_length: f64, min: u32) -> Vec<u32> {
    resolution_of_means(layout, &loop_mean_arc_length(layout), edge_length, min)
}

/// [`loop_resolution`] from the loops' mean arc lengths.
fn resolution_of_means(layout: &Layout, mean: &[f64], edge_length: f64, min: u32) -> Vec<u32> {
    let mut n: Vec<u32> = mean
        .iter()
        .map(|&mean| {
            ((mean / edge_length).round().min(f64::from(1u32 << 20)) as u32).max(min.max(1))
        })
        .collect();
    // An arc from a node back to itself needs 3 segments (with 2, its two edges would
    // join the same two vertices); arcs of 1 segment between the same two nodes would be
    // one edge twice, so they get 2.
    for arc in &layout.arcs {
        if arc.nodes[0] == arc.nodes[1] {
            let l = arc.loop_id as usize;
            n[l] = n[l].max(3);
        }
    }
    loop {
        let mut seen = std::collections::HashMap::new();
        let mut raise = Vec::new();
        for (a, arc) in layout.arcs.iter().enumerate() {
            if n[arc.loop_id as usize] != 1 {
                continue;
            }
            let [x, y] = arc.nodes;
            if let Some(b) = seen.insert((x.min(y), x.max(y)), a) {
                raise.push(arc.loop_id);
                raise.push(layout.arcs[b].loop_id);
            }
        }
        if raise.is_empty() {
            return n;
        }
        for l in raise {
            n[l as usize] = 2;
        }
    }
}

/// The `n − 1` points splitting an edge path into `n` pieces of equal length, each with a
/// triangle beside the edge it lies on and that edge's index along the path.
fn arc_points(mesh: &TriMesh, path: &[u32], n: usize) -> Vec<(DVec3, u32, usize)> {
    let pos = |v: u32| mesh.position(v);
    let mut cum = vec![0.0];
    for w in path.windows(2) {
        cum.push(cum[cum.len() - 1] + pos(w[0]).distance(pos(w[1])));
    }
    let total = cum[cum.len() - 1];
    let mut out = Vec::with_capacity(n.saturating_sub(1));
    let mut i = 0;
    for k in 1..n {
        let target = total * k as f64 / n as f64;
        while i + 2 < cum.len() && cum[i + 1] < target {
            i += 1;
        }
        let (a, b) = (path[i], path[(i + 1).min(path.len() - 1)]);
        let span = cum[i + 1] - cum[i];
        let t = if span > 0.0 {
            ((target - cum[i]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let face = mesh
            .halfedge_between(a, b)
            .map_or_else(|| mesh.face(mesh.vertex_halfedge(a)), |h| mesh.face(h));
        out.push((pos(a).lerp(pos(b), t), face, i));
    }
    out
}

/// The vertex ids of one patch's (nu + 1) × (nv + 1) grid.
struct PatchGrid {
    nu: usize,
    nv: usize,
    ids: Vec<u32>,
}

impl PatchGrid {
    fn at(&self, i: usize, j: usize) -> u32 {
        self.ids[j * (self.nu + 1) + i]
    }
}

fn patch_grid(
    layout: &Layout,
    d: &PatchDisc,
    p: usize,
    arc_base: &[u64],
    base: u64,
    arc_n: &dyn Fn(usize) -> usize,
) -> Result<PatchGrid, QuadMeshError> {
    let fail = |why: &str| QuadMeshError::Patch {
        patch: p,
        why: why.to_string(),
    };
    let (nu, nv) = (arc_n(d.side_arc[0] as usize), arc_n(d.side_arc[1] as usize));
    if arc_n(d.side_arc[2] as usize) != nu || arc_n(d.side_arc[3] as usize) != nv {
        return Err(fail("its opposite sides cross different loops"));
    }
    let mut ids = vec![u32::MAX; (nu + 1) * (nv + 1)];
    let idx = |i: usize, j: usize| j * (nu + 1) + i;
    // Walk each side from its start corner: the node, the arc's inner points, the node.
    for s in 0..4 {
        let a = d.side_arc[s] as usize;
        let arc = &layout.arcs[a];
        let n = arc_n(a);
        let (start, end) = if d.side_forward[s] {
            (arc.nodes[0], arc.nodes[1])
        } else {
            (arc.nodes[1], arc.nodes[0])
        };
        for k in 0..=n {
            let id = if k == 0 {
                start
            } else if k == n {
                end
            } else {
                let inner = if d.side_forward[s] { k - 1 } else { n - 1 - k };
                (arc_base[a] + inner as u64) as u32
            };
            let at = match s {
                0 => idx(k, 0),
                1 => idx(nu, k),
                2 => idx(nu - k, nv),
                _ => idx(0, nv - k),
            };
            if ids[at] != u32::MAX && ids[at] != id {
                return Err(fail("its sides do not meet at its corners"));
            }
            ids[at] = id;
        }
    }
    for j in 1..nv {
        for i in 1..nu {
            ids[idx(i, j)] = (base + ((j - 1) * (nu - 1) + (i - 1)) as u64) as u32;
        }
    }
    Ok(PatchGrid { nu, nv, ids })
}

impl QuadMesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// The scaled Jacobians and corner angles of all quads (see [`QuadMesh::corners`]).
    pub fn quality(&self, surface: &TriMesh) -> QuadQuality {
        let mut min = f64::INFINITY;
        let (mut sum, mut angle_sum, mut count) = (0.0, 0.0, 0usize);
        let mut inverted = 0;
        for k in 0..self.quads.len() {
            for (jac, angle) in self.corners(surface, k) {
                min = min.min(jac);
                inverted += usize::from(jac <= 0.0);
                sum += jac;
                angle_sum += (angle - 90.0).abs();
                count += 1;
            }
        }
        if count == 0 {
            return QuadQuality::default();
        }
        QuadQuality {
            scaled_jacobian_min: min,
            scaled_jacobian_mean: sum / count as f64,
            corner_angle_deviation_deg_mean: angle_sum / count as f64,
            inverted_corners: inverted,
        }
    }

    /// The scaled Jacobian and angle (degrees) of each corner of quad `k`: measured in
    /// the plane normal to the cross product of its diagonals, and negative if that
    /// normal points against the surface (`surface`, the layout's mesh, at the quad's
    /// corners' anchor triangles).
    pub fn corners(&self, surface: &TriMesh, k: usize) -> [(f64, f64); 4] {
        let normal = self.anchor_normal_sum(surface, k);
        quad_corners(self.quads[k].map(|v| self.positions[v as usize]), normal)
    }

    /// The scaled Jacobians of quad `k`'s corners, as [`QuadMesh::corners`] has them,
    /// without the angles.
    pub(super) fn jacobians(&self, surface: &TriMesh, k: usize) -> [f64; 4] {
        let normal = self.anchor_normal_sum(surface, k);
        corner_measures(
            self.quads[k].map(|v| self.positions[v as usize]),
            normal,
            false,
        )
        .map(|c| c.0)
    }

    /// The sum of the unit normals of quad `k`'s corners' anchor triangles: which way
    /// the surface faces there.
    pub(super) fn anchor_normal_sum(&self, surface: &TriMesh, k: usize) -> DVec3 {
        self.quads[k]
            .iter()
            .map(|&v| {
                surface
                    .face_area_vector(self.anchors[v as usize])
                    .normalize_or_zero()
            })
            .sum()
    }

    /// The layout's two fidelity measures on the quad mesh: the length-weighted mean
    /// angle between the quad edges along layout arcs and the nearest field direction,
    /// and the mean |corner angle − ideal| of the patch corners at the nodes (90°, or
    /// 360°/valence at irregular ones), both in degrees.
    ///
    /// `field` is the field on the surface the layout was refined from
    /// ([`Layout::face_parent`] maps into its faces).
    pub fn layout_fidelity(&self, layout: &Layout, field: &CrossField) -> (f64, f64) {
        let surface = &layout.mesh;
        // Edges along arcs: those between quads of different patches.
        let mut edge_quads: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::new();
        let (mut dev, mut length) = (0.0, 0.0);
        for (k, q) in self.quads.iter().enumerate() {
            for i in 0..4 {
                let (a, b) = (q[i], q[(i + 1) % 4]);
                let key = (a.min(b), a.max(b));
                match edge_quads.remove(&key) {
                    Some(other) if self.quad_patch[other as usize] != self.quad_patch[k] => {
                        let d = self.positions[b as usize] - self.positions[a as usize];
                        let ends = [a, b].map(|v| self.anchors[v as usize]);
                        let (s, n) = segment_deviation(layout, field, d, ends);
                        if n > 0.0 {
                            let l = d.length();
                            dev += l * s / n;
                            length += l;
                        }
                    }
                    Some(_) => {}
                    None => {
                        edge_quads.insert(key, k as u32);
                    }
                }
            }
        }
        let arc_dev = if length > 0.0 {
            (dev / length).to_degrees()
        } else {
            0.0
        };
        let (mut total, mut count) = (0.0, 0usize);
        for (k, q) in self.quads.iter().enumerate() {
            let corners = self.corners(surface, k);
            for i in 0..4 {
                let v = q[i] as usize;
                if v >= self.nodes {
                    continue;
                }
                let valence = layout.nodes[v].valence;
                let ideal = if valence == 4 || valence == 0 {
                    90.0
                } else {
                    360.0 / f64::from(valence)
                };
                let (_, angle) = corners[i];
                total += (angle - ideal).abs();
                count += 1;
            }
        }
        let corner_dev = if count > 0 { total / count as f64 } else { 0.0 };
        (arc_dev, corner_dev)
    }
}

/// The angle (radians) between segment `d` and the nearest field direction, measured in
/// the tangent planes of its ends' triangles `ends` (on [`Layout::mesh`], whose parents
/// carry `field`): the sum of the measures and their count (0 where `d` is normal to
/// both), for the caller to average.
pub(crate) fn segment_deviation(
    layout: &Layout,
    field: &CrossField,
    d: DVec3,
    ends: [u32; 2],
) -> (f64, f64) {
    let mut s = 0.0;
    let mut n = 0.0;
    for face in ends {
        let f = layout.face_parent[face as usize];
        let normal = field.mesh().face_normal(f);
        let t = d - normal * normal.dot(d);
        if t.length_squared() > 0.0 {
            s += field.deviation(f, t);
            n += 1.0;
        }
    }
    (s, n)
}

/// The scaled Jacobians of the four corners of a quad and their angles (degrees), in
/// the plane normal to the quad's diagonals' cross product (the usual normal of a
/// non-planar quad, which for a quad bent over a crease lies between its two halves).
/// The quad counts as inverted, all its Jacobians negated, when that normal points
/// against `surface_normal`, the surface's normal at its corners.
pub(super) fn quad_corners(p: [DVec3; 4], surface_normal: DVec3) -> [(f64, f64); 4] {
    corner_measures(p, surface_normal, true)
}

/// [`quad_corners`], with the angles only if `angles` (else 0): the untangling counts
/// inverted corners often and needs no angle.
fn corner_measures(p: [DVec3; 4], surface_normal: DVec3, angles: bool) -> [(f64, f64); 4] {
    let n = (p[2] - p[0]).cross(p[3] - p[1]);
    let len = n.length();
    if len <= 0.0 || !len.is_finite() {
        return [(-1.0, 0.0); 4];
    }
    let n = n / len;
    let sign = if n.dot(surface_normal) < 0.0 {
        -1.0
    } else {
        1.0
    };
    std::array::from_fn(|i| {
        let (a, b) = (p[(i + 1) % 4] - p[i], p[(i + 3) % 4] - p[i]);
        let (a, b) = (a - n * n.dot(a), b - n * n.dot(b));
        let (la, lb) = (a.length(), b.length());
        if la <= 0.0 || lb <= 0.0 {
            return (-1.0, 0.0);
        }
        let jac = a.cross(b).dot(n) / (la * lb);
        if !angles {
            return (sign * jac, 0.0);
        }
        let angle = jac.atan2(a.dot(b) / (la * lb)).to_degrees();
        let angle = if angle < 0.0 { angle + 360.0 } else { angle };
        (sign * jac, angle)
    })
}

/// The n × n grid of points `lift(i, j)`, each cell split into two triangles along
/// its diagonal from (i, j) to (i + 1, j + 1): vertex (i, j) is `j · (n + 1) + i`, and
/// cell (i, j)'s triangles are `2 (j · n + i)` and the one after. For tests.
#[cfg(test)]
pub(super) fn grid_surface(n: u32, mut lift: impl FnMut(u32, u32) -> DVec3) -> TriMesh {
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut points = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            points.push(lift(i, j));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    TriMesh::new(points, triangles).expect("a valid grid")
}

#[cfg(test)]
impl QuadMesh {
    /// The quads `quads` at `positions`, anchored on `anchors`, all in patch 0 and with
    /// no nodes, for tests.
    pub(super) fn bare(positions: Vec<DVec3>, anchors: Vec<u32>, quads: Vec<[u32; 4]>) -> Self {
        QuadMesh {
            positions,
            anchors,
            quad_patch: vec![0; quads.len()],
            quads,
            nodes: 0,
            loop_resolution: Vec::new(),
            edge_length: 1.0,
            tutte_patches: 0,
            refused_moves: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The relaxation reads corners through [`QuadMesh::jacobians`] where it needs no
    /// angle, and must see exactly what [`QuadMesh::corners`] reports: the same bits on
    /// random quads, folded, bent and degenerate ones among them.
    #[test]
    fn jacobians_are_the_corners_scaled_jacobians_bit_for_bit() {
        let mut rng = crate::test_rng::Lcg(0x2545f4914f6cdd1d);
        let mut unit = || rng.unit();
        // A bumpy grid of triangles to anchor the quads on.
        let surface = grid_surface(6, |i, j| {
            DVec3::new(f64::from(i), f64::from(j), unit() - 0.5)
        });
        let nf = surface.n_faces() as f64;
        let mut positions = Vec::new();
        let mut anchors = Vec::new();
        let mut quads = Vec::new();
        for k in 0..500u32 {
            for c in 0..4 {
                let p = DVec3::new(unit() * 6.0, unit() * 6.0, unit() - 0.5);
                // Some quads with two corners at one point, to reach the degenerate case.
                let p = if k % 25 == 0 && c == 3 {
                    positions[positions.len() - 1]
                } else {
                    p
                };
                positions.push(p);
                anchors.push(((unit() * nf) as u32).min(nf as u32 - 1));
            }
            quads.push([4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3]);
        }
        let quad = QuadMesh::bare(positions, anchors, quads);
        let (mut inverted, mut open) = (0, 0);
        for k in 0..quad.quads.len() {
            let fast = quad.jacobians(&surface, k);
            let full = quad.corners(&surface, k);
            for i in 0..4 {
                assert_eq!(
                    fast[i].to_bits(),
                    full[i].0.to_bits(),
                    "quad {k} corner {i}"
                );
                if fast[i] <= 0.0 {
                    inverted += 1;
                } else {
                    open += 1;
                }
            }
        }
        assert!(
            inverted > 100 && open > 100,
            "{inverted} inverted, {open} open"
        );
    }

    /// The quads of `layout`'s mesh at edge length `l`, counted the slow way: the
    /// resolutions from scratch at every call.
    fn quads_at(layout: &Layout, l: f64) -> f64 {
        quad_count(layout, &loop_resolution(layout, l, 1))
    }

    /// The bisection finds an edge length whose count is as near the target as any on a
    /// dense scan of edge lengths over six decades, and the quad mesh made at it has
    /// that count.
    #[test]
    fn edge_length_for_quads_is_as_good_as_a_scan() {
        use crate::field::{FieldOptions, cross_field};
        use crate::mesh::shapes;
        use crate::pipeline::{PipelineOptions, loops_and_layout};
        let meshes = [
            shapes::rounded_box(DVec3::new(1.0, 1.5, 2.0), 0.25, 8),
            shapes::torus(1.0, 0.4, 48, 16),
            shapes::demo(),
        ];
        let bare = QuadMeshOptions::unrelaxed();
        for mesh in meshes {
            let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
            let run = loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap();
            let layout = &run.layout;
            let scale = (mesh.area() / 1000.0).sqrt();
            let scan: Vec<f64> = (0..=3000)
                .map(|k| {
                    quads_at(
                        layout,
                        scale * 10f64.powf(-3.0 + 6.0 * f64::from(k) / 3000.0),
                    )
                })
                .collect();
            for target in [0, 1, 7, 60, 500, 3000, 40_000] {
                let l = edge_length_for_quads(layout, target, 1);
                assert!(l.is_finite() && l > 0.0, "{target}: {l}");
                let t = target.max(1) as f64;
                let off = |count: f64| (count / t).ln().abs();
                let found = off(quads_at(layout, l));
                let best = scan.iter().map(|&c| off(c)).fold(f64::INFINITY, f64::min);
                assert!(
                    found <= best + 1e-12,
                    "target {target}: {} quads at {l}, a scan finds {best}",
                    quads_at(layout, l)
                );
            }
            let l = default_edge_length(layout, mesh.n_faces(), &bare);
            let quads = quad_mesh(layout, l, &bare).unwrap();
            assert_eq!(quads.quads.len() as f64, quads_at(layout, l));
            let half = mesh.n_faces() as f64 / 2.0;
            let got = quads.quads.len() as f64;
            assert!(
                (got / half - 1.0).abs() < 0.15,
                "{got} quads for {} triangles",
                mesh.n_faces()
            );
        }
    }
}
