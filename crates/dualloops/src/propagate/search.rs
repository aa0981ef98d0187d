//! Minimal admissible loops: anisotropic Dijkstra on the lifted propagation graph
//! (paper section 5.1).
//!
//! The front starts at a lifted vertex (p, s) of M4 and the minimal loop through it is
//! found when the front comes back to (p, s). Every edge of P is admissible for exactly
//! one sheet of its tail, so from (v, s) only the edges of `edges(v, s)` are scanned.

use std::cmp::Reverse;

use radix_heap::RadixHeapMap;
use rayon::prelude::*;

use super::uncross::resolve_self_crossings;
use super::{BoundaryExits, Obstacles, PassFlags, PropagationGraph};
use crate::covering::Covering;
use crate::mesh::{NONE, TriMesh};

/// A closed, admissible loop on M4, embedded in the mesh's 1-skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// The mesh vertices of the closed edge path, in order; the first is not repeated at
    /// the end. Consecutive vertices (and the last and the first) share a mesh edge.
    ///
    /// This path (with `sheets`) is authoritative: small self crossings on M2 of the
    /// path as found are resolved by reconnecting it (paper section 5.1.1), after which
    /// `graph_edges` and `corners` no longer describe it exactly.
    pub vertices: Vec<u32>,
    /// The M4 sheet at each vertex.
    pub sheets: Vec<u8>,
    /// The propagation-graph edges the loop was found along (before any self crossings
    /// were resolved; they chain from `start` back to it on M4 and add up to `cost`).
    pub graph_edges: Vec<u32>,
    /// Where each graph edge starts: indices into `vertices` (after removing retraced
    /// steps a corner moves to the next remaining vertex). Approximate once self
    /// crossings were resolved: they are then merely kept in range.
    pub corners: Vec<u32>,
    /// The lifted vertex the loop was searched from: its first graph edge starts there.
    pub start: (u32, u8),
    /// Its c_α cost.
    pub cost: f64,
}

impl Loop {
    /// The loop's length as found: the sum of the chords of its graph edges. (The
    /// embedded edge path zig-zags along mesh edges and is longer, by up to ~15 % on a
    /// regular triangulation; see [`Loop::edge_path_length`].)
    pub fn length(&self, mesh: &TriMesh) -> f64 {
        let n = self.corners.len();
        (0..n)
            .map(|i| {
                let a = self.vertices[self.corners[i] as usize];
                let b = self.vertices[self.corners[(i + 1) % n] as usize];
                mesh.position(a).distance(mesh.position(b))
            })
            .sum()
    }

    /// The length of the embedded edge path.
    pub fn edge_path_length(&self, mesh: &TriMesh) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| {
                mesh.position(self.vertices[i])
                    .distance(mesh.position(self.vertices[(i + 1) % n]))
            })
            .sum()
    }
}

/// Reusable per-thread state of a search, so that a search allocates nothing once warm.
#[derive(Debug, Default)]
pub struct SearchScratch {
    /// Per lifted node, its label: one record, so that a relaxation touches one cache
    /// line (the node arrays are far larger than the caches).
    labels: Vec<Label>,
    epoch: u32,
    heap: RadixHeapMap<Reverse<u32>, u32>,
    pub(super) support: Vec<u32>,
    /// The mesh vertices the last traced search scanned the edges of, sorted.
    settled: Vec<u32>,
}

impl SearchScratch {
    /// The mesh vertices whose edges the last [`LoopSearch::minimal_loop_traced`]
    /// scanned, sorted and distinct.
    pub fn settled(&self) -> &[u32] {
        &self.settled
    }
}

/// How a traced search ([`LoopSearch::minimal_loop_traced`]) ended.
#[derive(Debug, Clone)]
pub enum Traced {
    /// Refused before searching: the start is on a loop or on no cycle.
    Early,
    /// Searched: the minimal loop cheaper than the bound, with the cost the search
    /// summed, if there is one.
    Searched(Option<(Loop, f32)>),
}

/// A node's label in a search.
#[derive(Debug, Clone, Copy)]
struct Label {
    flags: PassFlags,
    dist: f32,
    /// The search the label is of: valid only if equal to the current epoch.
    stamp: u32,
    parent_edge: u32,
    parent_node: u32,
}

