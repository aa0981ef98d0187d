//! The lazy max-first greedy of paper section 5.2, with its post-validation.
//!
//! Candidates are computed lazily: the candidate of an SI is the c_α-smallest loop, among
//! the minimal loops through the SI's vertices (on two of the four lifts), that cuts it;
//! one candidate usually cuts many other SIs, whose own candidates are then not needed
//! yet. Each step adds the largest candidate, drops the SIs it cuts and the candidates it
//! would cross on M2, and computes candidates for the SIs no remaining candidate cuts.
//!
//! When no candidate is left, the regions of the arrangement are flood-filled
//! ([`crate::arrange`]): two singularities in one region, or a region that is not a disc
//! (singularity-free ones included, so that a torus without singularities gets its two
//! loops), become new SIs, and the greedy goes on.
//!
//! On a surface with boundary the curves are loops kept inside and dual paths from
//! boundary to boundary ([`crate::propagate::BoundaryPath`]); an SI's candidate is the
//! cheaper of the two, and the paths are obstacles, cut SIs and are pruned and swapped
//! like loops (see [`crate::propagate`]'s path module for the extension as a whole).
//!
//! Then the arrangement is made more economical, as paper section 6 allows: loops that
//! others made redundant are dropped (`prune`), and loops are replaced by others that
//! cross fewer loops (`swap`). Patches are the loops' intersections, so this is what
//! makes the layout simple: the greedy alone leaves regular regions (valence 4, no
//! singularity) that a better choice of loops does not need.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use thiserror::Error;

use super::indicators::{DualPath, LoopCut, SeparationIndicators};
use crate::arrange::{ArrangeError, Arrangement};
use crate::covering::Covering;
use crate::crossing::{PathRef, count_crossings, count_self_crossings};
use crate::field::CrossField;
use crate::mesh::{NONE, TriMesh};
use crate::propagate::{
    BoundaryExits, BoundaryPath, Known, Loop, LoopSearch, Obstacles, OddCrossing, PropagationGraph,
    ReturnClasses, SearchCache, SearchScratch, Traced,
};
use crate::shortest_path::{ShortestPaths, Ties};
use crate::union_find::UnionFind;
use crate::watch::{Progress, Stopped, Watch};

/// Options of the greedy.
#[derive(Debug, Clone, PartialEq)]
pub struct SeparationOptions {
    /// The most loops added before giving up. Default: `1000`.
    pub max_loops: usize,
    /// The most post-validation rounds. Default: `16`.
    pub max_rounds: usize,
    /// Search every how-manieth vertex of an SI first, then the ones around the best
    /// (see the candidate search). `1` searches from every vertex, as the paper does.
    /// Default: `3`.
    pub start_stride: usize,
    /// Keep loops apart ([`Obstacles::keep_apart`]): no two loops share an edge or touch,
    /// and crossings are of two loops at a vertex. The paper lets loops run along each
    /// other; apart, the arrangement's regions all hold triangles, which the layout's
    /// embedding needs. Default: `true`.
    pub keep_loops_apart: bool,
    /// After the greedy, drop loops the arrangement does not need (`prune`).
    /// Default: `true`.
    pub prune: bool,
    /// After pruning, the most loops taken out in turn to be replaced by others that give
    /// fewer intersections (`swap`); each trial costs a few loop searches per SI left
    /// unseparated. `0` for none. Default: `12`.
    pub swap_trials: usize,
    /// After swapping, add loops until the arrangement has at least this many
    /// intersections (patches), for layouts finer than the singularities need
    /// (`refine`). Default: `0` (none added).
    pub min_intersections: usize,
    /// Polled between loop searches; the greedy reports its loops and the SIs left
    /// uncut to it. Default: [`Watch::default`], which never stops.
    pub watch: Watch,
    /// Answer repeated loop searches from earlier ones whose settled vertices no loop
    /// added or removed since comes near ([`SearchCache`]). The loops are the same
    /// either way; `false` searches every time (for the tests). Default: `true`.
    pub reuse_searches: bool,
}

impl Default for SeparationOptions {
    fn default() -> Self {
        SeparationOptions {
            max_loops: 1000,
            max_rounds: 16,
            start_stride: 3,
            keep_loops_apart: true,
            prune: true,
            swap_trials: 12,
            min_intersections: 0,
            watch: Watch::default(),
            reuse_searches: true,
        }
    }
}

/// Why the separation failed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SeparateError {
    /// The loops found do not form an arrangement (an internal inconsistency).
    #[error("the loop arrangement is inconsistent: {0}")]
    Arrangement(#[from] ArrangeError),
    /// The watch stopped the greedy ([`SeparationOptions::watch`]).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// What the greedy did, for the report and the tests.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SeparationStats {
    /// Separation indicators built from the field (pairs and self classes).
    pub indicators: usize,
    /// Indicators added by post-validation.
    pub extra_indicators: usize,
    /// Candidates computed before the first loop was added.
    pub initial_candidates: usize,
    /// Candidates computed later.
    pub recomputed_candidates: usize,
    /// Minimal-loop searches run.
    pub searches: usize,
    /// Post-validation rounds that found something to separate.
    pub rounds: usize,
    /// The cost of every loop when it was added, in order, with the largest cost among
    /// the other candidates at that moment (the greedy is max-first: never larger).
    pub picks: Vec<(f64, f64)>,
    /// Indicators that no admissible loop cuts.
    pub hopeless: usize,
    /// Candidate searches that needed the odd-crossing constraint.
    pub odd_searches: usize,
    /// Loops dropped after the greedy as not needed (`prune`).
    pub pruned: usize,
    /// Loops replaced after pruning (`swap`).
    pub swapped: usize,
    /// Loops added for [`SeparationOptions::min_intersections`] (`refine`).
    pub refined: usize,
}

/// The greedy's result: the dual loops (and paths) and their arrangement.
#[derive(Debug, Clone)]
pub struct Separation {
    /// The loops, in the order they were added.
    pub loops: Vec<Loop>,
    /// On a surface with boundary, the dual paths from boundary to boundary, in the
    /// order they were added (numbered after the loops in the arrangement). Empty on a
    /// closed surface.
    pub paths: Vec<BoundaryPath>,
    /// Their arrangement (the last post-validation flood fill).
    pub arrangement: Arrangement,
    /// Counts.
    pub stats: SeparationStats,
}

/// A curve of the dual structure: a loop, or on a surface with boundary a dual path.
#[derive(Debug, Clone)]
enum Curve {
    Loop(Loop),
    Path(BoundaryPath),
}

impl Curve {
    fn cost(&self) -> f64 {
        match self {
            Curve::Loop(l) => l.cost,
            Curve::Path(p) => p.cost,
        }
    }

    fn view(&self) -> CurveRef<'_> {
        match self {
            Curve::Loop(l) => CurveRef::of_loop(l),
            Curve::Path(p) => CurveRef::of_path(p),
        }
    }

    fn cut(&self, mesh: &TriMesh, covering: &Covering) -> LoopCut {
        match self {
            Curve::Loop(l) => LoopCut::new(mesh, covering, l),
            Curve::Path(p) => LoopCut::of_path(mesh, covering, p),
        }
    }
}

/// The dual curves of an arrangement: the loops, then the paths (numbered after the
/// loops, as the arrangement numbers them).
#[derive(Debug, Clone, Default)]
struct Curves {
    loops: Vec<Loop>,
    paths: Vec<BoundaryPath>,
}

impl Curves {
    fn len(&self) -> usize {
        self.loops.len() + self.paths.len()
    }

    fn push(&mut self, c: Curve) {
        match c {
            Curve::Loop(l) => self.loops.push(l),
            Curve::Path(p) => self.paths.push(p),
        }
    }

    /// All but the `i`-th.
    fn without(&self, i: usize) -> Curves {
        let mut rest = self.clone();
        rest.remove(i);
        rest
    }

    fn remove(&mut self, i: usize) {
        match i.checked_sub(self.loops.len()) {
            None => {
                self.loops.remove(i);
            }
            Some(j) => {
                self.paths.remove(j);
            }
        }
    }

    fn vertices(&self, i: usize) -> &[u32] {
        match i.checked_sub(self.loops.len()) {
            None => &self.loops[i].vertices,
            Some(j) => &self.paths[j].vertices,
        }
    }

