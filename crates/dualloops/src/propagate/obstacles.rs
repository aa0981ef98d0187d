//! The M2-crossing constraint of the front propagation (paper section 5.1.1): "whiskers".
//!
//! A new loop may run along existing loops but never cross one on M2. Each existing
//! loop's pass through a vertex splits that vertex's one-ring into a left and a right
//! side (the loop's whiskers). A front label carries, for every pass at its vertex, a
//! flag saying from which side the path got onto the loop (two bits per pass); moving
//! along the loop keeps the flag, moving off it to the other side is refused. Loops on
//! the other M2 sheet are transversal: they may be crossed, but only at a vertex, never
//! run along (see [`crate::arrange`], which relies on it).
//!
//! Feature curves (paper section 6) are obstacles too: each is lifted to the M2 sheet
//! whose line follows its tangent, and no loop on that sheet may touch it, so that it
//! ends up inside a corridor between parallel loops, where an arc can follow it. Loops
//! of the other sheet cross it, at a vertex; no loop runs along a feature edge.

use crate::covering::Covering;
use crate::field::CrossField;
use crate::mesh::TriMesh;

use super::{BoundaryPath, Loop};

/// The most passes per vertex the flags can hold; further passes are not tracked (a
/// count of how often that happened is kept in [`Obstacles::untracked_passes`]).
pub const MAX_PASSES: usize = 32;

/// Flags of a front label: bits 2j and 2j + 1 say the path entered pass j of its vertex
/// from the left or the right.
pub type PassFlags = u64;

const LEFT: u64 = 0b01;
const RIGHT: u64 = 0b10;

/// One pass of an existing loop through a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pass {
    /// The vertex before and after this one along the loop.
    prev: u32,
    next: u32,
    /// The ring ranks of the half-edges to `prev` and `next` around the vertex.
    rank_prev: u8,
    rank_next: u8,
    /// Which loop and where along it.
    loop_id: u32,
    position: u32,
    len: u32,
    /// The loop's M2 sheet here.
    m2: u8,
    /// Its M4 sheet here (the direction it heads in).
    m4: u8,
}

/// The existing loops as obstacles for new ones.
#[derive(Debug, Clone)]
pub struct Obstacles {
    passes: Vec<Vec<Pass>>,
    /// Whether a loop vertex lies within `radius` edges (so supports from here may meet
    /// a loop and must be checked).
    near: Vec<bool>,
    radius: u32,
    ring_rank: Vec<u8>,
    loops: u32,
    untracked: usize,
    apart: bool,
    /// Per vertex: bit m is set if no loop on M2 sheet m may visit it (a feature curve
    /// with that sheet's line passes it).
    feature_sheets: Vec<u8>,
    /// Per edge: on a feature curve, so no loop runs along it.
    feature_edge: Vec<bool>,
    has_features: bool,
    /// Per vertex, whether a dual path ends there (empty until a path is added).
    path_ends: Vec<bool>,
}

impl Obstacles {
    /// No loops yet. `radius` is the k of the propagation graph: supports of edges out
    /// of a vertex stay within that many edges of it.
    pub fn new(mesh: &TriMesh, radius: u32) -> Obstacles {
        let mut ring_rank = vec![0u8; mesh.n_halfedges()];
        for v in 0..mesh.n_vertices() as u32 {
            for (i, h) in mesh.outgoing(v).enumerate() {
                ring_rank[h as usize] = i.min(255) as u8;
            }
        }
        Obstacles {
            passes: vec![Vec::new(); mesh.n_vertices()],
            near: vec![false; mesh.n_vertices()],
            radius,
            ring_rank,
            loops: 0,
            untracked: 0,
            apart: false,
            feature_sheets: vec![0; mesh.n_vertices()],
            feature_edge: vec![false; mesh.n_edges()],
            has_features: false,
            path_ends: Vec::new(),
        }
    }

