//! The layout on the surface's boundary: the node of a half-disc region on its boundary
//! interval, and the arcs of the paths' end segments along the boundary.

use crate::arrange::EndSegment;
use crate::mesh::{NONE, TriMesh};

use super::embed::Embedder;

/// The boundary loops of a surface as a walk: per boundary vertex, its neighbours along
/// the boundary.
pub(super) struct BoundaryWalk {
    /// Per vertex, the next boundary vertex with the surface on the left; [`NONE`] off
    /// the boundary.
    next: Vec<u32>,
    /// Per vertex, the boundary vertex before it.
    prev: Vec<u32>,
    /// Number of boundary vertices: no walk is longer.
    len: usize,
}

impl BoundaryWalk {
    /// The boundary of `mesh` (none on a closed surface).
    pub(super) fn new(mesh: &TriMesh) -> BoundaryWalk {
        let n = mesh.n_vertices();
        let mut walk = BoundaryWalk {
            next: vec![NONE; n],
            prev: vec![NONE; n],
            len: 0,
        };
        for h in mesh.boundary_loops().into_iter().flatten() {
            let (a, b) = (mesh.tail(h), mesh.head(h));
            walk.next[a as usize] = b;
            walk.prev[b as usize] = a;
            walk.len += 1;
        }
        walk
    }

    /// Whether `v` lies on the boundary.
    fn on_boundary(&self, v: u32) -> bool {
        self.next[v as usize] != NONE
    }

    /// The boundary vertex after `v` (`forward`) or before it; [`NONE`] off the boundary.
    fn step(&self, v: u32, forward: bool) -> u32 {
        if forward {
            self.next[v as usize]
        } else {
            self.prev[v as usize]
        }
    }

    /// The boundary from `from` to `to` (both included), every vertex strictly between
    /// them in region `r` of `vertex_region` (single-cell vertices only: no path end);
    /// `None` if there is no such walk in that direction.
    fn walk(
        &self,
        from: u32,
        forward: bool,
        to: u32,
        r: u32,
        vertex_region: &[u32],
    ) -> Option<Vec<u32>> {
        let mut path = vec![from];
        let mut v = from;
        for _ in 0..self.len {
            v = self.step(v, forward);
            if v == NONE {
                return None;
            }
            path.push(v);
            if v == to {
                return Some(path);
            }
            if vertex_region[v as usize] != r {
                return None;
            }
        }
        None
    }

    /// The boundary interval of region `r` through its boundary vertex `v`: the
    /// vertices strictly between its two path ends, in order, with the two ends (one
    /// vertex twice where a single path end cuts the loop).
    /// `None` where the region runs round a whole boundary loop (a circle, no interval).
    fn interval(&self, v: u32, r: u32, vertex_region: &[u32]) -> Option<(u32, Vec<u32>, u32)> {
        let mut start = v;
        for _ in 0..self.len {
            start = self.step(start, false);
            if start == v || start == NONE {
                return None;
            }
            if vertex_region[start as usize] != r {
                break;
            }
        }
        let mut inside = Vec::new();
        let mut w = start;
        for _ in 0..self.len {
            w = self.step(w, true);
            if w == NONE {
                return None;
            }
            // The end may be the start: an interval round a whole loop from one path end.
            if vertex_region[w as usize] != r {
                return Some((start, inside, w));
            }
            inside.push(w);
        }
        None
    }
}

/// `vertex_region` with the boundary vertices in no region: where the searches for
/// nodes and arcs may go. They stay off the boundary as loops do, so that an arc from
/// a node on the boundary goes into its region, not along the boundary.
pub(super) fn off_the_boundary(mesh: &TriMesh, vertex_region: &[u32]) -> Vec<u32> {
    vertex_region
        .iter()
        .enumerate()
        .map(|(v, &r)| {
            if mesh.is_boundary_vertex(v as u32) {
                NONE
            } else {
                r
            }
        })
        .collect()
}