    fn view(&self, i: usize) -> CurveRef<'_> {
        match i.checked_sub(self.loops.len()) {
            None => CurveRef::of_loop(&self.loops[i]),
            Some(j) => CurveRef::of_path(&self.paths[j]),
        }
    }

    fn cost(&self, i: usize) -> f64 {
        match i.checked_sub(self.loops.len()) {
            None => self.loops[i].cost,
            Some(j) => self.paths[j].cost,
        }
    }

    fn arrangement(
        &self,
        mesh: &TriMesh,
        singularities: &[crate::field::Singularity],
    ) -> Result<Arrangement, ArrangeError> {
        Arrangement::with_paths(mesh, singularities, &self.loops, &self.paths)
    }
}

struct Candidate {
    curve: Curve,
    /// The uncut SIs it cuts.
    cuts: Vec<u32>,
}

/// What swap trials resume the greedy on: its inputs and the searches kept so far.
#[derive(Clone, Copy)]
struct Ground<'a> {
    field: &'a CrossField,
    covering: &'a Covering,
    graph: &'a PropagationGraph,
    cache: Option<&'a RefCell<SearchCache>>,
    exits: Option<&'a BoundaryExits>,
}

struct Greedy<'a> {
    field: &'a CrossField,
    covering: &'a Covering,
    graph: &'a PropagationGraph,
    sis: SeparationIndicators,
    uncut: Vec<bool>,
    /// SIs for which no candidate exists (given the loops when last tried).
    hopeless: Vec<bool>,
    obstacles: Obstacles,
    /// The numbers of the obstacles' loops in `cache`, sorted.
    obstacle_ids: Vec<u32>,
    /// Searches kept for reuse, shared by the greedy and its swap trials.
    cache: Option<&'a RefCell<SearchCache>>,
    /// On a surface with boundary, where dual paths leave it (loops then keep inside).
    exits: Option<&'a BoundaryExits>,
    curves: Curves,
    candidates: Vec<Candidate>,
    stats: SeparationStats,
    start_stride: usize,
    /// The return classes of the lifted graph with the obstacles, and the loop count
    /// they are for: they let searches skip what cannot close a loop.
    classes: Option<(usize, ReturnClasses)>,
    /// Whether post-validation SIs that no minimal loop cuts get the odd-crossing
    /// search (slow: every start, on a doubled graph).
    odd_fallback: bool,
    /// No candidate costs more (c_α): searches stop there.
    max_cost: f64,
}

/// Runs the greedy on a field, its covering and propagation graph.
///
/// Loops kept apart ([`SeparationOptions::keep_loops_apart`]) may leave singularities
/// unseparated or a region that is no disc where there is no room between them; what
/// to do then (subdivide, or let loops run along each other) is decided by
/// [`crate::pipeline`], which sees the layout.
pub fn separate(
    field: &CrossField,
    covering: &Covering,
    graph: &PropagationGraph,
    options: &SeparationOptions,
) -> Result<Separation, SeparateError> {
    let mesh = field.mesh();
    let exits =
        (!field.boundary().is_empty()).then(|| BoundaryExits::new(field, covering, graph.k_ring()));
    let cache = RefCell::new(SearchCache::new(mesh, graph.k_ring()));
    // The cache keeps the loop searches (kept inside on a surface with boundary, as
    // every loop search of the greedy is); the dual paths are among its obstacles.
    let cache = options.reuse_searches.then_some(&cache);
    let ground = Ground {
        field,
        covering,
        graph,
        cache,
        exits: exits.as_ref(),
    };
    let mut greedy = Greedy::new(ground, options);
    greedy.run(options)?;
    let sings = field.singularities();
    let mut arrangement = greedy.curves.arrangement(mesh, sings)?;
    for _ in 0..options.max_rounds {
        if greedy.curves.len() >= options.max_loops {
            break;
        }
        let added = greedy.post_validation_indicators(&arrangement);
        if added == 0 {
            break;
        }
        greedy.stats.rounds += 1;
        let before = greedy.curves.len();
        greedy.run(options)?;
        if greedy.curves.len() == before {
            break;
        }
        arrangement = greedy.curves.arrangement(mesh, sings)?;
    }
    greedy.stats.hopeless = greedy.hopeless.iter().filter(|&&h| h).count();
    if options.prune {
        greedy.stats.pruned = prune(field, &mut greedy.curves, &mut arrangement, &options.watch)?;
    }
    let mut curves = std::mem::take(&mut greedy.curves);
    if options.swap_trials > 0 {
        let sis = greedy.sis.clone();
        greedy.stats.swapped = swap(ground, options, &sis, &mut curves, &mut arrangement)?;
    }
    if arrangement.intersections() < options.min_intersections {
        greedy.stats.refined = refine(ground, options, &mut curves, &mut arrangement)?;
    }
    Ok(Separation {
        loops: curves.loops,
        paths: curves.paths,
        arrangement,
        stats: greedy.stats,
    })
}

/// A candidate additional loop (paper section 6, "Additional Loops").
#[derive(Debug, Clone)]
pub struct ExtraCandidate {
    /// The loop: admissible, and M2-compatible with the loops it was found for.
    pub lp: Loop,
    /// The SI it makes doubly cut (an index into [`SeparationIndicators::new`]'s list).
    pub indicator: usize,
}

/// Which of an SI's two lifts to M2 are cut, from its crossing counts per M4 lift
/// ([`LoopCut::crossings`], summed over loops): M2 lift m is M4 lifts m and m + 2, and is
/// cut when crossed an odd number of times, or on both of its M4 lifts (heuristic I
/// restricted to it).
pub fn m2_lifts_cut(c: [u32; 4]) -> [bool; 2] {
    let cut = |m: usize| {
        let (a, b) = (c[m], c[m + 2]);
        (a + b) % 2 == 1 || (a > 0 && b > 0)
    };
    [cut(0), cut(1)]
}

/// Candidates for additional loops (paper section 6): for each SI that `loops` cut on
/// one lift of M2 only, the cheapest admissible minimal loop through it that cuts its
/// other lift, crossing none of `loops` on M2 (kept apart from them as
/// `options.keep_loops_apart` says). Adding one makes that SI doubly cut, which changes
/// the irregular nodes' connectivity in the layout: a singly cut SI may be a separatrix
/// of the layout, a doubly cut one cannot.
///
/// The SIs are tried shortest first (those between close singularities are the ones
/// that become separatrices), at most `max_indicators` of them; each candidate appears
/// once, for the first SI that found it.
pub fn extra_candidates(
    field: &CrossField,
    covering: &Covering,
    graph: &PropagationGraph,
    loops: &[Loop],
    options: &SeparationOptions,
    max_indicators: usize,
) -> Vec<ExtraCandidate> {
    let mesh = field.mesh();
    let ground = Ground {
        field,
        covering,
        graph,
        cache: None,
        exits: None,
    };
    let mut greedy = Greedy::new(ground, options);
    let sis = &greedy.sis;
    let cuts: Vec<LoopCut> = loops
        .iter()
        .map(|l| LoopCut::new(mesh, covering, l))
        .collect();
    // Singly cut SIs and the M2 lift a new loop must cut.
    let mut singly: Vec<(f64, usize, usize)> = (0..sis.len())
        .into_par_iter()
        .filter_map(|i| {
            let path = sis.path(i);
            let mut total = [0u32; 4];
            for c in &cuts {
                for (t, x) in total.iter_mut().zip(c.crossings(&path)) {
                    *t += x;
                }
            }
            match m2_lifts_cut(total) {
                [true, false] => Some((sis.length(i), i, 1)),
                [false, true] => Some((sis.length(i), i, 0)),
                _ => None,
            }
        })
        .collect();
    singly.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    singly.truncate(max_indicators);
    for l in loops {
        greedy.obstacles.add_loop(mesh, l);
    }
    greedy.update_classes();
    let mut found: Vec<ExtraCandidate> = Vec::new();
    let mut keys: Vec<Vec<u32>> = Vec::new();
    for (_, i, lift) in singly {
        let path = greedy.sis.path(i);
        let starts = greedy.starts_along(&path);
        let accept = |lp: &Loop| {
            m2_lifts_cut(LoopCut::new(mesh, covering, lp).crossings(&path))[lift]
                && loops
                    .iter()
                    .all(|l| compatible(mesh, CurveRef::of_loop(lp), CurveRef::of_loop(l)))
        };
        let search = greedy.search();
        let run = |which: &[usize], bound: f64| {
            greedy.search_starts(search, false, &accept, &starts, which, bound)
        };
        let (lp, _) = cheapest_cut(&run, starts.len(), options.start_stride, greedy.max_cost);
        let Some(lp) = lp else { continue };
        // The same loop found from another SI (its vertex set, whatever its start).
        let mut key = lp.vertices.clone();
        key.sort_unstable();
        if !keys.contains(&key) {
            keys.push(key);
            found.push(ExtraCandidate { lp, indicator: i });
        }
    }
    found
}