    /// Makes the field's feature curves obstacles: each feature vertex is refused to
    /// loops on the M2 sheet whose line follows the curve there (both sheets at a
    /// corner where the curve turns), and no loop may run along a feature edge.
    /// `covering` must be `field`'s, on the mesh these obstacles are for.
    pub fn along_features(mut self, field: &CrossField, covering: &Covering) -> Obstacles {
        let mesh = field.mesh();
        let features = field.features();
        let mut vertices = Vec::new();
        let mut any = false;
        for e in features.edges() {
            if e as usize >= self.feature_edge.len() {
                continue;
            }
            self.feature_edge[e as usize] = true;
            any = true;
            let h = mesh.edge_halfedge(e);
            for h in [Some(h), mesh.twin(h)].into_iter().flatten() {
                let v = mesh.tail(h);
                if covering.is_branch_point(v) {
                    continue;
                }
                let along = mesh.halfedge_vector(h).normalize_or_zero();
                let alignment = |s: u8| {
                    let k = covering.direction_in_face(h, s);
                    field.direction(h / 3, k).dot(along).abs()
                };
                let m2 = if alignment(0) >= alignment(1) { 0 } else { 1 };
                self.feature_sheets[v as usize] |= 1 << m2;
                vertices.push(v);
            }
        }
        self.has_features = any;
        vertices.sort_unstable();
        vertices.dedup();
        self.mark_near(mesh, &vertices);
        self
    }

    /// Whether a feature curve refuses loops on M4 sheet `s` at `v`.
    #[inline]
    fn feature_refuses(&self, v: u32, s: u8) -> bool {
        (self.feature_sheets[v as usize] >> (s % 2)) & 1 != 0
    }

    /// Keeps new loops apart from the existing ones: they may not touch a loop of their
    /// own M2 sheet at all (not even run along it), and may meet a transversal loop only
    /// at a vertex no other loop passes. Then no two loops share an edge, at most two
    /// pass any vertex, and every region of the arrangement is a set of triangles with
    /// room between its loops: what the layout's embedding needs.
    pub fn keep_apart(mut self, apart: bool) -> Obstacles {
        self.apart = apart;
        self
    }

    /// Whether loop positions at `v` on M4 sheet `s` are refused by
    /// [`Obstacles::keep_apart`] (always `false` without it).
    #[inline]
    pub fn refuses(&self, v: u32, s: u8) -> bool {
        let at = &self.passes[v as usize];
        self.feature_refuses(v, s)
            || (self.apart && (at.len() >= 2 || at.iter().any(|p| p.m2 == s % 2)))
    }

    /// Whether a loop may not start at `v` on M4 sheet `s`: on a loop of its M2 sheet,
    /// or, kept apart, on any loop (it could touch a transversal one there unnoticed).
    #[inline]
    pub fn refuses_start(&self, v: u32, s: u8) -> bool {
        self.occupied(v, s) || self.feature_refuses(v, s) || (self.apart && self.any_at(v))
    }

    /// Whether `lp` keeps apart from the loops added so far (see
    /// [`Obstacles::keep_apart`]; without it, only the feature curves are checked): no
    /// vertex it refuses, no feature edge run along, and every transversal loop it meets
    /// crossed, not touched.
    pub fn admits(&self, mesh: &TriMesh, lp: &Loop) -> bool {
        self.admits_curve(mesh, &lp.vertices, &lp.sheets, true)
    }

    /// Whether dual path `path` keeps apart from the curves added so far, as
    /// [`Obstacles::admits`] for a loop; its ends, on the boundary, hold no pass.
    pub fn admits_path(&self, mesh: &TriMesh, path: &BoundaryPath) -> bool {
        self.admits_curve(mesh, &path.vertices, &path.sheets, false)
    }

    /// [`Obstacles::admits`] for a closed or open curve.
    fn admits_curve(&self, mesh: &TriMesh, vertices: &[u32], sheets: &[u8], closed: bool) -> bool {
        let n = vertices.len();
        let steps = if closed { n } else { n.saturating_sub(1) };
        // An open curve's ends are on the boundary, where no pass is.
        let passes = if closed { 0..n } else { 1..n.saturating_sub(1) };
        if self.has_features {
            let on_feature = (0..steps).any(|i| {
                let (v, w) = (vertices[i], vertices[(i + 1) % n]);
                (passes.contains(&i) && self.feature_refuses(v, sheets[i]))
                    || mesh
                        .halfedge_between(v, w)
                        .is_some_and(|h| self.feature_edge[mesh.edge(h) as usize])
            });
            if on_feature {
                return false;
            }
        }
        if !self.apart {
            return true;
        }
        passes.into_iter().all(|i| {
            let (v, s) = (vertices[i], sheets[i]);
            if self.refuses(v, s) {
                return false;
            }
            let rank = |w: u32| {
                mesh.halfedge_between(v, w)
                    .map(|h| self.ring_rank[h as usize])
            };
            let (prev, next) = (vertices[(i + n - 1) % n], vertices[(i + 1) % n]);
            self.passes[v as usize]
                .iter()
                .all(|p| match (rank(prev), rank(next)) {
                    (Some(a), Some(b)) => self.crosses_along_field(p, a, b, s),
                    _ => false,
                })
        })
    }

