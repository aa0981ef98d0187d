//! Separation indicators (paper section 5.2): dual paths standing for the homotopy classes
//! of paths between singularities, and the cut test of a loop against them (heuristic I).
//!
//! Per singularity `a` a dual shortest-path tree T_a is grown over the faces (Dijkstra,
//! edge weight = distance between the two face centroids, started from the faces around
//! `a` at their centroid's distance from `a`). Only its parent half-edges and distances
//! are kept, O(n·F) numbers for n singularities; every indicator is materialised from
//! them on demand.
//!
//! * Class 0 of a pair (a, b): the T_a path to the face around `b` that ends it shortest.
//! * Genus g > 0, after Erickson and Whittlesey (2005): a tree–cotree decomposition per
//!   `a`. The primal cotree C_a is a maximum spanning tree, under the weight
//!   σ(e) = dist_a(f1) + dist_a(f2) + |c(f1) − c(f2)|, of the mesh's edges that are not
//!   dual to T_a edges; the edges in neither are `a`'s 2g generators. The self class i of
//!   `a` runs along T_a to one face of generator i, across it, and back along T_a; class i
//!   of a pair (a, b) goes back along T_b instead (with the immediate back-steps where the
//!   two trees meet cancelled).
//!
//! Because T_a has one root per face around `a` (it is a tree only with `a` itself as the
//! root), the cotree is built on the surface with `a` punctured: edges at `a` are left
//! out. With them, the deg(a) − 1 edges between root faces would come out as spurious,
//! contractible generators; without them exactly 2g remain on a closed surface
//! (E − deg − (F − deg) − (V − 2) = 2 − χ). On a surface with boundary, all boundary
//! vertices count as one vertex of the cotree, so that the 2g + b − 1 generators of its
//! fundamental group come out (boundary edges have no dual edge and are never crossed).
//!
//! The module's parts: [`DualPath`] (`dual_path`); the dual shortest-path forests and
//! the tree–cotree generators (`trees`); the indicator store and its construction (here);
//! the cut test of a loop against them, [`LoopCut`] and the per-forest crossing counts
//! (`cut`).

mod cut;
mod dual_path;
mod trees;

use glam::DVec3;
use rayon::prelude::*;

use crate::field::CrossField;
use crate::mesh::NONE;

pub use cut::LoopCut;
use cut::{HalfCounts, Lifts, TreeCounts, added, heuristic_cuts, rotated};
pub use dual_path::DualPath;
use dual_path::carry_dirs;
use trees::{Geometry, Reducer, Tree, forest_of_twins, reduced_length};

/// What a separation indicator stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SiKind {
    /// A path between two singularities `a` < `b` (indices into
    /// [`CrossField::singularities`]); class 0 is the shortest path, 1..=2g the classes
    /// through `a`'s homotopy generators.
    Pair {
        /// The start singularity.
        a: u32,
        /// The end singularity.
        b: u32,
        /// The homotopy class.
        class: u32,
    },
    /// A non-contractible path from singularity `a` back to itself, class 1..=2g.
    SelfClass {
        /// The singularity.
        a: u32,
        /// The homotopy class (the generator's number, from 1).
        class: u32,
    },
    /// An explicit indicator added by [`SeparationIndicators::push_extra`].
    Extra,
}

/// One indicator of the construction, in O(1) space.
#[derive(Debug, Clone, Copy)]
struct Record {
    a: u32,
    /// Equal to `a` for a self class.
    b: u32,
    class: u32,
    /// Class 0: the end face around `b`. Otherwise: the half-edge crossed from T_a's side
    /// to T_b's side.
    link: u32,
    length: f64,
    /// Where `path` joins the halves of a class ≥ 1 SI (kept for the cut tests of
    /// [`SeparationIndicators::cut_by`]); [`Junction::Across`] for class 0.
    junction: Junction,
}