impl Default for Label {
    fn default() -> Self {
        Label {
            flags: 0,
            dist: 0.0,
            stamp: 0,
            parent_edge: NONE,
            parent_node: NONE,
        }
    }
}

impl SearchScratch {
    pub(super) fn prepare(&mut self, nodes: usize) {
        // Grow only: a plain search after a parity search (twice the nodes) keeps the
        // arrays. Entries are valid only when stamped with the current epoch.
        if self.labels.len() < nodes {
            self.labels.resize(nodes, Label::default());
        }
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.labels.iter_mut().for_each(|l| l.stamp = 0);
            self.epoch = 1;
        }
        self.heap.clear();
    }
}

/// A set of mesh edges a loop must cross an odd number of times: the edges a dual path
/// (a separation indicator) crosses. A loop that runs along such an edge crosses the path
/// there once.
#[derive(Debug, Clone)]
pub struct OddCrossing {
    edges: Vec<bool>,
    /// Vertices within the graph radius of an edge of the set (only supports from these
    /// can contain one).
    near: Vec<bool>,
}

impl OddCrossing {
    /// The constraint for `edges`, on a propagation graph of radius `k_ring`.
    pub fn new(mesh: &TriMesh, edges: &[u32], k_ring: u32) -> OddCrossing {
        let mut set = vec![false; mesh.n_edges()];
        let mut seeds = Vec::new();
        for &e in edges {
            if let Some(x) = set.get_mut(e as usize) {
                *x = true;
                seeds.extend(mesh.edge_vertices(e));
            }
        }
        let near = within_rings(mesh, seeds, k_ring);
        OddCrossing { edges: set, near }
    }
}

/// Per vertex, whether it lies within `rings` edges of one of `seeds`.
pub(super) fn within_rings(
    mesh: &TriMesh,
    seeds: impl IntoIterator<Item = u32>,
    rings: u32,
) -> Vec<bool> {
    let mut near = vec![false; mesh.n_vertices()];
    let mut frontier = Vec::new();
    for v in seeds {
        if let Some(x) = near.get_mut(v as usize)
            && !*x
        {
            *x = true;
            frontier.push(v);
        }
    }
    for _ in 0..rings {
        let mut next = Vec::new();
        for &v in &frontier {
            for w in mesh.one_ring(v) {
                if !near[w as usize] {
                    near[w as usize] = true;
                    next.push(w);
                }
            }
        }
        frontier = next;
    }
    near
}

/// The strongly connected components of the lifted graph with the moves the obstacles
/// allow for some front flags ([`Obstacles::may_step`]): a superset of the moves of any
/// search avoiding them. A node outside the start's component cannot lead back to the
/// start, so a search may skip it without changing its result (no path to a node of the
/// component runs through it, so no label of one depends on it), and a start on no
/// cycle has no loop at all. Valid for the obstacles as they were when computed.
#[derive(Debug, Clone, Default)]
pub struct ReturnClasses {
    /// The component of every lifted node 4 v + s; [`u32::MAX`] for a node on no cycle.
    component: Vec<u32>,
}

impl ReturnClasses {
    /// The component of lifted node `node` (4 v + s), `None` if it is on no cycle.
    pub fn component(&self, node: u32) -> Option<u32> {
        self.component
            .get(node as usize)
            .copied()
            .filter(|&c| c != NONE)
    }
}

/// Searches minimal loops on a propagation graph.
#[derive(Debug, Clone, Copy)]
pub struct LoopSearch<'a> {
    mesh: &'a TriMesh,
    covering: &'a Covering,
    graph: &'a PropagationGraph,
    obstacles: Option<&'a Obstacles>,
    odd: Option<&'a OddCrossing>,
    classes: Option<&'a ReturnClasses>,
    inside: Option<&'a BoundaryExits>,
}

impl<'a> LoopSearch<'a> {
    /// A search over `graph`, built on `mesh` with `covering`.
    pub fn new(mesh: &'a TriMesh, covering: &'a Covering, graph: &'a PropagationGraph) -> Self {
        LoopSearch {
            mesh,
            covering,
            graph,
            obstacles: None,
            odd: None,
            classes: None,
            inside: None,
        }
    }

