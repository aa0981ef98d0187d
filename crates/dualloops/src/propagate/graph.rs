//! The propagation graph P (paper 5.1 and 5.1.1): see [`PropagationGraph`].

use std::f64::consts::{FRAC_PI_2, TAU};
use std::ops::Range;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::expmap::{DiskNode, DiskScratch, VertexFrames, conj, exp_map_disk};
use crate::covering::Covering;
use crate::field::CrossField;
use crate::mesh::{NONE, TriMesh};

/// The largest k of the k-disk ([`PropagationOptions::k_ring`] is clamped to
/// `1..=MAX_K_RING`); it only bounds memory (a disk has about 3k² + 3k vertices).
pub const MAX_K_RING: u32 = 16;

/// The largest mesh [`PropagationGraph::new`] accepts, in vertices (targets share their
/// `u32` with the 2-bit transition).
pub const MAX_VERTICES: usize = 1 << 30;

/// The value of [`PropagationGraph::sheet`] for a dropped edge.
pub const DROPPED: u8 = 4;

/// Options of the propagation graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PropagationOptions {
    /// The anisotropy α ≥ 1 of c_α. Default: `30.0`. Clamped to `[1, 10⁶]`; NaN counts
    /// as 1.
    pub alpha: f64,
    /// The k of the k-disk. Default: `4`. Clamped to `1..=`[`MAX_K_RING`].
    pub k_ring: u32,
}

impl Default for PropagationOptions {
    fn default() -> Self {
        PropagationOptions {
            alpha: 30.0,
            k_ring: 4,
        }
    }
}

impl PropagationOptions {
    /// α as used: clamped to `[1, 10⁶]`, NaN as 1 (an infinite α would turn aligned edges'
    /// 0 · ∞ into NaN weights).
    fn alpha_clamped(&self) -> f64 {
        if self.alpha.is_nan() {
            1.0
        } else {
            self.alpha.clamp(1.0, 1e6)
        }
    }
}

/// The hot part of an edge, read by every relaxation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Arc {
    /// `target << 2 | transition`.
    head: u32,
    /// w(e) = c_α(e); infinite for a dropped edge.
    weight: f32,
}

/// The support of an edge: its last half-edge and the edge of the support's prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Link {
    last_halfedge: u32,
    /// The edge (tail → parent of target) or [`NONE`] for a one-ring edge.
    prefix: u32,
}