/// Whether loop `lp` may join `loops` as the greedy would let it: admissible on its own,
/// crossing none of them on M2 nor running along one on the other sheet, and, with
/// `options.keep_loops_apart`, apart from them all and from itself (see
/// [`Obstacles::keep_apart`]); feature curves are obstacles as in the greedy.
pub fn may_join(
    field: &CrossField,
    covering: &Covering,
    k_ring: u32,
    loops: &[Loop],
    lp: &Loop,
    options: &SeparationOptions,
) -> bool {
    let mesh = field.mesh();
    if !admissible(mesh, CurveRef::of_loop(lp))
        || !loops
            .iter()
            .all(|l| compatible(mesh, CurveRef::of_loop(lp), CurveRef::of_loop(l)))
    {
        return false;
    }
    let obstacles = obstacles_of(field, covering, k_ring, options, loops);
    obstacles.admits(mesh, lp) && obstacles.admits_itself(mesh, lp)
}

/// `loops` as obstacles for new loops, as the greedy sets them up: kept apart as
/// `options` say, with the feature curves.
fn obstacles_of(
    field: &CrossField,
    covering: &Covering,
    k_ring: u32,
    options: &SeparationOptions,
    loops: &[Loop],
) -> Obstacles {
    curve_obstacles(field, covering, k_ring, options, loops, &[])
}

/// `loops` and `paths` as obstacles, as [`obstacles_of`].
fn curve_obstacles(
    field: &CrossField,
    covering: &Covering,
    k_ring: u32,
    options: &SeparationOptions,
    loops: &[Loop],
    paths: &[BoundaryPath],
) -> Obstacles {
    let mut obstacles = Obstacles::new(field.mesh(), k_ring)
        .keep_apart(options.keep_loops_apart)
        .along_features(field, covering);
    for l in loops {
        obstacles.add_loop(field.mesh(), l);
    }
    for p in paths {
        obstacles.add_path(field.mesh(), p);
    }
    obstacles
}

impl<'a> Greedy<'a> {
    /// No loops yet, every SI of the field uncut (on a surface with boundary, also
    /// one per interior singularity towards the boundary).
    fn new(ground: Ground<'a>, options: &SeparationOptions) -> Greedy<'a> {
        let field = ground.field;
        let mut sis = SeparationIndicators::new(field);
        if ground.exits.is_some() {
            for p in boundary_indicators(field) {
                let len = dual_length(field.mesh(), &p);
                sis.push_extra(p, len);
            }
        }
        let n = sis.len();
        let mut greedy = Greedy::resumed(ground, options, sis, Curves::default(), f64::INFINITY);
        greedy.stats.indicators = n;
        greedy.uncut = vec![true; n];
        greedy.odd_fallback = true;
        greedy
    }

    /// A greedy resumed on `curves`, with every SI of `sis` taken as cut (new ones come
    /// from the post-validation), whose candidates cost at most `max_cost`.
    fn resumed(
        ground: Ground<'a>,
        options: &SeparationOptions,
        sis: SeparationIndicators,
        curves: Curves,
        max_cost: f64,
    ) -> Greedy<'a> {
        let Ground {
            field,
            covering,
            graph,
            cache,
            exits,
        } = ground;
        let n = sis.len();
        let obstacles = curve_obstacles(
            field,
            covering,
            graph.k_ring(),
            options,
            &curves.loops,
            &curves.paths,
        );
        let obstacle_ids = cache.map_or_else(Vec::new, |c| {
            c.borrow_mut()
                .curve_obstacle_ids(field.mesh(), &curves.loops, &curves.paths)
        });
        Greedy {
            field,
            covering,
            graph,
            stats: SeparationStats::default(),
            sis,
            uncut: vec![false; n],
            hopeless: vec![false; n],
            obstacles,
            obstacle_ids,
            cache,
            exits,
            curves,
            candidates: Vec::new(),
            start_stride: options.start_stride,
            classes: None,
            odd_fallback: false,
            max_cost,
        }
    }

    fn mesh(&self) -> &TriMesh {
        self.field.mesh()
    }

    /// Greedy steps until no candidate is left, or the watch stops them.
    fn run(&mut self, options: &SeparationOptions) -> Result<(), Stopped> {
        while self.curves.len() < options.max_loops {
            self.progress(&options.watch)?;
            self.fill_candidates(&options.watch)?;
            // The largest candidate; ties to the earliest computed.
            let Some(best) = (0..self.candidates.len()).max_by(|&a, &b| {
                let (ca, cb) = (
                    self.candidates[a].curve.cost(),
                    self.candidates[b].curve.cost(),
                );
                ca.total_cmp(&cb).then(b.cmp(&a))
            }) else {
                break;
            };
            let c = self.candidates.swap_remove(best);
            let runner_up = self
                .candidates
                .iter()
                .map(|c| c.curve.cost())
                .fold(f64::NEG_INFINITY, f64::max);
            self.stats.picks.push((c.curve.cost(), runner_up));
            for &j in &c.cuts {
                self.uncut[j as usize] = false;
            }
            let mesh = self.field.mesh();
            match &c.curve {
                Curve::Loop(lp) => {
                    self.obstacles.add_loop(mesh, lp);
                    if let Some(cache) = self.cache {
                        let id = cache.borrow_mut().loop_id(mesh, lp);
                        let at = self.obstacle_ids.partition_point(|&x| x < id);
                        self.obstacle_ids.insert(at, id);
                    }
                }
                Curve::Path(p) => {
                    self.obstacles.add_path(mesh, p);
                    if let Some(cache) = self.cache {
                        let id = cache.borrow_mut().path_id(mesh, p);
                        let at = self.obstacle_ids.partition_point(|&x| x < id);
                        self.obstacle_ids.insert(at, id);
                    }
                }
            }
            // Candidates that would cross the new curve on M2 (or run along it on the
            // other sheet) are no longer admissible; the others keep only uncut SIs.
            let uncut = &self.uncut;
            let new = &c.curve;
            let obstacles = &self.obstacles;
            let mut kept: Vec<Candidate> = std::mem::take(&mut self.candidates)
                .into_par_iter()
                .filter(|k| {
                    compatible(mesh, new.view(), k.curve.view())
                        && admits(obstacles, mesh, &k.curve)
                })
                .collect();
            for k in &mut kept {
                k.cuts.retain(|&j| uncut[j as usize]);
            }
            kept.retain(|k| !k.cuts.is_empty());
            self.candidates = kept;
            self.curves.push(c.curve);
        }
        Ok(())
    }

    /// Reports the loops added and the SIs left uncut to `watch`, and polls it.
    fn progress(&self, watch: &Watch) -> Result<(), Stopped> {
        watch.report(|| Progress {
            what: "separation",
            counts: vec![
                (self.curves.len(), "loops added"),
                (
                    self.uncut.iter().filter(|&&u| u).count(),
                    "indicators uncut",
                ),
            ],
        });
        watch.check()
    }

