//! The propagation graph P (paper 5.1): k-disks against a brute-force BFS, supports,
//! sheets and weights against independent 3D computations, the exponential map on flat
//! regions, field-aligned edges on a box and a cylinder, transitions, determinism.

use std::collections::{HashMap, VecDeque};

use dualloops::DVec3;
use dualloops::TriMesh;
use dualloops::covering::Covering;
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::shapes;
use dualloops::propagate::{DROPPED, PropagationGraph, PropagationOptions, exponential_map};

struct Setup {
    field: CrossField,
    cover: Covering,
    graph: PropagationGraph,
}

impl Setup {
    fn new(mesh: &TriMesh, field_options: &FieldOptions, options: &PropagationOptions) -> Setup {
        let field = cross_field(mesh, field_options).expect("field");
        let cover = Covering::new(&field);
        let graph = PropagationGraph::new(&field, &cover, options);
        Setup {
            field,
            cover,
            graph,
        }
    }
    fn default(mesh: &TriMesh) -> Setup {
        Setup::new(
            mesh,
            &FieldOptions::default(),
            &PropagationOptions::default(),
        )
    }
    fn mesh(&self) -> &TriMesh {
        self.field.mesh()
    }
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) as usize % n
    }
}

/// Maps an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * (a / t).round()
}

/// BFS distances from `v` up to `k` over outgoing half-edges, never entering a branch
/// point (`v` itself excluded from the result).
fn bfs(mesh: &TriMesh, cover: &Covering, v: u32, k: u32) -> HashMap<u32, u32> {
    let mut dist = HashMap::from([(v, 0u32)]);
    let mut queue = VecDeque::from([v]);
    while let Some(q) = queue.pop_front() {
        let d = dist[&q];
        if d == k {
            continue;
        }
        for h in mesh.outgoing(q) {
            let w = mesh.head(h);
            if !cover.is_branch_point(w) && !dist.contains_key(&w) {
                dist.insert(w, d + 1);
                queue.push_back(w);
            }
        }
    }
    dist.remove(&v);
    dist
}

/// The signed angle from sheet `s`'s direction to the mesh edge `h` (tail sheet `s`),
/// computed in 3D in each face of the edge and averaged.
fn theta_3d(field: &CrossField, cover: &Covering, h: u32, s: u8) -> f64 {
    let mesh = field.mesh();
    let d = mesh.halfedge_vector(h);
    let in_face = |corner: u32| {
        let g = mesh.face(corner);
        let dir = field.direction(g, cover.direction_in_face(corner, s));
        mesh.face_normal(g).dot(dir.cross(d)).atan2(dir.dot(d))
    };
    let a = in_face(h);
    match mesh.twin(h) {
        Some(t) => a + 0.5 * wrap(in_face(mesh.next(t)) - a),
        None => a,
    }
}

fn c_alpha(len: f64, theta: f64, alpha: f64) -> f64 {
    len * (theta.cos().powi(2) + alpha * alpha * theta.sin().powi(2)).sqrt()
}

