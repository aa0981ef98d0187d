//! The input surface: [`TriMesh`] with half-edge connectivity, its construction from a
//! validated and repaired [`PolygonSoup`], file readers and writers ([`io`]), and
//! procedural shapes with known answers ([`shapes`]).

mod build;
mod error;
pub mod io;
pub mod remesh;
pub mod shapes;
mod split;
mod trimesh;

pub use build::{PolygonSoup, Repairs};
pub use error::{FaceOrigin, MeshError, SurfaceError};
pub use split::ComponentMesh;
pub use trimesh::{Components, NONE, Outgoing, TriMesh};
