//! Errors found while turning a polygon soup into a [`TriMesh`](super::TriMesh).

use thiserror::Error;

/// Where a face came from in its source file, for error messages.
///
/// `face` is the 0-based index of the polygon in the file (before fan
/// triangulation), `line` the 1-based line number for text formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaceOrigin {
    /// 0-based index of the source polygon.
    pub face: usize,
    /// 1-based line number in a text file, if known.
    pub line: Option<usize>,
}

impl std::fmt::Display for FaceOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "face {} (line {line})", self.face),
            None => write!(f, "face {}", self.face),
        }
    }
}

/// A structural or geometric defect that makes a surface unusable.
///
/// Vertex and face numbers in the messages are 0-based indices into the input
/// as it was read (before any repair renumbered it).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshError {
    /// The input has no vertices and no faces at all.
    #[error("the mesh is empty (no vertices and no faces)")]
    Empty,
    /// The input has vertices but no faces.
    #[error("the mesh has {vertices} vertices but no faces")]
    NoFaces {
        /// Number of vertices read.
        vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFiniteCoordinate {
        /// 0-based vertex index.
        vertex: usize,
        /// The coordinates as read.
        x: f64,
        /// The coordinates as read.
        y: f64,
        /// The coordinates as read.
        z: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("{origin} refers to vertex {index}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// The offending face.
        origin: FaceOrigin,
        /// The 0-based index found.
        index: i64,
        /// Number of vertices in the file.
        vertices: usize,
    },
    /// A face with three distinct vertices but (numerically) zero area.
    #[error(
        "{origin} with vertices {a}, {b}, {c} has zero area (its corners are collinear); \
         remove or fix it"
    )]
    ZeroAreaFace {
        /// The offending face.
        origin: FaceOrigin,
        /// Its vertices.
        a: usize,
        /// Its vertices.
        b: usize,
        /// Its vertices.
        c: usize,
    },
    /// An edge shared by more than two faces.
    #[error("non-manifold edge between vertices {a} and {b}: it is shared by {faces} faces")]
    NonManifoldEdge {
        /// One endpoint (the smaller index).
        a: usize,
        /// The other endpoint.
        b: usize,
        /// Number of faces sharing it.
        faces: usize,
    },
    /// A vertex whose faces form several separate fans (a "bow-tie").
    #[error(
        "non-manifold vertex {vertex}: its faces form {fans} separate fans that touch only at \
         this vertex"
    )]
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
        /// Number of separate fans around it.
        fans: usize,
    },
    /// The faces cannot be oriented consistently (e.g. a Möbius strip).
    #[error(
        "the surface is not orientable: no consistent orientation exists around the edge \
         between vertices {a} and {b}"
    )]
    NonOrientable {
        /// One endpoint of an edge where the orientation conflict was found.
        a: usize,
        /// The other endpoint.
        b: usize,
    },
    /// More vertices or faces than the 32-bit indices can address.
    #[error("the mesh is too large: {what} exceeds the supported maximum of {max}")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// The largest supported count.
        max: usize,
    },
}

/// Why a valid surface is not (yet) suitable for the layout pipeline.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum SurfaceError {
    /// The surface has boundary loops; the layout needs a closed surface.
    #[error(
        "the surface has {loops} boundary loop(s) ({edges} boundary edges); the layout needs a \
         closed surface (fill the holes first)"
    )]
    HasBoundary {
        /// Number of boundary loops.
        loops: usize,
        /// Number of boundary edges.
        edges: usize,
    },
    /// The surface has several connected components.
    #[error(
        "the surface has {components} connected components; the layout needs a single one \
         (split the file and run each part separately)"
    )]
    SeveralComponents {
        /// Number of components.
        components: usize,
    },
}
