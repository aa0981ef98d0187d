//! Where the relaxation may move a vertex: anywhere on the surface, or, for vertices on
//! the layout's arcs along sharp feature curves, only along the feature, so that the
//! quad mesh keeps its edges on the sharp edges; nodes on features stay put. Vertices
//! on the surface's boundary slide along it likewise, and are never released from it:
//! the quad mesh keeps every boundary loop.

use glam::DVec3;

use super::geometry::{closest_point_near, closest_point_within};
use crate::features::Features;
use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

/// How one vertex may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Slide {
    /// Anywhere on the surface.
    Free,
    /// Not at all (a node on a feature curve).
    Fixed,
    /// Along feature polyline `k` of [`Slides`].
    Along(u32),
    /// Anywhere on the surface, across sharp edges too (freed where corners stayed
    /// inverted).
    Released,
}

/// The slide of every quad vertex, with the feature polylines they slide on.
#[derive(Debug, Clone, Default)]
pub(super) struct Slides {
    slide: Vec<Slide>,
    /// Per polyline: its points, and per segment a triangle beside it.
    lines: Vec<(Vec<DVec3>, Vec<u32>)>,
    /// Per triangle: its piece of the surface cut along the arcs that lie on feature
    /// curves. A free vertex stays on its piece, so that it never crosses such an arc
    /// (features inside a patch may be crossed: the patch's grid spans them).
    side: Vec<u32>,
    /// Per vertex: on the boundary, so never released (empty on a closed surface).
    kept: Vec<bool>,
}

impl Slides {
    /// Every one of `n` vertices free, on `mesh` cut along the edges of `arcs` (vertex
    /// paths) that are on `features`.
    pub(super) fn free(n: usize, mesh: &TriMesh, features: &Features, arcs: &[&[u32]]) -> Slides {
        let mut cut = vec![false; mesh.n_edges()];
        for path in arcs {
            for w in path.windows(2) {
                if let Some(h) = mesh.halfedge_between(w[0], w[1]) {
                    let e = mesh.edge(h);
                    cut[e as usize] = features.is_feature_edge(e);
                }
            }
        }
        let mut pieces = UnionFind::new(mesh.n_faces());
        for e in 0..mesh.n_edges() as u32 {
            let h = mesh.edge_halfedge(e);
            if let Some(t) = mesh.twin(h)
                && !cut[e as usize]
            {
                pieces.union(mesh.face(h), mesh.face(t));
            }
        }
        Slides {
            slide: vec![Slide::Free; n],
            lines: Vec::new(),
            side: (0..mesh.n_faces() as u32).map(|f| pieces.find(f)).collect(),
            kept: Vec::new(),
        }
    }

    /// Sets the slide of vertex `v`; one `on_boundary` is never released from it.
    pub(super) fn constrain(&mut self, v: usize, slide: Slide, on_boundary: bool) {
        if !on_boundary {
            self.set(v, slide);
            return;
        }
        if self.kept.len() < self.slide.len() {
            self.kept.resize(self.slide.len(), false);
        }
        if let Some(k) = self.kept.get_mut(v) {
            *k = true;
        }
        self.set(v, slide);
    }

    /// Sets vertex `v`'s slide.
    pub(super) fn set(&mut self, v: usize, slide: Slide) {
        if let Some(s) = self.slide.get_mut(v) {
            *s = slide;
        }
    }

    /// Adds a polyline (vertices of `mesh`) and returns its slide.
    pub(super) fn line(&mut self, mesh: &TriMesh, vertices: &[u32]) -> Slide {
        let points = vertices.iter().map(|&v| mesh.position(v)).collect();
        let faces = vertices
            .windows(2)
            .map(|w| {
                mesh.halfedge_between(w[0], w[1])
                    .or_else(|| mesh.halfedge_between(w[1], w[0]))
                    .map_or_else(|| mesh.face(mesh.vertex_halfedge(w[0])), |h| mesh.face(h))
            })
            .collect();
        self.lines.push((points, faces));
        Slide::Along(self.lines.len() as u32 - 1)
    }

