//! The `report.json` of `CONTRACT.md`: the numbers of each stage, computed from the
//! stages' outputs.
//!
//! Every section is `None` (JSON `null`) until its stage has run, and every key of the
//! contract is always present, so scripts can rely on the shape of the file.

use serde::Serialize;

use crate::field::CrossField;
use crate::mesh::TriMesh;
use crate::primal::{Layout, UncoveredCause};
use glam::DVec3;

/// The report format version (`"version"` in the JSON).
pub const REPORT_VERSION: u32 = 2;

/// The dihedral angle, in degrees, above which `info` counts an edge as sharp.
pub const INFO_SHARP_ANGLE_DEG: f64 = 60.0;

/// One row of the paper's table (section 7): the counts of its result on one model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperModel {
    /// The model's name, in lower case (the shared meshes' file stems).
    pub name: &'static str,
    /// Cross-field singularities.
    pub singularities: usize,
    /// Dual loops.
    pub loops: usize,
    /// Layout nodes.
    pub nodes: usize,
    /// Layout patches.
    pub patches: usize,
}

/// The paper's table (section 7), the yardstick of the examples and the heavy tests.
pub const PAPER_TABLE: [PaperModel; 10] = {
    const fn row(
        name: &'static str,
        singularities: usize,
        loops: usize,
        nodes: usize,
        patches: usize,
    ) -> PaperModel {
        PaperModel {
            name,
            singularities,
            loops,
            nodes,
            patches,
        }
    }
    [
        row("tetrathing", 24, 18, 80, 84),
        row("fertility", 48, 24, 92, 98),
        row("block", 48, 20, 72, 76),
        row("3holes", 16, 12, 16, 20),
        row("elk", 52, 22, 86, 86),
        row("joint", 24, 16, 77, 79),
        row("guy", 40, 18, 170, 168),
        row("rockerarm", 30, 15, 115, 115),
        row("botijo", 72, 36, 213, 221),
        row("lever", 83, 36, 269, 275),
    ]
};

/// The paper's row for model `name` (case-insensitive), if its table has the model.
pub fn paper_model(name: &str) -> Option<&'static PaperModel> {
    PAPER_TABLE
        .iter()
        .find(|m| m.name.eq_ignore_ascii_case(name))
}

/// The whole report. Field names and nesting follow `CONTRACT.md` exactly.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Report {
    /// Always [`REPORT_VERSION`].
    pub version: u32,
    /// The input surface.
    pub input: Option<InputReport>,
    /// The parameters used.
    pub params: Option<ParamsReport>,
    /// The cross field.
    pub field: Option<FieldReport>,
    /// The dual loops.
    pub loops: Option<LoopsReport>,
    /// The loop arrangement.
    pub arrangement: Option<ArrangementReport>,
    /// The primal quad layout.
    pub layout: Option<LayoutReport>,
    /// The quad mesh refined from the layout.
    pub quad_mesh: Option<QuadMeshReport>,
    /// Wall-clock seconds per stage.
    pub timings_s: Timings,
    /// Peak resident memory of the process, if the platform tells.
    pub peak_memory_bytes: Option<u64>,
    /// Per connected component, its main counts; `None` for one component (see
    /// [`crate::components`]).
    pub components: Option<Vec<ComponentReport>>,
}

/// One entry of the `components` array.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ComponentReport {
    /// Triangles of the component.
    pub faces: usize,
    /// Its genus.
    pub genus: i64,
    /// Its boundary loops.
    pub boundary_loops: usize,
    /// Singularities of its field.
    pub singularities: usize,
    /// Its dual loops.
    pub loops: usize,
    /// Its layout's patches.
    pub patches: usize,
    /// Whether its layout is valid.
    pub valid: bool,
}

impl Report {
    /// An empty report: every section `null`.
    pub fn new() -> Self {
        Report {
            version: REPORT_VERSION,
            ..Report::default()
        }
    }
}

/// The `input` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct InputReport {
    /// The file read, or the name of the built-in surface.
    pub path: String,
    /// Vertex count after repair.
    pub vertices: usize,
    /// Triangle count after repair.
    pub faces: usize,
    /// Edge count.
    pub edges: usize,
    /// Genus, summed over components.
    pub genus: i64,
    /// Number of boundary loops.
    pub boundary_loops: usize,
    /// V − E + F.
    pub euler_characteristic: i64,
    /// Edges with a dihedral angle above the feature angle (60° when features are off).
    pub sharp_edges: usize,
    /// Feature curves traced from the sharp edges; `None` until features are computed.
    pub feature_curves: Option<usize>,
    /// Connected components.
    pub components: usize,
    /// Triangles of the working proxy the layout was computed on
    /// ([`crate::proxy`]); `None` when it was computed on the input itself. With several
    /// components, the sum over them of the triangles each was laid out on (its proxy's,
    /// or its own when it had none), when at least one had a proxy.
    pub proxy_faces: Option<usize>,
}