/// Checks the k-disk, the supports and the per-vertex layout of `v`.
fn check_vertex(name: &str, s: &Setup, v: u32, support: &mut Vec<u32>) {
    let (mesh, cover, graph) = (s.mesh(), &s.cover, &s.graph);
    let all = graph.vertex_edges(v);
    if cover.is_branch_point(v) {
        assert!(all.is_empty(), "{name}: branch point {v} has edges");
        return;
    }
    let want = bfs(mesh, cover, v, graph.k_ring());
    let mut seen = HashMap::new();
    for sheet in 0..5u8 {
        let range = if sheet == DROPPED {
            graph.dropped_edges(v)
        } else {
            graph.edges(v, sheet)
        };
        let mut previous = None;
        for e in range {
            let t = graph.target(e);
            assert!(
                previous < Some(t),
                "{name}: ({v}, {sheet}) not sorted by target"
            );
            previous = Some(t);
            assert_eq!(graph.tail(e), v, "{name}: tail of edge {e}");
            assert_eq!(graph.sheet(e), sheet, "{name}: sheet of edge {e}");
            assert!(seen.insert(t, e).is_none(), "{name}: {v} → {t} twice");
            // The support: a valid edge path of BFS length avoiding branch points.
            support.clear();
            graph.support(e, support);
            let d = want.get(&t).copied();
            assert_eq!(Some(support.len() as u32), d, "{name}: support {v} → {t}");
            assert_eq!(graph.support_len(e), support.len());
            assert_eq!(mesh.tail(support[0]), v);
            assert_eq!(mesh.head(*support.last().unwrap()), t);
            for pair in support.windows(2) {
                assert_eq!(mesh.head(pair[0]), mesh.tail(pair[1]));
            }
            for &h in support.iter() {
                assert!(
                    !cover.is_branch_point(mesh.head(h)),
                    "{name}: through a branch point"
                );
            }
            assert_eq!(graph.last_halfedge(e), *support.last().unwrap());
            match graph.prefix(e) {
                None => assert_eq!(support.len(), 1),
                Some(p) => {
                    let mut shorter = Vec::new();
                    graph.support(p, &mut shorter);
                    assert_eq!(shorter, support[..support.len() - 1]);
                    assert_eq!(graph.tail(p), v);
                }
            }
            // Transitions follow the covering along the support.
            assert_eq!(
                graph.transition(e),
                cover.follow(support, 0),
                "{name}: transition"
            );
            let w = graph.weight(e);
            if sheet == DROPPED {
                assert!(w.is_infinite());
            } else {
                assert!(w.is_finite() && w > 0.0, "{name}: weight {w}");
            }
        }
    }
    let got: Vec<u32> = {
        let mut t: Vec<u32> = seen.keys().copied().collect();
        t.sort_unstable();
        t
    };
    let mut expected: Vec<u32> = want.keys().copied().collect();
    expected.sort_unstable();
    assert_eq!(got, expected, "{name}: k-disk of {v}");
}

fn test_meshes() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere", shapes::icosphere(1.0, 3)),
        ("torus", shapes::torus(2.0, 0.7, 24, 12)),
        (
            "rounded_box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.3, 12),
        ),
        ("demo", shapes::demo()),
    ]
}

#[test]
fn k_disks_match_brute_force_bfs() {
    let mut support = Vec::new();
    for (name, mesh) in test_meshes() {
        let s = Setup::default(&mesh);
        let mesh = s.mesh();
        let n = mesh.n_vertices();
        assert_eq!(s.graph.n_vertices(), n);
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ n as u64);
        let mut vertices: Vec<u32> = (0..40).map(|_| rng.below(n) as u32).collect();
        // Near branch points, where the BFS must route around them.
        for sing in s.field.singularities() {
            vertices.push(sing.vertex);
            vertices.extend(mesh.one_ring(sing.vertex));
        }
        for v in vertices {
            check_vertex(name, &s, v, &mut support);
        }
        // Every edge index lies in exactly one vertex's range.
        let total: usize = (0..n as u32).map(|v| s.graph.vertex_edges(v).len()).sum();
        assert_eq!(total, s.graph.n_edges());
        eprintln!(
            "{name}: {n} vertices, {} singular, {:.1} edges/vertex, {} dropped, {} B/vertex",
            s.field.singularities().len(),
            s.graph.n_edges() as f64 / n as f64,
            s.graph.n_dropped_edges(),
            s.graph.memory_bytes() / n
        );
    }
}