/// The separation indicators of a cross field's singularities.
///
/// Order: for each pair (a < b) its classes 0..=2g, then the self classes 1..=2g of each
/// singularity, then the extras. On a genus-0 surface that is one indicator per pair,
/// n(n−1)/2 in all; on genus g, n(n−1)/2·(2g+1) + n·2g. Pairs that no dual path joins (on
/// a disconnected surface) are left out.
#[derive(Debug, Clone, Default)]
pub struct SeparationIndicators {
    twin: Vec<u32>,
    matching: Vec<u8>,
    /// Per face, the singularity at one of its corners, or [`NONE`] (no two singularities
    /// share a face: they never share an edge).
    face_singularity: Vec<u32>,
    trees: Vec<Tree>,
    records: Vec<Record>,
    extras: Vec<(DualPath, f64)>,
}

impl SeparationIndicators {
    /// Builds the indicators of all of `field`'s singularities (the trees in parallel; the
    /// result does not depend on the number of threads).
    pub fn new(field: &CrossField) -> SeparationIndicators {
        let mesh = field.mesh();
        let singularities = field.singularities();
        let twin = mesh.twins().to_vec();
        let matching: Vec<u8> = (0..mesh.n_halfedges() as u32)
            .map(|h| field.matching(h) % 4)
            .collect();
        let mut face_singularity = vec![NONE; mesh.n_faces()];
        for (i, s) in singularities.iter().enumerate() {
            for f in mesh.vertex_faces(s.vertex) {
                face_singularity[f as usize] = i as u32;
            }
        }
        let centroids: Vec<DVec3> = (0..mesh.n_faces() as u32)
            .map(|f| mesh.face_centroid(f))
            .collect();
        let step: Vec<f64> = (0..mesh.n_halfedges() as u32)
            .map(|h| match mesh.twin(h) {
                Some(t) => {
                    centroids[mesh.face(h) as usize].distance(centroids[mesh.face(t) as usize])
                }
                None => 0.0,
            })
            .collect();
        let geometry = Geometry {
            mesh,
            centroids,
            step,
        };
        let trees: Vec<Tree> = singularities
            .par_iter()
            .map(|s| {
                let (up, dist) = geometry.tree(s.vertex);
                let generators = geometry.generators(s.vertex, &up, &dist);
                let generator_edges = generators.iter().map(|&h| mesh.edge(h)).collect();
                let forest = forest_of_twins(&up, mesh.twins());
                Tree {
                    up,
                    dist,
                    generators,
                    generator_edges,
                    forest,
                }
            })
            .collect();
        let mut si = SeparationIndicators {
            twin,
            matching,
            face_singularity,
            trees,
            records: Vec::new(),
            extras: Vec::new(),
        };
        let ends: Vec<(u32, DVec3)> = singularities
            .iter()
            .map(|s| (s.vertex, mesh.position(s.vertex)))
            .collect();
        let n = singularities.len();
        let pairs: Vec<Vec<Record>> = (0..n)
            .into_par_iter()
            .map_init(Reducer::default, |reducer, a| {
                let mut out = Vec::new();
                for b in a + 1..n {
                    si.pair_records(&geometry, &ends, a, b, reducer, &mut out);
                }
                out
            })
            .collect();
        let mut records: Vec<Record> = pairs.into_iter().flatten().collect();
        for (a, tree) in si.trees.iter().enumerate() {
            for (i, &h) in tree.generators.iter().enumerate() {
                let t = si.twin[h as usize];
                let length = tree.dist[(h / 3) as usize]
                    + geometry.step[h as usize]
                    + tree.dist[(t / 3) as usize];
                records.push(Record {
                    a: a as u32,
                    b: a as u32,
                    class: i as u32 + 1,
                    link: h,
                    length,
                    junction: Junction::Across,
                });
            }
        }
        records
            .par_iter_mut()
            .filter(|r| r.class > 0)
            .for_each(|r| r.junction = si.junction(r.a as usize, r.b as usize, r.link));
        si.records = records;
        si
    }