    /// Computes candidates for uncut SIs that no candidate cuts, longest SI first
    /// (polling `watch` before each search).
    fn fill_candidates(&mut self, watch: &Watch) -> Result<(), Stopped> {
        let n = self.sis.len();
        let mut covered = vec![false; n];
        for c in &self.candidates {
            for &j in &c.cuts {
                covered[j as usize] = true;
            }
        }
        let mut order: Vec<u32> = (0..n as u32)
            .filter(|&i| {
                self.uncut[i as usize] && !covered[i as usize] && !self.hopeless[i as usize]
            })
            .collect();
        let lengths: Vec<f64> = order.iter().map(|&i| self.sis.length(i as usize)).collect();
        let mut by_length: Vec<usize> = (0..order.len()).collect();
        by_length.sort_by(|&a, &b| lengths[b].total_cmp(&lengths[a]).then(a.cmp(&b)));
        order = by_length.into_iter().map(|k| order[k]).collect();
        for i in order {
            if covered[i as usize] {
                continue;
            }
            watch.check()?;
            match self.candidate(i as usize) {
                Some(curve) => {
                    let cut = curve.cut(self.mesh(), self.covering);
                    let cuts: Vec<u32> = self.sis.cut_by(&cut, &self.uncut);
                    for &j in &cuts {
                        covered[j as usize] = true;
                    }
                    if self.curves.len() == 0 {
                        self.stats.initial_candidates += 1;
                    } else {
                        self.stats.recomputed_candidates += 1;
                    }
                    if cuts.is_empty() {
                        // Cannot happen (the candidate cuts its own SI); be safe.
                        self.hopeless[i as usize] = true;
                        continue;
                    }
                    self.candidates.push(Candidate { curve, cuts });
                }
                None => self.hopeless[i as usize] = true,
            }
        }
        Ok(())
    }

    /// The candidate of SI `i`: the cheapest minimal loop through one of its vertices,
    /// on sheet 0 or 1, that cuts it and is admissible; on a surface with boundary, the
    /// cheapest minimal dual path likewise when that is cheaper. For an SI of the
    /// post-validation, if none of those cuts it (close singularities, or a region
    /// squeezed between loops), the cheapest loop through its vertices that crosses it
    /// an odd number of times. (Not for the initial SIs: such loops are long, and
    /// max-first would pick them before the loops that make the layout.)
    fn candidate(&mut self, i: usize) -> Option<Curve> {
        let path = self.sis.path(i);
        let starts = self.starts_along(&path);
        self.update_classes();
        let (found, searches, odd) = self.candidate_search(i, &path, &starts);
        self.stats.searches += searches;
        self.stats.odd_searches += usize::from(odd);
        found
    }

    /// The searches of [`Greedy::candidate`]: the curve, the number of searches, and
    /// whether the odd-crossing search was needed.
    fn candidate_search(
        &self,
        i: usize,
        path: &DualPath,
        starts: &[(u32, u8)],
    ) -> (Option<Curve>, usize, bool) {
        let search = self.search();
        let (mesh, covering) = (self.field.mesh(), self.covering);
        let cuts = |lp: &Loop| LoopCut::new(mesh, covering, lp).cuts(path);
        let loops = |which: &[usize], bound: f64| {
            self.search_starts(search, true, &cuts, starts, which, bound)
        };
        let (found, mut searches) =
            cheapest_cut(&loops, starts.len(), self.start_stride, self.max_cost);
        let mut found = found.map(Curve::Loop);
        if let Some(exits) = self.exits {
            // A path only where it is cheaper than the loop: ties go to the loop.
            let bound = found
                .as_ref()
                .map_or(self.max_cost, |c| c.cost().min(self.max_cost));
            let path_cuts = |p: &BoundaryPath| LoopCut::of_path(mesh, covering, p).cuts(path);
            let paths = |which: &[usize], bound: f64| {
                self.search_path_starts(exits, &path_cuts, starts, which, bound)
            };
            let (cheaper, more) = cheapest_cut(&paths, starts.len(), self.start_stride, bound);
            searches += more;
            if let Some(p) = cheaper.filter(|p| p.cost < bound) {
                found = Some(Curve::Path(p));
            }
        }
        if found.is_some() || i < self.stats.indicators || !self.odd_fallback {
            return (found, searches, false);
        }
        let crossed: Vec<u32> = path.crossed.iter().map(|&h| mesh.edge(h)).collect();
        let odd = OddCrossing::new(mesh, &crossed, self.graph.k_ring());
        // Every start: this is the last resort for the SI.
        let odd_search = search.crossing_odd(&odd);
        let odd_loops = |which: &[usize], bound: f64| {
            self.search_starts(odd_search, false, &cuts, starts, which, bound)
        };
        let (found, more) = cheapest_cut(&odd_loops, starts.len(), 1, self.max_cost);
        (found.map(Curve::Loop), searches + more, true)
    }

    /// The start positions of loops that may cross `path`: a loop crosses the SI only by
    /// running along an edge it crosses, through both ends of that edge, so one end of
    /// every crossed edge is start enough (on sheets 0 and 1).
    fn starts_along(&self, path: &DualPath) -> Vec<(u32, u8)> {
        let mesh = self.field.mesh();
        let mut starts: Vec<(u32, u8)> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for &h in &path.crossed {
            let v = mesh.tail(h);
            let v = if self.covering.is_branch_point(v) {
                mesh.head(h)
            } else {
                v
            };
            if !self.covering.is_branch_point(v) && seen.insert(v) {
                starts.push((v, 0));
                starts.push((v, 1));
            }
        }
        starts
    }

    /// Recomputes the return classes if loops were added since (they change with the
    /// obstacles only).
    fn update_classes(&mut self) {
        let loops = self.obstacles.n_loops();
        if self.classes.as_ref().is_none_or(|(n, _)| *n != loops) {
            let search = LoopSearch::new(self.field.mesh(), self.covering, self.graph)
                .avoiding(&self.obstacles);
            self.classes = Some((loops, search.return_classes()));
        }
    }

