//! The quad layout Q (paper sections 4.6 and 5.3): the primal of the loop arrangement,
//! embedded on the surface.
//!
//! Combinatorics come from the arrangement alone: one node per region, one arc per loop
//! segment (joining the nodes of the regions on its two sides), one patch per loop
//! intersection (bounded by the arcs of the four segments that meet there). Arcs are
//! numbered as the segments, the paths' end segments after the others.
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
//! On a surface with boundary the arrangement also holds dual paths
//! ([`crate::propagate::BoundaryPath`], numbered after the loops), carried onto the
//! refined surface like the loops but open. A region touching the boundary in one
//! interval (a half-disc) has its node on that interval: at its boundary corner (a
//! singularity on a boundary vertex) if it holds one, else at the interval's vertex in
//! the middle by length, never at a path end (refining gives every interval a vertex
//! of its own). Its sides run from the end segment leaving the interval, through its
//! intersections, to the one that reaches it again. Arcs of the segments between two
//! intersections are traced as above, through the region's vertices off the boundary,
//! so that an arc from a boundary node goes into its region and meets the boundary only
//! there. The arc of an end segment runs along the boundary, over exactly the boundary
//! edges from the node on one side of the path end, across it, to the node on the other
//! (round a whole boundary loop where one path end is all it has, as on an annulus).
//! Such arcs cut nothing (no triangle lies beyond them), so the sectors are found as
//! on a closed surface, and the checks are the same: one patch per triangle, discs,
//! V − E + F = χ.
//!
//! Along feature curves (paper section 6) the arcs are not plain geodesics: a feature
//! edge costs a fraction of its length ([`LayoutOptions::feature_weight`]), a regular
//! node sits on a feature of its region (at a corner of the curve network if it holds
//! one), and an arc crosses its loop segment where a feature does if that is not much
//! dearer than elsewhere, so an arc whose corridor holds a feature runs exactly on it.
//!
//! Submodules:
//! * `refine`: the refined surface, the loops and paths on it, touching passes parted;
//! * `combinatorics`: nodes, arcs and patches from the arrangement, a region's sides in order;
//! * `embed`: the embedding driver: nodes, arcs, sectors, the patch of every triangle;
//! * `nodes`: where every node sits;
//! * `boundary`: half-disc nodes on their interval, the arcs along the boundary;
//! * `crossing`: where every arc crosses its loop segment;
//! * `arcs`: the arcs of a region, by three strategies (one by one, min-cost flow, one tree);
//! * `search`: field-weighted shortest paths in a region, with their reusable scratch;
//! * `coverage`: which feature length lies on arcs, and why the rest does not;
//! * `deviation`: the arcs' deviation from the field, the corners' from right angles;
//! * `checks`: [`LayoutProblem`], and the check that needs the layout's geometry.

mod arcs;
mod boundary;
mod checks;
mod combinatorics;
mod coverage;
mod crossing;
mod deviation;
mod embed;
mod nodes;
mod refine;
mod search;

use thiserror::Error;

use crate::DVec3;
use crate::arrange::{ArrangeError, Arrangement};
use crate::features::{FeatureError, Features};
use crate::field::CrossField;
use crate::mesh::{MeshError, TriMesh};
use crate::propagate::{BoundaryPath, Loop};

pub use checks::{LayoutProblem, LayoutWarning};
pub use coverage::{FeatureCoverage, UncoveredCause, UncoveredCurve, UncoveredFeature};

use checks::patch_disc_failures;
use combinatorics::Combinatorics;
use deviation::arc_field_deviation;
use embed::Embedder;
use refine::{Refined, part_touching_passes};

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
    /// An arc crosses its loop segment where a feature crosses it (a vertex reached
    /// over feature edges from both sides) while that costs at most this many times
    /// the segment's cheapest crossing, so that the arc goes on along the feature.
    /// `1.0` takes the feature's crossing only when it is the cheapest. Default: `1.5`.
    pub feature_crossing_slack: f64,
    /// A singular node sits at its singularity only where that is at least this
    /// fraction of its region's greatest distance from the loops away from them;
    /// otherwise at the vertex of the region nearest the singularity (along the arcs'
    /// field-weighted paths) that is. `0` keeps every singular node at its singularity,
    /// as the paper does; values are clamped to `[0, 1]`. Default: `0.5`.
    ///
    /// Why: the greedy separates a singularity with loops that pass close by, so it often
    /// lies a ring or two from one side of its region. The arcs to the far side then run
    /// side by side over the region's length and the patches between them are slivers,
    /// which the quad mesh folds in. The quad mesh's relaxation moves irregular nodes
    /// anyway; this is where they start.
    pub singular_node_clearance: f64,
    /// Where the node of a region that holds several singularities starts (the greedy
    /// left them together, and the node stands for none of them in particular).
    /// Default: [`CrowdedNode::Last`].
    pub crowded_node: CrowdedNode,
}

