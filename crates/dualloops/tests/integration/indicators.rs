//! Separation indicators: counts, valid dual paths, shortest lengths against an
//! independent Bellman–Ford, homotopy generators that form a homology basis, the cut
//! test against a slow reference and on a known arrangement, determinism.

use crate::common::{Rng, random_loops, setup};

use std::collections::{HashSet, VecDeque};

use dualloops::DVec3;
use dualloops::covering::Covering;
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::{TriMesh, io, shapes};
use dualloops::propagate::{Loop, LoopSearch, SearchScratch};
use dualloops::separate::indicators::{DualPath, LoopCut, SeparationIndicators, SiKind};

fn field(mesh: &TriMesh) -> CrossField {
    cross_field(mesh, &FieldOptions::default()).expect("field")
}

fn rounded_box() -> TriMesh {
    shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.25, 24)
}

/// The expected number of indicators for n singularities on genus g.
fn expected_count(n: usize, g: usize) -> usize {
    n * n.saturating_sub(1) / 2 * (2 * g + 1) + n * 2 * g
}

/// The length of a dual path from point `pa` through its face centroids to `pb`.
fn path_length(mesh: &TriMesh, p: &DualPath, pa: DVec3, pb: DVec3) -> f64 {
    let c = |f: u32| mesh.face_centroid(f);
    let inner: f64 = p.faces.windows(2).map(|w| c(w[0]).distance(c(w[1]))).sum();
    pa.distance(c(p.faces[0])) + inner + c(*p.faces.last().unwrap()).distance(pb)
}

/// Structural checks every dual path must pass.
fn check_dual_path(mesh: &TriMesh, field: &CrossField, p: &DualPath, what: &str) {
    let n = p.faces.len();
    assert!(n >= 1, "{what}: empty");
    assert_eq!(p.dirs.len(), n, "{what}");
    assert_eq!(p.crossed.len(), if p.closed { n } else { n - 1 }, "{what}");
    assert_eq!(p.dirs[0], 0, "{what}");
    for (i, &h) in p.crossed.iter().enumerate() {
        let next = p.faces[(i + 1) % n];
        assert_eq!(
            mesh.face(h),
            p.faces[i],
            "{what}: crossed[{i}] not in faces[{i}]"
        );
        let t = mesh.twin(h).expect("crossed half-edges are interior");
        assert_eq!(
            mesh.face(t),
            next,
            "{what}: twin of crossed[{i}] not in the next face"
        );
        if i + 1 < n {
            assert_eq!(
                p.dirs[i + 1],
                (p.dirs[i] + field.matching(h)) % 4,
                "{what}: dirs inconsistent with matchings at {i}"
            );
        }
    }
    for i in 0..n.saturating_sub(2) {
        assert_ne!(p.faces[i], p.faces[i + 2], "{what}: backtracks at {i}");
    }
}

/// Every indicator: a valid dual path, its ends at its singularities, its stored length
/// that of the path. Returns the number of pair / self indicators.
fn check_all(field: &CrossField, si: &SeparationIndicators) -> (usize, usize) {
    let mesh = field.mesh();
    let sing = field.singularities();
    let (mut pairs, mut selfs) = (0, 0);
    for i in 0..si.len() {
        let p = si.path(i);
        let what = format!("SI {i} {:?}", si.kind(i));
        check_dual_path(mesh, field, &p, &what);
        assert!(!p.closed, "{what}");
        let (a, b) = si.ends(i).expect("constructed SIs have ends");
        match si.kind(i) {
            SiKind::Pair { a: x, b: y, .. } => {
                assert!(x < y && (x, y) == (a, b), "{what}");
                pairs += 1;
            }
            SiKind::SelfClass { a: x, class } => {
                assert!(class >= 1 && (x, x) == (a, b), "{what}");
                selfs += 1;
            }
            SiKind::Extra => panic!("{what}: no extras yet"),
        }
        let (va, vb) = (sing[a as usize].vertex, sing[b as usize].vertex);
        assert!(mesh.triangle(p.faces[0]).contains(&va), "{what}: start");
        assert!(
            mesh.triangle(*p.faces.last().unwrap()).contains(&vb),
            "{what}: end"
        );
        let len = path_length(mesh, &p, mesh.position(va), mesh.position(vb));
        assert!(
            (len - si.length(i)).abs() <= 1e-9 * len.max(1.0),
            "{what}: length {} vs path {len}",
            si.length(i)
        );
    }
    (pairs, selfs)
}

