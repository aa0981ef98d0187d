//! The primal layout on surfaces with boundary (issue 28): real minimal paths and loops
//! kept inside on generated open shapes, laid out; nodes of half-discs on their
//! boundary interval (at its corner if it has one), boundary arcs along the boundary
//! covering it once, interior arcs touching it only at their nodes, every triangle in
//! one patch, V − E + F = χ.

use crate::common::{Setup, nearest, setup, sheet_direction};

use dualloops::DVec3;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::primal::{Layout, LayoutOptions, LayoutProblem, NO_PATCH, build_layout};
use dualloops::propagate::{
    BoundaryExits, BoundaryPath, Loop, LoopSearch, Obstacles, SearchScratch,
};

/// Builds loops and paths one by one on a surface, each an obstacle to those after
/// it, as the separation will.
struct Curves<'a> {
    setup: &'a Setup,
    exits: BoundaryExits,
    obstacles: Obstacles,
    scratch: SearchScratch,
    loops: Vec<Loop>,
    paths: Vec<BoundaryPath>,
}

impl<'a> Curves<'a> {
    fn new(setup: &'a Setup) -> Curves<'a> {
        let mesh = setup.field.mesh();
        Curves {
            setup,
            exits: BoundaryExits::new(&setup.field, &setup.covering, setup.graph.k_ring()),
            obstacles: Obstacles::new(mesh, setup.graph.k_ring()),
            scratch: SearchScratch::default(),
            loops: Vec::new(),
            paths: Vec::new(),
        }
    }

    /// The minimal path through (v, s), added.
    fn path(&mut self, v: u32, s: u8) -> &BoundaryPath {
        let setup = self.setup;
        let mesh = setup.field.mesh();
        let search = LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&self.obstacles);
        let p = search
            .minimal_path(v, s, &self.exits, f64::INFINITY, &mut self.scratch)
            .unwrap_or_else(|| panic!("a path through ({v}, {s})"));
        self.obstacles.add_path(mesh, &p);
        self.paths.push(p);
        &self.paths[self.paths.len() - 1]
    }

    /// The minimal loop through (v, s) kept off the boundary, added.
    fn inside_loop(&mut self, v: u32, s: u8) -> &Loop {
        let setup = self.setup;
        let mesh = setup.field.mesh();
        let search = LoopSearch::new(mesh, &setup.covering, &setup.graph)
            .avoiding(&self.obstacles)
            .inside(&self.exits);
        let lp = search
            .minimal_loop(v, s, f64::INFINITY, &mut self.scratch)
            .unwrap_or_else(|| panic!("a loop through ({v}, {s})"));
        self.obstacles.add_loop(mesh, &lp);
        self.loops.push(lp);
        &self.loops[self.loops.len() - 1]
    }

    fn layout(&self) -> Layout {
        self.layout_with(&LayoutOptions::default())
    }

    fn layout_with(&self, options: &LayoutOptions) -> Layout {
        build_layout(&self.setup.field, &self.loops, &self.paths, options).expect("an arrangement")
    }
}

/// The sheet at `v` whose direction is nearest `d`.
fn sheet_towards(setup: &Setup, v: u32, d: DVec3) -> u8 {
    (0..4u8)
        .max_by(|&a, &b| {
            let da = sheet_direction(setup, v, a).dot(d);
            let db = sheet_direction(setup, v, b).dot(d);
            da.total_cmp(&db)
        })
        .expect("four sheets")
}