    /// Whether `lp` keeps apart from itself (see [`Obstacles::keep_apart`]; always `true`
    /// without it): it passes no vertex more than twice, and where it passes one twice,
    /// the two passes are on different M2 sheets and cross there, neither touching nor
    /// sharing an edge.
    ///
    /// The search sees only the loops added before, not its own path, so a minimal loop
    /// can run over its own edges or touch itself; that pinches a region of the
    /// arrangement into lobes joined at a vertex, which no disc test on χ can see and no
    /// embedding can lay out.
    pub fn admits_itself(&self, mesh: &TriMesh, lp: &Loop) -> bool {
        self.admits_curve_itself(mesh, &lp.vertices, &lp.sheets, true)
    }

    /// [`Obstacles::admits_itself`] for a dual path (its interior vertices; its two
    /// ends are distinct boundary vertices, which nothing else of it visits).
    pub fn admits_path_itself(&self, mesh: &TriMesh, path: &BoundaryPath) -> bool {
        self.admits_curve_itself(mesh, &path.vertices, &path.sheets, false)
    }

    /// [`Obstacles::admits_itself`] for a closed or open curve.
    fn admits_curve_itself(
        &self,
        mesh: &TriMesh,
        vertices: &[u32],
        sheets: &[u8],
        closed: bool,
    ) -> bool {
        if !self.apart {
            return true;
        }
        let n = vertices.len();
        let mut order: Vec<usize> = if closed {
            (0..n).collect()
        } else {
            (1..n.saturating_sub(1)).collect()
        };
        order.sort_unstable_by_key(|&i| (vertices[i], i));
        let rank = |v: u32, w: u32| {
            mesh.halfedge_between(v, w)
                .map(|h| self.ring_rank[h as usize])
        };
        order
            .chunk_by(|&a, &b| vertices[a] == vertices[b])
            .all(|passes| match *passes {
                [_] => true,
                [i, j] => {
                    let v = vertices[i];
                    let (pj, nj) = (vertices[(j + n - 1) % n], vertices[(j + 1) % n]);
                    let Some(pass) = self.pass_at(mesh, vertices, sheets, i, 0) else {
                        return false;
                    };
                    let shares = [pass.prev, pass.next].iter().any(|&w| w == pj || w == nj);
                    let (Some(a), Some(b)) = (rank(v, pj), rank(v, nj)) else {
                        return false;
                    };
                    pass.m2 != sheets[j] % 2
                        && !shares
                        && self.crosses_along_field(&pass, a, b, sheets[j])
                }
                _ => false,
            })
    }

    /// Number of loops (and dual paths) added.
    pub fn n_loops(&self) -> usize {
        self.loops as usize
    }

    /// Passes beyond [`MAX_PASSES`] at one vertex, which the constraint cannot track.
    pub fn untracked_passes(&self) -> usize {
        self.untracked
    }

    /// Whether a loop passes within the graph radius of `v`.
    #[inline]
    pub fn near(&self, v: u32) -> bool {
        self.near[v as usize]
    }

    /// Adds a loop: from now on, fronts may not cross it on M2.
    pub fn add_loop(&mut self, mesh: &TriMesh, lp: &Loop) {
        self.add_curve(mesh, &lp.vertices, &lp.sheets, true);
    }

    /// Adds a dual path: from now on, fronts may not cross it on M2 either. Its two
    /// ends, on the boundary, hold no pass (no front enters the boundary but at an exit).
    pub fn add_path(&mut self, mesh: &TriMesh, path: &BoundaryPath) {
        self.add_curve(mesh, &path.vertices, &path.sheets, false);
        if self.path_ends.is_empty() {
            self.path_ends = vec![false; mesh.n_vertices()];
        }
        for v in path.ends() {
            if let Some(x) = self.path_ends.get_mut(v as usize) {
                *x = true;
            }
        }
    }

