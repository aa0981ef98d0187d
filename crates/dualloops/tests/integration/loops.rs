//! Minimal admissible loops: known answers on a cylinder and a torus, closure on M4,
//! admissibility, parallel = serial.

use dualloops::DVec3;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::propagate::{Loop, LoopSearch, PropagationOptions, SearchScratch};

use crate::common::{nearest, sheet_direction};

/// Structural checks every loop must pass.
fn check_loop(setup: &Setup, lp: &Loop) {
    let mesh = setup.field.mesh();
    let n = lp.vertices.len();
    assert!(n >= 3);
    assert_eq!(lp.sheets.len(), n);
    for i in 0..n {
        let (a, b) = (lp.vertices[i], lp.vertices[(i + 1) % n]);
        let h = mesh
            .outgoing(a)
            .find(|&h| mesh.head(h) == b)
            .expect("consecutive loop vertices share an edge");
        assert!(
            !setup.covering.is_branch_point(a),
            "loop passes a singularity"
        );
        assert_eq!(
            setup.covering.step(h, lp.sheets[i]),
            lp.sheets[(i + 1) % n],
            "sheets must follow the covering (and close on M4)"
        );
    }
    // Each graph edge is admissible for the sheet the loop is on at its tail, and the
    // graph edges chain from the start back to it on M4.
    let mut cost = 0.0;
    let (mut v, mut s) = lp.start;
    for &e in &lp.graph_edges {
        assert_eq!(setup.graph.tail(e), v);
        assert_eq!(
            setup.graph.sheet(e),
            s,
            "edge used on a sheet it is not admissible for"
        );
        v = setup.graph.target(e);
        s = (s + setup.graph.transition(e)) % 4;
        cost += f64::from(setup.graph.weight(e));
    }
    assert_eq!((v, s), lp.start, "the graph edges close on M4");
    assert!((cost - lp.cost).abs() < 1e-6 * cost.max(1.0));
}

#[test]
fn cylinder_circumference_is_the_minimal_loop() {
    let radius = 1.0;
    let mesh = shapes::capped_cylinder(radius, 4.0, 48);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let v = nearest(mesh, DVec3::new(radius, 0.0, 0.0));
    let mut scratch = SearchScratch::default();
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut found = 0;
    for s in 0..4 {
        let d = sheet_direction(&setup, v, s);
        if d.z.abs() > 0.2 {
            continue; // the axial sheets
        }
        let lp = search
            .minimal_loop(v, s, f64::INFINITY, &mut scratch)
            .expect("a circumferential loop exists");
        check_loop(&setup, &lp);
        let circumference = std::f64::consts::TAU * radius;
        let len = lp.length(mesh);
        assert!(
            (len / circumference - 1.0).abs() < 0.02,
            "length {len} vs {circumference}"
        );
        assert!(
            (lp.cost / len - 1.0).abs() < 0.02,
            "cost {} vs length {len}",
            lp.cost
        );
        found += 1;
    }
    assert_eq!(found, 2, "two opposite circumferential directions");
}

#[test]
fn torus_minimal_loops_are_meridians_and_parallels() {
    let (big, small) = (2.0, 0.7);
    let mesh = shapes::torus_auto(big, small, 0.08);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    for p in [
        DVec3::new(big + small, 0.0, 0.0),
        DVec3::new(0.0, big - small, 0.0),
    ] {
        let v = nearest(mesh, p);
        let rho = mesh.position(v).truncate().length();
        for s in 0..4 {
            let lp = search
                .minimal_loop(v, s, f64::INFINITY, &mut scratch)
                .expect("loop");
            check_loop(&setup, &lp);
            let d = sheet_direction(&setup, v, s);
            let parallel = DVec3::new(-p.y, p.x, 0.0).normalize();
            let want = if d.dot(parallel).abs() > 0.7 {
                std::f64::consts::TAU * rho
            } else {
                std::f64::consts::TAU * small
            };
            let len = lp.length(mesh);
            assert!(
                (len / want - 1.0).abs() < 0.02,
                "sheet {s} at {p}: length {len} vs {want}"
            );
        }
    }
}

