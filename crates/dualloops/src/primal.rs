//! The quad layout Q (paper sections 4.6 and 5.3): the primal of the loop arrangement,
//! embedded on the surface.
//!
//! Combinatorics come from the arrangement alone: one node per region, one arc per loop
//! segment (joining the nodes of the regions on its two sides), one patch per loop
//! intersection (bounded by the arcs of the four segments that meet there).
//!
//! The embedding lives on a refined copy of the surface (every triangle split in four),
//! so that every region has vertices inside it and every loop segment has a vertex of
//! its own where its arc can cross it. In each region the arcs are traced from the node
//! (the singular vertex, or the nearest vertex with room round it where the singularity
//! lies close to the loops; the widest vertex of a regular region) to a vertex in the
//! middle of each boundary segment, as field-aligned shortest paths that stay inside
//! the region. The paths are disjoint but for the node where the region has room for
//! that (traced one by one, or else all at once as a min-cost flow, module `disjoint`),
//! or else branches of one shortest-path tree; either way they never cross. Cutting the
//! region along them leaves one sector per corner, and the patch of an intersection is
//! the union of the four sectors around it. Patches are exact sets of the refined
//! triangles.
//!
//! Along feature curves (paper section 6) the arcs are not plain geodesics: a feature
//! edge costs a fraction of its length ([`LayoutOptions::feature_weight`]), a regular
//! node sits on a feature of its region (at a corner of the curve network if it holds
//! one), so an arc whose corridor holds a feature runs exactly on it.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use thiserror::Error;

use crate::DVec3;
use crate::arrange::{ArrangeError, Arrangement, Intersection, Segment};
use crate::disjoint;
use crate::features::{FeatureError, Features};
use crate::field::CrossField;
use crate::mesh::{MeshError, TriMesh};
use crate::ord_f64::OrdF64;
use crate::propagate::Loop;
use crate::union_find::UnionFind;

/// Knobs of the layout stage.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutOptions {
    /// How much an arc's edge costs per unit of deviation from the field: an edge at
    /// 45° to the nearest field direction costs `1 + field_weight` times its length.
    /// Default: 4.
    pub field_weight: f64,
    /// How many times every triangle is split in four before the arcs are traced: each
    /// level gives narrow regions more vertices to hold a node and disjoint arcs, at 4×
    /// the triangles. At least 1. Default: 1.
    pub refinements: u32,
    /// When the layout is not valid at `refinements`, it is built again with one more
    /// level, up to this many. Default: 2.
    pub max_refinements: u32,
    /// An edge on a feature curve costs this fraction of what it would cost elsewhere,
    /// so that arcs near a feature snap onto it. Default: `0.1`.
    pub feature_weight: f64,
    /// A singular node moves onto a feature curve of its region within this many mean
    /// edge lengths (of the field's surface) of its singularity. Default: `3.0`.
    pub feature_snap: f64,
    /// A singular node sits at its singularity only where that is at least this
    /// fraction of its region's greatest distance from the loops away from them;
    /// otherwise at the vertex of the region nearest the singularity (along the arcs'
    /// field-weighted paths) that is. `0` keeps every singular node at its singularity,
    /// as the paper does; values are clamped to `[0, 1]`. Default: `0.5`.
    ///
    /// Why: the greedy separates a singularity with loops that pass close by, so it often
    /// lies a ring or two from one side of its region. The arcs to the far side then run
    /// side by side over the region's length and the patches between them are slivers,
    /// which the quad mesh folds in (elk's patch 245 held 23 of its 33 inverted corners;
    /// 5 are left with this rule). The quad mesh's relaxation moves irregular nodes
    /// anyway; this is where they start.
    pub singular_node_clearance: f64,
    /// Where the node of a region that holds several singularities starts (the greedy
    /// left them together, and the node stands for none of them in particular).
    /// Default: [`CrowdedNode::Last`].
    pub crowded_node: CrowdedNode,
}

/// Where the node of a region holding several singularities starts
/// ([`LayoutOptions::crowded_node`]). Which one suits the quad mesh best varies from
/// surface to surface, and not in any way we could predict: with the default edge
/// length elk's quad mesh has 4 inverted corners with `Last`, 2 with `Widest` and none
/// with `First`; with the finer one used before (about twice as many quads) it had 5,
/// none and 71, and botijo's 1, 10 and 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrowdedNode {
    /// At the region's first singularity (in the field's order), then kept clear of the
    /// loops as a node of one singularity is.
    First,
    /// At its last singularity, then kept clear of the loops.
    Last,
    /// Where the region is widest, as a regular node.
    Widest,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        LayoutOptions {
            field_weight: 4.0,
            refinements: 1,
            max_refinements: 2,
            feature_weight: 0.1,
            feature_snap: 3.0,
            singular_node_clearance: 0.5,
            crowded_node: CrowdedNode::Last,
        }
    }
}

/// Why no layout could be built.
#[derive(Debug, Error)]
pub enum LayoutError {
    /// The refined surface could not be built.
    #[error("refining the surface: {0}")]
    Refine(#[from] MeshError),
    /// The refined surface lost or renumbered elements (a bug).
    #[error("refining the surface renumbered its elements")]
    RefineRenumbered,
    /// The loops do not form an arrangement on the refined surface.
    #[error("the loop arrangement: {0}")]
    Arrangement(#[from] ArrangeError),
    /// The field's feature curves could not be carried to the refined surface (a bug).
    #[error("the feature curves: {0}")]
    Features(#[from] FeatureError),
}

/// A node of the layout: one region of the arrangement.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Its region in [`Layout::arrangement`].
    pub region: u32,
    /// Where it sits: a vertex of [`Layout::mesh`].
    pub vertex: u32,
    /// Its valence: the region's number of corners.
    pub valence: u32,
    /// The singularity it stands for (an index into the field's list), if any: its
    /// region's first, where the region holds several.
    pub singularity: Option<u32>,
    /// Whether its region holds no triangle (a thin region between parallel loops):
    /// its arcs then run along the loops.
    pub thin: bool,
}

/// An arc of the layout: the primal edge crossing one loop segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Arc {
    /// The loop whose segment it crosses.
    pub loop_id: u32,
    /// The nodes at its ends: the regions left and right of the segment.
    pub nodes: [u32; 2],
    /// Its path on [`Layout::mesh`], a vertex list from `nodes[0]` to `nodes[1]`.
    pub path: Vec<u32>,
}

/// A patch of the layout: the quad dual to one loop intersection.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    /// Its four arcs, in order around it.
    pub arcs: [u32; 4],
    /// Its four corner nodes, `corners[i]` between `arcs[i]` and `arcs[i + 1]`.
    pub corners: [u32; 4],
    /// The intersection it is dual to: the vertex of [`Layout::mesh`] it surrounds.
    pub center: u32,
    /// Number of triangles of [`Layout::mesh`] in it.
    pub faces: u32,
    /// Its area.
    pub area: f64,
}

