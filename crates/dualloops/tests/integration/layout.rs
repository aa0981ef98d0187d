//! The quad layout: known answers on the rounded cube and the torus, and the layout's
//! own invariants (dual of the arrangement, every triangle in one patch, patches discs,
//! arcs joining their nodes) on the generated shapes.

use dualloops::DVec3;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::primal::{
    CrowdedNode, Layout, LayoutOptions, LayoutProblem, NO_PATCH, build_layout,
};

fn layout_of(mesh: &TriMesh) -> Layout {
    let (field, sep) = crate::common::separated(mesh);
    build_layout(&field, &sep.loops, &[], &LayoutOptions::default()).unwrap()
}

/// Checks every layout must pass, valid or not, and returns it for more.
fn check_invariants(name: &str, surface: &TriMesh, layout: &Layout) {
    let arr = &layout.arrangement;
    assert_eq!(
        layout.nodes.len(),
        arr.regions().len(),
        "{name}: a node per region"
    );
    assert_eq!(
        layout.arcs.len(),
        arr.segments(),
        "{name}: an arc per segment"
    );
    assert_eq!(
        layout.patches.len(),
        arr.intersections(),
        "{name}: a patch per intersection"
    );
    assert_eq!(
        4 * layout.patches.len(),
        2 * layout.arcs.len(),
        "{name}: every arc borders two patch sides"
    );
    // Node valence = the arc ends at it.
    let mut ends = vec![0u32; layout.nodes.len()];
    for a in &layout.arcs {
        for &n in &a.nodes {
            ends[n as usize] += 1;
        }
    }
    for (n, node) in layout.nodes.iter().enumerate() {
        assert_eq!(node.valence, ends[n], "{name}: node {n} valence");
    }
    // The refined surface is the input split in four (once or more: the pipeline may
    // subdivide, the layout refine twice), and the patches partition it.
    let ratio = layout.mesh.n_faces() / surface.n_faces();
    assert!(
        ratio >= 4 && ratio.is_power_of_two() && ratio.trailing_zeros().is_multiple_of(2),
        "{name}: {} refined faces from {}",
        layout.mesh.n_faces(),
        surface.n_faces()
    );
    assert_eq!(layout.mesh.n_faces(), ratio * surface.n_faces());
    let assigned: f64 = layout.patches.iter().map(|p| p.area).sum();
    let unassigned: f64 = (0..layout.mesh.n_faces() as u32)
        .filter(|&f| layout.face_patch[f as usize] == NO_PATCH)
        .map(|f| layout.mesh.face_area(f))
        .sum();
    let total = surface.area();
    assert!(
        ((assigned + unassigned) - total).abs() <= 1e-9 * total,
        "{name}: patch areas {assigned} + {unassigned} vs surface {total}"
    );
}

/// Checks of a layout that must be valid.
fn check_valid(name: &str, surface: &TriMesh, layout: &Layout) {
    check_invariants(name, surface, layout);
    let c = &layout.checks;
    assert!(c.valid, "{name}: not valid: {:?}", c.problems);
    assert!(c.all_patches_quads && c.dual_consistent && c.patches_discs);
    assert!(c.every_face_in_one_patch);
    assert_eq!(c.euler_characteristic, surface.euler_characteristic());
    assert!(layout.face_patch.iter().all(|&p| p != NO_PATCH));
    let total = surface.area();
    let assigned: f64 = layout.patches.iter().map(|p| p.area).sum();
    assert!((assigned - total).abs() <= 1e-9 * total, "{name}: area");
    assert!(
        layout.patches.iter().all(|p| p.faces > 0),
        "{name}: empty patch"
    );
    // Every arc is an edge path from its first node to its second.
    for (i, arc) in layout.arcs.iter().enumerate() {
        let [a, b] = arc.nodes.map(|n| layout.nodes[n as usize].vertex);
        assert_eq!(
            arc.path.first(),
            Some(&a),
            "{name}: arc {i} starts at its node"
        );
        assert_eq!(
            arc.path.last(),
            Some(&b),
            "{name}: arc {i} ends at its node"
        );
        for w in arc.path.windows(2) {
            assert!(
                layout.mesh.halfedge_between(w[0], w[1]).is_some(),
                "{name}: arc {i} is not an edge path"
            );
        }
    }
    // Irregular nodes stand for singularities.
    for node in layout.nodes.iter().filter(|n| n.valence != 4) {
        assert!(
            node.singularity.is_some(),
            "{name}: irregular node without singularity"
        );
    }
}

