//! Singularity separation: known answers on the rounded cube and the torus, the greedy's
//! max-first order, and the region checks on the shared meshes.

use crate::common::quads::check_quad_mesh;
use crate::common::setup;
use dualloops::DVec3;
use dualloops::arrange::Arrangement;
use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::field::CrossField;
use dualloops::field::{FieldOptions, cross_field};
use dualloops::mesh::io;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::pipeline::{PipelineOptions, loops_and_layout, quad_mesh_of_run};
use dualloops::quadmesh;
use dualloops::separate::{Separation, SeparationOptions, separate};

/// The separation of a setup's field with `options`.
fn separate_with(s: &crate::common::Setup, options: &SeparationOptions) -> Separation {
    separate(&s.field, &s.covering, &s.graph, options).unwrap()
}

fn run(mesh: &TriMesh) -> (CrossField, Separation) {
    crate::common::separated(mesh)
}

/// The checks every separation must pass: M2-simple (independent checker), exact
/// intersections, every region a disc, Theorem 4.1 on every region.
fn check_arrangement(name: &str, field: &CrossField, sep: &Separation) {
    let mesh = field.mesh();
    let path = |i: usize| {
        let l = &sep.loops[i];
        PathRef::closed(&l.vertices).with_sheets(&l.sheets)
    };
    let mut on_m = 0;
    for i in 0..sep.loops.len() {
        let own = count_self_crossings(mesh, path(i)).unwrap();
        assert_eq!(own.on_m2, 0, "{name}: loop {i}");
        on_m += own.on_m;
        for j in 0..i {
            let c = count_crossings(mesh, path(i), path(j)).unwrap();
            assert_eq!(c.on_m2, 0, "{name}: loops {i} and {j} cross on M2");
            on_m += c.on_m;
        }
    }
    // The arrangement's intersections are exactly the checker's crossings (this caught
    // transversal loops sharing edges).
    assert_eq!(
        sep.arrangement.intersections(),
        on_m,
        "{name}: intersections"
    );
    let arr = &sep.arrangement;
    check_sides(name, mesh, sep);
    check_crossing_turns(name, mesh, sep);
    for (r, region) in arr.regions().iter().enumerate() {
        assert!(
            region.is_disc(),
            "{name}: region {r} has χ = {}",
            region.euler
        );
        assert!(
            region.valence_matches_index(),
            "{name}: region {r}: {region:?}"
        );
    }
}

/// Every crossing of two passes at a vertex turns with the field: the pass heading in
/// the direction of M4 sheet s + 1 (a quarter turn counter-clockwise of s) crosses the
/// one on sheet s from its right to its left. Read off the ring order of the mesh, not
/// the search's side flags.
fn check_crossing_turns(name: &str, mesh: &TriMesh, sep: &Separation) {
    let rank = |v: u32, w: u32| mesh.outgoing(v).position(|h| mesh.head(h) == w).unwrap();
    let passes = |l: u32, v: u32| {
        let lp = &sep.loops[l as usize];
        let n = lp.vertices.len();
        (0..n).filter(move |&i| lp.vertices[i] == v).map(move |i| {
            let prev = rank(v, lp.vertices[(i + n - 1) % n]);
            let next = rank(v, lp.vertices[(i + 1) % n]);
            (i, prev, next, lp.sheets[i] % 4)
        })
    };
    for &(v, a, b) in sep.arrangement.crossings() {
        for (i, ap, an, sa) in passes(a, v) {
            for (j, bp, bn, sb) in passes(b, v) {
                if a == b && j <= i {
                    continue;
                }
                // Counter-clockwise from the outgoing edge to the incoming one is left.
                let left = |r: usize| {
                    if an < ap {
                        r > an && r < ap
                    } else {
                        r > an || r < ap
                    }
                };
                if left(bp) == left(bn) {
                    continue;
                }
                let quarter = (4 + sb - sa) % 4;
                assert!(
                    quarter % 2 == 1 && (quarter == 1) == left(bn),
                    "{name}: loops {a} and {b} cross at vertex {v} against the field \
                     (sheets {sa} and {sb})"
                );
            }
        }
    }
}

