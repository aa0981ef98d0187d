//! Surfaces of several connected components: each component is laid out on its own
//! ([`crate::facade::Pipeline::run_components`], in parallel), and [`Layouts`] holds the
//! results side by side with one report of the whole.
//!
//! A component is a surface of its own: its own field, loops, scale and quad density, as
//! if it were alone in its file. So a file of two shapes gets the two layouts the shapes
//! get apart, and its patch count is their sum. The combined numbering of patches (and of
//! loops, nodes and singularities) is the components' in order, each after the ones
//! before it, the components ordered by their first face in the input.
//!
//! The whole report follows `CONTRACT.md`: counts are sums over the components, booleans
//! hold for all of them, `scaled_jacobian_min` is the least; the means are weighted by
//! what each is a mean over (patch corners, quads, arcs, loops, feature length). The
//! per-stage times are summed over the components (they ran side by side, so the sum can
//! exceed `total`, the wall time). With one component the report is that component's,
//! unchanged, and `components` is `null`.

use std::borrow::Cow;

use crate::DVec3;
use crate::facade::{Error, Output};
use crate::mesh::TriMesh;
use crate::primal::NO_PATCH;
use crate::quadmesh::QuadMesh;
use crate::report::{
    ArrangementReport, ComponentReport, FieldReport, InputReport, LayoutFidelity, LayoutReport,
    LoopsReport, ParamsReport, QuadMeshReport, Report, Timings, UncoveredFeatureReport,
    peak_memory_bytes,
};

/// The layouts of every connected component of a surface, and the report of the whole.
#[derive(Debug)]
#[non_exhaustive]
pub struct Layouts {
    /// One per connected component, in the order of their first face in the input.
    pub parts: Vec<Part>,
    /// The report of the whole surface (see the module documentation).
    pub report: Report,
}

/// The layout of one connected component.
#[derive(Debug)]
#[non_exhaustive]
pub struct Part {
    /// Its pipeline's output, on the component as a mesh of its own.
    pub output: Output,
    /// The input's face of each of the component's faces.
    pub faces: Vec<u32>,
    /// The input's vertex of each of the component's vertices.
    pub vertices: Vec<u32>,
}

impl Part {
    /// The part of a surface of one component: the whole input, numbered as it is.
    pub(crate) fn whole(output: Output, mesh: &TriMesh) -> Part {
        Part {
            output,
            faces: (0..mesh.n_faces() as u32).collect(),
            vertices: (0..mesh.n_vertices() as u32).collect(),
        }
    }
}

impl Layouts {
    /// The layouts of `parts`, with the report of the whole surface `mesh` named `name`.
    pub(crate) fn new(name: &str, mesh: &TriMesh, parts: Vec<Part>) -> Layouts {
        let report = if parts.len() == 1 {
            parts[0].output.report.clone()
        } else {
            combined_report(name, mesh, &parts)
        };
        Layouts { parts, report }
    }

    /// Whether every component's layout passed all its checks.
    pub fn is_valid(&self) -> bool {
        self.parts.iter().all(|p| p.output.is_valid())
    }

    /// `Ok` when every component has a valid layout and, if asked for, its quad mesh;
    /// else the first component's error ([`Error::Component`] when there are several).
    pub fn check(&self) -> Result<(), Error> {
        for (index, part) in self.parts.iter().enumerate() {
            part.output
                .check()
                .map_err(|e| self.in_component(index, e))?;
        }
        Ok(())
    }

    /// `e`, of component `index`, as the error of the whole surface: itself for one
    /// component, else [`Error::Component`] naming it.
    pub(crate) fn in_component(&self, index: usize, e: Error) -> Error {
        in_component(index, self.parts.len(), self.parts[index].faces.len(), e)
    }

    /// The number of patches of each component before component `c`: its first patch's
    /// id in the combined numbering.
    pub fn patch_offset(&self, c: usize) -> usize {
        self.parts[..c]
            .iter()
            .map(|p| p.output.layout().patches.len())
            .sum()
    }

    /// All patches.
    pub fn patches(&self) -> usize {
        self.patch_offset(self.parts.len())
    }