#[test]
fn sheets_and_weights_match_3d_recomputation() {
    for (name, mesh) in [
        ("demo", shapes::demo()),
        ("icosphere", shapes::icosphere(1.0, 3)),
    ] {
        let s = Setup::default(&mesh);
        let (mesh, cover, graph) = (s.mesh(), &s.cover, &s.graph);
        let alpha = graph.alpha();
        assert_eq!(alpha, 30.0);
        // The two faces of an edge agree on a sheet's direction up to < 45°.
        for h in 0..mesh.n_halfedges() as u32 {
            let Some(t) = mesh.twin(h) else { continue };
            if cover.is_branch_point(mesh.tail(h)) || cover.is_branch_point(mesh.head(h)) {
                continue;
            }
            let d = mesh.halfedge_vector(h);
            let angle = |corner: u32| {
                let g = mesh.face(corner);
                let dir = s.field.direction(g, cover.direction_in_face(corner, 0));
                mesh.face_normal(g).dot(dir.cross(d)).atan2(dir.dot(d))
            };
            let gap = wrap(angle(mesh.next(t)) - angle(h)).abs().to_degrees();
            assert!(
                gap <= 45.0 + 1e-9,
                "{name}: faces of edge {h} disagree by {gap}°"
            );
        }
        let (mut low, mut high) = (f64::INFINITY, 0.0f64);
        let mut support = Vec::new();
        for v in 0..mesh.n_vertices() as u32 {
            for sheet in 0..4u8 {
                for e in graph.edges(v, sheet) {
                    support.clear();
                    graph.support(e, &mut support);
                    let w = f64::from(graph.weight(e));
                    if let [h] = support[..] {
                        let theta = theta_3d(&s.field, cover, h, sheet);
                        let deg = theta.to_degrees();
                        assert!(
                            (-45.0 - 1e-6..45.0 + 1e-6).contains(&deg),
                            "{name}: 1-ring edge {e} at {deg}° on its sheet {sheet}"
                        );
                        let want = c_alpha(mesh.halfedge_vector(h).length(), theta, alpha);
                        assert!(
                            (w - want).abs() <= 1e-6 * want,
                            "{name}: 1-ring edge {e}: weight {w}, recomputed {want}"
                        );
                    } else {
                        let chord = mesh.position(graph.target(e)).distance(mesh.position(v));
                        let length: f64 = support
                            .iter()
                            .map(|&h| mesh.halfedge_vector(h).length())
                            .sum();
                        low = low.min(w / chord);
                        high = high.max(w / (alpha * length));
                    }
                }
            }
        }
        eprintln!("{name}: min w/chord {low:.4}, max w/(α·support length) {high:.4}");
        assert!(low >= 0.995, "{name}: an edge weighs {low} × its chord");
        assert!(
            high <= 1.0 + 1e-6,
            "{name}: an edge weighs {high} × α × its support"
        );
    }
}

/// The top face of a 2 × 2 × 2 sharp box with 16 cells a side, away from its edges.
fn box_setup() -> (Setup, Vec<u32>) {
    let mesh = shapes::sharp_box(DVec3::splat(2.0), 16);
    let field_options = FieldOptions {
        feature_angle_deg: Some(30.0),
        ..Default::default()
    };
    let s = Setup::new(&mesh, &field_options, &PropagationOptions::default());
    let inner: Vec<u32> = (0..s.mesh().n_vertices() as u32)
        .filter(|&v| {
            let p = s.mesh().position(v);
            p.z == 1.0 && p.x.abs() <= 0.375 + 1e-12 && p.y.abs() <= 0.375 + 1e-12
        })
        .collect();
    assert!(inner.len() >= 25, "{} inner vertices", inner.len());
    (s, inner)
}

#[test]
fn exponential_map_is_isometric_on_a_flat_face() {
    let (s, inner) = box_setup();
    let mesh = s.mesh();
    for &v in &inner {
        let disk = exponential_map(&s.field, &s.cover, v, 4);
        assert!(disk.len() > 40);
        assert_eq!(disk[0].vertex, v);
        assert_eq!(disk[0].position, glam::DVec2::ZERO);
        assert!(
            disk[1..]
                .iter()
                .all(|p| p.parent.is_some() && p.halfedge.is_some())
        );
        for a in &disk {
            for b in &disk {
                let flat = a.position.distance(b.position);
                let space = mesh.position(a.vertex).distance(mesh.position(b.vertex));
                assert!(
                    (flat - space).abs() < 1e-9,
                    "disk of {v}: {} – {}: {flat} in the plane, {space} in space",
                    a.vertex,
                    b.vertex
                );
            }
        }
        // The same disk as the graph's.
        let targets: Vec<u32> = {
            let mut t: Vec<u32> = s.graph.vertex_edges(v).map(|e| s.graph.target(e)).collect();
            t.sort_unstable();
            t
        };
        let mut points: Vec<u32> = disk[1..].iter().map(|p| p.vertex).collect();
        points.sort_unstable();
        assert_eq!(targets, points);
    }
}

