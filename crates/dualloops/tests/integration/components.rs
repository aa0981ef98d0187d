//! Surfaces of several connected components (`layout_components`): each component gets
//! the layout it gets alone, the whole report sums them, and the combined numbering
//! (patches, input faces, quads) is checked against the separate runs.

use dualloops::facade::{Error, Options, Pipeline, Step};
use dualloops::mesh::shapes;
use dualloops::primal::NO_PATCH;
use dualloops::{DVec3, Layouts, TriMesh, layout, layout_components};

use crate::common::with_threads;

/// `mesh` moved by `by`.
fn moved(mesh: &TriMesh, by: DVec3) -> TriMesh {
    let positions = mesh.positions().iter().map(|&p| p + by).collect();
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("a moved copy is valid")
}

/// A rounded box, a torus and a capsule side by side, their faces interleaved in the
/// file (the torus's and the capsule's alternate), so that a component is not a run of
/// faces.
fn three_shapes() -> (TriMesh, Vec<TriMesh>) {
    let a = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let b = moved(&shapes::torus(1.0, 0.35, 32, 12), DVec3::new(4.0, 0.0, 0.0));
    let c = moved(
        &shapes::capped_cylinder(0.4, 1.2, 10),
        DVec3::new(0.0, 4.0, 0.0),
    );
    let (nb, na) = (b.n_vertices() as u32, a.n_vertices() as u32);
    let mut positions = a.positions().to_vec();
    positions.extend_from_slice(b.positions());
    positions.extend_from_slice(c.positions());
    let mut triangles: Vec<[u32; 3]> = a.triangles().to_vec();
    let (tb, tc) = (b.triangles(), c.triangles());
    for i in 0..tb.len().max(tc.len()) {
        if let Some(t) = tb.get(i) {
            triangles.push(t.map(|v| v + na));
        }
        if let Some(t) = tc.get(i) {
            triangles.push(t.map(|v| v + na + nb));
        }
    }
    let whole = TriMesh::new(positions, triangles).expect("three valid shapes");
    (whole, vec![a, b, c])
}

fn options() -> Options {
    Options::default().with_quad_mesh(true)
}

#[test]
fn each_component_gets_its_own_layout_and_the_report_sums_them() {
    let (whole, shapes) = three_shapes();
    let layouts = layout_components(&whole, &options()).expect("layouts");
    layouts.check().expect("valid layouts with quads");
    assert_eq!(layouts.parts.len(), 3);
    let alone: Vec<_> = shapes
        .iter()
        .map(|m| layout(m, &options()).expect("a layout alone"))
        .collect();
    let mut patches = 0;
    let mut quads = 0;
    for (part, single) in layouts.parts.iter().zip(&alone) {
        // The same component, numbered as it was alone, gives the same layout.
        assert_eq!(
            part.output.layout().patches.len(),
            single.layout().patches.len()
        );
        assert_eq!(part.output.loops().len(), single.loops().len());
        let (pq, sq) = (
            part.output.quads().expect("quads"),
            single.quads().expect("quads"),
        );
        assert_eq!(pq.positions, sq.positions);
        assert_eq!(pq.quads, sq.quads);
        patches += single.layout().patches.len();
        quads += sq.quads.len();
    }
    assert_eq!(layouts.patches(), patches);
    let r = &layouts.report;
    let layout_report = r.layout.as_ref().expect("a layout section");
    assert_eq!(layout_report.patches, patches);
    assert!(layout_report.valid);
    let sum = |f: &dyn Fn(&dualloops::report::Report) -> usize| {
        alone.iter().map(|o| f(&o.report)).sum::<usize>()
    };
    assert_eq!(
        layout_report.nodes,
        sum(&|r| r.layout.as_ref().map_or(0, |l| l.nodes))
    );
    assert_eq!(
        layout_report.arcs,
        sum(&|r| r.layout.as_ref().map_or(0, |l| l.arcs))
    );
    assert_eq!(
        layout_report.euler_characteristic,
        whole.euler_characteristic(),
        "V − E + F of the layouts is the surface's χ"
    );
    assert_eq!(
        r.loops.as_ref().map(|l| l.count),
        Some(sum(&|r| r.loops.as_ref().map_or(0, |l| l.count)))
    );
    assert_eq!(
        r.field.as_ref().map(|f| f.singularities),
        Some(sum(&|r| r.field.as_ref().map_or(0, |f| f.singularities)))
    );
    let index_sum = r.field.as_ref().map_or(f64::NAN, |f| f.index_sum);
    assert!(
        (index_sum - whole.euler_characteristic() as f64).abs() < 1e-9,
        "{index_sum}"
    );
    let q = r.quad_mesh.as_ref().expect("a quad-mesh section");
    assert_eq!(q.faces, quads);
    let least = alone
        .iter()
        .filter_map(|o| o.report.quad_mesh.as_ref())
        .map(|q| q.scaled_jacobian_min)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(q.scaled_jacobian_min, least);
    let input = r.input.as_ref().expect("an input section");
    assert_eq!(
        (input.faces, input.components, input.genus),
        (whole.n_faces(), 3, 1)
    );
    let components = r.components.as_ref().expect("a components array");
    assert_eq!(components.len(), 3);
    for (c, m) in components.iter().zip(&shapes) {
        assert_eq!(c.faces, m.n_faces());
        assert_eq!(c.genus, m.genus());
        assert!(c.valid);
    }
    assert_eq!(components.iter().map(|c| c.patches).sum::<usize>(), patches);
}

