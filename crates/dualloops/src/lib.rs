//! # dualloops
//!
//! Coarse, all-quadrilateral patch layouts of triangle meshes that follow the surface's
//! principal curvature, after "Dual Loops Meshing: Quality Quad Layouts on Manifolds"
//! (Campen, Bommes, Kobbelt, SIGGRAPH 2012).
//!
//! The library is organised as a pipeline of stages, one module each, data flowing one
//! way (see `docs/ARCHITECTURE.md` in the repository):
//!
//! * [`mesh`]: the input surface as a [`TriMesh`] with half-edge connectivity, file
//!   readers and writers, validation and repair, and procedural test shapes.
//! * [`scale`]: the feature size the layout resolves, and the surface smoothed to it.
//! * [`curvature`]: principal curvature directions per face, with a confidence.
//! * [`features`]: sharp feature curves, chained from edges by dihedral angle.
//! * [`field`]: the smooth cross field aligned with them, matchings and singularities.
//! * [`covering`]: the branched coverings M4 / M2 induced by the field.
//! * [`propagate`]: the propagation graph P and minimal admissible loops.
//! * [`separate`]: separation indicators and the greedy that picks the dual loops.
//! * [`arrange`]: the loop arrangement: regions, their topology and valence.
//! * [`crossing`]: an independent count of crossings between loops on M and M2.
//! * [`primal`]: the quad layout: nodes, arcs and patches embedded on the surface.
//! * [`quadmesh`]: the quad mesh refined from the layout: a grid per patch, relaxed on
//!   the surface.
//! * [`optimize`]: the optimized layout (paper 5.4), read off the quad mesh: nodes and
//!   arcs where its relaxation put them, triangles labelled by patch.
//! * [`extra`]: additional loops that improve the layout's alignment (paper section 6).
//! * [`pipeline`]: the loop and layout stages together, with the surface subdivided
//!   when its loops give no valid layout.
//! * [`proxy`]: the working proxy of a large input: remeshed to a bounded size for the
//!   stages, the result carried back onto the input.
//! * [`facade`]: all of the above in one call, [`layout`], with its [`Options`],
//!   [`Output`] and one [`Error`](enum@Error).
//! * [`preview`]: a software-rendered picture of a surface with lines and points.
//! * [`report`]: the numbers of `report.json`.

#![warn(missing_docs)]

pub mod arrange;
pub mod components;
pub mod covering;
pub mod crossing;
pub mod curvature;
mod disjoint;
pub mod extra;
pub mod facade;
pub mod features;
pub mod field;
pub mod mesh;
pub mod optimize;
mod ord_f64;
pub mod pipeline;
mod polygon;
pub mod preview;
pub mod primal;
pub mod propagate;
pub mod proxy;
pub mod quadmesh;
pub mod report;
pub mod scale;
pub mod separate;
mod shortest_path;
#[cfg(test)]
mod test_rng;
mod union_find;
pub mod watch;

pub use components::{Layouts, Part};
pub use facade::{
    Error, FeatureChoice, Options, Output, Pipeline, Scale, Step, layout, layout_components,
};
pub use glam::DVec3;
pub use mesh::{MeshError, TriMesh};