    /// The loop search avoiding the curves so far (inside the surface, if it has a
    /// boundary), within the return classes if known.
    fn search(&self) -> LoopSearch<'_> {
        let search =
            LoopSearch::new(self.field.mesh(), self.covering, self.graph).avoiding(&self.obstacles);
        let search = match self.exits {
            Some(exits) => search.inside(exits),
            None => search,
        };
        match &self.classes {
            Some((n, classes)) if *n == self.obstacles.n_loops() => search.within(classes),
            _ => search,
        }
    }

    /// The cheapest admissible loop that `accept`s among the minimal loops through
    /// `starts[k]` for `k` in `which`, cheaper than `bound`: its cost, start and loop.
    /// With `reuse`, the searches the cache can answer are not run again.
    fn search_starts(
        &self,
        search: LoopSearch<'_>,
        reuse: bool,
        accept: &(dyn Fn(&Loop) -> bool + Sync),
        starts: &[(u32, u8)],
        which: &[usize],
        bound: f64,
    ) -> Option<(f64, usize, Loop)> {
        let mesh = self.field.mesh();
        let obstacles = &self.obstacles;
        let cache = self.cache.filter(|_| reuse);
        let fits = |lp: &Loop| {
            accept(lp)
                && admissible(mesh, CurveRef::of_loop(lp))
                && obstacles.admits_itself(mesh, lp)
        };
        let limit = |lp: &Loop| tie_limit(lp.cost);
        // Answers kept from earlier searches, for the bound as given: a search with a
        // lower shared bound (below) would find the same or nothing, which changes no
        // minimum.
        let known: Vec<Known> = match cache {
            Some(c) => {
                let mut c = c.borrow_mut();
                which
                    .iter()
                    .map(|&k| {
                        let (v, s) = starts[k];
                        c.lookup(obstacles, &self.obstacle_ids, v, s, bound)
                    })
                    .collect()
            }
            None => vec![Known::Floor(f32::NEG_INFINITY); which.len()],
        };
        let mut found: Vec<(f64, usize, Loop)> = Vec::new();
        let mut best = bound.to_bits();
        for (&k, known) in which.iter().zip(&known) {
            if let Known::Answer(Some(lp)) = known
                && fits(lp)
            {
                best = best.min(limit(lp));
                found.push((lp.cost, k, lp.clone()));
            }
        }
        // A shared bound prunes the searches; it is kept a little above the best cost so
        // that ties are found by every thread alike and the choice is deterministic.
        let bound = AtomicU64::new(best);
        let missing: Vec<(usize, &Known)> = which
            .iter()
            .zip(&known)
            .filter(|(_, known)| !matches!(known, Known::Answer(_)))
            .map(|(&k, known)| (k, known))
            .collect();
        let trace = cache.is_some() && obstacles.untracked_passes() == 0;
        let searched: Vec<(usize, f64, Traced, Vec<u32>)> = missing
            .par_iter()
            .map_init(SearchScratch::default, |scratch, &(k, known)| {
                let (v, s) = starts[k];
                let b = f64::from_bits(bound.load(Ordering::Relaxed));
                if known.rules_out(b) {
                    return (k, b, Traced::Early, Vec::new());
                }
                let result = if trace {
                    search.minimal_loop_traced(v, s, b, scratch)
                } else {
                    Traced::Searched(search.minimal_loop(v, s, b, scratch).map(|lp| (lp, 0.0)))
                };
                if let Traced::Searched(Some((lp, _))) = &result
                    && fits(lp)
                {
                    bound.fetch_min(limit(lp), Ordering::Relaxed);
                }
                let settled = if trace {
                    scratch.settled().to_vec()
                } else {
                    Vec::new()
                };
                (k, b, result, settled)
            })
            .collect();
        for (k, b, result, settled) in searched {
            let Traced::Searched(result) = result else {
                continue;
            };
            if let Some(c) = cache.filter(|_| trace) {
                let (v, s) = starts[k];
                let kept = result.as_ref().map(|(lp, cost)| (lp, *cost));
                c.borrow_mut()
                    .store(&self.obstacle_ids, v, s, b, kept, settled);
            }
            if let Some((lp, _)) = result
                && fits(&lp)
            {
                found.push((lp.cost, k, lp));
            }
        }
        cheapest(found)
    }

    /// The cheapest admissible dual path that `accept`s among the minimal paths through
    /// `starts[k]` for `k` in `which`, cheaper than `bound`: its cost, start and path
    /// (the counterpart of [`Greedy::search_starts`], without reuse).
    fn search_path_starts(
        &self,
        exits: &BoundaryExits,
        accept: &(dyn Fn(&BoundaryPath) -> bool + Sync),
        starts: &[(u32, u8)],
        which: &[usize],
        bound: f64,
    ) -> Option<(f64, usize, BoundaryPath)> {
        let mesh = self.field.mesh();
        let obstacles = &self.obstacles;
        let search = LoopSearch::new(mesh, self.covering, self.graph).avoiding(obstacles);
        let fits = |p: &BoundaryPath| {
            accept(p)
                && admissible(mesh, CurveRef::of_path(p))
                && obstacles.admits_path_itself(mesh, p)
        };
        let limit = |p: &BoundaryPath| tie_limit(p.cost);
        // A shared bound, kept a little above the best cost, as for loops.
        let shared = AtomicU64::new(bound.to_bits());
        let found: Vec<(f64, usize, BoundaryPath)> = which
            .par_iter()
            .map_init(SearchScratch::default, |scratch, &k| {
                let (v, s) = starts[k];
                let b = f64::from_bits(shared.load(Ordering::Relaxed));
                let p = search.minimal_path(v, s, exits, b, scratch)?;
                if !fits(&p) {
                    return None;
                }
                shared.fetch_min(limit(&p), Ordering::Relaxed);
                Some((p.cost, k, p))
            })
            .flatten()
            .collect();
        cheapest(found)
    }

    /// New SIs from the flood fill of the regions; returns how many.
    fn post_validation_indicators(&mut self, arrangement: &Arrangement) -> usize {
        let mut added = 0;
        let mut new_paths: Vec<DualPath> = Vec::new();
        for (r, region) in arrangement.regions().iter().enumerate() {
            let sings = &region.singularities;
            for pair in sings.windows(2) {
                if let Some(p) = connecting_path(self.field, arrangement, pair[0], pair[1]) {
                    new_paths.push(p);
                }
            }
            // A disc touching the boundary in more than one interval or a whole circle
            // has no homology: what it lacks comes from `boundary_region_paths`.
            if region.euler != 1 && region.faces > 0 {
                new_paths.extend(region_generators(self.field, arrangement, r as u32));
            }
        }
        if self.exits.is_some() {
            new_paths.extend(boundary_region_paths(
                self.field,
                arrangement,
                &self.curves.paths,
            ));
        }
        for p in new_paths {
            let len = dual_length(self.mesh(), &p);
            self.sis.push_extra(p, len);
            self.uncut.push(true);
            self.hopeless.push(false);
            self.stats.extra_indicators += 1;
            added += 1;
        }
        added
    }
}

/// The shared search bound a little above `cost`, as bits (positive f64s order like
/// their bit patterns): kept above the best cost so that ties are found by every
/// thread alike and the choice is deterministic.
fn tie_limit(cost: f64) -> u64 {
    (cost * (1.0 + 1e-4) + 1e-9).to_bits()
}

/// The cheapest of `found` (cost, start, curve), the earliest start on a tie.
fn cheapest<T>(found: Vec<(f64, usize, T)>) -> Option<(f64, usize, T)> {
    found
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
}

/// The search of some of a candidate's starts (indices into them) below a bound: the
/// cheapest curve found, with its cost and start.
type StartSearch<'s, T> = dyn Fn(&[usize], f64) -> Option<(f64, usize, T)> + 's;

/// The cheapest curve that `run` finds through `n_starts` starts (which follow the SI in
/// order, in pairs: sheets 0 and 1 of one vertex) below `bound`, and how many searches it
/// took.
///
/// With a stride above 1, every stride-th start is searched first, then the starts
/// around the best one: neighbouring starts have similar minimal curves, and this saves
/// most searches, which are nearly all of the stage's time.
fn cheapest_cut<T>(
    run: &StartSearch<'_, T>,
    n_starts: usize,
    stride: usize,
    bound: f64,
) -> (Option<T>, usize) {
    // Starts come in pairs (sheets 0 and 1 of one vertex): stride over vertices.
    let vertices = n_starts / 2;
    let stride = stride.max(1);
    if stride == 1 || vertices <= 4 * stride {
        let all: Vec<usize> = (0..n_starts).collect();
        let best = run(&all, bound);
        return (best.map(|b| b.2), all.len());
    }
    let coarse: Vec<usize> = (0..vertices)
        .step_by(stride)
        .flat_map(|v| [2 * v, 2 * v + 1])
        .collect();
    let mut searches = coarse.len();
    let Some(first) = run(&coarse, bound) else {
        // Nothing cuts from the coarse starts: try the others before giving up.
        let rest: Vec<usize> = (0..n_starts).filter(|k| (k / 2) % stride != 0).collect();
        searches += rest.len();
        let best = run(&rest, bound);
        return (best.map(|b| b.2), searches);
    };
    let centre = first.1 / 2;
    let near: Vec<usize> = (centre.saturating_sub(stride - 1)..(centre + stride).min(vertices))
        .filter(|v| v % stride != 0)
        .flat_map(|v| [2 * v, 2 * v + 1])
        .collect();
    searches += near.len();
    let near_bound = f64::from_bits(tie_limit(first.0));
    let best = match run(&near, near_bound) {
        Some(b) if (b.0, b.1) < (first.0, first.1) => b,
        _ => first,
    };
    (Some(best.2), searches)
}

/// What a loop arrangement still lacks, least is best: regions that are no disc, pairs
/// of singularities sharing a region (and interior singularities in a region that
/// touches the boundary, whose node must lie on it), and disc regions whose valence
/// does not match their index (Theorem 4.1).
fn shortfall(field: &CrossField, arrangement: &Arrangement) -> (usize, usize, usize) {
    let regions = arrangement.regions();
    let non_discs = regions.iter().filter(|r| !r.is_disc()).count();
    let mismatched = regions
        .iter()
        .filter(|r| r.is_disc() && !r.valence_matches_index())
        .count();
    (
        non_discs,
        arrangement.unseparated_singularity_pairs() + boundary_singularities(field, arrangement),
        mismatched,
    )
}

/// The interior singularities whose region touches the boundary.
fn boundary_singularities(field: &CrossField, arrangement: &Arrangement) -> usize {
    if field.boundary().is_empty() {
        return 0;
    }
    let mesh = field.mesh();
    field
        .singularities()
        .iter()
        .enumerate()
        .filter(|(i, s)| {
            let r = &arrangement.regions()[arrangement.singularity_region(*i) as usize];
            !mesh.is_boundary_vertex(s.vertex) && r.boundary_intervals + r.boundary_circles > 0
        })
        .count()
}

/// The indices of `n` loops, the one with the most intersections in `arrangement` first
/// (the latest on a tie).
fn most_crossed_first(arrangement: &Arrangement, n: usize) -> Vec<usize> {
    let mut crossings = vec![0usize; n];
    for &(_, a, b) in arrangement.crossings() {
        crossings[a as usize] += 1;
        crossings[b as usize] += 1;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(crossings[i]), std::cmp::Reverse(i)));
    order
}

