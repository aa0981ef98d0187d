//! The one-call pipeline (`dualloops::layout`): what it delivers, its errors, its steps,
//! and the input-face labels checked against a brute-force point location.

use dualloops::facade::{Error, FeatureChoice, Options, Output, Pipeline, Scale, Step};
use dualloops::mesh::shapes;
use dualloops::primal::NO_PATCH;
use dualloops::{DVec3, TriMesh, layout};

use crate::common::with_threads;

fn rounded_box() -> TriMesh {
    shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8)
}

#[test]
fn a_rounded_box_in_one_call_gives_six_patches_and_their_quads() {
    let mesh = rounded_box();
    let output = layout(&mesh, &Options::default().with_quad_mesh(true)).expect("a layout");
    assert!(output.check().is_ok(), "{:?}", output.check());
    assert_eq!(output.layout().patches.len(), 6);
    assert!(output.optimized.is_some(), "{:?}", output.warnings);
    let quads = output.quads().expect("a quad mesh");
    let report = &output.report;
    let layout_report = report.layout.as_ref().expect("a layout section");
    assert_eq!(layout_report.patches, 6);
    assert!(layout_report.valid);
    assert_eq!(
        report.quad_mesh.as_ref().map(|q| q.faces),
        Some(quads.quads.len())
    );
    assert_eq!(report.params.as_ref().map(|p| p.optimized), Some(true));
    let input = report.input.as_ref().expect("an input section");
    assert_eq!(input.faces, mesh.n_faces());
    assert_eq!(
        report.field.as_ref().map(|f| f.singularities),
        Some(output.singularities().len())
    );
    // The delivered geometry: one position per node, one polyline per arc.
    let delivered = output.delivered();
    assert_eq!(
        delivered.node_positions().len(),
        output.layout().nodes.len()
    );
    assert_eq!(delivered.arc_polylines().len(), output.layout().arcs.len());
    assert!(delivered.arc_polylines().iter().all(|a| a.len() >= 2));
}

#[test]
fn out_of_range_options_are_refused_before_any_work() {
    let mesh = rounded_box();
    let cases = [
        Options::default().with_alpha(0.5),
        Options::default().with_alpha(f64::NAN),
        Options::default().with_k_ring(0),
        Options::default().with_scale(Scale::Length(-1.0)),
        Options::default().with_scale(Scale::Percent(f64::INFINITY)),
        Options::default()
            .with_scale(Scale::Percent(2.0))
            .with_target_patches(10),
        Options::default().with_target_patches(0),
        Options::default().with_edge_length(0.0),
        Options::default().with_features(FeatureChoice::Angle(180.0)),
        Options::default().with_features(FeatureChoice::Angle(-3.0)),
    ];
    for options in cases {
        match layout(&mesh, &options) {
            Err(e @ Error::Options(_)) => assert_eq!(e.stage(), None),
            other => panic!("{options:?}: expected an options error, got {other:?}"),
        }
    }
    assert!(Options::default().validate().is_ok());
}

#[test]
fn a_split_surface_is_the_inputs_error_an_open_one_is_not() {
    let sphere = shapes::icosphere(1.0, 2);
    let (positions, mut triangles) = sphere.clone().into_parts();
    triangles.pop();
    let open = TriMesh::new(positions.clone(), triangles).expect("a mesh with a hole");
    // A surface with boundary is laid out (issue 28): whatever comes of it, the input
    // is not refused.
    if let Err(e) = layout(&open, &Options::default()) {
        assert!(!matches!(e, Error::Surface(_)), "{e}");
    }
    // Two spheres side by side: two components.
    let (p2, t2) = shapes::icosphere(1.0, 1).into_parts();
    let (p1, t1) = sphere.into_parts();
    let n = p1.len() as u32;
    let positions: Vec<DVec3> = p1
        .into_iter()
        .chain(p2.into_iter().map(|p| p + DVec3::X * 3.0))
        .collect();
    let triangles = t1
        .into_iter()
        .chain(t2.into_iter().map(|t| t.map(|v| v + n)))
        .collect();
    let two = TriMesh::new(positions, triangles).expect("two spheres");
    let e = layout(&two, &Options::default()).expect_err("two components");
    assert!(matches!(e, Error::Surface(_)), "{e}");
}

#[test]
fn steps_are_told_in_the_pipelines_order() {
    let mesh = rounded_box();
    let mut steps = Vec::new();
    let output = Pipeline::new(&Options::default().with_quad_mesh(true))
        .named("box")
        .on_step(|s| steps.push(s))
        .run(&mesh)
        .expect("a layout");
    assert_eq!(steps.first(), Some(&Step::Field));
    assert_eq!(steps.get(1), Some(&Step::Loops));
    assert!(steps.contains(&Step::Layout));
    let n = steps.len();
    assert!(n >= 5, "{steps:?}");
    assert_eq!(&steps[n - 2..], &[Step::Optimize, Step::QuadMesh]);
    assert_eq!(
        output.report.input.as_ref().map(|i| i.path.as_str()),
        Some("box")
    );
    // Without the optimization and the quad mesh, neither step comes.
    let mut steps = Vec::new();
    Pipeline::new(&Options::default().with_optimize(false))
        .on_step(|s| steps.push(s))
        .run(&mesh)
        .expect("a layout");
    assert!(!steps.contains(&Step::Optimize) && !steps.contains(&Step::QuadMesh));
}

