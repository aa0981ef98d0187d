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
//! # Architecture
//!
//! The modules form layers, and each uses only the modules listed before it (the data
//! types are used everywhere):
//! 1. data: `types` (the quad mesh, its options, errors and quality numbers).
//! 2. geometry queries: `geometry` (the closest point on the surface and on a triangle,
//!    the quads around each vertex, star edge lengths, which way a quad faces), `slide`
//!    (where each vertex may move, and its projection back onto the surface or its
//!    feature line).
//! 3. quality: `quality` (scaled Jacobians and angles of the corners, inverted corners,
//!    which of two results is better), `fidelity` (the quad mesh against the layout and
//!    its field), `feature_distance` (the quad edges against the covered features).
//! 4. parametrization: `patch` (each patch as a disc of triangles, its harmonic map to
//!    the unit square and its inverse), `chart` (a flattening of the surface around some
//!    points, and the chart under a region of quads).
//! 5. optimization: `region` (the regions around inverted corners, untangled in
//!    parallel), `smooth` (local smoothing sweeps), `global_smooth` (the global smoother:
//!    one sparse solve for all vertices per step), `untangle` (the local untangling,
//!    vertex by vertex), `energy` (the variational untangling's energy and its
//!    minimisation), `foldover` (the variational untangling, in charts and in tangent
//!    planes), `disc` (untangling a region through a disc).
//! 6. the driver: `resolution` (the segments per loop, the edge length for a number of
//!    quads), `relax` (the relaxation's schedule), and this module (the grids of the
//!    patches, [`quad_mesh`]).
//!
//! `test_support` holds helpers for the tests of all of them.

mod chart;
mod disc;
mod energy;
mod feature_distance;
mod fidelity;
mod foldover;
mod geometry;
mod global_smooth;
mod patch;
mod quality;
mod region;
mod relax;
mod resolution;
mod slide;
mod smooth;
#[cfg(test)]
mod test_support;
mod types;
mod untangle;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::features::{Boundary, FeatureCurve};
use crate::mesh::TriMesh;
use crate::primal::{Layout, NO_PATCH};
pub use feature_distance::FeatureDistance;
pub(crate) use fidelity::segment_deviation;
pub use geometry::closest_point_near;
use patch::{EdgeArcs, PatchDisc};
pub(crate) use quality::better;
use resolution::loop_resolution;
pub use resolution::{default_edge_length, edge_length_for_quads};
use slide::{Slide, Slides};
pub use types::{QuadMesh, QuadMeshError, QuadMeshOptions, QuadQuality};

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
    options.watch.check()?;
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
    // slide along it; so on the boundary, whose curves run between its corners.
    let features = &layout.features;
    let boundary = Boundary::of(mesh);
    let curves: Vec<&FeatureCurve> = features.curves().iter().chain(boundary.curves()).collect();
    let n_feature_curves = features.curves().len();
    let arc_paths: Vec<&[u32]> = layout.arcs.iter().map(|a| a.path.as_slice()).collect();
    let mut slides = Slides::free(count as usize, mesh, features, &arc_paths);
    let mut curve_of = vec![u32::MAX; mesh.n_vertices()];
    let mut corner = vec![false; mesh.n_vertices()];
    for &c in features.corners().iter().chain(boundary.corners()) {
        corner[c as usize] = true;
    }
    for (k, c) in curves.iter().enumerate() {
        for &v in &c.vertices {
            curve_of[v as usize] = k as u32;
        }
    }
    let mut curve_slide: Vec<Option<Slide>> = vec![None; curves.len()];
    for node in &layout.nodes {
        let v = node.vertex as usize;
        let on_boundary = mesh.is_boundary_vertex(node.vertex);
        if corner[v] {
            slides.constrain(positions.len(), Slide::Fixed, on_boundary);
        } else if curve_of[v] != u32::MAX {
            let k = curve_of[v] as usize;
            let slide = *curve_slide[k].get_or_insert_with(|| {
                let c = curves[k];
                let mut line = c.vertices.clone();
                if c.closed {
                    line.push(c.vertices[0]);
                }
                slides.line(mesh, &line)
            });
            slides.constrain(positions.len(), slide, k >= n_feature_curves);
        }
        positions.push(mesh.position(node.vertex));
        anchors.push(mesh.face(mesh.vertex_halfedge(node.vertex)));
    }
    let on_feature = |a: u32, b: u32| {
        mesh.edge_between(a, b)
            .is_some_and(|e| features.is_feature_edge(e) || mesh.is_boundary_edge(e))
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
        // A boundary arc lies on the boundary from end to end.
        let along_boundary = path.windows(2).all(|w| {
            mesh.edge_between(w[0], w[1])
                .is_some_and(|e| mesh.is_boundary_edge(e))
        });
        for (p, f, segment) in arc_points(mesh, path, arc_n(a)) {
            if let Some(Some(slide)) = run_of.get(segment) {
                slides.constrain(positions.len(), *slide, along_boundary && path.len() > 1);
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
    options.watch.check()?;
    relax::relax(&mut quad, mesh, &slides, options);
    // A relaxation cut short is no result.
    options.watch.check()?;
    Ok(quad)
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
            .or_else(|| mesh.halfedge_between(b, a))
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
