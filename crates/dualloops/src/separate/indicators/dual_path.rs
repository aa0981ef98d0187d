//! Dual paths: face sequences with the field's direction carried along.

use std::collections::HashSet;

use crate::field::CrossField;
use crate::mesh::TriMesh;

/// A path in the dual graph: a sequence of faces, consecutive ones sharing a mesh edge.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DualPath {
    /// The faces, in order.
    pub faces: Vec<u32>,
    /// Direction index k (0..4) in `faces[i]` of the path's lift 0, carried along by the
    /// matchings: `dirs[0] = 0`, `dirs[i+1] = (dirs[i] + matching(h)) % 4` with h the
    /// half-edge of `faces[i]` on the edge shared with `faces[i+1]`.
    pub dirs: Vec<u8>,
    /// The half-edge crossed at each step: `crossed[i]` lies in `faces[i]` and its twin
    /// in `faces[i+1]` (`len = faces.len() - 1`, or `faces.len()` when closed: the last
    /// step goes from the last face back to the first).
    pub crossed: Vec<u32>,
    /// Whether the path is a closed dual cycle (no endpoints) rather than a path between
    /// singularities (whose first face is incident to its start singularity and last face
    /// to its end).
    pub closed: bool,
}

impl DualPath {
    /// Builds dirs and crossed from a face sequence (consecutive faces adjacent), or None
    /// if two consecutive faces share no edge (for a closed path also the last and the
    /// first), if a face is out of range, or if `faces` is empty.
    pub fn from_faces(
        mesh: &TriMesh,
        field: &CrossField,
        faces: Vec<u32>,
        closed: bool,
    ) -> Option<DualPath> {
        if faces.is_empty() || faces.iter().any(|&f| f as usize >= mesh.n_faces()) {
            return None;
        }
        let n = faces.len();
        let steps = if closed { n } else { n - 1 };
        let mut crossed = Vec::with_capacity(steps);
        for i in 0..steps {
            crossed.push(shared_halfedge(mesh, faces[i], faces[(i + 1) % n])?);
        }
        let dirs = carry_dirs(&crossed, n, |h| field.matching(h));
        Some(DualPath {
            faces,
            dirs,
            crossed,
            closed,
        })
    }

    /// The distinct vertices of its faces, in first-seen order.
    pub fn vertices(&self, mesh: &TriMesh) -> Vec<u32> {
        let mut seen = HashSet::with_capacity(self.faces.len() + 2);
        let mut out = Vec::with_capacity(self.faces.len() + 2);
        for &f in &self.faces {
            if f as usize >= mesh.n_faces() {
                continue;
            }
            for v in mesh.triangle(f) {
                if seen.insert(v) {
                    out.push(v);
                }
            }
        }
        out
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.faces.len()
    }

    /// Whether it has no faces.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }
}

/// The half-edge of `f` whose twin lies in `g`.
fn shared_halfedge(mesh: &TriMesh, f: u32, g: u32) -> Option<u32> {
    mesh.face_halfedges(f)
        .into_iter()
        .find(|&h| mesh.twin(h).is_some_and(|t| mesh.face(t) == g))
}

/// The lift-0 direction index per face of a path with `n` faces crossing `crossed`.
pub(super) fn carry_dirs(crossed: &[u32], n: usize, matching: impl Fn(u32) -> u8) -> Vec<u8> {
    let mut dirs = Vec::with_capacity(n);
    if n > 0 {
        dirs.push(0u8);
    }
    for (i, &h) in crossed.iter().enumerate().take(n.saturating_sub(1)) {
        dirs.push((dirs[i] + matching(h)) % 4);
    }
    dirs
}
