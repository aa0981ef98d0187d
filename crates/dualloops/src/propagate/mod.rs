//! Anisotropic front propagation on M4 (paper section 5.1): the k-ring propagation graph
//! P with c_α weights, and the search for minimal admissible loops (and, on surfaces
//! with boundary, dual paths: [`BoundaryPath`]).

mod expmap;
mod graph;
mod obstacles;
mod path;
mod reuse;
mod search;
mod uncross;

pub use graph::{
    DROPPED, DiskPoint, MAX_K_RING, MAX_VERTICES, PropagationGraph, PropagationOptions,
    exponential_map,
};
pub use obstacles::{MAX_PASSES, Obstacles, PassFlags};
pub use path::{BoundaryExits, BoundaryPath};
pub use reuse::{Known, SearchCache};
pub use search::{Loop, LoopSearch, OddCrossing, ReturnClasses, SearchScratch, Traced};
