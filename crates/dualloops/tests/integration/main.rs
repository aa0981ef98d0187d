//! The library's integration tests, as one test binary: one link instead of one per
//! file, which is most of a clean test build's time. Each module is one concern; shared
//! fixtures are in `common`.

mod common;

mod arrange;
mod arrange_boundary;
mod broken_inputs;
mod components;
mod covering;
mod crossing;
mod extra;
mod facade;
mod features;
mod field;
mod field_boundary;
mod fuzz_regressions;
mod indicators;
mod io_fuzz;
mod io_hostile_headers;
mod io_roundtrip;
mod io_shared_meshes;
mod io_tobj_diff;
mod layout;
mod layout_boundary;
mod loops;
mod open_surfaces;
mod paths;
mod propagation_graph;
mod proxy;
mod quadmesh;
mod refined_lookups;
mod remesh;
mod separate;
mod separate_boundary;
mod shapes;
mod time_limit;
mod trimesh;