    /// Whether a dual path added so far ends at `v` (no other path may end there).
    #[inline]
    pub fn is_path_end(&self, v: u32) -> bool {
        self.path_ends.get(v as usize).copied().unwrap_or(false)
    }

    /// Adds the passes of a closed or open curve through its vertices (an open one's
    /// ends have none).
    fn add_curve(&mut self, mesh: &TriMesh, vertices: &[u32], sheets: &[u8], closed: bool) {
        self.mark_near(mesh, vertices);
        let n = vertices.len();
        let id = self.loops;
        self.loops += 1;
        let passes = if closed { 0..n } else { 1..n.saturating_sub(1) };
        for i in passes {
            let Some(pass) = self.pass_at(mesh, vertices, sheets, i, id) else {
                continue;
            };
            let list = &mut self.passes[vertices[i] as usize];
            if list.len() >= MAX_PASSES {
                self.untracked += 1;
                continue;
            }
            list.push(pass);
        }
    }

    /// The pass of the curve `vertices` (numbered `loop_id`, closed, or open with `i`
    /// not an end) through its vertex `i`, or `None` if its neighbours there share no
    /// edge with it.
    fn pass_at(
        &self,
        mesh: &TriMesh,
        vertices: &[u32],
        sheets: &[u8],
        i: usize,
        loop_id: u32,
    ) -> Option<Pass> {
        let n = vertices.len();
        let v = vertices[i];
        let prev = vertices[(i + n - 1) % n];
        let next = vertices[(i + 1) % n];
        let hp = mesh.halfedge_between(v, prev)?;
        let hn = mesh.halfedge_between(v, next)?;
        Some(Pass {
            prev,
            next,
            rank_prev: self.ring_rank[hp as usize],
            rank_next: self.ring_rank[hn as usize],
            loop_id,
            position: i as u32,
            len: n as u32,
            m2: sheets[i] % 2,
            m4: sheets[i] % 4,
        })
    }

    /// Whether an existing loop passes `v` on the M2 sheet of M4 sheet `s`.
    #[inline]
    pub fn occupied(&self, v: u32, s: u8) -> bool {
        self.passes[v as usize].iter().any(|p| p.m2 == s % 2)
    }

    /// Whether any loop passes `v`.
    #[inline]
    pub fn any_at(&self, v: u32) -> bool {
        !self.passes[v as usize].is_empty()
    }

    /// The flags after moving from `u` (M4 sheet `su`, flags `flags`) along half-edge
    /// `h` to `w = head(h)` (sheet `sw`), or `None` if the move crosses an existing loop
    /// on M2.
    #[inline]
    pub fn step(
        &self,
        mesh: &TriMesh,
        h: u32,
        su: u8,
        sw: u8,
        flags: PassFlags,
    ) -> Option<PassFlags> {
        let u = mesh.tail(h);
        let w = mesh.head(h);
        if self.has_features
            && (self.feature_edge[mesh.edge(h) as usize] || self.feature_refuses(w, sw))
        {
            return None;
        }
        let at_u = &self.passes[u as usize];
        let at_w = &self.passes[w as usize];
        if at_u.is_empty() && at_w.is_empty() {
            return Some(0);
        }
        if self.refuses(w, sw) {
            return None;
        }
        // Leaving passes at u for the side of w: only onto the side we came from.
        for (j, p) in at_u.iter().enumerate() {
            let along = w == p.prev || w == p.next;
            if p.m2 != su % 2 {
                // A transversal loop may be crossed, but not run along: then loops of
                // different M2 sheets meet only at single vertices, and every shared
                // edge holds parallel strands (which the arrangement orders exactly).
                if along {
                    return None;
                }
                // Kept apart, it must be crossed: leaving to the side we came from
                // would only touch it.
                let flag = (flags >> (2 * j)) & 0b11;
                if self.apart && flag != 0 {
                    let goes = self.side(p, self.ring_rank[h as usize]);
                    if goes == flag || !Self::turns_with_field(p, su, goes) {
                        return None;
                    }
                }
                continue;
            }
            let flag = (flags >> (2 * j)) & 0b11;
            if flag == 0 || along {
                continue;
            }
            if self.side(p, self.ring_rank[h as usize]) != flag {
                return None;
            }
        }
        // Entering or continuing along passes at w.
        let mut out = 0;
        let rank_u_at_w = match mesh.twin(h) {
            Some(t) => self.ring_rank[t as usize],
            None => mesh
                .halfedge_between(w, u)
                .map_or(0, |t| self.ring_rank[t as usize]),
        };
        for (j, p) in at_w.iter().enumerate() {
            if p.m2 != sw % 2 {
                if self.apart {
                    out |= self.side(p, rank_u_at_w) << (2 * j);
                }
                continue;
            }
            let flag = if u == p.prev || u == p.next {
                // Along the loop: keep the flag of the matching pass at u.
                at_u.iter()
                    .enumerate()
                    .find(|(_, q)| {
                        q.loop_id == p.loop_id
                            && q.m2 == su % 2
                            && ((q.position + 1) % q.len == p.position
                                || (p.position + 1) % p.len == q.position)
                    })
                    .map_or(0, |(i, _)| (flags >> (2 * i)) & 0b11)
            } else {
                self.side(p, rank_u_at_w)
            };
            out |= flag << (2 * j);
        }
        Some(out)
    }

