//! The remesher's mutable half-edge mesh: explicit half-edges in twin pairs (`h ^ 1`),
//! boundary half-edges with no face linked in their loops, and the edits (split,
//! collapse, flip) with tombstones, compacted at the end.

use glam::DVec3;

use crate::mesh::{NONE, TriMesh};

/// A vertex that may move freely on the surface.
pub(crate) const FREE: u8 = 0;
/// A vertex on one feature or boundary curve: it slides along it.
pub(crate) const CURVE: u8 = 1;
/// A feature corner: it never moves and is never removed.
pub(crate) const CORNER: u8 = 2;

/// The mutable mesh. Edge `e` has half-edges `2e` and `2e + 1`.
#[derive(Debug, Clone)]
pub(crate) struct HalfEdgeMesh {
    pub(crate) pos: Vec<DVec3>,
    /// Per vertex: an outgoing half-edge, the outgoing boundary half-edge on the boundary;
    /// [`NONE`] once removed.
    pub(crate) vhe: Vec<u32>,
    /// Per vertex: [`FREE`], [`CURVE`] or [`CORNER`].
    pub(crate) kind: Vec<u8>,
    /// Per half-edge: the next one around its face (or boundary loop).
    pub(crate) next: Vec<u32>,
    pub(crate) prev: Vec<u32>,
    /// Per half-edge: its head vertex.
    pub(crate) to: Vec<u32>,
    /// Per half-edge: its face, [`NONE`] on the boundary side.
    pub(crate) face: Vec<u32>,
    /// Per face: one of its half-edges; [`NONE`] once removed.
    pub(crate) fhe: Vec<u32>,
    /// Per edge: the feature or boundary curve it lies on, [`NONE`] if none.
    pub(crate) curve: Vec<u32>,
    /// Per edge: still there.
    pub(crate) alive: Vec<bool>,
}

#[inline]
pub(crate) fn twin(h: u32) -> u32 {
    h ^ 1
}

impl HalfEdgeMesh {
    /// The mesh of `mesh`, with the curve of every edge (`NONE` for none) and the kind of
    /// every vertex.
    pub(crate) fn from_trimesh(mesh: &TriMesh, edge_curve: &[u32], kind: Vec<u8>) -> Self {
        let ne = mesh.n_edges();
        let nh = 2 * ne;
        let nf = mesh.n_faces();
        let nv = mesh.n_vertices();
        // The TriMesh half-edge 3f + i as ours: 2e for the edge's own half-edge, 2e + 1
        // for its twin.
        let map = |h: u32| {
            let e = mesh.edge(h);
            2 * e + u32::from(mesh.edge_halfedge(e) != h)
        };
        let mut next = vec![NONE; nh];
        let mut prev = vec![NONE; nh];
        let mut to = vec![NONE; nh];
        let mut face = vec![NONE; nh];
        let mut fhe = vec![NONE; nf];
        for f in 0..nf as u32 {
            for h in mesh.face_halfedges(f) {
                let m = map(h);
                next[m as usize] = map(mesh.next(h));
                prev[m as usize] = map(mesh.prev(h));
                to[m as usize] = mesh.head(h);
                face[m as usize] = f;
            }
            fhe[f as usize] = map(3 * f);
        }
        // Boundary half-edges: the outside of boundary edge a→b runs b→a.
        let mut out_boundary = vec![NONE; nv];
        for e in 0..ne as u32 {
            if mesh.is_boundary_edge(e) {
                let h = mesh.edge_halfedge(e);
                let o = 2 * e + 1;
                to[o as usize] = mesh.tail(h);
                out_boundary[mesh.head(h) as usize] = o;
            }
        }
        for e in 0..ne as u32 {
            if mesh.is_boundary_edge(e) {
                let o = 2 * e + 1;
                let n = out_boundary[to[o as usize] as usize];
                next[o as usize] = n;
                prev[n as usize] = o;
            }
        }
        let vhe = (0..nv as u32)
            .map(|v| {
                if out_boundary[v as usize] != NONE {
                    out_boundary[v as usize]
                } else {
                    map(mesh.vertex_halfedge(v))
                }
            })
            .collect();
        HalfEdgeMesh {
            pos: mesh.positions().to_vec(),
            vhe,
            kind,
            next,
            prev,
            to,
            face,
            fhe,
            curve: edge_curve.to_vec(),
            alive: vec![true; ne],
        }
    }