    /// The same search, for loops that keep off the boundary of a surface with one
    /// (`exits`: its [`BoundaryExits`]): no boundary vertex on them, none on the support
    /// of a graph edge they take. A start on the boundary has no loop.
    pub fn inside(self, exits: &'a BoundaryExits) -> Self {
        LoopSearch {
            inside: Some(exits),
            ..self
        }
    }

    /// The graph searched.
    pub(super) fn graph(&self) -> &'a PropagationGraph {
        self.graph
    }

    /// The covering the graph lives on.
    pub(super) fn covering(&self) -> &'a Covering {
        self.covering
    }

    /// The mesh under the graph.
    pub(super) fn mesh(&self) -> &'a TriMesh {
        self.mesh
    }

    /// Whether fronts carry the parity of their crossings ([`LoopSearch::crossing_odd`]).
    pub(super) fn has_parity(&self) -> bool {
        self.odd.is_some()
    }

    /// Whether the obstacles refuse a start at (`v`, `s`) ([`Obstacles::refuses_start`]).
    pub(super) fn refuses_start(&self, v: u32, s: u8) -> bool {
        self.obstacles.is_some_and(|o| o.refuses_start(v, s))
    }

    /// The obstacles, if the search avoids some.
    pub(super) fn obstacles(&self) -> Option<&'a Obstacles> {
        self.obstacles
    }

    /// The same search, constrained never to cross the loops of `obstacles` on M2.
    pub fn avoiding(self, obstacles: &'a Obstacles) -> Self {
        LoopSearch {
            obstacles: Some(obstacles),
            ..self
        }
    }

    /// The same search, skipping the nodes that cannot lead back to the start: `classes`
    /// must be [`LoopSearch::return_classes`] of this search's graph and obstacles as
    /// they are. The result is unchanged; it only saves work (searches that find no loop
    /// otherwise settle every node they reach). Not used by parity searches
    /// ([`LoopSearch::crossing_odd`]), whose lifted graph is another.
    pub fn within(self, classes: &'a ReturnClasses) -> Self {
        LoopSearch {
            classes: Some(classes),
            ..self
        }
    }

    /// The return classes ([`ReturnClasses`]) of the lifted graph with this search's
    /// obstacles (iterative Tarjan over the 4 V lifted nodes).
    pub fn return_classes(&self) -> ReturnClasses {
        let n = 4 * self.graph.n_vertices();
        let mut index = vec![NONE; n];
        let mut low = vec![0u32; n];
        let mut on_stack = vec![false; n];
        let mut component = vec![NONE; n];
        let mut stack: Vec<u32> = Vec::new();
        // (node, next edge, end of its edges)
        let mut calls: Vec<(u32, u32, u32)> = Vec::new();
        let mut support = Vec::new();
        let (mut counter, mut components) = (0u32, 0u32);
        let edges_of = |node: u32| self.graph.edges(node / 4, (node % 4) as u8);
        // Numbers a node on first reaching it and starts walking its edges.
        macro_rules! discover {
            ($m:expr) => {{
                let m: u32 = $m;
                index[m as usize] = counter;
                low[m as usize] = counter;
                counter += 1;
                stack.push(m);
                on_stack[m as usize] = true;
                let r = edges_of(m);
                calls.push((m, r.start, r.end));
            }};
        }
        for root in 0..n as u32 {
            if index[root as usize] != NONE {
                continue;
            }
            discover!(root);
            while let Some(top) = calls.last_mut() {
                let (node, next, end) = *top;
                if next < end {
                    top.1 += 1;
                    let e = next;
                    let (v, s) = (node / 4, (node % 4) as u8);
                    if !self.may_take(v, s, e, &mut support) {
                        continue;
                    }
                    let ts = (s + self.graph.transition(e)) % 4;
                    let m = 4 * self.graph.target(e) + u32::from(ts);
                    if index[m as usize] == NONE {
                        discover!(m);
                    } else if on_stack[m as usize] {
                        low[node as usize] = low[node as usize].min(index[m as usize]);
                    }
                    continue;
                }
                calls.pop();
                if let Some(&(parent, _, _)) = calls.last() {
                    low[parent as usize] = low[parent as usize].min(low[node as usize]);
                }
                if low[node as usize] == index[node as usize] {
                    // A single node is on no cycle (no graph edge leads to its own tail).
                    let single = stack.last() == Some(&node);
                    while let Some(m) = stack.pop() {
                        on_stack[m as usize] = false;
                        if !single {
                            component[m as usize] = components;
                        }
                        if m == node {
                            break;
                        }
                    }
                    components += u32::from(!single);
                }
            }
        }
        ReturnClasses { component }
    }

    /// Whether graph edge `e` out of (`v`, `s`) is a move the obstacles allow for some
    /// front flags (every edge without obstacles).
    fn may_take(&self, v: u32, s: u8, e: u32, support: &mut Vec<u32>) -> bool {
        let Some(o) = self.obstacles.filter(|o| o.near(v)) else {
            return true;
        };
        support.clear();
        self.graph.support(e, support);
        let mut sheet = s;
        for &h in support.iter() {
            let next = self.covering.step(h, sheet);
            if !o.may_step(self.mesh, h, sheet, next) {
                return false;
            }
            sheet = next;
        }
        true
    }

    /// The same search, for loops that cross the edges of `odd` an odd number of times
    /// (the front carries the parity of its crossings; paper section 5.2 needs loops
    /// that cut a separation indicator, and an odd crossing count is a sure cut).
    pub fn crossing_odd(self, odd: &'a OddCrossing) -> Self {
        LoopSearch {
            odd: Some(odd),
            ..self
        }
    }

    /// The c_α-minimal admissible loop through lifted vertex (`vertex`, `sheet`), if
    /// there is one cheaper than `bound` (no bound: `f64::INFINITY`).
    pub fn minimal_loop(
        &self,
        vertex: u32,
        sheet: u8,
        bound: f64,
        scratch: &mut SearchScratch,
    ) -> Option<Loop> {
        match self.search(vertex, sheet, bound, scratch, false) {
            Traced::Searched(Some((lp, _))) => Some(lp),
            _ => None,
        }
    }

    /// [`LoopSearch::minimal_loop`], also keeping in `scratch` the mesh vertices whose
    /// edges the search scanned ([`SearchScratch::settled`]): its result depends on the
    /// obstacles near those only. The loop comes with the cost the search summed (in
    /// `f32`): with any bound above it, the search finds the same loop.
    pub fn minimal_loop_traced(
        &self,
        vertex: u32,
        sheet: u8,
        bound: f64,
        scratch: &mut SearchScratch,
    ) -> Traced {
        self.search(vertex, sheet, bound, scratch, true)
    }

    /// The search of [`LoopSearch::minimal_loop`], recording the settled vertices if
    /// `trace`.
    fn search(
        &self,
        vertex: u32,
        sheet: u8,
        bound: f64,
        scratch: &mut SearchScratch,
        trace: bool,
    ) -> Traced {
        // Nodes are 4 v + s, plus `layer` for parity 1 of the crossings with `odd`: the
        // plain search keeps its compact 4 V nodes.
        let layer = 4 * self.graph.n_vertices() as u32;
        let nodes = layer as usize * (1 + usize::from(self.odd.is_some()));
        scratch.settled.clear();
        if vertex as usize >= self.graph.n_vertices() || sheet > 3 {
            return Traced::Early;
        }
        // A start on an existing loop of the same M2 sheet could leave it to one side
        // and come back from the other unnoticed: such starts are not searched.
        if self.refuses_start(vertex, sheet) || self.inside.is_some_and(|x| x.is_boundary(vertex)) {
            return Traced::Early;
        }
        let start = 4 * vertex + u32::from(sheet);
        // Only nodes of the start's return class can lead back to it (parity searches
        // run on another lifted graph and are not pruned).
        let class = match self.classes.filter(|_| self.odd.is_none()) {
            Some(c) => match c.component(start) {
                Some(k) => Some((c, k)),
                None => return Traced::Early, // the start is on no cycle
            },
            None => None,
        };
        scratch.prepare(nodes);
        // Without the parity constraint every node has parity 0.
        let goal = if self.odd.is_some() {
            start + layer
        } else {
            start
        };
        let closing = Return {
            goal,
            class,
            inside: self.inside,
        };
        let Some((best_edge, best_from, best)) = self.front(start, &closing, bound, trace, scratch)
        else {
            return Traced::Searched(None);
        };
        let mut graph_edges = path_to(start, best_from, scratch);
        graph_edges.push(best_edge);
        let lp = self.embed(vertex, sheet, graph_edges, &mut scratch.support);
        Traced::Searched(Some((lp, best)))
    }

    /// The front from lifted node `start` until nothing cheaper than the best arrival at
    /// `goal` (or than `bound`) is left: the graph edge of that arrival, the node it
    /// leaves, whose parents in `scratch` lead back to `start` ([`path_to`]), and its
    /// cost as summed. `None` if no arrival is cheaper than `bound`. With `trace`, the
    /// mesh vertices whose edges were scanned are kept ([`SearchScratch::settled`]).
    pub(super) fn front<G: Goal>(
        &self,
        start: u32,
        goal: &G,
        bound: f64,
        trace: bool,
        scratch: &mut SearchScratch,
    ) -> Option<(u32, u32, f32)> {
        let layer = 4 * self.graph.n_vertices() as u32;
        let epoch = scratch.epoch;
        let first = &mut scratch.labels[start as usize];
        first.dist = 0.0;
        first.flags = 0;
        first.stamp = epoch;
        first.parent_node = NONE;
        scratch.heap.push(Reverse(0.0f32.to_bits()), start);
        let mut best = if bound.is_finite() {
            bound as f32
        } else {
            f32::INFINITY
        };
        let (mut best_edge, mut best_from) = (NONE, NONE);
        while let Some((Reverse(bits), n)) = scratch.heap.pop() {
            let d = f32::from_bits(bits);
            // Early exit: nothing cheaper can arrive any more.
            if d >= best {
                break;
            }
            let label = scratch.labels[n as usize];
            if bits != label.dist.to_bits() {
                continue; // a stale entry
            }
            let parity = u32::from(n >= layer);
            let lifted = n - parity * layer;
            let (v, s) = (lifted / 4, (lifted % 4) as u8);
            if trace {
                scratch.settled.push(v);
            }
            let constrained = self.obstacles.filter(|o| o.near(v));
            let odd = self.odd.filter(|o| o.near[v as usize]);
            let flags = label.flags;
            for e in self.graph.edges(v, s) {
                let nd = d + self.graph.weight(e);
                if nd >= best {
                    // Neither closes a cheaper loop nor is popped before the search ends
                    // (and a label left unset takes the same later, cheaper relaxation):
                    // skipping it changes nothing but the work.
                    continue;
                }
                let t = self.graph.target(e);
                let ts = (s + self.graph.transition(e)) % 4;
                if !goal.may_lead(self, v, e, t, ts, &mut scratch.support) {
                    continue;
                }
                let plain = 4 * t + u32::from(ts);
                if self.odd.is_none() && goal.arrives(plain, t, ts) == Arrival::Passes {
                    // No better label whatever the support's walk gives: skip the walk.
                    let l = &scratch.labels[plain as usize];
                    if l.stamp == epoch && nd >= l.dist {
                        continue;
                    }
                }
                let (new_flags, flip) = if constrained.is_none() && odd.is_none() {
                    (0, 0)
                } else {
                    match walk_support(self, constrained, odd, e, s, flags, &mut scratch.support) {
                        Some(r) => r,
                        None => continue, // would cross a loop on M2
                    }
                };
                let m = plain + (parity ^ flip) * layer;
                match goal.arrives(m, t, ts) {
                    Arrival::Arrives => {
                        if nd < best {
                            best = nd;
                            best_edge = e;
                            best_from = n;
                        }
                        continue;
                    }
                    Arrival::Refused => continue,
                    Arrival::Passes => {}
                }
                let mi = m as usize;
                let l = &mut scratch.labels[mi];
                if l.stamp != epoch || nd < l.dist {
                    *l = Label {
                        flags: new_flags,
                        dist: nd,
                        stamp: epoch,
                        parent_edge: e,
                        parent_node: n,
                    };
                    scratch.heap.push(Reverse(nd.to_bits()), m);
                }
            }
        }
        if trace {
            scratch.settled.sort_unstable();
            scratch.settled.dedup();
        }
        (best_edge != NONE).then_some((best_edge, best_from, best))
    }

    /// Minimal loops through many lifted vertices, in parallel; the result is the same
    /// as running [`LoopSearch::minimal_loop`] on each in order.
    pub fn minimal_loops(&self, starts: &[(u32, u8)], bound: f64) -> Vec<Option<Loop>> {
        starts
            .par_iter()
            .map_init(SearchScratch::default, |scratch, &(v, s)| {
                self.minimal_loop(v, s, bound, scratch)
            })
            .collect()
    }

    /// Appends the mesh edge path of `graph_edges` from `sheet` to `vertices` and
    /// `sheets` (the tail of every support half-edge, so the path's last vertex is not
    /// among them), and where each graph edge starts to `corners`. Returns the sheet
    /// reached and the edges' cost.
    pub(super) fn expand(
        &self,
        sheet: u8,
        graph_edges: &[u32],
        support: &mut Vec<u32>,
        vertices: &mut Vec<u32>,
        sheets: &mut Vec<u8>,
        corners: &mut Vec<u32>,
    ) -> (u8, f64) {
        let mut s = sheet;
        let mut cost = 0.0;
        for &e in graph_edges {
            cost += f64::from(self.graph.weight(e));
            corners.push(vertices.len() as u32);
            support.clear();
            self.graph.support(e, support);
            for &h in support.iter() {
                vertices.push(self.mesh.tail(h));
                sheets.push(s);
                s = self.covering.step(h, s);
            }
        }
        (s, cost)
    }

    /// Expands graph edges into the mesh edge path with the sheet at every vertex.
    fn embed(&self, vertex: u32, sheet: u8, graph_edges: Vec<u32>, support: &mut Vec<u32>) -> Loop {
        let mut vertices = Vec::new();
        let mut sheets = Vec::new();
        let mut corners = Vec::with_capacity(graph_edges.len());
        let (s, cost) = self.expand(
            sheet,
            &graph_edges,
            support,
            &mut vertices,
            &mut sheets,
            &mut corners,
        );
        debug_assert_eq!(s, sheet, "a loop must close on M4");
        debug_assert_eq!(vertices.first(), Some(&vertex));
        remove_spikes(&mut vertices, &mut sheets, &mut corners);
        if resolve_self_crossings(self.mesh, self.covering, &mut vertices, &mut sheets) > 0 {
            // A figure eight may have been cut short: keep the corners in range.
            let last = vertices.len() as u32 - 1;
            for c in &mut corners {
                *c = (*c).min(last);
            }
            corners.dedup();
        }
        Loop {
            vertices,
            sheets,
            graph_edges,
            corners,
            start: (vertex, sheet),
            cost,
        }
    }
}

