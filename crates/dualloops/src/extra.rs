//! Additional loops (paper section 6): after the greedy, loops that do not help
//! separate singularities but change how the irregular nodes connect, added where they
//! make the layout follow the field better, and loops made redundant by them removed.
//!
//! An SI lifts to two curves on M2; it is *doubly cut* when the loops cut both. A singly
//! cut SI may appear in the layout as a separatrix homotopic to it, a doubly cut one
//! cannot, so a loop that doubly cuts a so far singly cut SI changes the node
//! connectivity. Candidates are such loops ([`extra_candidates`]); each is rated by the
//! layout it gives: its arc-field deviation, less what its extra patches cost
//! ([`ExtraLoopOptions::patch_weight`]). The best few are first pruned: a loop whose
//! SIs are all cut by other loops is dropped if the layout without it is valid,
//! separates as many singularities and follows the field no worse, so that an added
//! loop can replace one of the greedy's (a swap). The best is added while one improves
//! the layout, keeps it valid and separates no fewer singularities.
//!
//! Each rating builds a whole layout, so this costs a few layout builds per candidate;
//! it is opt-in (`--extra-loops`).

use rayon::prelude::*;

use crate::arrange::Arrangement;
use crate::pipeline::{LayoutRun, PipelineError, PipelineOptions};
use crate::primal::{Layout, build_layout};
use crate::propagate::{Loop, PropagationGraph};
use crate::separate::{
    LoopCut, SeparationIndicators, SeparationOptions, extra_candidates, may_join,
};

/// Options of [`add_extra_loops`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtraLoopOptions {
    /// How many singly cut SIs (shortest first) get a candidate searched. Default: `64`.
    pub max_indicators: usize,
    /// The most loops added. Default: `4`.
    pub max_added: usize,
    /// A candidate must lower the arc-field deviation by at least this fraction of it,
    /// beyond what its patches cost (see [`ExtraLoopOptions::patch_weight`]).
    /// Default: `0.01`.
    pub min_gain: f64,
    /// What simplicity is worth: a candidate's relative gain in deviation is lessened
    /// by this times its relative increase in patches. At `0.5`, a loop that adds 20 %
    /// more patches must lower the deviation by over 10 % (+ `min_gain`). `0` adds
    /// whatever lowers the deviation. Default: `0.5`.
    pub patch_weight: f64,
}

impl Default for ExtraLoopOptions {
    fn default() -> Self {
        ExtraLoopOptions {
            max_indicators: 64,
            max_added: 4,
            min_gain: 0.01,
            patch_weight: 0.5,
        }
    }
}

/// What [`add_extra_loops`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExtraLoops {
    /// Loops added.
    pub added: usize,
    /// Loops removed as redundant.
    pub removed: usize,
    /// Candidate layouts built and rated.
    pub rated: usize,
    /// The arc-field deviation before, degrees.
    pub deviation_before_deg: f64,
    /// And after.
    pub deviation_after_deg: f64,
}

/// How many of a round's best candidates are pruned of redundant loops and scored.
const PRUNED_PER_ROUND: usize = 3;

/// A layout of a set of loops, rated.
struct Rated {
    loops: Vec<Loop>,
    layout: Layout,
    unseparated: usize,
}

impl Rated {
    fn deviation(&self) -> f64 {
        self.layout.arc_field_deviation_deg_mean
    }
}