    /// Whether [`Obstacles::step`] along `h` from sheet `su` to `sw` succeeds for some
    /// flags: `false` only for the refusals that hold whatever the flags (a refused
    /// vertex, running along a transversal loop).
    #[inline]
    pub fn may_step(&self, mesh: &TriMesh, h: u32, su: u8, sw: u8) -> bool {
        let u = mesh.tail(h);
        let w = mesh.head(h);
        if self.has_features
            && (self.feature_edge[mesh.edge(h) as usize] || self.feature_refuses(w, sw))
        {
            return false;
        }
        let at_u = &self.passes[u as usize];
        if at_u.is_empty() && self.passes[w as usize].is_empty() {
            return true;
        }
        if self.refuses(w, sw) {
            return false;
        }
        !at_u
            .iter()
            .any(|p| p.m2 != su % 2 && (w == p.prev || w == p.next))
    }

    /// Marks the vertices within `radius` edges of `vertices` as near a loop.
    fn mark_near(&mut self, mesh: &TriMesh, vertices: &[u32]) {
        let mut frontier: Vec<u32> = vertices.to_vec();
        let mut level = 0;
        for &v in &frontier {
            self.near[v as usize] = true;
        }
        let mut seen: std::collections::HashSet<u32> = frontier.iter().copied().collect();
        while level < self.radius && !frontier.is_empty() {
            let mut next = Vec::new();
            for &v in &frontier {
                for w in mesh.one_ring(v) {
                    if seen.insert(w) {
                        self.near[w as usize] = true;
                        next.push(w);
                    }
                }
            }
            frontier = next;
            level += 1;
        }
    }

    /// Whether a pass arriving from ring rank `from` and leaving to ring rank `to`,
    /// heading in the direction of M4 sheet `sheet`, crosses pass `p` (of the other M2
    /// sheet) at its vertex in the sense the field gives it (see
    /// [`Obstacles::turns_with_field`]).
    fn crosses_along_field(&self, p: &Pass, from: u8, to: u8, sheet: u8) -> bool {
        let goes = self.side(p, to);
        self.side(p, from) != goes && Self::turns_with_field(p, sheet, goes)
    }

    /// Whether a path heading in the direction of M4 sheet `sheet` that crosses pass `p`
    /// towards its side `goes` turns with the field. Sheet s + 1 is a quarter turn
    /// counter-clockwise from sheet s, to the left: a path on sheet `p.m4 + 1` crosses
    /// `p` from its right to its left. A crossing the other way round is a loop running
    /// against its own direction there (an edge path zig-zagging across another), and
    /// its corners turn against the field: the four regions around it break Theorem 4.1
    /// and the two loops cross again nearby, leaving a two-cornered sliver.
    #[inline]
    fn turns_with_field(p: &Pass, sheet: u8, goes: u64) -> bool {
        let quarter = (4 + sheet % 4 - p.m4) % 4;
        (quarter == 1) == (goes == LEFT)
    }

    /// Which side of pass `p` the neighbour at ring rank `rank` lies on.
    #[inline]
    fn side(&self, p: &Pass, rank: u8) -> u64 {
        // Left is counter-clockwise from the outgoing direction to the incoming one.
        let (a, b) = (p.rank_next, p.rank_prev);
        let inside = if a < b {
            rank > a && rank < b
        } else {
            rank > a || rank < b
        };
        if inside { LEFT } else { RIGHT }
    }
}
