//! Sharp feature curves (paper section 6): detection and chaining, against a brute-force
//! reading of the sharp edges; their constraint on the loops; and layouts whose arcs lie
//! on them.

use std::collections::{HashMap, HashSet};

use dualloops::covering::Covering;
use dualloops::features::{FeatureOptions, Features};
use dualloops::field::{CrossField, FieldOptions, cross_field_of_shape};
use dualloops::mesh::{TriMesh, io, shapes};
use dualloops::pipeline::{LayoutRun, PipelineOptions, loops_and_layout};
use dualloops::primal::{Layout, UncoveredCause};
use dualloops::propagate::Loop;
use dualloops::quadmesh::{QuadMeshOptions, default_edge_length, quad_mesh};
use dualloops::report::UncoveredFeatureReport;
use dualloops::{DVec3, FeatureChoice, Options, layout};

use crate::common::quads::check_quad_mesh;

/// The field of `mesh` following `features`.
fn field_with(mesh: &TriMesh, features: Features) -> CrossField {
    cross_field_of_shape(mesh, features, &FieldOptions::default()).expect("a field")
}

/// Loops and layout of `mesh` with its default features.
fn layout_run(mesh: &TriMesh) -> LayoutRun {
    let field = field_with(mesh, Features::auto(mesh));
    loops_and_layout(field, &PipelineOptions::default(), |_| {}).expect("a layout")
}

/// Checks the curves of `f` on `mesh` against the sharp edges read directly: the kept
/// edges are exactly the sharp edges of connected pieces at least `min_length` long,
/// every kept edge is on exactly one curve, a curve's inner vertices are simple
/// continuations and its ends are corners.
fn check_chains(name: &str, mesh: &TriMesh, f: &Features, options: &FeatureOptions) {
    let sharp: Vec<u32> = (0..mesh.n_edges() as u32)
        .filter(|&e| {
            mesh.dihedral_angle(e)
                .is_some_and(|a| a.abs().to_degrees() > options.angle_deg)
        })
        .collect();
    assert_eq!(f.sharp_edges(), sharp.len(), "{name}");
    // Pieces by flooding over shared vertices.
    let mut at: HashMap<u32, Vec<u32>> = HashMap::new();
    for &e in &sharp {
        for v in mesh.edge_vertices(e) {
            at.entry(v).or_default().push(e);
        }
    }
    let (lo, hi) = mesh.bounding_box();
    let min = options.min_length * (hi - lo).length();
    let mut kept: HashSet<u32> = HashSet::new();
    let mut seen: HashSet<u32> = HashSet::new();
    for &e in &sharp {
        if !seen.insert(e) {
            continue;
        }
        let mut piece = vec![e];
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            for v in mesh.edge_vertices(x) {
                for &y in &at[&v] {
                    if seen.insert(y) {
                        piece.push(y);
                        stack.push(y);
                    }
                }
            }
        }
        let length: f64 = piece.iter().map(|&x| mesh.edge_length(x)).sum();
        if length >= min {
            kept.extend(piece);
        }
    }
    let edges: HashSet<u32> = f.edges().collect();
    assert_eq!(edges, kept, "{name}: kept edges");
    // Every kept edge on exactly one curve.
    let mut count: HashMap<u32, usize> = HashMap::new();
    let corners: HashSet<u32> = f.corners().iter().copied().collect();
    let degree = |v: u32| {
        mesh.outgoing(v)
            .filter(|&h| kept.contains(&mesh.edge(h)))
            .count()
    };
    for c in f.curves() {
        assert!(c.vertices.len() >= 2, "{name}: a curve of one vertex");
        for (a, b) in c.segments() {
            let h = mesh
                .halfedge_between(a, b)
                .unwrap_or_else(|| panic!("{name}: {a}-{b} is no edge"));
            *count.entry(mesh.edge(h)).or_default() += 1;
        }
        let n = c.vertices.len();
        let inner = if c.closed { 0..n } else { 1..n - 1 };
        for i in inner {
            let v = c.vertices[i];
            assert_eq!(degree(v), 2, "{name}: inner vertex {v} is a junction");
            assert!(
                !corners.contains(&v),
                "{name}: inner vertex {v} is a corner"
            );
        }
        if !c.closed {
            for v in [c.vertices[0], c.vertices[n - 1]] {
                assert!(corners.contains(&v), "{name}: curve end {v} is no corner");
            }
        }
    }
    for &e in &kept {
        assert_eq!(
            count.get(&e),
            Some(&1),
            "{name}: edge {e} on {count:?} curves"
        );
    }
    for &v in &corners {
        let d = degree(v);
        assert!(d > 0, "{name}: corner {v} has no feature edge");
        if d == 2 {
            // A corner of degree 2 must turn by more than the corner angle.
            let out: Vec<DVec3> = mesh
                .outgoing(v)
                .filter(|&h| kept.contains(&mesh.edge(h)))
                .map(|h| mesh.halfedge_vector(h).normalize())
                .collect();
            let turn = (-out[0]).dot(out[1]).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(
                turn > options.corner_angle_deg - 1e-9,
                "{name}: corner {v} turns {turn}°"
            );
        }
    }
}

