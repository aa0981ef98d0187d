//! The working proxy (issue 27): a large input is remeshed to an isotropic surface of
//! bounded size ([`crate::mesh::remesh`], which keeps its sharp features and boundary),
//! every stage runs on that surface, and the result is carried back onto the input.
//!
//! A [`Proxy`] is the remeshed surface with, for every input triangle, the proxy
//! triangle nearest to its centroid: the facade reads an input triangle's patch off it
//! ([`crate::Output::patch_of_input_face`]), and moves the delivered points (quad mesh
//! vertices, optimized nodes and arcs) onto the input with [`onto_surface`] and
//! [`quads_onto_surface`].
//! [`ProxyChoice`] says when there is one.
//!
//! ```
//! use dualloops::mesh::shapes::icosphere;
//! use dualloops::proxy::Proxy;
//!
//! let sphere = icosphere(1.0, 5); // 20 480 faces
//! let proxy = Proxy::new(&sphere, 2000, None)?;
//! assert!(proxy.mesh.n_faces() < 3000);
//! assert_eq!(proxy.face_of_input.len(), sphere.n_faces());
//! # Ok::<(), dualloops::proxy::ProxyError>(())
//! ```

use rayon::prelude::*;
use thiserror::Error;

use crate::DVec3;
use crate::features::DEFAULT_FEATURE_ANGLE_DEG;
use crate::mesh::TriMesh;
use crate::mesh::remesh::{
    RemeshError, RemeshOptions, SurfaceIndex, edge_length_for_faces, remesh,
};
use crate::quadmesh::QuadMesh;

/// [`ProxyChoice::Auto`] remeshes inputs of more triangles than this.
pub const PROXY_ABOVE_FACES: usize = 60_000;

/// The triangles of the proxy [`ProxyChoice::Auto`] makes (about: the remesher aims at an
/// edge length, see [`edge_length_for_faces`]).
pub const PROXY_FACES: usize = 40_000;

/// The fewest triangles [`ProxyChoice::Faces`] may ask for.
pub const MIN_PROXY_FACES: usize = 100;

/// Whether the stages run on a remeshed proxy of the input, and of what size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProxyChoice {
    /// A proxy of about [`PROXY_FACES`] triangles for inputs of more than
    /// [`PROXY_ABOVE_FACES`]; the input itself otherwise.
    #[default]
    Auto,
    /// Always the input itself.
    Off,
    /// Always a proxy of about this many triangles (at least [`MIN_PROXY_FACES`]),
    /// whatever the input's size.
    Faces(usize),
}

impl ProxyChoice {
    /// The face count of the proxy to make of `mesh`, or `None` for none.
    pub fn faces_for(self, mesh: &TriMesh) -> Option<usize> {
        match self {
            ProxyChoice::Auto => (mesh.n_faces() > PROXY_ABOVE_FACES).then_some(PROXY_FACES),
            ProxyChoice::Off => None,
            ProxyChoice::Faces(n) => Some(n),
        }
    }
}

/// Why no proxy could be made (the facade then runs on the input, with a warning).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ProxyError {
    /// Fewer triangles than [`MIN_PROXY_FACES`] were asked for.
    #[error("a proxy needs at least {MIN_PROXY_FACES} triangles, {0} were asked for")]
    TooFewFaces(usize),
    /// The remesher failed.
    #[error("remeshing failed: {0}")]
    Remesh(#[from] RemeshError),
}

/// A remeshed copy of an input surface, and where the input's triangles lie on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Proxy {
    /// The remeshed surface: the input's topology, features and boundary, with edges of
    /// about [`Proxy::edge_length`].
    pub mesh: TriMesh,
    /// The remesher's target edge length, in model units.
    pub edge_length: f64,
    /// For every input triangle, the proxy triangle nearest to its centroid.
    pub face_of_input: Vec<u32>,
}

