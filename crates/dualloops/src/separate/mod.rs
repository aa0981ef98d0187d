//! Singularity separation (paper sections 4.5 and 5.2): separation indicators, the cut
//! test, the lazy max-first greedy and its post-validation.

pub mod greedy;
pub mod indicators;

pub use greedy::{
    SeparateError, Separation, SeparationOptions, SeparationStats, loop_deviation, separate,
};
pub use indicators::{DualPath, LoopCut, SeparationIndicators, SiKind};