    /// The delivered patch of every input triangle in the combined numbering, or
    /// [`NO_PATCH`] ([`Output::patch_of_input_face`] per component).
    pub fn patch_of_input_face(&self) -> Vec<u32> {
        let n = self.parts.iter().map(|p| p.faces.len()).sum();
        let mut patch = vec![NO_PATCH; n];
        for (c, part) in self.parts.iter().enumerate() {
            let offset = self.patch_offset(c) as u32;
            for (&f, p) in part.faces.iter().zip(part.output.patch_of_input_face()) {
                if let Some(slot) = patch.get_mut(f as usize) {
                    *slot = if p == NO_PATCH { NO_PATCH } else { p + offset };
                }
            }
        }
        patch
    }

    /// The singularities of every component's field: position and index in quarter
    /// turns.
    pub fn singularities(&self) -> Vec<(DVec3, i32)> {
        self.parts
            .iter()
            .flat_map(|p| p.output.singularities())
            .collect()
    }
}

/// The components' quad meshes as one ([`Layouts::quads`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct JoinedQuads {
    /// Vertex positions: the layouts' nodes first (those of each component in turn,
    /// as [`QuadMesh::nodes`] has them first), then the other vertices.
    pub positions: Vec<DVec3>,
    /// Quads, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
    /// The layout patch of each quad, in the combined numbering.
    pub quad_patch: Vec<u32>,
    /// The nodes at the start of `positions`.
    pub nodes: usize,
    /// The target edge length of each component's quads.
    pub edge_lengths: Vec<f64>,
}

impl Layouts {
    /// The components' refined surfaces ([`crate::primal::Layout::mesh`]) as one mesh,
    /// in order ([`TriMesh::disjoint_union`]; no copy for one component).
    pub fn surface(&self) -> Cow<'_, TriMesh> {
        match self.parts.as_slice() {
            [one] => Cow::Borrowed(&one.output.layout().mesh),
            parts => Cow::Owned(TriMesh::disjoint_union(
                parts.iter().map(|p| &p.output.layout().mesh),
            )),
        }
    }

    /// The delivered patch of every triangle of [`Layouts::surface`] in the combined
    /// numbering, −1 for none.
    pub fn face_patch(&self) -> Vec<i32> {
        let mut ids = Vec::new();
        for (c, part) in self.parts.iter().enumerate() {
            let d = part.output.delivered();
            let offset = self.patch_offset(c) as i32;
            ids.extend(
                (0..d.layout.mesh.n_faces())
                    .map(|f| d.patch_of(f).map_or(-1, |p| p as i32 + offset)),
            );
        }
        ids
    }

    /// Every component's delivered arcs as polylines, in order.
    pub fn arc_polylines(&self) -> Vec<Vec<DVec3>> {
        self.parts
            .iter()
            .flat_map(|p| p.output.delivered().arc_polylines().into_owned())
            .collect()
    }

    /// Every component's delivered nodes, in order.
    pub fn node_positions(&self) -> Vec<DVec3> {
        self.parts
            .iter()
            .flat_map(|p| p.output.delivered().node_positions())
            .collect()
    }

    /// The components' quad meshes as one, when every component has one (`None` else).
    pub fn quads(&self) -> Option<JoinedQuads> {
        let meshes: Vec<&QuadMesh> = self
            .parts
            .iter()
            .map(|p| p.output.quads())
            .collect::<Option<_>>()?;
        let node_count = |q: &QuadMesh| q.nodes.min(q.positions.len());
        let nodes: usize = meshes.iter().map(|q| node_count(q)).sum();
        let mut joined = JoinedQuads {
            positions: Vec::with_capacity(meshes.iter().map(|q| q.positions.len()).sum()),
            quads: Vec::new(),
            quad_patch: Vec::new(),
            nodes,
            edge_lengths: meshes.iter().map(|q| q.edge_length).collect(),
        };
        for q in &meshes {
            joined
                .positions
                .extend_from_slice(&q.positions[..node_count(q)]);
        }
        let (mut node_base, mut rest_base) = (0u32, nodes as u32);
        for (c, q) in meshes.iter().enumerate() {
            let n = node_count(q) as u32;
            joined
                .positions
                .extend_from_slice(&q.positions[n as usize..]);
            let offset = self.patch_offset(c) as u32;
            let map = |v: u32| {
                if v < n {
                    node_base + v
                } else {
                    rest_base + v - n
                }
            };
            joined
                .quads
                .extend(q.quads.iter().map(|quad| quad.map(map)));
            joined
                .quad_patch
                .extend(q.quad_patch.iter().map(|&p| p + offset));
            node_base += n;
            rest_base += q.positions.len() as u32 - n;
        }
        Some(joined)
    }
}