/// Drops loops the arrangement does not need, and returns how many (paper section 6:
/// a loop may be removed when others make it redundant).
///
/// The greedy adds loops one at a time, each for SIs not cut yet; a later loop can cut
/// everything an earlier one was added for. Such a loop only adds intersections, hence
/// patches, and a regular region on one of its sides. Loops are tried in turn, the one
/// with the most intersections first (the latest on a tie), and one is removed when the
/// arrangement without it lacks nothing more ([`shortfall`]) than with it. Removing loops
/// keeps the arrangement M2-simple, so the rest of the greedy's guarantees hold.
fn prune(
    field: &CrossField,
    curves: &mut Curves,
    arrangement: &mut Arrangement,
    watch: &Watch,
) -> Result<usize, SeparateError> {
    let (mesh, singularities) = (field.mesh(), field.singularities());
    let mut removed = 0;
    loop {
        let now = shortfall(field, arrangement);
        let mut dropped = None;
        for i in most_crossed_first(arrangement, curves.len()) {
            watch.check()?;
            let without = curves.without(i).arrangement(mesh, singularities)?;
            let after = shortfall(field, &without);
            if after.0 <= now.0 && after.1 <= now.1 && after.2 <= now.2 {
                dropped = Some((i, without));
                break;
            }
        }
        let Some((i, without)) = dropped else {
            return Ok(removed);
        };
        curves.remove(i);
        *arrangement = without;
        removed += 1;
    }
}

/// The most a loop found in a `swap` trial may cost, relative to the loop taken out:
/// replacements are loops of about its size, and the bound keeps the searches short.
const SWAP_MAX_COST: f64 = 1.5;

/// Replaces loops by others that give fewer intersections, and returns how many were
/// replaced.
///
/// Max-first picks each loop for the SIs uncut when it was added; once all are in, what
/// a loop is the only one to separate may be separated by a loop crossing fewer others.
/// A loop (most intersections first, each loop once) is taken out, the greedy resumed
/// on what its absence leaves unseparated (the post-validation SIs of the flood fill,
/// without the slow odd-crossing search), and the result pruned; it is kept when it
/// lacks nothing more ([`shortfall`]) and has fewer intersections, and the next trial
/// starts from it. At most [`SeparationOptions::swap_trials`] trials are made.
fn swap(
    ground: Ground<'_>,
    options: &SeparationOptions,
    sis: &SeparationIndicators,
    curves: &mut Curves,
    arrangement: &mut Arrangement,
) -> Result<usize, SeparateError> {
    let field = ground.field;
    let (mesh, singularities) = (field.mesh(), field.singularities());
    let mut swapped = 0;
    let mut tried: Vec<Vec<u32>> = Vec::new();
    'outer: while tried.len() < options.swap_trials {
        let now = shortfall(field, arrangement);
        for i in most_crossed_first(arrangement, curves.len()) {
            let mut key = curves.vertices(i).to_vec();
            key.sort_unstable();
            if tried.contains(&key) {
                continue;
            }
            if tried.len() >= options.swap_trials {
                break 'outer;
            }
            tried.push(key);
            let rest = curves.without(i);
            let max_cost = SWAP_MAX_COST * curves.cost(i);
            let mut greedy = Greedy::resumed(ground, options, sis.clone(), rest, max_cost);
            let mut trial = greedy.curves.arrangement(mesh, singularities)?;
            for _ in 0..options.max_rounds {
                if greedy.post_validation_indicators(&trial) == 0 {
                    break;
                }
                let before = greedy.curves.len();
                greedy.run(options)?;
                if greedy.curves.len() == before {
                    break;
                }
                trial = greedy.curves.arrangement(mesh, singularities)?;
            }
            let mut new_curves = greedy.curves;
            prune(field, &mut new_curves, &mut trial, &options.watch)?;
            let after = shortfall(field, &trial);
            if after.0 <= now.0
                && after.1 <= now.1
                && after.2 <= now.2
                && trial.intersections() < arrangement.intersections()
            {
                *curves = new_curves;
                *arrangement = trial;
                swapped += 1;
                continue 'outer;
            }
        }
        break;
    }
    Ok(swapped)
}

/// How many places `refine` tries in all, per intersection asked for.
const REFINE_TRIES_PER_PATCH: usize = 1;

/// Adds loops until the arrangement has [`SeparationOptions::min_intersections`]
/// intersections, and returns how many were added.
///
/// Each new loop is one of the two minimal loops (one per field direction) through the
/// vertex farthest from every loop, that may join the arrangement, crosses at least one
/// loop and brings the count nearer the one asked for (the nearer of the two): the
/// widest patch is split first. A loop that crosses
/// others splits each disc region it passes into two discs, so the layout stays
/// valid; it is checked anyway ([`shortfall`]). A place where no loop fits is not
/// tried again.
fn refine(
    ground: Ground<'_>,
    options: &SeparationOptions,
    curves: &mut Curves,
    arrangement: &mut Arrangement,
) -> Result<usize, SeparateError> {
    let Ground {
        field,
        covering,
        graph,
        exits,
        ..
    } = ground;
    let mesh = field.mesh();
    let mut obstacles = curve_obstacles(
        field,
        covering,
        graph.k_ring(),
        options,
        &curves.loops,
        &curves.paths,
    );
    let mut tried: Vec<u32> = Vec::new();
    let mut added = 0;
    let mut scratch = SearchScratch::default();
    let budget = REFINE_TRIES_PER_PATCH * options.min_intersections.max(1);
    while arrangement.intersections() < options.min_intersections && tried.len() < budget {
        options.watch.check()?;
        let sources = (0..curves.len())
            .flat_map(|i| curves.vertices(i).iter().copied())
            .chain(tried.iter().copied());
        let dist = distances_from(mesh, sources);
        let Some(v) = (0..mesh.n_vertices() as u32)
            .filter(|&v| !covering.is_branch_point(v) && dist[v as usize].is_finite())
            .max_by(|&a, &b| {
                dist[a as usize]
                    .total_cmp(&dist[b as usize])
                    .then(b.cmp(&a))
            })
        else {
            break;
        };
        if dist[v as usize] <= 0.0 {
            break;
        }
        tried.push(v);
        let search = LoopSearch::new(mesh, covering, graph).avoiding(&obstacles);
        let search = match exits {
            Some(exits) => search.inside(exits),
            None => search,
        };
        let now = shortfall(field, arrangement);
        // How far an arrangement is from the count asked for.
        let target = options.min_intersections;
        let miss = |a: &Arrangement| a.intersections().abs_diff(target);
        let mut best: Option<(Loop, Arrangement)> = None;
        for sheet in [0u8, 1] {
            let Some(lp) = search.minimal_loop(v, sheet, f64::INFINITY, &mut scratch) else {
                continue;
            };
            let new = CurveRef::of_loop(&lp);
            if !admissible(mesh, new)
                || !obstacles.admits(mesh, &lp)
                || !obstacles.admits_itself(mesh, &lp)
                || !(0..curves.len()).all(|i| compatible(mesh, new, curves.view(i)))
            {
                continue;
            }
            let mut with = curves.clone();
            with.loops.push(lp.clone());
            let trial = with.arrangement(mesh, field.singularities())?;
            let after = shortfall(field, &trial);
            let closer = best.as_ref().map_or(miss(arrangement), |b| miss(&b.1));
            if trial.intersections() > arrangement.intersections()
                && miss(&trial) < closer
                && after.0 <= now.0
                && after.1 <= now.1
                && after.2 <= now.2
            {
                best = Some((lp, trial));
            }
        }
        if let Some((lp, trial)) = best {
            obstacles.add_loop(mesh, &lp);
            curves.loops.push(lp);
            *arrangement = trial;
            added += 1;
        }
    }
    Ok(added)
}

/// Shortest distances along mesh edges from `sources` to every vertex.
fn distances_from(mesh: &TriMesh, sources: impl Iterator<Item = u32>) -> Vec<f64> {
    let mut paths = ShortestPaths::new(mesh.n_vertices(), Ties::LargestFirst);
    paths.run(
        sources.map(|v| (v, 0.0)),
        |v, _, relax| {
            for h in mesh.outgoing(v) {
                relax.reach(mesh.head(h), mesh.halfedge_vector(h).length(), h);
            }
        },
        |_, _| false,
    );
    paths.into_dist()
}

/// A curve's vertices and sheets, closed (a loop) or open (a dual path).
#[derive(Clone, Copy)]
struct CurveRef<'c> {
    vertices: &'c [u32],
    sheets: &'c [u8],
    closed: bool,
}

