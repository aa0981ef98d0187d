//! The discrete exponential map of a vertex's k-disk (after Schmidt, Grimm and Wyvill
//! 2006, "Interactive decal compositing with discrete exponential maps"), the common 2D
//! domain in which the propagation graph interpolates field directions (paper 5.1). The
//! formulation is documented on the public `exponential_map` (in `graph.rs`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::covering::Covering;
use crate::mesh::{NONE, TriMesh};

/// The tangent frame (t1, t2) of every vertex, and every half-edge's length (looked up
/// by all the disks that contain it, some 60 each).
#[derive(Debug, Clone)]
pub(crate) struct VertexFrames {
    frames: Vec<[DVec3; 2]>,
    lengths: Vec<f64>,
}

impl VertexFrames {
    /// The frames of all vertices of `mesh` (see the module documentation).
    pub(crate) fn new(mesh: &TriMesh) -> VertexFrames {
        let frames = (0..mesh.n_vertices() as u32)
            .into_par_iter()
            .map(|v| {
                let sum: DVec3 = mesh.vertex_faces(v).map(|f| mesh.face_area_vector(f)).sum();
                // Area vectors can only cancel at a degenerate spike; then the first face's
                // normal still gives a usable plane.
                let first = mesh.vertex_halfedge(v);
                let mut n = sum.normalize_or_zero();
                if n == DVec3::ZERO {
                    n = mesh.face_normal(mesh.face(first));
                }
                let e = mesh.halfedge_vector(first);
                let mut t1 = (e - n * e.dot(n)).normalize_or_zero();
                if t1 == DVec3::ZERO {
                    // The first edge is along the normal: any tangent axis will do.
                    t1 = n.any_orthonormal_vector();
                }
                [t1, n.cross(t1)]
            })
            .collect();
        let lengths = (0..mesh.n_halfedges() as u32)
            .into_par_iter()
            .map(|h| mesh.halfedge_vector(h).length())
            .collect();
        VertexFrames { frames, lengths }
    }

    /// The unit direction of `d` projected into the tangent plane of `v`, in its frame
    /// (as a unit complex number: e^{i ang_v(d)}); the first axis if `d` is normal to it.
    #[inline]
    pub(crate) fn direction(&self, v: u32, d: DVec3) -> DVec2 {
        let [t1, t2] = self.frames[v as usize];
        DVec2::new(d.dot(t1), d.dot(t2)).normalize_or(DVec2::X)
    }
}

/// A vertex of a k-disk with its place in the BFS tree and the exponential map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DiskNode {
    /// The mesh vertex.
    pub vertex: u32,
    /// The index of the BFS-tree parent in the node list; [`NONE`] for the centre.
    pub parent: u32,
    /// The half-edge from the BFS parent to this vertex; [`NONE`] for the centre.
    pub halfedge: u32,
    /// The BFS distance from the centre.
    pub depth: u32,
    /// The sheet at this vertex that continues sheet 0 of the centre along the BFS path.
    pub sheet: u8,
    /// The 2D position in the centre's tangent plane.
    pub u: DVec2,
    /// The unit direction in the centre's plane of the BFS-tree edge into this node,
    /// seen from its tail (see the formulation on `exponential_map`).
    pub edge_direction: DVec2,
    /// The rotation from this vertex's frame into the centre's, as a unit complex number.
    rotation: DVec2,
    /// The geodesic distance estimate from the centre (Dijkstra by edge length).
    distance: f64,
    /// The geodesic-tree parent; [`NONE`] for the centre and before Dijkstra reaches it.
    geodesic_parent: u32,
}

/// The vertices of the disk and their node indices: a small open-addressing hash map,
/// so that a thread's buffers stay proportional to the disk rather than to the mesh
/// (rayon may create many scratch instances per build).
#[derive(Debug, Clone, Default)]
struct NodeMap {
    /// (vertex, node index), vertex [`NONE`] in an empty slot.
    slots: Vec<(u32, u32)>,
    len: usize,
}

impl NodeMap {
    /// Empties the map, keeping its capacity.
    fn clear(&mut self) {
        self.slots.fill((NONE, NONE));
        self.len = 0;
    }

    /// The slot of `v`: where it is, or the empty slot where it would go.
    #[inline]
    fn find(&self, v: u32) -> usize {
        let mask = self.slots.len() - 1;
        // Fibonacci hashing: the vertex ids of a disk are clustered, the multiplication
        // spreads them.
        let mut i = ((u64::from(v).wrapping_mul(0x9E37_79B9_7F4A_7C15)) >> 32) as usize & mask;
        // The map is at most half full, so this ends at v or an empty slot.
        while self.slots[i].0 != v && self.slots[i].0 != NONE {
            i = (i + 1) & mask;
        }
        i
    }

    /// Maps `v` (≠ [`NONE`]) to `node` unless it is already there; false if it was.
    #[inline]
    fn insert(&mut self, v: u32, node: u32) -> bool {
        if 2 * (self.len + 1) > self.slots.len() {
            self.grow();
        }
        let i = self.find(v);
        if self.slots[i].0 == v {
            return false;
        }
        self.slots[i] = (v, node);
        self.len += 1;
        true
    }

    /// The node of `v`, if it is in the disk.
    #[inline]
    fn get(&self, v: u32) -> Option<u32> {
        if self.slots.is_empty() {
            return None;
        }
        let (w, node) = self.slots[self.find(v)];
        (w == v).then_some(node)
    }

    fn grow(&mut self) {
        let old = std::mem::take(&mut self.slots);
        self.slots = vec![(NONE, NONE); (2 * old.len()).max(128)];
        self.len = 0;
        for (v, node) in old.into_iter().filter(|&(v, _)| v != NONE) {
            self.insert(v, node);
        }
    }
}

