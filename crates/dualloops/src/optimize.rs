//! The optimized layout (paper section 5.4): the layout's geometry read off the quad
//! mesh Q′ refined from it.
//!
//! The primal arcs of [`build_layout`](crate::primal::build_layout) are paths along the
//! surface's edges: a starting point. The paper improves the geometry by
//! parameterizing a refined quad mesh and letting its relaxation move the nodes and
//! straighten the arcs. Our quad mesh does that work ([`quad_mesh`]): its base complex is
//! the layout, so the optimized layout is read off it.
//!
//! - **Nodes**: the quad mesh's first vertices, where the relaxation left them.
//! - **Arcs**: the quad mesh's vertices along each arc, node to node: points on the
//!   surface, not on its edges.
//! - **Patches**: every triangle of [`Layout::mesh`] takes the patch of the quad-mesh
//!   points nearest it over the surface (a multi-source Dijkstra over the triangles from
//!   points sampled inside every quad), so the triangles' patches follow the optimized
//!   arcs to within about a triangle.
//!
//! The combinatorics are the layout's: node `i`, arc `a` and patch `p` are those of the
//! [`Layout`], only their geometry differs.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::DVec3;
use rayon::prelude::*;
use thiserror::Error;

use crate::field::CrossField;
use crate::mesh::TriMesh;
use crate::ord_f64::OrdF64;
use crate::primal::Layout;
use crate::quadmesh::segment_deviation;
use crate::quadmesh::{
    QuadMesh, QuadMeshError, QuadMeshOptions, closest_point_near, edge_length_for_quads, quad_mesh,
};
use crate::report::{LayoutFidelity, turning_deg_mean};

/// Options of [`optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// The quad mesh's target edge length. Default: `None`, the one that gives
    /// [`OptimizeOptions::quads_per_triangle`] quads per input triangle.
    pub edge_length: Option<f64>,
    /// Without an edge length, the quad mesh has about this many quads per input
    /// triangle. The layout's geometry needs less than a final quad mesh: its arcs are
    /// smoothed between the quad mesh's points and its patches labelled from points
    /// sampled inside the quads, and fewer quads take less time to relax. Default:
    /// `0.25`, half the quads of the default `--quad-mesh`.
    pub quads_per_triangle: f64,
    /// The quad mesh's options. Default: [`QuadMeshOptions::default`].
    pub quad_mesh: QuadMeshOptions,
    /// Most points sampled per quad side for the triangles' patches (the samples of a
    /// quad are a grid of up to this many squared). Default: `4`.
    pub max_samples_per_side: u32,
    /// The arcs are written with points between the quad mesh's, on a smooth curve
    /// through them moved onto the surface, so that no polyline vertex turns by more
    /// than about this angle in degrees where the quad mesh's turns by up to
    /// [`OptimizeOptions::max_points_per_segment`] times it. Default: `2.5`.
    pub turning_deg: f64,
    /// Most pieces a segment of an arc between two quad-mesh points is split into.
    /// Default: `8`.
    pub max_points_per_segment: u32,
}

impl OptimizeOptions {
    /// The quad mesh's edge length for `layout`, whose input surface has `input_faces`
    /// triangles.
    pub fn edge_length_for(&self, layout: &Layout, input_faces: usize) -> f64 {
        self.edge_length.unwrap_or_else(|| {
            let quads = (input_faces as f64 * self.quads_per_triangle.max(0.0)).round();
            edge_length_for_quads(layout, quads as usize, self.quad_mesh.min_resolution)
        })
    }
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        Self {
            edge_length: None,
            quads_per_triangle: 0.25,
            quad_mesh: QuadMeshOptions::default(),
            max_samples_per_side: 4,
            turning_deg: 2.5,
            max_points_per_segment: 8,
        }
    }
}

