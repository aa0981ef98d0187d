//! Singularity separation (paper sections 4.5 and 5.2): separation indicators, the cut
//! test, the lazy max-first greedy and its post-validation.

pub mod greedy;
pub mod indicators;

pub use greedy::{
    ExtraCandidate, SeparateError, Separation, SeparationOptions, SeparationStats, curve_deviation,
    extra_candidates, loop_deviation, m2_lifts_cut, may_join, separate,
};
pub use indicators::{DualPath, LoopCut, SeparationIndicators, SiKind};