/// `e` of component `index` (of `faces` triangles) among `count`, as the error of the
/// whole surface.
pub(crate) fn in_component(index: usize, count: usize, faces: usize, e: Error) -> Error {
    if count == 1 {
        return e;
    }
    Error::Component {
        index,
        count,
        faces,
        source: Box::new(e),
    }
}

/// The report of the whole surface from the reports of its components.
fn combined_report(name: &str, mesh: &TriMesh, parts: &[Part]) -> Report {
    let reports: Vec<&Report> = parts.iter().map(|p| &p.output.report).collect();
    let mut report = Report::new();
    report.input = combined_input(name, mesh, &reports);
    report.params = combined_params(parts);
    report.field = all(&reports, |r| r.field.as_ref()).map(|f| FieldReport {
        singularities: f.iter().map(|f| f.singularities).sum(),
        positive: f.iter().map(|f| f.positive).sum(),
        negative: f.iter().map(|f| f.negative).sum(),
        index_sum: f.iter().map(|f| f.index_sum).sum(),
    });
    report.loops = all(&reports, |r| r.loops.as_ref()).map(|l| LoopsReport {
        count: l.iter().map(|l| l.count).sum(),
        total_cost: l.iter().map(|l| l.total_cost).sum(),
        extra_added: l.iter().map(|l| l.extra_added).sum(),
        extra_removed: l.iter().map(|l| l.extra_removed).sum(),
        mean_abs_deviation_deg: weighted(l.iter().map(|l| (l.mean_abs_deviation_deg, l.count))),
        max_abs_deviation_deg: l
            .iter()
            .map(|l| l.max_abs_deviation_deg)
            .fold(0.0, f64::max),
    });
    report.arrangement = all(&reports, |r| r.arrangement.as_ref()).map(|a| ArrangementReport {
        intersections: a.iter().map(|a| a.intersections).sum(),
        segments: a.iter().map(|a| a.segments).sum(),
        regions: a.iter().map(|a| a.regions).sum(),
        irregular_regions: a.iter().map(|a| a.irregular_regions).sum(),
        all_regions_discs: a.iter().all(|a| a.all_regions_discs),
        valence_matches_index: a.iter().all(|a| a.valence_matches_index),
        unseparated_singularity_pairs: a.iter().map(|a| a.unseparated_singularity_pairs).sum(),
    });
    report.layout = combined_layout(parts);
    report.quad_mesh = all(&reports, |r| r.quad_mesh.as_ref()).map(|q| QuadMeshReport {
        vertices: q.iter().map(|q| q.vertices).sum(),
        faces: q.iter().map(|q| q.faces).sum(),
        scaled_jacobian_min: q
            .iter()
            .map(|q| q.scaled_jacobian_min)
            .fold(f64::INFINITY, f64::min),
        scaled_jacobian_mean: weighted(q.iter().map(|q| (q.scaled_jacobian_mean, q.faces))),
        arc_field_deviation_deg_mean: weighted(
            q.iter().map(|q| (q.arc_field_deviation_deg_mean, q.faces)),
        ),
        corner_angle_deviation_deg_mean: weighted(
            q.iter()
                .map(|q| (q.corner_angle_deviation_deg_mean, q.faces)),
        ),
    });
    report.timings_s = summed_timings(&reports);
    report.peak_memory_bytes = peak_memory_bytes();
    report.components = Some(
        parts
            .iter()
            .map(|p| {
                let r = &p.output.report;
                let m = &p.output.run.layout.mesh;
                ComponentReport {
                    faces: p.faces.len(),
                    genus: r.input.as_ref().map_or_else(|| m.genus(), |i| i.genus),
                    boundary_loops: r.input.as_ref().map_or(0, |i| i.boundary_loops),
                    singularities: r.field.as_ref().map_or(0, |f| f.singularities),
                    loops: r.loops.as_ref().map_or(0, |l| l.count),
                    patches: p.output.layout().patches.len(),
                    valid: p.output.is_valid(),
                }
            })
            .collect(),
    );
    report
}