#[test]
fn rounded_cube_eight_nodes_twelve_arcs_six_patches() {
    let mesh = shapes::rounded_box(DVec3::ONE, 0.25, 8);
    let layout = layout_of(&mesh);
    check_valid("rounded cube", &mesh, &layout);
    assert_eq!(layout.nodes.len(), 8);
    assert!(layout.nodes.iter().all(|n| n.valence == 3));
    assert_eq!(layout.arcs.len(), 12);
    assert_eq!(layout.patches.len(), 6);
    // Each patch is one face of the cube: a sixth of the area, give or take.
    let total = mesh.area();
    let shares: Vec<f64> = layout.patches.iter().map(|p| p.area / total).collect();
    eprintln!("patch shares {shares:?}");
    for p in &layout.patches {
        assert!(
            (p.area / total - 1.0 / 6.0).abs() < 0.1,
            "patch area {}",
            p.area
        );
    }
}

#[test]
fn singularity_free_torus_one_node_two_arcs_one_patch() {
    let mesh = shapes::torus(1.0, 0.4, 48, 20);
    let layout = layout_of(&mesh);
    check_valid("torus", &mesh, &layout);
    assert_eq!(layout.nodes.len(), 1);
    assert_eq!(layout.nodes[0].valence, 4);
    assert_eq!(layout.arcs.len(), 2);
    assert_eq!(layout.patches.len(), 1);
}

#[test]
fn demo_and_genus_two_give_valid_layouts() {
    for (name, mesh) in [("demo", shapes::demo()), ("genus 2", shapes::genus2(2))] {
        let layout = layout_of(&mesh);
        eprintln!(
            "{name}: {} nodes, {} arcs, {} patches, problems {:?}",
            layout.nodes.len(),
            layout.arcs.len(),
            layout.patches.len(),
            layout.checks.problems
        );
        check_valid(name, &mesh, &layout);
    }
}

#[test]
fn layout_does_not_depend_on_threads() {
    let mesh = shapes::demo();
    let in_pool = |threads: usize| crate::common::with_threads(threads, || layout_of(&mesh));
    let (a, b) = (in_pool(1), in_pool(3));
    assert_eq!(a.face_patch, b.face_patch);
    assert_eq!(a.arcs, b.arcs);
    assert_eq!(a.nodes, b.nodes);
}

/// The pipeline subdivides a surface too coarse for its loops: a cube of 12 triangles
/// (every vertex singular, no vertex between two singularities) gives no valid layout
/// as it is, and the cube's 8 nodes, 12 arcs and 6 patches once subdivided. A surface
/// fine enough is laid out in one attempt, as it is.
#[test]
fn the_pipeline_subdivides_a_surface_too_coarse_for_its_loops() {
    use dualloops::field::{FieldOptions, cross_field};
    use dualloops::pipeline::{PipelineOptions, loops_and_layout};

    let cube = shapes::sharp_box(DVec3::ONE, 1);
    assert_eq!(cube.n_faces(), 12);
    assert!(cube.signed_volume() > 0.0, "outward normals");
    let field = cross_field(&cube, &FieldOptions::default()).unwrap();
    assert_eq!(field.singularities().len(), 8);
    let run = loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap();
    assert_eq!(run.subdivisions, 1);
    assert!(!run.loops_along);
    check_valid("cube", &cube, &run.layout);
    assert_eq!(run.field.singularities().len(), 8);
    assert_eq!(run.layout.nodes.len(), 8);
    assert!(run.layout.nodes.iter().all(|n| n.valence == 3));
    assert_eq!(run.layout.arcs.len(), 12);
    assert_eq!(run.layout.patches.len(), 6);

    let demo = shapes::demo();
    let field = cross_field(&demo, &FieldOptions::default()).unwrap();
    let run = loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap();
    assert_eq!((run.subdivisions, run.attempts), (0, 1));
    check_valid("demo", &demo, &run.layout);
    // Without subdividing, the cube stays invalid (the budget is respected).
    let field = cross_field(&cube, &FieldOptions::default()).unwrap();
    let none = PipelineOptions {
        max_subdivisions: 0,
        ..PipelineOptions::default()
    };
    let run = loops_and_layout(field, &none, |_| {}).unwrap();
    assert_eq!(run.subdivisions, 0);
    assert!(!run.layout.checks.valid);
}

/// The nodes two of whose arcs leave along the same first edge: the arcs of a region
/// come from one shortest-path tree there (they share their path up to where they
/// part) instead of being disjoint.
fn nodes_with_shared_arcs(layout: &Layout) -> usize {
    let mut second: Vec<Vec<u32>> = vec![Vec::new(); layout.nodes.len()];
    for arc in &layout.arcs {
        let p = &arc.path;
        if p.len() < 2 {
            continue;
        }
        second[arc.nodes[0] as usize].push(p[1]);
        second[arc.nodes[1] as usize].push(p[p.len() - 2]);
    }
    for s in &mut second {
        s.sort_unstable();
    }
    second
        .iter()
        .filter(|s| s.windows(2).any(|w| w[0] == w[1]))
        .count()
}

