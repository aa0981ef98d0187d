//! The working proxy (`dualloops::proxy`): a layout computed on a remeshed copy of the
//! input is valid and carried back onto the input (every input triangle in a patch, the
//! quads and the delivered nodes and arcs on the input by brute force), reported, the
//! same on any thread count, off below the threshold, and a failed remesh falls back to
//! the input.

use dualloops::facade::{Error, Options, Output, Pipeline, Step, Warning};
use dualloops::mesh::shapes;
use dualloops::primal::NO_PATCH;
use dualloops::proxy::{PROXY_ABOVE_FACES, PROXY_FACES, ProxyChoice};
use dualloops::watch::Watch;
use dualloops::{DVec3, TriMesh, layout, layout_components};

use crate::common::quads::point_triangle_distance;
use crate::common::with_threads;

/// A rounded box fine enough that a proxy of [`PROXY`] faces is a tenth of it.
fn fine_box() -> TriMesh {
    shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 72)
}

/// The proxy size the quick tests ask for.
const PROXY: usize = 2_000;

fn with_proxy(faces: usize) -> Options {
    Options::default()
        .with_quad_mesh(true)
        .with_proxy(ProxyChoice::Faces(faces))
}

/// The distance from `p` to `mesh`, trying every triangle.
fn brute_distance(mesh: &TriMesh, p: DVec3) -> f64 {
    (0..mesh.n_faces() as u32)
        .map(|f| {
            let [a, b, c] = mesh.triangle_positions(f);
            point_triangle_distance(p, a, b, c)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Every `step`-th point, and the last.
fn sample(points: &[DVec3], step: usize) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = points.iter().step_by(step.max(1)).copied().collect();
    out.extend(points.last());
    out
}

/// The edge-connected pieces of each patch's input triangles: their sizes.
fn patch_pieces(mesh: &TriMesh, patch: &[u32], patches: usize) -> Vec<Vec<usize>> {
    let mut seen = vec![false; mesh.n_faces()];
    let mut pieces = vec![Vec::new(); patches];
    for start in 0..mesh.n_faces() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut size = 0;
        let mut stack = vec![start as u32];
        while let Some(f) = stack.pop() {
            size += 1;
            for g in mesh.face_neighbours(f) {
                if !seen[g as usize] && patch[g as usize] == patch[f as usize] {
                    seen[g as usize] = true;
                    stack.push(g);
                }
            }
        }
        pieces[patch[start] as usize].push(size);
    }
    pieces
}

#[test]
fn a_layout_on_a_proxy_is_valid_on_the_original_surface() {
    let mesh = fine_box();
    assert!(mesh.n_faces() > 10 * PROXY, "{} faces", mesh.n_faces());
    let output = layout(&mesh, &with_proxy(PROXY)).expect("a layout");
    output.check().expect("a valid layout and its quads");
    let proxy = output.proxy.as_ref().expect("a proxy");
    let n_proxy = proxy.mesh.n_faces();
    assert!(
        (PROXY / 2..2 * PROXY).contains(&n_proxy),
        "{n_proxy} proxy faces"
    );
    // The stages ran on the proxy.
    assert_eq!(output.field().mesh().n_faces(), n_proxy);
    let patches = output.layout().patches.len();
    assert_eq!(patches, 6);

    // The report: the input's own counts, and the proxy's size.
    let input = output.report.input.as_ref().expect("an input section");
    assert_eq!(input.faces, mesh.n_faces());
    assert_eq!(input.vertices, mesh.n_vertices());
    assert_eq!(input.proxy_faces, Some(n_proxy));

    // Every original triangle in exactly one patch, each patch one piece.
    let patch = output.patch_of_input_face();
    assert_eq!(patch.len(), mesh.n_faces());
    assert!(
        patch
            .iter()
            .all(|&p| p != NO_PATCH && (p as usize) < patches)
    );
    let pieces = patch_pieces(&mesh, &patch, patches);
    assert!(pieces.iter().all(|p| p.len() == 1), "{pieces:?}");

    // The quad mesh, the nodes and the arcs on the original surface, by brute force on
    // a sample, within a small fraction of the proxy's edge length.
    let tolerance = 1e-6 * proxy.edge_length;
    let quads = output.quads().expect("a quad mesh");
    assert!(
        !output
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::QuadsOffInput { .. })),
        "{:?}",
        output.warnings
    );
    let delivered = output.delivered();
    let arcs: Vec<DVec3> = delivered.arc_polylines().concat();
    let points = [
        sample(&quads.positions, 37),
        delivered.node_positions(),
        sample(&arcs, 11),
    ]
    .concat();
    for p in points {
        let d = brute_distance(&mesh, p);
        assert!(
            d <= tolerance,
            "{p} is {d} off the input (L {})",
            proxy.edge_length
        );
    }
    // No quad folded on the way.
    let quality = output.report.quad_mesh.as_ref().expect("a quad section");
    assert!(
        quality.scaled_jacobian_min > 0.0,
        "{}",
        quality.scaled_jacobian_min
    );
    assert_eq!(quality.faces, quads.quads.len());
}