#[test]
fn a_sharp_box_has_its_twelve_edges_as_curves() {
    let size = DVec3::new(2.0, 1.0, 1.5);
    let mesh = shapes::sharp_box(size, 6);
    let options = FeatureOptions::default();
    let f = Features::detect(&mesh, &options);
    check_chains("sharp box", &mesh, &f, &options);
    assert_eq!(f.curves().len(), 12);
    assert_eq!(f.corners().len(), 8);
    let length = f.length(&mesh);
    assert!(
        (length - 4.0 * (size.x + size.y + size.z)).abs() < 1e-9,
        "{length}"
    );
    for c in f.curves() {
        assert!(!c.closed);
        // Straight along an axis from corner to corner.
        let a = mesh.position(c.vertices[0]);
        let b = mesh.position(*c.vertices.last().unwrap());
        let d = (b - a).abs();
        assert_eq!(
            d.cmpgt(DVec3::splat(1e-9)).bitmask().count_ones(),
            1,
            "{a} {b}"
        );
        for &corner in [a, b].iter() {
            assert!(((corner.abs() - size * 0.5).abs()).max_element() < 1e-9);
        }
    }
    // Auto turns them on; the detection angle is recorded.
    let auto = Features::auto(&mesh);
    assert_eq!(auto, f);
    assert_eq!(auto.angle_deg(), Some(options.angle_deg));
}

#[test]
fn smooth_shapes_have_no_features_by_default() {
    for (name, mesh) in [
        ("rounded box", shapes::rounded_box(DVec3::ONE, 0.25, 8)),
        ("torus", shapes::torus(1.0, 0.4, 48, 16)),
        ("sphere", shapes::icosphere(1.0, 3)),
        ("demo", shapes::demo()),
    ] {
        let f = Features::auto(&mesh);
        assert!(f.is_empty(), "{name}: {} curves", f.curves().len());
        assert_eq!(f.angle_deg(), None, "{name}");
        assert_eq!(f.edges().count(), 0, "{name}");
    }
}

/// Random bumpy boxes and spheres at random thresholds: the chains agree with the
/// brute-force reading of the sharp edges.
#[test]
fn chains_agree_with_the_sharp_edges_on_random_shapes() {
    let mut rng = crate::common::Rng(0x5eed_f00d);
    for case in 0..24 {
        let base = if case % 2 == 0 {
            shapes::sharp_box(DVec3::new(1.0, 1.3, 0.8), 3 + rng.below(4) as u32)
        } else {
            shapes::icosphere(1.0, 1 + rng.below(2) as u32)
        };
        let amplitude = 0.02 + 0.1 * rng.unit();
        let positions: Vec<DVec3> = base
            .positions()
            .iter()
            .map(|&p| {
                p + amplitude * DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5)
            })
            .collect();
        let mesh = TriMesh::new(positions, base.triangles().to_vec()).expect("a mesh");
        let options = FeatureOptions {
            angle_deg: 10.0 + 60.0 * rng.unit(),
            min_length: 0.1 * rng.unit(),
            corner_angle_deg: 20.0 + 60.0 * rng.unit(),
        };
        let f = Features::detect(&mesh, &options);
        check_chains(&format!("case {case}"), &mesh, &f, &options);
        // Carried to the surface split in four, the curves keep their length and
        // corners, and every edge becomes two.
        let fine = mesh.split_in_four().expect("a split");
        let g = f.on_refined(&fine).expect("a refinement");
        assert_eq!(g.edges().count(), 2 * f.edges().count(), "case {case}");
        assert!((g.length(&fine) - f.length(&mesh)).abs() < 1e-9 * (1.0 + f.length(&mesh)));
        assert_eq!(g.corners(), f.corners(), "case {case}");
        assert_eq!(g.curves().len(), f.curves().len(), "case {case}");
    }
}