/// The propagation graph P on M4: a directed graph on lifted vertices (v, s) whose edges
/// join each non-singular vertex to its k-disk, weighted by c_α and restricted to the
/// admissible sheet.
///
/// P connects every non-singular vertex v to every vertex w of its k-disk (BFS distance
/// 1..=k in the mesh's 1-skeleton, never through a branch point). The edge's *support*
/// is the BFS-tree path of half-edges from v to w (a shortest path in edge count, as
/// the paper asks; neighbours visited in [`TriMesh::outgoing`] order). Its 2D vector
/// ē = u(w) − u(v) comes from the discrete exponential map of v's k-disk
/// (formulation: [`exponential_map`]; geodesic polar coordinates for the one-ring, the
/// upwind update along shortest paths by length beyond it, vertex frames transported
/// along the way).
///
/// # Field direction and admissibility
///
/// Along a support half-edge h_i (tail sheet s_i, where s_1 = 0 at v and
/// s_{i+1} = [`Covering::step`]`(h_i, s_i)`), the field direction of sheet s_i is the
/// direction [`Covering::direction_in_face`] in each of the edge's faces; θ_i is the
/// signed angle from that direction to the mesh edge, measured in each face about its
/// normal and averaged over the two faces (they agree up to the field's change across
/// the edge, which is below 45° by construction of the matching). In v's plane the
/// direction of support edge i is the mesh edge's direction, seen from its tail w_{i−1}
/// (its direction in w_{i−1}'s tangent plane, carried into v's plane by that vertex's
/// frame rotation), turned by −θ_i: θ_i is an angle against the edge, so it is applied to
/// the edge's own local direction rather than to u(w_i) − u(w_{i−1}), which mixes the
/// errors of two map positions (on a flat region the two coincide). F(e) is the average
/// of these unit directions weighted by |(u(w_i) − u(w_{i−1})) · ê| (the lengths of the
/// support edges' projections onto e), normalised.
///
/// θ(e) is the signed angle from F(e) to ē (counter-clockwise seen from outside). The
/// direction of sheet s is F(e) turned by s · 90°, so e is admissible for exactly one
/// tail sheet: the s with θ(e) − s · 90° ∈ [−45°, 45°). Its weight is
/// w(e) = c_α(e) = |ē| √(cos²θ_s + α² sin²θ_s), the paper's
/// √((ē·F)² + α²(|ē|² − (ē·F)²)) for the sheet-s direction F. An edge whose angle is
/// undefined (ē = 0, or support directions that cancel) is *dropped*: it is stored only
/// because longer supports may run through it (see below), and no search sees it.
///
/// The lifted graph: from (v, s) the edges [`PropagationGraph::edges`]`(v, s)` go to
/// (target, (s + transition) mod 4), transition = [`Covering::follow`]`(support, 0)`.
///
/// # Storage
///
/// Compressed rows by tail vertex, 16 bytes per edge in two arrays: the hot one read by
/// every relaxation (target and transition packed in one `u32`, the weight as `f32`),
/// and the support, encoded as the last half-edge plus the index of the *prefix* edge
/// (v → parent(w)), [`NONE`] when w is a neighbour of v; supports are rebuilt by walking
/// prefixes (at most k steps). Within a vertex's row the edges are sorted by (sheet,
/// target), sheet 4 standing for the dropped edges, and `offsets` (5 per vertex) delimit
/// the five sub-ranges, so a search on sheet s scans only its own ~¼ of the row.
///
/// On a boundary only existing half-edges are walked: the one-ring of a boundary
/// vertex, as seen by the BFS, lacks the neighbour joined to it only by an incoming
/// boundary half-edge. The layout pipeline works on closed surfaces, where this never
/// happens.
///
/// Edges are numbered `0..n_edges()` (as `u32`), grouped by tail vertex and, within a
/// vertex, by sheet then target.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PropagationGraph {
    n_vertices: usize,
    alpha: f64,
    k_ring: u32,
    /// `offsets[5 v + s]..offsets[5 v + s + 1]`: the edges of (v, s), s = 4 the dropped
    /// ones; `5 n_vertices + 1` entries.
    offsets: Vec<u32>,
    arcs: Vec<Arc>,
    links: Vec<Link>,
}

/// A vertex of a k-disk placed in the plane by the discrete exponential map (see
/// [`exponential_map`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskPoint {
    /// The mesh vertex.
    pub vertex: u32,
    /// The BFS distance from the centre (0 for the centre itself).
    pub depth: u32,
    /// The index of its BFS-tree parent in the list; `None` for the centre.
    pub parent: Option<usize>,
    /// The half-edge from the parent's vertex to this one; `None` for the centre.
    pub halfedge: Option<u32>,
    /// The position in the centre's tangent plane (the centre is at the origin; the
    /// first axis is the centre's first outgoing edge, projected).
    pub position: DVec2,
}