impl Embedder<'_> {
    /// Places the node of every half-disc region (one boundary interval) on its
    /// interval: at a boundary corner of the region there (a singularity on a boundary
    /// vertex) if it has one, else at the interval's vertex in the middle by length.
    /// Either way off the path ends, which belong to two regions.
    pub(super) fn place_boundary_nodes(
        &self,
        walk: &BoundaryWalk,
        vertex_region: &[u32],
        node_vertex: &mut [u32],
    ) {
        let regions = self.arr.regions();
        // One boundary vertex of every region that has one.
        let mut on_boundary = vec![NONE; regions.len()];
        for (v, &r) in vertex_region.iter().enumerate() {
            if r != NONE && walk.on_boundary(v as u32) && on_boundary[r as usize] == NONE {
                on_boundary[r as usize] = v as u32;
            }
        }
        for (r, region) in regions.iter().enumerate() {
            let v = on_boundary[r];
            if region.boundary_intervals != 1 || v == NONE {
                continue;
            }
            let Some((start, inside, end)) = walk.interval(v, r as u32, vertex_region) else {
                continue;
            };
            let corner = region
                .singularities
                .iter()
                .map(|&s| self.field.singularities()[s as usize].vertex)
                .find(|c| inside.contains(c));
            node_vertex[r] = corner
                .or_else(|| self.middle_of(start, &inside, end))
                .unwrap_or(NONE);
        }
    }

    /// The vertex of `inside` (a boundary run from after `start` to before `end`)
    /// nearest the middle of the run's length, the first of equally near ones.
    fn middle_of(&self, start: u32, inside: &[u32], end: u32) -> Option<u32> {
        let mesh = self.mesh;
        let distance = |a: u32, b: u32| (mesh.position(a) - mesh.position(b)).length();
        let mut along = Vec::with_capacity(inside.len());
        let mut total = 0.0;
        let mut prev = start;
        for &v in inside {
            total += distance(prev, v);
            along.push(total);
            prev = v;
        }
        total += distance(prev, end);
        inside
            .iter()
            .zip(&along)
            .min_by(|a, b| {
                (a.1 - 0.5 * total)
                    .abs()
                    .total_cmp(&(b.1 - 0.5 * total).abs())
            })
            .map(|(&v, _)| v)
    }

    /// The paths of the end segments' arcs ([`Embedder::boundary_arc`]), in the order
    /// of [`crate::arrange::Arrangement::end_segments`].
    pub(super) fn boundary_arcs(
        &self,
        walk: &BoundaryWalk,
        vertex_region: &[u32],
        node_vertex: &[u32],
    ) -> Vec<Option<Vec<u32>>> {
        self.arr
            .end_segments()
            .iter()
            .map(|end| self.boundary_arc(end, walk, vertex_region, node_vertex))
            .collect()
    }

    /// The path of an end segment's arc: from the node of its left region along that
    /// region's interval to the path's end on the boundary, and on along the interval
    /// of its right region to that node. `None` if the boundary beside the end is not
    /// the two regions' or a node is missing.
    fn boundary_arc(
        &self,
        end: &EndSegment,
        walk: &BoundaryWalk,
        vertex_region: &[u32],
        node_vertex: &[u32],
    ) -> Option<Vec<u32>> {
        let path = self.paths.get(end.loop_id as usize)?;
        let p = if end.at_start {
            *path.first()?
        } else {
            *path.last()?
        };
        let region_at = |forward: bool| {
            let w = walk.step(p, forward);
            (w != NONE).then(|| vertex_region[w as usize])
        };
        let (left, right) = (end.left, end.right);
        // Which way along the boundary the left region lies (both ways when the two
        // sides are one region, whose interval then runs round from the end to itself).
        let left_forward = match (region_at(true), region_at(false)) {
            (Some(f), Some(b)) if f == left && b == right => true,
            (Some(f), Some(b)) if f == right && b == left => false,
            _ => return None,
        };
        let (node_left, node_right) = (
            *node_vertex.get(left as usize)?,
            *node_vertex.get(right as usize)?,
        );
        let to_left = walk.walk(p, left_forward, node_left, left, vertex_region)?;
        let to_right = walk.walk(p, !left_forward, node_right, right, vertex_region)?;
        Some(
            to_left
                .into_iter()
                .rev()
                .chain(to_right.into_iter().skip(1))
                .collect(),
        )
    }
}