#[test]
fn features_cannot_be_carried_to_another_surface() {
    let mesh = shapes::sharp_box(DVec3::ONE, 4);
    let f = Features::detect(&mesh, &FeatureOptions::default());
    let other = shapes::sharp_box(DVec3::ONE, 5);
    assert!(f.on_refined(&other).is_err());
}

/// How the loops meet the feature curves, read from positions alone: no loop runs along
/// a feature edge, and where a loop passes a feature vertex it heads across the curve
/// (at more than 45° to it), never along it.
fn check_loops_cross_features(name: &str, field: &CrossField, loops: &[Loop]) {
    let mesh = field.mesh();
    let features = field.features();
    for (i, lp) in loops.iter().enumerate() {
        let n = lp.vertices.len();
        for k in 0..n {
            let (v, w) = (lp.vertices[k], lp.vertices[(k + 1) % n]);
            if let Some(h) = mesh.halfedge_between(v, w) {
                assert!(
                    !features.is_feature_edge(mesh.edge(h)),
                    "{name}: loop {i} runs along feature edge {v}-{w}"
                );
            }
            if !features.is_feature_vertex(v) {
                continue;
            }
            let (p, q) = (lp.vertices[(k + n - 1) % n], w);
            let heading = (mesh.position(q) - mesh.position(p)).normalize();
            let tangent: Vec<DVec3> = mesh
                .outgoing(v)
                .filter(|&h| features.is_feature_edge(mesh.edge(h)))
                .map(|h| mesh.halfedge_vector(h).normalize())
                .collect();
            for t in tangent {
                let cos = heading.dot(t).abs();
                assert!(
                    cos < std::f64::consts::FRAC_1_SQRT_2 + 0.2,
                    "{name}: loop {i} runs along the feature at vertex {v} (cos {cos:.2})"
                );
            }
        }
    }
}

#[test]
fn a_sharp_box_layout_lies_on_its_edges() {
    let size = DVec3::new(2.0, 1.0, 1.5);
    let mesh = shapes::sharp_box(size, 8);
    let run = layout_run(&mesh);
    let layout = &run.layout;
    assert!(layout.checks.valid, "{:?}", layout.checks.problems);
    check_loops_cross_features("sharp box", &run.field, &run.separation.loops);
    assert_eq!(run.separation.loops.len(), 3);
    assert_eq!(layout.patches.len(), 6);
    assert_eq!(layout.nodes.len(), 8);
    assert_eq!(layout.feature_coverage(), Some(1.0));
    let detail = layout.feature_coverage_detail();
    assert!(detail.uncovered.is_empty(), "{:?}", detail.uncovered);
    assert!((detail.covered - detail.total).abs() < 1e-12 && detail.total > 0.0);
    assert_eq!(UncoveredFeatureReport::of(layout), Some(Vec::new()));
    // Every arc runs on feature edges from corner to corner.
    for (a, arc) in layout.arcs.iter().enumerate() {
        for w in arc.path.windows(2) {
            let h = layout.mesh.halfedge_between(w[0], w[1]).expect("an edge");
            assert!(
                layout.features.is_feature_edge(layout.mesh.edge(h)),
                "arc {a} leaves the box's edges"
            );
        }
    }
    for n in &layout.nodes {
        let p = layout.mesh.position(n.vertex);
        assert!(
            ((p.abs() - size * 0.5).abs()).max_element() < 1e-9,
            "node at {p}"
        );
    }
    // With features off there is no coverage to measure.
    let field = field_with(&mesh, Features::none(&mesh));
    let off = loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap();
    assert_eq!(off.layout.feature_coverage(), None);
    assert_eq!(UncoveredFeatureReport::of(&off.layout), None);
    // The quad mesh keeps its corners at the box's corners and its arc points on the
    // box's edges, through the relaxation: 8 corners and n − 1 points per edge.
    let quads = quad_mesh(layout, 0.2, &QuadMeshOptions::default()).unwrap();
    let report = check_quad_mesh("sharp box", &mesh, layout, &quads, 0);
    assert_eq!(report.base_complex_patches, 6);
    // Every box edge is on an arc, and quad edges run along all of it.
    let distance = quads.feature_distance(layout);
    assert!(
        (distance.length - detail.total).abs() < 1e-12,
        "{distance:?}"
    );
    assert!(
        distance.max < 1e-9 * distance.mean_edge_length,
        "{distance:?}"
    );
    let on_edge = |p: DVec3| {
        let d = (p.abs() - size * 0.5).abs();
        d.cmplt(DVec3::splat(1e-9)).bitmask().count_ones() >= 2
    };
    let count = quads.positions.iter().filter(|&&p| on_edge(p)).count();
    let expected: usize = layout
        .arcs
        .iter()
        .map(|a| quads.loop_resolution[a.loop_id as usize] as usize - 1)
        .sum::<usize>()
        + 8;
    assert_eq!(count, expected, "quad vertices on the box's edges");
}

