//! Dual paths on surfaces with boundary (issue 28): the exits of the boundary, known
//! minimal paths on a plate, an annulus and an open cylinder, the structure every path
//! must have, and the search against brute force (Bellman–Ford on the lifted graph with
//! the same rules).

use crate::common::{Setup, nearest, setup, sheet_direction};

use dualloops::DVec3;
use dualloops::crossing::{PathRef, count_crossings};
use dualloops::mesh::shapes;
use dualloops::propagate::{BoundaryExits, BoundaryPath, LoopSearch, Obstacles, SearchScratch};

fn exits_of(setup: &Setup) -> BoundaryExits {
    BoundaryExits::new(&setup.field, &setup.covering, setup.graph.k_ring())
}

/// The structure every path must have: an edge path on M4 whose sheets follow the
/// covering, inside but for its two ends, which are exits in the path's direction (the
/// first one walked backwards); graph edges chaining from the start to the two ends on
/// the sheets they are admissible for, with the cost their weights add up to.
fn check_path(name: &str, setup: &Setup, exits: &BoundaryExits, path: &BoundaryPath) {
    let mesh = setup.field.mesh();
    let n = path.vertices.len();
    assert!(n >= 2, "{name}: a path of {n} vertices");
    assert_eq!(path.sheets.len(), n, "{name}");
    for i in 0..n - 1 {
        let (a, b) = (path.vertices[i], path.vertices[i + 1]);
        let h = mesh
            .halfedge_between(a, b)
            .unwrap_or_else(|| panic!("{name}: vertices {a} and {b} share no half-edge"));
        assert_eq!(
            setup.covering.step(h, path.sheets[i]),
            path.sheets[i + 1],
            "{name}: the sheets follow the covering"
        );
    }
    for (i, &v) in path.vertices.iter().enumerate() {
        let end = i == 0 || i == n - 1;
        assert_eq!(
            mesh.is_boundary_vertex(v),
            end,
            "{name}: vertex {i} of {n} ({v}) on the boundary"
        );
        assert!(!setup.covering.is_branch_point(v), "{name}: a branch point");
    }
    let [first, last] = path.ends();
    assert!(exits.is_exit(last, path.sheets[n - 1]), "{name}: leaves");
    assert!(
        exits.is_exit(first, (path.sheets[0] + 2) % 4),
        "{name}: enters"
    );
    let mut cost = 0.0;
    let (v0, s0) = path.start;
    for (edges, sheet, end) in [
        (&path.forward, s0, last),
        (&path.backward, (s0 + 2) % 4, first),
    ] {
        let (mut v, mut s) = (v0, sheet);
        for &e in edges {
            assert_eq!(setup.graph.tail(e), v, "{name}");
            assert_eq!(setup.graph.sheet(e), s, "{name}: admissible");
            v = setup.graph.target(e);
            s = (s + setup.graph.transition(e)) % 4;
            cost += f64::from(setup.graph.weight(e));
        }
        assert_eq!(v, end, "{name}: the graph edges end where the path does");
        assert!(exits.is_exit(v, s), "{name}");
    }
    assert!(
        (cost - path.cost).abs() < 1e-6 * cost.max(1.0),
        "{name}: cost"
    );
}

/// The minimal path through the centre of a square plate, on each sheet, runs straight
/// across to the opposite side: its length is the plate's width (up to the staircase
/// of mesh edges), and its ends are on the two sides it points at.
#[test]
fn a_plate_is_crossed_straight() {
    let size = 2.0;
    let mesh = shapes::square_plate(size, 16);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let exits = exits_of(&setup);
    // Every boundary vertex but the four corners has exactly one exit.
    let boundary = (0..mesh.n_vertices() as u32)
        .filter(|&v| mesh.is_boundary_vertex(v))
        .count();
    assert_eq!(exits.count(), boundary - 4);
    let v = nearest(mesh, DVec3::ZERO);
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    for s in 0..4 {
        let path = search
            .minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
            .expect("a path across");
        check_path("plate", &setup, &exits, &path);
        let d = sheet_direction(&setup, v, s);
        let [a, b] = path.ends().map(|w| mesh.position(w));
        // The path leaves where sheet s points and enters on the opposite side.
        assert!((b.dot(d) - size / 2.0).abs() < 1e-9, "leaves at {b}");
        assert!((a.dot(d) + size / 2.0).abs() < 1e-9, "enters at {a}");
        assert!((b - a).dot(d) > 0.999 * size, "straight across: {a} → {b}");
        // Up to the staircase of mesh edges: within a band about the straight line.
        let side = mesh.face_normal(0).cross(d);
        let offset = side.dot(mesh.position(v));
        for &w in &path.vertices {
            let off = side.dot(mesh.position(w)) - offset;
            assert!(off.abs() < 0.1 * size, "sheet {s}: {off} off the line");
        }
        let length = path.edge_path_length(mesh);
        assert!(
            length < 1.3 * size,
            "sheet {s}: a path of length {length} across a plate of width {size}"
        );
    }
    // No path from a start on the boundary.
    let rim = nearest(mesh, DVec3::new(size / 2.0, 0.0, 0.0));
    assert!(
        search
            .minimal_path(rim, 0, &exits, f64::INFINITY, &mut scratch)
            .is_none()
    );
}