#[test]
fn the_combined_numbering_follows_the_components() {
    let (whole, _) = three_shapes();
    let layouts = layout_components(&whole, &options()).expect("layouts");
    // Input faces: each in a patch of its own component's range, and the one it has in
    // that component's own numbering.
    let patch = layouts.patch_of_input_face();
    assert_eq!(patch.len(), whole.n_faces());
    for (c, part) in layouts.parts.iter().enumerate() {
        let offset = layouts.patch_offset(c) as u32;
        let own = part.output.patch_of_input_face();
        for (i, &f) in part.faces.iter().enumerate() {
            assert_ne!(own[i], NO_PATCH);
            assert_eq!(patch[f as usize], own[i] + offset, "input face {f}");
        }
        // The part's faces use exactly the part's vertices.
        let mut used: Vec<u32> = part.faces.iter().flat_map(|&f| whole.triangle(f)).collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used, part.vertices, "component {c}");
    }
    // Every combined patch holds input faces of exactly one component.
    let mut owner = vec![usize::MAX; layouts.patches()];
    for (c, part) in layouts.parts.iter().enumerate() {
        for &f in &part.faces {
            let p = patch[f as usize] as usize;
            assert!(
                owner[p] == usize::MAX || owner[p] == c,
                "patch {p} in two components"
            );
            owner[p] = c;
        }
    }
    // (A small patch may hold most of no input triangle, and so no input face.)
    let owned = owner.iter().filter(|&&c| c != usize::MAX).count();
    assert!(
        owned > layouts.patches() / 2,
        "{owned} of {} patches",
        layouts.patches()
    );
    // The joined surface and quads: one face label per joined triangle, every quad's
    // patch in range, the nodes first.
    let surface = layouts.surface();
    let face_patch = layouts.face_patch();
    assert_eq!(face_patch.len(), surface.n_faces());
    assert_eq!(surface.components().count, 3);
    assert!(
        face_patch
            .iter()
            .all(|&p| p >= 0 && (p as usize) < layouts.patches())
    );
    let quads = layouts.quads().expect("quads for every component");
    assert!(
        quads
            .quad_patch
            .iter()
            .all(|&p| (p as usize) < layouts.patches())
    );
    assert_eq!(quads.nodes, layouts.node_positions().len());
    // The joined quad mesh's first vertices are the components' quad-mesh nodes, in
    // order; its quads are the components' quads, renumbered.
    let mut node_base = 0;
    let mut quad_base = 0;
    for part in &layouts.parts {
        let q = part.output.quads().expect("quads");
        assert_eq!(
            &quads.positions[node_base..node_base + q.nodes],
            &q.positions[..q.nodes]
        );
        for (k, quad) in q.quads.iter().enumerate() {
            let joined = quads.quads[quad_base + k].map(|v| quads.positions[v as usize]);
            assert_eq!(joined, quad.map(|v| q.positions[v as usize]));
        }
        node_base += q.nodes;
        quad_base += q.quads.len();
    }
    assert_eq!(quad_base, quads.quads.len());
    let used: usize = quads
        .quads
        .iter()
        .flatten()
        .map(|&v| v as usize)
        .max()
        .map_or(0, |m| m + 1);
    assert_eq!(used, quads.positions.len());
    assert_eq!(
        layouts.arc_polylines().len(),
        layouts.report.layout.as_ref().map_or(0, |l| l.arcs)
    );
}