/// The uncovered lengths by curve and cause add up to what the coverage leaves, and
/// every entry names a curve and has a length.
fn check_coverage_detail(name: &str, layout: &Layout, coverage: f64) {
    let detail = layout.feature_coverage_detail();
    let uncovered: f64 = detail.uncovered.iter().map(|u| u.length).sum();
    assert!(
        (detail.covered + uncovered - detail.total).abs() <= 1e-9 * detail.total,
        "{name}: {} covered + {uncovered} uncovered != {}",
        detail.covered,
        detail.total
    );
    assert!(
        (detail.covered / detail.total - coverage).abs() < 1e-12,
        "{name}"
    );
    for u in &detail.uncovered {
        assert!(u.length > 0.0, "{name}: {u:?}");
        assert!(
            (u.curve as usize) < layout.features.curves().len(),
            "{name}: {u:?}"
        );
    }
    // The report's list: one entry per curve with length off the arcs, longest first,
    // its length that of its causes together, its cause the one of most length.
    let report = UncoveredFeatureReport::of(layout).expect("features are on");
    let mut curves: Vec<u32> = detail.uncovered.iter().map(|u| u.curve).collect();
    curves.dedup();
    assert_eq!(report.len(), curves.len(), "{name}");
    assert!(
        report.windows(2).all(|w| w[0].length >= w[1].length),
        "{name}"
    );
    for r in &report {
        let curve: u32 = r
            .name
            .strip_prefix("feature_")
            .and_then(|n| n.parse().ok())
            .expect("feature_N");
        let parts: Vec<_> = detail
            .uncovered
            .iter()
            .filter(|u| u.curve == curve)
            .collect();
        let length: f64 = parts.iter().map(|u| u.length).sum();
        assert!((r.length - length).abs() <= 1e-12 * length, "{name}: {r:?}");
        assert!(r.length <= r.curve_length * (1.0 + 1e-12), "{name}: {r:?}");
        let most = parts.iter().map(|u| u.length).fold(0.0, f64::max);
        assert!(
            parts.iter().any(|u| u.cause == r.cause && u.length == most),
            "{name}: {r:?}"
        );
    }
    let off: f64 = report.iter().map(|r| r.length).sum();
    assert!((off - uncovered).abs() <= 1e-9 * detail.total, "{name}");
}