/// On an annulus the radial sheets give the path from the inner circle to the outer
/// one; the paths of the two radial sheets are one curve walked both ways.
#[test]
fn an_annulus_is_crossed_radially() {
    let (inner, outer) = (1.0, 2.0);
    let mesh = shapes::annulus(inner, outer, 48);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let exits = exits_of(&setup);
    let v = nearest(mesh, DVec3::new(0.0, 1.5, 0.0));
    let p = mesh.position(v);
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    let mut radial = Vec::new();
    for s in 0..4 {
        let d = sheet_direction(&setup, v, s);
        if d.dot(p.normalize()).abs() < 0.9 {
            continue; // a tangential sheet
        }
        let path = search
            .minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
            .expect("a radial path");
        check_path("annulus", &setup, &exits, &path);
        let radii = path.ends().map(|w| mesh.position(w).length());
        let outward = d.dot(p) > 0.0;
        let (enters, leaves) = if outward {
            (inner, outer)
        } else {
            (outer, inner)
        };
        assert!(
            (radii[0] - enters).abs() < 1e-6,
            "enters at r = {}",
            radii[0]
        );
        assert!(
            (radii[1] - leaves).abs() < 1e-6,
            "leaves at r = {}",
            radii[1]
        );
        let length = path.edge_path_length(mesh);
        assert!(
            length < 1.25 * (outer - inner),
            "a radial path of length {length}"
        );
        radial.push(path);
    }
    assert_eq!(radial.len(), 2, "two radial sheets");
    assert!((radial[0].cost - radial[1].cost).abs() < 1e-4 * radial[0].cost);
    let mut reversed = radial[1].vertices.clone();
    reversed.reverse();
    assert_eq!(radial[0].vertices, reversed, "one curve, both ways");
}

/// On an open cylinder the axial path runs from rim to rim; a bound below its cost
/// finds nothing, and the cost is below any bound that finds it.
#[test]
fn an_open_cylinder_is_crossed_along_its_axis() {
    let (radius, height) = (1.0, 3.0);
    let mesh = shapes::open_cylinder(radius, height, 40);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let exits = exits_of(&setup);
    let v = nearest(mesh, DVec3::new(radius, 0.0, 0.1));
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    let s = (0..4)
        .find(|&s| sheet_direction(&setup, v, s).z > 0.9)
        .expect("an axial sheet");
    let path = search
        .minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
        .expect("an axial path");
    check_path("cylinder", &setup, &exits, &path);
    let [a, b] = path.ends().map(|w| mesh.position(w));
    assert!((a.z + height / 2.0).abs() < 1e-9 && (b.z - height / 2.0).abs() < 1e-9);
    assert!(path.edge_path_length(mesh) < 1.2 * height);
    let found = search.minimal_path(v, s, &exits, path.cost * 1.001, &mut scratch);
    assert_eq!(
        found.as_ref(),
        Some(&path),
        "the same path under a bound above it"
    );
    assert!(
        search
            .minimal_path(v, s, &exits, path.cost * 0.999, &mut scratch)
            .is_none()
    );
}

/// A closed surface has no exits and no paths.
#[test]
fn a_closed_surface_has_no_paths() {
    let mesh = shapes::demo();
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let exits = exits_of(&setup);
    assert_eq!(exits.count(), 0);
    let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let mut scratch = SearchScratch::default();
    let v = (0..mesh.n_vertices() as u32)
        .find(|&v| !setup.covering.is_branch_point(v))
        .expect("a regular vertex");
    for s in 0..4 {
        assert!(
            search
                .minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
                .is_none()
        );
    }
}