    #[inline]
    pub(crate) fn n_edges(&self) -> usize {
        self.alive.len()
    }

    #[inline]
    pub(crate) fn from(&self, h: u32) -> u32 {
        self.to[twin(h) as usize]
    }

    #[inline]
    pub(crate) fn is_boundary_he(&self, h: u32) -> bool {
        self.face[h as usize] == NONE
    }

    #[inline]
    pub(crate) fn is_boundary_edge(&self, e: u32) -> bool {
        self.is_boundary_he(2 * e) || self.is_boundary_he(2 * e + 1)
    }

    #[inline]
    pub(crate) fn is_boundary_vertex(&self, v: u32) -> bool {
        self.is_boundary_he(self.vhe[v as usize])
    }

    #[inline]
    pub(crate) fn vertex_alive(&self, v: u32) -> bool {
        self.vhe[v as usize] != NONE
    }

    /// The outgoing half-edges of `v`, in rotation order.
    pub(crate) fn outgoing(&self, v: u32) -> Outgoing<'_> {
        let start = self.vhe[v as usize];
        Outgoing {
            mesh: self,
            start,
            current: start,
            guard: 0,
        }
    }

    /// Number of edges at `v`.
    pub(crate) fn valence(&self, v: u32) -> usize {
        self.outgoing(v).count()
    }

    /// The half-edge from `a` to `b`, if any.
    pub(crate) fn find_halfedge(&self, a: u32, b: u32) -> Option<u32> {
        self.outgoing(a).find(|&h| self.to[h as usize] == b)
    }

    /// Points `vhe[v]` at its outgoing boundary half-edge, if it has one.
    fn adjust_outgoing(&mut self, v: u32) {
        let boundary = self.outgoing(v).find(|&h| self.is_boundary_he(h));
        if let Some(h) = boundary {
            self.vhe[v as usize] = h;
        }
    }

    /// The face's three vertices.
    pub(crate) fn face_vertices(&self, f: u32) -> [u32; 3] {
        let h = self.fhe[f as usize];
        let n = self.next[h as usize];
        [
            self.to[self.prev[h as usize] as usize],
            self.to[h as usize],
            self.to[n as usize],
        ]
    }

    fn new_edge(&mut self, curve: u32) -> u32 {
        let e = self.alive.len() as u32;
        self.alive.push(true);
        self.curve.push(curve);
        for _ in 0..2 {
            self.next.push(NONE);
            self.prev.push(NONE);
            self.to.push(NONE);
            self.face.push(NONE);
        }
        e
    }

    fn new_face(&mut self) -> u32 {
        self.fhe.push(NONE);
        (self.fhe.len() - 1) as u32
    }

    #[inline]
    fn link(&mut self, a: u32, b: u32) {
        self.next[a as usize] = b;
        self.prev[b as usize] = a;
    }

    /// Splits edge `e` at `p`; the new vertex is returned, a curve vertex if `e` lies on a
    /// curve. Each face at the edge is split in two by a new edge to its opposite vertex.
    pub(crate) fn split(&mut self, e: u32, p: DVec3) -> u32 {
        let h = 2 * e;
        let o = h + 1;
        let b = self.to[h as usize];
        let m = self.pos.len() as u32;
        self.pos.push(p);
        self.vhe.push(NONE);
        let curve = self.curve[e as usize];
        self.kind.push(if curve == NONE { FREE } else { CURVE });
        let t_edge = self.new_edge(curve);
        let t = 2 * t_edge; // m → b
        let to_ = t + 1; // b → m
        self.to[t as usize] = b;
        self.to[to_ as usize] = m;
        self.to[h as usize] = m; // h: a → m, o: m → a (its head a unchanged)

        // The side of h.
        let f1 = self.face[h as usize];
        let hn = self.next[h as usize];
        let hp = self.prev[h as usize];
        if f1 != NONE {
            // (a, b, c) → (a, m, c) and (m, b, c).
            let c = self.to[hn as usize];
            let ue = self.new_edge(NONE);
            let u = 2 * ue; // m → c
            let uo = u + 1; // c → m
            self.to[u as usize] = c;
            self.to[uo as usize] = m;
            let f3 = self.new_face();
            self.link(h, u);
            self.link(u, hp);
            self.link(hp, h);
            self.face[u as usize] = f1;
            self.fhe[f1 as usize] = h;
            self.link(t, hn);
            self.link(hn, uo);
            self.link(uo, t);
            self.face[t as usize] = f3;
            self.face[hn as usize] = f3;
            self.face[uo as usize] = f3;
            self.fhe[f3 as usize] = t;
        } else {
            self.link(h, t);
            self.link(t, hn);
            self.face[t as usize] = NONE;
        }
        // The side of o.
        let f2 = self.face[o as usize];
        let on = self.next[o as usize];
        let op = self.prev[o as usize];
        if f2 != NONE {
            // (b, a, d) → (m, a, d) and (b, m, d).
            let d = self.to[on as usize];
            let we = self.new_edge(NONE);
            let w = 2 * we; // d → m
            let wo = w + 1; // m → d
            self.to[w as usize] = m;
            self.to[wo as usize] = d;
            let f4 = self.new_face();
            self.link(o, on);
            self.link(on, w);
            self.link(w, o);
            self.face[w as usize] = f2;
            self.fhe[f2 as usize] = o;
            self.link(to_, wo);
            self.link(wo, op);
            self.link(op, to_);
            self.face[to_ as usize] = f4;
            self.face[wo as usize] = f4;
            self.face[op as usize] = f4;
            self.fhe[f4 as usize] = to_;
        } else {
            self.link(op, to_);
            self.link(to_, o);
            self.face[to_ as usize] = NONE;
        }
        // Vertex handles.
        self.vhe[m as usize] = if f1 == NONE { t } else { o };
        if self.vhe[b as usize] == o {
            self.vhe[b as usize] = to_;
        }
        m
    }

    /// Whether collapsing half-edge `h` (removing its tail, keeping its head) keeps the
    /// surface a manifold of the same topology: the link condition, and no face of the
    /// result doubled (no interior opposite vertex of valence 3, no boundary one of 2).
    pub(crate) fn collapse_is_topologically_ok(&self, h: u32) -> bool {
        let o = twin(h);
        let a = self.from(h);
        let b = self.to[h as usize];
        let boundary_edge = self.is_boundary_he(h) || self.is_boundary_he(o);
        // An interior edge between two boundary vertices would pinch the surface.
        if !boundary_edge && self.is_boundary_vertex(a) && self.is_boundary_vertex(b) {
            return false;
        }
        let mut opposite = [NONE; 2];
        for (k, side) in [h, o].into_iter().enumerate() {
            if !self.is_boundary_he(side) {
                opposite[k] = self.to[self.next[side as usize] as usize];
            }
        }
        for &x in opposite.iter().filter(|&&x| x != NONE) {
            let val = self.valence(x);
            let min = if self.is_boundary_vertex(x) { 3 } else { 4 };
            if val < min {
                return false;
            }
        }
        // Link condition: the common neighbours of a and b are exactly the opposite
        // vertices.
        let mut common = 0;
        for ha in self.outgoing(a) {
            let x = self.to[ha as usize];
            if x == b {
                continue;
            }
            if self.outgoing(b).any(|hb| self.to[hb as usize] == x) {
                if !opposite.contains(&x) {
                    return false;
                }
                common += 1;
            }
        }
        let expected = opposite.iter().filter(|&&x| x != NONE).count();
        if common != expected {
            return false;
        }
        // A component as small as a triangle or a tetrahedron stays.
        if boundary_edge && self.valence(a) <= 2 && self.valence(b) <= 2 {
            return false;
        }
        true
    }

    /// Collapses half-edge `h`: its tail is removed and its edges join its head, the faces
    /// at the edge vanish, and of each pair of edges that merge the survivor keeps the
    /// curve of either. The caller has checked [`Self::collapse_is_topologically_ok`].
    pub(crate) fn collapse(&mut self, h: u32) {
        let o = twin(h);
        let v0 = self.from(h);
        let v1 = self.to[h as usize];
        let hn = self.next[h as usize];
        let hp = self.prev[h as usize];
        let on = self.next[o as usize];
        let op = self.prev[o as usize];
        let fh = self.face[h as usize];
        let fo = self.face[o as usize];
        // Half-edges into v0 now end at v1.
        let incoming: Vec<u32> = self.outgoing(v0).map(twin).collect();
        for ih in incoming {
            self.to[ih as usize] = v1;
        }
        self.link(hp, hn);
        self.link(op, on);
        if fh != NONE {
            self.fhe[fh as usize] = hn;
        }
        if fo != NONE {
            self.fhe[fo as usize] = on;
        }
        if self.vhe[v1 as usize] == o {
            self.vhe[v1 as usize] = hn;
        }
        self.vhe[v0 as usize] = NONE;
        self.kind[v0 as usize] = FREE;
        self.alive[(h / 2) as usize] = false;
        if fh != NONE && self.next[self.next[hn as usize] as usize] == hn {
            self.remove_loop(hn);
        }
        if fo != NONE && self.next[self.next[on as usize] as usize] == on {
            self.remove_loop(on);
        }
        self.adjust_outgoing(v1);
    }

    /// Removes the two-sided face of `h0` and `next(h0)`: the edge of `h0` goes, the
    /// edge of `next(h0)` takes its place on the far side.
    fn remove_loop(&mut self, h0: u32) {
        let h1 = self.next[h0 as usize];
        let o0 = twin(h0);
        let o1 = twin(h1);
        let v0 = self.to[h0 as usize];
        let v1 = self.to[h1 as usize];
        let fh = self.face[h0 as usize];
        let fo = self.face[o0 as usize];
        let o0n = self.next[o0 as usize];
        let o0p = self.prev[o0 as usize];
        self.link(h1, o0n);
        self.link(o0p, h1);
        self.face[h1 as usize] = fo;
        self.vhe[v0 as usize] = h1;
        self.vhe[v1 as usize] = o1;
        if fo != NONE && self.fhe[fo as usize] == o0 {
            self.fhe[fo as usize] = h1;
        }
        if fh != NONE {
            self.fhe[fh as usize] = NONE;
        }
        let (e0, e1) = ((h0 / 2) as usize, (h1 / 2) as usize);
        if self.curve[e1] == NONE {
            self.curve[e1] = self.curve[e0];
        }
        self.alive[e0] = false;
        self.adjust_outgoing(v0);
        self.adjust_outgoing(v1);
    }

    /// Flips interior edge `e`: the diagonal of its two faces' quad changes. The caller
    /// checks that the new diagonal is not an edge already.
    pub(crate) fn flip(&mut self, e: u32) {
        let h = 2 * e;
        let o = h + 1;
        let a = self.from(h);
        let b = self.to[h as usize];
        let hn = self.next[h as usize];
        let hp = self.prev[h as usize];
        let on = self.next[o as usize];
        let op = self.prev[o as usize];
        let c = self.to[hn as usize];
        let d = self.to[on as usize];
        let f1 = self.face[h as usize];
        let f2 = self.face[o as usize];
        // (a, d, c) with on, h, hp; (b, c, d) with hn, o, op.
        self.to[h as usize] = c;
        self.to[o as usize] = d;
        self.link(on, h);
        self.link(h, hp);
        self.link(hp, on);
        self.link(hn, o);
        self.link(o, op);
        self.link(op, hn);
        self.face[on as usize] = f1;
        self.face[hp as usize] = f1;
        self.face[h as usize] = f1;
        self.face[hn as usize] = f2;
        self.face[op as usize] = f2;
        self.face[o as usize] = f2;
        self.fhe[f1 as usize] = h;
        self.fhe[f2 as usize] = o;
        if self.vhe[a as usize] == h {
            self.vhe[a as usize] = on;
        }
        if self.vhe[b as usize] == o {
            self.vhe[b as usize] = hn;
        }
    }

    /// The live vertices' positions and the live faces, renumbered in order, with the
    /// new index of each old vertex (`NONE` for removed ones) and the old index of each
    /// new face.
    pub(crate) fn compact(&self) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<u32>, Vec<u32>) {
        let mut new_index = vec![NONE; self.pos.len()];
        let mut positions = Vec::new();
        for v in 0..self.pos.len() as u32 {
            if self.vertex_alive(v) {
                new_index[v as usize] = positions.len() as u32;
                positions.push(self.pos[v as usize]);
            }
        }
        let mut triangles = Vec::new();
        let mut old_face = Vec::new();
        for f in 0..self.fhe.len() as u32 {
            if self.fhe[f as usize] != NONE {
                triangles.push(self.face_vertices(f).map(|v| new_index[v as usize]));
                old_face.push(f);
            }
        }
        (positions, triangles, new_index, old_face)
    }

    /// Checks the connectivity's invariants (for the tests): twins, cycles, faces of
    /// three, handles.
    #[cfg(test)]
    pub(crate) fn check(&self) -> Result<(), String> {
        for e in 0..self.n_edges() as u32 {
            if !self.alive[e as usize] {
                continue;
            }
            for h in [2 * e, 2 * e + 1] {
                let n = self.next[h as usize];
                if self.prev[n as usize] != h {
                    return Err(format!("prev(next({h})) != {h}"));
                }
                if !self.alive[(n / 2) as usize] {
                    return Err(format!("next({h}) is a removed edge"));
                }
                if self.from(n) != self.to[h as usize] {
                    return Err(format!("next({h}) does not start at its head"));
                }
                if self.face[n as usize] != self.face[h as usize] {
                    return Err(format!("next({h}) in another face"));
                }
                let f = self.face[h as usize];
                if f != NONE && self.next[self.next[n as usize] as usize] != h {
                    return Err(format!("face {f} is not a triangle"));
                }
                if self.face[h as usize] == NONE && self.face[twin(h) as usize] == NONE {
                    return Err(format!("edge {e} has no face"));
                }
            }
        }
        for v in 0..self.pos.len() as u32 {
            if !self.vertex_alive(v) {
                continue;
            }
            let h = self.vhe[v as usize];
            if !self.alive[(h / 2) as usize] || self.from(h) != v {
                return Err(format!("vertex {v}'s half-edge is not an outgoing one"));
            }
            let boundary = self.outgoing(v).filter(|&h| self.is_boundary_he(h)).count();
            if boundary > 1 {
                return Err(format!("vertex {v} is not manifold"));
            }
            if boundary == 1 && !self.is_boundary_he(h) {
                return Err(format!("vertex {v}'s half-edge is not its boundary one"));
            }
        }
        Ok(())
    }
}

/// The outgoing half-edges of a vertex.
pub(crate) struct Outgoing<'a> {
    mesh: &'a HalfEdgeMesh,
    start: u32,
    current: u32,
    guard: u32,
}

impl Iterator for Outgoing<'_> {
    type Item = u32;
    fn next(&mut self) -> Option<u32> {
        if self.current == NONE {
            return None;
        }
        let h = self.current;
        let n = twin(self.mesh.prev[h as usize]);
        self.guard += 1;
        // The guard only protects against a broken structure (never seen in the tests).
        self.current = if n == self.start || self.guard > 1 << 16 {
            NONE
        } else {
            n
        };
        Some(h)
    }
}
