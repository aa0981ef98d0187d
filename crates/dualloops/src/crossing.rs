//! An independent crossing checker for edge paths on a mesh (paper sections 4.4 and
//! 5.1.1: loop arrangements must be M2-simple).
//!
//! This module deliberately shares no code with the loop search in [`crate::propagate`]:
//! it exists to check that search, so it only uses the connectivity of [`TriMesh`].
//!
//! # Paths
//!
//! A path is a sequence of vertices, consecutive ones joined by a mesh edge ([`PathRef`]).
//! A closed path (a loop) also joins its last vertex to its first; the first vertex is not
//! repeated at the end. An open path (e.g. a separation indicator between two
//! singularities) has two endpoints. Vertices and even edges may repeat: a path may touch,
//! cross or run along itself. A path may not turn back on itself (`… u, v, u …`): such a
//! spike is no transversal curve, and excluding it makes the decomposition below unique.
//!
//! # What counts as a crossing
//!
//! Two paths that share vertices are compared as if each were perturbed off the mesh's
//! edges into a curve in general position, by the least perturbation there is. Where
//! the paths meet they form *sections*: maximal runs of consecutive shared vertices that
//! both paths traverse along the same edges (in the same or in opposite directions). A
//! single shared vertex is a section of length 0.
//!
//! Path A splits a small neighbourhood of a section into a left and a right side. B
//! arrives at the section's first vertex along its *entering* edge and departs from the
//! last vertex along its *leaving* edge (B's run is read backwards if B traverses the
//! section against A). Both edges lie strictly on one side of A there, since the section
//! is maximal; the sides are read off the counter-clockwise order of the edges around the
//! vertex (seen from outside) relative to A's own edges there. If B arrives and departs
//! on different sides it crosses A once in the section, otherwise it only touches A. For
//! a section of length 0 this says: B crosses A at v iff A's two edges at v separate B's
//! two edges in the cyclic order around v.
//!
//! Special cases, each following from the perturbation picture:
//! * A path that revisits a vertex passes it several times; every pass of A is paired
//!   with every pass of B, and each pair belongs to exactly one section.
//! * A section that wraps around a whole closed path (identical loops, the same loop
//!   reversed or started elsewhere) has no entering edge and counts 0.
//! * A section containing an endpoint of an open path counts 0: endpoints are branch
//!   points, excluded from crossing tests.
//! * Self crossings are the crossings between two different passes of one path, each
//!   pair of passes counted once. A loop that traverses the same primitive loop k times
//!   has in addition k − 1 self crossings (its k parallel strands are permuted
//!   cyclically once around, as for the k-fold circle); on M2 only those between
//!   strands on the same M2 sheet count.
//!
//! Where a crossing must be decided at a boundary vertex, whose edges have no cyclic
//! order, the count fails with [`CrossingError::BoundaryCrossingSite`].
//!
//! # M2
//!
//! A path may carry its M4 sheet at every vertex (see [`crate::covering`]). Sheet numbers
//! are relative to each vertex's own reference, so two paths at the same vertex lie on the
//! same M2 sheet iff their sheets there agree mod 2. A crossing counts on M2 iff the two
//! paths' M2 sheets agree at the section's first vertex (first in A's direction). For
//! lifts that follow the covering's transitions the agreement is the same at every vertex
//! of a section; for inconsistent input the first vertex decides. Without sheets on both
//! paths every crossing counts on M2 too.

use thiserror::Error;

use crate::mesh::TriMesh;

/// A borrowed edge path on a mesh: the input of [`count_crossings`] and
/// [`count_self_crossings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathRef<'a> {
    /// The vertices in order; consecutive ones must be joined by a mesh edge, and for a
    /// closed path the last one to the first (which is not repeated at the end).
    pub vertices: &'a [u32],
    /// The M4 sheet (0..4) of the path at each vertex, one per entry of `vertices`, if
    /// known.
    pub sheets: Option<&'a [u8]>,
    /// Whether the path is a loop (closed) or has two endpoints (open).
    pub closed: bool,
}

impl<'a> PathRef<'a> {
    /// A closed path (loop) without sheets.
    pub fn closed(vertices: &'a [u32]) -> PathRef<'a> {
        PathRef {
            vertices,
            sheets: None,
            closed: true,
        }
    }

    /// An open path without sheets; its two endpoints are excluded from crossing tests.
    pub fn open(vertices: &'a [u32]) -> PathRef<'a> {
        PathRef {
            vertices,
            sheets: None,
            closed: false,
        }
    }

    /// The same path with an M4 sheet per vertex.
    pub fn with_sheets(self, sheets: &'a [u8]) -> PathRef<'a> {
        PathRef {
            sheets: Some(sheets),
            ..self
        }
    }
}

/// The number of transversal crossings, on the surface M and on the double cover M2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Crossings {
    /// Crossings on the surface M (regardless of sheets).
    pub on_m: usize,
    /// Crossings on M2: those among `on_m` where both paths lie on the same M2 sheet.
    /// Equal to `on_m` unless both paths carry sheets.
    pub on_m2: usize,
}

/// Which argument of a count an error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathId {
    /// The first path (`a`; the only one for self crossings).
    First,
    /// The second path (`b`).
    Second,
}

impl std::fmt::Display for PathId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PathId::First => "first path",
            PathId::Second => "second path",
        })
    }
}