/// The k-disk of `v` mapped to v's tangent plane, exactly as [`PropagationGraph::new`]
/// maps it: the centre first, then BFS order (neighbours in
/// [`TriMesh::outgoing`] order, branch points never entered). A branch point's disk is
/// itself only; an out-of-range `v` gives an empty list. `k` is clamped to
/// `0..=`[`MAX_K_RING`]. Parents and half-edges are those of the BFS tree (the graph's
/// supports); positions are developed along shortest paths by length (see the module
/// documentation).
///
/// Computes the frames of all vertices each time: meant for inspection and tests.
///
/// # Formulation
///
/// After Schmidt, Grimm and Wyvill 2006 ("Interactive decal compositing with discrete
/// exponential maps").
///
/// Every vertex q has a tangent frame (t1_q, t2_q): the normal n_q is the area-weighted
/// sum of its face normals, t1_q the first outgoing edge ([`TriMesh::vertex_halfedge`])
/// projected into the tangent plane, t2_q = n_q × t1_q (counter-clockwise seen from
/// outside, like the faces). `ang_q(d)` is the polar angle of a 3D vector d projected
/// into that plane.
///
/// The disk of v is the set of vertices at BFS distance ≤ k in the 1-skeleton (branch
/// points never entered, neighbours in [`TriMesh::outgoing`] order); its BFS tree gives
/// the supports of the propagation graph. The map itself follows a second tree on the
/// same vertices, the *geodesic tree*: Dijkstra by 3D edge length from v, within the
/// disk. (The BFS tree would do as well on a flat region, but its paths may wander off
/// and come back, and developing such a path on a curved surface misplaces its end by
/// several percent; shortest paths are what Schmidt et al.'s upwind order follows.)
/// Every node w gets its 2D position u(w) in v's plane and the angle R_w of the rotation
/// that maps w's frame into v's:
///
/// * v itself: u = 0, R = 0.
/// * A neighbour w of v (geodesic polar coordinates; its geodesic parent is always v):
///   u(w) = |x_w − x_v| (cos φ_w, sin φ_w), where φ_w is the sum of v's corner angles
///   from the first outgoing edge to w, scaled so that the corner angles of an interior
///   vertex sum to 2π (a boundary vertex keeps its angles). R_w = φ_w − ang_w(x_w − x_v):
///   the edge makes the same angle with both frames, i.e. frames are transported along
///   the edge (discrete Levi-Civita transport).
/// * A farther w with geodesic parent q (the upwind update): with d = x_w − x_q,
///   a = R_q + ang_q(d) is the edge's direction in v's plane, u(w) = u(q) + |d| (cos a,
///   sin a) and R_w = a − ang_w(d).
///
/// Angles are carried as unit complex numbers (e^{iR} etc.), so the map needs no
/// trigonometry beyond the one-ring's polar angles.
///
/// Tree edges keep their 3D length exactly (only their direction is projected), so
/// |u(w) − u(q)| = |x_w − x_q|; on a flat region the map is an isometry (to rounding).
///
/// Each node also records the direction, in v's plane, of the BFS-tree edge (a → w)
/// into it as seen from its tail: φ_w if a = v, else R_a + ang_a(x_w − x_a). Directions
/// measured against that edge (the field's) are thus carried into v's plane by a's
/// frame alone.
pub fn exponential_map(field: &CrossField, covering: &Covering, v: u32, k: u32) -> Vec<DiskPoint> {
    let mesh = field.mesh();
    if v as usize >= mesh.n_vertices() {
        return Vec::new();
    }
    let frames = VertexFrames::new(mesh);
    let mut scratch = DiskScratch::default();
    exp_map_disk(mesh, covering, &frames, v, k.min(MAX_K_RING), &mut scratch);
    scratch
        .nodes
        .iter()
        .map(|n| DiskPoint {
            vertex: n.vertex,
            depth: n.depth,
            parent: (n.parent != NONE).then_some(n.parent as usize),
            halfedge: (n.halfedge != NONE).then_some(n.halfedge),
            position: n.u,
        })
        .collect()
}

impl PropagationGraph {
    /// Builds the graph of a cross field's covering (in parallel; the result does not
    /// depend on the number of threads).
    ///
    /// # Panics
    ///
    /// If the mesh has more than [`MAX_VERTICES`] vertices or the graph more than
    /// `u32::MAX` edges (both far beyond what fits in memory: ~1 KB per vertex).
    pub fn new(
        field: &CrossField,
        covering: &Covering,
        options: &PropagationOptions,
    ) -> PropagationGraph {
        let mesh = field.mesh();
        let n = mesh.n_vertices();
        assert!(
            n <= MAX_VERTICES,
            "propagation graph: {n} vertices, at most {MAX_VERTICES} supported"
        );
        let alpha = options.alpha_clamped();
        let k_ring = options.k_ring.clamp(1, MAX_K_RING);
        let context = Context {
            mesh,
            covering,
            frames: VertexFrames::new(mesh),
            edge_angle: edge_field_angles(field, covering),
            alpha,
            k_ring,
        };
        // Per-vertex rows in parallel; `collect` keeps vertex order, and each row is
        // computed sequentially from the vertex alone, so the concatenation below is the
        // same for any thread count.
        let rows: Vec<Row> = (0..n as u32)
            .into_par_iter()
            .map_init(RowScratch::default, |scratch, v| context.row(v, scratch))
            .collect();

        let total: usize = rows.iter().map(|r| r.arcs.len()).sum();
        assert!(
            total < u32::MAX as usize,
            "propagation graph: {total} edges, at most {} supported",
            u32::MAX - 1
        );
        let mut offsets = Vec::with_capacity(5 * n + 1);
        let mut arcs = Vec::with_capacity(total);
        let mut links = Vec::with_capacity(total);
        for row in rows {
            // In range by the assertion on the total.
            let base = arcs.len() as u32;
            let mut start = base;
            for count in row.counts {
                offsets.push(start);
                start += count;
            }
            arcs.extend_from_slice(&row.arcs);
            links.extend(row.links.iter().map(|l| Link {
                last_halfedge: l.last_halfedge,
                prefix: if l.prefix == NONE {
                    NONE
                } else {
                    base + l.prefix
                },
            }));
        }
        offsets.push(arcs.len() as u32);
        PropagationGraph {
            n_vertices: n,
            alpha,
            k_ring,
            offsets,
            arcs,
            links,
        }
    }

