//! The refined surface: every triangle split in four, the loops and dual paths carried
//! onto it, and touching loop passes parted.

use crate::mesh::TriMesh;

use super::LayoutError;

/// The surface with every triangle split in four at its edge midpoints.
pub(super) struct Refined {
    pub(super) mesh: TriMesh,
    pub(super) face_parent: Vec<u32>,
    /// Vertices 0..V are the input's; the midpoint of input edge e is vertex V + e.
    pub(super) n_old: u32,
}

impl Refined {
    /// `mesh` with every triangle split in four, checking the numbering the paths rely on.
    pub(super) fn new(mesh: &TriMesh) -> Result<Refined, LayoutError> {
        let n_old = mesh.n_vertices() as u32;
        let refined = mesh.split_in_four()?;
        if refined.n_vertices() != mesh.n_vertices() + mesh.n_edges()
            || refined.n_faces() != 4 * mesh.n_faces()
        {
            return Err(LayoutError::RefineRenumbered);
        }
        Ok(Refined {
            face_parent: (0..refined.n_faces() as u32).map(|f| f / 4).collect(),
            mesh: refined,
            n_old,
        })
    }

    /// A curve of the input (closed: a loop; open: a dual path from boundary to
    /// boundary, with no step from its last vertex back to its first) as a path of the
    /// refined surface: every step through the midpoint of its edge.
    pub(super) fn curve(&self, mesh: &TriMesh, path: &[u32], closed: bool) -> Vec<u32> {
        let n = path.len();
        let steps = if closed { n } else { n.saturating_sub(1) };
        let mut out = Vec::with_capacity(2 * n);
        for i in 0..steps {
            let (a, b) = (path[i], path[(i + 1) % n]);
            out.push(a);
            if let Some(h) = mesh.halfedge_between(a, b) {
                out.push(self.n_old + mesh.edge(h));
            }
        }
        if let (false, Some(&last)) = (closed, path.last()) {
            out.push(last);
        }
        out
    }
}

/// Where two loop passes touch at an input vertex without crossing, moves the second
/// off it: around the vertex through its refined ring, on the side away from the first.
/// The regions keep their topology, but the one between the passes is no longer pinched
/// at the vertex, so its arcs can pass there. The first `n_closed` of `paths` are loops,
/// the others open dual paths (no wrap-around); passes on the boundary stay (there are
/// none: paths touch it only at their ends, which hold no other pass).
pub(super) fn part_touching_passes(
    mesh: &TriMesh,
    n_old: u32,
    n_closed: usize,
    paths: &mut [Vec<u32>],
) {
    let mut passes: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n_old as usize];
    for (l, path) in paths.iter().enumerate() {
        for (p, &v) in path.iter().enumerate() {
            if v < n_old {
                passes[v as usize].push((l, p));
            }
        }
    }
    let mut detours: Vec<(usize, usize, Vec<u32>)> = Vec::new();
    // A detour may use no vertex a loop or another detour uses (the mid-point of an
    // edge is on the rings of both its ends).
    let mut used: std::collections::HashSet<u32> = paths.iter().flatten().copied().collect();
    for (v, list) in passes.iter().enumerate() {
        let &[first, second] = list.as_slice() else {
            continue;
        };
        let v = v as u32;
        if mesh.is_boundary_vertex(v) {
            continue; // its fan is no cycle to walk round
        }
        let fan: Vec<u32> = mesh.outgoing(v).map(|h| mesh.head(h)).collect();
        let d = fan.len();
        let ring_pos = |l: usize, p: usize, step: isize| {
            let path = &paths[l];
            let n = path.len() as isize;
            let at = p as isize + step;
            if l >= n_closed && !(0..n).contains(&at) {
                return None; // an open path's end
            }
            let w = path[at.rem_euclid(n) as usize];
            fan.iter().position(|&x| x == w)
        };
        let (Some(a1), Some(b1), Some(a2), Some(b2)) = (
            ring_pos(first.0, first.1, -1),
            ring_pos(first.0, first.1, 1),
            ring_pos(second.0, second.1, -1),
            ring_pos(second.0, second.1, 1),
        ) else {
            continue;
        };
        // Counter-clockwise offsets from a2: the first pass lies on one side of the
        // second iff its two ends do.
        let off = |x: usize| (x + d - a2) % d;
        let (o1, o2, ob) = (off(a1), off(b1), off(b2));
        let inside = |o: usize| o > 0 && o < ob;
        if o1 == 0 || o2 == 0 || o1 == ob || o2 == ob || inside(o1) != inside(o2) {
            continue; // they share an edge here, or cross
        }
        // Walk from a2 to b2 on the side without the first pass.
        let ring: Vec<u32> = if inside(o1) {
            (1..d - ob).map(|k| fan[(a2 + d - k) % d]).collect()
        } else {
            (1..ob).map(|k| fan[(a2 + k) % d]).collect()
        };
        if ring.iter().any(|w| used.contains(w)) {
            continue;
        }
        used.extend(ring.iter().copied());
        detours.push((second.0, second.1, ring));
    }
    // Splice the detours in, last position first so earlier positions stay valid.
    detours.sort_by(|a, b| (a.0, b.1).cmp(&(b.0, a.1)));
    for (l, p, ring) in detours {
        paths[l].splice(p..=p, ring);
    }
}