/// The `input` section of the whole surface: its own counts, with the feature curves
/// summed over the components (each traced its own), and the proxy's size summed as
/// [`InputReport::proxy_faces`] says for several components.
fn combined_input(name: &str, mesh: &TriMesh, reports: &[&Report]) -> Option<InputReport> {
    let inputs = all(reports, |r| r.input.as_ref())?;
    Some(InputReport {
        path: name.to_owned(),
        vertices: mesh.n_vertices(),
        faces: mesh.n_faces(),
        edges: mesh.n_edges(),
        genus: inputs.iter().map(|i| i.genus).sum(),
        boundary_loops: inputs.iter().map(|i| i.boundary_loops).sum(),
        euler_characteristic: mesh.euler_characteristic(),
        sharp_edges: inputs.iter().map(|i| i.sharp_edges).sum(),
        feature_curves: inputs
            .iter()
            .map(|i| i.feature_curves)
            .sum::<Option<usize>>(),
        components: reports.len(),
        // When some component ran on a proxy: the triangles the layouts were computed on,
        // the proxies' and those of the components laid out as they are.
        proxy_faces: inputs.iter().any(|i| i.proxy_faces.is_some()).then(|| {
            inputs
                .iter()
                .map(|i| i.proxy_faces.unwrap_or(i.faces))
                .sum()
        }),
    })
}

/// The `params` section: the options are the same for every component; the scale, which
/// each component chooses for itself, is that of the one with the most triangles.
fn combined_params(parts: &[Part]) -> Option<ParamsReport> {
    let largest = parts
        .iter()
        .enumerate()
        .max_by_key(|(i, p)| (p.faces.len(), std::cmp::Reverse(*i)))?;
    let mut params = largest.1.output.report.params.clone()?;
    params.optimized = parts
        .iter()
        .all(|p| p.output.report.params.as_ref().is_some_and(|q| q.optimized));
    Some(params)
}

/// The `layout` section of the whole: counts summed, corner deviations weighted by patch
/// corners, arc measures by arcs, the feature coverage by feature length, and the
/// uncovered curves of all components numbered on (`feature_N` counts the curves of the
/// components before), the longest first.
fn combined_layout(parts: &[Part]) -> Option<LayoutReport> {
    let layouts: Vec<&LayoutReport> = parts
        .iter()
        .map(|p| p.output.report.layout.as_ref())
        .collect::<Option<_>>()?;
    let arcs = |l: &LayoutReport| l.arcs;
    let corners = |l: &LayoutReport| 4 * l.patches;
    let fidelity = |get: &dyn Fn(&LayoutReport) -> Option<LayoutFidelity>| {
        let f: Vec<(LayoutFidelity, &LayoutReport)> = layouts
            .iter()
            .map(|l| get(l).map(|f| (f, *l)))
            .collect::<Option<_>>()?;
        Some(LayoutFidelity {
            arc_field_deviation_deg_mean: weighted(
                f.iter()
                    .map(|(f, l)| (f.arc_field_deviation_deg_mean, arcs(l))),
            ),
            corner_angle_deviation_deg_mean: weighted(
                f.iter()
                    .map(|(f, l)| (f.corner_angle_deviation_deg_mean, corners(l))),
            ),
            arc_turning_deg_mean: weighted(
                f.iter().map(|(f, l)| (f.arc_turning_deg_mean, arcs(l))),
            ),
        })
    };
    let delivered = fidelity(&|l| {
        Some(LayoutFidelity {
            arc_field_deviation_deg_mean: l.arc_field_deviation_deg_mean,
            corner_angle_deviation_deg_mean: l.corner_angle_deviation_deg_mean,
            arc_turning_deg_mean: l.arc_turning_deg_mean,
        })
    })
    .unwrap_or_default();
    // Feature length per component, for the coverage's weights; a component without
    // features has none (and `None` coverage), so it weighs nothing.
    let feature_length: Vec<f64> = parts
        .iter()
        .map(|p| {
            let l = p.output.layout();
            l.features.edges().map(|e| l.mesh.edge_length(e)).sum()
        })
        .collect();
    let coverage = layouts
        .iter()
        .any(|l| l.feature_coverage.is_some())
        .then(|| {
            let (mut covered, mut total) = (0.0, 0.0);
            for (l, &len) in layouts.iter().zip(&feature_length) {
                if let Some(c) = l.feature_coverage {
                    covered += c * len;
                    total += len;
                }
            }
            if total > 0.0 { covered / total } else { 1.0 }
        });
    let uncovered = layouts
        .iter()
        .any(|l| l.uncovered_features.is_some())
        .then(|| {
            let mut all = Vec::new();
            let mut curves_before = 0;
            for (l, part) in layouts.iter().zip(parts) {
                for u in l.uncovered_features.iter().flatten() {
                    all.push(renumbered(u, curves_before));
                }
                curves_before += part.output.layout().features.curves().len();
            }
            // Stable, so that equal lengths keep the components' order.
            all.sort_by(|a: &UncoveredFeatureReport, b| b.length.total_cmp(&a.length));
            all
        });
    Some(LayoutReport {
        nodes: layouts.iter().map(|l| l.nodes).sum(),
        irregular_nodes: layouts.iter().map(|l| l.irregular_nodes).sum(),
        arcs: layouts.iter().map(|l| l.arcs).sum(),
        patches: layouts.iter().map(|l| l.patches).sum(),
        all_patches_quads: layouts.iter().all(|l| l.all_patches_quads),
        euler_characteristic: layouts.iter().map(|l| l.euler_characteristic).sum(),
        valid: layouts.iter().all(|l| l.valid),
        arc_field_deviation_deg_mean: delivered.arc_field_deviation_deg_mean,
        corner_angle_deviation_deg_mean: delivered.corner_angle_deviation_deg_mean,
        arc_turning_deg_mean: delivered.arc_turning_deg_mean,
        feature_coverage: coverage,
        uncovered_features: uncovered,
        initial: fidelity(&|l| l.initial),
    })
}