#[test]
fn parallel_search_equals_serial() {
    let mesh = shapes::demo();
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let starts: Vec<(u32, u8)> = (0..mesh.n_vertices() as u32)
        .step_by(97)
        .filter(|&v| !setup.covering.is_branch_point(v))
        .flat_map(|v| (0..4).map(move |s| (v, s)))
        .collect();
    let parallel = search.minimal_loops(&starts, f64::INFINITY);
    let mut scratch = SearchScratch::default();
    let mut some = 0;
    for (&(v, s), par) in starts.iter().zip(&parallel) {
        let serial = search.minimal_loop(v, s, f64::INFINITY, &mut scratch);
        assert_eq!(&serial, par);
        if let Some(lp) = &serial {
            check_loop(&setup, lp);
            some += 1;
        }
    }
    assert!(
        some > starts.len() / 2,
        "only {some} of {} searches found a loop",
        starts.len()
    );
}

#[test]
fn a_bound_below_the_minimum_finds_nothing() {
    let mesh = shapes::capped_cylinder(1.0, 4.0, 32);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let v = nearest(mesh, DVec3::new(1.0, 0.0, 0.0));
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    let best = (0..4)
        .filter_map(|s| search.minimal_loop(v, s, f64::INFINITY, &mut scratch))
        .map(|l| l.cost)
        .fold(f64::INFINITY, f64::min);
    assert!(best.is_finite());
    for s in 0..4 {
        assert!(
            search
                .minimal_loop(v, s, best * 0.99, &mut scratch)
                .is_none()
        );
    }
}

use crate::common::{Setup, setup};

use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::propagate::Obstacles;

fn path(lp: &Loop) -> PathRef<'_> {
    PathRef::closed(&lp.vertices).with_sheets(&lp.sheets)
}

#[test]
fn greedy_loops_never_cross_on_m2() {
    let mut meshes = vec![("demo", shapes::demo()), ("genus 2", shapes::genus2(2))];
    if let Some(dir) = crate::common::meshes_dir() {
        for name in ["rockerarm_5k.obj", "fertility_9k.obj", "kitten.obj"] {
            meshes.push((
                name,
                dualloops::mesh::io::load(&dir.join(name)).unwrap().mesh,
            ));
        }
    }
    let mut transversal = 0;
    for (i, (name, mesh)) in meshes.iter().enumerate() {
        let (found, crossings) = uncrossed_loops(name, &setup(mesh), 10, 1000 + i as u64, true);
        assert_eq!(found, 10, "{name}: only {found} loops found");
        transversal += crossings;
    }
    // Loops on different M2 sheets do cross: the arrangement is not trivially apart.
    assert!(transversal > 0);
}

#[test]
fn the_checker_sees_a_deliberate_crossing() {
    let (big, small) = (2.0, 0.7);
    let mesh = shapes::torus_auto(big, small, 0.1);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    let v = nearest(mesh, DVec3::new(big + small, 0.0, 0.0));
    let a = search
        .minimal_loop(v, 0, f64::INFINITY, &mut scratch)
        .unwrap();
    let b = search
        .minimal_loop(v, 1, f64::INFINITY, &mut scratch)
        .unwrap();
    // A meridian and a parallel: one crossing on M, none on M2 (different lines).
    let c = count_crossings(mesh, path(&a), path(&b)).unwrap();
    assert_eq!((c.on_m, c.on_m2), (1, 0));
    // Put b on a's M2 sheet by hand: now they cross on M2, and the checker says so.
    let shifted: Vec<u8> = b.sheets.iter().map(|s| (s + 1) % 4).collect();
    let c = count_crossings(
        mesh,
        path(&a),
        PathRef::closed(&b.vertices).with_sheets(&shifted),
    )
    .unwrap();
    assert_eq!(c.on_m2, 1);
    // And a search that must avoid a cannot produce b on that sheet.
    let mut obstacles = Obstacles::new(mesh, PropagationOptions::default().k_ring);
    obstacles.add_loop(mesh, &a);
    let constrained = search.avoiding(&obstacles);
    for s in 0..4 {
        let w = nearest(mesh, DVec3::new(0.0, big + small, 0.0));
        if let Some(lp) = constrained.minimal_loop(w, s, f64::INFINITY, &mut scratch) {
            let c = count_crossings(mesh, path(&a), path(&lp)).unwrap();
            assert_eq!(c.on_m2, 0, "sheet {s}");
        }
    }
}