#[test]
fn box_face_edges_follow_the_axes() {
    let (s, inner) = box_setup();
    let (mesh, graph) = (s.mesh(), &s.graph);
    let alpha = graph.alpha();
    // Precondition: the field on the top face is aligned with the axes.
    for f in 0..mesh.n_faces() as u32 {
        if mesh.face_normal(f).z > 0.999 {
            assert!(s.field.deviation(f, DVec3::X) < 1e-6);
        }
    }
    let (mut axis_edges, mut diagonal_edges) = (0, 0);
    for &v in &inner {
        assert!(graph.dropped_edges(v).is_empty());
        let reference = mesh.vertex_halfedge(v);
        for sheet in 0..4u8 {
            let dir = s.field.direction(
                mesh.face(reference),
                s.cover.direction_in_face(reference, sheet),
            );
            for e in graph.edges(v, sheet) {
                let d = mesh.position(graph.target(e)) - mesh.position(v);
                let len = d.length();
                // Angle from the nearest axis.
                let theta = d.y.abs().min(d.x.abs()).atan2(d.y.abs().max(d.x.abs()));
                let w = f64::from(graph.weight(e));
                let want = c_alpha(len, theta, alpha);
                assert!(
                    (w - want).abs() <= 2e-6 * want,
                    "edge {v} → {}: weight {w}, expected {want}",
                    graph.target(e)
                );
                if theta == 0.0 {
                    axis_edges += 1;
                    assert!((w - len).abs() <= 1e-6 * len);
                    // The sheet is the axis direction the edge runs along.
                    assert!(dir.dot(d) / len > 1.0 - 1e-9, "sheet {sheet} vs {d}");
                } else if (theta.to_degrees() - 45.0).abs() < 1e-9 {
                    diagonal_edges += 1;
                }
            }
        }
    }
    assert!(axis_edges >= 16 * inner.len());
    assert!(diagonal_edges > 0);
}

#[test]
fn cylinder_mantle_edges_follow_circumference_and_axis() {
    let mesh = shapes::capped_cylinder(1.0, 8.0, 32);
    let s = Setup::default(&mesh);
    let (mesh, graph) = (s.mesh(), &s.graph);
    let mut support = Vec::new();
    let (mut around_edges, mut along_edges) = (0, 0);
    let mut worst: f64 = 0.0;
    for v in 0..mesh.n_vertices() as u32 {
        let p = mesh.position(v);
        if p.z.abs() > 1.0 {
            continue;
        }
        let (mut around_sheet, mut along_sheet) = (None, None);
        for e in graph.vertex_edges(v) {
            let sheet = graph.sheet(e);
            assert_ne!(sheet, DROPPED);
            let q = mesh.position(graph.target(e));
            let w = f64::from(graph.weight(e));
            support.clear();
            graph.support(e, &mut support);
            if (q.z - p.z).abs() < 1e-9 {
                // Along the circumference: the arc length, on the circumferential sheet.
                let arc = q.truncate().angle_to(p.truncate()).abs();
                worst = worst.max((w / arc - 1.0).abs());
                assert!((w - arc).abs() <= 0.01 * arc, "around: {w} vs arc {arc}");
                assert!(*around_sheet.get_or_insert(sheet % 2) == sheet % 2);
                around_edges += 1;
            } else if q.truncate().distance(p.truncate()) < 1e-9 {
                let len = (q.z - p.z).abs();
                worst = worst.max((w / len - 1.0).abs());
                assert!((w - len).abs() <= 0.01 * len, "along: {w} vs {len}");
                assert!(*along_sheet.get_or_insert(sheet % 2) == sheet % 2);
                along_edges += 1;
            }
        }
        // The two directions lie on different sheets of M2.
        if let (Some(a), Some(b)) = (around_sheet, along_sheet) {
            assert_ne!(a, b, "vertex {v}");
        }
    }
    eprintln!("cylinder: {around_edges} around, {along_edges} along, worst {worst:.2e}");
    assert!(around_edges > 100 && along_edges > 100);
}