    /// The number of mesh vertices (lifted vertices: four times as many).
    #[inline]
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// The number of edges, dropped ones included: every `e < n_edges()` is an edge
    /// index, so per-edge arrays of this length cover all of them.
    #[inline]
    pub fn n_edges(&self) -> usize {
        self.arcs.len()
    }

    /// The number of dropped edges (degenerate angle; kept only as support prefixes).
    pub fn n_dropped_edges(&self) -> usize {
        (0..self.n_vertices as u32)
            .map(|v| self.dropped_edges(v).len())
            .sum()
    }

    /// α of the weights (after clamping).
    #[inline]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// k of the k-disk (after clamping).
    #[inline]
    pub fn k_ring(&self) -> u32 {
        self.k_ring
    }

    /// The edges leaving lifted vertex (`v`, `s`): those admissible for sheet `s` of `v`,
    /// sorted by target. Empty for a branch point.
    ///
    /// Panics if `v ≥ n_vertices()` or `s > 3`.
    #[inline]
    pub fn edges(&self, v: u32, s: u8) -> Range<u32> {
        assert!(s < 4, "sheet {s} out of range");
        let i = 5 * v as usize + usize::from(s);
        self.offsets[i]..self.offsets[i + 1]
    }

    /// All edges leaving `v` on any sheet, dropped ones included (in the order of
    /// sheets 0, 1, 2, 3, then the dropped ones).
    #[inline]
    pub fn vertex_edges(&self, v: u32) -> Range<u32> {
        let i = 5 * v as usize;
        self.offsets[i]..self.offsets[i + 5]
    }

    /// The dropped edges leaving `v`: in the k-disk but with an undefined angle, so on
    /// no sheet; they exist only as prefixes of longer supports.
    #[inline]
    pub fn dropped_edges(&self, v: u32) -> Range<u32> {
        let i = 5 * v as usize + 4;
        self.offsets[i]..self.offsets[i + 1]
    }

    /// The head vertex of edge `e`.
    #[inline]
    pub fn target(&self, e: u32) -> u32 {
        self.arcs[e as usize].head >> 2
    }

    /// The sheet change along `e`: sheet s at its tail arrives as sheet
    /// (s + transition) mod 4 at its target.
    #[inline]
    pub fn transition(&self, e: u32) -> u8 {
        (self.arcs[e as usize].head & 3) as u8
    }

    /// The weight w(e) = c_α(e) of `e` (+∞ for a dropped edge).
    #[inline]
    pub fn weight(&self, e: u32) -> f32 {
        self.arcs[e as usize].weight
    }

    /// The tail sheet for which `e` is admissible, or [`DROPPED`]. A binary search over
    /// the offsets (O(log V)): searches know the sheet already.
    pub fn sheet(&self, e: u32) -> u8 {
        (self.slot(e) % 5) as u8
    }

    /// The tail vertex of `e` (a binary search, like [`PropagationGraph::sheet`]).
    pub fn tail(&self, e: u32) -> u32 {
        (self.slot(e) / 5) as u32
    }

    /// The (vertex, sheet) slot whose range holds `e`: the last one starting at or
    /// before `e` (empty slots before it start there too, the next one starts after).
    fn slot(&self, e: u32) -> usize {
        assert!((e as usize) < self.arcs.len(), "edge {e} out of range");
        self.offsets.partition_point(|&o| o <= e) - 1
    }

    /// The last half-edge of `e`'s support (the one arriving at its target).
    #[inline]
    pub fn last_halfedge(&self, e: u32) -> u32 {
        self.links[e as usize].last_halfedge
    }

