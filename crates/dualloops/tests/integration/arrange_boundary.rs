//! The arrangement of loops and dual paths on surfaces with boundary (issue 28): known
//! answers on a grid plate and a grid annulus, the invariants every arrangement with
//! paths satisfies (Σχ = χ(M) + intersections + paths, corners, faces, segment sides,
//! intervals), and real minimal paths on generated open shapes.

use crate::common::{Setup, setup};

use dualloops::DVec3;
use dualloops::arrange::{ArrangeError, Arrangement};
use dualloops::crossing::{PathRef, count_crossings, count_self_crossings};
use dualloops::field::Singularity;
use dualloops::mesh::{TriMesh, shapes};
use dualloops::propagate::{BoundaryExits, BoundaryPath, LoopSearch, SearchScratch};

/// The unit grid plate of n × n cells; vertex (i, j) is `j (n + 1) + i`.
fn grid(n: u32) -> TriMesh {
    shapes::grid_plate(n)
}

/// The four corners of the `grid(n)`, each of index ¼.
fn grid_corners(n: u32) -> Vec<Singularity> {
    [0, n, n * (n + 1), n * (n + 1) + n]
        .into_iter()
        .map(|vertex| Singularity {
            vertex,
            index_quarters: 1,
        })
        .collect()
}

/// The invariants of an arrangement of closed `loops` and open `paths`: Σχ(R) =
/// χ(M) + intersections + paths, four corners per intersection, every face in one
/// region, consistent segments and intervals, every region's segment sides its corners
/// plus its intervals, and every boundary interval counted once.
fn check(
    name: &str,
    mesh: &TriMesh,
    singularities: &[Singularity],
    loops: &[&[u32]],
    paths: &[&[u32]],
) -> Arrangement {
    let arr = Arrangement::from_curves(mesh, singularities, loops, paths).expect(name);
    let chi: i64 = arr.regions().iter().map(|r| r.euler).sum();
    assert_eq!(
        chi,
        mesh.euler_characteristic() + arr.intersections() as i64 + paths.len() as i64,
        "{name}: Σχ(R) = χ(M) + intersections + paths"
    );
    let corners: u32 = arr.regions().iter().map(|r| r.corners).sum();
    assert_eq!(corners as usize, 4 * arr.intersections(), "{name}: corners");
    let faces: u32 = arr.regions().iter().map(|r| r.faces).sum();
    assert_eq!(faces as usize, mesh.n_faces(), "{name}: faces");
    assert_eq!(arr.inconsistent_segments(), 0, "{name}: segment sides");
    assert_eq!(arr.inconsistent_intervals(), 0, "{name}: intervals");
    let mut sides = vec![0u32; arr.regions().len()];
    for s in arr.segment_list().iter().filter(|s| s.ends.is_some()) {
        sides[s.left as usize] += 1;
        sides[s.right as usize] += 1;
    }
    for s in arr.end_segments() {
        sides[s.left as usize] += 1;
        sides[s.right as usize] += 1;
    }
    // Around a region's border segments alternate with corners and, on the boundary,
    // with intervals, each between two segments ending there.
    for (r, region) in arr.regions().iter().enumerate() {
        assert_eq!(
            sides[r],
            region.corners + region.boundary_intervals,
            "{name}: region {r}: sides = corners + intervals"
        );
    }
    // Each path end splits its boundary loop once: as many intervals as ends, and one
    // circle per boundary loop without ends.
    let intervals: u32 = arr.regions().iter().map(|r| r.boundary_intervals).sum();
    assert_eq!(intervals as usize, 2 * paths.len(), "{name}: intervals");
    assert_eq!(
        arr.end_segments().len(),
        2 * paths.len() - arr.free_paths(),
        "{name}"
    );
    arr
}

/// Closed counts, for comparing with the expectations region by region:
/// (χ, boundary intervals, circles, corners, index quarters), sorted.
fn summary(arr: &Arrangement) -> Vec<(i64, u32, u32, u32, i32)> {
    let mut s: Vec<_> = arr
        .regions()
        .iter()
        .map(|r| {
            (
                r.euler,
                r.boundary_intervals,
                r.boundary_circles,
                r.corners,
                r.index_quarters,
            )
        })
        .collect();
    s.sort_unstable();
    s
}