/// The input triangle that `p` (on the surface) lies in, by trying them all: the one
/// whose plane passes through `p` and whose barycentric coordinates of `p` are all
/// non-negative, up to `tol`.
fn containing_face(mesh: &TriMesh, p: DVec3, tol: f64) -> Option<u32> {
    let mut best: Option<(f64, u32)> = None;
    for f in 0..mesh.n_faces() as u32 {
        let [a, b, c] = mesh.triangle_positions(f);
        let n = (b - a).cross(c - a);
        let area2 = n.length();
        if area2 == 0.0 {
            continue;
        }
        let off_plane = (p - a).dot(n / area2).abs();
        if off_plane > tol {
            continue;
        }
        let bary = [
            (c - b).cross(p - b).dot(n) / (area2 * area2),
            (a - c).cross(p - c).dot(n) / (area2 * area2),
            (b - a).cross(p - a).dot(n) / (area2 * area2),
        ];
        let worst = bary.iter().copied().fold(f64::INFINITY, f64::min);
        if worst >= -1e-9 && best.is_none_or(|(d, _)| off_plane < d) {
            best = Some((off_plane, f));
        }
    }
    best.map(|(_, f)| f)
}

/// `patch_of_input_face` recomputed from geometry alone: every layout triangle's
/// centroid located among the input triangles by brute force, the area per patch
/// summed, the largest taken (the smaller patch on a tie).
fn brute_force_patch_of_input_face(mesh: &TriMesh, output: &Output) -> Vec<u32> {
    let layout = output.layout();
    let tol = 1e-9 * dualloops::scale::diagonal(mesh);
    let delivered = output.delivered();
    let mut parts: Vec<Vec<(f64, u32)>> = vec![Vec::new(); mesh.n_faces()];
    for f in 0..layout.mesh.n_faces() as u32 {
        let c = layout.mesh.face_centroid(f);
        let input = containing_face(mesh, c, tol).expect("every refined triangle in an input one");
        let p = delivered.face_patch()[f as usize];
        let area = layout.mesh.face_area(f);
        match parts[input as usize].iter_mut().find(|(_, q)| *q == p) {
            Some(e) => e.0 += area,
            None => parts[input as usize].push((area, p)),
        }
    }
    parts
        .iter()
        .map(|list| {
            let mut best = (f64::NEG_INFINITY, NO_PATCH);
            for &(a, p) in list {
                if a > best.0 || (a == best.0 && p < best.1) {
                    best = (a, p);
                }
            }
            best.1
        })
        .collect()
}

#[test]
fn input_face_labels_agree_with_point_location() {
    // A torus whose field splits edges between singularities, and a genus-2 surface:
    // both refine the input before the layout's own split in four.
    for (name, mesh) in [
        ("torus", shapes::torus(1.0, 0.4, 24, 10)),
        ("genus2", shapes::genus2(1)),
        ("box", rounded_box()),
        ("icosphere", shapes::icosphere(1.0, 1)),
    ] {
        let output = layout(&mesh, &Options::default()).expect("a layout");
        let labels = output.patch_of_input_face();
        assert_eq!(labels.len(), mesh.n_faces(), "{name}");
        assert_eq!(
            labels,
            brute_force_patch_of_input_face(&mesh, &output),
            "{name}"
        );
        if output.is_valid() {
            assert!(labels.iter().all(|&p| p != NO_PATCH), "{name}");
        }
    }
}

#[test]
fn the_field_knows_the_input_face_of_each_of_its_faces() {
    let mut refined = 0;
    for mesh in [
        shapes::icosphere(1.0, 1),
        shapes::torus(1.0, 0.4, 24, 10),
        shapes::genus2(1),
    ] {
        let output = layout(&mesh, &Options::default().with_optimize(false)).expect("a layout");
        let field = output.field();
        refined += field.edges_split() + output.run.subdivisions as usize;
        let tol = 1e-9 * dualloops::scale::diagonal(&mesh);
        for f in 0..field.mesh().n_faces() as u32 {
            let c = field.mesh().face_centroid(f);
            assert_eq!(
                containing_face(&mesh, c, tol),
                Some(field.input_face(f)),
                "face {f} of {}",
                field.mesh().n_faces()
            );
        }
    }
    assert!(
        refined > 0,
        "no surface was refined: the mapping was not put to the test"
    );
}

#[test]
fn one_call_gives_the_same_on_one_thread_and_on_two() {
    let mesh = shapes::genus2(1);
    let run = |threads| {
        with_threads(threads, || {
            let output = layout(&mesh, &Options::default().with_quad_mesh(true)).expect("a layout");
            let mut report = serde_json::to_value(&output.report).expect("json");
            report["timings_s"] = serde_json::Value::Null;
            report["peak_memory_bytes"] = serde_json::Value::Null;
            let quads = output
                .quads()
                .map(|q| (q.positions.clone(), q.quads.clone()));
            (report, output.patch_of_input_face(), quads)
        })
    };
    assert_eq!(run(1), run(2));
}
