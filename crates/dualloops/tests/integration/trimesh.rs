//! The half-edge mesh checked against slow, obviously right computations on small
//! seeded random meshes: edges, boundary loops, components, fans, one-ring order,
//! orientation repair.

use crate::common::Rng;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use dualloops::DVec3;
use dualloops::mesh::{MeshError, PolygonSoup, TriMesh};

/// A random closed genus-0 mesh: a tetrahedron whose faces are split 1-to-3 at random,
/// each new vertex lifted slightly off the face so nothing is degenerate.
fn random_sphere(rng: &mut Rng, splits: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = vec![
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
    ];
    let mut t: Vec<[u32; 3]> = vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
    for _ in 0..splits {
        let f = rng.below(t.len());
        let [a, b, c] = t[f];
        let (pa, pb, pc) = (p[a as usize], p[b as usize], p[c as usize]);
        let n = (pb - pa).cross(pc - pa);
        let w = [rng.unit() + 0.2, rng.unit() + 0.2, rng.unit() + 0.2];
        let s = w[0] + w[1] + w[2];
        let q = (pa * w[0] + pb * w[1] + pc * w[2]) / s + n * 0.05;
        let d = p.len() as u32;
        p.push(q);
        t[f] = [a, b, d];
        t.push([b, c, d]);
        t.push([c, a, d]);
    }
    (p, t)
}