/// What the layout's own checks found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayoutChecks {
    /// Every patch has exactly four arcs, no arc on two adjacent sides.
    pub all_patches_quads: bool,
    /// V − E + F of the layout.
    pub euler_characteristic: i64,
    /// Nodes, arcs and patches agree with the arrangement: every node's valence is its
    /// region's corner count, the two ends of every segment see the same regions, every
    /// region is a disc and every loop has an intersection.
    pub dual_consistent: bool,
    /// Every triangle of the refined surface lies in exactly one patch.
    pub every_face_in_one_patch: bool,
    /// Every patch is a topological disc (connected, χ = 1, one boundary cycle).
    pub patches_discs: bool,
    /// Every arc was traced inside its two regions, and every sector of a region holds
    /// exactly one corner, that of its patch.
    pub embedding_complete: bool,
    /// All of the above, and V − E + F equals the surface's Euler characteristic.
    pub valid: bool,
    /// What failed, one line each.
    pub problems: Vec<String>,
    /// What is imperfect without making the layout invalid, one line each.
    pub warnings: Vec<String>,
}

/// The quad layout on the refined surface.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The refined surface the layout is embedded in (every input triangle in four).
    pub mesh: TriMesh,
    /// The input triangle each refined triangle comes from.
    pub face_parent: Vec<u32>,
    /// The loops' arrangement on the refined surface.
    pub arrangement: Arrangement,
    /// Nodes, one per region.
    pub nodes: Vec<Node>,
    /// Arcs, one per loop segment.
    pub arcs: Vec<Arc>,
    /// Patches, one per loop intersection.
    pub patches: Vec<Patch>,
    /// The patch of every refined triangle ([`NO_PATCH`] if the embedding left it out).
    pub face_patch: Vec<u32>,
    /// The checks.
    pub checks: LayoutChecks,
    /// Length-weighted mean angle between the arcs and the nearest field direction,
    /// degrees.
    pub arc_field_deviation_deg_mean: f64,
    /// Mean over patch corners of |corner angle − 90°| (360°/valence at irregular
    /// nodes), degrees.
    pub corner_angle_deviation_deg_mean: f64,
    /// The field's feature curves on [`Layout::mesh`].
    pub features: Features,
}

/// [`Layout::face_patch`] of a triangle in no patch.
pub const NO_PATCH: u32 = u32::MAX;

impl Layout {
    /// Nodes of valence other than 4.
    pub fn irregular_nodes(&self) -> usize {
        self.nodes.iter().filter(|n| n.valence != 4).count()
    }

    /// The fraction of the feature curves' length that lies on arcs, or `None` when
    /// there are no feature curves.
    pub fn feature_coverage(&self) -> Option<f64> {
        if self.features.is_empty() {
            return None;
        }
        let mut on_arc = vec![false; self.mesh.n_edges()];
        for arc in &self.arcs {
            for w in arc.path.windows(2) {
                if let Some(h) = self.mesh.halfedge_between(w[0], w[1]) {
                    on_arc[self.mesh.edge(h) as usize] = true;
                }
            }
        }
        let (mut covered, mut total) = (0.0, 0.0);
        for e in self.features.edges() {
            let l = self.mesh.edge_length(e);
            total += l;
            if on_arc[e as usize] {
                covered += l;
            }
        }
        (total > 0.0).then(|| covered / total)
    }

    /// The points of arc `a`'s path.
    pub fn arc_points(&self, a: usize) -> Vec<DVec3> {
        self.arcs[a]
            .path
            .iter()
            .map(|&v| self.mesh.position(v))
            .collect()
    }
}

const NONE: u32 = u32::MAX;

/// The surface with every triangle split in four at its edge midpoints.
struct Refined {
    mesh: TriMesh,
    face_parent: Vec<u32>,
    /// Vertices 0..V are the input's; the midpoint of input edge e is vertex V + e.
    n_old: u32,
}