/// A plate with no curves is one half-disc touching its whole boundary circle: no node.
/// One path across cuts it into two half-discs with two corners each but no
/// intersection (a free path). A path per direction makes four half-discs of one
/// corner and one intersection each: 2 − 1 = 1 quarter, Theorem 4.1 for half-discs.
#[test]
fn a_plate_with_a_cross_of_paths_has_four_corner_regions() {
    let n = 8;
    let mesh = grid(n);
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let corners = grid_corners(n);
    let none = check("plate", &mesh, &corners, &[], &[]);
    assert_eq!(summary(&none), vec![(1, 0, 1, 0, 4)]);
    assert!(!none.all_regions_discs());

    let across: Vec<u32> = (0..=n).map(|i| id(i, n / 2)).collect();
    let one = check("one path", &mesh, &corners, &[], &[&across]);
    assert_eq!(summary(&one), vec![(1, 1, 0, 0, 2), (1, 1, 0, 0, 2)]);
    assert_eq!(one.free_paths(), 1);
    assert_eq!(one.intersections(), 0);

    let up: Vec<u32> = (0..=n).map(|j| id(n / 2, j)).collect();
    let cross = check("cross", &mesh, &corners, &[], &[&across, &up]);
    assert_eq!(cross.intersections(), 1);
    assert_eq!(cross.free_paths(), 0);
    assert_eq!(summary(&cross), vec![(1, 1, 0, 1, 1); 4]);
    assert!(cross.all_regions_discs());
    assert!(cross.valence_matches_index());
    assert_eq!(cross.segment_list().len(), 0);
    assert_eq!(cross.end_segments().len(), 4);
    // The same with the path reversed, and with the paths the other way round.
    let back: Vec<u32> = across.iter().rev().copied().collect();
    let other = check("reversed", &mesh, &corners, &[], &[&up, &back]);
    assert_eq!(summary(&other), summary(&cross));
}

/// A path that ends off the boundary, or two ends at one vertex, are refused.
#[test]
fn path_ends_must_be_on_the_boundary_and_apart() {
    let n = 6;
    let mesh = grid(n);
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let short: Vec<u32> = (0..n).map(|i| id(i, 3)).collect();
    assert_eq!(
        Arrangement::from_curves(&mesh, &[], &[], &[&short]).unwrap_err(),
        ArrangeError::PathEnd {
            loop_id: 0,
            vertex: id(n - 1, 3)
        }
    );
    let a: Vec<u32> = (0..=n).map(|i| id(i, 3)).collect();
    let b = vec![id(0, 3), id(1, 4), id(1, 5), id(1, 6)];
    assert_eq!(
        Arrangement::from_curves(&mesh, &[], &[], &[&a, &b]).unwrap_err(),
        ArrangeError::SharedEnd { vertex: id(0, 3) }
    );
}

/// Two paths that share a run of edges in the middle of a plate, without crossing, are
/// ordered like parallel loops there: three regions, the one between them touching the
/// boundary in two intervals (no node).
#[test]
fn paths_sharing_edges_are_ordered_like_parallel_loops() {
    let n = 6;
    let mesh = grid(n);
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let corners = grid_corners(n);
    // b straight along row 3; a below it at both ends, along it in between.
    let b: Vec<u32> = (0..=n).map(|i| id(i, 3)).collect();
    let a: Vec<u32> = [id(0, 2)]
        .into_iter()
        .chain((1..n).map(|i| id(i, 3)))
        .chain([id(n - 1, 2), id(n, 2)])
        .collect();
    for (name, paths) in [("a, b", [&a[..], &b[..]]), ("b, a", [&b[..], &a[..]])] {
        let arr = check(name, &mesh, &corners, &[], &paths);
        assert_eq!(arr.intersections(), 0, "{name}");
        let shared = (1..n - 1)
            .filter(|&i| {
                let h = mesh
                    .halfedge_between(id(i, 3), id(i + 1, 3))
                    .expect("an edge");
                arr.strands_on_edge(mesh.edge(h)) == 2
            })
            .count();
        assert_eq!(shared as u32, n - 2, "{name}: both paths on the shared run");
        assert_eq!(
            summary(&arr),
            vec![(1, 1, 0, 0, 2), (1, 1, 0, 0, 2), (1, 2, 0, 0, 0)],
            "{name}"
        );
    }
}

/// A polar grid annulus of `k` sectors and `rings` rings between radius 1 and 2;
/// vertex (ring r, sector s) is `r k + s`.
fn polar(k: u32, rings: u32) -> TriMesh {
    let mut positions = Vec::new();
    for r in 0..=rings {
        let radius = 1.0 + f64::from(r) / f64::from(rings);
        for s in 0..k {
            let a = std::f64::consts::TAU * f64::from(s) / f64::from(k);
            positions.push(DVec3::new(radius * a.cos(), radius * a.sin(), 0.0));
        }
    }
    let id = |r: u32, s: u32| r * k + s % k;
    let mut triangles = Vec::new();
    for r in 0..rings {
        for s in 0..k {
            triangles.push([id(r, s), id(r, s + 1), id(r + 1, s + 1)]);
            triangles.push([id(r, s), id(r + 1, s + 1), id(r + 1, s)]);
        }
    }
    TriMesh::new(positions, triangles).expect("an annulus")
}

