//! The cut test of a loop against separation indicators (heuristic I): a loop's passes
//! per half-edge, and the crossing counts of a forest's tree paths against it.

use super::DualPath;
use crate::covering::Covering;
use crate::mesh::{NONE, TriMesh};
use crate::propagate::{BoundaryPath, Loop};

/// A loop prepared for fast cut tests against many SIs.
///
/// Per half-edge along the loop (both half-edges of each mesh edge the loop runs along),
/// the loop's direction index k in that half-edge's face, once per pass of the loop; a
/// bit set over the half-edges answers "no pass here" for most steps of a dual path.
#[derive(Debug, Clone, Default)]
pub struct LoopCut {
    /// Bit h set iff half-edge h carries a pass.
    mask: Vec<u64>,
    /// (half-edge, k), sorted.
    pub(super) passes: Vec<(u32, u8)>,
}

impl LoopCut {
    /// Prepares loop `lp` (on `mesh`, lifted with `covering`). Steps between vertices that
    /// share no edge are ignored.
    pub fn new(mesh: &TriMesh, covering: &Covering, lp: &Loop) -> LoopCut {
        Self::of_curve(mesh, covering, &lp.vertices, &lp.sheets, true)
    }

    /// Prepares dual path `path` alike: its steps from boundary to boundary (a path
    /// cuts an SI as a loop does, by crossing it).
    pub fn of_path(mesh: &TriMesh, covering: &Covering, path: &BoundaryPath) -> LoopCut {
        Self::of_curve(mesh, covering, &path.vertices, &path.sheets, false)
    }

    /// The passes of a closed or open curve's steps.
    fn of_curve(
        mesh: &TriMesh,
        covering: &Covering,
        vertices: &[u32],
        sheets: &[u8],
        closed: bool,
    ) -> LoopCut {
        let n = vertices.len().min(sheets.len());
        let nv = mesh.n_vertices();
        let steps = if closed { n } else { n.saturating_sub(1) };
        let mut passes = Vec::with_capacity(2 * n);
        for i in 0..steps {
            let j = (i + 1) % n;
            let (v, w) = (vertices[i], vertices[j]);
            if v as usize >= nv || w as usize >= nv {
                continue;
            }
            let Some(h) = mesh.halfedge_between(v, w) else {
                continue;
            };
            passes.push((h, covering.direction_in_face(h, sheets[i] % 4)));
            if let Some(t) = mesh.twin(h) {
                passes.push((t, covering.direction_in_face(t, sheets[j] % 4)));
            }
        }
        passes.sort_unstable();
        let mut mask = vec![0u64; mesh.n_halfedges().div_ceil(64)];
        for &(h, _) in &passes {
            mask[(h / 64) as usize] |= 1u64 << (h % 64);
        }
        LoopCut { mask, passes }
    }

    /// How often the loop crosses each of the SI's four lifts on M4: a step of the dual
    /// path across edge e (from `faces[i]` to `faces[i+1]`) crosses every pass of the
    /// loop along e once; the crossing lies on lift j = (k_L − `dirs[i]`) mod 4, k_L = the
    /// loop's direction index in `faces[i]` there.
    pub fn crossings(&self, path: &DualPath) -> [u32; 4] {
        let mut count = [0u32; 4];
        for (i, &h) in path.crossed.iter().enumerate() {
            let hit = self
                .mask
                .get((h / 64) as usize)
                .is_some_and(|w| (w >> (h % 64)) & 1 == 1);
            if !hit {
                continue;
            }
            let d = path.dirs.get(i).copied().unwrap_or(0) % 4;
            let start = self.passes.partition_point(|&(x, _)| x < h);
            for &(_, k) in self.passes[start..].iter().take_while(|&&(x, _)| x == h) {
                count[usize::from((4 + k - d) % 4)] += 1;
            }
        }
        count
    }

    /// Heuristic I of the paper: cut iff the total is odd, or it is even, non-zero and
    /// spread over more than one lift.
    pub fn cuts(&self, path: &DualPath) -> bool {
        heuristic_cuts(self.crossings(path))
    }

    /// Per direction index k, how many passes of the loop run along half-edge `h`: a
    /// dual step across `h` at direction index d adds `rotated(.., d)` of it to the
    /// crossing counts.
    #[inline]
    pub(super) fn pass_counts(&self, h: u32) -> Lifts {
        let mut count = [0u32; 4];
        let hit = self
            .mask
            .get((h / 64) as usize)
            .is_some_and(|w| (w >> (h % 64)) & 1 == 1);
        if hit {
            let start = self.passes.partition_point(|&(x, _)| x < h);
            for &(_, k) in self.passes[start..].iter().take_while(|&&(x, _)| x == h) {
                count[usize::from(k % 4)] += 1;
            }
        }
        count
    }