/// Minimal loops from random starts, checked one by one: structurally valid and, by the
/// independent checker, free of self crossings on M2 (the search resolves them, paper
/// section 5.1.1). With `greedy`, each loop is added as an obstacle for the next (as in
/// a greedy arrangement) and must not cross the ones before on M2 either. Returns how
/// many loops were found and how often they cross each other on M (transversally).
fn uncrossed_loops(
    name: &str,
    setup: &Setup,
    count: usize,
    seed: u64,
    greedy: bool,
) -> (usize, usize) {
    let mesh = setup.field.mesh();
    let loops = crate::common::random_loops(setup, count, seed, greedy);
    let mut on_m = 0;
    for (k, lp) in loops.iter().enumerate() {
        check_loop(setup, lp);
        let own = count_self_crossings(mesh, path(lp)).expect("valid loop");
        let (v, s) = lp.start;
        assert_eq!(
            own.on_m2, 0,
            "{name} seed {seed}: loop {k} (from ({v}, {s})) crosses itself on M2"
        );
        if greedy {
            for (i, other) in loops[..k].iter().enumerate() {
                let c = count_crossings(mesh, path(lp), path(other)).expect("valid loops");
                assert_eq!(
                    c.on_m2,
                    0,
                    "{name} seed {seed}: loop {} crosses loop {i} on M2",
                    k + 1
                );
                on_m += c.on_m;
            }
        }
    }
    (loops.len(), on_m)
}

#[test]
fn found_loops_have_no_self_crossings_on_m2() {
    // Without resolving, these meshes and seeds give loops that cross themselves on M2
    // (genus 2 seeds 1-3, fertility_9k seed 2, kitten seeds 1-2, spot seeds 1 and 3).
    let mut meshes = vec![("demo", shapes::demo()), ("genus 2", shapes::genus2(2))];
    if let Some(dir) = crate::common::meshes_dir() {
        for name in ["fertility_9k.obj", "kitten.obj", "spot.obj"] {
            meshes.push((
                name,
                dualloops::mesh::io::load(&dir.join(name)).unwrap().mesh,
            ));
        }
    }
    for (name, mesh) in &meshes {
        let setup = setup(mesh);
        for seed in 1..=3 {
            let (greedy, _) = uncrossed_loops(name, &setup, 25, seed, true);
            assert_eq!(greedy, 25, "{name} seed {seed}: only {greedy} greedy loops");
            let (free, _) = uncrossed_loops(name, &setup, 40, 100 + seed, false);
            assert_eq!(free, 40, "{name} seed {seed}: only {free} loops");
        }
    }
}

/// Searches skipping the nodes outside the start's return class
/// ([`LoopSearch::within`]) find exactly the loops of the full searches, with obstacles
/// kept apart or not, unbounded and bounded.
#[test]
fn return_classes_leave_searches_unchanged() {
    use dualloops::propagate::ReturnClasses;
    on_search_cases(|name, setup, apart| {
        let mesh = setup.field.mesh();
        let mut obstacles = Obstacles::new(mesh, setup.graph.k_ring()).keep_apart(apart);
        let mut scratch = SearchScratch::default();
        let mut pruned = 0;
        // Loops added greedily from a fixed sweep of starts, checking the starts at
        // every fifth vertex against each new set of obstacles.
        for round in 0..3 {
            let search = LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&obstacles);
            let classes: ReturnClasses = search.return_classes();
            let within = search.within(&classes);
            let mut next = None;
            for v in (round..mesh.n_vertices() as u32).step_by(5) {
                for s in 0..4 {
                    let full = search.minimal_loop(v, s, f64::INFINITY, &mut scratch);
                    let fast = within.minimal_loop(v, s, f64::INFINITY, &mut scratch);
                    assert_eq!(full, fast, "{name} apart={apart} round {round} ({v}, {s})");
                    if classes.component(4 * v + u32::from(s)).is_none() {
                        pruned += 1;
                        assert!(full.is_none());
                    }
                    if let Some(lp) = &full {
                        let bound = lp.cost * 1.01;
                        assert_eq!(
                            search.minimal_loop(v, s, bound, &mut scratch),
                            within.minimal_loop(v, s, bound, &mut scratch),
                        );
                        if next.is_none() && obstacles.admits(mesh, lp) {
                            next = Some(lp.clone());
                        }
                    }
                }
            }
            let Some(lp) = next else { break };
            obstacles.add_loop(mesh, &lp);
        }
        eprintln!("{name} apart={apart}: {pruned} starts on no cycle");
    });
}