/// [`check_arrangement`], and every singularity in its own region.
fn check(name: &str, field: &CrossField, sep: &Separation) {
    check_arrangement(name, field, sep);
    let unseparated = sep.arrangement.unseparated_singularity_pairs();
    assert_eq!(unseparated, 0, "{name}: unseparated singularities");
}

#[test]
fn rounded_cube_three_loops_eight_triangular_regions() {
    let (field, sep) = run(&shapes::rounded_box(DVec3::ONE, 0.25, 8));
    assert_eq!(field.singularities().len(), 8);
    eprintln!("{:?}", sep.stats);
    check("rounded cube", &field, &sep);
    assert_eq!(sep.loops.len(), 3);
    let regions = sep.arrangement.regions();
    assert_eq!(regions.len(), 8);
    for r in regions {
        assert_eq!(r.singularities.len(), 1);
        assert_eq!(r.corners, 3, "each bounded by 3 loop segments");
    }
}

#[test]
fn singularity_free_torus_two_loops_one_disc() {
    let (field, sep) = run(&shapes::torus(1.0, 0.4, 48, 20));
    assert!(field.singularities().is_empty());
    eprintln!("{:?}", sep.stats);
    check("torus", &field, &sep);
    assert_eq!(sep.loops.len(), 2);
    assert_eq!(sep.arrangement.regions().len(), 1);
    assert_eq!(sep.arrangement.regions()[0].corners, 4);
}

#[test]
fn the_greedy_adds_the_largest_candidate_first() {
    let s = setup(&shapes::rounded_box(DVec3::new(1.4, 1.0, 0.7), 0.2, 8));
    // The greedy alone: pruning and swapping would change the loops after the picks.
    let greedy_only = SeparationOptions {
        prune: false,
        swap_trials: 0,
        ..SeparationOptions::default()
    };
    let sep = separate_with(&s, &greedy_only);
    let field = s.field;
    check("box", &field, &sep);
    assert!(!sep.stats.picks.is_empty());
    for (k, &(cost, runner_up)) in sep.stats.picks.iter().enumerate() {
        assert!(
            cost >= runner_up,
            "pick {k}: {cost} < another candidate's {runner_up}"
        );
        assert_eq!(cost, sep.loops[k].cost);
    }
}

/// What an arrangement lacks, least is best, counted independently of the greedy's own
/// count: regions that are no disc, singularity pairs sharing a region, discs against
/// Theorem 4.1.
fn lacks(arr: &Arrangement) -> (usize, usize, usize) {
    let regions = arr.regions();
    let pairs = regions
        .iter()
        .map(|r| r.singularities.len() * r.singularities.len().saturating_sub(1) / 2)
        .sum();
    (
        regions.iter().filter(|r| r.euler != 1).count(),
        pairs,
        regions
            .iter()
            .filter(|r| r.euler == 1 && 4 - r.corners as i32 != r.index_quarters)
            .count(),
    )
}

