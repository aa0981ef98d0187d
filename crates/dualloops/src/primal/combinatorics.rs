//! Nodes, arcs and patches from the arrangement alone, and the order of a region's
//! sides around it.

use crate::arrange::{Arrangement, Intersection};
use crate::mesh::NONE;

use super::{Arc, LayoutProblem, LayoutWarning, Node, Patch};

/// Nodes, arcs and patches from the arrangement alone.
pub(super) struct Combinatorics {
    pub(super) nodes: Vec<Node>,
    pub(super) arcs: Vec<Arc>,
    pub(super) patches: Vec<Patch>,
    pub(super) dual_consistent: bool,
    pub(super) all_patches_quads: bool,
}

impl Combinatorics {
    /// The layout's elements, recording in `problems` what makes them no quad layout
    /// dual to `arr`, and in `warnings` what is imperfect.
    pub(super) fn new(
        arr: &Arrangement,
        problems: &mut Vec<LayoutProblem>,
        warnings: &mut Vec<LayoutWarning>,
    ) -> Combinatorics {
        let nodes: Vec<Node> = arr
            .regions()
            .iter()
            .enumerate()
            .map(|(r, region)| Node {
                region: r as u32,
                vertex: NONE,
                valence: region.corners,
                singularity: region.singularities.first().copied(),
                thin: region.faces == 0,
            })
            .collect();
        let mut consistent = true;
        let not_discs = arr.regions().iter().filter(|r| !r.is_disc()).count();
        if not_discs > 0 {
            consistent = false;
            problems.push(LayoutProblem::RegionsNotDiscs { regions: not_discs });
        }
        let crowded = arr.unseparated_singularity_pairs();
        if crowded > 0 {
            warnings.push(LayoutWarning::SharedRegions { pairs: crowded });
        }
        if arr.free_loops() > 0 {
            consistent = false;
            problems.push(LayoutProblem::FreeLoops {
                loops: arr.free_loops(),
            });
        }
        if arr.free_paths() > 0 {
            consistent = false;
            problems.push(LayoutProblem::FreePaths {
                paths: arr.free_paths(),
            });
        }
        if arr.inconsistent_intervals() > 0 {
            consistent = false;
            problems.push(LayoutProblem::InconsistentIntervals {
                intervals: arr.inconsistent_intervals(),
            });
        }
        if arr.inconsistent_segments() > 0 {
            consistent = false;
            problems.push(LayoutProblem::InconsistentSegments {
                segments: arr.inconsistent_segments(),
            });
        }
        let segments = arr.segment_list();
        // One arc per segment, then one along the boundary per path end segment.
        let arcs: Vec<Arc> = segments
            .iter()
            .map(|s| (s.loop_id, s.left, s.right))
            .chain(
                arr.end_segments()
                    .iter()
                    .map(|s| (s.loop_id, s.left, s.right)),
            )
            .map(|(loop_id, left, right)| Arc {
                loop_id,
                nodes: [left, right],
                path: Vec::new(),
            })
            .collect();
        // Node valence: the segment sides around its region; a node on the boundary has
        // one more arc than patches (two along the boundary).
        let mut sides = vec![0u32; nodes.len()];
        for a in &arcs {
            for &n in &a.nodes {
                if let Some(s) = sides.get_mut(n as usize) {
                    *s += 1;
                }
            }
        }
        let wrong_valence = nodes
            .iter()
            .zip(arr.regions())
            .zip(&sides)
            .filter(|((n, r), s)| n.valence + r.boundary_intervals != **s)
            .count();
        if wrong_valence > 0 {
            consistent = false;
            problems.push(LayoutProblem::WrongValence {
                nodes: wrong_valence,
            });
        }
        // The four segment ends at every intersection: leaving and arriving, per pass.
        let xs = arr.intersection_list();
        let ends = SegmentEnds::new(arr);
        let layout_arcs = &arcs;
        let mut quads = true;
        let mut corner_mismatch = 0;
        let mut repeated = 0;
        let patches: Vec<Patch> = xs
            .iter()
            .enumerate()
            .map(|(x, it)| {
                let (arcs, corners) = patch_around(it, ends.leave[x], ends.arrive[x]);
                quads &= arcs.iter().all(|&a| a != NONE);
                // One arc on two adjacent sides: the boundary runs out along it and
                // back, folding round a node of valence 1 (a region with one loop
                // intersection on its boundary, index ¾), a triangle rather than a quad.
                // (On opposite sides it is fine: a torus's one patch has both its arcs
                // twice.)
                if (0..4).any(|i| arcs[i] != NONE && arcs[i] == arcs[(i + 1) % 4]) {
                    repeated += 1;
                }
                // Arc i joins corners i − 1 and i: the regions beside its segment.
                for i in 0..4 {
                    let Some(arc) = layout_arcs.get(arcs[i] as usize) else {
                        continue;
                    };
                    let mut beside = arc.nodes;
                    let mut ends = [corners[(i + 3) % 4], corners[i]];
                    beside.sort_unstable();
                    ends.sort_unstable();
                    corner_mismatch += usize::from(beside != ends);
                }
                Patch {
                    arcs,
                    corners,
                    center: it.vertex,
                    faces: 0,
                    area: 0.0,
                }
            })
            .collect();
        if !quads {
            problems.push(LayoutProblem::MissingArcs);
        }
        if repeated > 0 {
            quads = false;
            problems.push(LayoutProblem::RepeatedArc { patches: repeated });
        }
        if corner_mismatch > 0 {
            consistent = false;
            problems.push(LayoutProblem::CornerMismatch {
                arcs: corner_mismatch,
            });
        }
        Combinatorics {
            nodes,
            arcs,
            patches,
            dual_consistent: consistent,
            all_patches_quads: quads,
        }
    }
}