#[test]
fn without_the_optimization_the_initial_embedding_is_carried_back() {
    let mesh = fine_box();
    let output = layout(&mesh, &with_proxy(PROXY).with_optimize(false)).expect("a layout");
    output.check().expect("a valid layout and its quads");
    assert!(output.optimized.is_none());
    let proxy = output.proxy.as_ref().expect("a proxy");
    let patch = output.patch_of_input_face();
    let pieces = patch_pieces(&mesh, &patch, output.layout().patches.len());
    assert!(pieces.iter().all(|p| p.len() == 1), "{pieces:?}");
    let quads = output.quads().expect("a quad mesh");
    for p in sample(&quads.positions, 53) {
        assert!(brute_distance(&mesh, p) <= 1e-6 * proxy.edge_length, "{p}");
    }
}

#[test]
fn a_proxy_keeps_sharp_features_for_the_layout() {
    let mesh = shapes::sharp_box(DVec3::new(1.0, 0.8, 0.6), 40);
    let output = layout(&mesh, &with_proxy(PROXY)).expect("a layout");
    output.check().expect("a valid layout");
    assert!(output.proxy.is_some());
    let report = output.report.layout.as_ref().expect("a layout section");
    assert_eq!(report.patches, 6);
    // The box's 12 edges are the proxy's features, and the arcs run along them.
    assert!(
        report.feature_coverage.is_some_and(|c| c > 0.95),
        "{:?}",
        report.feature_coverage
    );
    let input = output.report.input.as_ref().expect("an input section");
    assert_eq!(input.feature_curves, Some(12));
    assert_eq!(input.sharp_edges, mesh.sharp_edges(60.0).len());
}

#[test]
fn auto_makes_a_proxy_only_above_the_threshold() {
    let above = shapes::icosphere(1.0, 6);
    let below = shapes::icosphere(1.0, 5);
    assert!(above.n_faces() > PROXY_ABOVE_FACES && below.n_faces() <= PROXY_ABOVE_FACES);
    assert_eq!(ProxyChoice::Auto.faces_for(&above), Some(PROXY_FACES));
    assert_eq!(ProxyChoice::Auto.faces_for(&below), None);
    assert_eq!(ProxyChoice::Off.faces_for(&above), None);
    assert_eq!(ProxyChoice::Faces(500).faces_for(&below), Some(500));
    assert_eq!(Options::default().proxy, ProxyChoice::Auto);
}

/// The report without its timings and memory, the input's patches and the quads.
fn outcome(output: &Output) -> (serde_json::Value, Vec<u32>, Option<Vec<DVec3>>) {
    let mut report = serde_json::to_value(&output.report).expect("json");
    report["timings_s"] = serde_json::Value::Null;
    report["peak_memory_bytes"] = serde_json::Value::Null;
    let quads = output.quads().map(|q| q.positions.clone());
    (report, output.patch_of_input_face(), quads)
}

#[test]
fn below_the_threshold_auto_is_no_proxy() {
    let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let options = Options::default().with_quad_mesh(true);
    let auto = layout(&mesh, &options).expect("a layout");
    let off = layout(&mesh, &options.with_proxy(ProxyChoice::Off)).expect("a layout");
    assert!(auto.proxy.is_none() && off.proxy.is_none());
    assert_eq!(off.report.input.as_ref().and_then(|i| i.proxy_faces), None);
    assert_eq!(outcome(&auto), outcome(&off));
}