/// Where a front arrives, and which moves it may make on the way: a loop's front
/// returns to its start ([`Return`]), a dual path's leaves the surface
/// ([`super::path::BoundaryExits`]).
pub(super) trait Goal {
    /// Whether graph edge `e` from `v` to lifted vertex (`t`, `ts`) may be taken at all.
    fn may_lead(
        &self,
        search: &LoopSearch<'_>,
        v: u32,
        e: u32,
        t: u32,
        ts: u8,
        support: &mut Vec<u32>,
    ) -> bool;
    /// What reaching node `m` (lifted vertex (`t`, `ts`), with its parity layer) means.
    fn arrives(&self, m: u32, t: u32, ts: u8) -> Arrival;
}

/// What reaching a node means for a front ([`Goal::arrives`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Arrival {
    /// The goal: an arrival, not passed through.
    Arrives,
    /// A node the front may not enter.
    Refused,
    /// A node the front goes on from.
    Passes,
}

/// A loop's goal: back at its start node, through nodes of its return class only, and
/// off the boundary if asked ([`LoopSearch::inside`]).
struct Return<'a> {
    goal: u32,
    class: Option<(&'a ReturnClasses, u32)>,
    inside: Option<&'a BoundaryExits>,
}

impl Goal for Return<'_> {
    #[inline]
    fn may_lead(
        &self,
        search: &LoopSearch<'_>,
        v: u32,
        e: u32,
        t: u32,
        ts: u8,
        support: &mut Vec<u32>,
    ) -> bool {
        // A node outside the start's class cannot lead back to it.
        self.class
            .is_none_or(|(c, k)| c.component.get((4 * t + u32::from(ts)) as usize) == Some(&k))
            && self
                .inside
                .is_none_or(|x| !x.is_boundary(t) && x.support_inside(search, v, e, support))
    }
    #[inline]
    fn arrives(&self, m: u32, _: u32, _: u8) -> Arrival {
        if m == self.goal {
            // Closing on the start, which is on no loop of this M2 sheet.
            Arrival::Arrives
        } else {
            Arrival::Passes
        }
    }
}

