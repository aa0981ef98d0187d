//! What the layout's checks can find wrong, and the check that needs the layout's
//! geometry (patches are discs).

use thiserror::Error;

use crate::mesh::TriMesh;
use crate::union_find::UnionFind;

use super::NO_PATCH;

/// One thing the layout's checks found wrong ([`LayoutChecks::problems`](super::LayoutChecks::problems)). Its
/// `Display` is the line the CLI prints.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LayoutProblem {
    /// Refining the surface (or parting touching loop passes) changed the arrangement,
    /// so the layout would not be dual to the loops.
    #[error(
        "the refined arrangement has {regions} regions and {intersections} intersections, \
         the loops' own {loop_regions} and {loop_intersections}"
    )]
    RefinementChangedArrangement {
        /// Regions of the arrangement on the refined surface.
        regions: usize,
        /// Loop intersections on the refined surface.
        intersections: usize,
        /// Regions of the loops' arrangement on the input surface.
        loop_regions: usize,
        /// Loop intersections on the input surface.
        loop_intersections: usize,
    },
    /// Regions that are not discs: their node cannot stand for them.
    #[error("{regions} regions are not discs")]
    RegionsNotDiscs {
        /// How many.
        regions: usize,
    },
    /// Loops that cross no other loop: they bound an annulus, not patches.
    #[error("{loops} loops cross no other loop (an annulus, not patches)")]
    FreeLoops {
        /// How many.
        loops: usize,
    },
    /// Dual paths that cross nothing: they cut the surface without making patches.
    #[error("{paths} dual paths cross no loop or path (no patch between them)")]
    FreePaths {
        /// How many.
        paths: usize,
    },
    /// Boundary intervals (between consecutive path ends) that lie in several regions.
    #[error("{intervals} boundary intervals lie in more than one region")]
    InconsistentIntervals {
        /// How many.
        intervals: usize,
    },
    /// Loop segments whose two ends see different regions on one side.
    #[error("{segments} loop segments see different regions at their two ends")]
    InconsistentSegments {
        /// How many.
        segments: usize,
    },
    /// Nodes whose arc count differs from their region's corner count (plus its
    /// boundary interval, for a node on the boundary).
    #[error("{nodes} nodes have a valence other than their region's corners")]
    WrongValence {
        /// How many.
        nodes: usize,
    },
    /// Some intersection has a pass without a segment leaving or arriving, so its patch
    /// has fewer than four arcs.
    #[error("some patches lack one of their four arcs")]
    MissingArcs,
    /// Patches with one arc on two adjacent sides: a triangle folded round a node of
    /// valence 1, not a quad.
    #[error("{patches} patches have one arc on two adjacent sides (nodes of valence 1)")]
    RepeatedArc {
        /// How many.
        patches: usize,
    },
    /// Patch arcs whose segment does not lie between the patch's corner regions.
    #[error("{arcs} patch arcs do not join the patch's corner nodes")]
    CornerMismatch {
        /// How many (over all patches and sides).
        arcs: usize,
    },
    /// Regions with no place for their node: with triangles but no interior vertex, or
    /// thin with no crossing vertex on their segments. Their nodes sit on a vertex of
    /// the region's border, for drawing only.
    #[error("{regions} regions have no vertex for their node")]
    NoNodeVertex {
        /// How many.
        regions: usize,
    },
    /// Regions whose sides do not form one cycle of segments round them.
    #[error("{regions} regions' boundaries are not one cycle of segments")]
    BoundaryNotCycle {
        /// How many.
        regions: usize,
    },
    /// Arc halves (node to crossing vertex) with no path inside their region.
    #[error("{halves} arc halves found no path inside their region")]
    NoArcPath {
        /// How many.
        halves: usize,
    },
    /// Arcs of the paths' end segments with no way along the boundary between their
    /// two nodes: a node off its interval, or the boundary beside a path end not in
    /// the end segment's two regions.
    #[error("{arcs} boundary arcs found no way along the boundary to their nodes")]
    NoBoundaryArc {
        /// How many.
        arcs: usize,
    },
    /// Arc halves whose segment has no vertex clean enough to cross it at.
    #[error("{halves} arc halves have no vertex where they could cross their loop")]
    NoCrossingVertex {
        /// How many.
        halves: usize,
    },
    /// Patch corners, in regions with triangles, that have no triangle at their
    /// intersection.
    #[error("{corners} patch corners in regions with triangles hold none")]
    EmptyCorners {
        /// How many.
        corners: usize,
    },
    /// Sectors that hold the corners of two patches: an arc is missing between them.
    #[error("{sectors} sectors hold the corners of two patches")]
    SectorsClaimedTwice {
        /// How many.
        sectors: usize,
    },
    /// Triangles in no patch ([`NO_PATCH`] in [`Layout::face_patch`](super::Layout::face_patch)).
    #[error("{triangles} triangles lie in no patch")]
    FacesInNoPatch {
        /// How many.
        triangles: usize,
    },
    /// Patches that are not topological discs.
    #[error("{patches} patches are not discs (first: patch {first})")]
    PatchesNotDiscs {
        /// How many.
        patches: usize,
        /// The lowest-numbered of them.
        first: usize,
    },
    /// The layout's V − E + F differs from the surface's Euler characteristic.
    #[error("V − E + F = {layout}, the surface has {surface}")]
    EulerMismatch {
        /// The layout's V − E + F.
        layout: i64,
        /// The surface's Euler characteristic.
        surface: i64,
    },
}

