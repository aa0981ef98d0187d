//! The quad mesh refined from the layout: a closed quad manifold with the surface's
//! Euler characteristic, on the surface, with the layout's irregular nodes as its only
//! irregular vertices, whose traced base complex is the layout; resolution scaling.

use crate::common::quads::{
    area_edge_length, check_quad_mesh, check_quads, point_triangle_distance,
};
use dualloops::DVec3;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::optimize::{OptimizeOptions, OptimizedLayout, initial_fidelity, optimize};
use dualloops::pipeline::{LayoutRun, PipelineOptions, loops_and_layout, quad_mesh_of_run};
use dualloops::primal::{CrowdedNode, Layout, LayoutOptions};
use dualloops::quadmesh::{
    QuadMesh, QuadMeshOptions, closest_point_near, default_edge_length, quad_mesh,
};
use dualloops::separate::SeparationOptions;

fn run(mesh: &TriMesh) -> LayoutRun {
    let field = cross_field(mesh, &FieldOptions::default()).unwrap();
    loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap()
}

/// The layout of `mesh` and its quad mesh with the default edge length and options.
fn default_quads(mesh: &TriMesh) -> (LayoutRun, QuadMesh) {
    let run = run(mesh);
    let options = QuadMeshOptions::default();
    let edge = default_edge_length(&run.layout, mesh.n_faces(), &options);
    let quads = quad_mesh(&run.layout, edge, &options).unwrap();
    (run, quads)
}

#[test]
fn rounded_cube_gives_six_grids_with_eight_valence_three_corners() {
    let mesh = shapes::rounded_box(DVec3::ONE, 0.25, 8);
    let (run, quads) = default_quads(&mesh);
    let report = check_quad_mesh("rounded cube", &mesh, &run.layout, &quads, 0);
    assert_eq!(report.irregular.len(), 8);
    assert!(report.irregular.iter().all(|&(_, k)| k == 3));
    assert_eq!(report.base_complex_patches, 6);
    // Three loops, each one resolution: every patch n_a × n_b of two of them.
    assert_eq!(quads.loop_resolution.len(), 3);
    // Each two of them cross twice: 2 (r0 r1 + r1 r2 + r2 r0) quads.
    let r = &quads.loop_resolution;
    assert_eq!(
        quads.quads.len() as u32,
        2 * (r[0] * r[1] + r[1] * r[2] + r[2] * r[0])
    );
}

#[test]
fn singularity_free_torus_is_one_grid() {
    let mesh = shapes::torus(1.0, 0.4, 48, 16);
    let (run, quads) = default_quads(&mesh);
    let report = check_quad_mesh("torus", &mesh, &run.layout, &quads, 0);
    let [a, b] = [quads.loop_resolution[0], quads.loop_resolution[1]];
    assert_eq!(quads.quads.len() as u32, a * b);
    assert!(report.irregular.is_empty());
}

#[test]
fn halving_the_edge_length_quadruples_the_quads() {
    let mesh = shapes::demo();
    let run = run(&mesh);
    let options = QuadMeshOptions::default();
    let l = default_edge_length(&run.layout, mesh.n_faces(), &options);
    let coarse = quad_mesh(&run.layout, l, &options).unwrap();
    let fine = quad_mesh(&run.layout, l / 2.0, &options).unwrap();
    check_quad_mesh("demo", &mesh, &run.layout, &coarse, 0);
    // Finer grids of the same patches are sheared more where a patch's shape is far
    // from a rectangle: the relaxation untangles them too.
    check_quad_mesh("demo fine", &mesh, &run.layout, &fine, 0);
    let ratio = fine.quads.len() as f64 / coarse.quads.len() as f64;
    assert!((ratio - 4.0).abs() <= 0.3 * 4.0, "ratio {ratio}");
    // The default edge length gives about half the surface's triangle count.
    let target = mesh.n_faces() as f64 / 2.0;
    let got = coarse.quads.len() as f64;
    assert!(
        (got / target - 1.0).abs() < 0.15,
        "{got} quads for {target}"
    );
}