impl<'c> CurveRef<'c> {
    fn of_loop(lp: &'c Loop) -> CurveRef<'c> {
        CurveRef {
            vertices: &lp.vertices,
            sheets: &lp.sheets,
            closed: true,
        }
    }

    fn of_path(p: &'c BoundaryPath) -> CurveRef<'c> {
        CurveRef {
            vertices: &p.vertices,
            sheets: &p.sheets,
            closed: false,
        }
    }

    /// The curve for the crossing counts.
    fn path_ref(self) -> PathRef<'c> {
        let at = if self.closed {
            PathRef::closed(self.vertices)
        } else {
            PathRef::open(self.vertices)
        };
        at.with_sheets(self.sheets)
    }

    /// Its steps: consecutive vertex positions (the last back to the first if closed).
    fn steps(self) -> impl Iterator<Item = (usize, usize)> {
        let n = self.vertices.len();
        let steps = if self.closed { n } else { n.saturating_sub(1) };
        (0..steps).map(move |i| (i, (i + 1) % n))
    }
}

/// Whether a curve may join the arrangement: no crossing with itself on M2, and never
/// running along itself on the other M2 sheet (see [`crate::arrange`]).
fn admissible(mesh: &TriMesh, c: CurveRef<'_>) -> bool {
    if count_self_crossings(mesh, c.path_ref()).map_or(true, |c| c.on_m2 > 0) {
        return false;
    }
    let mut edges = sheet_edges(mesh, c);
    edges.dedup();
    edges.windows(2).all(|w| w[0].0 != w[1].0)
}

/// Whether two curves may be in one arrangement: no crossing on M2, and no edge used on
/// different M2 sheets.
fn compatible(mesh: &TriMesh, a: CurveRef<'_>, b: CurveRef<'_>) -> bool {
    if count_crossings(mesh, a.path_ref(), b.path_ref()).map_or(true, |c| c.on_m2 > 0) {
        return false;
    }
    let (ea, eb) = (sheet_edges(mesh, a), sheet_edges(mesh, b));
    !ea.iter()
        .any(|&(e, s)| eb.binary_search(&(e, 1 - s)).is_ok())
}

/// Whether the obstacles admit a candidate curve (for a path, also that no path among
/// them ends where it does).
fn admits(obstacles: &Obstacles, mesh: &TriMesh, c: &Curve) -> bool {
    match c {
        Curve::Loop(l) => obstacles.admits(mesh, l),
        Curve::Path(p) => {
            !p.ends().iter().any(|&v| obstacles.is_path_end(v)) && obstacles.admits_path(mesh, p)
        }
    }
}

/// The mesh edges of a curve with its M2 sheet on each, sorted. Sheet numbers are
/// relative to each vertex, so the sheet is read at the same end of the edge for every
/// curve: the tail of its canonical half-edge.
fn sheet_edges(mesh: &TriMesh, c: CurveRef<'_>) -> Vec<(u32, u8)> {
    let mut edges: Vec<(u32, u8)> = c
        .steps()
        .filter_map(|(i, j)| {
            let h = mesh.halfedge_between(c.vertices[i], c.vertices[j])?;
            let e = mesh.edge(h);
            let at = if mesh.edge_halfedge(e) == h { i } else { j };
            Some((e, c.sheets[at] % 2))
        })
        .collect();
    edges.sort_unstable();
    edges
}

/// The length of a dual path (centroid to centroid).
fn dual_length(mesh: &TriMesh, p: &DualPath) -> f64 {
    let c = |f: u32| mesh.face_centroid(f);
    let mut len: f64 = p.faces.windows(2).map(|w| c(w[0]).distance(c(w[1]))).sum();
    if p.closed && p.faces.len() > 1 {
        len += c(p.faces[p.faces.len() - 1]).distance(c(p.faces[0]));
    }
    len
}

/// A dual path from singularity `a` to singularity `b` (indices), crossing as few loop
/// strands as it can and then as short as it can.
fn connecting_path(
    field: &CrossField,
    arrangement: &Arrangement,
    a: u32,
    b: u32,
) -> Option<DualPath> {
    let mesh = field.mesh();
    let sa = field.singularities()[a as usize].vertex;
    let sb = field.singularities()[b as usize].vertex;
    let (lo, hi) = mesh.bounding_box();
    let penalty = 10.0 * (hi - lo).length().max(1e-12);
    let sources: Vec<u32> = mesh.vertex_faces(sa).collect();
    let targets: Vec<u32> = mesh.vertex_faces(sb).collect();
    let weight = |h: u32, t: u32| {
        let strands = arrangement.strands_on_edge(mesh.edge(h)) as f64;
        mesh.face_centroid(mesh.face(h))
            .distance(mesh.face_centroid(mesh.face(t)))
            + penalty * strands
    };
    let faces = dual_dijkstra(mesh, &sources, |f| targets.contains(&f), |_| true, weight)?;
    DualPath::from_faces(mesh, field, faces, false)
}

/// The indicators of a surface with boundary besides the field's: per interior
/// singularity, the shortest dual path from it to the boundary (a half-disc region's
/// node lies on the boundary, so no region touching it may hold an interior
/// singularity).
fn boundary_indicators(field: &CrossField) -> Vec<DualPath> {
    let mesh = field.mesh();
    let boundary_faces: Vec<u32> = (0..mesh.n_faces() as u32)
        .filter(|&f| {
            mesh.face_halfedges(f)
                .iter()
                .any(|&h| mesh.twin(h).is_none())
        })
        .collect();
    field
        .singularities()
        .iter()
        .filter(|s| !mesh.is_boundary_vertex(s.vertex))
        .filter_map(|s| {
            let sources: Vec<u32> = mesh.vertex_faces(s.vertex).collect();
            shortest_dual_path(field, &sources, &boundary_faces, |_| true)
        })
        .collect()
}

/// The shortest dual path (centroid to centroid) from a face of `sources` to one of
/// `targets`, through faces with `allowed`.
fn shortest_dual_path(
    field: &CrossField,
    sources: &[u32],
    targets: &[u32],
    allowed: impl Fn(u32) -> bool,
) -> Option<DualPath> {
    let mesh = field.mesh();
    let mut target = vec![false; mesh.n_faces()];
    for &f in targets {
        target[f as usize] = true;
    }
    let faces = dual_dijkstra(
        mesh,
        sources,
        |f| target[f as usize],
        allowed,
        |h, t| centroid_step(mesh, h, t),
    )?;
    DualPath::from_faces(mesh, field, faces, false)
}

/// What the regions touching the boundary still lack, as new SIs: per interior
/// singularity in such a region a dual path from it to the region's boundary, and per
/// region touching two boundary intervals (or an interval and a circle) a dual path
/// inside it from one to the other. Both need a curve across.
fn boundary_region_paths(
    field: &CrossField,
    arrangement: &Arrangement,
    paths: &[BoundaryPath],
) -> Vec<DualPath> {
    let mesh = field.mesh();
    let interval = boundary_interval_labels(mesh, paths);
    let nr = arrangement.regions().len();
    // Per region, its boundary half-edges with their interval.
    let mut touching: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nr];
    for (h, &label) in interval.iter().enumerate() {
        if label != NONE {
            let r = arrangement.face_region(mesh.face(h as u32));
            touching[r as usize].push((label, h as u32));
        }
    }
    let mut out = Vec::new();
    for (r, region) in arrangement.regions().iter().enumerate() {
        let edges = &touching[r];
        if edges.is_empty() || region.faces == 0 {
            continue;
        }
        let inside = |f: u32| arrangement.face_region(f) == r as u32;
        for &i in &region.singularities {
            let v = field.singularities()[i as usize].vertex;
            if mesh.is_boundary_vertex(v) {
                continue;
            }
            let sources: Vec<u32> = mesh.vertex_faces(v).filter(|&f| inside(f)).collect();
            let targets: Vec<u32> = edges.iter().map(|&(_, h)| mesh.face(h)).collect();
            out.extend(shortest_dual_path(field, &sources, &targets, inside));
        }
        let first = edges[0].0;
        let Some(other) = edges.iter().map(|e| e.0).find(|&l| l != first) else {
            continue;
        };
        let from: Vec<u32> = edges
            .iter()
            .filter(|e| e.0 == first)
            .map(|&(_, h)| mesh.face(h))
            .collect();
        let to: Vec<u32> = edges
            .iter()
            .filter(|e| e.0 == other)
            .map(|&(_, h)| mesh.face(h))
            .collect();
        // A face on both intervals (at a path end) needs no path: the curve across is
        // the path itself.
        if from.iter().any(|f| to.contains(f)) {
            continue;
        }
        out.extend(shortest_dual_path(field, &from, &to, inside));
    }
    out
}