impl Refined {
    fn new(mesh: &TriMesh) -> Result<Refined, LayoutError> {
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

    /// A closed vertex path of the input as a path of the refined surface.
    fn path(&self, mesh: &TriMesh, path: &[u32]) -> Vec<u32> {
        let n = path.len();
        let mut out = Vec::with_capacity(2 * n);
        for i in 0..n {
            let (a, b) = (path[i], path[(i + 1) % n]);
            out.push(a);
            if let Some(h) = mesh.halfedge_between(a, b) {
                out.push(self.n_old + mesh.edge(h));
            }
        }
        out
    }
}

/// Where two loop passes touch at an input vertex without crossing, moves the second
/// off it: around the vertex through its refined ring, on the side away from the first.
/// The regions keep their topology, but the one between the passes is no longer pinched
/// at the vertex, so its arcs can pass there.
fn part_touching_passes(mesh: &TriMesh, n_old: u32, paths: &mut [Vec<u32>]) {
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
        let fan: Vec<u32> = mesh.outgoing(v).map(|h| mesh.head(h)).collect();
        let d = fan.len();
        let ring_pos = |l: usize, p: usize, step: isize| {
            let path = &paths[l];
            let n = path.len() as isize;
            let w = path[(p as isize + step).rem_euclid(n) as usize];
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

/// Builds the layout dual to `loops` (closed, M2-simple, every region a disc) on the
/// surface of `field`. Problems that leave a layout invalid are recorded in
/// [`Layout::checks`]; errors are reserved for loops that form no arrangement.
pub fn build_layout(
    field: &CrossField,
    loops: &[Loop],
    options: &LayoutOptions,
) -> Result<Layout, LayoutError> {
    let mut layout = layout_at(field, loops, options, options.refinements.max(1))?;
    let mut level = options.refinements.max(1);
    // A finer surface gives narrow regions room for their arcs; it cannot mend the
    // combinatorics (the same loops make the same arrangement at every level).
    while !layout.checks.valid
        && layout.checks.dual_consistent
        && layout.checks.all_patches_quads
        && level < options.max_refinements
    {
        level += 1;
        layout = layout_at(field, loops, options, level)?;
    }
    Ok(layout)
}

/// The layout on the surface refined `levels` times.
fn layout_at(
    field: &CrossField,
    loops: &[Loop],
    options: &LayoutOptions,
    levels: u32,
) -> Result<Layout, LayoutError> {
    let input = field.mesh();
    let mut refined = Refined::new(input)?;
    let mut paths: Vec<Vec<u32>> = loops
        .iter()
        .map(|l| refined.path(input, &l.vertices))
        .collect();
    part_touching_passes(&refined.mesh, refined.n_old, &mut paths);
    for _ in 1..levels {
        let finer = Refined::new(&refined.mesh)?;
        paths = paths.iter().map(|p| finer.path(&refined.mesh, p)).collect();
        let face_parent = finer
            .face_parent
            .iter()
            .map(|&f| refined.face_parent[f as usize])
            .collect();
        refined = Refined {
            face_parent,
            ..finer
        };
    }
    let refs: Vec<&[u32]> = paths.iter().map(Vec::as_slice).collect();
    let arrangement = Arrangement::from_paths(&refined.mesh, field.singularities(), &refs)?;
    let mut problems = Vec::new();
    let mut early_warnings = Vec::new();
    // Refining (and parting touching passes) must not change the arrangement.
    let original: Vec<&[u32]> = loops.iter().map(|l| l.vertices.as_slice()).collect();
    let unrefined = Arrangement::from_paths(input, field.singularities(), &original)?;
    let same = unrefined.regions().len() == arrangement.regions().len()
        && unrefined.intersections() == arrangement.intersections();
    if !same {
        problems.push(format!(
            "the refined arrangement has {} regions and {} intersections, the loops' own {} and {}",
            arrangement.regions().len(),
            arrangement.intersections(),
            unrefined.regions().len(),
            unrefined.intersections()
        ));
    }
    let mut combinatorics = Combinatorics::new(&arrangement, &mut problems, &mut early_warnings);
    combinatorics.dual_consistent &= same;
    let features = field.features().on_refined(&refined.mesh)?;
    let mut builder = Embedder {
        field,
        features: &features,
        mesh: &refined.mesh,
        face_parent: &refined.face_parent,
        arr: &arrangement,
        paths: &paths,
        options,
        edge_weight: Vec::new(),
        problems,
        warnings: early_warnings,
        complete: false,
    };
    builder.edge_weights();
    let embedding = builder.embed(&combinatorics);
    let Embedder {
        mut problems,
        warnings,
        complete,
        ..
    } = builder;
    let Combinatorics {
        mut nodes,
        mut arcs,
        mut patches,
        dual_consistent,
        all_patches_quads,
    } = combinatorics;
    for (n, v) in nodes.iter_mut().zip(&embedding.node_vertex) {
        n.vertex = *v;
    }
    for (a, p) in arcs.iter_mut().zip(embedding.arc_paths) {
        a.path = p;
    }
    let mesh = &refined.mesh;
    let mut every_face = true;
    let unassigned = embedding
        .face_patch
        .iter()
        .filter(|&&p| p == NO_PATCH)
        .count();
    if unassigned > 0 {
        every_face = false;
        problems.push(format!("{unassigned} triangles lie in no patch"));
    }
    for (f, &p) in embedding.face_patch.iter().enumerate() {
        if p != NO_PATCH {
            patches[p as usize].faces += 1;
            patches[p as usize].area += mesh.face_area(f as u32);
        }
    }
    let not_discs = patch_disc_failures(mesh, &embedding.face_patch, patches.len(), &embedding.cut);
    if !not_discs.is_empty() {
        problems.push(format!(
            "{} patches are not discs (first: patch {})",
            not_discs.len(),
            not_discs[0]
        ));
    }
    let euler = nodes.len() as i64 - arcs.len() as i64 + patches.len() as i64;
    if euler != input.euler_characteristic() {
        problems.push(format!(
            "V − E + F = {euler}, the surface has {}",
            input.euler_characteristic()
        ));
    }
    let checks = LayoutChecks {
        all_patches_quads,
        euler_characteristic: euler,
        dual_consistent,
        every_face_in_one_patch: every_face,
        patches_discs: not_discs.is_empty(),
        embedding_complete: complete,
        valid: all_patches_quads
            && dual_consistent
            && complete
            && every_face
            && not_discs.is_empty()
            && euler == input.euler_characteristic()
            && !patches.is_empty(),
        problems,
        warnings,
    };
    let mut layout = Layout {
        mesh: refined.mesh,
        face_parent: refined.face_parent,
        arrangement,
        nodes,
        arcs,
        patches,
        face_patch: embedding.face_patch,
        checks,
        arc_field_deviation_deg_mean: 0.0,
        corner_angle_deviation_deg_mean: embedding.corner_deviation,
        features,
    };
    layout.arc_field_deviation_deg_mean = arc_field_deviation(&layout, field);
    Ok(layout)
}

/// Nodes, arcs and patches from the arrangement alone.
struct Combinatorics {
    nodes: Vec<Node>,
    arcs: Vec<Arc>,
    patches: Vec<Patch>,
    dual_consistent: bool,
    all_patches_quads: bool,
}

impl Combinatorics {
    fn new(
        arr: &Arrangement,
        problems: &mut Vec<String>,
        warnings: &mut Vec<String>,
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
            problems.push(format!("{not_discs} regions are not discs"));
        }
        let crowded = arr.unseparated_singularity_pairs();
        if crowded > 0 {
            warnings.push(format!(
                "{crowded} pairs of singularities share a region (each node stands for one)"
            ));
        }
        if arr.free_loops() > 0 {
            consistent = false;
            problems.push(format!(
                "{} loops cross no other loop (an annulus, not patches)",
                arr.free_loops()
            ));
        }
        if arr.inconsistent_segments() > 0 {
            consistent = false;
            problems.push(format!(
                "{} loop segments see different regions at their two ends",
                arr.inconsistent_segments()
            ));
        }
        let segments = arr.segment_list();
        let arcs: Vec<Arc> = segments
            .iter()
            .map(|s| Arc {
                loop_id: s.loop_id,
                nodes: [s.left, s.right],
                path: Vec::new(),
            })
            .collect();
        // Node valence: the segment sides around its region.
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
            .zip(&sides)
            .filter(|(n, s)| n.valence != **s)
            .count();
        if wrong_valence > 0 {
            consistent = false;
            problems.push(format!(
                "{wrong_valence} nodes have a valence other than their region's corners"
            ));
        }
        // The four segment ends at every intersection: leaving and arriving, per pass.
        let xs = arr.intersection_list();
        let mut leave = vec![[NONE; 2]; xs.len()];
        let mut arrive = vec![[NONE; 2]; xs.len()];
        for (id, s) in segments.iter().enumerate() {
            if let Some([(x1, i1), (x2, i2)]) = s.ends {
                leave[x1 as usize][i1 as usize] = id as u32;
                arrive[x2 as usize][i2 as usize] = id as u32;
            }
        }
        let mut quads = true;
        let mut corner_mismatch = 0;
        let mut repeated = 0;
        let patches: Vec<Patch> = xs
            .iter()
            .enumerate()
            .map(|(x, it)| {
                let (arcs, corners) = patch_around(it, leave[x], arrive[x]);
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
                    let Some(arc) = segments.get(arcs[i] as usize) else {
                        continue;
                    };
                    let mut beside = [arc.left, arc.right];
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
            problems.push("some patches lack one of their four arcs".to_owned());
        }
        if repeated > 0 {
            quads = false;
            problems.push(format!(
                "{repeated} patches have one arc on two adjacent sides (nodes of valence 1)"
            ));
        }
        if corner_mismatch > 0 {
            consistent = false;
            problems.push(format!(
                "{corner_mismatch} patch arcs do not join the patch's corner nodes"
            ));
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

/// What the embedding produces.
struct Embedding {
    node_vertex: Vec<u32>,
    /// Per refined edge, whether an arc runs along it.
    cut: Vec<bool>,
    arc_paths: Vec<Vec<u32>>,
    face_patch: Vec<u32>,
    corner_deviation: f64,
}

/// Traces the arcs in every region and cuts the regions into sectors.
struct Embedder<'a> {
    field: &'a CrossField,
    features: &'a Features,
    mesh: &'a TriMesh,
    face_parent: &'a [u32],
    arr: &'a Arrangement,
    paths: &'a [Vec<u32>],
    options: &'a LayoutOptions,
    /// Per refined edge, its c: length × (1 + w · deviation / 45°).
    edge_weight: Vec<f64>,
    problems: Vec<String>,
    warnings: Vec<String>,
    /// Whether every arc half was traced and every sector found its one patch.
    complete: bool,
}

/// Which side of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Left,
    Right,
}

impl Embedder<'_> {
    fn edge_weights(&mut self) {
        let mesh = self.mesh;
        self.edge_weight = (0..mesh.n_edges() as u32)
            .map(|e| {
                let h = mesh.edge_halfedge(e);
                let d = mesh.halfedge_vector(h);
                let dev = edge_deviation(mesh, self.field, self.face_parent, h, d);
                let w = d.length()
                    * (1.0 + self.options.field_weight * dev / std::f64::consts::FRAC_PI_4);
                if self.features.is_feature_edge(e) {
                    w * self.options.feature_weight
                } else {
                    w
                }
            })
            .collect();
    }

    /// The pass of segment `s` through its interior vertex at path position `pos`: the
    /// half-edges by which the loop leaves and enters.
    fn pass_halfedges(&self, loop_id: u32, pos: u32) -> Option<(u32, u32, u32)> {
        let path = &self.paths[loop_id as usize];
        let n = path.len();
        let p = pos as usize;
        let v = path[p];
        let out = self.mesh.halfedge_between(v, path[(p + 1) % n])?;
        let inc = self.mesh.halfedge_between(v, path[(p + n - 1) % n])?;
        Some((v, out, inc))
    }

    /// The outgoing half-edges of `v` strictly between `from` and `to`, counter-clockwise.
    fn wedge(&self, from: u32, to: u32) -> Vec<u32> {
        let mut out = Vec::new();
        let mut h = from;
        for _ in 0..self.mesh.valence(self.mesh.tail(from)) {
            match self.mesh.rotate_ccw(h) {
                Some(next) if next != to => {
                    out.push(next);
                    h = next;
                }
                _ => break,
            }
        }
        out
    }

    /// Whether the loop's pass at `pos` has nothing but region faces on `side`: no
    /// other strand in the wedge, and it is the outermost strand on its two edges.
    fn clean_side(&self, loop_id: u32, pos: u32, side: Side) -> bool {
        let Some((_, out, inc)) = self.pass_halfedges(loop_id, pos) else {
            return false;
        };
        let wedge = match side {
            Side::Left => self.wedge(out, inc),
            Side::Right => self.wedge(inc, out),
        };
        // An arc needs an edge into the crossing vertex from this side.
        if wedge.is_empty()
            || wedge
                .iter()
                .any(|&h| self.arr.strands_on_edge(self.mesh.edge(h)) > 0)
        {
            return false;
        }
        let n = self.paths[loop_id as usize].len() as u32;
        // On the leaving edge, travel is along `out`; on the entering edge, against `inc`.
        let outermost = |h: u32, seg: u32, along: bool| {
            let e = self.mesh.edge(h);
            let list: Vec<(u32, u32)> = self.arr.edge_strands(e).collect();
            let canonical = self.mesh.edge_halfedge(e) == h;
            // Travel-left is the list's left iff travel runs along the canonical half-edge.
            let travel_along_canonical = canonical == along;
            let want_first = (side == Side::Left) == travel_along_canonical;
            let end = if want_first {
                list.first()
            } else {
                list.last()
            };
            end == Some(&(loop_id, seg))
        };
        outermost(out, pos, true) && outermost(inc, (pos + n - 1) % n, false)
    }

    fn embed(&mut self, comb: &Combinatorics) -> Embedding {
        let mesh = self.mesh;
        let arr = self.arr;
        let n_regions = arr.regions().len();
        let segments = arr.segment_list();
        // Interior vertices (no loop passes) per region.
        let vertex_region: Vec<u32> = (0..mesh.n_vertices() as u32)
            .map(|v| arr.vertex_region(v).unwrap_or(NONE))
            .collect();
        // Node vertices.
        let dist_to_loops = self.distance_to_loops(&vertex_region);
        let mut node_vertex = vec![NONE; n_regions];
        // A regular node sits where its region is widest, on a feature corner if the
        // region holds one, else on a feature if it holds one.
        let mut corner = vec![false; mesh.n_vertices()];
        for &c in self.features.corners() {
            corner[c as usize] = true;
        }
        let rank = |v: usize| {
            let feature = self.features.is_feature_vertex(v as u32);
            (corner[v] && feature, feature, OrdF64(dist_to_loops[v]))
        };
        for (v, &r) in vertex_region.iter().enumerate() {
            if r == NONE {
                continue;
            }
            let best = node_vertex[r as usize];
            if best == NONE || rank(v) > rank(best as usize) {
                node_vertex[r as usize] = v as u32;
            }
        }
        // A node with one singularity sits at it, or on a feature passing close by:
        // the field puts singularities a ring or two off the curves it follows, and an
        // irregular node off the feature would keep its arcs off it. Off features, it
        // moves away from the loops where the singularity is too close to them.
        let snap = self.options.feature_snap * self.field.mesh().mean_edge_length();
        let mut widest = vec![0.0f64; n_regions];
        for (v, &r) in vertex_region.iter().enumerate() {
            if r != NONE {
                widest[r as usize] = widest[r as usize].max(dist_to_loops[v]);
            }
        }
        let clearance = self.options.singular_node_clearance.clamp(0.0, 1.0);
        let mut scratch = Scratch::new(mesh.n_vertices());
        for (r, region) in arr.regions().iter().enumerate() {
            let r = r as u32;
            let sources: Vec<u32> = region
                .singularities
                .iter()
                .map(|&s| self.field.singularities()[s as usize].vertex)
                .filter(|&v| vertex_region[v as usize] == r)
                .collect();
            let at = match (sources.as_slice(), self.options.crowded_node) {
                ([], _) => continue,
                ([one], _) => *one,
                ([_, _, ..], CrowdedNode::Widest) => continue,
                ([first, _, ..], CrowdedNode::First) => *first,
                ([.., last], CrowdedNode::Last) => *last,
            };
            let snapped = self.nearest_feature_vertex(at, r, snap, &vertex_region, &corner);
            let room = clearance * widest[r as usize];
            node_vertex[r as usize] = match snapped {
                Some(v) => v,
                None if dist_to_loops[at as usize] >= room => at,
                None => {
                    self.clear_of_loops(at, r, room, &dist_to_loops, &vertex_region, &mut scratch)
                }
            };
        }
        // Field-weighted distances from every node through its region (every interior
        // vertex lies in one region, so one array holds them all).
        let mut node_dist = vec![f64::INFINITY; mesh.n_vertices()];
        for (r, &node) in node_vertex.iter().enumerate() {
            if node == NONE || comb.nodes[r].thin {
                continue;
            }
            self.shortest_paths(node, r as u32, &vertex_region, &mut scratch);
            for &v in &scratch.touched {
                node_dist[v as usize] = scratch.dist(v);
            }
        }
        // The crossing vertex of every segment: an interior vertex clean on its sides
        // with triangles, on the shortest way between the two nodes.
        let crossing: Vec<Option<u32>> = segments
            .iter()
            .map(|s| self.crossing_position(s, &node_dist, &vertex_region))
            .collect();
        // Sides of every region: (segment, side).
        let mut region_sides: Vec<Vec<(u32, Side)>> = vec![Vec::new(); n_regions];
        for (id, s) in segments.iter().enumerate() {
            region_sides[s.left as usize].push((id as u32, Side::Left));
            region_sides[s.right as usize].push((id as u32, Side::Right));
        }
        // Spokes: per segment side, the path from the node to the crossing vertex.
        let mut spokes: Vec<[Vec<u32>; 2]> = vec![[Vec::new(), Vec::new()]; segments.len()];
        let mut spoke_edge = vec![false; mesh.n_edges()];
        let mut split_cells: Vec<(u32, u32)> = Vec::new();
        let mut missing = 0usize;
        let mut no_crossing = 0usize;
        let mut shared_regions = 0usize;
        let mut not_cycles = 0usize;
        let mut no_node = 0usize;
        let ends = SegmentEnds::new(arr);
        let mut scratch = Scratch::new(mesh.n_vertices());
        for (r, sides) in region_sides.iter().enumerate() {
            let thin = comb.nodes[r].thin;
            if thin {
                // A node on the loops: the crossing vertex of its first segment.
                let v = sides
                    .iter()
                    .find_map(|&(s, _)| crossing[s as usize])
                    .unwrap_or(NONE);
                node_vertex[r] = v;
                for &(s, side) in sides {
                    if let Some(m) = crossing[s as usize] {
                        spokes[s as usize][side as usize] = self.thin_path(r as u32, v, m);
                    }
                }
                continue;
            }
            let node = node_vertex[r];
            if node == NONE {
                no_node += 1;
                missing += sides.len();
                continue;
            }
            // Targets: per side in counter-clockwise order around the region, the
            // crossing vertex and the wedge edges into it.
            let cycle = match region_cycle(arr, &ends, sides) {
                Some(c) => c,
                None => {
                    not_cycles += 1;
                    sides.clone()
                }
            };
            let mut targets: Vec<(u32, Side, u32, Vec<u32>)> = Vec::new();
            for &(s, side) in &cycle {
                let seg = &segments[s as usize];
                let found = crossing[s as usize].and_then(|m| {
                    let pos = self.position_of(seg, m)?;
                    let (_, out, inc) = self.pass_halfedges(seg.loop_id, pos)?;
                    let wedge = match side {
                        Side::Left => self.wedge(out, inc),
                        Side::Right => self.wedge(inc, out),
                    };
                    Some((m, wedge))
                });
                match found {
                    Some((m, wedge)) => targets.push((s, side, m, wedge)),
                    None => no_crossing += 1,
                }
            }
            let (paths, disjoint) =
                self.region_spokes(node, r as u32, &targets, &vertex_region, &mut scratch);
            shared_regions += usize::from(!disjoint);
            for ((s, side, m, _), found) in targets.iter().zip(paths) {
                let Some((mut path, h)) = found else {
                    missing += 1;
                    continue;
                };
                path.push(*m);
                for w in path.windows(2) {
                    if let Some(e) = mesh.halfedge_between(w[0], w[1]) {
                        spoke_edge[mesh.edge(e) as usize] = true;
                    }
                }
                split_cells.push((*m, arr.corner_cell(h)));
                spokes[*s as usize][*side as usize] = path;
            }
        }
        if shared_regions > 0 {
            self.warnings.push(format!(
                "{shared_regions} nodes have arcs that share their first edges (no room for \
                 disjoint arcs: those patches' corners are where the arcs part)"
            ));
        }
        for (count, what) in [
            (
                no_node,
                "regions with triangles have no vertex for their node",
            ),
            (
                not_cycles,
                "regions' boundaries are not one cycle of segments",
            ),
            (missing, "arc halves found no path inside their region"),
            (
                no_crossing,
                "arc halves have no vertex where they could cross their loop",
            ),
        ] {
            if count > 0 {
                self.problems.push(format!("{count} {what}"));
            }
        }
        // Sectors: faces joined across edges without strands or spokes, and through vertex
        // cells, except the cells a spoke ends in.
        let mut dsu = UnionFind::new(mesh.n_faces());
        for e in 0..mesh.n_edges() as u32 {
            let h = mesh.edge_halfedge(e);
            if let Some(t) = mesh
                .twin(h)
                .filter(|_| arr.strands_on_edge(e) == 0 && !spoke_edge[e as usize])
            {
                dsu.union(mesh.face(h), mesh.face(t));
            }
        }
        split_cells.sort_unstable();
        for v in 0..mesh.n_vertices() as u32 {
            if vertex_region[v as usize] != NONE {
                continue;
            }
            let mut by_cell: Vec<(u32, u32)> = mesh
                .outgoing(v)
                .map(|h| (arr.corner_cell(h), mesh.face(h)))
                .collect();
            by_cell.sort_unstable();
            for w in by_cell.windows(2) {
                if w[0].0 == w[1].0 && split_cells.binary_search(&(v, w[0].0)).is_err() {
                    dsu.union(w[0].1, w[1].1);
                }
            }
        }
        // Each sector goes to the patch of the corner it holds.
        let mut root_patch = vec![NONE; mesh.n_faces()];
        let mut thin_corners = 0usize;
        let mut claimed_twice = 0usize;
        for (x, it) in arr.intersection_list().iter().enumerate() {
            for q in 0..4 {
                let (cell, r) = (it.corner_cells[q], it.corner_regions[q]);
                if comb.nodes[r as usize].thin {
                    continue;
                }
                let face = mesh
                    .outgoing(it.vertex)
                    .find(|&h| arr.corner_cell(h) == cell)
                    .map(|h| mesh.face(h));
                let Some(f) = face else {
                    thin_corners += 1;
                    continue;
                };
                let root = dsu.find(f) as usize;
                if root_patch[root] != NONE && root_patch[root] != x as u32 {
                    claimed_twice += 1;
                }
                root_patch[root] = x as u32;
            }
        }
        self.complete = no_node == 0
            && not_cycles == 0
            && missing == 0
            && no_crossing == 0
            && thin_corners == 0
            && claimed_twice == 0;
        if thin_corners > 0 {
            self.problems.push(format!(
                "{thin_corners} patch corners in regions with triangles hold none"
            ));
        }
        if claimed_twice > 0 {
            self.problems.push(format!(
                "{claimed_twice} sectors hold the corners of two patches"
            ));
        }
        let face_patch: Vec<u32> = (0..mesh.n_faces() as u32)
            .map(|f| root_patch[dsu.find(f) as usize])
            .collect();
        // Arc paths: from the left node to the crossing vertex, then on to the right node.
        let arc_paths: Vec<Vec<u32>> = spokes
            .into_iter()
            .map(|[mut path, right]| {
                let mut back = right.into_iter().rev();
                if path.is_empty() || path.last() == back.next().as_ref() {
                    path.extend(back);
                } else {
                    path.clear();
                }
                path
            })
            .collect();
        let corner_deviation = self.corner_deviation(comb, &node_vertex, &face_patch, &mut dsu);
        Embedding {
            node_vertex,
            cut: spoke_edge,
            arc_paths,
            face_patch,
            corner_deviation,
        }
    }

    /// The path position of vertex `m` among segment `s`'s interior vertices.
    fn position_of(&self, s: &Segment, m: u32) -> Option<u32> {
        let path = &self.paths[s.loop_id as usize];
        let n = path.len() as u32;
        (0..s.interior)
            .map(|k| (s.first + k) % n)
            .find(|&p| path[p as usize] == m)
    }

    /// The vertex where the arc of segment `s` crosses it: among the vertices inside it
    /// that are clean on their sides with triangles, the one that makes the arc
    /// cheapest (distances from the nodes in `node_dist`), else the middle one.
    fn crossing_position(
        &self,
        s: &Segment,
        node_dist: &[f64],
        vertex_region: &[u32],
    ) -> Option<u32> {
        let mesh = self.mesh;
        let path = &self.paths[s.loop_id as usize];
        let n = path.len() as u32;
        let thin = |r: u32| self.arr.regions()[r as usize].faces == 0;
        let positions: Vec<u32> = (0..s.interior).map(|k| (s.first + k) % n).collect();
        // Arc length along the segment, to aim for its middle.
        let mut along = Vec::with_capacity(positions.len());
        let mut total = 0.0;
        let mut prev = path[((s.first + n - 1) % n) as usize];
        for &p in &positions {
            let v = path[p as usize];
            total += (mesh.position(v) - mesh.position(prev)).length();
            along.push(total);
            prev = v;
        }
        let last = path[((s.first + s.interior) % n) as usize];
        total += (mesh.position(last) - mesh.position(prev)).length();
        // The cost of reaching the crossing vertex at `p` from the node on `side`.
        let entry = |p: u32, side: Side, region: u32| -> f64 {
            if thin(region) {
                return 0.0;
            }
            let Some((_, out, inc)) = self.pass_halfedges(s.loop_id, p) else {
                return f64::INFINITY;
            };
            let wedge = match side {
                Side::Left => self.wedge(out, inc),
                Side::Right => self.wedge(inc, out),
            };
            wedge
                .iter()
                .filter(|&&h| vertex_region[mesh.head(h) as usize] == region)
                .map(|&h| {
                    node_dist[mesh.head(h) as usize] + self.edge_weight[mesh.edge(h) as usize]
                })
                .fold(f64::INFINITY, f64::min)
        };
        positions
            .iter()
            .zip(&along)
            .filter(|&(&p, _)| {
                (thin(s.left) || self.clean_side(s.loop_id, p, Side::Left))
                    && (thin(s.right) || self.clean_side(s.loop_id, p, Side::Right))
            })
            .map(|(&p, &a)| {
                let cost = entry(p, Side::Left, s.left) + entry(p, Side::Right, s.right);
                let off_middle = (a - 0.5 * total).abs();
                // Unreachable crossings last, then the cheapest, then the most central.
                (
                    cost.is_infinite(),
                    if cost.is_finite() { cost } else { 0.0 },
                    off_middle,
                    p,
                )
            })
            .min_by(|a, b| {
                a.0.cmp(&b.0)
                    .then(a.1.total_cmp(&b.1))
                    .then(a.2.total_cmp(&b.2))
            })
            .map(|(_, _, _, p)| path[p as usize])
    }

    /// The feature vertex of region `r` nearest to `from` (a corner of the curves if
    /// one is as near as the nearest vertex plus one edge), at most `radius` away along
    /// the region's edges; `None` if there is none.
    fn nearest_feature_vertex(
        &self,
        from: u32,
        r: u32,
        radius: f64,
        vertex_region: &[u32],
        corner: &[bool],
    ) -> Option<u32> {
        if self.features.is_empty() || radius <= 0.0 {
            return None;
        }
        let mesh = self.mesh;
        let mut dist: std::collections::HashMap<u32, f64> = std::collections::HashMap::new();
        let mut heap = BinaryHeap::new();
        dist.insert(from, 0.0);
        heap.push((Reverse(OrdF64(0.0)), from));
        let mut found: Vec<(f64, u32)> = Vec::new();
        while let Some((Reverse(OrdF64(d)), v)) = heap.pop() {
            if d > dist[&v] {
                continue;
            }
            if self.features.is_feature_vertex(v) {
                found.push((d, v));
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                let nd = d + mesh.edge_length(mesh.edge(h));
                if vertex_region[w as usize] != r || nd > radius {
                    continue;
                }
                if dist.get(&w).is_none_or(|&old| nd < old) {
                    dist.insert(w, nd);
                    heap.push((Reverse(OrdF64(nd)), w));
                }
            }
        }
        let &(nearest, _) = found.first()?;
        let slack = nearest + mesh.mean_edge_length();
        found
            .iter()
            .find(|&&(d, v)| d <= slack && corner[v as usize])
            .or(found.first())
            .map(|&(_, v)| v)
    }

    /// The vertex of region `r` nearest `from` along field-weighted paths in the region
    /// that is at least `room` from the loops (the lowest-numbered of equally near
    /// ones); `from` itself if the region has none reachable.
    fn clear_of_loops(
        &self,
        from: u32,
        r: u32,
        room: f64,
        dist_to_loops: &[f64],
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) -> u32 {
        self.shortest_paths(from, r, vertex_region, scratch);
        scratch
            .touched
            .iter()
            .filter(|&&v| dist_to_loops[v as usize] >= room)
            .map(|&v| (OrdF64(scratch.dist(v)), v))
            .min()
            .map_or(from, |(_, v)| v)
    }

    /// Geodesic distance of every vertex to the nearest loop vertex.
    fn distance_to_loops(&self, vertex_region: &[u32]) -> Vec<f64> {
        let mesh = self.mesh;
        let mut dist = vec![f64::INFINITY; mesh.n_vertices()];
        let mut heap = BinaryHeap::new();
        for (v, &r) in vertex_region.iter().enumerate() {
            if r == NONE {
                dist[v] = 0.0;
                heap.push((Reverse(OrdF64(0.0)), v as u32));
            }
        }
        while let Some((Reverse(OrdF64(d)), v)) = heap.pop() {
            if d > dist[v as usize] {
                continue;
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                let nd = d + mesh.edge_length(mesh.edge(h));
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    heap.push((Reverse(OrdF64(nd)), w));
                }
            }
        }
        dist
    }

    /// The arc halves of a region: for every target (a segment side, its crossing
    /// vertex and the wedge edges into it), a path from `node` to the vertex before the
    /// crossing vertex and the wedge half-edge used. Traced one after another, nearest
    /// first, each avoiding the vertices of those before, so that they are disjoint but
    /// for the node (disjoint paths from one point to the rim of a disc never cross and
    /// leave it in the rim's order). If every order fails, a min-cost flow finds
    /// disjoint ones wherever the region has room for them ([`Embedder::flow_spokes`]).
    /// Failing that too, all come from one shortest-path tree (never crossing, but
    /// sharing their first edges); the flag says whether they are disjoint.
    fn region_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) -> (Vec<Option<Spoke>>, bool) {
        let mesh = self.mesh;
        // The tree: all from one search.
        scratch.unblock_all();
        self.shortest_paths(node, r, vertex_region, scratch);
        let tree: Vec<Option<(f64, u32)>> = targets
            .iter()
            .map(|t| self.best_entry(scratch, r, &t.3, vertex_region))
            .collect();
        let tree_paths: Vec<Option<(Vec<u32>, u32)>> = tree
            .iter()
            .map(|b| b.map(|(_, h)| (scratch.path_to(mesh.head(h)), h)))
            .collect();
        // Start with the nearest target, then go on counter-clockwise; failing that,
        // start with each of the others, then let arcs pass the node's neighbours.
        let k = targets.len();
        let mut starts: Vec<usize> = (0..k).collect();
        starts.sort_by(|&a, &b| {
            let dist = |i: usize| tree[i].map_or(f64::INFINITY, |x| x.0);
            dist(a).total_cmp(&dist(b)).then(a.cmp(&b))
        });
        for radial in [true, false] {
            for &first in &starts {
                let found =
                    self.disjoint_spokes(node, r, targets, vertex_region, scratch, first, radial);
                scratch.unblock_all();
                if let Some(paths) = found {
                    return (paths, true);
                }
            }
        }
        if let Some(paths) = self.flow_spokes(node, r, targets, vertex_region) {
            return (paths, true);
        }
        (tree_paths, false)
    }

    /// Disjoint arc halves of least total cost, all at once (module `disjoint`): found
    /// wherever the region has room for them, where tracing them one by one can block
    /// itself.
    fn flow_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
    ) -> Option<Vec<Option<Spoke>>> {
        let mesh = self.mesh;
        // The region's vertices reachable from the node, numbered in the order found.
        let mut local: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        let mut vertices = vec![node];
        local.insert(node, 0);
        let mut i = 0;
        while i < vertices.len() {
            let v = vertices[i];
            i += 1;
            for w in mesh.one_ring(v) {
                if vertex_region[w as usize] == r && !local.contains_key(&w) {
                    local.insert(w, vertices.len() as u32);
                    vertices.push(w);
                }
            }
        }
        let adjacency: Vec<Vec<(u32, f64)>> = vertices
            .iter()
            .map(|&v| {
                mesh.outgoing(v)
                    .filter_map(|h| {
                        let w = local.get(&mesh.head(h))?;
                        Some((*w, self.edge_weight[mesh.edge(h) as usize]))
                    })
                    .collect()
            })
            .collect();
        // Per target, the entries from the region (vertex, cost), and the wedge edges
        // they are, to name the one the flow took.
        let (entries, kept): (Vec<Vec<_>>, Vec<Vec<u32>>) = targets
            .iter()
            .map(|t| {
                t.3.iter()
                    .filter_map(|&h| {
                        let u = local.get(&mesh.head(h))?;
                        Some(((*u, self.edge_weight[mesh.edge(h) as usize]), h))
                    })
                    .unzip()
            })
            .unzip();
        let paths = disjoint::disjoint_paths(&adjacency, 0, &entries)?;
        Some(
            paths
                .into_iter()
                .zip(&kept)
                .map(|((path, entry), wedge)| {
                    let path = path.iter().map(|&v| vertices[v as usize]).collect();
                    Some((path, wedge[entry]))
                })
                .collect(),
        )
    }