/// What every layout on a surface with boundary must be: valid, every refined triangle
/// in a patch, patches discs, V − E + F = χ; boundary arcs (those of the end segments,
/// after the segments) on boundary edges only, together covering every boundary edge
/// exactly once; interior arcs on the boundary only at their end nodes. Returns the
/// number of boundary arcs.
fn check_layout(name: &str, layout: &Layout) -> usize {
    let mesh = &layout.mesh;
    let checks = &layout.checks;
    assert!(checks.valid, "{name}: {:?}", checks.problems);
    assert!(
        checks.patches_discs && checks.every_face_in_one_patch,
        "{name}"
    );
    assert_eq!(layout.face_patch.len(), mesh.n_faces(), "{name}");
    assert!(
        layout
            .face_patch
            .iter()
            .all(|&p| p != NO_PATCH && (p as usize) < layout.patches.len()),
        "{name}: every triangle in one patch"
    );
    let euler = layout.nodes.len() as i64 - layout.arcs.len() as i64 + layout.patches.len() as i64;
    assert_eq!(euler, mesh.euler_characteristic(), "{name}: V − E + F");
    assert_eq!(checks.euler_characteristic, euler, "{name}");
    let n_interior = layout.arrangement.segment_list().len();
    assert_eq!(
        layout.arcs.len(),
        n_interior + layout.arrangement.end_segments().len(),
        "{name}"
    );
    let mut covered = vec![0u32; mesh.n_edges()];
    for (a, arc) in layout.arcs.iter().enumerate() {
        assert!(arc.path.len() >= 2, "{name}: arc {a} has a path");
        let ends = [arc.path[0], arc.path[arc.path.len() - 1]];
        assert_eq!(
            ends,
            arc.nodes.map(|n| layout.nodes[n as usize].vertex),
            "{name}: arc {a} joins its nodes"
        );
        if a >= n_interior {
            for w in arc.path.windows(2) {
                let h = mesh
                    .halfedge_between(w[0], w[1])
                    .or_else(|| mesh.halfedge_between(w[1], w[0]))
                    .unwrap_or_else(|| panic!("{name}: boundary arc {a} steps along edges"));
                let e = mesh.edge(h);
                assert!(mesh.is_boundary_edge(e), "{name}: arc {a} off the boundary");
                covered[e as usize] += 1;
            }
        } else {
            for (i, &v) in arc.path.iter().enumerate() {
                let end = i == 0 || i + 1 == arc.path.len();
                assert!(
                    end || !mesh.is_boundary_vertex(v),
                    "{name}: interior arc {a} touches the boundary at {v}"
                );
            }
        }
    }
    for e in 0..mesh.n_edges() as u32 {
        let want = u32::from(mesh.is_boundary_edge(e));
        assert_eq!(
            covered[e as usize], want,
            "{name}: edge {e} on boundary arcs"
        );
    }
    // Half-disc nodes sit on the boundary, off the path ends; the others inside.
    for node in &layout.nodes {
        let region = &layout.arrangement.regions()[node.region as usize];
        assert_eq!(
            mesh.is_boundary_vertex(node.vertex),
            region.boundary_intervals == 1,
            "{name}: node of region {} on the boundary",
            node.region
        );
    }
    layout.arcs.len() - n_interior
}

/// The vertex (i, j) of `shapes::grid_plate(n)`.
fn grid_id(n: u32, i: u32, j: u32) -> u32 {
    j * (n + 1) + i
}

/// The paths across a grid plate through the diagonal vertices (k, k), both ways each,
/// laid out with `refinements` levels.
fn plate_with_paths(n: u32, through: &[u32], refinements: u32) -> Layout {
    let mesh = shapes::grid_plate(n);
    let setup = setup(&mesh);
    let mut curves = Curves::new(&setup);
    for &k in through {
        let v = grid_id(n, k, k);
        for d in [DVec3::X, DVec3::Y] {
            let s = sheet_towards(&setup, v, d);
            let p = curves.path(v, s);
            assert!(p.vertices.len() >= 2);
        }
    }
    curves.layout_with(&LayoutOptions {
        refinements,
        max_refinements: refinements,
        ..LayoutOptions::default()
    })
}

/// A square plate crossed by one path per direction is one patch, its four nodes at
/// the plate's four corners, its four arcs along the boundary; the same on the
/// surface refined twice (the paths carried over two levels).
#[test]
fn a_plate_with_a_cross_is_one_patch_with_corner_nodes() {
    let n = 8;
    let twice = plate_with_paths(n, &[n / 2], 2);
    check_layout("plate, twice refined", &twice);
    assert_eq!(twice.mesh.n_faces(), 16 * 2 * (n * n) as usize);
    let layout = plate_with_paths(n, &[n / 2], 1);
    let boundary_arcs = check_layout("plate", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (4, 4, 1)
    );
    assert_eq!(boundary_arcs, 4);
    let mut at: Vec<u32> = layout.nodes.iter().map(|n| n.vertex).collect();
    at.sort_unstable();
    let corners = [
        grid_id(n, 0, 0),
        grid_id(n, n, 0),
        grid_id(n, 0, n),
        grid_id(n, n, n),
    ];
    assert_eq!(at, corners, "the nodes at the plate's corners");
    let mut twice_at: Vec<u32> = twice.nodes.iter().map(|n| n.vertex).collect();
    twice_at.sort_unstable();
    assert_eq!(twice_at, corners, "input vertices keep their numbers");
    assert_eq!(layout.patches[0].faces as usize, layout.mesh.n_faces());
}