impl Proxy {
    /// The proxy of `input` with about `faces` triangles, keeping the sharp edges over
    /// `feature_angle_deg` degrees (`None`: the default feature angle,
    /// [`DEFAULT_FEATURE_ANGLE_DEG`]) and the boundary. Deterministic.
    pub fn new(
        input: &TriMesh,
        faces: usize,
        feature_angle_deg: Option<f64>,
    ) -> Result<Proxy, ProxyError> {
        if faces < MIN_PROXY_FACES {
            return Err(ProxyError::TooFewFaces(faces));
        }
        let options = RemeshOptions {
            feature_angle_deg: Some(feature_angle_deg.unwrap_or(DEFAULT_FEATURE_ANGLE_DEG)),
            ..RemeshOptions::with_edge_length(edge_length_for_faces(input, faces))
        };
        let remeshed = remesh(input, &options)?;
        let index = SurfaceIndex::new(&remeshed.mesh);
        let face_of_input = (0..input.n_faces() as u32)
            .into_par_iter()
            .map(|f| index.closest(input.face_centroid(f)).map_or(0, |(g, _)| g))
            .collect();
        Ok(Proxy {
            mesh: remeshed.mesh,
            edge_length: remeshed.target_edge_length,
            face_of_input,
        })
    }
}

/// Moves every point to the nearest point of `surface` (in parallel; deterministic).
pub fn onto_surface(surface: &SurfaceIndex<'_>, points: &mut [DVec3]) {
    points.par_iter_mut().for_each(|p| {
        if let Some((_, q)) = surface.closest(*p) {
            *p = q;
        }
    });
}

/// Rounds of [`quads_onto_surface`]'s repair of the quads that moving onto the surface
/// folds, and of its fallback.
const REPAIR_ROUNDS: usize = 10;

/// Moves the vertices of `quads`, a quad mesh on `layout_mesh` (whose normals at the
/// vertices' anchors say which way a quad faces), to the nearest points of `surface`,
/// without folding quads: where a quad that was not inverted before is after, its
/// vertices move instead to the nearest point of `surface` to the centroid of their
/// neighbours, a few rounds; the vertices of quads still folded after that go back where
/// they were. Returns the number of vertices left where they were (off `surface`).
/// Deterministic.
pub fn quads_onto_surface(
    surface: &SurfaceIndex<'_>,
    quads: &mut QuadMesh,
    layout_mesh: &TriMesh,
) -> usize {
    let before = quads.positions.clone();
    let inverted = |quads: &QuadMesh, k: usize| {
        quads
            .corners(layout_mesh, k)
            .iter()
            .any(|&(jacobian, _)| jacobian <= 0.0)
    };
    let was_inverted: Vec<bool> = (0..quads.quads.len())
        .into_par_iter()
        .map(|k| inverted(quads, k))
        .collect();
    // The vertices of the quads folded by the moves, in order.
    let folded = |quads: &QuadMesh| -> Vec<u32> {
        let mut vertices: Vec<u32> = (0..quads.quads.len())
            .into_par_iter()
            .filter(|&k| !was_inverted[k] && inverted(quads, k))
            .flat_map_iter(|k| quads.quads[k])
            .collect();
        vertices.sort_unstable();
        vertices.dedup();
        vertices
    };
    onto_surface(surface, &mut quads.positions);
    let mut moving = folded(quads);
    if moving.is_empty() {
        return 0;
    }
    let neighbours = vertex_neighbours(quads);
    for _ in 0..REPAIR_ROUNDS {
        if moving.is_empty() {
            return 0;
        }
        let targets: Vec<DVec3> = moving
            .par_iter()
            .map(|&v| {
                let around = &neighbours[v as usize];
                let sum: DVec3 = around.iter().map(|&u| quads.positions[u as usize]).sum();
                let centroid = sum / around.len().max(1) as f64;
                surface.closest(centroid).map_or(centroid, |(_, q)| q)
            })
            .collect();
        for (&v, t) in moving.iter().zip(targets) {
            quads.positions[v as usize] = t;
        }
        moving = folded(quads);
    }
    let mut kept = vec![false; before.len()];
    for _ in 0..REPAIR_ROUNDS {
        if moving.is_empty() {
            break;
        }
        for &v in &moving {
            quads.positions[v as usize] = before[v as usize];
            kept[v as usize] = true;
        }
        moving = folded(quads);
    }
    kept.iter().filter(|&&k| k).count()
}

/// The vertices joined to each vertex of `quads` by a quad edge, in order.
fn vertex_neighbours(quads: &QuadMesh) -> Vec<Vec<u32>> {
    let mut neighbours = vec![Vec::new(); quads.positions.len()];
    for q in &quads.quads {
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    neighbours
}