/// Why paths could not be compared. Indices are 0-based positions in
/// [`PathRef::vertices`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum CrossingError {
    /// The path has no vertices.
    #[error("{path} is empty")]
    Empty {
        /// The offending path.
        path: PathId,
    },
    /// A vertex index is not a vertex of the mesh.
    #[error("{path}: vertex {vertex} at position {index} is out of range ({vertices} vertices)")]
    VertexOutOfRange {
        /// The offending path.
        path: PathId,
        /// Position in the path.
        index: usize,
        /// The vertex found there.
        vertex: u32,
        /// Number of vertices of the mesh.
        vertices: usize,
    },
    /// Two consecutive vertices (for a closed path also the last and the first) are not
    /// joined by a mesh edge.
    #[error("{path}: vertices {from} and {to} at position {index} are not joined by an edge")]
    NotAdjacent {
        /// The offending path.
        path: PathId,
        /// Position of `from` in the path (`to` follows it, cyclically for a loop).
        index: usize,
        /// The vertex at `index`.
        from: u32,
        /// The vertex after it.
        to: u32,
    },
    /// The path turns back on itself: the vertices before and after position `index` are
    /// the same.
    #[error("{path} turns back at vertex {vertex} (position {index})")]
    Backtrack {
        /// The offending path.
        path: PathId,
        /// Position of the turning vertex.
        index: usize,
        /// The turning vertex.
        vertex: u32,
    },
    /// The number of sheets differs from the number of vertices.
    #[error("{path} has {vertices} vertices but {sheets} sheets")]
    SheetCount {
        /// The offending path.
        path: PathId,
        /// Number of vertices.
        vertices: usize,
        /// Number of sheets.
        sheets: usize,
    },
    /// A sheet is not in Z4 (0..4).
    #[error("{path}: sheet {sheet} at position {index} is not in 0..4")]
    SheetOutOfRange {
        /// The offending path.
        path: PathId,
        /// Position in the path.
        index: usize,
        /// The sheet found there.
        sheet: u8,
    },
    /// A crossing would have to be decided at a boundary vertex, where the edges have no
    /// cyclic order.
    #[error("the paths meet at boundary vertex {vertex}, where crossings are not defined")]
    BoundaryCrossingSite {
        /// The boundary vertex.
        vertex: u32,
    },
}

/// Counts the transversal crossings between paths `a` and `b` (see the module
/// documentation for the exact rules).
///
/// The count on M is symmetric in `a` and `b`; so is the count on M2 for sheets that
/// follow the covering (otherwise a section is judged at its first vertex in `a`'s
/// direction). Fails on invalid input rather than panicking.
pub fn count_crossings(
    mesh: &TriMesh,
    a: PathRef<'_>,
    b: PathRef<'_>,
) -> Result<Crossings, CrossingError> {
    let a = Path::validated(mesh, a, PathId::First)?;
    let b = Path::validated(mesh, b, PathId::Second)?;
    count(mesh, &a, &b, false)
}

/// Counts the transversal self crossings of path `a`: the crossings between two
/// different passes of `a` through a vertex, each pair of passes once (see the module
/// documentation). A simple loop has 0, a figure eight 1.
pub fn count_self_crossings(mesh: &TriMesh, a: PathRef<'_>) -> Result<Crossings, CrossingError> {
    let a = Path::validated(mesh, a, PathId::First)?;
    let mut result = count(mesh, &a, &a, true)?;
    // A loop that runs k times around the same primitive loop has its passes paired in
    // k − 1 sections that wrap around it (pass i with pass i + d·period for d = 1..k), not
    // in chains. Its k strands are permuted cyclically once around, which takes k − 1
    // crossings at least (the k-fold circle) and so many suffice. On M2 only strands on
    // the same M2 sheet cross; their sheets are compared at the first vertex.
    if let Some(period) = a.period() {
        for d in 1..a.len() / period {
            result.on_m += 1;
            if a.m2_sheet(0) == a.m2_sheet(d * period) {
                result.on_m2 += 1;
            }
        }
    }
    Ok(result)
}