#[test]
fn bad_edge_lengths_and_invalid_layouts_are_errors() {
    let mesh = shapes::demo();
    let run = run(&mesh);
    for l in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(quad_mesh(&run.layout, l, &QuadMeshOptions::default()).is_err());
    }
    let mut invalid = run.layout.clone();
    invalid.checks.valid = false;
    assert!(quad_mesh(&invalid, 1.0, &QuadMeshOptions::default()).is_err());
}

#[test]
fn relaxation_keeps_quads_valid_and_does_not_depend_on_threads() {
    let mesh = shapes::demo();
    let run = run(&mesh);
    let l = area_edge_length(&mesh);
    let none = QuadMeshOptions::unrelaxed();
    let raw = quad_mesh(&run.layout, l, &none).unwrap();
    let relaxed = quad_mesh(&run.layout, l, &QuadMeshOptions::default()).unwrap();
    // Before relaxation the structure is already right (corners may be inverted).
    let before = check_quads("demo raw", &run.layout, &raw);
    assert_eq!(before.euler, mesh.euler_characteristic());
    check_quad_mesh("demo relaxed", &mesh, &run.layout, &relaxed, 0);
    assert_eq!(
        raw.quads, relaxed.quads,
        "relaxation changes no combinatorics"
    );
    let (q0, q1) = (
        raw.quality(&run.layout.mesh),
        relaxed.quality(&run.layout.mesh),
    );
    assert!(
        q1.scaled_jacobian_mean >= q0.scaled_jacobian_mean - 1e-3,
        "relaxation made quads worse on average: {q0:?} → {q1:?}"
    );
    let one = crate::common::with_threads(1, || {
        quad_mesh(&run.layout, l, &QuadMeshOptions::default()).unwrap()
    });
    assert_eq!(one.positions, relaxed.positions);
}

/// The walk to the closest surface point agrees with a brute-force search over every
/// triangle, for points just off the surface near their anchor.
#[test]
fn closest_point_walk_matches_brute_force() {
    let mut rng = crate::common::Rng(7);
    for mesh in [
        shapes::rounded_box(DVec3::new(1.0, 0.7, 0.5), 0.2, 6),
        shapes::icosphere(1.0, 3),
    ] {
        let edge = mesh.mean_edge_length();
        for _ in 0..300 {
            let f = rng.below(mesh.n_faces()) as u32;
            let [a, b, c] = mesh.triangle_positions(f);
            let (u, v) = (rng.unit(), rng.unit());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let on = a + u * (b - a) + v * (c - a);
            let jitter = DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
            let p = on + 0.3 * edge * jitter;
            let (q, g) = closest_point_near(&mesh, f, p);
            let brute = (0..mesh.n_faces() as u32)
                .map(|h| {
                    let [a, b, c] = mesh.triangle_positions(h);
                    crate::common::quads::point_triangle_distance(p, a, b, c)
                })
                .fold(f64::INFINITY, f64::min);
            let [a, b, c] = mesh.triangle_positions(g);
            let on_g = crate::common::quads::point_triangle_distance(q, a, b, c);
            assert!(on_g < 1e-12, "the point is not on its triangle");
            assert!(
                (p.distance(q) - brute).abs() <= 1e-12 * (1.0 + brute),
                "walk {} vs brute force {brute}",
                p.distance(q)
            );
        }
    }
}

/// No smoothing at all: only `sweeps` sweeps of the local untangling and `rounds`
/// rounds of the variational one.
fn untangling_only(sweeps: u32, rounds: u32) -> QuadMeshOptions {
    QuadMeshOptions {
        untangle_sweeps: sweeps,
        foldover_rounds: rounds,
        ..QuadMeshOptions::unrelaxed()
    }
}