impl InputReport {
    /// The input section for a mesh, counting sharp edges above `sharp_angle_deg`.
    pub fn from_mesh(path: &str, mesh: &TriMesh, sharp_angle_deg: f64) -> Self {
        InputReport {
            path: path.to_owned(),
            vertices: mesh.n_vertices(),
            faces: mesh.n_faces(),
            edges: mesh.n_edges(),
            genus: mesh.genus(),
            boundary_loops: mesh.boundary_loops().len(),
            euler_characteristic: mesh.euler_characteristic(),
            sharp_edges: mesh.sharp_edges(sharp_angle_deg).len(),
            feature_curves: None,
            components: mesh.components().count,
            proxy_faces: None,
        }
    }
}

/// The `params` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ParamsReport {
    /// The anisotropy α of c_α.
    pub alpha: f64,
    /// The k of the k-ring propagation graph.
    pub k_ring: u32,
    /// The feature angle in degrees, `None` with features off.
    pub feature_angle_deg: Option<f64>,
    /// The scale the field resolved, in model units (also when chosen by default).
    pub scale: f64,
    /// The patch count asked for with `--patches`, `None` without it.
    pub target_patches: Option<usize>,
    /// Whether the delivered layout is the optimized one (paper 5.4); with several
    /// components, whether every component's is.
    pub optimized: bool,
}

/// The `field` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct FieldReport {
    /// Number of singular vertices.
    pub singularities: usize,
    /// Singularities of positive index.
    pub positive: usize,
    /// Singularities of negative index.
    pub negative: usize,
    /// Sum of all indices (equals the Euler characteristic).
    pub index_sum: f64,
}

impl FieldReport {
    /// The field section for a computed cross field.
    pub fn from_field(field: &CrossField) -> Self {
        let singularities = field.singularities();
        let positive = singularities
            .iter()
            .filter(|s| s.index_quarters > 0)
            .count();
        FieldReport {
            singularities: singularities.len(),
            positive,
            negative: singularities.len() - positive,
            index_sum: field.index_sum(),
        }
    }
}

/// The `loops` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LoopsReport {
    /// Number of loops.
    pub count: usize,
    /// Sum of the loops' c_α.
    pub total_cost: f64,
    /// Extra loops added for alignment.
    pub extra_added: usize,
    /// Extra loops removed again.
    pub extra_removed: usize,
    /// Length-weighted mean angle to the field, degrees.
    pub mean_abs_deviation_deg: f64,
    /// Largest angle to the field, degrees.
    pub max_abs_deviation_deg: f64,
}

/// The `arrangement` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ArrangementReport {
    /// Loop intersections.
    pub intersections: usize,
    /// Loop segments between intersections.
    pub segments: usize,
    /// Regions of the arrangement.
    pub regions: usize,
    /// Regions whose valence is not 4.
    pub irregular_regions: usize,
    /// Whether every region is a disc.
    pub all_regions_discs: bool,
    /// Whether Theorem 4.1 holds on every disc region.
    pub valence_matches_index: bool,
    /// Pairs of singularities that share a region.
    pub unseparated_singularity_pairs: usize,
}

/// The `layout` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LayoutReport {
    /// Layout nodes.
    pub nodes: usize,
    /// Nodes of valence other than 4.
    pub irregular_nodes: usize,
    /// Layout arcs.
    pub arcs: usize,
    /// Patches.
    pub patches: usize,
    /// Whether every patch has four sides.
    pub all_patches_quads: bool,
    /// V − E + F of the layout.
    pub euler_characteristic: i64,
    /// See `CONTRACT.md`.
    pub valid: bool,
    /// Length-weighted mean angle between arcs and the field, degrees.
    pub arc_field_deviation_deg_mean: f64,
    /// Mean deviation of patch corner angles from their ideal, degrees.
    pub corner_angle_deviation_deg_mean: f64,
    /// Mean turning angle, in degrees, at the interior vertices of the arcs' polylines
    /// as written to `layout.obj`.
    pub arc_turning_deg_mean: f64,
    /// Fraction of sharp-feature length on arcs; `None` with features off.
    pub feature_coverage: Option<f64>,
    /// The feature curves with length on no arc, the longest uncovered length first;
    /// `None` with features off, empty when every feature lies on arcs.
    pub uncovered_features: Option<Vec<UncoveredFeatureReport>>,
    /// The fidelity measures of the initial embedding (the delivered one while the
    /// layout is not optimized).
    pub initial: Option<LayoutFidelity>,
}

/// One feature curve not (or not wholly) on arcs, in `layout.uncovered_features`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UncoveredFeatureReport {
    /// `feature_N`, N its index among the feature curves.
    pub name: String,
    /// Its length on no arc, in model units.
    pub length: f64,
    /// Its whole length.
    pub curve_length: f64,
    /// Why most of that length is on no arc: `along_loop`, `not_at_node`, `dead_end` or
    /// `arc_elsewhere` ([`crate::primal::UncoveredCause`]).
    pub cause: UncoveredCause,
    /// Its first vertex's position.
    pub from: [f64; 3],
    /// Its last vertex's position (the first again for a closed curve).
    pub to: [f64; 3],
}