/// Where the node of a region holding several singularities starts
/// ([`LayoutOptions::crowded_node`]). Which one suits the quad mesh best (fewest
/// inverted corners) varies from surface to surface and with the quads' edge length,
/// and not in any way we could predict, so it is a choice.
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
            feature_crossing_slack: 1.5,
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
    /// Where it sits: a vertex of [`Layout::mesh`] (always one; where its region had no
    /// place for it, a vertex of the region's border, and the layout has a
    /// [`LayoutProblem::NoNodeVertex`]); a boundary vertex for a half-disc's node.
    pub vertex: u32,
    /// Its valence: the region's number of corners (its patches; a node on the
    /// boundary has one arc more).
    pub valence: u32,
    /// The singularity it stands for (an index into the field's list), if any: its
    /// region's first, where the region holds several.
    pub singularity: Option<u32>,
    /// Whether its region holds no triangle (a thin region between parallel loops):
    /// its arcs then run along the loops.
    pub thin: bool,
}

/// An arc of the layout: the primal edge crossing one loop segment, or running along
/// the boundary across a path's end segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Arc {
    /// The loop (or path, numbered after the loops) whose segment it crosses.
    pub loop_id: u32,
    /// The nodes at its ends: the regions left and right of the segment.
    pub nodes: [u32; 2],
    /// Its path on [`Layout::mesh`], a vertex list from `nodes[0]` to `nodes[1]`; for
    /// an end segment's arc, boundary vertices along the boundary.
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
    /// What failed.
    pub problems: Vec<LayoutProblem>,
    /// What is imperfect without making the layout invalid.
    pub warnings: Vec<LayoutWarning>,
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
    /// Arcs, one per loop segment ([`Arrangement::segment_list`]'s order), then one
    /// per path end segment ([`Arrangement::end_segments`]'s).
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

/// The half-edge of an arc's step from `a` to `b`, or of the step back where there is
/// none that way (an arc along the boundary walking against it).
fn step_halfedge(mesh: &TriMesh, a: u32, b: u32) -> Option<u32> {
    mesh.halfedge_between(a, b)
        .or_else(|| mesh.halfedge_between(b, a))
}

/// [`Layout::face_patch`] of a triangle in no patch.
pub const NO_PATCH: u32 = u32::MAX;

