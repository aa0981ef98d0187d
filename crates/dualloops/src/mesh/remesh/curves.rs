//! The curves the remesher keeps: the sharp feature edges and the boundary, chained
//! between corners.

use glam::DVec3;

use super::bvh::{Bvh, closest_on_segment, closest_on_triangle};
use super::halfedge::{CORNER, CURVE, FREE};
use crate::features::{FeatureOptions, Features};
use crate::mesh::{NONE, TriMesh};

/// The kept curves of an input mesh.
#[derive(Debug, Clone)]
pub(crate) struct Curves {
    /// Per edge: its curve, [`NONE`] for an edge on none.
    pub(crate) edge_curve: Vec<u32>,
    /// Per vertex: [`FREE`], [`CURVE`] or [`CORNER`].
    pub(crate) kind: Vec<u8>,
}

impl Curves {
    /// The boundary edges and, with `feature`, the feature edges of `mesh`
    /// ([`Features::detect`]); corners where the network does not simply continue (not
    /// two curve edges) or turns by more than `corner_angle_deg`, both at the vertex and
    /// between the points `reach` away along the curve on either side.
    pub(crate) fn find(
        mesh: &TriMesh,
        feature: Option<FeatureOptions>,
        corner_angle_deg: f64,
        reach: f64,
    ) -> Curves {
        let ne = mesh.n_edges();
        let nv = mesh.n_vertices();
        let mut on = vec![false; ne];
        if let Some(options) = feature {
            for e in Features::detect(mesh, &options).edges() {
                on[e as usize] = true;
            }
        }
        for (e, on) in on.iter_mut().enumerate() {
            if mesh.is_boundary_edge(e as u32) {
                *on = true;
            }
        }
        let mut degree = vec![0u32; nv];
        let mut first = vec![[NONE; 2]; nv];
        for e in (0..ne as u32).filter(|&e| on[e as usize]) {
            for v in mesh.edge_vertices(e) {
                let d = degree[v as usize] as usize;
                if d < 2 {
                    first[v as usize][d] = e;
                }
                degree[v as usize] += 1;
            }
        }
        let other = |e: u32, v: u32| {
            let [a, b] = mesh.edge_vertices(e);
            if a == v { b } else { a }
        };
        let cos_corner = corner_angle_deg.to_radians().cos();
        let kind: Vec<u8> = (0..nv as u32)
            .map(|v| match degree[v as usize] {
                0 => FREE,
                2 => {
                    let p = mesh.position(v);
                    let [e0, e1] = first[v as usize];
                    let u = (p - mesh.position(other(e0, v))).normalize_or_zero();
                    let w = (mesh.position(other(e1, v)) - p).normalize_or_zero();
                    if u.dot(w) >= cos_corner {
                        return CURVE;
                    }
                    // A sharp turn is a corner if the curve also turns seen from `reach`
                    // away: zigzags smaller than that are noise at the target scale.
                    let far = |e: u32| {
                        let (mut v, mut e) = (v, e);
                        let mut length = 0.0;
                        loop {
                            let w = other(e, v);
                            length += (mesh.position(w) - mesh.position(v)).length();
                            v = w;
                            if length >= reach || degree[v as usize] != 2 {
                                return mesh.position(v);
                            }
                            let [a, b] = first[v as usize];
                            e = if a == e { b } else { a };
                            if e == e0 || e == e1 {
                                return mesh.position(v);
                            }
                        }
                    };
                    let u = (p - far(e0)).normalize_or_zero();
                    let w = (far(e1) - p).normalize_or_zero();
                    if u.dot(w) < cos_corner { CORNER } else { CURVE }
                }
                _ => CORNER,
            })
            .collect();
        let mut edge_curve = vec![NONE; ne];
        let mut count = 0u32;
        for e0 in 0..ne as u32 {
            if !on[e0 as usize] || edge_curve[e0 as usize] != NONE {
                continue;
            }
            edge_curve[e0 as usize] = count;
            for start in mesh.edge_vertices(e0) {
                let (mut v, mut e) = (start, e0);
                while kind[v as usize] == CURVE {
                    let [a, b] = first[v as usize];
                    let next = if a == e { b } else { a };
                    if edge_curve[next as usize] != NONE {
                        break; // a closed curve
                    }
                    edge_curve[next as usize] = count;
                    v = other(next, v);
                    e = next;
                }
            }
            count += 1;
        }
        Curves { edge_curve, kind }
    }
}