    /// One attempt at disjoint arc halves, from target `first` on counter-clockwise:
    /// every arc leaves the node after the one before, leaving an edge for each still
    /// to come; `radial` keeps arcs off the node's other neighbours.
    #[allow(clippy::too_many_arguments)]
    fn disjoint_spokes(
        &self,
        node: u32,
        r: u32,
        targets: &[(u32, Side, u32, Vec<u32>)],
        vertex_region: &[u32],
        scratch: &mut Scratch,
        first: usize,
        radial: bool,
    ) -> Option<Vec<Option<Spoke>>> {
        let mesh = self.mesh;
        let k = targets.len();
        let fan: Vec<u32> = mesh.outgoing(node).collect();
        let d = fan.len();
        if d < k {
            return None;
        }
        let mut paths: Vec<Option<(Vec<u32>, u32)>> = vec![None; k];
        let mut departures: Vec<usize> = Vec::new();
        for step in 0..k {
            let i = (first + step) % k;
            let allowed: Vec<u32> = match (departures.first(), departures.last()) {
                (Some(&a1), Some(&prev)) => {
                    let span = (a1 + d - prev) % d;
                    let span = if span == 0 { d } else { span };
                    let max_off = span as i64 - 1 - (k - 1 - step) as i64;
                    (1..=max_off.max(0) as usize)
                        .map(|o| mesh.head(fan[(prev + o) % d]))
                        .collect()
                }
                _ => fan.iter().map(|&h| mesh.head(h)).collect(),
            };
            self.shortest_paths_from(node, &allowed, radial, r, vertex_region, scratch);
            let (_, h) = self.best_entry(scratch, r, &targets[i].3, vertex_region)?;
            let path = scratch.path_to(mesh.head(h));
            let dep = path
                .get(1)
                .and_then(|&w| fan.iter().position(|&g| mesh.head(g) == w))?;
            departures.push(dep);
            for &v in &path[1..] {
                scratch.block(v);
            }
            paths[i] = Some((path, h));
        }
        Some(paths)
    }