    /// Appends the records of pair (`a`, `b`), `a` < `b`, to `out`; `ends` holds each
    /// singularity's vertex and position.
    fn pair_records(
        &self,
        geometry: &Geometry<'_>,
        ends: &[(u32, DVec3)],
        a: usize,
        b: usize,
        reducer: &mut Reducer,
        out: &mut Vec<Record>,
    ) {
        let mesh = geometry.mesh;
        let (ta, tb) = (&self.trees[a], &self.trees[b]);
        let (pa, pb) = (ends[a].1, ends[b].1);
        // Class 0: the best face around b to end the T_a path in.
        let mut best = (f64::INFINITY, NONE);
        for f in mesh.vertex_faces(ends[b].0) {
            let d = ta.dist[f as usize] + geometry.centroids[f as usize].distance(pb);
            if d < best.0 {
                best = (d, f);
            }
        }
        if best.1 == NONE {
            return; // b is out of a's reach
        }
        out.push(Record {
            a: a as u32,
            b: b as u32,
            class: 0,
            link: best.1,
            length: best.0,
            junction: Junction::Across,
        });
        for (i, &g) in ta.generators.iter().enumerate() {
            // Either way across the generator is a valid representative: take the shorter.
            let mut choice = (f64::INFINITY, NONE);
            for h in [g, self.twin[g as usize]] {
                let t = self.twin[h as usize];
                let (f1, f2) = ((h / 3) as usize, (t / 3) as usize);
                let mut length = ta.dist[f1] + geometry.step[h as usize] + tb.dist[f2];
                if !length.is_finite() {
                    continue;
                }
                if tb.up[f2] == t {
                    // T_b leads straight back across h: measure the reduced path.
                    self.build_crossing(a, b, h, reducer);
                    length = reduced_length(geometry, reducer, pa, pb);
                }
                if length < choice.0 {
                    choice = (length, h);
                }
            }
            if choice.1 != NONE {
                out.push(Record {
                    a: a as u32,
                    b: b as u32,
                    class: i as u32 + 1,
                    link: choice.1,
                    length: choice.0,
                    junction: Junction::Across,
                });
            }
        }
    }