/// An n × m grid torus of revolution.
fn torus(n: u32, m: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let u = std::f64::consts::TAU * f64::from(i) / f64::from(n);
            let v = std::f64::consts::TAU * f64::from(j) / f64::from(m);
            let r = 2.0 + 0.7 * v.cos();
            p.push(DVec3::new(r * u.cos(), r * u.sin(), 0.7 * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    (p, t)
}

fn sorted(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Edge → incident face count, by brute force.
fn brute_edges(t: &[[u32; 3]]) -> BTreeMap<(u32, u32), usize> {
    let mut edges = BTreeMap::new();
    for tri in t {
        for i in 0..3 {
            *edges.entry(sorted(tri[i], tri[(i + 1) % 3])).or_insert(0) += 1;
        }
    }
    edges
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Number of groups of `items` after uniting the pairs.
fn count_groups(n: usize, pairs: impl Iterator<Item = (usize, usize)>) -> usize {
    let mut parent: Vec<usize> = (0..n).collect();
    for (a, b) in pairs {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        parent[ra] = rb;
    }
    (0..n).filter(|&x| find(&mut parent, x) == x).count()
}

/// Faces connected through shared vertices.
fn brute_components(t: &[[u32; 3]]) -> usize {
    let mut by_vertex: HashMap<u32, Vec<usize>> = HashMap::new();
    for (f, tri) in t.iter().enumerate() {
        for &v in tri {
            by_vertex.entry(v).or_default().push(f);
        }
    }
    let pairs: Vec<(usize, usize)> = by_vertex
        .values()
        .flat_map(|fs| fs.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>())
        .collect();
    count_groups(t.len(), pairs.into_iter())
}

/// Boundary loops as components of the boundary-edge graph (valid without bow-ties).
fn brute_boundary_loops(t: &[[u32; 3]]) -> usize {
    let boundary: Vec<(u32, u32)> = brute_edges(t)
        .into_iter()
        .filter(|&(_, c)| c == 1)
        .map(|(e, _)| e)
        .collect();
    let vertices: BTreeSet<u32> = boundary.iter().flat_map(|&(a, b)| [a, b]).collect();
    let index: HashMap<u32, usize> = vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    count_groups(
        vertices.len(),
        boundary.iter().map(|(a, b)| (index[a], index[b])),
    )
}

/// Largest number of fans around any vertex: faces at v united through edges at v.
fn brute_max_fans(t: &[[u32; 3]]) -> usize {
    let mut by_vertex: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (f, tri) in t.iter().enumerate() {
        for &v in tri {
            by_vertex.entry(v).or_default().push(f);
        }
    }
    by_vertex
        .iter()
        .map(|(&v, fs)| {
            let mut pairs = Vec::new();
            for i in 0..fs.len() {
                for j in i + 1..fs.len() {
                    let shared = t[fs[i]].iter().filter(|x| t[fs[j]].contains(x)).count();
                    if shared == 2 && t[fs[i]].contains(&v) {
                        pairs.push((i, j));
                    }
                }
            }
            count_groups(fs.len(), pairs.into_iter())
        })
        .max()
        .unwrap_or(0)
}

/// Whether (a, b, c) is a cyclic rotation of some triangle of the mesh.
fn has_oriented_face(mesh: &TriMesh, a: u32, b: u32, c: u32) -> bool {
    mesh.triangles()
        .iter()
        .any(|&t| t == [a, b, c] || t == [b, c, a] || t == [c, a, b])
}

/// Every structural invariant of the half-edge arrays, and the one-ring order.
fn check_invariants(mesh: &TriMesh) {
    for h in 0..mesh.n_halfedges() as u32 {
        assert_eq!(mesh.next(mesh.prev(h)), h);
        assert_eq!(mesh.face(mesh.next(h)), mesh.face(h));
        if let Some(t) = mesh.twin(h) {
            assert_eq!(mesh.twin(t), Some(h));
            assert_eq!(mesh.tail(t), mesh.head(h), "twins must run opposite");
            assert_eq!(mesh.edge(t), mesh.edge(h));
        }
        let [a, b] = mesh.edge_vertices(mesh.edge(h));
        assert_eq!(sorted(a, b), sorted(mesh.tail(h), mesh.head(h)));
    }
    for e in 0..mesh.n_edges() as u32 {
        assert_eq!(mesh.edge(mesh.edge_halfedge(e)), e);
    }
    let mut faces_seen = 0;
    for v in 0..mesh.n_vertices() as u32 {
        let out: Vec<u32> = mesh.outgoing(v).collect();
        assert!(out.iter().all(|&h| mesh.tail(h) == v));
        faces_seen += out.len();
        let ring: Vec<u32> = mesh.one_ring(v).collect();
        assert_eq!(ring.len(), mesh.valence(v));
        let distinct: BTreeSet<u32> = ring.iter().copied().collect();
        assert_eq!(distinct.len(), ring.len(), "one-ring repeats a vertex");
        // Consecutive neighbours span a counter-clockwise face with v.
        let pairs = if mesh.is_boundary_vertex(v) {
            ring.len() - 1
        } else {
            ring.len()
        };
        for i in 0..pairs {
            let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
            assert!(has_oriented_face(mesh, v, a, b), "ring of {v} out of order");
        }
    }
    assert_eq!(
        faces_seen,
        mesh.n_faces() * 3,
        "fans must cover every corner"
    );
}

fn check_against_brute_force(mesh: &TriMesh, t_in: &[[u32; 3]]) {
    check_invariants(mesh);
    let edges = brute_edges(t_in);
    assert_eq!(mesh.n_edges(), edges.len());
    assert_eq!(
        mesh.n_boundary_edges(),
        edges.values().filter(|&&c| c == 1).count()
    );
    assert_eq!(mesh.boundary_loops().len(), brute_boundary_loops(t_in));
    assert_eq!(mesh.components().count, brute_components(t_in));
    let v = t_in.iter().flatten().collect::<BTreeSet<_>>().len() as i64;
    assert_eq!(
        mesh.euler_characteristic(),
        v - edges.len() as i64 + t_in.len() as i64
    );
}

#[test]
fn random_spheres_match_brute_force() {
    let mut rng = Rng(1);
    for round in 0..40 {
        let (p, t) = random_sphere(&mut rng, round * 3);
        let mesh = TriMesh::new(p, t.clone()).unwrap();
        check_against_brute_force(&mesh, &t);
        assert_eq!(mesh.genus(), 0);
        assert!(mesh.is_closed());
        assert!(mesh.signed_volume() > 0.0);
        // Already consistent and outward: nothing changes.
        assert_eq!(mesh.triangles(), &t[..]);
    }
}

#[test]
fn tori_have_genus_one() {
    for (n, m) in [(3, 3), (4, 3), (8, 5), (12, 7)] {
        let (p, t) = torus(n, m);
        let mesh = TriMesh::new(p, t.clone()).unwrap();
        check_against_brute_force(&mesh, &t);
        assert_eq!(mesh.euler_characteristic(), 0);
        assert_eq!(mesh.genus(), 1);
        assert!(mesh.require_closed_connected().is_ok());
    }
}

#[test]
fn removing_faces_matches_brute_force_boundaries_and_fans() {
    let mut rng = Rng(7);
    let (mut ok, mut bowtie) = (0, 0);
    for round in 0..150 {
        let (p, mut t) = if round % 2 == 0 {
            random_sphere(&mut rng, 10 + round / 3)
        } else {
            torus(5 + (round % 4) as u32, 4)
        };
        let removals = 1 + rng.below(t.len() / 3);
        for _ in 0..removals {
            let f = rng.below(t.len());
            t.swap_remove(f);
        }
        let result = TriMesh::from_soup(PolygonSoup::new(p.clone(), t.clone()));
        let fans = brute_max_fans(&t);
        match result {
            Ok((mesh, repairs)) => {
                assert_eq!(fans, 1, "a bow-tie was accepted");
                ok += 1;
                // Renumbering drops the vertices no face uses; compare on used ones.
                let used: BTreeSet<u32> = t.iter().flatten().copied().collect();
                assert_eq!(repairs.unreferenced_vertices_removed, p.len() - used.len());
                let index: HashMap<u32, u32> = used
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (v, i as u32))
                    .collect();
                let renumbered: Vec<[u32; 3]> =
                    t.iter().map(|tri| tri.map(|v| index[&v])).collect();
                check_against_brute_force(&mesh, &renumbered);
                assert_eq!(mesh.triangles(), &renumbered[..]);
            }
            Err(MeshError::NonManifoldVertex { fans: n, .. }) => {
                assert!(fans > 1, "a manifold vertex was refused");
                assert!(n > 1);
                bowtie += 1;
            }
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    assert!(
        ok > 20 && bowtie > 20,
        "both cases must occur: {ok} ok, {bowtie} bow-ties"
    );
}

#[test]
fn random_flips_are_undone() {
    let mut rng = Rng(99);
    for round in 0..30 {
        let (p, t) = random_sphere(&mut rng, 5 + round * 4);
        let mut flipped = t.clone();
        let mut count = 0;
        for tri in flipped.iter_mut() {
            if rng.below(4) == 0 {
                tri.swap(0, 1);
                count += 1;
            }
        }
        let (mesh, repairs) = TriMesh::from_soup(PolygonSoup::new(p.clone(), flipped)).unwrap();
        check_invariants(&mesh);
        // Each face is back to its original orientation (up to rotation of its corners).
        for (got, want) in mesh.triangles().iter().zip(&t) {
            let [a, b, c] = *want;
            assert!(*got == [a, b, c] || *got == [b, c, a] || *got == [c, a, b]);
        }
        if 2 * count < t.len() {
            assert_eq!(repairs.faces_reoriented, count);
            assert_eq!(repairs.components_turned_outward, 0);
        } else if 2 * count > t.len() {
            // The majority is inside out: consistency flips the minority, then the
            // whole component is turned outward.
            assert_eq!(repairs.faces_reoriented, t.len() - count);
            assert_eq!(repairs.components_turned_outward, 1);
        }
        assert!(mesh.signed_volume() > 0.0);
    }
}

#[test]
fn shuffled_input_gives_the_same_topology() {
    let mut rng = Rng(5);
    let (p, t) = torus(9, 6);
    let reference = TriMesh::new(p.clone(), t.clone()).unwrap();
    for _ in 0..10 {
        let mut perm: Vec<u32> = (0..p.len() as u32).collect();
        for i in (1..perm.len()).rev() {
            perm.swap(i, rng.below(i + 1));
        }
        let mut q = vec![DVec3::ZERO; p.len()];
        for (old, &new) in perm.iter().enumerate() {
            q[new as usize] = p[old];
        }
        let mut s: Vec<[u32; 3]> = t.iter().map(|tri| tri.map(|v| perm[v as usize])).collect();
        for i in (1..s.len()).rev() {
            s.swap(i, rng.below(i + 1));
        }
        let mesh = TriMesh::new(q, s.clone()).unwrap();
        check_against_brute_force(&mesh, &s);
        assert_eq!(mesh.n_edges(), reference.n_edges());
        assert_eq!(mesh.genus(), 1);
        assert!((mesh.area() - reference.area()).abs() < 1e-9);
    }
}

#[test]
fn cube_dihedral_angles_and_sharp_edges() {
    let p = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
    ];
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let t: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    let mesh = TriMesh::new(p, t.clone()).unwrap();
    check_against_brute_force(&mesh, &t);
    assert_eq!(mesh.n_edges(), 18);
    let sharp = mesh.sharp_edges(60.0);
    assert_eq!(sharp.len(), 12);
    for e in 0..mesh.n_edges() as u32 {
        let angle = mesh.dihedral_angle(e).unwrap().to_degrees();
        if sharp.contains(&e) {
            assert!(
                (angle - 90.0).abs() < 1e-9,
                "convex edge: +90°, got {angle}"
            );
        } else {
            assert!(angle.abs() < 1e-9);
        }
    }
    assert!((mesh.signed_volume() - 1.0).abs() < 1e-12);
    assert!((mesh.area() - 6.0).abs() < 1e-12);
    assert!((mesh.mean_edge_length() - (12.0 + 6.0 * 2f64.sqrt()) / 18.0).abs() < 1e-12);
    let (lo, hi) = mesh.bounding_box();
    assert_eq!((lo, hi), (DVec3::ZERO, DVec3::ONE));
}

#[test]
fn concave_edges_have_negative_dihedral_angles() {
    // A tetrahedron with one vertex pushed through its opposite face is not a valid
    // solid, so use a closed "dented" octahedron instead: the top apex pushed down
    // below the equator's plane makes its four edges concave.
    let p = vec![
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(0.0, 0.0, -0.5),
        DVec3::new(0.0, 0.0, -2.0),
    ];
    let t = vec![
        [0, 1, 4],
        [1, 2, 4],
        [2, 3, 4],
        [3, 0, 4],
        [1, 0, 5],
        [2, 1, 5],
        [3, 2, 5],
        [0, 3, 5],
    ];
    let mesh = TriMesh::new(p, t).unwrap();
    assert!(mesh.signed_volume() > 0.0);
    for e in 0..mesh.n_edges() as u32 {
        let [a, b] = mesh.edge_vertices(e);
        let angle = mesh.dihedral_angle(e).unwrap();
        if a == 4 || b == 4 {
            assert!(angle < 0.0, "dent edge must be concave");
        } else if a.max(b) < 4 {
            assert!(angle > 0.0, "rim edge must be convex");
        }
    }
}