/// The arcs and corners of the patch of intersection `it`, counter-clockwise.
///
/// With pass 0 along +x, pass 1 runs along +y if pass 0 crosses it to its right, else
/// along −y. The rays leave the intersection at 0°, 90°, 180°, 270°; the corner between
/// two rays is the quadrant between them.
fn patch_around(it: &Intersection, leave: [u32; 2], arrive: [u32; 2]) -> ([u32; 4], [u32; 4]) {
    let up = it.to_right[0];
    let arcs = if up {
        [leave[0], leave[1], arrive[0], arrive[1]]
    } else {
        [leave[0], arrive[1], arrive[0], leave[1]]
    };
    // Quadrants at 45°, 135°, 225°, 315°: (x > 0, y > 0) and so on.
    let quadrant = |x_pos: bool, y_pos: bool| {
        let right0 = !y_pos;
        let right1 = x_pos == up;
        it.corner_regions[Intersection::corner_index(0, right0, right1)]
    };
    let corners = [
        quadrant(true, true),
        quadrant(false, true),
        quadrant(false, false),
        quadrant(true, false),
    ];
    (arcs, corners)
}

/// Which side of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Side {
    Left,
    Right,
}

/// The segments leaving and arriving at every intersection, per pass: ids into
/// [`Arrangement::segment_list`], then the [`Arrangement::end_segments`] numbered after
/// them (as the layout's arcs are).
pub(super) struct SegmentEnds {
    leave: Vec<[u32; 2]>,
    arrive: Vec<[u32; 2]>,
}

impl SegmentEnds {
    /// The ends of every segment of `arr`, [`NONE`] where an intersection has none.
    pub(super) fn new(arr: &Arrangement) -> SegmentEnds {
        let n = arr.intersection_list().len();
        let mut ends = SegmentEnds {
            leave: vec![[NONE; 2]; n],
            arrive: vec![[NONE; 2]; n],
        };
        for (id, s) in arr.segment_list().iter().enumerate() {
            if let Some([(x1, i1), (x2, i2)]) = s.ends {
                ends.leave[x1 as usize][i1 as usize] = id as u32;
                ends.arrive[x2 as usize][i2 as usize] = id as u32;
            }
        }
        // A path's first segment arrives at its first intersection, its last leaves
        // its last one.
        let first_end = arr.segment_list().len();
        for (j, s) in arr.end_segments().iter().enumerate() {
            if let Some((x, i)) = s.intersection {
                let list = if s.at_start {
                    &mut ends.arrive
                } else {
                    &mut ends.leave
                };
                list[x as usize][i as usize] = (first_end + j) as u32;
            }
        }
        ends
    }
}

/// Where walking a side of a region with the region on its left leads: to an
/// intersection (its index and the side's pass there, and whether the region lies on
/// the pass's right), or out to the boundary (`None`, an end segment walked towards its
/// path end). `None` inside the outer option: the side leads nowhere known (a segment
/// without intersections).
fn side_leads_to(arr: &Arrangement, (id, side): (u32, Side)) -> Option<Option<(u32, u8, bool)>> {
    let segments = arr.segment_list();
    if let Some(seg) = segments.get(id as usize) {
        let [(x1, i1), (x2, i2)] = seg.ends?;
        return Some(Some(match side {
            Side::Left => (x2, i2, false),
            Side::Right => (x1, i1, true),
        }));
    }
    let end = arr.end_segments().get(id as usize - segments.len())?;
    let (x, i) = end.intersection?;
    Some(leaves_boundary(arr, (id, side)).then_some((x, i, side == Side::Right)))
}

/// Whether a side is an end segment walked (region on the left) from its path end on
/// the boundary inwards: where a half-disc's cycle of sides starts, after its interval.
pub(super) fn leaves_boundary(arr: &Arrangement, (id, side): (u32, Side)) -> bool {
    let first_end = arr.segment_list().len();
    (id as usize)
        .checked_sub(first_end)
        .and_then(|j| arr.end_segments().get(j))
        .is_some_and(|end| end.at_start == (side == Side::Left))
}