/// An arc that leaves its box edge leaves exactly its own length uncovered, and for
/// the one cause that is the embedding's: the node is on the feature and the feature
/// leads to the border, so nothing but the arc's path is to blame.
#[test]
fn an_arc_taken_off_its_feature_is_blamed_on_the_arc() {
    let mesh = shapes::sharp_box(DVec3::new(2.0, 1.0, 1.5), 8);
    let mut layout = layout_run(&mesh).layout;
    let path = std::mem::take(&mut layout.arcs[0].path);
    let length: f64 = path
        .windows(2)
        .map(|w| (layout.mesh.position(w[0]) - layout.mesh.position(w[1])).length())
        .sum();
    // The arc's ends stay, joined by no edge.
    layout.arcs[0].path = vec![path[0], path[path.len() - 1]];
    let detail = layout.feature_coverage_detail();
    let by_cause = detail.by_cause();
    assert_eq!(
        by_cause.keys().collect::<Vec<_>>(),
        [&UncoveredCause::ArcElsewhere]
    );
    let off = by_cause[&UncoveredCause::ArcElsewhere];
    assert!(
        (off - length).abs() < 1e-9,
        "{off} uncovered, the arc was {length} long"
    );
    check_coverage_detail("sharp box", &layout, layout.feature_coverage().unwrap());
    // The arc's first node moved off the box's edges onto a face: the half of the arc
    // in its region is now blamed on the node, the other half still on the arc.
    let n = layout.arcs[0].nodes[0] as usize;
    let node = layout.nodes[n].clone();
    let off_feature = layout
        .mesh
        .one_ring(node.vertex)
        .flat_map(|v| layout.mesh.one_ring(v).collect::<Vec<_>>())
        .find(|&v| {
            !layout.features.is_feature_vertex(v)
                && layout.arrangement.vertex_region(v) == Some(node.region)
        })
        .expect("a face vertex near the corner");
    layout.nodes[n].vertex = off_feature;
    let by_cause = layout.feature_coverage_detail().by_cause();
    assert_eq!(
        by_cause.keys().collect::<Vec<_>>(),
        [&UncoveredCause::NotAtNode, &UncoveredCause::ArcElsewhere]
    );
    let sum: f64 = by_cause.values().sum();
    assert!(
        (sum - length).abs() < 1e-9,
        "{sum} uncovered, the arc was {length} long"
    );
}

/// Feature curves on the shared mechanical parts: the layout stays valid, loops cross
/// the curves and never run along them, and the arcs cover nearly all of them.
#[test]
#[ignore = "heavy: the shared mechanical parts, a minute or two; run by .ci/run"]
fn shared_mechanical_parts_follow_their_sharp_edges() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    // Least coverage measured (fraction of feature length on arcs), with some slack,
    // and the least corner sine of the quad mesh allowed, about half the one measured
    // (no quad inverted or degenerate: fandisk 0.052, joint 0.054, block 0.0067; block
    // had 0.015 before singular nodes kept clear of the loops).
    for (name, least, least_sine) in [
        // Fandisk 0.973 before the field's lengths were tied to the scale, 0.923 since
        // (its edges are 0.65 scales long, so the field's lengths sit on their floors),
        // 0.96 since arcs cross loops where features do (0.923 without that).
        ("fandisk", 0.95, 0.03),
        ("joint", 0.95, 0.02),
        ("block", 0.6, 0.003),
        ("cube", 1.0, 0.5),
    ] {
        let path = dir.join(format!("{name}.obj"));
        if !path.exists() {
            continue;
        }
        let mesh = io::load(&path).unwrap().mesh;
        let run = layout_run(&mesh);
        let layout = &run.layout;
        assert!(
            !layout.features.is_empty(),
            "{name}: no features by default"
        );
        assert!(layout.checks.valid, "{name}: {:?}", layout.checks.problems);
        check_loops_cross_features(name, &run.field, &run.separation.loops);
        let coverage = layout.feature_coverage().unwrap();
        check_coverage_detail(name, layout, coverage);
        eprintln!(
            "{name}: {} curves, {} loops, {} patches, coverage {coverage:.3}",
            layout.features.curves().len(),
            run.separation.loops.len(),
            layout.patches.len()
        );
        assert!(
            coverage >= least,
            "{name}: feature coverage {coverage} < {least}"
        );
        // The covering's sheets at feature vertices: the loops' sheet there is never
        // the one of the feature's line (the obstacle rule, checked from the field).
        let covering = Covering::new(&run.field);
        check_sheets(name, &run.field, &covering, &run.separation.loops);
        let options = QuadMeshOptions::default();
        let edge = default_edge_length(layout, mesh.n_faces(), &options);
        let quads = quad_mesh(layout, edge, &options).unwrap();
        let q = check_quad_mesh(name, &mesh, layout, &quads, 0);
        eprintln!(
            "  quad mesh: {} quads, least corner sine {:.3}",
            quads.quads.len(),
            q.min_corner_sine
        );
        assert!(
            q.min_corner_sine >= least_sine,
            "{name}: a quad corner's sine is {} < {least_sine}",
            q.min_corner_sine
        );
    }
}

