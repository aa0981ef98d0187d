//! The working proxy (issue 27): a large input is remeshed to an isotropic surface of
//! bounded size ([`crate::mesh::remesh`], which keeps its sharp features and boundary),
//! every stage runs on that surface, and the result is carried back onto the input.
//!
//! A [`Proxy`] is the remeshed surface. Once the layout is made on it, the facade labels
//! every input triangle with a patch ([`patch_of_input_face`], read off the layout's
//! surface, each patch one piece), and moves the delivered points (quad mesh vertices,
//! optimized nodes and arcs) onto the input with [`onto_surface`] and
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
//! assert_eq!(proxy.mesh.genus(), 0);
//! # Ok::<(), dualloops::proxy::ProxyError>(())
//! ```

use std::collections::{BTreeMap, HashMap, VecDeque};

use rayon::prelude::*;
use thiserror::Error;

use crate::DVec3;
use crate::features::DEFAULT_FEATURE_ANGLE_DEG;
use crate::mesh::TriMesh;
use crate::mesh::remesh::{
    RemeshError, RemeshOptions, SurfaceIndex, edge_length_for_faces, remesh,
};
use crate::primal::NO_PATCH;
use crate::quadmesh::QuadMesh;
use crate::union_find::UnionFind;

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

/// A remeshed copy of an input surface, and the patches of the input's triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Proxy {
    /// The remeshed surface: the input's topology, features and boundary, with edges of
    /// about [`Proxy::edge_length`].
    pub mesh: TriMesh,
    /// The remesher's target edge length, in model units.
    pub edge_length: f64,
    /// The delivered patch of every input triangle ([`patch_of_input_face`]), or
    /// [`NO_PATCH`]; filled by the facade once the layout is made, empty until then.
    pub patch_of_input_face: Vec<u32>,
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
        Ok(Proxy {
            mesh: remeshed.mesh,
            edge_length: remeshed.target_edge_length,
            patch_of_input_face: Vec::new(),
        })
    }
}

/// The patch of every triangle of `input`: that of the triangle of `layout_surface` (the
/// surface the layout lives on, whose triangles' patches are `face_patch`) nearest to its
/// centroid, with each patch's smaller pieces (of edge-connected input triangles) given to
/// the patches around them, so that every patch is one piece. [`NO_PATCH`] where the
/// layout's triangle is in none. Deterministic.
pub fn patch_of_input_face(
    input: &TriMesh,
    layout_surface: &SurfaceIndex<'_>,
    face_patch: &[u32],
) -> Vec<u32> {
    let mut patch: Vec<u32> = (0..input.n_faces() as u32)
        .into_par_iter()
        .map(|f| {
            layout_surface
                .closest(input.face_centroid(f))
                .and_then(|(g, _)| face_patch.get(g as usize).copied())
                .unwrap_or(NO_PATCH)
        })
        .collect();
    keep_largest_pieces(input, &mut patch);
    patch
}

/// Relabels the triangles of every patch's pieces but its largest (the first on a tie),
/// from their neighbours outwards: each takes the label most of its labelled neighbours
/// have (the smallest on a tie). Triangles in no patch stay so.
fn keep_largest_pieces(mesh: &TriMesh, patch: &mut [u32]) {
    let n = mesh.n_faces();
    // The edge-connected pieces of equal labels, numbered by their first triangle, with
    // their sizes and labels.
    let mut dsu = UnionFind::new(n);
    for f in 0..n as u32 {
        for g in mesh.face_neighbours(f) {
            if patch[g as usize] == patch[f as usize] {
                dsu.union(f, g);
            }
        }
    }
    let mut id_of_root: HashMap<u32, u32> = HashMap::new();
    let (mut sizes, mut labels) = (Vec::new(), Vec::new());
    let piece: Vec<u32> = (0..n as u32)
        .map(|f| {
            let id = *id_of_root.entry(dsu.find(f)).or_insert_with(|| {
                sizes.push(0usize);
                labels.push(patch[f as usize]);
                sizes.len() as u32 - 1
            });
            sizes[id as usize] += 1;
            id
        })
        .collect();
    let mut largest: BTreeMap<u32, u32> = BTreeMap::new();
    for (id, (&size, &label)) in sizes.iter().zip(&labels).enumerate() {
        let best = largest.entry(label).or_insert(id as u32);
        if size > sizes[*best as usize] {
            *best = id as u32;
        }
    }
    let mut set: Vec<bool> = (0..n)
        .map(|f| patch[f] == NO_PATCH || largest.get(&patch[f]) == Some(&piece[f]))
        .collect();
    if set.iter().all(|&s| s) {
        return;
    }
    let labelled =
        |set: &[bool], patch: &[u32], g: u32| set[g as usize] && patch[g as usize] != NO_PATCH;
    let mut queued = vec![false; n];
    let mut queue: VecDeque<u32> = (0..n as u32)
        .filter(|&f| !set[f as usize] && mesh.face_neighbours(f).any(|g| labelled(&set, patch, g)))
        .collect();
    for &f in &queue {
        queued[f as usize] = true;
    }
    while let Some(f) = queue.pop_front() {
        let mut around: Vec<u32> = mesh
            .face_neighbours(f)
            .filter(|&g| labelled(&set, patch, g))
            .map(|g| patch[g as usize])
            .collect();
        around.sort_unstable();
        // The most frequent label, the smallest on a tie (the sort puts it first).
        let label = around
            .chunk_by(|a, b| a == b)
            .fold((0, NO_PATCH), |best, run| {
                if run.len() > best.0 {
                    (run.len(), run[0])
                } else {
                    best
                }
            })
            .1;
        patch[f as usize] = label;
        set[f as usize] = true;
        for g in mesh.face_neighbours(f) {
            if !set[g as usize] && !queued[g as usize] {
                queued[g as usize] = true;
                queue.push_back(g);
            }
        }
    }
    // Pieces with no labelled neighbour at all (cannot happen on a connected surface).
    for f in 0..n {
        if !set[f] {
            patch[f] = NO_PATCH;
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::icosphere;

    #[test]
    fn stray_pieces_join_the_patches_around_them() {
        let mesh = icosphere(1.0, 3);
        let n = mesh.n_faces();
        let half = |f: u32| u32::from(mesh.face_centroid(f).z > 0.0);
        let clean: Vec<u32> = (0..n as u32).map(half).collect();
        // A stray face of each patch deep in the other, and a face in no patch, each far
        // from the equator.
        let deep: Vec<u32> = (0..n as u32)
            .filter(|&f| mesh.face_centroid(f).z.abs() > 0.8)
            .collect();
        let (south, north) = (
            deep.iter().copied().find(|&f| half(f) == 0).unwrap(),
            deep.iter().copied().find(|&f| half(f) == 1).unwrap(),
        );
        let outside = *deep.last().unwrap();
        let mut patch = clean.clone();
        patch[south as usize] = 1;
        patch[north as usize] = 0;
        patch[outside as usize] = NO_PATCH;
        keep_largest_pieces(&mesh, &mut patch);
        let mut expected = clean;
        expected[outside as usize] = NO_PATCH;
        assert_eq!(patch, expected);
    }
}