/// Runs `f` on the demo and a genus-2 surface, each with loops kept apart and not.
fn on_search_cases(mut f: impl FnMut(&str, &Setup, bool)) {
    for (name, mesh) in [("demo", shapes::demo()), ("genus 2", shapes::genus2(2))] {
        let setup = setup(&mesh);
        for apart in [true, false] {
            f(name, &setup, apart);
        }
    }
}

/// A planar `w` × `w` grid at integer coordinates, vertex `y * w + x`.
fn flat_grid(w: u32) -> TriMesh {
    let mut positions = Vec::new();
    for y in 0..w {
        for x in 0..w {
            positions.push(DVec3::new(f64::from(x), f64::from(y), 0.0));
        }
    }
    let mut triangles = Vec::new();
    for y in 0..w - 1 {
        for x in 0..w - 1 {
            let (a, b) = (y * w + x, y * w + x + 1);
            let (c, d) = (b + w, a + w);
            triangles.extend([[a, b, c], [a, c, d]]);
        }
    }
    TriMesh::new(positions, triangles).expect("a grid is a valid mesh")
}

fn loop_of(vertices: Vec<u32>, sheets: Vec<u8>) -> Loop {
    Loop {
        start: (vertices[0], sheets[0]),
        vertices,
        sheets,
        graph_edges: Vec::new(),
        corners: vec![0],
        cost: 1.0,
    }
}

#[test]
fn a_loop_kept_apart_may_cross_itself_but_not_touch_or_overlap() {
    let w = 10;
    let mesh = flat_grid(w);
    let g = |x: u32, y: u32| y * w + x;
    let c = g(5, 5);
    let apart = Obstacles::new(&mesh, 2).keep_apart(true);
    let along = Obstacles::new(&mesh, 2);
    // A figure eight through c: around the cell north-east of c, then the one
    // south-west of it. It crosses itself at c, first heading east (sheet 0), then
    // south: a quarter turn clockwise, sheet 3.
    let eight = vec![c, g(6, 5), g(6, 6), g(5, 6), c, g(5, 4), g(4, 4), g(4, 5)];
    let mut sheets = vec![0u8; 8];
    sheets[4..].fill(3);
    assert!(apart.admits_itself(&mesh, &loop_of(eight.clone(), sheets.clone())));
    // Heading south on sheet 1 (north): the crossing turns against the field.
    let mut against = sheets.clone();
    against[4..].fill(1);
    assert!(!apart.admits_itself(&mesh, &loop_of(eight.clone(), against)));
    // The same crossing on one M2 sheet (0 and 2 are one M2 sheet).
    let mut same = sheets.clone();
    same[4..].fill(2);
    assert!(!apart.admits_itself(&mesh, &loop_of(eight.clone(), same)));
    // Both lobes counter-clockwise: they touch at c and do not cross.
    let touching = vec![c, g(6, 5), g(6, 6), g(5, 6), c, g(4, 5), g(4, 4), g(5, 4)];
    assert!(!apart.admits_itself(&mesh, &loop_of(touching.clone(), sheets.clone())));
    // Twice around one square: every edge run over twice.
    let square = [g(2, 2), g(3, 2), g(3, 3), g(2, 3)];
    let twice: Vec<u32> = square.iter().chain(&square).copied().collect();
    let mut twice_sheets = vec![0u8; 8];
    twice_sheets[4..].fill(1);
    assert!(!apart.admits_itself(&mesh, &loop_of(twice.clone(), twice_sheets.clone())));
    // Out and back along a shared edge, the passes at its ends on different sheets.
    let shared = vec![
        c,
        g(6, 5),
        g(6, 6),
        g(5, 6),
        c,
        g(6, 5),
        g(7, 5),
        g(7, 4),
        g(6, 4),
        g(5, 4),
    ];
    let mut shared_sheets = vec![0u8; 10];
    shared_sheets[4..].fill(1);
    assert!(!apart.admits_itself(&mesh, &loop_of(shared.clone(), shared_sheets.clone())));
    // A simple loop is always fine; without keeping apart, everything is.
    assert!(apart.admits_itself(&mesh, &loop_of(square.to_vec(), vec![0; 4])));
    for (v, s) in [
        (eight, sheets.clone()),
        (touching, sheets.clone()),
        (twice, twice_sheets),
        (shared, shared_sheets),
    ] {
        assert!(along.admits_itself(&mesh, &loop_of(v, s)));
    }
}