/// The graph edges from `start` to `node` along the parents a front left in `scratch`.
pub(super) fn path_to(start: u32, node: u32, scratch: &SearchScratch) -> Vec<u32> {
    let mut graph_edges = Vec::new();
    let mut n = node;
    while n != start {
        let l = scratch.labels[n as usize];
        graph_edges.push(l.parent_edge);
        n = l.parent_node;
    }
    graph_edges.reverse();
    graph_edges
}

/// Follows the support of graph edge `e` from sheet `s` with `flags`, returning the flags
/// at its head and the parity of its crossings with `odd`, or `None` if it crosses an
/// obstacle loop on M2.
fn walk_support(
    search: &LoopSearch<'_>,
    obstacles: Option<&Obstacles>,
    odd: Option<&OddCrossing>,
    e: u32,
    s: u8,
    mut flags: PassFlags,
    support: &mut Vec<u32>,
) -> Option<(PassFlags, u32)> {
    support.clear();
    search.graph.support(e, support);
    let mut sheet = s;
    let mut flip = 0;
    for &h in support.iter() {
        if let Some(o) = odd {
            flip ^= u32::from(o.edges[search.mesh.edge(h) as usize]);
        }
        if let Some(o) = obstacles {
            let next = search.covering.step(h, sheet);
            flags = o.step(search.mesh, h, sheet, next, flags)?;
            sheet = next;
        }
    }
    Some((flags, flip))
}