    /// Number of loop passes recorded (two per interior edge step).
    pub fn n_passes(&self) -> usize {
        self.passes.len()
    }
}

/// Crossing counts per lift 0..4.
pub(super) type Lifts = [u32; 4];

/// Heuristic I on crossing counts (see [`LoopCut::cuts`]).
pub(super) fn heuristic_cuts(c: Lifts) -> bool {
    let total: u32 = c.iter().sum();
    total % 2 == 1 || c.iter().filter(|&&x| x > 0).count() > 1
}

/// The counts `v` of a path (or per-k pass counts) seen by a path whose lift 0 starts at
/// direction index `s`: a pass of direction k lies on lift (k − d − s) mod 4, which is
/// lift (k − d) − s of `v`'s reckoning.
#[inline]
pub(super) fn rotated(v: Lifts, s: u8) -> Lifts {
    let s = usize::from(s % 4);
    [v[s], v[(s + 1) % 4], v[(s + 2) % 4], v[(s + 3) % 4]]
}

#[inline]
pub(super) fn added(a: Lifts, b: Lifts) -> Lifts {
    [
        a[0].wrapping_add(b[0]),
        a[1].wrapping_add(b[1]),
        a[2].wrapping_add(b[2]),
        a[3].wrapping_add(b[3]),
    ]
}

/// One forest's share of a [`SeparationIndicators::cut_by`]: per position of an SI, the
/// counts of its first half with the direction index its second half starts at, and the
/// counts of second halves (in their own start direction).
pub(super) type HalfCounts = (Vec<(u32, Lifts, u8)>, Vec<(u32, Lifts)>);

/// The crossing counts of one face's tree paths against one loop.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct FaceCounts {
    /// Root → f, lift 0 starting at the root's direction 0.
    pub(super) down: Lifts,
    /// f → root, lift 0 starting at f's direction 0.
    pub(super) up: Lifts,
    /// Direction index in f of the root → f path's lift 0 (its last `dirs` entry).
    pub(super) dir: u8,
}

/// The crossing counts of the tree paths of one forest against one loop, computed for the
/// faces asked and their ancestors only (scratch of [`SeparationIndicators::cut_by`],
/// reused between forests; one record per face so that a parent's look-up is one cache
/// line; `stamp` says which records are of the current forest).
#[derive(Debug, Default)]
pub(super) struct TreeCounts {
    faces: Vec<FaceCounts>,
    stamp: Vec<u32>,
    epoch: u32,
    chain: Vec<u32>,
}

impl TreeCounts {
    /// Forgets the counts, for a forest of `nf` faces.
    pub(super) fn reset(&mut self, nf: usize) {
        if self.faces.len() < nf {
            self.faces.resize(nf, FaceCounts::default());
            self.stamp.resize(nf, 0);
        }
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
    }

    /// The counts of face `f` of `up` (a forest of twins, see [`forest_of_twins`];
    /// `f < up.len()`) against `cut`: climbs to a finished face or a root, then finishes
    /// the chain top-down, parents before children.
    pub(super) fn counts(
        &mut self,
        f: u32,
        up: &[u32],
        twin: &[u32],
        matching: &[u8],
        cut: &LoopCut,
    ) -> FaceCounts {
        let nf = up.len();
        let m = |h: u32| matching.get(h as usize).copied().unwrap_or(0);
        // The half-edge across from `u` into the parent, if any.
        let parent = |u: u32| {
            if u == NONE {
                return None;
            }
            twin.get(u as usize)
                .copied()
                .filter(|&x| ((x / 3) as usize) < nf)
        };
        self.chain.clear();
        let mut cur = f;
        while (cur as usize) < nf && self.stamp[cur as usize] != self.epoch {
            self.chain.push(cur);
            let u = up[cur as usize];
            // A forest of twins has no dangling parent or cycle; be safe all the same.
            let Some(x) = parent(u) else {
                break;
            };
            if self.chain.len() > nf {
                break;
            }
            cur = x / 3;
        }
        while let Some(c) = self.chain.pop() {
            let c = c as usize;
            let u = up[c];
            let mut fc = FaceCounts::default();
            if let Some(x) = parent(u) {
                // Parent p, entered from p across x = twin(u); left upwards across u.
                let p = self.faces[(x / 3) as usize];
                fc.down = added(p.down, rotated(cut.pass_counts(x), p.dir));
                fc.dir = (p.dir + m(x)) % 4;
                fc.up = added(cut.pass_counts(u), rotated(p.up, m(u)));
            }
            self.faces[c] = fc;
            self.stamp[c] = self.epoch;
        }
        self.faces.get(f as usize).copied().unwrap_or_default()
    }
}