/// The untangling alone, on the grid as placed (whose patches far from rectangles shear
/// it into inverted corners): it never makes the worst corner worse (each move is kept
/// only if no corner around the vertex drops below the worst one), and it removes most
/// of the inverted corners without any smoothing.
#[test]
fn untangling_never_lowers_the_worst_corner_and_removes_inversions() {
    let mesh = shapes::demo();
    let run = run(&mesh);
    let l = area_edge_length(&mesh) / 2.0;
    let only = |sweeps: u32| untangling_only(sweeps, 0);
    let raw = quad_mesh(&run.layout, l, &only(0)).unwrap();
    let raw_report = check_quads("demo raw", &run.layout, &raw);
    assert!(
        raw_report.inverted_corners > 0,
        "the test needs a tangled grid"
    );
    let mut worst = raw.quality(&run.layout.mesh).scaled_jacobian_min;
    let mut inverted = raw_report.inverted_corners;
    for sweeps in [1, 5, 200] {
        let untangled = quad_mesh(&run.layout, l, &only(sweeps)).unwrap();
        assert_eq!(
            untangled.quads, raw.quads,
            "untangling changes no combinatorics"
        );
        let report = check_quads("demo untangled", &run.layout, &untangled);
        let min = untangled.quality(&run.layout.mesh).scaled_jacobian_min;
        assert!(
            min >= worst,
            "{sweeps} sweeps: worst corner {worst} → {min}"
        );
        assert!(report.inverted_corners <= inverted, "{sweeps} sweeps");
        assert!(report.surface_distance <= 1e-9);
        worst = min;
        inverted = report.inverted_corners;
    }
    assert!(
        inverted * 4 <= raw_report.inverted_corners,
        "{inverted} of {} inverted corners left",
        raw_report.inverted_corners
    );
}

/// The variational untangling alone (nothing else of the relaxation) opens every
/// inverted corner of the placed grid on the demo surface at half the edge length, keeps
/// the combinatorics, and keeps every vertex on the surface.
#[test]
fn variational_untangling_alone_opens_the_placed_grid() {
    let mesh = shapes::demo();
    let run = run(&mesh);
    let l = area_edge_length(&mesh) / 2.0;
    let only = |rounds: u32| untangling_only(0, rounds);
    let raw = quad_mesh(&run.layout, l, &only(0)).unwrap();
    let raw_report = check_quads("demo raw", &run.layout, &raw);
    assert!(
        raw_report.inverted_corners > 0,
        "the test needs a tangled grid"
    );
    let untangled = quad_mesh(&run.layout, l, &only(40)).unwrap();
    assert_eq!(
        untangled.quads, raw.quads,
        "untangling changes no combinatorics"
    );
    let report = check_quads("demo untangled", &run.layout, &untangled);
    assert_eq!(
        report.inverted_corners, 0,
        "{} of {} inverted corners left",
        report.inverted_corners, raw_report.inverted_corners
    );
    assert!(report.surface_distance <= 1e-9);
    // The regions around the inverted corners are untangled in parallel: one worker
    // (one after another) and three give the same mesh, to the bit.
    let with = |threads| {
        crate::common::with_threads(threads, || quad_mesh(&run.layout, l, &only(40)).unwrap())
    };
    let (one, three) = (with(1), with(3));
    assert_eq!(one.positions, three.positions);
    assert_eq!(one.anchors, three.anchors);
    assert_eq!(one.positions, untangled.positions);
}

/// The quads' Dirichlet energy: squared distances between all six corner pairs of every
/// quad (a pair in two quads counts twice).
fn dirichlet_energy(quads: &QuadMesh) -> f64 {
    let mut e = 0.0;
    for q in &quads.quads {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (q[i] as usize, q[j] as usize);
                e += quads.positions[a].distance_squared(quads.positions[b]);
            }
        }
    }
    e
}