/// The cheapest way out of the surface from every lifted vertex, by Bellman–Ford on
/// the lifted graph with the front's rules: no boundary vertex entered but on its exit
/// sheet, no support through a boundary vertex, nothing continued from an exit, and
/// no way out at vertex `avoid`.
fn brute_force_exit_costs(setup: &Setup, exits: &BoundaryExits, avoid: Option<u32>) -> Vec<f64> {
    let mesh = setup.field.mesh();
    let graph = &setup.graph;
    let n = 4 * mesh.n_vertices();
    // cost[node]: cheapest way out from node, computed backwards by relaxation.
    let mut cost = vec![f64::INFINITY; n];
    let mut support = Vec::new();
    let mut edges = Vec::new();
    for v in 0..mesh.n_vertices() as u32 {
        if mesh.is_boundary_vertex(v) {
            continue; // fronts never leave a boundary vertex
        }
        for s in 0..4u8 {
            for e in graph.edges(v, s) {
                support.clear();
                graph.support(e, &mut support);
                if support
                    .iter()
                    .skip(1)
                    .any(|&h| mesh.is_boundary_vertex(mesh.tail(h)))
                {
                    continue;
                }
                let t = graph.target(e);
                let ts = (s + graph.transition(e)) % 4;
                if mesh.is_boundary_vertex(t) && (!exits.is_exit(t, ts) || Some(t) == avoid) {
                    continue;
                }
                edges.push((4 * v + u32::from(s), 4 * t + u32::from(ts), e));
            }
        }
    }
    let exit_node = |m: u32| exits.is_exit(m / 4, (m % 4) as u8);
    for _ in 0..n {
        let mut changed = false;
        for &(from, to, e) in &edges {
            let w = f64::from(graph.weight(e));
            let via = if exit_node(to) {
                w
            } else {
                w + cost[to as usize]
            };
            if via < cost[from as usize] - 1e-12 {
                cost[from as usize] = via;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    cost
}

/// Against brute force on small open shapes: the minimal path's cost is the cheapest
/// way out in direction s plus the cheapest in direction s + 2 that does not leave
/// where the first half does, at every start tried, and a path is found exactly where
/// both exist. (The front sums weights in `f32`.)
#[test]
fn minimal_paths_cost_what_brute_force_says() {
    let shapes = [
        ("plate", shapes::square_plate(1.0, 6)),
        ("annulus", shapes::annulus(0.5, 1.0, 24)),
        ("hemisphere", shapes::hemisphere(1.0, 24)),
        ("holed torus", shapes::holed_torus(1.0, 0.4, 12)),
    ];
    for (name, mesh) in shapes {
        let setup = setup(&mesh);
        let mesh = setup.field.mesh();
        let exits = exits_of(&setup);
        let out = brute_force_exit_costs(&setup, &exits, None);
        let mut avoiding: std::collections::HashMap<u32, Vec<f64>> = Default::default();
        let search = LoopSearch::new(mesh, &setup.covering, &setup.graph);
        let mut scratch = SearchScratch::default();
        let mut found = 0;
        for v in (0..mesh.n_vertices() as u32).step_by(3) {
            if mesh.is_boundary_vertex(v) || setup.covering.is_branch_point(v) {
                continue;
            }
            for s in 0..4u8 {
                let forward = out[(4 * v + u32::from(s)) as usize];
                let path = search.minimal_path(v, s, &exits, f64::INFINITY, &mut scratch);
                let Some(p) = path else {
                    // No way out forwards, or none backwards but at one boundary vertex
                    // (where the forward half then leaves).
                    let back = (4 * v + u32::from((s + 2) % 4)) as usize;
                    let mut only_one = || {
                        (0..mesh.n_vertices() as u32)
                            .filter(|&x| (0..4).any(|t| exits.is_exit(x, t)))
                            .any(|x| {
                                avoiding.entry(x).or_insert_with(|| {
                                    brute_force_exit_costs(&setup, &exits, Some(x))
                                })[back]
                                    .is_infinite()
                            })
                    };
                    assert!(
                        forward.is_infinite() || out[back].is_infinite() || only_one(),
                        "{name}: ({v}, {s}) has no path"
                    );
                    continue;
                };
                check_path(name, &setup, &exits, &p);
                let end = p.ends()[1];
                let back = avoiding
                    .entry(end)
                    .or_insert_with(|| brute_force_exit_costs(&setup, &exits, Some(end)));
                let expected = forward + back[(4 * v + u32::from((s + 2) % 4)) as usize];
                assert!(
                    (p.cost - expected).abs() < 1e-4 * expected,
                    "{name}: ({v}, {s}) costs {} against {expected}",
                    p.cost
                );
                assert_ne!(p.ends()[0], end, "{name}: both ends at one vertex");
                found += 1;
            }
        }
        assert!(
            found > 0,
            "{name}: no path at all ({} exits, {} vertices, {} boundary)",
            exits.count(),
            mesh.n_vertices(),
            (0..mesh.n_vertices() as u32)
                .filter(|&v| mesh.is_boundary_vertex(v))
                .count()
        );
    }
}

/// A dual path added to the obstacles is never crossed on M2 by the paths found after
/// it (counted by the independent crossing checker), though paths of the other M2 sheet
/// still cross it on M; without the obstacle some of the same searches do cross it on
/// M2, so the constraint is what keeps them off. A start on it, on its M2 sheet, is
/// refused.
#[test]
fn paths_do_not_cross_an_obstacle_path_on_m2() {
    for (name, mesh) in [
        ("hemisphere", shapes::hemisphere(1.0, 20)),
        ("holed torus", shapes::holed_torus(1.0, 0.45, 20)),
    ] {
        let setup = setup(&mesh);
        let mesh = setup.field.mesh();
        let exits = exits_of(&setup);
        let free = LoopSearch::new(mesh, &setup.covering, &setup.graph);
        let mut scratch = SearchScratch::default();
        let starts: Vec<(u32, u8)> = (0..mesh.n_vertices() as u32)
            .filter(|&v| !mesh.is_boundary_vertex(v) && !setup.covering.is_branch_point(v))
            .step_by(2)
            .flat_map(|v| (0..4).map(move |s| (v, s)))
            .collect();
        let first = starts
            .iter()
            .find_map(|&(v, s)| free.minimal_path(v, s, &exits, f64::INFINITY, &mut scratch))
            .expect("a first path");
        let mut obstacles = Obstacles::new(mesh, setup.graph.k_ring());
        obstacles.add_path(mesh, &first);
        let constrained = free.avoiding(&obstacles);
        let crossings = |p: &BoundaryPath| {
            count_crossings(
                mesh,
                PathRef::open(&first.vertices).with_sheets(&first.sheets),
                PathRef::open(&p.vertices).with_sheets(&p.sheets),
            )
            .expect("countable")
        };
        let (mut crossed_before, mut crossed_on_m, mut checked) = (0, 0, 0);
        for &(v, s) in &starts {
            if let Some(p) = free.minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
                && p.vertices != first.vertices
            {
                crossed_before += usize::from(crossings(&p).on_m2 > 0);
            }
            let Some(p) = constrained.minimal_path(v, s, &exits, f64::INFINITY, &mut scratch)
            else {
                continue;
            };
            check_path(name, &setup, &exits, &p);
            let c = crossings(&p);
            assert_eq!(c.on_m2, 0, "{name}: the path from ({v}, {s}) crosses on M2");
            crossed_on_m += usize::from(c.on_m > 0);
            checked += 1;
        }
        assert!(checked > 10, "{name}: {checked} paths");
        assert!(crossed_on_m > 0, "{name}: no transversal crossing");
        assert!(
            crossed_before > 0,
            "{name}: no path crosses the first on M2 even without the obstacle"
        );
        let inner = first.vertices[first.vertices.len() / 2];
        let sheet = first.sheets[first.vertices.len() / 2];
        assert!(
            constrained
                .minimal_path(inner, sheet, &exits, f64::INFINITY, &mut scratch)
                .is_none(),
            "{name}: a start on the obstacle"
        );
    }
}

/// Loops kept inside ([`LoopSearch::inside`]) touch no boundary vertex; on an annulus,
/// where the loops around next to the inner circle would rather run along it (it is
/// shorter), some do without it, and every start still has a loop around inside.
#[test]
fn loops_kept_inside_touch_no_boundary() {
    let mesh = shapes::annulus(1.0, 2.0, 40);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let exits = exits_of(&setup);
    let free = LoopSearch::new(mesh, &setup.covering, &setup.graph);
    let inside = free.inside(&exits);
    let mut scratch = SearchScratch::default();
    let touches =
        |lp: &dualloops::propagate::Loop| lp.vertices.iter().any(|&v| mesh.is_boundary_vertex(v));
    let (mut touched_free, mut found) = (0, 0);
    for v in (0..mesh.n_vertices() as u32).filter(|&v| !mesh.is_boundary_vertex(v)) {
        let p = mesh.position(v);
        for s in 0..4 {
            if sheet_direction(&setup, v, s).dot(p.normalize()).abs() > 0.5 {
                continue; // a radial sheet: no loop
            }
            if let Some(lp) = free.minimal_loop(v, s, f64::INFINITY, &mut scratch) {
                touched_free += usize::from(touches(&lp));
            }
            let lp = inside
                .minimal_loop(v, s, f64::INFINITY, &mut scratch)
                .expect("a loop around inside");
            assert!(
                !touches(&lp),
                "({v}, {s}): a loop kept inside on the boundary"
            );
            found += 1;
        }
    }
    assert!(found > 20);
    assert!(
        touched_free > 0,
        "no loop runs along the boundary even when free"
    );
    // A start on the boundary has none.
    let rim = (0..mesh.n_vertices() as u32)
        .find(|&v| mesh.is_boundary_vertex(v))
        .expect("a boundary");
    assert!((0..4).all(|s| {
        inside
            .minimal_loop(rim, s, f64::INFINITY, &mut scratch)
            .is_none()
    }));
}