impl Layout {
    /// Irregular nodes: inside, of valence other than 4; on the boundary, with other
    /// than 2 patches (a flat boundary's; a corner counts as irregular).
    pub fn irregular_nodes(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| n.valence != self.regular_valence(n))
            .count()
    }

    /// The valence (patches around) of a regular node where `node` sits: 4 inside, 2
    /// on the boundary.
    pub fn regular_valence(&self, node: &Node) -> u32 {
        if self.mesh.is_boundary_vertex(node.vertex) {
            2
        } else {
            4
        }
    }

    /// The fraction of the feature curves' length that lies on arcs, or `None` when
    /// there are no feature curves.
    pub fn feature_coverage(&self) -> Option<f64> {
        if self.features.is_empty() {
            return None;
        }
        let on_arc = self.arc_edges();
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

    /// Per edge of [`Layout::mesh`], whether an arc runs along it.
    pub(crate) fn arc_edges(&self) -> Vec<bool> {
        let mut on_arc = vec![false; self.mesh.n_edges()];
        for arc in &self.arcs {
            for w in arc.path.windows(2) {
                if let Some(h) = step_halfedge(&self.mesh, w[0], w[1]) {
                    on_arc[self.mesh.edge(h) as usize] = true;
                }
            }
        }
        on_arc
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

/// Builds the layout dual to `loops` (closed, M2-simple) and the dual `paths` (open,
/// from boundary to boundary, on a surface with boundary; numbered after the loops) on
/// the surface of `field`: every region a disc, or a half-disc whose node lies on its
/// boundary interval. Problems that leave a layout invalid are recorded in
/// [`Layout::checks`]; errors are reserved for curves that form no arrangement.
pub fn build_layout(
    field: &CrossField,
    loops: &[Loop],
    paths: &[BoundaryPath],
    options: &LayoutOptions,
) -> Result<Layout, LayoutError> {
    let mut layout = layout_at(field, loops, paths, options, options.refinements.max(1))?;
    let mut level = options.refinements.max(1);
    // A finer surface gives narrow regions room for their arcs; it cannot mend the
    // combinatorics (the same loops make the same arrangement at every level).
    while !layout.checks.valid
        && layout.checks.dual_consistent
        && layout.checks.all_patches_quads
        && level < options.max_refinements
    {
        level += 1;
        layout = layout_at(field, loops, paths, options, level)?;
    }
    Ok(layout)
}

/// The loops and paths carried onto the surface refined `levels` times, touching loop
/// passes parted: the refined surface and the curves on it, loops first.
fn refine_curves(
    input: &TriMesh,
    loops: &[Loop],
    paths: &[BoundaryPath],
    levels: u32,
) -> Result<(Refined, Vec<Vec<u32>>), LayoutError> {
    let mut refined = Refined::new(input)?;
    let n_closed = loops.len();
    let closed = loops.iter().map(|l| (l.vertices.as_slice(), true));
    let open = paths.iter().map(|p| (p.vertices.as_slice(), false));
    let mut curves: Vec<Vec<u32>> = closed
        .chain(open)
        .map(|(c, closed)| refined.curve(input, c, closed))
        .collect();
    part_touching_passes(&refined.mesh, refined.n_old, n_closed, &mut curves);
    for _ in 1..levels {
        let finer = Refined::new(&refined.mesh)?;
        curves = curves
            .iter()
            .enumerate()
            .map(|(c, p)| finer.curve(&refined.mesh, p, c < n_closed))
            .collect();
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
    Ok((refined, curves))
}

/// The layout on the surface refined `levels` times.
fn layout_at(
    field: &CrossField,
    loops: &[Loop],
    boundary_paths: &[BoundaryPath],
    options: &LayoutOptions,
    levels: u32,
) -> Result<Layout, LayoutError> {
    let input = field.mesh();
    let (refined, paths) = refine_curves(input, loops, boundary_paths, levels)?;
    let n_closed = loops.len();
    let refs: Vec<&[u32]> = paths.iter().map(Vec::as_slice).collect();
    let (closed, open) = refs.split_at(n_closed);
    let arrangement = Arrangement::from_curves(&refined.mesh, field.singularities(), closed, open)?;
    let mut problems = Vec::new();
    let mut early_warnings = Vec::new();
    // Refining (and parting touching passes) must not change the arrangement.
    let original: Vec<&[u32]> = loops.iter().map(|l| l.vertices.as_slice()).collect();
    let original_paths: Vec<&[u32]> = boundary_paths
        .iter()
        .map(|p| p.vertices.as_slice())
        .collect();
    let unrefined =
        Arrangement::from_curves(input, field.singularities(), &original, &original_paths)?;
    let same = unrefined.regions().len() == arrangement.regions().len()
        && unrefined.intersections() == arrangement.intersections()
        && unrefined.end_segments().len() == arrangement.end_segments().len();
    if !same {
        problems.push(LayoutProblem::RefinementChangedArrangement {
            regions: arrangement.regions().len(),
            intersections: arrangement.intersections(),
            loop_regions: unrefined.regions().len(),
            loop_intersections: unrefined.intersections(),
        });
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
        problems.push(LayoutProblem::FacesInNoPatch {
            triangles: unassigned,
        });
    }
    for (f, &p) in embedding.face_patch.iter().enumerate() {
        if p != NO_PATCH {
            patches[p as usize].faces += 1;
            patches[p as usize].area += mesh.face_area(f as u32);
        }
    }
    let not_discs = patch_disc_failures(mesh, &embedding.face_patch, patches.len(), &embedding.cut);
    if !not_discs.is_empty() {
        problems.push(LayoutProblem::PatchesNotDiscs {
            patches: not_discs.len(),
            first: not_discs[0],
        });
    }
    let euler = nodes.len() as i64 - arcs.len() as i64 + patches.len() as i64;
    if euler != input.euler_characteristic() {
        problems.push(LayoutProblem::EulerMismatch {
            layout: euler,
            surface: input.euler_characteristic(),
        });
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