    /// The edge whose support is `e`'s minus its last half-edge (same tail, to the
    /// target's BFS parent), `None` for a one-ring edge. It may be a dropped edge.
    #[inline]
    pub fn prefix(&self, e: u32) -> Option<u32> {
        let p = self.links[e as usize].prefix;
        (p != NONE).then_some(p)
    }

    /// The number of half-edges of `e`'s support (the BFS distance of its ends).
    pub fn support_len(&self, e: u32) -> usize {
        let mut n = 1;
        let mut cur = e;
        while let Some(p) = self.prefix(cur) {
            n += 1;
            cur = p;
        }
        n
    }

    /// Appends the support of `e` to `out`: the half-edges of the mesh path from its
    /// tail to its target, in order (each starting where the previous one ends).
    pub fn support(&self, e: u32, out: &mut Vec<u32>) {
        let start = out.len();
        let mut cur = Some(e);
        while let Some(c) = cur {
            out.push(self.last_halfedge(c));
            cur = self.prefix(c);
        }
        out[start..].reverse();
    }

    /// The heap memory of the graph plus its own size, in bytes.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.offsets.capacity() * std::mem::size_of::<u32>()
            + self.arcs.capacity() * std::mem::size_of::<Arc>()
            + self.links.capacity() * std::mem::size_of::<Link>()
    }
}

/// e^{iθ} for the angle θ of every half-edge h: from the direction of sheet 0 of
/// `tail(h)` to the edge, counter-clockwise in its faces, averaged over its two faces.
/// For sheet s the angle is θ − s · π/2.
fn edge_field_angles(field: &CrossField, covering: &Covering) -> Vec<DVec2> {
    let mesh = field.mesh();
    // Angle from direction k of the field in face f to vector d.
    let relative = |f: u32, d: DVec3, k: u8| {
        let e1 = field.frame(f);
        let e2 = mesh.face_normal(f).cross(e1);
        d.dot(e2).atan2(d.dot(e1)) - field.angle(f) - f64::from(k) * FRAC_PI_2
    };
    (0..mesh.n_halfedges() as u32)
        .into_par_iter()
        .map(|h| {
            let d = mesh.halfedge_vector(h);
            let a = relative(mesh.face(h), d, covering.direction_in_face(h, 0));
            let theta = match mesh.twin(h) {
                // In the face across, the tail's corner is the half-edge after the twin.
                Some(t) => {
                    let n = mesh.next(t);
                    let b = relative(mesh.face(t), d, covering.direction_in_face(n, 0));
                    a + 0.5 * wrap_pi(b - a)
                }
                None => a,
            };
            DVec2::from_angle(theta)
        })
        .collect()
}

/// `z` turned by `s` quarter turns counter-clockwise (exactly: i^s z).
#[inline]
fn quarter_turns(z: DVec2, s: u8) -> DVec2 {
    match s % 4 {
        0 => z,
        1 => DVec2::new(-z.y, z.x),
        2 => -z,
        _ => DVec2::new(z.y, -z.x),
    }
}

/// The sheet s whose sector holds `z` = r e^{iθ}, i.e. θ − s · π/2 ∈ [−π/4, π/4), with
/// z turned back by s quarter turns; `None` for zero or NaN.
#[inline]
fn sector(z: DVec2) -> Option<(u8, DVec2)> {
    (0..4u8).find_map(|s| {
        let zs = quarter_turns(z, 4 - s);
        (-zs.x <= zs.y && zs.y < zs.x).then_some((s, zs))
    })
}

/// Maps an angle to [−π, π] (to (−π, π] up to rounding).
#[inline]
fn wrap_pi(a: f64) -> f64 {
    a - TAU * (a / TAU).round()
}

/// What every row needs.
struct Context<'a> {
    mesh: &'a TriMesh,
    covering: &'a Covering,
    frames: VertexFrames,
    /// e^{iθ} of every half-edge (see [`edge_field_angles`]).
    edge_angle: Vec<DVec2>,
    alpha: f64,
    k_ring: u32,
}

/// The edges of one tail vertex, prefixes indexing the row.
struct Row {
    counts: [u32; 5],
    arcs: Vec<Arc>,
    links: Vec<Link>,
}