    /// The cheapest way into a crossing vertex: a wedge edge from a reached, unblocked
    /// interior vertex of region `r`.
    fn best_entry(
        &self,
        scratch: &Scratch,
        r: u32,
        wedge: &[u32],
        vertex_region: &[u32],
    ) -> Option<(f64, u32)> {
        let mesh = self.mesh;
        wedge
            .iter()
            .filter_map(|&h| {
                let u = mesh.head(h);
                let d = scratch.dist(u);
                (vertex_region[u as usize] == r && d.is_finite() && !scratch.is_blocked(u))
                    .then(|| (d + self.edge_weight[mesh.edge(h) as usize], h))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Field-weighted shortest paths from `source` through the unblocked interior
    /// vertices of region `r`, into `scratch`.
    fn shortest_paths(&self, source: u32, r: u32, vertex_region: &[u32], scratch: &mut Scratch) {
        let all: Vec<u32> = self.mesh.one_ring(source).collect();
        self.shortest_paths_from(source, &all, false, r, vertex_region, scratch);
    }

    /// The same, leaving `source` only towards the neighbours in `first`, and with
    /// `radial`, entering no other neighbour of `source` later.
    fn shortest_paths_from(
        &self,
        source: u32,
        first: &[u32],
        radial: bool,
        r: u32,
        vertex_region: &[u32],
        scratch: &mut Scratch,
    ) {
        let mesh = self.mesh;
        let ring: Vec<u32> = mesh.one_ring(source).collect();
        scratch.reset();
        let mut heap = BinaryHeap::new();
        scratch.set(source, 0.0, NONE);
        heap.push((Reverse(OrdF64(0.0)), source));
        while let Some((Reverse(OrdF64(d)), v)) = heap.pop() {
            if d > scratch.dist(v) {
                continue;
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                // Arcs leave the node radially: its neighbours are entered only from it,
                // so that no arc takes the room at the node another one needs.
                let from_source = v == source;
                if vertex_region[w as usize] != r
                    || scratch.is_blocked(w)
                    || w == source
                    || (from_source && !first.contains(&w))
                    || (radial && !from_source && ring.contains(&w))
                {
                    continue;
                }
                let nd = d + self.edge_weight[mesh.edge(h) as usize];
                if nd < scratch.dist(w) {
                    scratch.set(w, nd, v);
                    heap.push((Reverse(OrdF64(nd)), w));
                }
            }
        }
    }

    /// A path from `from` to `to` along the edges that border thin region `r`.
    fn thin_path(&self, r: u32, from: u32, to: u32) -> Vec<u32> {
        let mesh = self.mesh;
        if from == NONE {
            return vec![to];
        }
        let borders =
            |e: u32| (0..=self.arr.strands_on_edge(e)).any(|j| self.arr.gap_region(e, j) == r);
        let mut parent = std::collections::HashMap::new();
        parent.insert(from, from);
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(v) = queue.pop_front() {
            if v == to {
                break;
            }
            for h in mesh.outgoing(v) {
                let w = mesh.head(h);
                if !parent.contains_key(&w) && borders(mesh.edge(h)) {
                    parent.insert(w, v);
                    queue.push_back(w);
                }
            }
        }
        if !parent.contains_key(&to) {
            return vec![from, to];
        }
        let mut path = vec![to];
        let mut v = to;
        while v != from {
            v = parent[&v];
            path.push(v);
        }
        path.reverse();
        path
    }

    /// Mean |corner angle − ideal| over the corners of the nodes in regions with
    /// triangles: a corner's angle is the sum of its sector's triangle angles at the node.
    fn corner_deviation(
        &self,
        comb: &Combinatorics,
        node_vertex: &[u32],
        face_patch: &[u32],
        dsu: &mut UnionFind,
    ) -> f64 {
        let mesh = self.mesh;
        let mut total = 0.0;
        let mut count = 0usize;
        for (r, node) in comb.nodes.iter().enumerate() {
            let v = node_vertex[r];
            if node.thin || v == NONE || node.valence == 0 {
                continue;
            }
            let ideal = if node.valence == 4 {
                90.0
            } else {
                360.0 / f64::from(node.valence)
            };
            let mut sectors: Vec<(u32, f64)> = Vec::new();
            for h in mesh.outgoing(v) {
                let f = mesh.face(h);
                if face_patch[f as usize] == NONE {
                    continue;
                }
                let a = mesh.halfedge_vector(h);
                let b = -mesh.halfedge_vector(mesh.prev(h));
                let angle = a.angle_between(b).to_degrees();
                let root = dsu.find(f);
                match sectors.iter_mut().find(|s| s.0 == root) {
                    Some(s) => s.1 += angle,
                    None => sectors.push((root, angle)),
                }
            }
            // Corners whose sector does not reach the node have angle 0.
            let k = node.valence as usize;
            for i in 0..k {
                let angle = sectors.get(i).map_or(0.0, |s| s.1);
                total += (angle - ideal).abs();
                count += 1;
            }
        }
        if count == 0 {
            0.0
        } else {
            total / count as f64
        }
    }
}

/// An arc half: its path from the node to the vertex before the crossing vertex, and
/// the wedge half-edge from the crossing vertex back to that vertex.
type Spoke = (Vec<u32>, u32);

/// The segments leaving and arriving at every intersection, per pass.
struct SegmentEnds {
    leave: Vec<[u32; 2]>,
    arrive: Vec<[u32; 2]>,
}

impl SegmentEnds {
    fn new(arr: &Arrangement) -> SegmentEnds {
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
        ends
    }
}

/// The sides of a region in counter-clockwise order around it (the region on the left
/// of the walk), or `None` if they do not form one cycle.
///
/// Walking a side with the region on the left (a left side forwards, a right side
/// backwards) reaches an intersection at the region's corner; the next side is the
/// other loop's segment beside that corner, going away from it.
fn region_cycle(
    arr: &Arrangement,
    ends: &SegmentEnds,
    sides: &[(u32, Side)],
) -> Option<Vec<(u32, Side)>> {
    let segments = arr.segment_list();
    let &start = sides.first()?;
    let mut cycle = vec![start];
    let mut current = start;
    for _ in 0..sides.len() {
        let seg = &segments[current.0 as usize];
        let [(x1, i1), (x2, i2)] = seg.ends?;
        let (x, i, right_i) = match current.1 {
            Side::Left => (x2, i2 as usize, false),
            Side::Right => (x1, i1 as usize, true),
        };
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

/// Reusable state of the arc searches: distances and parents (reset through the list
/// of touched vertices) and blocked vertices.
struct Scratch {
    dist: Vec<f64>,
    parent: Vec<u32>,
    touched: Vec<u32>,
    blocked: Vec<bool>,
    blocked_list: Vec<u32>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            dist: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            touched: Vec::new(),
            blocked: vec![false; n],
            blocked_list: Vec::new(),
        }
    }
    fn reset(&mut self) {
        for &v in &self.touched {
            self.dist[v as usize] = f64::INFINITY;
            self.parent[v as usize] = NONE;
        }
        self.touched.clear();
    }
    fn dist(&self, v: u32) -> f64 {
        self.dist[v as usize]
    }
    fn set(&mut self, v: u32, d: f64, parent: u32) {
        if self.dist[v as usize].is_infinite() {
            self.touched.push(v);
        }
        self.dist[v as usize] = d;
        self.parent[v as usize] = parent;
    }
    fn is_blocked(&self, v: u32) -> bool {
        self.blocked[v as usize]
    }
    fn block(&mut self, v: u32) {
        if !self.blocked[v as usize] {
            self.blocked[v as usize] = true;
            self.blocked_list.push(v);
        }
    }
    fn unblock_all(&mut self) {
        for &v in &self.blocked_list {
            self.blocked[v as usize] = false;
        }
        self.blocked_list.clear();
    }
    fn path_to(&self, v: u32) -> Vec<u32> {
        let mut path = vec![v];
        let mut v = v;
        while self.parent[v as usize] != NONE {
            v = self.parent[v as usize];
            path.push(v);
        }
        path.reverse();
        path
    }
}

/// The mean deviation (radians) of direction `d` along refined half-edge `h` from the
/// field of the input faces on its two sides.
fn edge_deviation(
    mesh: &TriMesh,
    field: &CrossField,
    face_parent: &[u32],
    h: u32,
    d: DVec3,
) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for g in std::iter::once(h).chain(mesh.twin(h)) {
        let f = face_parent[mesh.face(g) as usize];
        let normal = field.mesh().face_normal(f);
        let t = d - normal * normal.dot(d);
        if t.length_squared() > 0.0 {
            sum += field.deviation(f, t);
            n += 1.0;
        }
    }
    if n > 0.0 { sum / n } else { 0.0 }
}

/// Length-weighted mean deviation of the arcs from the field, degrees.
fn arc_field_deviation(layout: &Layout, field: &CrossField) -> f64 {
    let mesh = &layout.mesh;
    let (mut sum, mut length) = (0.0, 0.0);
    for arc in &layout.arcs {
        for w in arc.path.windows(2) {
            let Some(h) = mesh.halfedge_between(w[0], w[1]) else {
                continue;
            };
            let d = mesh.halfedge_vector(h);
            let l = d.length();
            sum += l * edge_deviation(mesh, field, &layout.face_parent, h, d);
            length += l;
        }
    }
    if length > 0.0 {
        (sum / length).to_degrees()
    } else {
        0.0
    }
}

/// The patches whose triangles, cut along the arcs (`cut` per edge), do not form a
/// disc: connected, and χ = V − E + F = 1 where a vertex counts once per fan of the
/// patch's triangles around it between cuts, and an edge twice when cut.
fn patch_disc_failures(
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