impl UncoveredFeatureReport {
    /// `layout.uncovered_features` of `layout` (from
    /// [`Layout::feature_coverage_detail`]): `None` without features.
    pub fn of(layout: &Layout) -> Option<Vec<UncoveredFeatureReport>> {
        if layout.features.is_empty() {
            return None;
        }
        let m = &layout.mesh;
        let curves = layout.features.curves();
        let position = |v: u32| m.position(v).to_array();
        let detail = layout.feature_coverage_detail();
        let report = detail
            .by_curve()
            .into_iter()
            .filter_map(|u| {
                let curve = curves.get(u.curve as usize)?;
                let (&first, &last) = (curve.vertices.first()?, curve.vertices.last()?);
                Some(UncoveredFeatureReport {
                    name: format!("feature_{}", u.curve),
                    length: u.length,
                    curve_length: curve
                        .segments()
                        .map(|(a, b)| m.position(a).distance(m.position(b)))
                        .sum(),
                    cause: u.cause,
                    from: position(first),
                    to: position(if curve.closed { first } else { last }),
                })
            })
            .collect();
        Some(report)
    }
}

/// The fidelity measures of one embedding of the layout (`layout.initial`, and those
/// of the optimized layout, [`crate::optimize::OptimizedLayout::fidelity`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LayoutFidelity {
    /// See [`LayoutReport::arc_field_deviation_deg_mean`].
    pub arc_field_deviation_deg_mean: f64,
    /// See [`LayoutReport::corner_angle_deviation_deg_mean`].
    pub corner_angle_deviation_deg_mean: f64,
    /// See [`LayoutReport::arc_turning_deg_mean`].
    pub arc_turning_deg_mean: f64,
}

/// The mean turning angle, in degrees, at the interior vertices of `polylines` (0 when
/// none has an interior vertex). Repeated points turn by nothing and are skipped.
pub fn turning_deg_mean<'a>(polylines: impl IntoIterator<Item = &'a [DVec3]>) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for line in polylines {
        let segments: Vec<DVec3> = line
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| d.length_squared() > 0.0)
            .collect();
        for w in segments.windows(2) {
            sum += w[0].angle_between(w[1]).to_degrees();
            count += 1;
        }
    }
    if count == 0 { 0.0 } else { sum / count as f64 }
}

/// The `quad_mesh` section.
#[derive(Debug, Clone, Default, Serialize)]
pub struct QuadMeshReport {
    /// Quad mesh vertices.
    pub vertices: usize,
    /// Quads.
    pub faces: usize,
    /// Smallest scaled Jacobian over all quad corners.
    pub scaled_jacobian_min: f64,
    /// Mean scaled Jacobian.
    pub scaled_jacobian_mean: f64,
    /// The layout's arc-field deviation measured on the relaxed quad mesh (its edges
    /// along layout arcs), degrees.
    pub arc_field_deviation_deg_mean: f64,
    /// The layout's corner-angle deviation measured on the relaxed quad mesh (its
    /// corners at layout nodes), degrees.
    pub corner_angle_deviation_deg_mean: f64,
}

/// The `timings_s` section: seconds per stage, `None` for stages not run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    /// Reading and validating the input.
    pub load: Option<f64>,
    /// Curvature and cross field.
    pub field: Option<f64>,
    /// Branched coverings.
    pub covering: Option<f64>,
    /// Loop construction and selection.
    pub loops: Option<f64>,
    /// Loop arrangement.
    pub arrangement: Option<f64>,
    /// Primalization.
    pub primal: Option<f64>,
    /// Quad mesh extraction.
    pub quad_mesh: Option<f64>,
    /// The whole run.
    pub total: Option<f64>,
}

/// The peak resident set size of this process in bytes (Linux: `VmHWM`), if known.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turning_of_straight_bent_and_repeated_points() {
        let straight = [DVec3::ZERO, DVec3::X, 2.0 * DVec3::X];
        assert_eq!(turning_deg_mean([&straight[..]]), 0.0);
        // A right angle, a repeated point (no turn of its own) and a straight stretch.
        let bent = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::X,
            DVec3::X + DVec3::Y,
            DVec3::X + 2.0 * DVec3::Y,
        ];
        let t = turning_deg_mean([&bent[..]]);
        assert!((t - 45.0).abs() < 1e-9, "{t}");
        let both = turning_deg_mean([&straight[..], &bent[..]]);
        assert!((both - 30.0).abs() < 1e-9, "{both}");
        assert_eq!(turning_deg_mean(std::iter::empty::<&[DVec3]>()), 0.0);
    }

    #[test]
    fn empty_report_has_every_contract_key() {
        let json = serde_json::to_value(Report::new()).unwrap();
        for key in [
            "version",
            "input",
            "params",
            "field",
            "loops",
            "arrangement",
            "layout",
            "quad_mesh",
            "timings_s",
            "peak_memory_bytes",
        ] {
            assert!(json.get(key).is_some(), "missing key {key}");
        }
        assert_eq!(json["version"], 2);
        assert!(json.get("components").is_some());
        for key in [
            "load",
            "field",
            "covering",
            "loops",
            "arrangement",
            "primal",
            "quad_mesh",
            "total",
        ] {
            assert!(json["timings_s"].get(key).is_some(), "missing timing {key}");
        }
    }
}