/// Reusable buffers of [`exp_map_disk`].
#[derive(Debug, Clone, Default)]
pub(crate) struct DiskScratch {
    map: NodeMap,
    /// Dijkstra's queue: (distance bits, node). Non-negative f64s order like their bits.
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    /// The disk, centre first, in BFS order.
    pub nodes: Vec<DiskNode>,
}

/// Computes the k-disk of `v` with its exponential map into `scratch.nodes` (centre first,
/// then BFS order). A branch point gets only itself.
pub(crate) fn exp_map_disk(
    mesh: &TriMesh,
    covering: &Covering,
    frames: &VertexFrames,
    v: u32,
    k: u32,
    scratch: &mut DiskScratch,
) {
    let DiskScratch { map, heap, nodes } = scratch;
    nodes.clear();
    map.clear();
    nodes.push(DiskNode {
        vertex: v,
        parent: NONE,
        halfedge: NONE,
        depth: 0,
        sheet: 0,
        u: DVec2::ZERO,
        edge_direction: DVec2::X,
        rotation: DVec2::X,
        distance: 0.0,
        geodesic_parent: NONE,
    });
    map.insert(v, 0);
    if covering.is_branch_point(v) || k == 0 {
        return;
    }

    // Geodesic polar coordinates of the one-ring. The corner of face(h) at v spans from
    // head(h) to the next neighbour counter-clockwise; atan2 of |a × b| and a · b is
    // accurate for all angles, unlike acos.
    let corner = |h: u32| {
        let a = mesh.halfedge_vector(h);
        let b = -mesh.halfedge_vector(mesh.prev(h));
        a.cross(b).length().atan2(a.dot(b))
    };
    let total: f64 = mesh.outgoing(v).map(corner).sum();
    let scale = if !mesh.is_boundary_vertex(v) && total > 0.0 {
        TAU / total
    } else {
        1.0
    };
    let xv = mesh.position(v);
    let mut phi = 0.0;
    for h in mesh.outgoing(v) {
        let w = mesh.head(h);
        if !covering.is_branch_point(w) && map.insert(w, nodes.len() as u32) {
            let d = mesh.position(w) - xv;
            let len = d.length();
            let polar = DVec2::from_angle(phi);
            nodes.push(DiskNode {
                vertex: w,
                parent: 0,
                halfedge: h,
                depth: 1,
                sheet: covering.step(h, 0),
                u: len * polar,
                edge_direction: polar,
                rotation: polar.rotate(conj(frames.direction(w, d))),
                distance: len,
                geodesic_parent: 0,
            });
        }
        phi += scale * corner(h);
    }

    // The rest of the disk by BFS.
    let mut i = 1;
    while i < nodes.len() {
        let q = nodes[i];
        if q.depth < k {
            for h in mesh.outgoing(q.vertex) {
                let w = mesh.head(h);
                if covering.is_branch_point(w) || !map.insert(w, nodes.len() as u32) {
                    continue;
                }
                nodes.push(DiskNode {
                    vertex: w,
                    parent: i as u32,
                    halfedge: h,
                    depth: q.depth + 1,
                    sheet: covering.step(h, q.sheet),
                    u: DVec2::ZERO,
                    edge_direction: DVec2::X,
                    rotation: DVec2::X,
                    distance: f64::INFINITY,
                    geodesic_parent: NONE,
                });
            }
        }
        i += 1;
    }

    // The geodesic tree: Dijkstra within the disk from the one-ring (placed above). A
    // node's coordinates are computed when it is settled, from its settled parent; ties
    // go to the node (and the relaxation) found first, so the result is deterministic.
    heap.clear();
    for (j, node) in nodes.iter().enumerate().skip(1) {
        if node.depth == 1 {
            heap.push(Reverse((node.distance.to_bits(), j as u32)));
        }
    }
    while let Some(Reverse((bits, j))) = heap.pop() {
        let q = nodes[j as usize];
        if bits != q.distance.to_bits() {
            continue; // stale
        }
        let xq = mesh.position(q.vertex);
        if q.geodesic_parent != 0 {
            let p = nodes[q.geodesic_parent as usize];
            let d = xq - mesh.position(p.vertex);
            let a = p.rotation.rotate(frames.direction(p.vertex, d));
            let node = &mut nodes[j as usize];
            node.u = p.u + d.length() * a;
            node.rotation = a.rotate(conj(frames.direction(q.vertex, d)));
        }
        // Edge lengths are positive, so no relaxation from here lowers a settled node.
        for h in mesh.outgoing(q.vertex) {
            let Some(w) = map.get(mesh.head(h)) else {
                continue;
            };
            let nd = q.distance + frames.lengths[h as usize];
            let target = &mut nodes[w as usize];
            if w != 0 && nd < target.distance {
                target.distance = nd;
                target.geodesic_parent = j;
                heap.push(Reverse((nd.to_bits(), w)));
            }
        }
    }

    // The BFS-tree edges' directions, seen from their tails.
    for j in 1..nodes.len() {
        let node = nodes[j];
        if node.parent != 0 {
            let a = nodes[node.parent as usize];
            let d = mesh.position(node.vertex) - mesh.position(a.vertex);
            nodes[j].edge_direction = a.rotation.rotate(frames.direction(a.vertex, d));
        }
    }
}

/// The complex conjugate (the inverse rotation of a unit complex number).
#[inline]
pub(crate) fn conj(z: DVec2) -> DVec2 {
    DVec2::new(z.x, -z.y)
}