/// Pruning and swapping after the greedy (paper section 6: redundant loops removed):
/// the arrangement lacks nothing the greedy's lacked and has no more intersections,
/// and none of its loops can be left out without it lacking more (each one left out in
/// turn: the slow, obvious check of the pruning). The loops are still M2-simple.
#[test]
fn pruned_loops_keep_the_separation_with_fewer_intersections() {
    let mut meshes = vec![
        (
            "box".to_string(),
            shapes::rounded_box(DVec3::new(1.4, 1.0, 0.7), 0.2, 8),
        ),
        ("genus2".to_string(), shapes::genus2(2)),
    ];
    if let Some(dir) = crate::common::meshes_dir() {
        for name in ["3holes", "rockerarm_5k", "fertility_9k", "block"] {
            let mesh = io::load(&dir.join(format!("{name}.obj"))).unwrap().mesh;
            meshes.push((name.to_string(), mesh));
        }
    }
    let greedy_only = SeparationOptions {
        prune: false,
        swap_trials: 0,
        ..SeparationOptions::default()
    };
    let mut changed = 0;
    for (name, mesh) in &meshes {
        let s = setup(mesh);
        let before = separate_with(&s, &greedy_only);
        let after = separate_with(&s, &SeparationOptions::default());
        let (b, a) = (&before.arrangement, &after.arrangement);
        eprintln!(
            "{name}: {} loops, {} intersections -> {} loops, {} intersections \
             (pruned {}, swapped {})",
            before.loops.len(),
            b.intersections(),
            after.loops.len(),
            a.intersections(),
            after.stats.pruned,
            after.stats.swapped,
        );
        let (lb, la) = (lacks(b), lacks(a));
        assert!(
            la.0 <= lb.0 && la.1 <= lb.1 && la.2 <= lb.2,
            "{name}: lacks {la:?}, the greedy's {lb:?}"
        );
        assert!(a.intersections() <= b.intersections(), "{name}");
        assert_eq!(
            after.stats.pruned + after.stats.swapped > 0,
            after.loops != before.loops,
            "{name}: the stats say what changed"
        );
        changed += usize::from(after.loops != before.loops);
        check_arrangement(name, &s.field, &after);
        for i in 0..after.loops.len() {
            let rest: Vec<_> = (0..after.loops.len())
                .filter(|&j| j != i)
                .map(|j| after.loops[j].clone())
                .collect();
            let without = Arrangement::new(s.field.mesh(), s.field.singularities(), &rest).unwrap();
            let lw = lacks(&without);
            assert!(
                lw.0 > la.0 || lw.1 > la.1 || lw.2 > la.2,
                "{name}: loop {i} is not needed ({lw:?} without it, {la:?} with)"
            );
        }
    }
    if meshes.len() > 2 {
        assert!(changed > 0, "no mesh had a loop pruned or swapped");
    }
}

/// Loops added for a patch count (`min_intersections`): the count is reached within a
/// quarter, the arrangement lacks nothing the plain one did not (M2-simple, every
/// region a disc, Theorem 4.1), and asking for more gives no fewer intersections.
#[test]
fn refining_reaches_the_intersections_asked_and_keeps_the_layout_valid() {
    let s = setup(&shapes::rounded_box(DVec3::new(1.4, 1.0, 0.7), 0.2, 12));
    let plain = separate_with(&s, &SeparationOptions::default());
    let mut last = plain.arrangement.intersections();
    for target in [20, 40, 80] {
        let options = SeparationOptions {
            min_intersections: target,
            ..SeparationOptions::default()
        };
        let sep = separate_with(&s, &options);
        let got = sep.arrangement.intersections();
        eprintln!(
            "box: {target} asked, {got} intersections from {} loops ({} added)",
            sep.loops.len(),
            sep.stats.refined
        );
        assert!(4 * got.abs_diff(target) <= target, "{target} asked, {got}");
        assert!(got >= last, "{target} asked: {got} < {last}");
        assert_eq!(sep.loops.len(), plain.loops.len() + sep.stats.refined);
        assert_eq!(&sep.loops[..plain.loops.len()], &plain.loops[..]);
        check("refined box", &s.field, &sep);
        last = got;
    }
}

/// Shared meshes whose singularities are not all separated yet, with how many pairs
/// share a region at most, and why. The test says when one starts to separate.
const UNSEPARATED: [(&str, usize, &str); 6] = [
    ("casting", 5, KEPT_APART),
    ("double_torus", 2, KEPT_APART),
    ("fertility", 2, KEPT_APART),
    ("kitten", 2, KEPT_APART),
    ("rockerarm", 2, KEPT_APART),
    ("spot", 3, KEPT_APART),
];

/// Shared meshes whose quad mesh (features off, as here) keeps inverted corners, with
/// how many at most. Casting's field at the shape's scale gives a layout whose quad
/// mesh folds one corner with features off (scaled Jacobian −0.056); with its features
/// on, as the program runs it, none (0.067).
const INVERTED_CORNERS: [(&str, usize); 1] = [("casting", 1)];

/// Why loops kept apart leave pairs unseparated.
const KEPT_APART: &str = "loops kept apart (SeparationOptions::keep_loops_apart) cannot \
    pass between some close singularities, or were taken by earlier, longer loops; \
    running along each other, they would separate all but ±¼ dipoles";