#[test]
fn same_graph_for_any_thread_count() {
    let mesh = shapes::demo();
    let field = cross_field(&mesh, &FieldOptions::default()).expect("field");
    let cover = Covering::new(&field);
    let build = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(|| PropagationGraph::new(&field, &cover, &PropagationOptions::default()))
    };
    let (one, two) = (build(1), build(2));
    assert_eq!(one, two);
    for e in 0..one.n_edges() as u32 {
        assert_eq!(one.weight(e).to_bits(), two.weight(e).to_bits());
    }
}

#[test]
fn options_are_clamped() {
    let mesh = shapes::icosphere(1.0, 2);
    let options = PropagationOptions {
        alpha: f64::NAN,
        k_ring: 0,
    };
    let s = Setup::new(&mesh, &FieldOptions::default(), &options);
    assert_eq!(s.graph.alpha(), 1.0);
    assert_eq!(s.graph.k_ring(), 1);
    let mut support = Vec::new();
    for v in 0..s.mesh().n_vertices() as u32 {
        check_vertex("k = 1", &s, v, &mut support);
        for e in s.graph.vertex_edges(v) {
            assert_eq!(s.graph.support_len(e), 1);
            // α = 1: the weight is the 2D length, the edge length for a one-ring edge.
            let len = s.mesh().halfedge_vector(s.graph.last_halfedge(e)).length();
            assert!((f64::from(s.graph.weight(e)) - len).abs() < 1e-6 * len);
        }
    }
}

#[test]
fn open_surface_builds_with_valid_supports() {
    // An icosphere with its top cap removed.
    let sphere = shapes::icosphere(1.0, 3);
    let (positions, triangles) = sphere.into_parts();
    let kept: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| t.iter().map(|&i| positions[i as usize].z).sum::<f64>() / 3.0 < 0.6)
        .collect();
    let mesh = TriMesh::new(positions, kept).expect("open mesh");
    assert!(!mesh.is_closed());
    let s = Setup::default(&mesh);
    let (mesh, graph) = (s.mesh(), &s.graph);
    let mut support = Vec::new();
    for v in 0..mesh.n_vertices() as u32 {
        check_vertex("open", &s, v, &mut support);
    }
    assert!(graph.n_edges() > 30 * mesh.n_vertices());
}

#[test]
fn transitions_follow_the_covering_on_every_edge() {
    let mut support = Vec::new();
    for (name, mesh) in [
        ("demo", shapes::demo()),
        (
            "rounded_box",
            shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.3, 12),
        ),
    ] {
        let s = Setup::default(&mesh);
        let (mesh, cover, graph) = (s.mesh(), &s.cover, &s.graph);
        for v in 0..mesh.n_vertices() as u32 {
            for e in graph.vertex_edges(v) {
                support.clear();
                graph.support(e, &mut support);
                assert_eq!(mesh.tail(support[0]), v);
                assert_eq!(
                    graph.transition(e),
                    cover.follow(&support, 0),
                    "{name}: edge {e}"
                );
                // The lifted step of every sheet.
                for sheet in 0..4u8 {
                    let arrive = (sheet + graph.transition(e)) % 4;
                    assert_eq!(arrive, cover.follow(&support, sheet));
                }
            }
        }
    }
}