/// A path that passed validation: every vertex exists, consecutive vertices are
/// neighbours, there are no back-turns, and the sheets (if any) fit.
struct Path<'a> {
    v: &'a [u32],
    sheets: Option<&'a [u8]>,
    closed: bool,
}

impl<'a> Path<'a> {
    fn validated(mesh: &TriMesh, p: PathRef<'a>, path: PathId) -> Result<Path<'a>, CrossingError> {
        let v = p.vertices;
        let n = v.len();
        if n == 0 {
            return Err(CrossingError::Empty { path });
        }
        for (index, &vertex) in v.iter().enumerate() {
            if vertex as usize >= mesh.n_vertices() {
                return Err(CrossingError::VertexOutOfRange {
                    path,
                    index,
                    vertex,
                    vertices: mesh.n_vertices(),
                });
            }
        }
        let n_edges = if p.closed { n } else { n - 1 };
        for index in 0..n_edges {
            let (from, to) = (v[index], v[(index + 1) % n]);
            // `one_ring` also lists the far boundary neighbour, which `outgoing` misses.
            if from == to || !mesh.one_ring(from).any(|w| w == to) {
                return Err(CrossingError::NotAdjacent {
                    path,
                    index,
                    from,
                    to,
                });
            }
        }
        let path_ref = Path {
            v,
            sheets: p.sheets,
            closed: p.closed,
        };
        for index in 0..n {
            if let (Some(before), Some(after)) = (path_ref.step(index, -1), path_ref.step(index, 1))
                && v[before] == v[after]
            {
                return Err(CrossingError::Backtrack {
                    path,
                    index,
                    vertex: v[index],
                });
            }
        }
        if let Some(sheets) = p.sheets {
            if sheets.len() != n {
                return Err(CrossingError::SheetCount {
                    path,
                    vertices: n,
                    sheets: sheets.len(),
                });
            }
            if let Some((index, &sheet)) = sheets.iter().enumerate().find(|&(_, &s)| s >= 4) {
                return Err(CrossingError::SheetOutOfRange { path, index, sheet });
            }
        }
        Ok(path_ref)
    }

    fn len(&self) -> usize {
        self.v.len()
    }

    /// The position `d` (±1) steps from `i` along the path, cyclically for a loop; `None`
    /// past an endpoint of an open path.
    fn step(&self, i: usize, d: isize) -> Option<usize> {
        let n = self.len();
        if self.closed {
            Some((i + n).wrapping_add_signed(d) % n)
        } else {
            i.checked_add_signed(d).filter(|&j| j < n)
        }
    }

    /// The vertex `d` steps from position `i`, for positions known not to be endpoints.
    fn vertex_at(&self, i: usize, d: isize) -> u32 {
        // Callers only ask at positions that are not endpoints, so the step exists; the
        // fallback keeps this total.
        self.v[self.step(i, d).unwrap_or(i)]
    }

    fn is_endpoint(&self, i: usize) -> bool {
        !self.closed && (i == 0 || i + 1 == self.len())
    }

    /// The smallest proper period of a closed path that repeats itself (the same loop
    /// traversed several times), if it does.
    fn period(&self) -> Option<usize> {
        let n = self.len();
        if !self.closed {
            return None;
        }
        (1..n)
            .filter(|p| n.is_multiple_of(*p))
            .find(|&p| (0..n).all(|i| self.v[i] == self.v[(i + p) % n]))
    }

    fn m2_sheet(&self, i: usize) -> Option<u8> {
        self.sheets.map(|s| s[i] % 2)
    }
}

/// How B runs along a section relative to A.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dir {
    /// B moves forward (+1) while A moves forward.
    Same,
    /// B moves backward (−1) while A moves forward.
    Opposite,
}

impl Dir {
    fn delta(self) -> isize {
        match self {
            Dir::Same => 1,
            Dir::Opposite => -1,
        }
    }
}