/// The shared meshes up to 45,000 faces (elk and botijo, the two larger ones, are
/// measured by the `separation_table` and `layout_table` examples and the program:
/// their minutes of loop searches and quad relaxation would not fit the test budget).
#[test]
#[ignore = "heavy: the shared meshes up to 45K faces, minutes; run by .ci/run"]
fn shared_meshes_separate_into_discs() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let strict = std::env::var_os("DUALLOOPS_SURVEY").is_none();
    let mut checked = 0;
    for path in crate::common::obj_files(&dir) {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mesh = io::load(&path).unwrap().mesh;
        if mesh.n_faces() > 45_000 || !mesh.is_closed() {
            continue;
        }
        let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
        let n_singularities = field.singularities().len();
        // The whole pipeline: loops and layout, on the surface subdivided if needed.
        let options = PipelineOptions::default();
        let mut run = loops_and_layout(field, &options, |_| {}).unwrap();
        // The quad mesh refined from it (issue 7's checks on every shared mesh), as the
        // program builds it: where corners fold, the layout may be laid out again.
        let quad_options = quadmesh::QuadMeshOptions::default();
        let edge = quadmesh::default_edge_length(&run.layout, mesh.n_faces(), &quad_options);
        let quads = quad_mesh_of_run(&mut run, &options.layout, edge, &quad_options)
            .unwrap_or_else(|e| panic!("{name}: quad mesh: {e}"));
        let (field, sep, layout) = (&run.field, &run.separation, &run.layout);
        assert_eq!(field.singularities().len(), n_singularities, "{name}");
        let unseparated = sep.arrangement.unseparated_singularity_pairs();
        eprintln!(
            "{name}: {n_singularities} singularities, {} loops, {} regions, {unseparated} \
             unseparated pairs, subdivided {} times",
            sep.loops.len(),
            sep.arrangement.regions().len(),
            run.subdivisions,
        );
        check_arrangement(&name, field, sep);
        match UNSEPARATED.iter().find(|(n, _, _)| *n == name) {
            Some((_, most, why)) => {
                eprintln!("  unseparated: {why}");
                assert!(
                    !strict || unseparated > 0,
                    "{name} now separates: drop it from UNSEPARATED"
                );
                assert!(
                    !strict || unseparated <= *most,
                    "{name}: {unseparated} unseparated pairs"
                );
            }
            None if strict => assert_eq!(unseparated, 0, "{name}: unseparated pairs"),
            None => {}
        }
        let c = &layout.checks;
        eprintln!("  layout: valid {}, problems {:?}", c.valid, c.problems);
        assert_eq!(
            layout.patches.len(),
            sep.arrangement.intersections(),
            "{name}"
        );
        assert!(
            c.dual_consistent,
            "{name}: layout not dual to the arrangement"
        );
        assert!(c.all_patches_quads, "{name}: a patch without four arcs");
        let chi = mesh.euler_characteristic();
        assert_eq!(c.euler_characteristic, chi, "{name}: V − E + F");
        // The issue asks for a valid layout on every shared mesh.
        assert!(c.valid, "{name}: layout not valid: {:?}", c.problems);
        // Every triangle in one patch, and so the patches' areas add up to the surface's
        // (the layout's triangles subdivide the input's).
        let in_patches: f64 = layout.patches.iter().map(|p| p.area).sum();
        let relative = (in_patches - mesh.area()).abs() / mesh.area();
        assert!(relative < 1e-9, "{name}: patch areas off by {relative:e}");
        assert!(
            layout
                .face_patch
                .iter()
                .all(|&p| (p as usize) < layout.patches.len()),
            "{name}: a triangle in no patch"
        );
        // The issue asks for no inverted corner on any shared mesh.
        let allowed = match INVERTED_CORNERS.iter().find(|(n, _)| *n == name) {
            _ if !strict => usize::MAX,
            Some(&(_, most)) => most,
            None => 0,
        };
        let q = check_quad_mesh(&name, &mesh, layout, &quads, allowed);
        let quality = quads.quality(&layout.mesh);
        eprintln!(
            "  quad mesh: {} quads, {} inverted corners, scaled Jacobian min {:.3} mean {:.3}, \
             base complex {} patches (layout {})",
            quads.quads.len(),
            q.inverted_corners,
            quality.scaled_jacobian_min,
            quality.scaled_jacobian_mean,
            q.base_complex_patches,
            layout.patches.len()
        );
        checked += 1;
    }
    assert!(checked >= 16, "only {checked} shared meshes checked");
}