/// Disjoint arcs wherever a region has room for them: tracing them one by one (without
/// the min-cost flow) left 10 of bumpy_cube's 90 nodes with arcs sharing their first
/// edges; with it, 2 of bumpy_cube's and 1 of rockerarm's 102 are left (nodes whose
/// vertex has fewer neighbours in the region than it has arcs, or regions of a few
/// vertices).
#[test]
#[ignore = "heavy: bumpy_cube and rockerarm, a minute or two; run by .ci/run"]
fn arcs_are_disjoint_where_regions_have_room() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    for (name, most) in [("bumpy_cube", 4), ("rockerarm", 3)] {
        let mesh = dualloops::mesh::io::load(&dir.join(format!("{name}.obj")))
            .unwrap()
            .mesh;
        let layout = layout_of(&mesh);
        assert!(layout.checks.valid, "{name}: {:?}", layout.checks.problems);
        let shared = nodes_with_shared_arcs(&layout);
        eprintln!(
            "{name}: {shared} of {} nodes with shared arcs",
            layout.nodes.len()
        );
        assert!(
            shared <= most,
            "{name}: {shared} nodes with shared arcs > {most}"
        );
    }
}

/// Distance of every vertex of the layout's surface to the nearest loop vertex (a vertex
/// in no region's interior), along edges: Bellman–Ford sweeps until nothing changes, the
/// slow and obviously right way.
fn distance_to_loops(layout: &Layout) -> Vec<f64> {
    let mesh = &layout.mesh;
    let arr = &layout.arrangement;
    let mut dist: Vec<f64> = (0..mesh.n_vertices() as u32)
        .map(|v| match arr.vertex_region(v) {
            Some(_) => f64::INFINITY,
            None => 0.0,
        })
        .collect();
    let mut changed = true;
    while changed {
        changed = false;
        for e in 0..mesh.n_edges() as u32 {
            let h = mesh.edge_halfedge(e);
            let (a, b) = (mesh.tail(h) as usize, mesh.head(h) as usize);
            let len = mesh.edge_length(e);
            for (from, to) in [(a, b), (b, a)] {
                if dist[from] + len < dist[to] {
                    dist[to] = dist[from] + len;
                    changed = true;
                }
            }
        }
    }
    dist
}

/// Singular nodes keep clear of the loops (`LayoutOptions::singular_node_clearance`):
/// a node sits at its singularity where that is at least the clearance times its
/// region's greatest distance from the loops away from them, and elsewhere at a vertex
/// of its region that is. With clearance 0 every one sits at its singularity, as in the
/// paper. Spot's loops pass close to many of its singularities, so some move; the
/// greedy leaves some of them together, and those regions' nodes start as
/// `LayoutOptions::crowded_node` says. (Rockerarm_5k served until the field at the
/// shape's scale let its loops separate every singularity.)
#[test]
fn singular_nodes_keep_clear_of_the_loops() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let mesh = dualloops::mesh::io::load(&dir.join("spot.obj"))
        .unwrap()
        .mesh;
    let (field, sep) = crate::common::separated(&mesh);
    for (clearance, crowded_node) in [
        (0.0, CrowdedNode::Last),
        (0.5, CrowdedNode::Last),
        (1.0, CrowdedNode::Last),
        (0.5, CrowdedNode::First),
        (0.5, CrowdedNode::Widest),
    ] {
        let options = LayoutOptions {
            singular_node_clearance: clearance,
            crowded_node,
            ..LayoutOptions::default()
        };
        let what = format!("clearance {clearance}, {crowded_node:?}");
        let layout = build_layout(&field, &sep.loops, &[], &options).unwrap();
        check_valid("spot", field.mesh(), &layout);
        let dist = distance_to_loops(&layout);
        let arr = &layout.arrangement;
        let mut widest = vec![0.0f64; layout.nodes.len()];
        for v in 0..layout.mesh.n_vertices() as u32 {
            if let Some(r) = arr.vertex_region(v) {
                widest[r as usize] = widest[r as usize].max(dist[v as usize]);
            }
        }
        let (mut moved, mut crowded) = (0, 0);
        for node in &layout.nodes {
            let region = &arr.regions()[node.region as usize];
            let tolerance = 1e-9 * widest[node.region as usize];
            // The refined surface keeps the field surface's vertices and their numbers.
            let vertex = |s: u32| field.singularities()[s as usize].vertex;
            let at = match region.singularities.as_slice() {
                [] => continue,
                [one] => vertex(*one),
                [first, .., last] => {
                    crowded += 1;
                    match crowded_node {
                        CrowdedNode::First => vertex(*first),
                        CrowdedNode::Last => vertex(*last),
                        CrowdedNode::Widest => {
                            assert!(
                                dist[node.vertex as usize]
                                    >= widest[node.region as usize] - tolerance,
                                "{what}: a crowded node off its region's widest vertex"
                            );
                            continue;
                        }
                    }
                }
            };
            let room = clearance * widest[node.region as usize];
            if dist[at as usize] >= room + tolerance {
                assert_eq!(node.vertex, at, "{what}: a node with room moved");
            } else if node.vertex != at {
                moved += 1;
                assert_eq!(
                    arr.vertex_region(node.vertex),
                    Some(node.region),
                    "{what}: a node left its region"
                );
                assert!(
                    dist[node.vertex as usize] >= room - tolerance,
                    "{what}: a node moved to {} < {room}",
                    dist[node.vertex as usize]
                );
            }
        }
        eprintln!("{what}: {moved} singular nodes moved, {crowded} crowded regions");
        assert!(crowded > 0, "no crowded region to test");
        if clearance == 0.0 {
            assert_eq!(moved, 0);
        } else {
            assert!(moved > 0, "{what}: no node moved");
        }
    }
}

