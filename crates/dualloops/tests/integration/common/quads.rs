//! An independent checker of quad meshes: manifoldness, Euler characteristic, valences,
//! distance to the surface, and the base complex traced from the irregular vertices.
//! It shares no code with `dualloops::quadmesh`.

use std::collections::HashMap;

use dualloops::DVec3;
use dualloops::mesh::TriMesh;
use dualloops::primal::Layout;
use dualloops::quadmesh::QuadMesh;

/// An edge length from the surface's area alone, √(2A / F): a fixed scale for tests that
/// need one independent of the layout (the program's default is
/// `dualloops::quadmesh::default_edge_length`).
pub fn area_edge_length(mesh: &TriMesh) -> f64 {
    (2.0 * mesh.area() / mesh.n_faces() as f64).sqrt()
}

/// What the checker measured.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadReport {
    /// V − E + F.
    pub euler: i64,
    /// Vertices of valence other than 4, with their valence.
    pub irregular: Vec<(u32, usize)>,
    /// Patches of the base complex: faces connected across edges that no separatrix
    /// runs along.
    pub base_complex_patches: usize,
    /// The largest distance of a vertex to its anchor triangle, over the bounding-box
    /// diagonal.
    pub surface_distance: f64,
    /// The smallest corner sine, in the plane normal to the quad's diagonals, negative
    /// for a quad facing against the surface.
    pub min_corner_sine: f64,
    /// Corners whose sine is not positive.
    pub inverted_corners: usize,
}

/// Checks that `quads` is a closed, consistently oriented 2-manifold of quads with four
/// distinct vertices, and measures it. Panics with `name` on a failure.
pub fn check_quads(name: &str, layout: &Layout, quads: &QuadMesh) -> QuadReport {
    let nv = quads.positions.len();
    // Each directed edge once, each undirected edge twice (closed, oriented).
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (k, q) in quads.quads.iter().enumerate() {
        for i in 0..4 {
            for j in 0..i {
                assert_ne!(q[i], q[j], "{name}: quad {k} repeats a vertex");
            }
            assert!((q[i] as usize) < nv, "{name}: quad {k} vertex out of range");
            let e = (q[i], q[(i + 1) % 4]);
            assert!(
                directed.insert(e, k).is_none(),
                "{name}: directed edge {e:?} in two quads (not manifold or not oriented)"
            );
        }
    }
    for &(a, b) in directed.keys() {
        assert!(
            directed.contains_key(&(b, a)),
            "{name}: edge {a}–{b} has one quad (not closed)"
        );
    }
    let n_edges = directed.len() / 2;
    // Vertex manifoldness: the quads around each vertex form one fan.
    let mut out: HashMap<u32, Vec<u32>> = HashMap::new();
    for &(a, b) in directed.keys() {
        out.entry(a).or_default().push(b);
    }
    assert_eq!(out.len(), nv, "{name}: a vertex in no quad");
    let mut irregular = Vec::new();
    for (&v, nbrs) in &out {
        // Walk the fan: from edge v→w, the quad containing it, its edge into v, reversed.
        let start = nbrs[0];
        let mut w = start;
        let mut steps = 0;
        loop {
            let k = directed[&(v, w)];
            let q = quads.quads[k];
            let i = q.iter().position(|&x| x == v).unwrap();
            let prev = q[(i + 3) % 4];
            w = prev;
            steps += 1;
            if w == start || steps > nbrs.len() {
                break;
            }
        }
        assert_eq!(
            steps,
            nbrs.len(),
            "{name}: vertex {v} is not a manifold fan"
        );
        if nbrs.len() != 4 {
            irregular.push((v, nbrs.len()));
        }
    }
    irregular.sort_unstable();
    let euler = nv as i64 - n_edges as i64 + quads.quads.len() as i64;
    // Distance of every vertex to its anchor triangle.
    let surface = &layout.mesh;
    let (lo, hi) = surface.bounding_box();
    let diagonal = (hi - lo).length();
    let mut surface_distance: f64 = 0.0;
    for v in 0..nv {
        let [a, b, c] = surface.triangle_positions(quads.anchors[v]);
        let d = point_triangle_distance(quads.positions[v], a, b, c);
        surface_distance = surface_distance.max(d / diagonal);
    }
    // Corners in the plane normal to the diagonals' cross product; a quad whose
    // normal points against the surface's counts as inverted.
    let mut min_corner_sine = f64::INFINITY;
    let mut inverted_corners = 0;
    for q in &quads.quads {
        let p = q.map(|v| quads.positions[v as usize]);
        let outward: DVec3 = q
            .iter()
            .map(|&v| surface.face_normal(quads.anchors[v as usize]))
            .sum();
        let n = (p[2] - p[0]).cross(p[3] - p[1]).normalize_or_zero();
        let sign = if n.dot(outward) > 0.0 { 1.0 } else { -1.0 };
        for i in 0..4 {
            let (a, b) = (p[(i + 1) % 4] - p[i], p[(i + 3) % 4] - p[i]);
            let (a, b) = (a - n * n.dot(a), b - n * n.dot(b));
            let s = sign * a.cross(b).dot(n) / (a.length() * b.length());
            let s = if s.is_finite() { s } else { -1.0 };
            min_corner_sine = min_corner_sine.min(s);
            if s <= 0.0 {
                inverted_corners += 1;
            }
        }
    }
    QuadReport {
        euler,
        irregular,
        base_complex_patches: base_complex_patches(quads),
        surface_distance,
        min_corner_sine,
        inverted_corners,
    }
}