#[test]
fn one_component_is_the_layout_of_the_surface() {
    let mesh = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let layouts = layout_components(&mesh, &options()).expect("a layout");
    let single = layout(&mesh, &options()).expect("a layout");
    assert_eq!(layouts.parts.len(), 1);
    assert!(layouts.report.components.is_none());
    assert_eq!(layouts.patch_of_input_face(), single.patch_of_input_face());
    let strip = |r: &dualloops::report::Report| {
        let mut v = serde_json::to_value(r).expect("json");
        v["timings_s"] = serde_json::Value::Null;
        v["peak_memory_bytes"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip(&layouts.report), strip(&single.report));
    assert_eq!(
        layouts.quads().map(|q| q.quads),
        single.quads().map(|q| q.quads.clone())
    );
}

#[test]
fn components_are_the_same_on_any_thread_count() {
    let (whole, _) = three_shapes();
    let run = |threads| {
        with_threads(threads, || {
            let layouts = layout_components(&whole, &options()).expect("layouts");
            let quads = layouts.quads().expect("quads");
            (layouts.patch_of_input_face(), quads.positions, quads.quads)
        })
    };
    let one = run(1);
    assert!(one == run(3), "1 and 3 threads differ");
}

#[test]
fn a_target_patch_count_is_shared_out_by_area() {
    let (whole, _) = three_shapes();
    let layouts =
        layout_components(&whole, &Options::default().with_target_patches(60)).expect("layouts");
    layouts.check().expect("valid layouts");
    let total = layouts.patches();
    // Each component aims at its share: the total is near the target, not three times it.
    assert!(
        (30..=120).contains(&total),
        "{total} patches for a target of 60"
    );
    assert_eq!(
        layouts
            .report
            .params
            .as_ref()
            .and_then(|p| p.target_patches),
        Some(60)
    );
}

#[test]
fn steps_of_every_component_are_heard() {
    let (whole, _) = three_shapes();
    let mut steps = Vec::new();
    let layouts = Pipeline::new(&options())
        .on_step(|s| steps.push(s))
        .run_components(&whole)
        .expect("layouts");
    assert!(layouts.is_valid());
    assert_eq!(steps.first(), Some(&Step::Field));
    assert!(steps.contains(&Step::QuadMesh));
    assert!(
        steps.windows(2).all(|w| w[0] != w[1]),
        "no step twice in a row"
    );
}

/// A tetrahedron beside a box: the tetrahedron's layout cannot be valid, and the error
/// names it (component 2 of 2), with the layout's own error inside.
#[test]
fn a_failing_component_is_named() {
    let a = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let tet = TriMesh::new(
        vec![
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(6.0, 0.0, 0.0),
            DVec3::new(5.0, 1.0, 0.0),
            DVec3::new(5.0, 0.0, 1.0),
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .expect("a tetrahedron");
    let whole = TriMesh::disjoint_union([&a, &tet]);
    let outcome: Result<Layouts, Error> = layout_components(&whole, &Options::default());
    let e = match outcome {
        Ok(layouts) => {
            assert!(layouts.parts[0].output.is_valid());
            assert_eq!(
                layouts.report.components.as_ref().map(|c| c[1].valid),
                Some(false)
            );
            layouts
                .check()
                .expect_err("the tetrahedron's layout is not valid")
        }
        Err(e) => e,
    };
    match &e {
        Error::Component {
            index,
            count,
            faces,
            ..
        } => {
            assert_eq!((*index, *count, *faces), (1, 2, 4), "{e}");
        }
        other => panic!("not a component's error: {other}"),
    }
    assert!(
        e.to_string()
            .starts_with("component 2 of 2 (4 triangles): "),
        "{e}"
    );
    assert!(
        e.message().starts_with("on component 2 of 2"),
        "{}",
        e.message()
    );
}

/// An open component beside a closed one (issue 28): each is laid out as if alone,
/// and the report sums them (the plate is one patch from two dual paths).
#[test]
fn an_open_component_is_laid_out_beside_a_closed_one() {
    let a = shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8);
    let plate = moved(&shapes::square_plate(1.0, 12), 4.0 * DVec3::X);
    let whole = TriMesh::disjoint_union([&a, &plate]);
    let layouts = layout_components(&whole, &options()).expect("layouts");
    layouts.check().expect("valid layouts with quads");
    let alone: Vec<_> = [&a, &plate]
        .iter()
        .map(|m| layout(m, &options()).expect("a layout alone"))
        .collect();
    assert_eq!(alone[1].layout().patches.len(), 1, "the plate is one patch");
    let patches: usize = alone.iter().map(|o| o.layout().patches.len()).sum();
    assert_eq!(layouts.patches(), patches);
    let count = |o: &dualloops::facade::Output| o.loops().len() + o.paths().len();
    assert_eq!(
        layouts.report.loops.as_ref().map(|l| l.count),
        Some(alone.iter().map(count).sum())
    );
}