/// Something imperfect in a valid layout ([`LayoutChecks::warnings`](super::LayoutChecks::warnings)).
/// Its `Display` is one line for a person.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LayoutWarning {
    /// Regions that hold several singularities: their one node stands for all of them.
    #[error("{pairs} pairs of singularities share a region (each node stands for one)")]
    SharedRegions {
        /// Pairs of singularities in one region.
        pairs: usize,
    },
    /// Nodes whose arcs share their first edges, for lack of room for disjoint ones.
    #[error(
        "{nodes} nodes have arcs that share their first edges (no room for disjoint arcs: \
         those patches' corners are where the arcs part)"
    )]
    SharedArcStarts {
        /// How many nodes.
        nodes: usize,
    },
}

/// The patches whose triangles, cut along the arcs (`cut` per edge), do not form a
/// disc: connected, and χ = V − E + F = 1 where a vertex counts once per fan of the
/// patch's triangles around it between cuts, and an edge twice when cut.
pub(super) fn patch_disc_failures(
    mesh: &TriMesh,
    face_patch: &[u32],
    n_patches: usize,
    cut: &[bool],
) -> Vec<usize> {
    let mut chi = vec![0i64; n_patches];
    let mut dsu = UnionFind::new(mesh.n_faces());
    for &p in face_patch {
        if p != NO_PATCH {
            chi[p as usize] += 1;
        }
    }
    for e in 0..mesh.n_edges() as u32 {
        let h = mesh.edge_halfedge(e);
        let p = face_patch[mesh.face(h) as usize];
        let t = mesh.twin(h);
        let q = t.map_or(NO_PATCH, |t| face_patch[mesh.face(t) as usize]);
        if p == q && p != NO_PATCH && !cut[e as usize] {
            chi[p as usize] -= 1;
            if let Some(t) = t {
                dsu.union(mesh.face(h), mesh.face(t));
            }
        } else {
            for x in [p, q] {
                if x != NO_PATCH {
                    chi[x as usize] -= 1;
                }
            }
        }
    }
    // Vertex copies: runs of one patch's triangles around a vertex, between edges that
    // are cut or change patch.
    for v in 0..mesh.n_vertices() as u32 {
        let fan: Vec<u32> = mesh.outgoing(v).collect();
        let joined = |h: u32| {
            // h's face and the face before it (counter-clockwise) share edge(h).
            let e = mesh.edge(h);
            let before = mesh.twin(h).map(|t| face_patch[mesh.face(t) as usize]);
            before == Some(face_patch[mesh.face(h) as usize]) && !cut[e as usize]
        };
        let mut runs: Vec<(u32, i64)> = Vec::new();
        let all_joined = fan.iter().all(|&h| joined(h));
        for &h in &fan {
            let p = face_patch[mesh.face(h) as usize];
            if p == NO_PATCH {
                continue;
            }
            if all_joined || !joined(h) {
                runs.push((p, 1));
            }
        }
        if all_joined {
            runs.truncate(1);
        }
        for (p, c) in runs {
            chi[p as usize] += c;
        }
    }
    let mut components = vec![0u32; n_patches];
    let mut counted = vec![false; mesh.n_faces()];
    for (f, &p) in face_patch.iter().enumerate() {
        if p == NO_PATCH {
            continue;
        }
        let root = dsu.find(f as u32) as usize;
        if !counted[root] {
            counted[root] = true;
            components[p as usize] += 1;
        }
    }
    (0..n_patches)
        .filter(|&p| components[p] != 1 || chi[p] != 1)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{LayoutProblem, LayoutWarning};
    use crate::field::cross_field;
    use crate::mesh::shapes;
    use crate::primal::{LayoutOptions, build_layout};
    use crate::propagate::Loop;

    /// A loop along the closed vertex path `vertices` (only its path matters here).
    fn edge_path_loop(vertices: Vec<u32>) -> Loop {
        Loop {
            sheets: vec![0; vertices.len()],
            graph_edges: Vec::new(),
            corners: Vec::new(),
            start: (vertices[0], 0),
            cost: 0.0,
            vertices,
        }
    }

    /// A meridian and a longitude of a torus cross once and make one patch; the meridian
    /// alone bounds an annulus, and the checks must name it as such.
    #[test]
    fn a_lone_loop_on_a_torus_is_a_free_loop() {
        let (n_major, n_minor) = (24u32, 12u32);
        let mesh = shapes::torus(2.0, 0.8, n_major as usize, n_minor as usize);
        let field = cross_field(&mesh, &Default::default()).unwrap();
        let at = |i: u32, j: u32| j * n_major + i;
        let meridian = edge_path_loop((0..n_minor).map(|j| at(0, j)).collect());
        let longitude = edge_path_loop((0..n_major).map(|i| at(i, 0)).collect());
        let options = LayoutOptions::default();

        let both = build_layout(&field, &[meridian.clone(), longitude], &[], &options).unwrap();
        assert!(both.checks.valid, "{:?}", both.checks.problems);
        assert!(both.checks.problems.is_empty());

        let alone = build_layout(&field, &[meridian], &[], &options).unwrap();
        let problems = &alone.checks.problems;
        assert!(!alone.checks.valid);
        assert!(
            problems.contains(&LayoutProblem::FreeLoops { loops: 1 }),
            "{problems:?}"
        );
        assert!(
            problems.contains(&LayoutProblem::RegionsNotDiscs { regions: 1 }),
            "{problems:?}"
        );
        // No patch at all, so not one of the refined triangles lies in one.
        let triangles = alone.mesh.n_faces();
        assert!(
            problems.contains(&LayoutProblem::FacesInNoPatch { triangles }),
            "{problems:?}"
        );
    }

    /// The text is what the CLI printed when problems were strings.
    #[test]
    fn problems_read_as_before() {
        let cases = [
            (
                LayoutProblem::RefinementChangedArrangement {
                    regions: 5,
                    intersections: 4,
                    loop_regions: 6,
                    loop_intersections: 3,
                },
                "the refined arrangement has 5 regions and 4 intersections, the loops' own 6 and 3",
            ),
            (
                LayoutProblem::MissingArcs,
                "some patches lack one of their four arcs",
            ),
            (
                LayoutProblem::PatchesNotDiscs {
                    patches: 2,
                    first: 7,
                },
                "2 patches are not discs (first: patch 7)",
            ),
            (
                LayoutProblem::EulerMismatch {
                    layout: -2,
                    surface: 2,
                },
                "V − E + F = -2, the surface has 2",
            ),
            (
                LayoutProblem::NoArcPath { halves: 3 },
                "3 arc halves found no path inside their region",
            ),
        ];
        for (problem, text) in cases {
            assert_eq!(problem.to_string(), text);
        }
    }

    /// Warnings read as the strings they were.
    #[test]
    fn warnings_read_as_before() {
        assert_eq!(
            LayoutWarning::SharedRegions { pairs: 3 }.to_string(),
            "3 pairs of singularities share a region (each node stands for one)"
        );
        assert_eq!(
            LayoutWarning::SharedArcStarts { nodes: 2 }.to_string(),
            "2 nodes have arcs that share their first edges (no room for disjoint arcs: \
             those patches' corners are where the arcs part)"
        );
    }
}
