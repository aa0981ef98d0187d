//! Helpers for the tests of the quad-mesh modules: a grid of triangles, bare quad
//! meshes, quads placed on a surface, and a twisted grid of quads to untangle.

use glam::DVec3;

use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::TriMesh;

/// The n × n grid of points `lift(i, j)`, each cell split into two triangles along
/// its diagonal from (i, j) to (i + 1, j + 1): vertex (i, j) is `j · (n + 1) + i`, and
/// cell (i, j)'s triangles are `2 (j · n + i)` and the one after. For tests.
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

/// A quad mesh of `quads` on `surface`, its points moved onto the surface near their
/// `anchors`, with every vertex free but those of `fixed`.
pub(super) fn placed_on(
    surface: &TriMesh,
    positions: Vec<DVec3>,
    anchors: Vec<u32>,
    quads: Vec<[u32; 4]>,
    fixed: &[usize],
) -> (QuadMesh, Slides) {
    use super::slide::Slide;
    use crate::features::Features;
    let mut quad = QuadMesh::bare(positions, anchors, quads);
    for v in 0..quad.positions.len() {
        let (p, f) =
            super::geometry::closest_point_near(surface, quad.anchors[v], quad.positions[v]);
        quad.positions[v] = p;
        quad.anchors[v] = f;
    }
    let mut slides = Slides::free(quad.positions.len(), surface, &Features::none(surface), &[]);
    for &v in fixed {
        slides.set(v, Slide::Fixed);
    }
    (quad, slides)
}

/// A 7 × 7 grid of quads on a square bent by `bend` (z = bend · x²), the grid's
/// rim fixed and its middle 3 × 3 vertices turned half a turn about the centre (a
/// tangle of inverted corners): the surface, the quads, their slides and the rim.
pub(super) fn twisted_grid(bend: f64) -> (TriMesh, QuadMesh, Slides, Vec<usize>) {
    let n = 7u32;
    let lift = |x: f64, y: f64| DVec3::new(x, y, bend * (x - 3.5).powi(2));
    let surface = grid_surface(n, |i, j| lift(i as f64, j as f64));
    let points: Vec<DVec3> = (0..surface.n_vertices() as u32)
        .map(|v| surface.position(v))
        .collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let quads: Vec<[u32; 4]> = (0..n)
        .flat_map(|j| (0..n).map(move |i| [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]))
        .collect();
    let anchors: Vec<u32> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| 2 * (j.min(n - 1) * n + i.min(n - 1))))
        .collect();
    let mut positions = points;
    for j in 3..=5 {
        for i in 3..=5 {
            let v = at(i, j) as usize;
            let p = positions[v];
            positions[v] = lift(7.0 - p.x + 0.1, 7.0 - p.y + 0.05);
        }
    }
    let rim: Vec<usize> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| (i, j)))
        .filter(|&(i, j)| i == 0 || j == 0 || i == n || j == n)
        .map(|(i, j)| at(i, j) as usize)
        .collect();
    let (quad, slides) = placed_on(&surface, positions, anchors, quads, &rim);
    (surface, quad, slides, rim)
}

/// How many corners of `quad` are inverted or flat, as [`QuadMesh::corners`] measures
/// them.
pub(super) fn inverted(quad: &QuadMesh, surface: &TriMesh) -> usize {
    (0..quad.quads.len())
        .flat_map(|k| quad.corners(surface, k))
        .filter(|c| c.0 <= 0.0)
        .count()
}

/// Asserts that the vertices `fixed` are where `before` has them and that every
/// vertex lies on the surface (within 1e-9 of it near its anchor).
pub(super) fn assert_kept_and_on_surface(
    quad: &QuadMesh,
    surface: &TriMesh,
    fixed: &[usize],
    before: &[DVec3],
) {
    for &v in fixed {
        assert_eq!(quad.positions[v], before[v], "fixed vertex {v} moved");
    }
    for (p, &f) in quad.positions.iter().zip(&quad.anchors) {
        let (q, _) = super::geometry::closest_point_near(surface, f, *p);
        assert!(q.distance(*p) < 1e-9, "{p} is off the surface");
    }
}