/// A loop that crosses itself once on the surface (a figure eight) bounds two lobes with
/// one corner each: their nodes have valence 1 (index ¾), and the patch of the crossing
/// has the arc out of each lobe on two adjacent sides. That is a triangle folded round the
/// node, no quad: the layout says so and is not valid. (The quad mesh stage failed on
/// such a layout, "3 sides, not 4", found on fertility with a smoother field.)
#[test]
fn a_node_of_valence_one_makes_the_layout_invalid() {
    let (n_major, n_minor) = (48u32, 24u32);
    let mesh = shapes::torus(2.0, 0.8, n_major as usize, n_minor as usize);
    let field = dualloops::field::cross_field(&mesh, &Default::default()).unwrap();
    let at = |i: u32, j: u32| j * n_major + i;
    // Two 3 × 3 squares of the grid meeting at the corner x: the path goes round the
    // first leaving x southwards, comes back from the west, goes on east round the
    // second and comes back from the north, so its two passes at x cross.
    let (i, j) = (10, 10);
    let corners = [
        (i, j),
        (i, j - 3),
        (i - 3, j - 3),
        (i - 3, j),
        (i, j),
        (i + 3, j),
        (i + 3, j + 3),
        (i, j + 3),
        (i, j + 1),
    ];
    // Along the grid lines from corner to corner, one vertex at a time.
    let toward = |x: u32, to: u32| match x.cmp(&to) {
        std::cmp::Ordering::Less => x + 1,
        std::cmp::Ordering::Greater => x - 1,
        std::cmp::Ordering::Equal => x,
    };
    let mut path = vec![at(i, j)];
    for w in corners.windows(2) {
        let (mut a, mut b) = w[0];
        while (a, b) != w[1] {
            (a, b) = (toward(a, w[1].0), toward(b, w[1].1));
            path.push(at(a, b));
        }
    }
    for w in path.windows(2) {
        assert!(
            mesh.halfedge_between(w[0], w[1]).is_some(),
            "a mesh edge path"
        );
    }
    let singular: Vec<u32> = field.singularities().iter().map(|s| s.vertex).collect();
    assert!(path.iter().all(|v| !singular.contains(v)));
    let figure_eight = crate::common::bare_loop(path);
    let layout = build_layout(&field, &[figure_eight], &[], &LayoutOptions::default()).unwrap();
    let one: Vec<_> = layout.nodes.iter().filter(|n| n.valence == 1).collect();
    assert_eq!(one.len(), 2, "the two lobes: {:?}", layout.nodes);
    assert_eq!(layout.patches.len(), 1, "the crossing");
    let arcs = layout.patches[0].arcs;
    assert!(
        (0..4).any(|a| arcs[a] == arcs[(a + 1) % 4]),
        "an arc on two adjacent sides: {arcs:?}"
    );
    assert!(!layout.checks.all_patches_quads);
    assert!(!layout.checks.valid);
    assert!(
        layout
            .checks
            .problems
            .iter()
            .any(|p| matches!(p, LayoutProblem::RepeatedArc { patches: 1 })),
        "{:?}",
        layout.checks.problems
    );
}