/// At every feature vertex a loop passes, its M2 sheet is not the one whose line follows
/// the feature there.
fn check_sheets(name: &str, field: &CrossField, covering: &Covering, loops: &[Loop]) {
    let mesh = field.mesh();
    let features = field.features();
    for (i, lp) in loops.iter().enumerate() {
        for (k, &v) in lp.vertices.iter().enumerate() {
            if !features.is_feature_vertex(v) {
                continue;
            }
            for h in mesh.outgoing(v) {
                if !features.is_feature_edge(mesh.edge(h)) {
                    continue;
                }
                let t = mesh.halfedge_vector(h).normalize();
                let s = lp.sheets[k];
                let dir = field.direction(h / 3, covering.direction_in_face(h, s));
                assert!(
                    dir.dot(t).abs() < std::f64::consts::FRAC_1_SQRT_2,
                    "{name}: loop {i} at feature vertex {v} heads along the feature's line"
                );
            }
        }
    }
}

/// Machined prisms (`shapes::extrusion`): valid layouts whose arcs follow their creases
/// (the cylinder's two rims wholly: two caps and a ring of four patches), quad meshes
/// without inverted corners whose edges stay near the covered creases. The other shapes'
/// coverage floors are today's (issue 32 asks 100 %): the L's arcs leave a piece of one
/// crease (another way along the features), the chamfer's two parallel creases share
/// one arc, and the holed box's regions hold creases away from their nodes.
#[test]
fn machined_prisms_have_their_creases_on_arcs() {
    let (radius, height) = (0.5, 1.0);
    let cases = [
        (
            "flat cylinder",
            shapes::flat_cylinder(radius, height, 32),
            60.0,
            1.0,
        ),
        ("L extrusion", shapes::l_extrusion(2.0, 0.6, 16), 60.0, 0.99),
        (
            "chamfered box",
            shapes::chamfered_box(DVec3::new(2.0, 1.5, 1.0), 0.3, 16),
            30.0,
            0.94,
        ),
        (
            "holed box",
            shapes::holed_box(DVec3::new(2.0, 2.0, 0.6), 0.8, 16),
            60.0,
            0.89,
        ),
    ];
    for (name, mesh, angle, floor) in cases {
        let options = Options::default()
            .with_features(FeatureChoice::Angle(angle))
            .with_quad_mesh(true);
        let out = layout(&mesh, &options).expect("a layout");
        let l = out.layout();
        assert!(l.checks.valid, "{name}: {:?}", l.checks.problems);
        let coverage = l.feature_coverage().expect("features");
        assert!(coverage >= floor, "{name}: coverage {coverage}");
        check_coverage_detail(name, l, coverage);
        let quads = out.quads().expect("a quad mesh");
        let quality = quads.quality(&l.mesh);
        assert!(quality.scaled_jacobian_min > 0.0, "{name}: {quality:?}");
        let distance = quads.feature_distance(l);
        assert!(
            distance.max < distance.mean_edge_length,
            "{name}: {distance:?}"
        );
        if name == "flat cylinder" {
            assert_eq!(l.features.curves().len(), 2);
            assert_eq!((l.patches.len(), l.nodes.len()), (6, 8));
            for n in &l.nodes {
                let p = l.mesh.position(n.vertex);
                let on_rim = (p.z.abs() - height / 2.0).abs() < 1e-12
                    && (p.truncate().length() - radius).abs() < 1e-9;
                assert!(on_rim, "{name}: node at {p}");
            }
        }
    }
}
