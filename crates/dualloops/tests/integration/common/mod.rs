//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use dualloops::DVec3;
use dualloops::covering::Covering;
use dualloops::field::{CrossField, FieldOptions, cross_field};
use dualloops::mesh::TriMesh;
use dualloops::propagate::{
    Loop, LoopSearch, Obstacles, PropagationGraph, PropagationOptions, SearchScratch,
};

/// A field with its covering and default propagation graph: the input of loop searches.
pub struct Setup {
    /// The cross field (owning the mesh).
    pub field: CrossField,
    /// Its covering.
    pub covering: Covering,
    /// The propagation graph with default options.
    pub graph: PropagationGraph,
}

/// The default field, covering and propagation graph of `mesh`.
pub fn setup(mesh: &TriMesh) -> Setup {
    let field = cross_field(mesh, &FieldOptions::default()).expect("a field");
    let covering = Covering::new(&field);
    let graph = PropagationGraph::new(&field, &covering, &PropagationOptions::default());
    Setup {
        field,
        covering,
        graph,
    }
}

/// The field of `mesh` and its separation, all with default options.
pub fn separated(mesh: &TriMesh) -> (CrossField, dualloops::separate::Separation) {
    let s = setup(mesh);
    let options = dualloops::separate::SeparationOptions::default();
    let sep = dualloops::separate::separate(&s.field, &s.covering, &s.graph, &options)
        .expect("a separation");
    (s.field, sep)
}

/// The shared test meshes: `DUALLOOPS_MESHES` if set (and then it must exist: the test
/// fails rather than skips), else the folder beside the checkout if there is one.
pub fn meshes_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("DUALLOOPS_MESHES") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.is_dir(),
            "DUALLOOPS_MESHES={} is not a folder",
            dir.display()
        );
        return Some(dir);
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("note: no shared meshes found (set DUALLOOPS_MESHES); skipped");
        None
    }
}

/// The `.obj` files of the shared meshes folder, sorted by name.
pub fn obj_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("the meshes folder is readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    files
}

/// Up to `count` minimal loops from seeded random starts (20 tries per loop). With
/// `greedy`, each loop is an obstacle for the next, so they never cross on M2, as in a
/// greedy arrangement.
pub fn random_loops(setup: &Setup, count: usize, seed: u64, greedy: bool) -> Vec<Loop> {
    let mesh = setup.field.mesh();
    let mut obstacles = Obstacles::new(mesh, setup.graph.k_ring());
    let mut loops = Vec::new();
    let mut rng = Rng(seed);
    let mut scratch = SearchScratch::default();
    for _ in 0..20 * count {
        if loops.len() == count {
            break;
        }
        let v = rng.below(mesh.n_vertices()) as u32;
        let s = rng.below(4) as u8;
        if setup.covering.is_branch_point(v) {
            continue;
        }
        let search = LoopSearch::new(mesh, &setup.covering, &setup.graph).avoiding(&obstacles);
        if let Some(lp) = search.minimal_loop(v, s, f64::INFINITY, &mut scratch) {
            if greedy {
                obstacles.add_loop(mesh, &lp);
            }
            loops.push(lp);
        }
    }
    loops
}

/// Runs `f` on a pool of `threads` worker threads (for determinism tests).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// SplitMix64: a tiny deterministic generator, so the tests need no `rand`.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `mesh` with every vertex moved along its (area-weighted) normal by a uniform amount in
/// ±`amount` mean edge lengths, from seed `seed`: the same shape, made rough.
pub fn noisy(mesh: &TriMesh, amount: f64, seed: u64) -> TriMesh {
    let mut normals = vec![dualloops::DVec3::ZERO; mesh.n_vertices()];
    for f in 0..mesh.n_faces() as u32 {
        let n = mesh.face_area_vector(f);
        for v in mesh.triangle(f) {
            normals[v as usize] += n;
        }
    }
    let h = mesh.mean_edge_length();
    let mut rng = Rng(seed);
    let positions = mesh
        .positions()
        .iter()
        .zip(&normals)
        .map(|(&p, n)| p + n.normalize_or_zero() * (2.0 * rng.unit() - 1.0) * amount * h)
        .collect();
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("the same connectivity")
}

/// The unit octahedron's corners: ±x, ±y, ±z.
pub const OCTAHEDRON_POSITIONS: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
];

/// The unit octahedron's faces, outward oriented.
pub const OCTAHEDRON_FACES: [[u32; 3]; 8] = [
    [0, 2, 4],
    [2, 1, 4],
    [1, 3, 4],
    [3, 0, 4],
    [2, 0, 5],
    [1, 2, 5],
    [3, 1, 5],
    [0, 3, 5],
];
pub mod quads;

/// A loop along the closed vertex path `vertices` on sheet 0, with no graph edges or
/// corners: for tests where only its path matters.
pub fn bare_loop(vertices: Vec<u32>) -> Loop {
    Loop {
        sheets: vec![0; vertices.len()],
        graph_edges: Vec::new(),
        corners: Vec::new(),
        start: (vertices[0], 0),
        cost: 0.0,
        vertices,
    }
}

/// The vertex nearest to `p`.
pub fn nearest(mesh: &TriMesh, p: DVec3) -> u32 {
    (0..mesh.n_vertices() as u32)
        .min_by(|&a, &b| {
            let da = mesh.position(a).distance_squared(p);
            let db = mesh.position(b).distance_squared(p);
            da.total_cmp(&db)
        })
        .unwrap()
}

/// The 3D direction of sheet `s` at vertex `v` (in its reference face).
pub fn sheet_direction(setup: &Setup, v: u32, s: u8) -> DVec3 {
    let mesh = setup.field.mesh();
    let h = mesh.vertex_halfedge(v);
    setup
        .field
        .direction(h / 3, setup.covering.direction_in_face(h, s))
}

/// The square `[-h, h]²`, counter-clockwise: a plate's outline.
pub fn square(h: f64) -> Vec<glam::DVec2> {
    [(-h, -h), (h, -h), (h, h), (-h, h)]
        .into_iter()
        .map(|(x, y)| glam::DVec2::new(x, y))
        .collect()
}

/// The regular `n`-gon of radius `r` around `c`: a round hole's outline.
pub fn circle(c: glam::DVec2, r: f64, n: usize) -> Vec<glam::DVec2> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            c + glam::DVec2::new(r * t.cos(), r * t.sin())
        })
        .collect()
}

/// An L-shaped outline, 2 × 2 with a 1 × 1 square cut out: five convex corners and a
/// reflex one.
pub fn l_outline() -> Vec<glam::DVec2> {
    [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ]
    .into_iter()
    .map(|(x, y)| glam::DVec2::new(x, y))
    .collect()
}

/// The `n` × `n` grid plate bent into the saddle z = 0.8 ((x − ½)² − (y − ½)²).
pub fn open_saddle(n: u32) -> TriMesh {
    let grid = dualloops::mesh::shapes::grid_plate(n);
    let bent: Vec<DVec3> = grid
        .positions()
        .iter()
        .map(|p| DVec3::new(p.x, p.y, 0.8 * ((p.x - 0.5).powi(2) - (p.y - 0.5).powi(2))))
        .collect();
    TriMesh::new(bent, grid.triangles().to_vec()).expect("a saddle")
}