/// The shared counting of [`count_crossings`] and [`count_self_crossings`].
///
/// The pairs (i, j) of passes with `a[i] == b[j]` (for self crossings i ≠ j) form a graph
/// in which (i, j) is followed by (i + 1, j + 1) or (i + 1, j − 1) when the paths share
/// the next edge. Without back-turns each pair has at most one successor and at most one
/// predecessor, and a run never changes direction (that would need a back-turn), so the
/// graph is a disjoint union of chains (the maximal sections) and cycles (sections that
/// wrap around whole loops: between two paths they can be pushed apart, so no crossing;
/// within one path see [`count_self_crossings`]). Every chain is walked once, from
/// its predecessor-free start; the walk cannot revisit a pair, since every pair has at
/// most one predecessor and the start has none.
fn count(
    mesh: &TriMesh,
    a: &Path<'_>,
    b: &Path<'_>,
    self_mode: bool,
) -> Result<Crossings, CrossingError> {
    // B's passes by vertex, for the lookup of all passes of B through a vertex of A.
    let mut passes: Vec<(u32, usize)> = b.v.iter().copied().zip(0..).collect();
    passes.sort_unstable();
    let is_pair = |i: usize, j: usize| a.v[i] == b.v[j] && !(self_mode && i == j);
    let pair_after = |i: usize, j: usize, dir: Dir| -> Option<(usize, usize)> {
        let i1 = a.step(i, 1)?;
        let j1 = b.step(j, dir.delta())?;
        is_pair(i1, j1).then_some((i1, j1))
    };
    let pair_before = |i: usize, j: usize, dir: Dir| -> Option<(usize, usize)> {
        let i0 = a.step(i, -1)?;
        let j0 = b.step(j, -dir.delta())?;
        is_pair(i0, j0).then_some((i0, j0))
    };
    let both_sheets = a.sheets.is_some() && b.sheets.is_some();
    let mut result = Crossings::default();
    for i in 0..a.len() {
        let first = passes.partition_point(|&(v, _)| v < a.v[i]);
        let last = passes.partition_point(|&(v, _)| v <= a.v[i]);
        for &(_, j) in &passes[first..last] {
            if !is_pair(i, j)
                || [Dir::Same, Dir::Opposite]
                    .iter()
                    .any(|&d| pair_before(i, j, d).is_some())
            {
                continue;
            }
            // Walk the chain to its end; its direction is fixed by its first step.
            let dir = [Dir::Same, Dir::Opposite]
                .into_iter()
                .find(|&d| pair_after(i, j, d).is_some());
            let (mut ik, mut jk) = (i, j);
            if let Some(dir) = dir {
                // A chain visits each of the len_a · len_b pairs at most once; the bound
                // only guards against a hang should the argument above ever fail.
                let mut budget = a.len().saturating_mul(b.len());
                while let Some((i1, j1)) = pair_after(ik, jk, dir) {
                    (ik, jk) = (i1, j1);
                    budget -= 1;
                    if budget == 0 {
                        break;
                    }
                }
            }
            if self_mode {
                // The same section seen from the other pass is the chain of mirrored pairs
                // (j, i); count it from the one with the smaller start only.
                let mirror_start = match dir {
                    Some(Dir::Opposite) => (jk, ik),
                    _ => (j, i),
                };
                if (i, j) > mirror_start {
                    continue;
                }
            }
            if a.is_endpoint(i) || a.is_endpoint(ik) || b.is_endpoint(j) || b.is_endpoint(jk) {
                continue;
            }
            // B's entering and leaving neighbours, with B's run read in A's direction.
            let back = dir.map_or(-1, |d| -d.delta());
            let b_enter = b.vertex_at(j, back);
            let b_leave = b.vertex_at(jk, -back);
            let enter_left = on_left(mesh, a.v[i], a.vertex_at(i, 1), a.vertex_at(i, -1), b_enter)?;
            let leave_left = on_left(
                mesh,
                a.v[ik],
                a.vertex_at(ik, 1),
                a.vertex_at(ik, -1),
                b_leave,
            )?;
            if enter_left != leave_left {
                result.on_m += 1;
                if !both_sheets || a.m2_sheet(i) == b.m2_sheet(j) {
                    result.on_m2 += 1;
                }
            }
        }
    }
    Ok(result)
}

/// Whether neighbour `q` of `v` lies on the left of a path through `v` that arrives from
/// neighbour `from` and leaves towards neighbour `to`: strictly between `to` and `from`
/// counter-clockwise (seen from outside, turning from the leaving direction to the
/// arriving one sweeps the left side). `q` differs from both by section maximality.
fn on_left(mesh: &TriMesh, v: u32, to: u32, from: u32, q: u32) -> Result<bool, CrossingError> {
    if mesh.is_boundary_vertex(v) {
        return Err(CrossingError::BoundaryCrossingSite { vertex: v });
    }
    // For an interior vertex the one-ring is the full cyclic order. All three are
    // neighbours of v (validated adjacency), so the positions exist.
    let (mut p_to, mut p_from, mut p_q) = (0, 0, 0);
    let mut degree = 0;
    for (k, w) in mesh.one_ring(v).enumerate() {
        if w == to {
            p_to = k;
        }
        if w == from {
            p_from = k;
        }
        if w == q {
            p_q = k;
        }
        degree = k + 1;
    }
    let ccw_from_to = |p: usize| (p + degree - p_to) % degree;
    Ok(ccw_from_to(p_q) < ccw_from_to(p_from))
}