/// Everything the quad mesh of a valid layout must satisfy (see [`check_quads`] for
/// the structure): the surface's Euler characteristic, the layout's irregular nodes as
/// its only irregular vertices, every vertex on the surface, at most `allowed_inverted`
/// inverted corners (and the mesh's own scaled Jacobian agreeing), a full
/// grid per patch, and a base complex no finer than the layout. Returns the report.
pub fn check_quad_mesh(
    name: &str,
    surface: &TriMesh,
    layout: &Layout,
    quads: &QuadMesh,
    allowed_inverted: usize,
) -> QuadReport {
    let report = check_quads(name, layout, quads);
    assert_eq!(
        report.euler,
        surface.euler_characteristic(),
        "{name}: V − E + F"
    );
    // Irregular vertices: exactly the irregular nodes, with their valences.
    let mut expected: Vec<(u32, usize)> = layout
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.valence != 4)
        .map(|(i, n)| (i as u32, n.valence as usize))
        .collect();
    expected.sort_unstable();
    assert_eq!(report.irregular, expected, "{name}: irregular vertices");
    assert!(
        report.surface_distance <= 1e-9,
        "{name}: a vertex {:e} off the surface",
        report.surface_distance
    );
    assert!(
        report.inverted_corners <= allowed_inverted,
        "{name}: {} inverted or degenerate quad corners (worst {})",
        report.inverted_corners,
        report.min_corner_sine
    );
    // The quad mesh's own measure agrees with the checker.
    let quality = quads.quality(&layout.mesh);
    assert_eq!(
        quality.scaled_jacobian_min > 0.0,
        report.inverted_corners == 0,
        "{name}: {quality:?}"
    );
    assert!(quality.scaled_jacobian_mean <= 1.0 && quality.scaled_jacobian_mean > 0.0);
    // Each patch is a full grid of its loops' resolutions.
    let mut per_patch = vec![0usize; layout.patches.len()];
    for &p in &quads.quad_patch {
        per_patch[p as usize] += 1;
    }
    for (p, patch) in layout.patches.iter().enumerate() {
        let n = |a: u32| quads.loop_resolution[layout.arcs[a as usize].loop_id as usize] as usize;
        assert_eq!(
            per_patch[p],
            n(patch.arcs[0]) * n(patch.arcs[1]),
            "{name}: patch {p} grid"
        );
    }
    // Traced from the irregular vertices, the base complex is no finer than the layout
    // (it is coarser only where a chain of arcs between regular nodes closes on itself
    // without meeting an irregular one).
    assert!(
        report.base_complex_patches <= layout.patches.len(),
        "{name}: base complex {} patches, layout {}",
        report.base_complex_patches,
        layout.patches.len()
    );
    if layout.irregular_nodes() > 0 && layout.nodes.iter().all(|n| n.valence != 4) {
        assert_eq!(report.base_complex_patches, layout.patches.len(), "{name}");
    }
    report
}