#[test]
fn rounded_box_has_28_valid_indicators() {
    let mesh = rounded_box();
    let f = field(&mesh);
    assert_eq!(f.singularities().len(), 8);
    let si = SeparationIndicators::new(&f);
    assert_eq!(si.len(), 28);
    assert!(!si.is_empty());
    assert_eq!(check_all(&f, &si), (28, 0));
    // Order: pairs (a < b) lexicographically, class 0 only on genus 0.
    let mut i = 0;
    for a in 0..8 {
        for b in a + 1..8 {
            assert_eq!(si.kind(i), SiKind::Pair { a, b, class: 0 });
            i += 1;
        }
    }
    for a in 0..8 {
        assert!(si.generators(a).is_empty());
    }
}

/// Shortest dual path lengths from singular vertex `a` by Bellman–Ford (relax every dual
/// edge until nothing changes), to the best face around `b`.
fn reference_length(mesh: &TriMesh, va: u32, vb: u32) -> f64 {
    let c: Vec<DVec3> = (0..mesh.n_faces() as u32)
        .map(|f| mesh.face_centroid(f))
        .collect();
    let mut dist = vec![f64::INFINITY; mesh.n_faces()];
    for f in mesh.vertex_faces(va) {
        dist[f as usize] = c[f as usize].distance(mesh.position(va));
    }
    loop {
        let mut changed = false;
        for h in 0..mesh.n_halfedges() as u32 {
            let Some(t) = mesh.twin(h) else { continue };
            let (f, g) = (mesh.face(h) as usize, mesh.face(t) as usize);
            let nd = dist[f] + c[f].distance(c[g]);
            if nd < dist[g] {
                dist[g] = nd;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    mesh.vertex_faces(vb)
        .map(|f| dist[f as usize] + c[f as usize].distance(mesh.position(vb)))
        .fold(f64::INFINITY, f64::min)
}

/// `mesh` with every vertex moved by up to `amount` · (its shortest edge) at random.
fn jittered(mesh: &TriMesh, rng: &mut Rng, amount: f64) -> TriMesh {
    let mut positions = mesh.positions().to_vec();
    for (v, p) in positions.iter_mut().enumerate() {
        let r = mesh
            .outgoing(v as u32)
            .map(|h| mesh.edge_length(mesh.edge(h)))
            .fold(f64::INFINITY, f64::min);
        let d = DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
        *p += d * (2.0 * amount * r);
    }
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("jittered mesh is valid")
}

#[test]
fn class0_lengths_are_shortest() {
    let mut rng = Rng(7);
    let bases = [
        shapes::icosphere(1.0, 3),
        shapes::rounded_box(DVec3::new(2.0, 1.0, 1.5), 0.3, 10),
        shapes::genus2(1),
    ];
    let mut compared = 0;
    for (k, base) in bases.iter().enumerate() {
        for _ in 0..2 {
            let mesh = jittered(base, &mut rng, 0.15);
            let f = field(&mesh);
            let mesh = f.mesh();
            let n = f.singularities().len();
            let si = SeparationIndicators::new(&f);
            let g = mesh.genus() as usize;
            assert_eq!(si.len(), expected_count(n, g), "shape {k}");
            check_all(&f, &si);
            // The class-0 length of a pair, by index, and the range of its classes.
            let first_of_pair = |a: usize, b: usize| {
                (0..a).map(|x| n - 1 - x).sum::<usize>() * (2 * g + 1) + (b - a - 1) * (2 * g + 1)
            };
            for _ in 0..6 {
                if n < 2 {
                    break;
                }
                let a = rng.below(n);
                let b = (a + 1 + rng.below(n - 1)) % n;
                let (a, b) = (a.min(b), a.max(b));
                let i = first_of_pair(a, b);
                assert_eq!(
                    si.kind(i),
                    SiKind::Pair {
                        a: a as u32,
                        b: b as u32,
                        class: 0
                    }
                );
                let want = reference_length(
                    mesh,
                    f.singularities()[a].vertex,
                    f.singularities()[b].vertex,
                );
                assert!(
                    (si.length(i) - want).abs() < 1e-9,
                    "shape {k} pair ({a}, {b}): {} vs {want}",
                    si.length(i)
                );
                // Every other class is a dual path between the same two: never shorter.
                for c in 1..=2 * g {
                    assert!(si.length(i + c) >= want - 1e-9);
                }
                compared += 1;
            }
        }
    }
    assert!(compared >= 12, "only {compared} comparisons");
}

/// Per mesh edge, how often (mod 2) the closed curve of a self SI of singular vertex
/// `va` crosses it: the path, closed around `va` through its fan of faces.
fn closed_parity(mesh: &TriMesh, p: &DualPath, va: u32) -> Vec<bool> {
    let mut parity = vec![false; mesh.n_edges()];
    for &h in &p.crossed {
        parity[mesh.edge(h) as usize] ^= true;
    }
    let fan: Vec<u32> = mesh.outgoing(va).collect();
    let pos = |f: u32| fan.iter().position(|&h| mesh.face(h) == f).unwrap();
    let (mut k, end) = (pos(*p.faces.last().unwrap()), pos(p.faces[0]));
    while k != end {
        // face(h) and the next face counter-clockwise share prev(h).
        parity[mesh.edge(mesh.prev(fan[k])) as usize] ^= true;
        k = (k + 1) % fan.len();
    }
    parity
}

/// Whether a mod-2 dual cycle (the set of mesh edges it crosses an odd number of times)
/// bounds, i.e. separates the surface: then the vertices can be two-coloured so that
/// exactly the crossed edges join vertices of different colours.
fn bounds(mesh: &TriMesh, cycle: &[bool]) -> bool {
    let mut colour = vec![None; mesh.n_vertices()];
    for start in 0..mesh.n_vertices() as u32 {
        if colour[start as usize].is_some() {
            continue;
        }
        colour[start as usize] = Some(false);
        let mut queue = VecDeque::from([start]);
        while let Some(v) = queue.pop_front() {
            let c = colour[v as usize].unwrap();
            for h in mesh.outgoing(v) {
                let w = mesh.head(h) as usize;
                let want = c ^ cycle[mesh.edge(h) as usize];
                match colour[w] {
                    None => {
                        colour[w] = Some(want);
                        queue.push_back(w as u32);
                    }
                    Some(x) if x != want => return false,
                    Some(_) => {}
                }
            }
        }
    }
    true
}

/// A homology basis of independent primal cycles (BFS tree, BFS cotree of the dual), as
/// edge sets.
fn primal_cycles(mesh: &TriMesh) -> Vec<Vec<bool>> {
    let nv = mesh.n_vertices();
    let mut parent_edge = vec![u32::MAX; nv];
    let mut seen = vec![false; nv];
    let mut in_tree = vec![false; mesh.n_edges()];
    let mut queue = VecDeque::from([0u32]);
    seen[0] = true;
    while let Some(v) = queue.pop_front() {
        for h in mesh.outgoing(v) {
            let w = mesh.head(h);
            if !seen[w as usize] {
                seen[w as usize] = true;
                parent_edge[w as usize] = mesh.edge(h);
                in_tree[mesh.edge(h) as usize] = true;
                queue.push_back(w);
            }
        }
    }
    let mut dual_tree = vec![false; mesh.n_edges()];
    let mut fseen = vec![false; mesh.n_faces()];
    let mut queue = VecDeque::from([0u32]);
    fseen[0] = true;
    while let Some(f) = queue.pop_front() {
        for h in 3 * f..3 * f + 3 {
            let t = mesh.twin(h).unwrap();
            let g = mesh.face(t);
            if !in_tree[mesh.edge(h) as usize] && !fseen[g as usize] {
                fseen[g as usize] = true;
                dual_tree[mesh.edge(h) as usize] = true;
                queue.push_back(g);
            }
        }
    }
    let mut cycles = Vec::new();
    for e in 0..mesh.n_edges() as u32 {
        if in_tree[e as usize] || dual_tree[e as usize] {
            continue;
        }
        let mut z = vec![false; mesh.n_edges()];
        z[e as usize] = true;
        for mut v in mesh.edge_vertices(e) {
            while parent_edge[v as usize] != u32::MAX {
                let pe = parent_edge[v as usize];
                z[pe as usize] ^= true;
                let [x, y] = mesh.edge_vertices(pe);
                v = if x == v { y } else { x };
            }
        }
        cycles.push(z);
    }
    cycles
}

/// The rank over Z2 of a set of bit rows.
fn rank_mod2(mut rows: Vec<u64>) -> usize {
    let mut rank = 0;
    for bit in 0..64 {
        let Some(p) = (rank..rows.len()).find(|&r| rows[r] >> bit & 1 == 1) else {
            continue;
        };
        rows.swap(rank, p);
        for r in 0..rows.len() {
            if r != rank && rows[r] >> bit & 1 == 1 {
                rows[r] ^= rows[rank];
            }
        }
        rank += 1;
    }
    rank
}

#[test]
fn genus_g_generators_form_a_homology_basis() {
    // Genus 1 from the shared kitten when there is one (the generated genus-1 shapes,
    // tori and the demo ring, have fields without singularities).
    let mut meshes = vec![
        ("genus 2", shapes::genus2(1)),
        ("genus 2, finer", shapes::genus2(2)),
    ];
    if let Some(dir) = crate::common::meshes_dir() {
        meshes.push(("kitten", io::load(&dir.join("kitten.obj")).unwrap().mesh));
    }
    for (name, mesh) in meshes {
        let f = field(&mesh);
        let mesh = f.mesh();
        let g = mesh.genus() as usize;
        let n = f.singularities().len();
        assert!(g >= 1 && n >= 2, "{name}: g {g}, n {n}");
        let si = SeparationIndicators::new(&f);
        assert_eq!(si.len(), expected_count(n, g), "{name}");
        let (pairs, selfs) = check_all(&f, &si);
        assert_eq!((pairs, selfs), (n * (n - 1) / 2 * (2 * g + 1), n * 2 * g));
        // Order: all pair classes, then the self classes of each singularity in turn.
        let mut i = 0;
        for a in 0..n as u32 {
            for b in a + 1..n as u32 {
                for class in 0..=2 * g as u32 {
                    assert_eq!(si.kind(i), SiKind::Pair { a, b, class });
                    i += 1;
                }
            }
        }
        // The checker sees a bounding cycle: the ring of faces around a vertex; and the
        // closure of a self SI around its singularity may go either way.
        let mut ring = vec![false; mesh.n_edges()];
        for h in mesh.outgoing(0) {
            ring[mesh.edge(h) as usize] = true;
        }
        assert!(bounds(mesh, &ring));
        let z = primal_cycles(mesh);
        assert_eq!(z.len(), 2 * g, "{name}: reference basis");
        for a in 0..n {
            let gens = si.generators(a);
            assert_eq!(gens.len(), 2 * g, "{name}: generators of {a}");
            assert_eq!(gens.iter().collect::<HashSet<_>>().len(), 2 * g, "{name}");
            let va = f.singularities()[a].vertex;
            let mut rows = Vec::new();
            for class in 1..=2 * g as u32 {
                assert_eq!(si.kind(i), SiKind::SelfClass { a: a as u32, class });
                let p = si.path(i);
                let parity = closed_parity(mesh, &p, va);
                assert!(!bounds(mesh, &parity), "{name}: self SI {i} separates");
                // Closed around the singularity the other way: still not bounding.
                let mut other = parity.clone();
                for h in mesh.outgoing(va) {
                    other[mesh.edge(h) as usize] ^= true;
                }
                assert!(!bounds(mesh, &other), "{name}: self SI {i} separates");
                // Its intersection numbers mod 2 with the reference basis.
                let row = z.iter().enumerate().fold(0u64, |row, (k, zk)| {
                    let odd = zk.iter().zip(&parity).filter(|(x, y)| **x && **y).count() % 2;
                    row | (odd as u64) << k
                });
                rows.push(row);
                i += 1;
            }
            // Non-degenerate intersection pairing: the 2g cycles are independent in
            // H1(M; Z2), i.e. a homology basis.
            assert_eq!(rank_mod2(rows), 2 * g, "{name}: generators of {a}");
        }
        assert_eq!(i, si.len());
        eprintln!("{name}: {n} singularities, genus {g}, {} SIs", si.len());
    }
}

#[test]
fn no_singularities_no_indicators() {
    let mesh = shapes::torus(2.0, 0.7, 48, 18);
    let f = field(&mesh);
    if !f.singularities().is_empty() {
        eprintln!("torus field has singularities: skipped");
        return;
    }
    let si = SeparationIndicators::new(&f);
    assert!(si.is_empty());
    assert_eq!(si.kind(0), SiKind::Extra);
    assert!(si.path(0).faces.is_empty());
    assert!(si.ends(0).is_none());
}

/// Checks the indicators of a surface with boundary: 2g + b − 1 generators per
/// singularity (the rank of its fundamental group), valid paths.
fn check_with_boundary(name: &str, mesh: &TriMesh) {
    let Ok(f) = cross_field(mesh, &FieldOptions::default()) else {
        eprintln!("{name}: no field on a surface with boundary: skipped");
        return;
    };
    let mesh = f.mesh();
    let b = mesh.boundary_loops().len();
    assert!(b > 0);
    let rank = (1 - mesh.euler_characteristic()) as usize;
    let n = f.singularities().len();
    let si = SeparationIndicators::new(&f);
    assert_eq!(
        si.len(),
        n * n.saturating_sub(1) / 2 * (rank + 1) + n * rank,
        "{name}: {n} singularities"
    );
    check_all(&f, &si);
    for a in 0..n {
        let gens = si.generators(a);
        assert_eq!(gens.len(), rank, "{name}");
        assert!(gens.iter().all(|&e| !mesh.is_boundary_edge(e)));
    }
    eprintln!(
        "{name}: {n} singularities, {b} boundary loops, {rank} generators each, {} SIs",
        si.len()
    );
}

#[test]
fn boundary_surfaces_get_their_fundamental_group() {
    // A rounded box with holes in the middle of its top and bottom: an annulus (χ = 0,
    // one generator) with its corner singularities; with only the top hole, a disc.
    let base = rounded_box();
    let (positions, triangles) = base.into_parts();
    let hole = |t: &[u32; 3], top: bool| {
        t.iter().all(|&v| {
            let p = positions[v as usize];
            p.x.abs() < 0.4 && p.y.abs() < 0.3 && (if top { p.z > 0.45 } else { p.z < -0.45 })
        })
    };
    let annulus: Vec<[u32; 3]> = triangles
        .iter()
        .filter(|t| !hole(t, true) && !hole(t, false))
        .copied()
        .collect();
    let disc: Vec<[u32; 3]> = triangles
        .iter()
        .filter(|t| !hole(t, true))
        .copied()
        .collect();
    let annulus = TriMesh::new(positions.clone(), annulus).expect("annulus");
    assert_eq!(annulus.euler_characteristic(), 0);
    assert_eq!(annulus.boundary_loops().len(), 2);
    check_with_boundary("annulus", &annulus);
    let disc = TriMesh::new(positions, disc).expect("disc");
    assert_eq!(disc.euler_characteristic(), 1);
    check_with_boundary("disc", &disc);
    if let Some(dir) = crate::common::meshes_dir() {
        let path = dir.join("bunny_boundary.obj");
        if path.is_file() {
            check_with_boundary("bunny_boundary", &io::load(&path).unwrap().mesh);
        }
    }
}

#[test]
fn from_faces_extras_and_vertices() {
    let mesh = rounded_box();
    let f = field(&mesh);
    let mesh = f.mesh();
    let mut si = SeparationIndicators::new(&f);
    let p = si.path(3);
    let rebuilt = DualPath::from_faces(mesh, &f, p.faces.clone(), false).unwrap();
    assert_eq!(rebuilt, p);
    let len = si.length(3);
    let ends = si.ends(3);
    let i = si.push_extra(rebuilt, len);
    assert_eq!(i, 28);
    assert_eq!(si.len(), 29);
    assert_eq!(si.kind(i), SiKind::Extra);
    assert_eq!(si.path(i), p);
    assert_eq!(si.length(i), len);
    assert_eq!(si.ends(i), ends, "ends of an extra from its end faces");
    // A closed cycle: the faces around a regular vertex.
    let v = (0..mesh.n_vertices() as u32)
        .find(|&v| f.vertex_index_quarters()[v as usize] == 0)
        .unwrap();
    let ring: Vec<u32> = mesh.vertex_faces(v).collect();
    let cycle = DualPath::from_faces(mesh, &f, ring.clone(), true).unwrap();
    check_dual_path(mesh, &f, &cycle, "ring");
    assert_eq!(cycle.crossed.len(), ring.len());
    let j = si.push_extra(cycle, 1.0);
    assert_eq!(si.ends(j), None);
    // Not adjacent, or empty: no path.
    let far = (0..mesh.n_faces() as u32)
        .find(|&g| {
            !mesh
                .triangle(g)
                .iter()
                .any(|x| mesh.triangle(ring[0]).contains(x))
        })
        .unwrap();
    assert!(DualPath::from_faces(mesh, &f, vec![ring[0], far], false).is_none());
    assert!(DualPath::from_faces(mesh, &f, vec![], false).is_none());
    assert!(DualPath::from_faces(mesh, &f, vec![ring[0], ring[0]], false).is_none());
    assert!(DualPath::from_faces(mesh, &f, vec![u32::MAX], false).is_none());
    // Vertices: distinct, first-seen order, exactly those of the faces.
    let vs = p.vertices(mesh);
    let set: HashSet<u32> = vs.iter().copied().collect();
    assert_eq!(set.len(), vs.len());
    let all: HashSet<u32> = p.faces.iter().flat_map(|&g| mesh.triangle(g)).collect();
    assert_eq!(set, all);
    assert_eq!(&vs[..3], &mesh.triangle(p.faces[0])[..]);
}

/// Crossings by scanning every loop step for every step of the path.
fn slow_crossings(mesh: &TriMesh, covering: &Covering, lp: &Loop, p: &DualPath) -> [u32; 4] {
    let mut count = [0u32; 4];
    let n = lp.vertices.len();
    for (i, &c) in p.crossed.iter().enumerate() {
        for j in 0..n {
            let (v, w) = (lp.vertices[j], lp.vertices[(j + 1) % n]);
            let h = mesh.halfedge_between(v, w).unwrap();
            if mesh.edge(h) != mesh.edge(c) {
                continue;
            }
            let k = if mesh.face(h) == p.faces[i] {
                covering.direction_in_face(h, lp.sheets[j])
            } else {
                let t = mesh.twin(h).unwrap();
                assert_eq!(mesh.face(t), p.faces[i]);
                covering.direction_in_face(t, lp.sheets[(j + 1) % n])
            };
            count[((4 + k - p.dirs[i]) % 4) as usize] += 1;
        }
    }
    count
}

#[test]
fn loop_cut_matches_slow_reference() {
    let mut checked = 0;
    for (k, mesh) in [rounded_box(), shapes::genus2(1)].iter().enumerate() {
        let setup = setup(mesh);
        let (mesh, covering) = (setup.field.mesh(), &setup.covering);
        let si = SeparationIndicators::new(&setup.field);
        let loops = random_loops(&setup, 6, 11 + k as u64, false);
        assert!(loops.len() >= 4, "only {} loops", loops.len());
        let paths: Vec<DualPath> = (0..si.len()).map(|i| si.path(i)).collect();
        let mut crossed_any = 0;
        for lp in &loops {
            // The loop's direction in the two faces of each edge agrees via the matching.
            let n = lp.vertices.len();
            for j in 0..n {
                let h = mesh
                    .halfedge_between(lp.vertices[j], lp.vertices[(j + 1) % n])
                    .unwrap();
                let t = mesh.twin(h).unwrap();
                assert_eq!(
                    covering.direction_in_face(t, lp.sheets[(j + 1) % n]),
                    (covering.direction_in_face(h, lp.sheets[j]) + setup.field.matching(h)) % 4
                );
            }
            let cut = LoopCut::new(mesh, covering, lp);
            assert_eq!(cut.n_passes(), 2 * n);
            for p in &paths {
                let fast = cut.crossings(p);
                assert_eq!(fast, slow_crossings(mesh, covering, lp, p));
                let total: u32 = fast.iter().sum();
                let lifts = fast.iter().filter(|&&x| x > 0).count();
                assert_eq!(cut.cuts(p), total % 2 == 1 || lifts > 1);
                crossed_any += usize::from(total > 0);
                checked += 1;
            }
        }
        assert!(crossed_any > 0, "shape {k}: no loop crosses any SI");
    }
    eprintln!("{checked} loop/SI pairs checked");
}

#[test]
fn equator_loop_separates_top_from_bottom_corners() {
    let mesh = rounded_box();
    let setup = setup(&mesh);
    let (mesh, covering) = (setup.field.mesh(), &setup.covering);
    let v = (0..mesh.n_vertices() as u32)
        .min_by(|&x, &y| {
            let p = DVec3::new(1.0, 0.0, 0.0);
            mesh.position(x)
                .distance(p)
                .total_cmp(&mesh.position(y).distance(p))
        })
        .unwrap();
    // The sheet at v pointing along ±y: the loop runs horizontally around the box.
    let h = mesh.vertex_halfedge(v);
    let s = (0..4u8)
        .max_by(|&a, &b| {
            let da = setup
                .field
                .direction(h / 3, covering.direction_in_face(h, a))
                .y;
            let db = setup
                .field
                .direction(h / 3, covering.direction_in_face(h, b))
                .y;
            da.total_cmp(&db)
        })
        .unwrap();
    let search = LoopSearch::new(mesh, covering, &setup.graph);
    let lp = search
        .minimal_loop(v, s, f64::INFINITY, &mut SearchScratch::default())
        .expect("an equator loop");
    let zmax = lp
        .vertices
        .iter()
        .map(|&w| mesh.position(w).z.abs())
        .fold(0.0, f64::max);
    let zsing = setup
        .field
        .singularities()
        .iter()
        .map(|s| mesh.position(s.vertex).z.abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        zmax < zsing,
        "the loop leaves the equator: |z| up to {zmax}, singularities at {zsing}"
    );
    let cut = LoopCut::new(mesh, covering, &lp);
    let si = SeparationIndicators::new(&setup.field);
    let top = |a: u32| {
        mesh.position(setup.field.singularities()[a as usize].vertex)
            .z
            > 0.0
    };
    let (mut across, mut same) = (0, 0);
    for i in 0..si.len() {
        let (a, b) = si.ends(i).unwrap();
        let p = si.path(i);
        if top(a) != top(b) {
            assert!(
                cut.cuts(&p),
                "SI {i} ({a}, {b}) across the equator is not cut"
            );
            assert_eq!(cut.crossings(&p).iter().sum::<u32>() % 2, 1);
            across += 1;
        } else {
            assert!(!cut.cuts(&p), "SI {i} ({a}, {b}) on one side is cut");
            same += 1;
        }
    }
    assert_eq!((across, same), (16, 12));
}

#[test]
fn deterministic_across_runs_and_thread_counts() {
    let mesh = shapes::genus2(1);
    let f = field(&mesh);
    let run = |threads: usize| {
        crate::common::with_threads(threads, || {
            let si = SeparationIndicators::new(&f);
            (0..si.len())
                .map(|i| (si.kind(i), si.length(i).to_bits(), si.path(i)))
                .collect::<Vec<_>>()
        })
    };
    let one = run(1);
    assert!(!one.is_empty());
    assert_eq!(one, run(1));
    assert_eq!(one, run(2));
}

#[test]
fn fertility_counts_and_build_time() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let path = dir.join("fertility.obj");
    if !path.is_file() {
        eprintln!("{} not found: skipped", path.display());
        return;
    }
    let mesh = io::load(&path).unwrap().mesh;
    let f = field(&mesh);
    let g = f.mesh().genus() as usize;
    let n = f.singularities().len();
    let start = std::time::Instant::now();
    let si = SeparationIndicators::new(&f);
    let secs = start.elapsed().as_secs_f64();
    let selfs = (0..si.len())
        .filter(|&i| matches!(si.kind(i), SiKind::SelfClass { .. }))
        .count();
    assert_eq!(g, 4);
    assert_eq!(si.len(), expected_count(n, g));
    assert_eq!(selfs, n * 2 * g);
    for a in 0..n {
        assert_eq!(si.generators(a).len(), 2 * g);
    }
    let start = std::time::Instant::now();
    let paths: Vec<DualPath> = (0..si.len()).map(|i| si.path(i)).collect();
    let materialise = start.elapsed().as_secs_f64();
    let steps: usize = paths.iter().map(|p| p.crossed.len()).sum();
    // Cut tests of every SI against "loops" made of the vertex rings around the
    // vertices of a few SIs (lifted with the covering; they need not close on M4).
    let mesh = f.mesh();
    let covering = Covering::new(&f);
    let rings = ring_loops(mesh, &covering, &si, 20);
    let start = std::time::Instant::now();
    let mut cut = 0;
    for lp in &rings {
        let lc = LoopCut::new(mesh, &covering, lp);
        cut += paths.iter().filter(|p| lc.cuts(p)).count();
    }
    let per_loop = start.elapsed().as_secs_f64() / rings.len().max(1) as f64;
    assert!(cut > 0, "the rings around SI vertices cut some SI");
    eprintln!(
        "fertility: {} faces, {n} singularities, genus {g}: {} pair + {selfs} self SIs, \
         built in {secs:.3} s, {:.1} MB; all paths materialised in {materialise:.3} s \
         ({:.0} steps on average); cut tests {:.2} ms per loop (serial) over all SIs",
        f.mesh().n_faces(),
        si.len() - selfs,
        si.memory_bytes() as f64 / 1e6,
        steps as f64 / si.len().max(1) as f64,
        per_loop * 1e3
    );
}

/// Loops around vertex rings near the vertices of a few SIs, lifted with the covering:
/// they need not close on M4, which gives the cut test odd lift patterns.
fn ring_loops(
    mesh: &TriMesh,
    covering: &Covering,
    si: &SeparationIndicators,
    count: usize,
) -> Vec<Loop> {
    (0..si.len())
        .step_by(si.len() / count + 1)
        .filter_map(|i| {
            let p = si.path(i);
            let v = *p.vertices(mesh).iter().find(|&&v| {
                !mesh.is_boundary_vertex(v)
                    && mesh.one_ring(v).all(|w| !covering.is_branch_point(w))
            })?;
            ring_loop(mesh, covering, v, (i % 4) as u8)
        })
        .collect()
}

/// The ring of neighbours around `v` as a loop, lifted from sheet `sheet`.
fn ring_loop(mesh: &TriMesh, covering: &Covering, v: u32, sheet: u8) -> Option<Loop> {
    let ring = Covering::ring_around(mesh, v);
    let mut sheets = vec![sheet];
    for &h in &ring[..ring.len().checked_sub(1)?] {
        sheets.push(covering.step(h, *sheets.last()?));
    }
    Some(Loop {
        vertices: ring.iter().map(|&h| mesh.tail(h)).collect(),
        sheets,
        graph_edges: Vec::new(),
        corners: Vec::new(),
        start: (mesh.tail(ring[0]), sheet),
        cost: 0.0,
    })
}

#[test]
fn cut_by_matches_the_materialised_filter() {
    let mut meshes = vec![
        ("rounded box", rounded_box()),
        ("genus 2", shapes::genus2(1)),
        ("genus 2, finer", shapes::genus2(2)),
    ];
    if let Some(dir) = crate::common::meshes_dir() {
        for name in ["double_torus.obj", "kitten.obj"] {
            let path = dir.join(name);
            if path.is_file() {
                meshes.push((name, io::load(&path).unwrap().mesh));
            }
        }
    }
    let mut rng = Rng(2024);
    let (mut checked, mut cut_higher, mut cancelled, mut cut_cancelled) = (0, 0, 0, 0);
    for (k, (name, mesh)) in meshes.iter().enumerate() {
        let setup = setup(mesh);
        let (mesh, covering) = (setup.field.mesh(), &setup.covering);
        let mut si = SeparationIndicators::new(&setup.field);
        let nr = si.len();
        // Pair SIs of class ≥ 1 whose path no longer crosses their generator: T_b led
        // straight back across it and the reduction cancelled the step.
        let is_cancelled: Vec<bool> = (0..nr)
            .map(|i| match si.kind(i) {
                SiKind::Pair { a, class, .. } if class > 0 => {
                    let e = si.generators(a as usize)[class as usize - 1];
                    !si.path(i).crossed.iter().any(|&h| mesh.edge(h) == e)
                }
                _ => false,
            })
            .collect();
        cancelled += is_cancelled.iter().filter(|&&c| c).count();
        eprintln!(
            "{name}: {} faces, genus {}, {} singularities, {nr} SIs",
            mesh.n_faces(),
            mesh.genus(),
            setup.field.singularities().len()
        );
        // Extras: copies of constructed SIs, a reversed one, a closed ring.
        for _ in 0..3 {
            let i = rng.below(nr);
            si.push_extra(si.path(i), si.length(i));
        }
        let mut rev = si.path(rng.below(nr)).faces;
        rev.reverse();
        let rev = DualPath::from_faces(mesh, &setup.field, rev, false).unwrap();
        si.push_extra(rev, 1.0);
        let v = (0..mesh.n_vertices() as u32)
            .find(|&v| !mesh.is_boundary_vertex(v) && !covering.is_branch_point(v))
            .unwrap();
        let ring =
            DualPath::from_faces(mesh, &setup.field, mesh.vertex_faces(v).collect(), true).unwrap();
        si.push_extra(ring, 1.0);
        let paths: Vec<DualPath> = (0..si.len()).map(|i| si.path(i)).collect();
        let mut loops = random_loops(&setup, 5, 31 + k as u64, false);
        assert!(loops.len() >= 3, "{name}: only {} loops", loops.len());
        loops.extend(ring_loops(mesh, covering, &si, 8));
        for lp in &loops {
            let cut = LoopCut::new(mesh, covering, lp);
            let all = vec![true; si.len()];
            let half: Vec<bool> = (0..si.len()).map(|_| rng.below(2) == 0).collect();
            let few: Vec<bool> = (0..si.len()).map(|_| rng.below(10) == 0).collect();
            let short: Vec<bool> = all[..si.len() / 2].to_vec();
            for mask in [&all, &half, &few, &short, &Vec::new()] {
                let want: Vec<u32> = (0..si.len() as u32)
                    .filter(|&j| mask.get(j as usize) == Some(&true))
                    .filter(|&j| cut.cuts(&paths[j as usize]))
                    .collect();
                assert_eq!(si.cut_by(&cut, mask), want, "{name}");
                checked += want.len();
            }
            for j in 0..nr {
                if !cut.cuts(&paths[j]) {
                    continue;
                }
                match si.kind(j) {
                    SiKind::Pair { class: 0, .. } => {}
                    _ => cut_higher += 1,
                }
                cut_cancelled += usize::from(is_cancelled[j]);
            }
        }
    }
    eprintln!(
        "{checked} cut SIs agree; {cut_higher} cuts of class ≥ 1; {cancelled} SIs with \
         cancelled generator steps, {cut_cancelled} of those cut"
    );
    assert!(cut_higher > 0, "no class ≥ 1 SI was cut");
    assert!(
        cancelled > 0 && cut_cancelled > 0,
        "the reduction went untested"
    );
}

#[test]
fn cut_by_on_casting_agrees_and_is_faster() {
    let Some(dir) = crate::common::meshes_dir() else {
        return;
    };
    let path = dir.join("casting.obj");
    if !path.is_file() {
        eprintln!("{} not found: skipped", path.display());
        return;
    }
    let setup = setup(&io::load(&path).unwrap().mesh);
    let (mesh, covering) = (setup.field.mesh(), &setup.covering);
    let si = SeparationIndicators::new(&setup.field);
    let mut loops = random_loops(&setup, 4, 5, false);
    loops.extend(ring_loops(mesh, covering, &si, 8).into_iter().take(4));
    let mut rng = Rng(99);
    let uncut: Vec<bool> = (0..si.len()).map(|_| rng.below(4) != 0).collect();
    let (mut slow, mut fast, mut cut) = (0.0, 0.0, 0);
    for lp in &loops {
        let lc = LoopCut::new(mesh, covering, lp);
        let start = std::time::Instant::now();
        let want: Vec<u32> = (0..si.len() as u32)
            .filter(|&j| uncut[j as usize] && lc.cuts(&si.path(j as usize)))
            .collect();
        slow += start.elapsed().as_secs_f64();
        let start = std::time::Instant::now();
        let got = si.cut_by(&lc, &uncut);
        fast += start.elapsed().as_secs_f64();
        assert_eq!(got, want);
        cut += want.len();
    }
    let n = loops.len().max(1) as f64;
    eprintln!(
        "casting: {} SIs, {} loops, {cut} cuts; per loop {:.1} ms materialising (serial), \
         {:.2} ms cut_by",
        si.len(),
        loops.len(),
        slow / n * 1e3,
        fast / n * 1e3
    );
    assert!(cut > 0);
}