/// Adds loops to `run` that improve its layout's arc-field deviation, and removes loops
/// made redundant (see the module documentation). A run whose layout is not valid is
/// left as it is. The run's layout, loops and arrangement are replaced; the result
/// never has an invalid layout, more singularities together, or a larger deviation.
pub fn add_extra_loops(
    run: &mut LayoutRun,
    options: &PipelineOptions,
    extra: &ExtraLoopOptions,
) -> Result<ExtraLoops, PipelineError> {
    let before = run.layout.arc_field_deviation_deg_mean;
    let mut outcome = ExtraLoops {
        deviation_before_deg: before,
        deviation_after_deg: before,
        ..ExtraLoops::default()
    };
    // On a surface with boundary the candidates would have to keep inside and off
    // the dual paths, which they do not yet: the layout stays as it is.
    if !run.layout.checks.valid || !run.separation.paths.is_empty() {
        return Ok(outcome);
    }
    let field = &run.field;
    let covering = &run.covering;
    let graph = PropagationGraph::new(field, covering, &options.propagation);
    let separation = SeparationOptions {
        keep_loops_apart: !run.loops_along,
        ..options.separation.clone()
    };
    let rate = |loops: Vec<Loop>| -> Result<Option<Rated>, PipelineError> {
        let layout = build_layout(field, &loops, &[], &options.layout)?;
        if !layout.checks.valid {
            return Ok(None);
        }
        let unseparated = Arrangement::new(field.mesh(), field.singularities(), &loops)
            .map_err(|e| PipelineError::Separate(e.into()))?
            .unseparated_singularity_pairs();
        Ok(Some(Rated {
            loops,
            layout,
            unseparated,
        }))
    };
    let mut best = Rated {
        loops: run.separation.loops.clone(),
        layout: run.layout.clone(),
        unseparated: run.separation.arrangement.unseparated_singularity_pairs(),
    };
    let mut changed = false;
    // The candidates are found once; after each addition those that may no longer join
    // the loops are dropped, and the others are rated again.
    let mut candidates: Vec<Loop> = extra_candidates(
        field,
        covering,
        &graph,
        &best.loops,
        &separation,
        extra.max_indicators,
    )
    .into_iter()
    .map(|c| c.lp)
    .collect();
    let k_ring = graph.k_ring();
    drop(graph);
    let sis = SeparationIndicators::new(field);
    // Drops the loops (but the last, just added) whose SIs all have other loops cutting
    // them, last first, while the layout stays valid, separates as many singularities
    // and follows the field no worse; returns the result and how many were dropped.
    let all = vec![true; sis.len()];
    let prune = |mut r: Rated| -> Result<(Rated, usize), PipelineError> {
        // The SIs each loop cuts (heuristic I), and how many loops cut each SI: a loop
        // is redundant when every SI it cuts is cut at least twice.
        let mut cuts: Vec<Vec<u32>> = r
            .loops
            .iter()
            .map(|l| sis.cut_by(&LoopCut::new(field.mesh(), covering, l), &all))
            .collect();
        let mut count = vec![0u32; sis.len()];
        for &i in cuts.iter().flatten() {
            count[i as usize] += 1;
        }
        let mut dropped = 0;
        let mut j = r.loops.len().saturating_sub(1);
        while j > 0 {
            j -= 1;
            if !cuts[j].iter().all(|&i| count[i as usize] >= 2) {
                continue;
            }
            let mut loops = r.loops.clone();
            loops.remove(j);
            if let Some(without) = rate(loops)?
                && without.unseparated <= r.unseparated
                && without.deviation() <= r.deviation()
            {
                r = without;
                for &i in &cuts.remove(j) {
                    count[i as usize] -= 1;
                }
                dropped += 1;
            }
        }
        Ok((r, dropped))
    };
    while outcome.added < extra.max_added && !candidates.is_empty() {
        outcome.rated += candidates.len();
        let rated: Vec<Option<Rated>> = candidates
            .par_iter()
            .map(|c| {
                let mut loops = best.loops.clone();
                loops.push(c.clone());
                rate(loops)
            })
            .collect::<Result<_, _>>()?;
        let (dev, patches) = (best.deviation(), best.layout.patches.len().max(1) as f64);
        let score = |r: &Rated| {
            let gain = (dev - r.deviation()) / dev.max(f64::MIN_POSITIVE);
            let growth = (r.layout.patches.len() as f64 - patches) / patches;
            gain - extra.patch_weight * growth
        };
        // The candidates that lower the deviation; the few best by score and the few
        // best by deviation alone (which may score only once pruned: a swap of loops)
        // are pruned of loops they made redundant, then scored. Ties to the earliest.
        let improving: Vec<(usize, Rated)> = rated
            .into_iter()
            .enumerate()
            .filter_map(|(k, r)| r.map(|r| (k, r)))
            .filter(|(_, r)| r.unseparated <= best.unseparated && r.deviation() < dev)
            .collect();
        let mut by_score: Vec<usize> = (0..improving.len()).collect();
        by_score.sort_by(|&a, &b| {
            score(&improving[b].1)
                .total_cmp(&score(&improving[a].1))
                .then(a.cmp(&b))
        });
        let mut by_deviation: Vec<usize> = (0..improving.len()).collect();
        by_deviation.sort_by(|&a, &b| {
            improving[a]
                .1
                .deviation()
                .total_cmp(&improving[b].1.deviation())
                .then(a.cmp(&b))
        });
        let mut chosen: Vec<usize> = by_score.into_iter().take(PRUNED_PER_ROUND).collect();
        chosen.extend(by_deviation.into_iter().take(PRUNED_PER_ROUND));
        chosen.sort_unstable();
        chosen.dedup();
        let mut keep = vec![false; improving.len()];
        for &c in &chosen {
            keep[c] = true;
        }
        let finalists = improving
            .into_iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(x, _)| x);
        let mut winner: Option<(usize, f64, Rated, usize)> = None;
        for (k, r) in finalists {
            let (r, dropped) = prune(r)?;
            let sc = score(&r);
            if sc > extra.min_gain && winner.as_ref().is_none_or(|w| sc > w.1) {
                winner = Some((k, sc, r, dropped));
            }
        }
        let Some((k, _, winner, dropped)) = winner else {
            break;
        };
        candidates.remove(k);
        best = winner;
        outcome.added += 1;
        outcome.removed += dropped;
        changed = true;
        candidates.retain(|c| may_join(field, covering, k_ring, &best.loops, c, &separation));
    }
    if changed {
        run.separation.arrangement =
            Arrangement::new(field.mesh(), field.singularities(), &best.loops)
                .map_err(|e| PipelineError::Separate(e.into()))?;
        run.separation.loops = best.loops;
        run.layout = best.layout;
    }
    outcome.deviation_after_deg = run.layout.arc_field_deviation_deg_mean;
    Ok(outcome)
}