/// The same loops whatever the number of threads (the parallel candidate searches share
/// a bound, which must not change the choice).
/// Searches answered from earlier ones (`reuse_searches`, the default) leave the
/// separation exactly as searching every time: the loops, the counts and the
/// arrangement, on shapes with loops kept apart and not, and on small shared meshes
/// (block has feature curves).
#[test]
fn reused_searches_change_no_loop() {
    let mut meshes = vec![
        ("demo".to_string(), shapes::demo(), true),
        ("genus2".to_string(), shapes::genus2(2), true),
        (
            "box".to_string(),
            shapes::rounded_box(DVec3::new(1.4, 1.0, 0.7), 0.2, 8),
            false,
        ),
    ];
    if let Some(dir) = crate::common::meshes_dir() {
        for name in ["3holes", "block", "rockerarm_5k"] {
            let mesh = io::load(&dir.join(format!("{name}.obj"))).unwrap().mesh;
            meshes.push((name.to_string(), mesh, false));
        }
    }
    for (name, mesh, both) in &meshes {
        let s = setup(mesh);
        for apart in [true, false].into_iter().take(if *both { 2 } else { 1 }) {
            let options = SeparationOptions {
                keep_loops_apart: apart,
                ..SeparationOptions::default()
            };
            let fresh = SeparationOptions {
                reuse_searches: false,
                ..options.clone()
            };
            let (a, b) = (separate_with(&s, &options), separate_with(&s, &fresh));
            assert!(!a.loops.is_empty(), "{name}");
            assert_eq!(a.loops, b.loops, "{name} apart={apart}");
            assert_eq!(a.stats, b.stats, "{name} apart={apart}");
            assert_eq!(
                a.arrangement.intersections(),
                b.arrangement.intersections(),
                "{name} apart={apart}"
            );
        }
    }
}

#[test]
fn separation_does_not_depend_on_threads() {
    let mesh = shapes::demo();
    let s = setup(&mesh);
    let in_pool = |threads: usize| {
        crate::common::with_threads(threads, || separate_with(&s, &SeparationOptions::default()))
    };
    let (one, three) = (in_pool(1), in_pool(3));
    assert!(!one.loops.is_empty());
    assert_eq!(one.loops, three.loops);
    assert_eq!(one.stats, three.stats);
}

/// Along a loop between two intersections the regions on its left and on its right do not
/// change: a consistency check of the arrangement's strand order and vertex cells, read
/// through the gaps beside each strand.
fn check_sides(name: &str, mesh: &TriMesh, sep: &Separation) {
    let arr = &sep.arrangement;
    // Where each strand sits on its edge.
    let mut position = std::collections::HashMap::new();
    for e in 0..mesh.n_edges() as u32 {
        for (j, (l, seg)) in arr.edge_strands(e).enumerate() {
            position.insert((l, seg), (e, j));
        }
    }
    let crossed: std::collections::HashSet<(u32, u32)> = arr
        .crossings()
        .iter()
        .flat_map(|&(v, a, b)| [(a, v), (b, v)])
        .collect();
    for (l, lp) in sep.loops.iter().enumerate() {
        let n = lp.vertices.len();
        let sides = |i: usize| {
            let (e, j) = position[&(l as u32, i as u32)];
            let h = mesh.edge_halfedge(e);
            let along = mesh.tail(h) == lp.vertices[i];
            let (left, right) = (arr.gap_region(e, j), arr.gap_region(e, j + 1));
            if along { (left, right) } else { (right, left) }
        };
        for i in 0..n {
            // Segment i enters vertex i + 1; the next one leaves it.
            let v = lp.vertices[(i + 1) % n];
            if crossed.contains(&(l as u32, v)) {
                continue;
            }
            assert_eq!(
                sides(i),
                sides((i + 1) % n),
                "{name}: loop {l} changes sides at vertex {v} without an intersection"
            );
        }
    }
}