/// Kept searches ([`SearchCache`]) answer as new searches do: on seeded random
/// sequences of obstacle sets (loops added and removed, kept apart or not), starts and
/// bounds, every answer the cache gives (a loop, nothing, or nothing from the start's
/// floor) is the fresh search's, and the traced search finds what the plain one does.
#[test]
fn kept_searches_answer_as_new_ones() {
    use crate::common::Rng;
    use dualloops::propagate::{Known, SearchCache, Traced};
    on_search_cases(|name, setup, apart| {
        let mesh = setup.field.mesh();
        let k = setup.graph.k_ring();
        let starts: Vec<(u32, u8)> = (0..mesh.n_vertices() as u32)
            .step_by(7)
            .flat_map(|v| [(v, 0), (v, 1)])
            .collect();
        // A pool of loops that may be obstacles together, added greedily.
        let mut pool: Vec<Loop> = Vec::new();
        let mut scratch = SearchScratch::default();
        for &(v, s) in &starts {
            let mut obstacles = Obstacles::new(mesh, k).keep_apart(apart);
            for l in &pool {
                obstacles.add_loop(mesh, l);
            }
            let search = LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&obstacles);
            if let Some(lp) = search.minimal_loop(v, s, f64::INFINITY, &mut scratch)
                && obstacles.admits(mesh, &lp)
            {
                pool.push(lp);
            }
            if pool.len() == 5 {
                break;
            }
        }
        assert!(pool.len() >= 2, "{name}: {} loops", pool.len());
        let mut cache = SearchCache::new(mesh, k);
        let mut rng = Rng(17 + u64::from(apart));
        let (mut answered, mut floored, mut searched) = (0, 0, 0);
        let mut costs: Vec<f64> = vec![1.0];
        let mut with = vec![false; pool.len()];
        for step in 0..300 {
            // Now and then a loop added or removed.
            if rng.below(4) == 0 {
                let i = rng.below(pool.len());
                with[i] = !with[i];
            }
            let chosen: Vec<Loop> = (0..pool.len())
                .filter(|&i| with[i])
                .map(|i| pool[i].clone())
                .collect();
            let mut obstacles = Obstacles::new(mesh, k).keep_apart(apart);
            for l in &chosen {
                obstacles.add_loop(mesh, l);
            }
            let ids = cache.obstacle_ids(mesh, &chosen);
            let search = LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&obstacles);
            // Few starts, so that they repeat.
            let (v, s) = starts[rng.below(12)];
            let bound = match rng.below(3) {
                0 => f64::INFINITY,
                _ => costs[rng.below(costs.len())] * (0.6 + 0.8 * rng.unit()),
            };
            let fresh = search.minimal_loop(v, s, bound, &mut scratch);
            let at = format!("{name} apart={apart} step {step} ({v}, {s}) bound {bound}");
            match cache.lookup(&obstacles, &ids, v, s, bound) {
                Known::Answer(answer) => {
                    answered += 1;
                    assert_eq!(answer, fresh, "{at}");
                }
                known if known.rules_out(bound) => {
                    floored += 1;
                    assert_eq!(fresh, None, "{at}: ruled out by the floor");
                }
                _ => {
                    searched += 1;
                    let traced = search.minimal_loop_traced(v, s, bound, &mut scratch);
                    let Traced::Searched(found) = traced else {
                        assert_eq!(fresh, None, "{at}: refused early");
                        continue;
                    };
                    assert_eq!(found.as_ref().map(|f| &f.0), fresh.as_ref(), "{at}");
                    let settled = scratch.settled().to_vec();
                    assert!(settled.contains(&v), "{at}: the start is settled");
                    let kept = found.as_ref().map(|(lp, c)| (lp, *c));
                    cache.store(&ids, v, s, bound, kept, settled);
                }
            }
            if let Some(lp) = &fresh {
                costs.push(lp.cost);
            }
        }
        eprintln!(
            "{name} apart={apart}: {answered} answered, {floored} ruled out, {searched} \
             searched"
        );
        assert!(
            answered > 0,
            "{name} apart={apart}: the cache answered nothing"
        );
    });
}