/// The sides of a region in counter-clockwise order around it (the region on the left
/// of the walk), or `None` if they do not form one cycle.
///
/// Walking a side with the region on the left (a left side forwards, a right side
/// backwards) reaches an intersection at the region's corner; the next side is the
/// other loop's segment beside that corner, going away from it. A half-disc's sides
/// (end segments included, numbered as in [`SegmentEnds`]) start with the end segment
/// that leaves its boundary interval and stop at the one that reaches it again.
pub(super) fn region_cycle(
    arr: &Arrangement,
    ends: &SegmentEnds,
    sides: &[(u32, Side)],
) -> Option<Vec<(u32, Side)>> {
    let start = sides
        .iter()
        .copied()
        .find(|&s| leaves_boundary(arr, s))
        .or_else(|| sides.first().copied())?;
    let mut cycle = vec![start];
    let mut current = start;
    for _ in 0..sides.len() {
        let Some((x, i, right_i)) = side_leads_to(arr, current)? else {
            // Out on the boundary: the interval closes the cycle where it began.
            if leaves_boundary(arr, start) {
                break;
            }
            return None;
        };
        let i = i as usize;
        let it = &arr.intersection_list()[x as usize];
        // The corner lies on the side of the other pass we come from.
        let right_j = if right_i {
            it.to_right[i]
        } else {
            !it.to_right[i]
        };
        let j = 1 - i;
        let next = if right_j {
            (ends.arrive[x as usize][j], Side::Right)
        } else {
            (ends.leave[x as usize][j], Side::Left)
        };
        if next.0 == NONE {
            return None;
        }
        if next == start {
            break;
        }
        cycle.push(next);
        current = next;
    }
    let mut sorted_cycle = cycle.clone();
    let mut sorted_sides = sides.to_vec();
    sorted_cycle.sort_by_key(|&(s, side)| (s, side as u8));
    sorted_sides.sort_by_key(|&(s, side)| (s, side as u8));
    (sorted_cycle == sorted_sides).then_some(cycle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Singularity;
    use crate::mesh::shapes;

    /// The combinatorics of curves on `mesh`: (nodes, arcs, patches, quads, consistent),
    /// with the problems found.
    fn layout_of(
        mesh: &crate::mesh::TriMesh,
        singularities: &[Singularity],
        loops: &[&[u32]],
        paths: &[&[u32]],
    ) -> (Combinatorics, Vec<LayoutProblem>) {
        let arr = Arrangement::from_curves(mesh, singularities, loops, paths).expect("curves");
        let (mut problems, mut warnings) = (Vec::new(), Vec::new());
        let c = Combinatorics::new(&arr, &mut problems, &mut warnings);
        (c, problems)
    }

    /// A square plate crossed by one path per direction is one patch with its four
    /// nodes at the corners and its four arcs along the boundary: V − E + F = 1.
    #[test]
    fn a_plate_is_one_patch_with_four_boundary_arcs() {
        let n = 8;
        let mesh = shapes::grid_plate(n);
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let corners: Vec<Singularity> = [id(0, 0), id(n, 0), id(0, n), id(n, n)]
            .into_iter()
            .map(|vertex| Singularity {
                vertex,
                index_quarters: 1,
            })
            .collect();
        let across: Vec<u32> = (0..=n).map(|i| id(i, n / 2)).collect();
        let up: Vec<u32> = (0..=n).map(|j| id(n / 2, j)).collect();
        let (c, problems) = layout_of(&mesh, &corners, &[], &[&across, &up]);
        assert!(problems.is_empty(), "{problems:?}");
        assert!(c.dual_consistent && c.all_patches_quads);
        assert_eq!((c.nodes.len(), c.arcs.len(), c.patches.len()), (4, 4, 1));
        let mut arcs = c.patches[0].arcs;
        arcs.sort_unstable();
        assert_eq!(arcs, [0, 1, 2, 3], "four distinct arcs");
        let mut nodes = c.patches[0].corners;
        nodes.sort_unstable();
        assert_eq!(nodes, [0, 1, 2, 3], "four distinct corners");
        // Each corner node holds one boundary corner.
        assert!(
            c.nodes
                .iter()
                .all(|n| n.singularity.is_some() && n.valence == 1)
        );
        // One path alone makes no patch.
        let (_, problems) = layout_of(&mesh, &corners, &[], &[&across]);
        assert!(problems.contains(&LayoutProblem::FreePaths { paths: 1 }));
    }

    /// An annulus with a radial path and a loop around is one patch whose two arcs
    /// along the circles are loops from a node back to itself: 2 − 3 + 1 = 0.
    #[test]
    fn an_annulus_is_one_patch_between_its_circles() {
        let segments = 16;
        let mesh = shapes::annulus(1.0, 2.0, segments);
        let rings = mesh.n_vertices() as u32 / segments - 1;
        assert!(rings >= 2);
        let around: Vec<u32> = (0..segments).map(|k| segments + k).collect();
        let radial: Vec<u32> = (0..=rings).map(|j| j * segments).collect();
        let (c, problems) = layout_of(&mesh, &[], &[&around], &[&radial]);
        assert!(problems.is_empty(), "{problems:?}");
        assert!(c.dual_consistent && c.all_patches_quads);
        assert_eq!((c.nodes.len(), c.arcs.len(), c.patches.len()), (2, 3, 1));
        let boundary_arcs = c.arcs.iter().filter(|a| a.nodes[0] == a.nodes[1]).count();
        assert_eq!(boundary_arcs, 2);
    }
}