    /// Whether some vertex is fixed or slides on a line.
    pub(super) fn any_constrained(&self) -> bool {
        self.slide.iter().any(|&s| s != Slide::Free)
    }

    /// Frees vertex `v` from its line or fixed position: it may move anywhere on the
    /// surface (across sharp edges too). A vertex on the boundary stays on it.
    pub(super) fn release(&mut self, v: usize) {
        if self.kept.get(v).copied().unwrap_or(false) {
            return;
        }
        if let Some(s) = self.slide.get_mut(v) {
            *s = Slide::Released;
        }
    }

    /// Whether vertex `v` cannot move at all.
    pub(super) fn is_fixed(&self, v: usize) -> bool {
        self.slide.get(v) == Some(&Slide::Fixed)
    }

    /// How many directions vertex `v` may move in: 0 if fixed, 1 on a feature line, 2
    /// elsewhere.
    pub(super) fn freedom(&self, v: usize) -> usize {
        match self.slide.get(v).copied().unwrap_or(Slide::Free) {
            Slide::Fixed => 0,
            Slide::Along(_) => 1,
            Slide::Free | Slide::Released => 2,
        }
    }

    /// The [`Slides::freedom`] directions vertex `v`, at `p` on triangle `anchor`, may
    /// move in (to first order): its feature line's direction there, or the anchor's
    /// tangent plane; unit and orthogonal, or zero where the surface is degenerate.
    pub(super) fn directions(
        &self,
        surface: &TriMesh,
        v: usize,
        p: DVec3,
        anchor: u32,
    ) -> [DVec3; 2] {
        match self.slide.get(v).copied().unwrap_or(Slide::Free) {
            Slide::Fixed => [DVec3::ZERO; 2],
            Slide::Along(k) => {
                let points = &self.lines[k as usize].0;
                match nearest_on_polyline(points, p) {
                    Some((i, _)) => [(points[i + 1] - points[i]).normalize_or_zero(), DVec3::ZERO],
                    None => [DVec3::ZERO; 2],
                }
            }
            Slide::Free | Slide::Released => {
                let n = surface.face_normal(anchor);
                if n == DVec3::ZERO || !n.is_finite() {
                    return [DVec3::ZERO; 2];
                }
                let t1 = n.any_orthonormal_vector();
                [t1, n.cross(t1)]
            }
        }
    }

    /// Where vertex `v`, now at `p` on triangle `anchor`, goes when moved towards
    /// `target`: the closest surface point near its anchor, or on its feature line, or
    /// nowhere; with its new anchor.
    pub(super) fn project(
        &self,
        surface: &TriMesh,
        v: usize,
        p: DVec3,
        anchor: u32,
        target: DVec3,
    ) -> (DVec3, u32) {
        match self.slide.get(v).copied().unwrap_or(Slide::Free) {
            Slide::Free => {
                let side = self.side.get(anchor as usize).copied();
                closest_point_within(surface, anchor, target, |f| {
                    self.side.get(f as usize).copied() == side
                })
            }
            Slide::Fixed => (p, anchor),
            Slide::Released => closest_point_near(surface, anchor, target),
            Slide::Along(k) => {
                let (points, faces) = &self.lines[k as usize];
                match nearest_on_polyline(points, target) {
                    Some((i, q)) => (q, faces[i]),
                    None => (p, anchor),
                }
            }
        }
    }
}

/// The segment of `points` nearest to `p`, and the nearest point on it.
fn nearest_on_polyline(points: &[DVec3], p: DVec3) -> Option<(usize, DVec3)> {
    let mut best: Option<(f64, usize, DVec3)> = None;
    for (i, w) in points.windows(2).enumerate() {
        let d = w[1] - w[0];
        let t = ((p - w[0]).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        let q = w[0] + d * t;
        let dist = q.distance_squared(p);
        if best.is_none_or(|b| dist < b.0) {
            best = Some((dist, i, q));
        }
    }
    best.map(|(_, i, q)| (i, q))
}