/// The base complex: separatrices traced from every irregular vertex along each of its
/// edges inside the surface, straight through regular interior vertices (out by the
/// edge opposite the one they came in by), until an irregular vertex, the boundary or
/// an edge traced already; then the faces connected across untraced interior edges. An
/// interior vertex is regular with 4 quads, a boundary one with 2 (as
/// `../shared/tools/base_complex.py` counts them).
pub fn base_complex_patches(quads: &QuadMesh) -> usize {
    let nv = quads.positions.len();
    // Ring of neighbours of each vertex, in fan order.
    let mut next_in_fan: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edge_quad: HashMap<(u32, u32), usize> = HashMap::new();
    let mut quads_at = vec![0usize; nv];
    for (k, q) in quads.quads.iter().enumerate() {
        for i in 0..4 {
            // Around q[i]: from q[i+1] to q[i+3] inside this quad.
            next_in_fan.insert((q[i], q[(i + 1) % 4]), q[(i + 3) % 4]);
            edge_quad.insert((q[i], q[(i + 1) % 4]), k);
            quads_at[q[i] as usize] += 1;
        }
    }
    let interior =
        |a: u32, b: u32| edge_quad.contains_key(&(a, b)) && edge_quad.contains_key(&(b, a));
    let mut boundary = vec![false; nv];
    for &(a, b) in edge_quad.keys() {
        if !edge_quad.contains_key(&(b, a)) {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
    }
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for v in 0..nv as u32 {
        if boundary[v as usize] {
            // Its neighbours, in no particular order: lines end at the boundary.
            let mut around: Vec<u32> = edge_quad
                .keys()
                .filter(|e| e.0 == v)
                .map(|e| e.1)
                .chain(edge_quad.keys().filter(|e| e.1 == v).map(|e| e.0))
                .collect();
            around.sort_unstable();
            around.dedup();
            ring[v as usize] = around;
            continue;
        }
        let Some((&(_, w0), _)) = next_in_fan.iter().find(|((a, _), _)| *a == v) else {
            continue;
        };
        let mut w = w0;
        loop {
            ring[v as usize].push(w);
            w = next_in_fan[&(v, w)];
            if w == w0 || ring[v as usize].len() > 64 {
                break;
            }
        }
    }
    let regular = |v: u32| {
        if boundary[v as usize] {
            quads_at[v as usize] == 2
        } else {
            ring[v as usize].len() == 4
        }
    };
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut traced: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
    for v in 0..nv as u32 {
        if regular(v) {
            continue;
        }
        for &w0 in &ring[v as usize] {
            if !interior(v, w0) {
                continue;
            }
            let (mut a, mut b) = (v, w0);
            while traced.insert(key(a, b)) {
                if boundary[b as usize] || !regular(b) {
                    break;
                }
                let r = &ring[b as usize];
                let i = r.iter().position(|&x| x == a).unwrap();
                let c = r[(i + 2) % 4];
                a = b;
                b = c;
            }
        }
    }
    // Faces across untraced interior edges.
    let nf = quads.quads.len();
    let mut parent: Vec<usize> = (0..nf).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (k, q) in quads.quads.iter().enumerate() {
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            if traced.contains(&key(a, b)) {
                continue;
            }
            let Some(&other) = edge_quad.get(&(b, a)) else {
                continue;
            };
            let (x, y) = (find(&mut parent, k), find(&mut parent, other));
            if x != y {
                parent[x.max(y)] = x.min(y);
            }
        }
    }
    (0..nf).filter(|&k| find(&mut parent, k) == k).count()
}

/// The boundary loops of a quad mesh: the connected pieces of its boundary edges
/// (edges of one quad only), and every boundary vertex on exactly two of them.
pub fn quad_boundary_loops(quads: &QuadMesh) -> (usize, bool) {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for q in &quads.quads {
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let edges: Vec<(u32, u32)> = count
        .iter()
        .filter(|&(_, &c)| c == 1)
        .map(|(&e, _)| e)
        .collect();
    let mut degree: HashMap<u32, u32> = HashMap::new();
    let mut parent: HashMap<u32, u32> = HashMap::new();
    fn find(p: &mut HashMap<u32, u32>, x: u32) -> u32 {
        let mut r = x;
        while let Some(&up) = p.get(&r).filter(|&&up| up != r) {
            r = up;
        }
        p.insert(x, r);
        r
    }
    for &(a, b) in &edges {
        *degree.entry(a).or_insert(0) += 1;
        *degree.entry(b).or_insert(0) += 1;
        parent.entry(a).or_insert(a);
        parent.entry(b).or_insert(b);
        let (x, y) = (find(&mut parent, a), find(&mut parent, b));
        if x != y {
            parent.insert(x.max(y), x.min(y));
        }
    }
    let vertices: Vec<u32> = degree.keys().copied().collect();
    let mut roots: Vec<u32> = vertices.iter().map(|&v| find(&mut parent, v)).collect();
    roots.sort_unstable();
    roots.dedup();
    (roots.len(), degree.values().all(|&d| d == 2))
}

/// The distance from `p` to triangle `abc`: to its plane if the foot is inside, else to
/// the nearest edge.
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let area2 = n.length();
    if area2 > 0.0 {
        let n = n / area2;
        let foot = p - n * n.dot(p - a);
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(x, y)| (y - x).cross(foot - x).dot(n) >= 0.0);
        if inside {
            return (p - foot).length();
        }
    }
    let seg = |x: DVec3, y: DVec3| {
        let d = y - x;
        let t = if d.length_squared() > 0.0 {
            ((p - x).dot(d) / d.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        p.distance(x + d * t)
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}