/// The global smoothing (one sparse solve per step) against the obviously right slow
/// way to the same energy's minimum on the surface: thousands of sweeps moving each
/// vertex in turn to the weighted mean of its pair partners, in its tangent plane, then
/// onto the surface. Both start from the grid as placed; the solve must land about as
/// low, well below the start, with the combinatorics unchanged and every vertex on the
/// surface.
#[test]
fn global_smoothing_reaches_the_energy_of_many_local_sweeps() {
    // Not the demo: its layout is one patch wound round the ring, whose grid slides
    // along the ring at almost no cost. On this genus-2 layout the default 20 steps stop
    // 2.4 % above the sweeps' minimum (the local sweeps after them do the rest); 40 get
    // within the 2 % asked.
    let mesh = shapes::genus2(3);
    let run = run(&mesh);
    let surface = &run.layout.mesh;
    let l = area_edge_length(&mesh);
    let only_global = |steps: u32| QuadMeshOptions {
        global_steps: steps,
        ..QuadMeshOptions::unrelaxed()
    };
    let raw = quad_mesh(&run.layout, l, &only_global(0)).unwrap();
    let global = quad_mesh(&run.layout, l, &only_global(40)).unwrap();
    assert_eq!(
        global.quads, raw.quads,
        "smoothing changes no combinatorics"
    );
    let report = check_quads("genus 2 global", &run.layout, &global);
    assert!(report.surface_distance <= 1e-9);
    // The slow way: Gauss–Seidel on the stationarity condition.
    let mut slow = raw.clone();
    let mut partners: Vec<Vec<(usize, f64)>> = vec![Vec::new(); slow.n_vertices()];
    for q in &slow.quads {
        for i in 0..4 {
            for j in 0..4 {
                if i != j {
                    partners[q[i] as usize].push((q[j] as usize, 1.0));
                }
            }
        }
    }
    for _ in 0..3000 {
        for (v, partners) in partners.iter().enumerate() {
            let (sum, weight) = partners.iter().fold((DVec3::ZERO, 0.0), |(s, w), &(u, x)| {
                (s + x * slow.positions[u], w + x)
            });
            let p = slow.positions[v];
            let normal = surface.face_normal(slow.anchors[v]);
            let d = sum / weight - p;
            let (q, f) =
                closest_point_near(surface, slow.anchors[v], p + d - normal * normal.dot(d));
            slow.positions[v] = q;
            slow.anchors[v] = f;
        }
    }
    let (e_raw, e_global, e_slow) = (
        dirichlet_energy(&raw),
        dirichlet_energy(&global),
        dirichlet_energy(&slow),
    );
    eprintln!("energy: placed {e_raw:.4}, global {e_global:.4}, 3000 sweeps {e_slow:.4}");
    assert!(e_global < 0.9 * e_raw, "{e_raw} → {e_global}");
    assert!(
        (e_global - e_slow).abs() <= 0.02 * e_slow,
        "global {e_global} vs sweeps {e_slow}"
    );
}

/// Per node its region, valence and singularity; per arc its loop and nodes; patches.
type Combinatorics = (Vec<(u32, u32, Option<u32>)>, Vec<(u32, [u32; 2])>, usize);

/// The combinatorics of a layout.
fn combinatorics(layout: &Layout) -> Combinatorics {
    let nodes = layout
        .nodes
        .iter()
        .map(|n| (n.region, n.valence, n.singularity))
        .collect();
    let arcs = layout.arcs.iter().map(|a| (a.loop_id, a.nodes)).collect();
    (nodes, arcs, layout.patches.len())
}

/// Where the quad mesh folds, the same loops are laid out again with the crowded
/// regions' nodes started otherwise, and the best quad mesh is kept. Spot's greedy
/// loops (unpruned) with those nodes at their regions' first singularities fold a
/// corner (a survey of the small shared meshes found it); the search finds an embedding with none, of the same layout.
/// Where nothing folds (the demo), it is the plain quad mesh, and the layout is left
/// alone.
#[test]
fn a_folded_quad_mesh_is_refined_from_another_embedding_of_the_layout() {
    let plain_options = QuadMeshOptions::default();
    let mesh = shapes::demo();
    let mut demo = run(&mesh);
    let edge = area_edge_length(&mesh);
    let plain = quad_mesh(&demo.layout, edge, &plain_options).unwrap();
    let embedding = |l: &Layout| (l.nodes.clone(), l.arcs.clone(), l.face_patch.clone());
    let before = embedding(&demo.layout);
    let searched =
        quad_mesh_of_run(&mut demo, &LayoutOptions::default(), edge, &plain_options).unwrap();
    assert_eq!(plain.positions, searched.positions);
    assert!(
        before == embedding(&demo.layout),
        "the demo's layout changed"
    );

    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let mesh = io::load(&dir.join("spot.obj")).unwrap().mesh;
    let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
    // The greedy's loops alone: with pruning and swapping, no small shared mesh folds a
    // corner at any crowded-node start (fold_survey example), so the fixture is the
    // arrangement before them.
    let options = PipelineOptions {
        separation: SeparationOptions {
            prune: false,
            swap_trials: 0,
            ..SeparationOptions::default()
        },
        layout: LayoutOptions {
            crowded_node: CrowdedNode::First,
            ..LayoutOptions::default()
        },
        ..PipelineOptions::default()
    };
    let mut run = loops_and_layout(field, &options, |_| {}).unwrap();
    let edge = area_edge_length(&mesh);
    let plain = quad_mesh(&run.layout, edge, &plain_options).unwrap();
    let folded = plain.quality(&run.layout.mesh).inverted_corners;
    assert!(
        folded > 0,
        "spot's crowded nodes at their first singularities fold no corner now"
    );
    let before = combinatorics(&run.layout);
    let quads = quad_mesh_of_run(&mut run, &options.layout, edge, &plain_options).unwrap();
    assert_eq!(before, combinatorics(&run.layout), "the same layout");
    let report = check_quad_mesh("spot searched", &mesh, &run.layout, &quads, 0);
    eprintln!(
        "spot: {folded} inverted corners with the nodes at the first singularities, {} after \
         the search",
        report.inverted_corners
    );
}