/// On an annulus a loop around alone leaves two collars, each along a whole circle;
/// a radial path alone one region touching both circles' intervals; both together
/// two half-discs with the one intersection twice on their border (2 − 2 = 0).
#[test]
fn an_annulus_needs_a_radial_path_and_a_loop_around() {
    let (k, rings) = (16, 4);
    let mesh = polar(k, rings);
    let around: Vec<u32> = (0..k).map(|s| 2 * k + s).collect();
    let radial: Vec<u32> = (0..=rings).map(|r| r * k).collect();
    let only_loop = check("loop", &mesh, &[], &[&around], &[]);
    assert_eq!(summary(&only_loop), vec![(0, 0, 1, 0, 0), (0, 0, 1, 0, 0)]);
    let only_path = check("path", &mesh, &[], &[], &[&radial]);
    assert_eq!(summary(&only_path), vec![(1, 2, 0, 0, 0)]);
    assert!(!only_path.all_regions_discs());
    let both = check("both", &mesh, &[], &[&around], &[&radial]);
    assert_eq!(both.intersections(), 1);
    assert_eq!(summary(&both), vec![(1, 1, 0, 2, 0), (1, 1, 0, 2, 0)]);
    assert!(both.all_regions_discs() && both.valence_matches_index());
    // The loop's one segment runs from the intersection back to it; the path's two end
    // segments are on either side of the loop.
    assert_eq!(both.segment_list().len(), 1);
    assert_eq!(both.end_segments().len(), 2);
    let [inner, outer] = [0, 1].map(|i| both.end_segments()[i]);
    assert_eq!(
        inner.left, inner.right,
        "both sides of a path end: one region"
    );
    assert_ne!(inner.left, outer.left);
}

/// Real minimal paths through scattered starts of open shapes, added one by one as
/// obstacles so that they never cross on M2, satisfy the invariants; their crossings
/// are the ones the independent checker counts.
#[test]
fn minimal_paths_on_open_shapes_satisfy_the_invariants() {
    for (name, mesh, least) in [
        ("plate", shapes::square_plate(1.0, 12), 3),
        ("hemisphere", shapes::hemisphere(1.0, 40), 3),
        ("annulus", shapes::annulus(1.0, 2.0, 32), 3),
        ("open cylinder", shapes::open_cylinder(0.5, 1.5, 24), 3),
        // Its small hole has room for few paths that keep off each other on M2.
        ("holed torus", shapes::holed_torus(1.0, 0.45, 20), 2),
    ] {
        let setup: Setup = setup(&mesh);
        let mesh = setup.field.mesh();
        let exits = BoundaryExits::new(&setup.field, &setup.covering, setup.graph.k_ring());
        let mut obstacles = dualloops::propagate::Obstacles::new(mesh, setup.graph.k_ring());
        let mut paths: Vec<BoundaryPath> = Vec::new();
        let mut scratch = SearchScratch::default();
        let mut used = std::collections::HashSet::new();
        for v in (0..mesh.n_vertices() as u32).step_by(3) {
            for s in 0..2u8 {
                let search =
                    LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&obstacles);
                let Some(p) = search.minimal_path(v, s, &exits, f64::INFINITY, &mut scratch) else {
                    continue;
                };
                // The search keeps path ends apart: each end is new.
                let [a, b] = p.ends();
                assert!(
                    a != b && used.insert(a) && used.insert(b),
                    "{name}: a shared end"
                );
                obstacles.add_path(mesh, &p);
                paths.push(p);
            }
        }
        assert!(paths.len() >= least, "{name}: {} paths", paths.len());
        let refs: Vec<&[u32]> = paths.iter().map(|p| p.vertices.as_slice()).collect();
        let arr = check(name, mesh, setup.field.singularities(), &[], &refs);
        let with_sheets =
            Arrangement::with_paths(mesh, setup.field.singularities(), &[], &paths).expect(name);
        assert_eq!(summary(&with_sheets), summary(&arr));
        let mut expected = 0;
        for (i, a) in paths.iter().enumerate() {
            expected += count_self_crossings(mesh, PathRef::open(&a.vertices))
                .expect("countable")
                .on_m;
            for b in &paths[i + 1..] {
                let c = count_crossings(
                    mesh,
                    PathRef::open(&a.vertices).with_sheets(&a.sheets),
                    PathRef::open(&b.vertices).with_sheets(&b.sheets),
                )
                .expect("countable");
                assert_eq!(c.on_m2, 0, "{name}");
                expected += c.on_m;
            }
        }
        assert_eq!(arr.intersections(), expected, "{name}: intersections");
    }
}