/// Why the layout could not be optimized.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimizeError {
    /// The quad mesh could not be made.
    #[error("the quad mesh could not be made: {0}")]
    QuadMesh(#[from] QuadMeshError),
    /// The quad mesh's relaxation left inverted corners, so its arcs may cross.
    #[error("the quad mesh has {0} inverted corners, so its arcs may cross")]
    Folded(usize),
    /// The quad mesh does not match the layout (its vertices are not the layout's nodes
    /// and arc points).
    #[error("the quad mesh does not match the layout: {0}")]
    Mismatch(&'static str),
}

/// The fidelity measures of the layout's initial embedding (arcs along surface edges).
pub fn initial_fidelity(layout: &Layout) -> LayoutFidelity {
    let mesh = &layout.mesh;
    let polylines: Vec<Vec<DVec3>> = layout
        .arcs
        .iter()
        .map(|a| a.path.iter().map(|&v| mesh.position(v)).collect())
        .collect();
    LayoutFidelity {
        arc_field_deviation_deg_mean: layout.arc_field_deviation_deg_mean,
        corner_angle_deviation_deg_mean: layout.corner_angle_deviation_deg_mean,
        arc_turning_deg_mean: turning_deg_mean(polylines.iter().map(Vec::as_slice)),
    }
}

/// The optimized geometry of a [`Layout`], with its combinatorics.
#[derive(Debug, Clone)]
pub struct OptimizedLayout {
    /// Where each node of [`Layout::nodes`] lies, on the surface.
    pub nodes: Vec<DVec3>,
    /// Each arc of [`Layout::arcs`] as a polyline on the surface, from its first node
    /// to its second.
    pub arcs: Vec<Vec<DVec3>>,
    /// The patch of every triangle of [`Layout::mesh`].
    pub face_patch: Vec<u32>,
    /// Its fidelity measures.
    pub fidelity: LayoutFidelity,
}

impl OptimizedLayout {
    /// The optimized layout read off `quads`, a quad mesh made by [`quad_mesh`] from
    /// `layout`; `field` is the field the layout was refined from (see
    /// [`QuadMesh::layout_fidelity`]).
    pub fn from_quad_mesh(
        layout: &Layout,
        quads: &QuadMesh,
        field: &CrossField,
        options: &OptimizeOptions,
    ) -> Result<Self, OptimizeError> {
        if quads.nodes != layout.nodes.len() {
            return Err(OptimizeError::Mismatch(
                "its node count is not the layout's",
            ));
        }
        let resolution = |a: usize| -> Option<usize> {
            let l = layout.arcs[a].loop_id as usize;
            quads.loop_resolution.get(l).map(|&n| n as usize)
        };
        // The quad mesh numbers the nodes, then every arc's inner points in order.
        let mut arcs = Vec::with_capacity(layout.arcs.len());
        let mut anchors = Vec::with_capacity(layout.arcs.len());
        let mut next = quads.nodes;
        for (a, arc) in layout.arcs.iter().enumerate() {
            let n = resolution(a).ok_or(OptimizeError::Mismatch("an arc has no resolution"))?;
            let inner = n.saturating_sub(1);
            if next + inner > quads.positions.len() {
                return Err(OptimizeError::Mismatch("it has too few vertices"));
            }
            let ids = std::iter::once(arc.nodes[0] as usize)
                .chain(next..next + inner)
                .chain(std::iter::once(arc.nodes[1] as usize));
            let (line, anchor): (Vec<DVec3>, Vec<u32>) =
                ids.map(|v| (quads.positions[v], quads.anchors[v])).unzip();
            next += inner;
            arcs.push(line);
            anchors.push(anchor);
        }
        let face_patch = label_faces(layout, quads, options.max_samples_per_side);
        let (arcs, anchors): (Vec<_>, Vec<_>) = arcs
            .iter()
            .zip(&anchors)
            .map(|(line, anchor)| smooth_polyline(&layout.mesh, line, anchor, options))
            .unzip();
        let (_, corner_dev) = quads.layout_fidelity(layout, field);
        let fidelity = LayoutFidelity {
            arc_field_deviation_deg_mean: field_deviation(layout, field, &arcs, &anchors),
            corner_angle_deviation_deg_mean: corner_dev,
            arc_turning_deg_mean: turning_deg_mean(arcs.iter().map(Vec::as_slice)),
        };
        Ok(Self {
            nodes: quads.positions[..quads.nodes].to_vec(),
            arcs,
            face_patch,
            fidelity,
        })
    }
}

/// Optimizes a valid layout: builds its quad mesh with `options` and reads the
/// optimized layout off it. Returns the quad mesh too, for a caller that also wants it
/// at this edge length.
///
/// `input_faces` is the input surface's triangle count (for the default edge length);
/// `field` the field the layout was refined from.
pub fn optimize(
    layout: &Layout,
    field: &CrossField,
    input_faces: usize,
    options: &OptimizeOptions,
) -> Result<(OptimizedLayout, QuadMesh), OptimizeError> {
    let edge = options.edge_length_for(layout, input_faces);
    let quads = quad_mesh(layout, edge, &options.quad_mesh)?;
    optimized_of(layout, quads, field, options)
}

/// The optimized layout of `quads` (see [`optimize`]), refused when its corners fold.
pub fn optimized_of(
    layout: &Layout,
    quads: QuadMesh,
    field: &CrossField,
    options: &OptimizeOptions,
) -> Result<(OptimizedLayout, QuadMesh), OptimizeError> {
    let inverted = quads.quality(&layout.mesh).inverted_corners;
    if inverted > 0 {
        return Err(OptimizeError::Folded(inverted));
    }
    let optimized = OptimizedLayout::from_quad_mesh(layout, &quads, field, options)?;
    Ok((optimized, quads))
}

/// The patch of every triangle of `layout.mesh`: that of the point sampled in the quads
/// nearest its centroid.
///
/// Each quad is sampled on a grid fine enough that neighbouring samples are about a
/// triangle apart (at most `max_per_side` a side), each sample the bilinear point moved
/// onto the surface near its nearest corner's triangle. The nearest samples spread
/// over the triangles from the ones they lie on, as a front ordered by the distance from
/// each triangle's centroid to the sample it got (not by path length over the
/// centroids, which overestimates across a zigzag and would let the labels stray up to
/// several triangles from the bisector between two patches' samples, the arc).
fn label_faces(layout: &Layout, quads: &QuadMesh, max_per_side: u32) -> Vec<u32> {
    let mesh = &layout.mesh;
    let n_faces = mesh.n_faces();
    let triangle_edge = mesh.mean_edge_length().max(f64::MIN_POSITIVE);
    let samples: Vec<(u32, DVec3, u32)> = quads
        .quads
        .par_iter()
        .zip(&quads.quad_patch)
        .flat_map_iter(|(q, &patch)| {
            let p = q.map(|v| quads.positions[v as usize]);
            let anchor = q.map(|v| quads.anchors[v as usize]);
            let side = (p[0].distance(p[1]) + p[1].distance(p[2]))
                .max(p[2].distance(p[3]) + p[3].distance(p[0]))
                * 0.5;
            let m = ((side / triangle_edge).ceil() as u32).clamp(1, max_per_side.max(1));
            (0..m * m).map(move |k| {
                let (s, t) = (
                    (f64::from(k % m) + 0.5) / f64::from(m),
                    (f64::from(k / m) + 0.5) / f64::from(m),
                );
                let point = p[0].lerp(p[1], s).lerp(p[3].lerp(p[2], s), t);
                // The corner nearest in the quad's own coordinates.
                let corner = match (s < 0.5, t < 0.5) {
                    (true, true) => 0,
                    (false, true) => 1,
                    (false, false) => 2,
                    (true, false) => 3,
                };
                let (on, face) = closest_point_near(mesh, anchor[corner], point);
                (face, on, patch)
            })
        })
        .collect();
    let centroid: Vec<DVec3> = (0..n_faces as u32).map(|f| mesh.face_centroid(f)).collect();
    let mut front = Front {
        dist: vec![f64::INFINITY; n_faces],
        label: vec![u32::MAX; n_faces],
        site: vec![DVec3::ZERO; n_faces],
        centroid,
    };
    for &(f, point, patch) in &samples {
        front.offer(f as usize, point, patch);
    }
    let mut heap: BinaryHeap<Reverse<(OrdF64, u32)>> = (0..n_faces)
        .filter(|&f| front.label[f] != u32::MAX)
        .map(|f| Reverse((OrdF64(front.dist[f]), f as u32)))
        .collect();
    while let Some(Reverse((OrdF64(d), f))) = heap.pop() {
        let f = f as usize;
        if d != front.dist[f] {
            continue;
        }
        let (point, patch) = (front.site[f], front.label[f]);
        for g in mesh.face_neighbours(f as u32) {
            let g = g as usize;
            if front.offer(g, point, patch) {
                heap.push(Reverse((OrdF64(front.dist[g]), g as u32)));
            }
        }
    }
    front.label
}

/// The front of [`label_faces`]: per triangle, the sample nearest its centroid so far,
/// that sample's patch and its distance.
struct Front {
    dist: Vec<f64>,
    label: Vec<u32>,
    site: Vec<DVec3>,
    centroid: Vec<DVec3>,
}

impl Front {
    /// Offers triangle `f` the sample at `point` of `patch`; whether it took it.
    fn offer(&mut self, f: usize, point: DVec3, patch: u32) -> bool {
        let d = point.distance(self.centroid[f]);
        // On a tie, the smaller patch: the result does not depend on the order.
        let better = (d, patch) < (self.dist[f], self.label[f]);
        if better {
            self.dist[f] = d;
            self.label[f] = patch;
            self.site[f] = point;
        }
        better
    }
}

/// The length-weighted mean angle between the polylines' segments and the nearest field
/// direction, in degrees: each segment measured in the tangent planes of its two ends'
/// triangles (`anchors`, on [`Layout::mesh`], whose parents carry `field`).
fn field_deviation(
    layout: &Layout,
    field: &CrossField,
    lines: &[Vec<DVec3>],
    anchors: &[Vec<u32>],
) -> f64 {
    let (mut dev, mut length) = (0.0, 0.0);
    for (line, anchor) in lines.iter().zip(anchors) {
        for (p, f) in line.windows(2).zip(anchor.windows(2)) {
            let d = p[1] - p[0];
            let (s, n) = segment_deviation(layout, field, d, [f[0], f[1]]);
            if n > 0.0 {
                dev += d.length() * s / n;
                length += d.length();
            }
        }
    }
    if length > 0.0 {
        (dev / length).to_degrees()
    } else {
        0.0
    }
}

/// The polyline `line` (its points on the surface near the triangles `anchor`) with
/// points added between its own: each segment split into as many pieces as keep the
/// turning at the new points below `options.turning_deg` (up to
/// `options.max_points_per_segment`), the new points on a centripetal Catmull–Rom curve
/// through the old ones, moved onto the surface. The old points stay where they are.
fn smooth_polyline(
    mesh: &TriMesh,
    line: &[DVec3],
    anchor: &[u32],
    options: &OptimizeOptions,
) -> (Vec<DVec3>, Vec<u32>) {
    let n = line.len();
    if n < 3 {
        return (line.to_vec(), anchor.to_vec());
    }
    // The turning angle at every point (0 at the ends).
    let turn: Vec<f64> = (0..n)
        .map(|i| {
            if i == 0 || i + 1 == n {
                return 0.0;
            }
            let (a, b) = (line[i] - line[i - 1], line[i + 1] - line[i]);
            if a.length_squared() > 0.0 && b.length_squared() > 0.0 {
                a.angle_between(b).to_degrees()
            } else {
                0.0
            }
        })
        .collect();
    let limit = options.turning_deg.max(1e-3);
    let most = options.max_points_per_segment.max(1);
    let mut points = Vec::with_capacity(2 * n);
    let mut faces = Vec::with_capacity(2 * n);
    for i in 0..n - 1 {
        points.push(line[i]);
        faces.push(anchor[i]);
        // The segment's share of the turning at its two ends, spread over its pieces.
        let k = ((turn[i].max(turn[i + 1]) / limit).ceil() as u32).clamp(1, most);
        // The ends' outer neighbours, mirrored at the polyline's ends.
        let before = if i > 0 {
            line[i - 1]
        } else {
            2.0 * line[0] - line[1]
        };
        let after = if i + 2 < n {
            line[i + 2]
        } else {
            2.0 * line[n - 1] - line[n - 2]
        };
        for j in 1..k {
            let t = f64::from(j) / f64::from(k);
            let p = catmull_rom(before, line[i], line[i + 1], after, t);
            let near = if t < 0.5 { anchor[i] } else { anchor[i + 1] };
            let (on, face) = closest_point_near(mesh, near, p);
            points.push(on);
            faces.push(face);
        }
    }
    points.push(line[n - 1]);
    faces.push(anchor[n - 1]);
    (points, faces)
}

/// The point at `t` in [0, 1] between `p1` and `p2` of the centripetal Catmull–Rom
/// spline through `p0`, `p1`, `p2`, `p3` (which neither overshoots nor loops where the
/// points are unevenly spaced).
fn catmull_rom(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, t: f64) -> DVec3 {
    // Knot spacing: the square root of the distance, at least a tiny step so that
    // coincident points do not divide by zero.
    let knot = |a: DVec3, b: DVec3| a.distance(b).sqrt().max(1e-12);
    let t1 = knot(p0, p1);
    let t2 = t1 + knot(p1, p2);
    let t3 = t2 + knot(p2, p3);
    let u = t1 + t * (t2 - t1);
    let lerp = |a: DVec3, b: DVec3, ta: f64, tb: f64| {
        a * ((tb - u) / (tb - ta)) + b * ((u - ta) / (tb - ta))
    };
    let a1 = lerp(p0, p1, 0.0, t1);
    let a2 = lerp(p1, p2, t1, t2);
    let a3 = lerp(p2, p3, t2, t3);
    let b1 = lerp(a1, a2, 0.0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}