// ------------------------------------------------------------- the optimized layout

/// The optimized layout (paper 5.4) of `mesh`'s default run, and the run.
fn optimized(mesh: &TriMesh) -> (LayoutRun, OptimizedLayout) {
    let run = run(mesh);
    let (optimized, _) = optimize(
        &run.layout,
        &run.field,
        mesh.n_faces(),
        &OptimizeOptions::default(),
    )
    .unwrap();
    (run, optimized)
}

/// The distance from `p` to the nearest triangle of `mesh` and that triangle's normal,
/// by brute force.
fn nearest_triangle(mesh: &TriMesh, p: DVec3) -> (f64, DVec3) {
    (0..mesh.n_faces() as u32)
        .map(|f| {
            let [a, b, c] = mesh.triangle_positions(f);
            (point_triangle_distance(p, a, b, c), mesh.face_normal(f))
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .unwrap()
}

/// Whether segments `ab` and `cd`, projected on the plane normal to `n`, cross at a
/// point inside both (not at an end).
fn segments_cross(a: DVec3, b: DVec3, c: DVec3, d: DVec3, n: DVec3) -> bool {
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let flat = |p: DVec3| (p.dot(u), p.dot(v));
    let [a, b, c, d] = [a, b, c, d].map(flat);
    let orient = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
    };
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// The optimized layout's own invariants: arcs on the surface, from node to node, not
/// crossing each other; every triangle in one patch, each patch's triangles connected.
fn check_optimized(name: &str, run: &LayoutRun, opt: &OptimizedLayout) {
    let (layout, mesh) = (&run.layout, &run.layout.mesh);
    let (lo, hi) = mesh.bounding_box();
    let tol = 1e-6 * lo.distance(hi);
    assert_eq!(opt.nodes.len(), layout.nodes.len(), "{name}: nodes");
    assert_eq!(opt.arcs.len(), layout.arcs.len(), "{name}: arcs");
    for (k, p) in opt.nodes.iter().enumerate() {
        let (d, _) = nearest_triangle(mesh, *p);
        assert!(d <= tol, "{name}: node {k} is {d} off the surface");
    }
    // Segments with the normal of the surface at their middle.
    let mut segments = Vec::new();
    for (a, line) in opt.arcs.iter().enumerate() {
        let arc = &layout.arcs[a];
        assert!(line.len() >= 2, "{name}: arc {a} has {} points", line.len());
        assert_eq!(
            line[0], opt.nodes[arc.nodes[0] as usize],
            "{name}: arc {a} start"
        );
        assert_eq!(
            line[line.len() - 1],
            opt.nodes[arc.nodes[1] as usize],
            "{name}: arc {a} end"
        );
        for (i, p) in line.iter().enumerate() {
            let (d, _) = nearest_triangle(mesh, *p);
            assert!(d <= tol, "{name}: arc {a} point {i} is {d} off the surface");
        }
        for (i, w) in line.windows(2).enumerate() {
            let (_, n) = nearest_triangle(mesh, 0.5 * (w[0] + w[1]));
            segments.push((a, i, w[0], w[1], n));
        }
    }
    // Crossings, between segments near each other (the plane test is meaningless
    // between far-apart parts of the surface).
    for (x, &(a, i, p, q, n)) in segments.iter().enumerate() {
        for &(b, j, r, s, _) in &segments[x + 1..] {
            if a == b && i.abs_diff(j) <= 1 {
                continue;
            }
            let reach = p.distance(q).max(r.distance(s));
            if (0.5 * (p + q)).distance(0.5 * (r + s)) > reach {
                continue;
            }
            assert!(
                !segments_cross(p, q, r, s, n),
                "{name}: arc {a} segment {i} crosses arc {b} segment {j}"
            );
        }
    }
    // Every triangle in exactly one patch, and each patch's triangles one piece.
    let n = layout.patches.len();
    assert_eq!(
        opt.face_patch.len(),
        mesh.n_faces(),
        "{name}: a patch per triangle"
    );
    assert!(
        opt.face_patch.iter().all(|&p| (p as usize) < n),
        "{name}: a triangle in no patch"
    );
    let mut area = vec![0.0; n];
    for (f, &p) in opt.face_patch.iter().enumerate() {
        area[p as usize] += mesh.face_area(f as u32);
    }
    let total: f64 = area.iter().sum();
    assert!(
        (total - mesh.area()).abs() <= 1e-9 * mesh.area(),
        "{name}: areas"
    );
    for p in 0..n as u32 {
        let faces: Vec<u32> = (0..mesh.n_faces() as u32)
            .filter(|&f| opt.face_patch[f as usize] == p)
            .collect();
        assert!(!faces.is_empty(), "{name}: patch {p} has no triangle");
        let mut seen = std::collections::HashSet::from([faces[0]]);
        let mut stack = vec![faces[0]];
        while let Some(f) = stack.pop() {
            for g in mesh.face_neighbours(f) {
                if opt.face_patch[g as usize] == p && seen.insert(g) {
                    stack.push(g);
                }
            }
        }
        assert_eq!(seen.len(), faces.len(), "{name}: patch {p} is in pieces");
    }
}

#[test]
fn optimized_arcs_lie_on_the_surface_join_their_nodes_and_do_not_cross() {
    for (name, mesh) in [
        (
            "rounded box",
            shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8),
        ),
        ("genus 2", shapes::genus2(3)),
        ("torus", shapes::torus(1.0, 0.4, 48, 16)),
        ("ellipsoid", shapes::ellipsoid(1.0, 0.7, 0.5, 12)),
    ] {
        let (run, opt) = optimized(&mesh);
        assert!(run.layout.checks.valid, "{name}: the layout is valid");
        check_optimized(name, &run, &opt);
    }
}

#[test]
fn optimized_rounded_box_has_six_patches_with_right_corners_and_smooth_arcs() {
    let mesh = shapes::rounded_box(DVec3::ONE, 0.25, 16);
    let (run, opt) = optimized(&mesh);
    check_optimized("rounded box", &run, &opt);
    assert_eq!(run.layout.patches.len(), 6);
    // Its corners are valence-3 nodes: 120° is ideal there.
    let initial = initial_fidelity(&run.layout);
    let f = opt.fidelity;
    assert!(f.corner_angle_deviation_deg_mean < 5.0, "{f:?}");
    assert!(f.arc_turning_deg_mean < 5.0, "{f:?}");
    assert!(
        f.corner_angle_deviation_deg_mean < initial.corner_angle_deviation_deg_mean
            && f.arc_turning_deg_mean < initial.arc_turning_deg_mean,
        "{f:?} against the initial {initial:?}"
    );
}

#[test]
fn optimized_layout_does_not_depend_on_threads() {
    let mesh = shapes::genus2(3);
    let run = run(&mesh);
    let go = || {
        optimize(
            &run.layout,
            &run.field,
            mesh.n_faces(),
            &OptimizeOptions::default(),
        )
        .unwrap()
        .0
    };
    let one = crate::common::with_threads(1, go);
    let two = crate::common::with_threads(2, go);
    assert_eq!(one.nodes, two.nodes);
    assert_eq!(one.arcs, two.arcs);
    assert_eq!(one.face_patch, two.face_patch);
}