/// Removes back-and-forth steps (`… u, v, u …`) where consecutive supports retrace an
/// edge: they are no part of a transversal curve. Sheets agree at both ends of a
/// retraced edge, so the lift stays consistent. `corners` are kept pointing at the
/// surviving vertices (a removed corner moves to the next survivor).
fn remove_spikes(vertices: &mut Vec<u32>, sheets: &mut Vec<u8>, corners: &mut Vec<u32>) {
    // A stack pass removes interior spikes; the wrap-around is handled by repeating
    // while the two ends form one.
    let n = vertices.len();
    let mut keep = without_interior_spikes(vertices);
    while keep.len() > 2 {
        let (first, second) = (keep[0], keep[1]);
        let (last, before_last) = (keep[keep.len() - 1], keep[keep.len() - 2]);
        if vertices[last] == vertices[second] {
            keep.remove(0); // … x, v0, x: drop v0 and one x
            keep.pop();
        } else if vertices[before_last] == vertices[first] {
            // …, v0, y, [v0 …]: the end retraces into the start; drop y and the copy.
            keep.pop();
            keep.pop();
        } else {
            break;
        }
    }
    if keep.len() == n {
        return;
    }
    let mut survivor = vec![0u32; n];
    let mut j = keep.len();
    for i in (0..n).rev() {
        if j > 0 && keep[j - 1] == i {
            j -= 1;
        }
        survivor[i] = (j % keep.len().max(1)) as u32;
    }
    for c in corners.iter_mut() {
        *c = survivor[*c as usize];
    }
    corners.dedup();
    *vertices = keep.iter().map(|&i| vertices[i]).collect();
    *sheets = keep.iter().map(|&i| sheets[i]).collect();
}

/// The indices of `vertices` left once every interior back-and-forth step
/// (`… u, v, u …`) is removed, in order (a stack pass: removing one spike may reveal
/// another).
pub(super) fn without_interior_spikes(vertices: &[u32]) -> Vec<usize> {
    let mut keep: Vec<usize> = Vec::with_capacity(vertices.len());
    for (i, &v) in vertices.iter().enumerate() {
        if keep.len() >= 2 && vertices[keep[keep.len() - 2]] == v {
            keep.pop();
            continue;
        }
        keep.push(i);
    }
    keep
}