    /// Number of indicators.
    pub fn len(&self) -> usize {
        self.records.len() + self.extras.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// What indicator `i` stands for ([`SiKind::Extra`] also for an out-of-range `i`).
    pub fn kind(&self, i: usize) -> SiKind {
        match self.records.get(i) {
            Some(r) if r.a == r.b => SiKind::SelfClass {
                a: r.a,
                class: r.class,
            },
            Some(r) => SiKind::Pair {
                a: r.a,
                b: r.b,
                class: r.class,
            },
            None => SiKind::Extra,
        }
    }

    /// Materialises SI i (on the fly from the compact trees; deterministic). An empty
    /// path for an out-of-range `i`.
    pub fn path(&self, i: usize) -> DualPath {
        let mut out = DualPath::default();
        self.path_into(i, &mut out);
        out
    }

    /// As [`SeparationIndicators::path`], reusing `out`'s buffers.
    pub fn path_into(&self, i: usize, out: &mut DualPath) {
        out.faces.clear();
        out.dirs.clear();
        out.crossed.clear();
        out.closed = false;
        if let Some(r) = self.records.get(i) {
            let mut reducer = Reducer {
                faces: std::mem::take(&mut out.faces),
                crossed: std::mem::take(&mut out.crossed),
            };
            if r.class == 0 {
                self.push_tree_path(r.a as usize, r.link, &mut reducer);
            } else {
                self.build_crossing(r.a as usize, r.b as usize, r.link, &mut reducer);
            }
            out.faces = reducer.faces;
            out.crossed = reducer.crossed;
            let matching = &self.matching;
            out.dirs = carry_dirs(&out.crossed, out.faces.len(), |h| {
                matching.get(h as usize).copied().unwrap_or(0)
            });
        } else if let Some((p, _)) = self.extras.get(i - self.records.len()) {
            out.clone_from(p);
        }
    }

    /// Its length (sum of centroid-to-centroid distances, plus from the start singularity
    /// to the first centroid and last centroid to the end singularity), stored at
    /// construction. NaN for an out-of-range `i`.
    pub fn length(&self, i: usize) -> f64 {
        match self.records.get(i) {
            Some(r) => r.length,
            None => self
                .extras
                .get(i - self.records.len())
                .map_or(f64::NAN, |e| e.1),
        }
    }

    /// Adds an explicit SI (post-validation adds these); returns its index.
    pub fn push_extra(&mut self, path: DualPath, length: f64) -> usize {
        self.extras.push((path, length));
        self.len() - 1
    }

    /// The singularities (indices) at the two ends of SI i, if it has ends: (a, b) for a
    /// pair, (a, a) for a self class; for an extra, the singularities at the corners of
    /// its first and last faces, if it is open and both have one.
    pub fn ends(&self, i: usize) -> Option<(u32, u32)> {
        if let Some(r) = self.records.get(i) {
            return Some((r.a, r.b));
        }
        let (p, _) = self.extras.get(i - self.records.len())?;
        if p.closed {
            return None;
        }
        let at = |f: Option<&u32>| {
            f.and_then(|&f| self.face_singularity.get(f as usize).copied())
                .filter(|&s| s != NONE)
        };
        Some((at(p.faces.first())?, at(p.faces.last())?))
    }

    /// The homotopy generators of singularity `a` (index into the field's singularities)
    /// as mesh edges, in the order of its classes 1, 2, …: 2g of them on a closed surface
    /// of genus g.
    pub fn generators(&self, a: usize) -> &[u32] {
        self.trees.get(a).map_or(&[], |t| &t.generator_edges)
    }

    /// The heap memory held, in bytes.
    pub fn memory_bytes(&self) -> usize {
        let trees: usize = self
            .trees
            .iter()
            .map(|t| {
                t.up.capacity() * 4
                    + t.dist.capacity() * 8
                    + (t.generators.capacity() + t.generator_edges.capacity()) * 4
            })
            .sum();
        let extras: usize = self
            .extras
            .iter()
            .map(|(p, _)| p.faces.capacity() * 4 + p.crossed.capacity() * 4 + p.dirs.capacity())
            .sum();
        self.twin.capacity() * 4
            + self.matching.capacity()
            + self.face_singularity.capacity() * 4
            + self.trees.capacity() * std::mem::size_of::<Tree>()
            + trees
            + self.records.capacity() * std::mem::size_of::<Record>()
            + self.extras.capacity() * std::mem::size_of::<(DualPath, f64)>()
            + extras
    }

    /// The SIs among those with `uncut[i]` that `cut` cuts (heuristic I), in increasing
    /// index order — identical to filtering with `cut.cuts(&self.path(i))`, but without
    /// materialising paths. Indices beyond `uncut` count as cut already.
    ///
    /// One pass over each forest T_a gives the counts of every tree path root → f and
    /// f → root (parents first; a tree path's direction indices depend on the tree
    /// only); a class-0 SI is then one look-up, a class-i SI the T_a part, the step across
    /// its half-edge and the T_b part rotated to the direction where they meet. The
    /// scratch is O(F) per forest in flight, none of it kept.
    pub fn cut_by(&self, cut: &LoopCut, uncut: &[bool]) -> Vec<u32> {
        if cut.passes.is_empty() {
            return Vec::new(); // no crossings at all: nothing is cut
        }
        let is_uncut = |i: usize| uncut.get(i).copied().unwrap_or(false);
        let nr = self.records.len();
        let todo: Vec<u32> = (0..nr as u32).filter(|&i| is_uncut(i as usize)).collect();
        let record = |k: usize| &self.records[todo[k] as usize];
        // Per forest, the positions in `todo` that need its first half (T_a) or second
        // half (T_b), as flat lists grouped by forest (counting sort).
        let nt = self.trees.len();
        let (mut first_start, mut second_start) = (vec![0u32; nt + 1], vec![0u32; nt + 1]);
        let usable = |r: &Record| {
            r.junction != Junction::Broken && (r.a as usize) < nt && (r.b as usize) < nt
        };
        for k in 0..todo.len() {
            let r = record(k);
            if usable(r) {
                first_start[r.a as usize + 1] += 1;
                if r.class > 0 {
                    second_start[r.b as usize + 1] += 1;
                }
            }
        }
        for t in 0..nt {
            first_start[t + 1] += first_start[t];
            second_start[t + 1] += second_start[t];
        }
        let (mut first_fill, mut second_fill) = (first_start.clone(), second_start.clone());
        let mut first = vec![0u32; first_start[nt] as usize];
        let mut second = vec![0u32; second_start[nt] as usize];
        for k in 0..todo.len() {
            let r = record(k);
            if usable(r) {
                first[first_fill[r.a as usize] as usize] = k as u32;
                first_fill[r.a as usize] += 1;
                if r.class > 0 {
                    second[second_fill[r.b as usize] as usize] = k as u32;
                    second_fill[r.b as usize] += 1;
                }
            }
        }
        // The first half's counts and the direction index at which the second half
        // starts; the second half's counts (in its own start direction).
        let parts: Vec<HalfCounts> = (0..nt)
            .into_par_iter()
            .map_init(TreeCounts::default, |tc, t| {
                let firsts = &first[first_start[t] as usize..first_start[t + 1] as usize];
                let seconds = &second[second_start[t] as usize..second_start[t + 1] as usize];
                if firsts.is_empty() && seconds.is_empty() {
                    return (Vec::new(), Vec::new());
                }
                let tree = &self.trees[t];
                if !tree.forest {
                    return (Vec::new(), Vec::new()); // left out: those SIs fall back
                }
                let up = &tree.up;
                let at = |f: u32| (f as usize) < up.len();
                tc.reset(up.len());
                let mut count = |f: u32| tc.counts(f, up, &self.twin, &self.matching, cut);
                let mut a_parts = Vec::with_capacity(firsts.len());
                for &k in firsts {
                    let r = record(k as usize);
                    let part = match r.junction {
                        _ if r.class == 0 => at(r.link).then(|| (count(r.link).down, 0)),
                        Junction::Across => {
                            let f1 = r.link / 3;
                            at(f1).then(|| {
                                let fc = count(f1);
                                let d = fc.dir;
                                let m = self.matching.get(r.link as usize).copied().unwrap_or(0);
                                let step = rotated(cut.pass_counts(r.link), d);
                                (added(fc.down, step), (d + m) % 4)
                            })
                        }
                        Junction::At(c) => at(c).then(|| {
                            let fc = count(c);
                            (fc.down, fc.dir)
                        }),
                        Junction::Broken => None,
                    };
                    if let Some((lifts, d)) = part {
                        a_parts.push((k, lifts, d));
                    }
                }
                let mut b_parts = Vec::with_capacity(seconds.len());
                for &k in seconds {
                    let r = record(k as usize);
                    let face = match r.junction {
                        Junction::Across => self.twin.get(r.link as usize).map(|&t| t / 3),
                        Junction::At(c) => Some(c),
                        Junction::Broken => None,
                    };
                    if let Some(f) = face.filter(|&f| at(f)) {
                        b_parts.push((k, count(f).up));
                    }
                }
                (a_parts, b_parts)
            })
            .collect();
        let mut a_part: Vec<Option<(Lifts, u8)>> = vec![None; todo.len()];
        let mut b_part: Vec<Option<Lifts>> = vec![None; todo.len()];
        for (a_parts, b_parts) in parts {
            for (k, lifts, d) in a_parts {
                a_part[k as usize] = Some((lifts, d));
            }
            for (k, lifts) in b_parts {
                b_part[k as usize] = Some(lifts);
            }
        }
        let mut out: Vec<u32> = (0..todo.len())
            .into_par_iter()
            .filter_map(|k| {
                let i = todo[k];
                let counts = match (a_part[k], b_part[k]) {
                    (Some((lifts, _)), _) if record(k).class == 0 => Some(lifts),
                    (Some((lifts, d)), Some(rest)) => Some(added(lifts, rotated(rest, d))),
                    _ => None,
                };
                let cuts = match counts {
                    Some(c) => heuristic_cuts(c),
                    // Something unexpected in the forests: ask the materialised path.
                    None => cut.cuts(&self.path(i as usize)),
                };
                cuts.then_some(i)
            })
            .collect();
        // The few explicit SIs are stored materialised.
        let extras: Vec<u32> = (0..self.extras.len())
            .into_par_iter()
            .filter(|&k| is_uncut(nr + k) && cut.cuts(&self.extras[k].0))
            .map(|k| (nr + k) as u32)
            .collect();
        out.extend(extras);
        out
    }

    /// Where [`SeparationIndicators::path`]'s reduction joins the halves of the class ≥ 1
    /// SI of (`a`, `b`) across `h`. The Reducer cancels only right at the junction (each
    /// tree path is free of back-steps): the step across h against T_a's last step
    /// (face(h)'s T_a parent is the face across), or T_b's first step against the step
    /// across h (T_b leads straight back); then, from the face c reached, T_b's step
    /// from c against T_a's step into c as long as both trees give c the same parent.
    fn junction(&self, a: usize, b: usize, h: u32) -> Junction {
        let (Some(ta), Some(tb)) = (self.trees.get(a), self.trees.get(b)) else {
            return Junction::Broken;
        };
        let parent = |up: &[u32], f: u32| -> Option<u32> {
            let u = *up.get(f as usize)?;
            if u == NONE {
                return None;
            }
            self.twin.get(u as usize).map(|&x| x / 3)
        };
        let Some(&t) = self.twin.get(h as usize) else {
            return Junction::Broken;
        };
        if t == NONE {
            return Junction::Broken;
        }
        let (f1, f2) = (h / 3, t / 3);
        let mut c = if parent(&ta.up, f1) == Some(f2) {
            f2
        } else if parent(&tb.up, f2) == Some(f1) {
            f1
        } else {
            return Junction::Across;
        };
        for _ in 0..=ta.up.len() {
            match (parent(&ta.up, c), parent(&tb.up, c)) {
                (Some(x), Some(y)) if x == y => c = x,
                _ => return Junction::At(c),
            }
        }
        Junction::Broken
    }

    /// Starts `reducer` with the T_a path from its root to face `f` (a tree path has no
    /// back-steps to cancel).
    fn push_tree_path(&self, a: usize, f: u32, reducer: &mut Reducer) {
        let up = &self.trees[a].up;
        reducer.faces.clear();
        reducer.crossed.clear();
        reducer.faces.push(f);
        // Walk up to the root, then reverse; the forest has no cycles, the bound only
        // guards against a corrupted one.
        let mut cur = f;
        while let Some(&h) = up.get(cur as usize) {
            if h == NONE || reducer.faces.len() > up.len() {
                break;
            }
            let t = self.twin[h as usize];
            cur = t / 3;
            reducer.faces.push(cur);
            reducer.crossed.push(t);
        }
        reducer.faces.reverse();
        reducer.crossed.reverse();
    }

    /// Fills `reducer` with T_a's path to face(h), the step across `h`, and T_b's path
    /// from the face across back to its root, back-steps cancelled.
    fn build_crossing(&self, a: usize, b: usize, h: u32, reducer: &mut Reducer) {
        let t = self.twin[h as usize];
        self.push_tree_path(a, h / 3, reducer);
        reducer.step(h, t / 3);
        let up = &self.trees[b].up;
        let mut cur = t / 3;
        for _ in 0..up.len() {
            let u = up[cur as usize];
            if u == NONE {
                break;
            }
            let g = self.twin[u as usize] / 3;
            reducer.step(u, g);
            cur = g;
        }
    }
}

/// How [`SeparationIndicators::path`] joins the two halves of a class ≥ 1 indicator
/// across its half-edge h (f1 = face(h), f2 = the face across).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Junction {
    /// Nothing cancels: T_a's path to f1, the step across h, T_b's path from f2.
    Across,
    /// Back-steps cancel: T_a's path to this face, then T_b's path from it.
    At(u32),
    /// The forests are not what the construction builds (a cycle, a dangling
    /// half-edge): only the materialised path is to be trusted.
    Broken,
}