/// Per half-edge, the boundary interval it lies on (a number per interval, the same
/// for a whole circle), or `NONE` off the boundary: the path ends cut every boundary
/// loop into intervals.
fn boundary_interval_labels(mesh: &TriMesh, paths: &[BoundaryPath]) -> Vec<u32> {
    let mut ends = vec![false; mesh.n_vertices()];
    for p in paths {
        for v in p.ends() {
            if let Some(x) = ends.get_mut(v as usize) {
                *x = true;
            }
        }
    }
    let mut label = vec![NONE; mesh.n_halfedges()];
    let mut next = 0u32;
    for lp in mesh.boundary_loops() {
        let n = lp.len();
        let first = (0..n)
            .find(|&i| ends[mesh.tail(lp[i]) as usize])
            .unwrap_or(0);
        for d in 0..n {
            let h = lp[(first + d) % n];
            if d > 0 && ends[mesh.tail(h) as usize] {
                next += 1;
            }
            label[h as usize] = next;
        }
        next += 1;
    }
    label
}

/// The distance between the centroids of the faces of half-edges `h` and `t`.
fn centroid_step(mesh: &TriMesh, h: u32, t: u32) -> f64 {
    mesh.face_centroid(mesh.face(h))
        .distance(mesh.face_centroid(mesh.face(t)))
}

/// Dijkstra on faces from `sources` to the first face with `is_target`, moving only to
/// faces with `allowed`; returns the face sequence.
fn dual_dijkstra(
    mesh: &TriMesh,
    sources: &[u32],
    is_target: impl Fn(u32) -> bool,
    allowed: impl Fn(u32) -> bool,
    weight: impl Fn(u32, u32) -> f64,
) -> Option<Vec<u32>> {
    let mut paths = ShortestPaths::new(mesh.n_faces(), Ties::LargestFirst);
    let target = paths.run(
        sources.iter().map(|&f| (f, 0.0)),
        |f, _, relax| {
            for h in mesh.face_halfedges(f) {
                let Some(t) = mesh.twin(h) else { continue };
                let g = mesh.face(t);
                if allowed(g) {
                    relax.reach(g, weight(h, t), f);
                }
            }
        },
        |f, _| is_target(f),
    )?;
    // Parents are faces; the sources have none.
    let mut faces = vec![target];
    let mut g = target;
    while paths.parent(g) != NONE {
        g = paths.parent(g);
        faces.push(g);
    }
    faces.reverse();
    Some(faces)
}

/// Closed dual cycles generating the first homology of region `r` relative to its
/// boundary: tree–cotree on the region's triangles, with every vertex on a loop or on
/// the surface's boundary merged into one node (so cycles around a hole of the region
/// count, as well as handles).
fn region_generators(field: &CrossField, arrangement: &Arrangement, r: u32) -> Vec<DualPath> {
    let mesh = field.mesh();
    let nf = mesh.n_faces();
    let inside = |f: u32| arrangement.face_region(f) == r;
    // An edge is interior to the region if no strand runs along it and both faces are in.
    let interior = |h: u32| -> Option<u32> {
        let t = mesh.twin(h)?;
        (arrangement.strands_on_edge(mesh.edge(h)) == 0
            && inside(mesh.face(h))
            && inside(mesh.face(t)))
        .then_some(t)
    };
    // Dual spanning forest by BFS (deterministic: faces and sides in order).
    let mut parent = vec![u32::MAX; nf]; // the parent face
    let mut seen = vec![false; nf];
    let mut root = vec![u32::MAX; nf];
    let mut in_tree = vec![false; mesh.n_edges()];
    for f0 in 0..nf as u32 {
        if seen[f0 as usize] || !inside(f0) {
            continue;
        }
        seen[f0 as usize] = true;
        root[f0 as usize] = f0;
        let mut queue = std::collections::VecDeque::from([f0]);
        while let Some(f) = queue.pop_front() {
            for h in mesh.face_halfedges(f) {
                let Some(t) = interior(h) else { continue };
                let g = mesh.face(t);
                if !seen[g as usize] {
                    seen[g as usize] = true;
                    parent[g as usize] = f;
                    root[g as usize] = f0;
                    in_tree[mesh.edge(h) as usize] = true;
                    queue.push_back(g);
                }
            }
        }
    }
    // Primal spanning forest over the remaining interior edges; loop vertices are one node.
    let nv = mesh.n_vertices();
    let boundary = nv as u32;
    let node = |v: u32| {
        if arrangement.vertex_region(v) == Some(r) && !mesh.is_boundary_vertex(v) {
            v
        } else {
            boundary
        }
    };
    let mut sets = UnionFind::new(nv + 1);
    let mut generators = Vec::new();
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        if in_tree[e as usize] || interior(h).is_none() {
            continue;
        }
        let [u, w] = mesh.edge_vertices(e);
        if !sets.union(node(u), node(w)) {
            generators.push(h);
        }
    }
    let mut out = Vec::new();
    for h in generators {
        let Some(t) = mesh.twin(h) else { continue };
        let (f1, f2) = (mesh.face(h), mesh.face(t));
        if root[f1 as usize] != root[f2 as usize] {
            continue;
        }
        let up = |mut f: u32| {
            let mut v = vec![f];
            while parent[f as usize] != u32::MAX {
                f = parent[f as usize];
                v.push(f);
            }
            v
        };
        let (mut a, mut b) = (up(f1), up(f2));
        // Drop the common part towards the root, keeping the meeting face once.
        while a.len() > 1 && b.len() > 1 && a[a.len() - 2] == b[b.len() - 2] {
            a.pop();
            b.pop();
        }
        b.pop();
        a.reverse();
        // The cycle: meeting face … f1, then f2 … back towards the meeting face.
        let mut faces = a;
        faces.extend(b);
        if faces.len() < 3 {
            continue;
        }
        if let Some(p) = DualPath::from_faces(mesh, field, faces, true) {
            out.push(p);
        }
    }
    out
}

/// The length-weighted mean and the largest angle, in degrees, between the loops' edges
/// and the field line of their M2 sheet (measured in both faces beside each edge).
pub fn loop_deviation(field: &CrossField, covering: &Covering, loops: &[Loop]) -> (f64, f64) {
    curve_deviation(field, covering, loops, &[])
}

/// [`loop_deviation`] over the loops and the dual paths together.
pub fn curve_deviation(
    field: &CrossField,
    covering: &Covering,
    loops: &[Loop],
    paths: &[BoundaryPath],
) -> (f64, f64) {
    let mesh = field.mesh();
    let (mut sum, mut weight, mut max) = (0.0f64, 0.0f64, 0.0f64);
    let curves = loops
        .iter()
        .map(CurveRef::of_loop)
        .chain(paths.iter().map(CurveRef::of_path));
    for c in curves {
        for (i, j) in c.steps() {
            let (a, b) = (c.vertices[i], c.vertices[j]);
            // Every step is an interior edge (paths meet the boundary at their ends
            // only), so it has a half-edge from `a`.
            let Some(h) = mesh.halfedge_between(a, b) else {
                continue;
            };
            let len = mesh.halfedge_vector(h).length();
            let mut sides = vec![(h, c.sheets[i])];
            if let Some(t) = mesh.twin(h) {
                sides.push((t, c.sheets[j]));
            }
            for &(g, s) in &sides {
                let f = mesh.face(g);
                let dir = field.direction(f, covering.direction_in_face(g, s));
                let normal = mesh.face_normal(f);
                let e = mesh.halfedge_vector(g);
                let e = e - normal * e.dot(normal);
                let cos = (e.dot(dir).abs() / e.length().max(1e-300)).min(1.0);
                let angle = cos.acos().to_degrees();
                sum += angle * len / sides.len() as f64;
                max = max.max(angle);
            }
            weight += len;
        }
    }
    (if weight > 0.0 { sum / weight } else { 0.0 }, max)
}