#[test]
fn a_failed_remesh_falls_back_to_the_input() {
    let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    // More faces than the remesher allows.
    let output = layout(&mesh, &with_proxy(100_000_000)).expect("a layout");
    assert!(output.proxy.is_none());
    assert!(
        output
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::NoProxy { .. })),
        "{:?}",
        output.warnings
    );
    let off = layout(
        &mesh,
        &Options::default()
            .with_quad_mesh(true)
            .with_proxy(ProxyChoice::Off),
    )
    .expect("a layout");
    assert_eq!(outcome(&output), outcome(&off));
}

#[test]
fn a_run_cancelled_before_it_starts_stops_after_the_proxy() {
    let watch = Watch::new();
    watch.cancel();
    let e = Pipeline::new(&with_proxy(PROXY))
        .watch(watch)
        .run(&fine_box())
        .expect_err("stopped");
    assert!(
        matches!(
            e,
            Error::Stopped {
                step: Step::Proxy,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_proxy_too_small_is_refused() {
    let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let e = layout(&mesh, &with_proxy(10)).expect_err("too few faces");
    assert!(matches!(e, Error::Options(_)), "{e}");
}

#[test]
fn a_proxy_layout_is_the_same_on_one_thread_and_on_three() {
    let mesh = fine_box();
    let run = |threads| {
        with_threads(threads, || {
            outcome(&layout(&mesh, &with_proxy(PROXY)).expect("a layout"))
        })
    };
    let one = run(1);
    assert!(one.0["input"]["proxy_faces"].is_u64());
    assert_eq!(one, run(3));
}

#[test]
fn each_component_gets_its_own_proxy() {
    let a = fine_box();
    let b = shapes::rounded_box(DVec3::new(0.6, 0.6, 0.6), 0.2, 8);
    let moved: Vec<DVec3> = b.positions().iter().map(|&p| p + 3.0 * DVec3::X).collect();
    let b = TriMesh::new(moved, b.triangles().to_vec()).expect("a box");
    let both = TriMesh::disjoint_union([&a, &b]);
    let layouts = layout_components(&both, &with_proxy(PROXY)).expect("layouts");
    layouts.check().expect("valid layouts");
    let proxies: Vec<usize> = layouts
        .parts
        .iter()
        .map(|p| p.output.proxy.as_ref().map_or(0, |x| x.mesh.n_faces()))
        .collect();
    assert!(proxies.iter().all(|&n| n > 0), "{proxies:?}");
    let input = layouts.report.input.as_ref().expect("an input section");
    assert_eq!(input.proxy_faces, Some(proxies.iter().sum()));
    assert_eq!(input.faces, both.n_faces());
    let patch = layouts.patch_of_input_face();
    assert_eq!(patch.len(), both.n_faces());
    assert!(patch.iter().all(|&p| (p as usize) < layouts.patches()));
    assert_eq!(layouts.patches(), 12);
}

/// The default choice on an input above the threshold, end to end.
#[test]
#[ignore = "heavy: a layout on a proxy of the default size"]
fn auto_lays_out_a_large_input_on_a_proxy() {
    let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 128);
    assert!(
        mesh.n_faces() > PROXY_ABOVE_FACES,
        "{} faces",
        mesh.n_faces()
    );
    let output = layout(&mesh, &Options::default().with_quad_mesh(true)).expect("a layout");
    output.check().expect("a valid layout");
    let proxy = output.proxy.as_ref().expect("a proxy");
    assert!(proxy.mesh.n_faces() < 2 * PROXY_FACES);
    assert_eq!(output.layout().patches.len(), 6);
    let patch = output.patch_of_input_face();
    assert!(patch.iter().all(|&p| p != NO_PATCH));
    let quads = output.quads().expect("a quad mesh");
    for p in sample(&quads.positions, 997) {
        assert!(brute_distance(&mesh, p) <= 1e-6 * proxy.edge_length);
    }
}