/// Reusable per-thread buffers of [`Context::row`].
#[derive(Default)]
struct RowScratch {
    disk: DiskScratch,
    /// Per disk node: the 2D tree step into it and the unit field direction along it.
    steps: Vec<(DVec2, DVec2)>,
    /// (sheet or DROPPED, target, node) of every edge, to be sorted.
    order: Vec<(u8, u32, u32)>,
    /// Per disk node: its edge's index in the sorted row.
    position: Vec<u32>,
    /// Per disk node: its edge's weight.
    weights: Vec<f32>,
}

impl Context<'_> {
    /// The edges of tail vertex `v`.
    fn row(&self, v: u32, scratch: &mut RowScratch) -> Row {
        let empty = Row {
            counts: [0; 5],
            arcs: Vec::new(),
            links: Vec::new(),
        };
        if self.covering.is_branch_point(v) {
            return empty;
        }
        exp_map_disk(
            self.mesh,
            self.covering,
            &self.frames,
            v,
            self.k_ring,
            &mut scratch.disk,
        );
        let RowScratch {
            disk,
            steps,
            order,
            position,
            weights,
        } = scratch;
        let nodes: &[DiskNode] = &disk.nodes;
        if nodes.len() <= 1 {
            return empty;
        }

        // The support edge into each node: its 2D step u(w) − u(parent) (for the
        // projection weights) and the 2D direction of the tail sheet's field along it:
        // the edge's direction seen from its tail, rotated by −θ_i = −θ + s · π/2.
        steps.clear();
        steps.extend(nodes.iter().map(|n| {
            if n.parent == NONE {
                return (DVec2::ZERO, DVec2::ZERO);
            }
            let tail = &nodes[n.parent as usize];
            let back = conj(self.edge_angle[n.halfedge as usize]);
            let dir = quarter_turns(n.edge_direction.rotate(back), tail.sheet);
            (n.u - tail.u, dir)
        }));

        weights.clear();
        weights.resize(nodes.len(), f32::INFINITY);
        order.clear();
        for (j, node) in nodes.iter().enumerate().skip(1) {
            let key = match self.sheet_and_weight(nodes, steps, j) {
                Some((s, w)) => {
                    weights[j] = w;
                    s
                }
                None => DROPPED,
            };
            order.push((key, node.vertex, j as u32));
        }
        // Targets are distinct, so this order is total and the sort deterministic.
        order.sort_unstable();

        position.clear();
        position.resize(nodes.len(), NONE);
        for (i, &(_, _, j)) in order.iter().enumerate() {
            position[j as usize] = i as u32;
        }
        let mut counts = [0u32; 5];
        let mut arcs = Vec::with_capacity(order.len());
        let mut links = Vec::with_capacity(order.len());
        for &(key, target, j) in order.iter() {
            counts[usize::from(key)] += 1;
            let node = &nodes[j as usize];
            arcs.push(Arc {
                head: (target << 2) | u32::from(node.sheet),
                weight: weights[j as usize],
            });
            links.push(Link {
                last_halfedge: node.halfedge,
                prefix: if node.parent == 0 {
                    NONE
                } else {
                    position[node.parent as usize]
                },
            });
        }
        Row {
            counts,
            arcs,
            links,
        }
    }

    /// The admissible sheet and weight of the edge from the centre to disk node `j`, or
    /// `None` when its angle is undefined.
    fn sheet_and_weight(
        &self,
        nodes: &[DiskNode],
        steps: &[(DVec2, DVec2)],
        j: usize,
    ) -> Option<(u8, f32)> {
        let e = nodes[j].u;
        let len = e.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let unit = e / len;
        // F(e): the support directions weighted by the steps' projections onto e.
        let mut sum = DVec2::ZERO;
        let mut total = 0.0;
        let mut cur = j;
        while cur != 0 {
            let (step, dir) = steps[cur];
            let w = step.dot(unit).abs();
            sum += w * dir;
            total += w;
            cur = nodes[cur].parent as usize;
        }
        let norm = sum.length();
        // Directions that (nearly) cancel leave no meaningful average.
        if !(norm > 1e-9 * total && norm.is_finite()) {
            return None;
        }
        let f = sum / norm;
        // z = |ē| e^{iθ}, θ the angle from F(e) to ē.
        let z = DVec2::new(f.dot(e), f.perp_dot(e));
        let (sheet, zs) = sector(z)?;
        let (cos, sin) = (zs.x / len, zs.y / len);
        let weight = len * (cos * cos + self.alpha * self.alpha * sin * sin).sqrt();
        Some((sheet, weight as f32))
    }
}