/// Two paths per direction make four patches round a regular interior node; the
/// boundary nodes are the four corners and one in the middle of each side's middle
/// interval. Three per direction make nine patches.
#[test]
fn a_plate_with_a_grid_of_paths_has_its_nodes_on_the_boundary() {
    let n = 12;
    let layout = plate_with_paths(n, &[4, 8], 1);
    let boundary_arcs = check_layout("2 × 2", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (9, 12, 4)
    );
    assert_eq!(boundary_arcs, 8);
    let corners = [
        grid_id(n, 0, 0),
        grid_id(n, n, 0),
        grid_id(n, 0, n),
        grid_id(n, n, n),
    ];
    let mesh = &layout.mesh;
    let on_boundary: Vec<u32> = layout
        .nodes
        .iter()
        .map(|n| n.vertex)
        .filter(|&v| mesh.is_boundary_vertex(v))
        .collect();
    assert_eq!(on_boundary.len(), 8);
    for c in corners {
        assert!(on_boundary.contains(&c), "a node at corner {c}");
    }
    // The side nodes lie in the middle of their side, between the paths' ends.
    for node in layout.nodes.iter().filter(|n| n.valence == 2) {
        let p = mesh.position(node.vertex);
        let (x, y) = (p.x, p.y);
        let on_side =
            x.abs() < 1e-9 || y.abs() < 1e-9 || (x - 1.0).abs() < 1e-9 || (y - 1.0).abs() < 1e-9;
        let along = if x.abs() < 1e-9 || (x - 1.0).abs() < 1e-9 {
            y
        } else {
            x
        };
        assert!(on_side, "side node at {p}");
        assert!(
            (along - 0.5).abs() < 0.1,
            "side node at {p}, off the middle"
        );
    }
    let interior = layout
        .nodes
        .iter()
        .find(|n| !mesh.is_boundary_vertex(n.vertex))
        .expect("an interior node");
    assert_eq!(interior.valence, 4);

    let layout = plate_with_paths(n, &[3, 6, 9], 1);
    check_layout("3 × 3", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (16, 24, 9)
    );
}

/// An annulus with a radial path and a loop around (kept inside) is one patch between
/// the two circles: two nodes, one on each circle, whose boundary arcs run round their
/// whole circle; 2 − 3 + 1 = 0.
#[test]
fn an_annulus_is_one_patch_between_its_circles() {
    let mesh = shapes::annulus(1.0, 2.0, 32);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let v = nearest(mesh, DVec3::new(0.0, 1.5, 0.0));
    let mut curves = Curves::new(&setup);
    curves.path(v, sheet_towards(&setup, v, DVec3::Y));
    curves.inside_loop(v, sheet_towards(&setup, v, DVec3::X));
    let layout = curves.layout();
    let boundary_arcs = check_layout("annulus", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (2, 3, 1)
    );
    assert_eq!(layout.checks.euler_characteristic, 0);
    assert_eq!(boundary_arcs, 2);
    let radii: Vec<f64> = layout
        .nodes
        .iter()
        .map(|n| layout.mesh.position(n.vertex).length())
        .collect();
    assert!(radii.iter().any(|r| (r - 1.0).abs() < 1e-9), "{radii:?}");
    assert!(radii.iter().any(|r| (r - 2.0).abs() < 1e-9), "{radii:?}");
    // Each boundary arc runs round its circle, from its node back to it.
    for arc in &layout.arcs[1..] {
        assert_eq!(arc.nodes[0], arc.nodes[1]);
        assert_eq!(arc.path.first(), arc.path.last());
    }
}

/// An open cylinder with two axial paths and a loop around is two patches; its four
/// nodes lie two on each rim, and the boundary arcs run along both rims.
#[test]
fn an_open_cylinder_is_laid_out_between_its_rims() {
    let (radius, height) = (1.0, 3.0);
    let mesh = shapes::open_cylinder(radius, height, 32);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    let mut curves = Curves::new(&setup);
    for x in [radius, -radius] {
        let v = nearest(mesh, DVec3::new(x, 0.0, 0.1));
        curves.path(v, sheet_towards(&setup, v, DVec3::Z));
    }
    let v = nearest(mesh, DVec3::new(0.0, radius, 0.0));
    curves.inside_loop(v, sheet_towards(&setup, v, DVec3::X));
    let layout = curves.layout();
    let boundary_arcs = check_layout("cylinder", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (4, 6, 2)
    );
    assert_eq!(boundary_arcs, 4);
    let mesh = &layout.mesh;
    for rim in [-height / 2.0, height / 2.0] {
        let nodes = layout
            .nodes
            .iter()
            .filter(|n| (mesh.position(n.vertex).z - rim).abs() < 1e-9)
            .count();
        assert_eq!(nodes, 2, "two nodes on the rim at z = {rim}");
        let arcs = layout.arcs[2..]
            .iter()
            .filter(|a| {
                a.path
                    .iter()
                    .all(|&v| (mesh.position(v).z - rim).abs() < 1e-9)
            })
            .count();
        assert_eq!(arcs, 2, "two arcs along the rim at z = {rim}");
    }
}