/// `u` with its curve numbered after `curves_before` curves of other components.
fn renumbered(u: &UncoveredFeatureReport, curves_before: usize) -> UncoveredFeatureReport {
    let index = u
        .name
        .strip_prefix("feature_")
        .and_then(|n| n.parse::<usize>().ok());
    UncoveredFeatureReport {
        name: index.map_or_else(
            || u.name.clone(),
            |i| format!("feature_{}", i + curves_before),
        ),
        ..u.clone()
    }
}

/// Per stage, the sum of the components' seconds (`None` when no component ran it);
/// `total` is the longest component's, to be replaced by the caller's wall time.
fn summed_timings(reports: &[&Report]) -> Timings {
    let sum = |get: fn(&Timings) -> Option<f64>| -> Option<f64> {
        reports
            .iter()
            .filter_map(|r| get(&r.timings_s))
            .fold(None, |acc, t| Some(acc.unwrap_or(0.0) + t))
    };
    Timings {
        load: sum(|t| t.load),
        field: sum(|t| t.field),
        covering: sum(|t| t.covering),
        loops: sum(|t| t.loops),
        arrangement: sum(|t| t.arrangement),
        primal: sum(|t| t.primal),
        quad_mesh: sum(|t| t.quad_mesh),
        total: reports
            .iter()
            .filter_map(|r| r.timings_s.total)
            .reduce(f64::max),
    }
}

/// The sections `get` of every report, or `None` when one lacks it.
fn all<'a, T>(
    reports: &[&'a Report],
    get: impl Fn(&'a Report) -> Option<&'a T>,
) -> Option<Vec<&'a T>> {
    reports.iter().map(|r| get(r)).collect()
}

/// The mean of means, each weighted by the count it is a mean over (0 for no weight).
fn weighted(means: impl Iterator<Item = (f64, usize)>) -> f64 {
    let (mut sum, mut weight) = (0.0, 0.0);
    for (mean, count) in means {
        sum += mean * count as f64;
        weight += count as f64;
    }
    if weight > 0.0 { sum / weight } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_means() {
        assert_eq!(weighted([(1.0, 1), (4.0, 3)].into_iter()), 3.25);
        assert_eq!(weighted([(5.0, 0)].into_iter()), 0.0);
        assert_eq!(weighted(std::iter::empty()), 0.0);
    }

    #[test]
    fn uncovered_curves_are_renumbered() {
        let u = UncoveredFeatureReport {
            name: "feature_3".into(),
            length: 1.0,
            curve_length: 2.0,
            cause: crate::primal::UncoveredCause::NotAtNode,
            from: [0.0; 3],
            to: [1.0; 3],
        };
        assert_eq!(renumbered(&u, 10).name, "feature_13");
        assert_eq!(renumbered(&u, 0), u);
    }
}