/// Nearest points on a surface: a bounding-volume hierarchy over its triangles, queried
/// by branch and bound. Exact (the same answer as a scan of every triangle, up to ties)
/// and deterministic.
#[derive(Debug, Clone)]
pub struct SurfaceIndex<'a> {
    mesh: &'a TriMesh,
    bvh: Bvh,
}

impl<'a> SurfaceIndex<'a> {
    /// The index of `mesh`'s triangles.
    pub fn new(mesh: &'a TriMesh) -> SurfaceIndex<'a> {
        let boxes: Vec<(DVec3, DVec3)> = (0..mesh.n_faces() as u32)
            .map(|f| {
                let [a, b, c] = mesh.triangle_positions(f);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        SurfaceIndex {
            mesh,
            bvh: Bvh::new(&boxes),
        }
    }

    /// The face nearest to `p` and the nearest point on it; `None` for a mesh with no
    /// faces.
    pub fn closest(&self, p: DVec3) -> Option<(u32, DVec3)> {
        self.bvh
            .closest(p, |f| {
                let [a, b, c] = self.mesh.triangle_positions(f);
                let q = closest_on_triangle(p, a, b, c);
                Some(((q - p).length_squared(), q))
            })
            .map(|(f, _, q)| (f, q))
    }

    /// The distance from `p` to the surface (infinity for a mesh with no faces).
    pub fn distance(&self, p: DVec3) -> f64 {
        self.closest(p)
            .map_or(f64::INFINITY, |(_, q)| (q - p).length())
    }
}

/// The input surface and its curves, for closest-point queries.
#[derive(Debug)]
pub(crate) struct Reference<'a> {
    surface: SurfaceIndex<'a>,
    /// The curve segments: end points and curve.
    segments: Vec<(DVec3, DVec3, u32)>,
    segment_bvh: Bvh,
}

impl<'a> Reference<'a> {
    /// The queries on `mesh` with its `curves`.
    pub(crate) fn new(mesh: &'a TriMesh, curves: &Curves) -> Reference<'a> {
        let segments: Vec<(DVec3, DVec3, u32)> = (0..mesh.n_edges() as u32)
            .filter(|&e| curves.edge_curve[e as usize] != NONE)
            .map(|e| {
                let [a, b] = mesh.edge_vertices(e);
                (
                    mesh.position(a),
                    mesh.position(b),
                    curves.edge_curve[e as usize],
                )
            })
            .collect();
        let segment_boxes: Vec<(DVec3, DVec3)> = segments
            .iter()
            .map(|&(a, b, _)| (a.min(b), a.max(b)))
            .collect();
        Reference {
            surface: SurfaceIndex::new(mesh),
            segment_bvh: Bvh::new(&segment_boxes),
            segments,
        }
    }

    /// The input face nearest to `p` and the nearest point on it.
    pub(crate) fn closest_on_surface(&self, p: DVec3) -> Option<(u32, DVec3)> {
        self.surface.closest(p)
    }

    /// The point of curve `curve` nearest to `p`.
    pub(crate) fn closest_on_curve(&self, p: DVec3, curve: u32) -> Option<DVec3> {
        self.segment_bvh
            .closest(p, |i| {
                let (a, b, c) = self.segments[i as usize];
                (c == curve).then(|| {
                    let q = closest_on_segment(p, a, b);
                    ((q - p).length_squared(), q)
                })
            })
            .map(|(_, _, q)| q)
    }
}
