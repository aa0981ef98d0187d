//! The branched coverings M4 and M2 of the surface induced by the cross field (paper
//! sections 4.3 and 5).
//!
//! A lifted vertex is (v, s) with s ∈ Z4 for every non-singular vertex v: sheet s at v
//! is direction s of the cross in v's reference face (the face of
//! [`TriMesh::vertex_halfedge`]). Along a half-edge h from u to v, sheet s at u continues
//! as sheet s + [`Covering::transition`]`(h)` at v. Singular vertices are the branch
//! points: going once around an index-¼ singularity moves to the next sheet, so no loop
//! may pass through one. M2 is the quotient by s ↦ s + 2: its sheet is s mod 2, the
//! line (not direction) of the cross.

use crate::field::CrossField;
use crate::mesh::TriMesh;

/// The sheet structure of M4 over a mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Covering {
    corner_offset: Vec<u8>,
    transition: Vec<u8>,
    branch: Vec<bool>,
}

impl Covering {
    /// Builds the covering of a cross field.
    pub fn new(field: &CrossField) -> Covering {
        let mesh = field.mesh();
        let mut corner_offset = vec![0u8; mesh.n_halfedges()];
        for v in 0..mesh.n_vertices() as u32 {
            // Walk counter-clockwise from the reference face, composing the matchings of
            // the edges crossed.
            let mut offset = 0u8;
            for h in mesh.outgoing(v) {
                corner_offset[h as usize] = offset;
                offset = (offset + field.matching(mesh.prev(h))) % 4;
            }
        }
        let transition = (0..mesh.n_halfedges() as u32)
            .map(|h| {
                let n = mesh.next(h);
                (4 + corner_offset[h as usize] - corner_offset[n as usize]) % 4
            })
            .collect();
        let branch = field
            .vertex_index_quarters()
            .iter()
            .map(|&q| q != 0)
            .collect();
        Covering {
            corner_offset,
            transition,
            branch,
        }
    }

    /// Whether `v` is a branch point (a singular vertex) that no lifted path may pass.
    #[inline]
    pub fn is_branch_point(&self, v: u32) -> bool {
        self.branch[v as usize]
    }

    /// The sheet change along half-edge `h`: sheet s at its tail continues as sheet
    /// s + transition at its head. Meaningful when neither end is a branch point.
    #[inline]
    pub fn transition(&self, h: u32) -> u8 {
        self.transition[h as usize]
    }

    /// The sheet at `head(h)` reached from sheet `s` at `tail(h)`.
    #[inline]
    pub fn step(&self, h: u32, s: u8) -> u8 {
        (s + self.transition[h as usize]) % 4
    }

    /// Which of the cross's directions in `face(h)` sheet `s` of `tail(h)` is: the
    /// direction index k for [`CrossField::direction`].
    #[inline]
    pub fn direction_in_face(&self, h: u32, s: u8) -> u8 {
        (s + self.corner_offset[h as usize]) % 4
    }

    /// The sheet of M2 (the line of the cross) that sheet `s` of M4 lies over.
    #[inline]
    pub fn m2_sheet(s: u8) -> u8 {
        s % 2
    }

    /// The sheet reached from sheet `s` at the start of a path of half-edges (each
    /// starting where the previous one ends).
    pub fn follow(&self, path: &[u32], s: u8) -> u8 {
        path.iter().fold(s, |s, &h| self.step(h, s))
    }

    /// The half-edges of the loop around vertex `v` through its neighbours, counter-
    /// clockwise (the edges opposite `v` in its faces), for an interior vertex.
    pub fn ring_around(mesh: &TriMesh, v: u32) -> Vec<u32> {
        mesh.outgoing(v).map(|h| mesh.next(h)).collect()
    }
}