/// The L of three `h` × `h` grid squares (the square `[0, 2h]²` without its upper
/// right quarter), unit cells split as in `shapes::grid_plate`; vertex (i, j) at (i, j).
fn grid_l(h: u32) -> (TriMesh, impl Fn(u32, u32) -> u32) {
    let n = 2 * h;
    let kept = |i: u32, j: u32| i <= h || j <= h;
    let mut number = vec![u32::MAX; ((n + 1) * (n + 1)) as usize];
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            if kept(i, j) {
                number[(j * (n + 1) + i) as usize] = positions.len() as u32;
                positions.push(DVec3::new(f64::from(i), f64::from(j), 0.0));
            }
        }
    }
    let id = move |i: u32, j: u32| number[(j * (n + 1) + i) as usize];
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            if i >= h && j >= h {
                continue;
            }
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    (TriMesh::new(positions, triangles).expect("an L"), id)
}

/// An L-shaped plate crossed by a path per direction through each arm: the region
/// round the concave corner (270°, index −¼) is a half-disc of valence 3 whose node
/// sits at that corner, with two arcs into the region; three patches.
#[test]
fn an_l_plate_has_a_node_of_valence_three_at_its_concave_corner() {
    let h = 8;
    let (mesh, id) = grid_l(h);
    let setup = setup(&mesh);
    let concave = id(h, h);
    assert!(
        setup
            .field
            .boundary_corners()
            .any(|c| c.vertex == concave && c.index_quarters == -1),
        "the concave corner is a corner of the field"
    );
    let mut curves = Curves::new(&setup);
    let (q, r) = (h / 2, h + h / 2);
    for (v, d) in [
        (id(q, q), DVec3::X),
        (id(q, q), DVec3::Y),
        (id(r, q), DVec3::Y),
        (id(q, r), DVec3::X),
    ] {
        curves.path(v, sheet_towards(&setup, v, d));
    }
    let layout = curves.layout();
    check_layout("L", &layout);
    assert_eq!(layout.patches.len(), 3);
    let node = layout
        .nodes
        .iter()
        .find(|n| n.vertex == concave)
        .expect("a node at the concave corner");
    assert_eq!(node.valence, 3);
    let into_region = layout
        .arcs
        .iter()
        .take(layout.arrangement.segment_list().len())
        .filter(|a| a.path.first() == Some(&concave) || a.path.last() == Some(&concave))
        .count();
    assert_eq!(
        into_region, 2,
        "two arcs from the concave corner into its region"
    );
}

/// A hemisphere crossed at its pole by a path per direction: four half-discs, each
/// holding one interior singularity of index ¼ and no boundary corner (2 − 1 = 1), so
/// each node sits on the boundary in the middle of its interval, away from its
/// singularity; one patch.
#[test]
fn a_hemisphere_has_its_nodes_on_the_rim_though_its_singularities_are_inside() {
    let mesh = shapes::hemisphere(1.0, 30);
    let setup = setup(&mesh);
    let mesh = setup.field.mesh();
    assert_eq!(setup.field.boundary_corners().count(), 0);
    let v = nearest(mesh, DVec3::new(0.0, 0.0, 1.0));
    let mut curves = Curves::new(&setup);
    curves.path(v, 0);
    curves.path(v, 1);
    let layout = curves.layout();
    check_layout("hemisphere", &layout);
    assert_eq!(
        (layout.nodes.len(), layout.arcs.len(), layout.patches.len()),
        (4, 4, 1)
    );
    for node in &layout.nodes {
        let region = &layout.arrangement.regions()[node.region as usize];
        assert_eq!(region.singularities.len(), 1, "one singularity a region");
        assert!(layout.mesh.is_boundary_vertex(node.vertex));
    }
}

/// One path across a plate crosses nothing: the layout is invalid, says why, and
/// still has a node on each half (on its interval) and the path's arc along the
/// boundary between them, without panicking.
#[test]
fn a_plate_with_one_path_is_no_layout() {
    let n = 8;
    let mesh = shapes::grid_plate(n);
    let setup = setup(&mesh);
    let mut curves = Curves::new(&setup);
    let v = grid_id(n, n / 2, n / 2);
    curves.path(v, sheet_towards(&setup, v, DVec3::X));
    let layout = curves.layout();
    assert!(!layout.checks.valid);
    assert!(
        layout
            .checks
            .problems
            .contains(&LayoutProblem::FreePaths { paths: 1 }),
        "{:?}",
        layout.checks.problems
    );
    assert!(layout.patches.is_empty());
    assert_eq!(layout.nodes.len(), 2);
    assert!(
        layout
            .nodes
            .iter()
            .all(|node| layout.mesh.is_boundary_vertex(node.vertex))
    );
    assert_eq!(layout.arcs.len(), 1);
    let arc = &layout.arcs[0].path;
    assert!(arc.len() > 2, "an arc round the path's start");
    assert!(arc.iter().all(|&w| layout.mesh.is_boundary_vertex(w)));
}
