//! One patch of the layout as a disc of triangles, mapped harmonically to the unit
//! square, and the inverse map that places grid points on the surface.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use glam::{DVec2, DVec3};

use super::types::QuadMeshError;
use crate::mesh::{NONE, TriMesh};
use crate::primal::Layout;
use crate::union_find::UnionFind;

/// A patch cut open along its arcs: local vertices (one per fan of its triangles around
/// a surface vertex between arc edges), its triangles, and its boundary cycle split into
/// the four sides of the square.
#[derive(Debug, Clone)]
pub(super) struct PatchDisc {
    /// The surface vertex of each local vertex.
    vertex: Vec<u32>,
    /// Local triangles, counter-clockwise as on the surface.
    triangles: Vec<[u32; 3]>,
    /// The surface triangle of each local one.
    faces: Vec<u32>,
    /// The boundary, counter-clockwise (the patch on the left), starting at a corner.
    cycle: Vec<u32>,
    /// Where each side starts in `cycle`; side s ends where side s + 1 starts.
    side_start: [usize; 4],
    /// The arc of each side, and whether the side runs along the arc's path forwards.
    pub(super) side_arc: [u32; 4],
    pub(super) side_forward: [bool; 4],
}

/// Which arcs run along each edge of the layout's surface (several where arcs leave a
/// node together along their first edges).
pub(super) struct EdgeArcs {
    arcs: Vec<Vec<u32>>,
}

impl EdgeArcs {
    pub(super) fn new(layout: &Layout) -> EdgeArcs {
        let mesh = &layout.mesh;
        let mut arcs: Vec<Vec<u32>> = vec![Vec::new(); mesh.n_edges()];
        for (a, arc) in layout.arcs.iter().enumerate() {
            for w in arc.path.windows(2) {
                // Either way round: a boundary edge has one half-edge.
                let Some(e) = mesh.edge_between(w[0], w[1]) else {
                    continue;
                };
                let on = &mut arcs[e as usize];
                if !on.contains(&(a as u32)) {
                    on.push(a as u32);
                }
            }
        }
        EdgeArcs { arcs }
    }

    fn is_cut(&self, e: u32) -> bool {
        !self.arcs[e as usize].is_empty()
    }

    fn arcs(&self, e: u32) -> &[u32] {
        &self.arcs[e as usize]
    }
}

impl PatchDisc {
    /// Cuts patch `p` (its triangles `faces`) out of the layout's surface.
    pub(super) fn new(
        layout: &Layout,
        edge_arcs: &EdgeArcs,
        p: u32,
        faces: &[u32],
    ) -> Result<PatchDisc, QuadMeshError> {
        let mesh = &layout.mesh;
        let patch = &layout.patches[p as usize];
        let fail = |why: &str| QuadMeshError::Patch {
            patch: p as usize,
            why: why.to_string(),
        };
        if faces.is_empty() {
            return Err(fail("it has no triangles"));
        }
        let local_face: std::collections::HashMap<u32, u32> = faces
            .iter()
            .enumerate()
            .map(|(i, &f)| (f, i as u32))
            .collect();
        // Corners 3 lf + i are glued across edges inside the patch that no arc runs along.
        let mut corners = UnionFind::new(3 * faces.len());
        for (lf, &f) in faces.iter().enumerate() {
            for i in 0..3u32 {
                let h = mesh.face_halfedges(f)[i as usize];
                if edge_arcs.is_cut(mesh.edge(h)) {
                    continue;
                }
                let Some(t) = mesh.twin(h) else { continue };
                let Some(&lg) = local_face.get(&mesh.face(t)) else {
                    continue;
                };
                let j = t % 3;
                let c = |lf: u32, i: u32| 3 * lf + i;
                corners.union(c(lf as u32, i), c(lg, (j + 1) % 3));
                corners.union(c(lf as u32, (i + 1) % 3), c(lg, j));
            }
        }
        let mut local = vec![NONE; 3 * faces.len()];
        let mut vertex = Vec::new();
        let mut triangles = Vec::with_capacity(faces.len());
        for (lf, &f) in faces.iter().enumerate() {
            let tri = mesh.triangle(f);
            let mut t = [0u32; 3];
            for i in 0..3 {
                let root = corners.find(3 * lf as u32 + i as u32) as usize;
                if local[root] == NONE {
                    local[root] = vertex.len() as u32;
                    vertex.push(tri[i]);
                }
                t[i] = local[root];
            }
            triangles.push(t);
        }
        // Boundary half-edges: cut, on the surface's boundary, or towards another patch.
        let mut out = vec![NONE; vertex.len()];
        let mut out_edge = vec![NONE; vertex.len()];
        let mut n_boundary = 0usize;
        for (lf, &f) in faces.iter().enumerate() {
            for i in 0..3u32 {
                let h = mesh.face_halfedges(f)[i as usize];
                let inside = mesh
                    .twin(h)
                    .is_some_and(|t| local_face.contains_key(&mesh.face(t)));
                let e = mesh.edge(h);
                if inside && !edge_arcs.is_cut(e) {
                    continue;
                }
                let (a, b) = (
                    triangles[lf][i as usize],
                    triangles[lf][(i as usize + 1) % 3],
                );
                if out[a as usize] != NONE {
                    return Err(fail("its triangles meet at a vertex (not a disc)"));
                }
                out[a as usize] = b;
                out_edge[a as usize] = e;
                n_boundary += 1;
            }
        }
        let Some(start) = out.iter().position(|&b| b != NONE) else {
            return Err(fail("it has no boundary"));
        };
        let mut cycle = vec![start as u32];
        let mut labels_of = Vec::new();
        let mut v = start as u32;
        loop {
            labels_of.push(out_edge[v as usize]);
            v = out[v as usize];
            if v == NONE {
                return Err(fail("its boundary is not a cycle"));
            }
            if v == start as u32 {
                break;
            }
            if cycle.len() > n_boundary {
                return Err(fail("its boundary is not a cycle"));
            }
            cycle.push(v);
        }
        if cycle.len() != n_boundary {
            return Err(fail("its boundary has more than one cycle (not a disc)"));
        }
        // The arc of every boundary edge among the patch's four; an edge shared by two
        // of them takes its neighbour's.
        let n = cycle.len();
        let mut label: Vec<u32> = labels_of
            .iter()
            .map(|&e| {
                let mut own = edge_arcs.arcs(e).iter().filter(|a| patch.arcs.contains(a));
                match (own.next(), own.next()) {
                    (Some(&a), None) => a,
                    (Some(_), Some(_)) => NONE - 1,
                    _ => NONE,
                }
            })
            .collect();
        if label.contains(&NONE) {
            return Err(fail("a boundary edge lies on none of its arcs"));
        }
        for _ in 0..n {
            let mut changed = false;
            for k in 0..n {
                if label[k] != NONE - 1 {
                    continue;
                }
                let on = edge_arcs.arcs(labels_of[k]);
                for nb in [label[(k + n - 1) % n], label[(k + 1) % n]] {
                    if on.contains(&nb) {
                        label[k] = nb;
                        changed = true;
                        break;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        if label.contains(&(NONE - 1)) {
            return Err(fail("two of its arcs share its whole boundary"));
        }
        // Start the cycle at a corner: where the arc changes.
        let Some(first) = (0..n).find(|&k| label[k] != label[(k + n - 1) % n]) else {
            return Err(fail("its boundary is a single arc"));
        };
        cycle.rotate_left(first);
        label.rotate_left(first);
        let starts: Vec<usize> = (0..n)
            .filter(|&k| k == 0 || label[k] != label[k - 1])
            .collect();
        if starts.len() != 4 {
            return Err(fail(&format!(
                "its boundary has {} sides, not 4",
                starts.len()
            )));
        }
        let side_start = [starts[0], starts[1], starts[2], starts[3]];
        let side_arc = side_start.map(|k| label[k]);
        // The sides must be the patch's arcs in their cyclic order (either way round).
        let matches = |dir: usize| {
            (0..4).any(|r| (0..4).all(|s| side_arc[s] == patch.arcs[(r + dir * s) % 4]))
        };
        if !matches(1) && !matches(3) {
            return Err(fail("its sides are not its four arcs in order"));
        }
        let mut side_forward = [true; 4];
        for s in 0..4 {
            let k = side_start[s];
            let (a, b) = (
                vertex[cycle[k] as usize],
                vertex[cycle[(k + 1) % n] as usize],
            );
            let path = &layout.arcs[side_arc[s] as usize].path;
            let forward = path.windows(2).any(|w| w[0] == a && w[1] == b);
            let backward = path.windows(2).any(|w| w[0] == b && w[1] == a);
            if forward == backward {
                return Err(fail("a side runs along its arc neither way"));
            }
            side_forward[s] = forward;
        }
        Ok(PatchDisc {
            vertex,
            triangles,
            faces: faces.to_vec(),
            cycle,
            side_start,
            side_arc,
            side_forward,
        })
    }

    /// The harmonic map to the unit square: side 0 to the bottom edge, then
    /// counter-clockwise; each side by arc length. Cotangent weights, or uniform ones
    /// (Tutte's embedding, which cannot fold) if the cotangent map folds a triangle.
    pub(super) fn map_to_square<'a>(
        &'a self,
        mesh: &'a TriMesh,
        p: u32,
    ) -> Result<PatchMap<'a>, QuadMeshError> {
        let nv = self.vertex.len();
        let pos = |l: u32| mesh.position(self.vertex[l as usize]);
        let mut uv = vec![DVec2::ZERO; nv];
        let mut on_boundary = vec![false; nv];
        let n = self.cycle.len();
        for s in 0..4 {
            let (a, b) = (self.side_start[s], self.side_start[(s + 1) % 4]);
            let len = if b > a { b - a } else { b + n - a };
            let mut cum = vec![0.0; len + 1];
            for k in 0..len {
                let (u, w) = (self.cycle[(a + k) % n], self.cycle[(a + k + 1) % n]);
                cum[k + 1] = cum[k] + pos(u).distance(pos(w));
            }
            let total = cum[len].max(f64::MIN_POSITIVE);
            for (k, &c) in cum.iter().take(len).enumerate() {
                let t = c / total;
                let l = self.cycle[(a + k) % n] as usize;
                on_boundary[l] = true;
                uv[l] = match s {
                    0 => DVec2::new(t, 0.0),
                    1 => DVec2::new(1.0, t),
                    2 => DVec2::new(1.0 - t, 1.0),
                    _ => DVec2::new(0.0, 1.0 - t),
                };
            }
        }
        let mut interior = vec![NONE; nv];
        let mut n_interior = 0usize;
        for l in 0..nv {
            if !on_boundary[l] {
                interior[l] = n_interior as u32;
                n_interior += 1;
            }
        }
        let mut folded = false;
        if n_interior > 0 {
            let cotan = self.solve(mesh, &uv, &interior, n_interior, true, p)?;
            let mut candidate = uv.clone();
            for l in 0..nv {
                if interior[l] != NONE {
                    candidate[l] = cotan[interior[l] as usize];
                }
            }
            if self.folds(&candidate) {
                folded = true;
                let tutte = self.solve(mesh, &uv, &interior, n_interior, false, p)?;
                for l in 0..nv {
                    if interior[l] != NONE {
                        uv[l] = tutte[interior[l] as usize];
                    }
                }
            } else {
                uv = candidate;
            }
        }
        Ok(PatchMap::new(self, mesh, uv, folded))
    }

    /// Solves the Laplace equation for the interior vertices, with cotangent or uniform
    /// weights, the boundary fixed at `uv`.
    fn solve(
        &self,
        mesh: &TriMesh,
        uv: &[DVec2],
        interior: &[u32],
        n_interior: usize,
        cotangent: bool,
        p: u32,
    ) -> Result<Vec<DVec2>, QuadMeshError> {
        let pos = |l: u32| mesh.position(self.vertex[l as usize]);
        harmonic_uv(&pos, &self.triangles, uv, interior, n_interior, cotangent).map_err(|why| {
            QuadMeshError::Solve {
                patch: p as usize,
                why,
            }
        })
    }

    /// Whether some triangle has non-positive area in the map, though not all three of
    /// its vertices are on the boundary (those may be flat on one side).
    fn folds(&self, uv: &[DVec2]) -> bool {
        self.triangles.iter().any(|t| {
            let [a, b, c] = t.map(|l| uv[l as usize]);
            (b - a).perp_dot(c - a) <= 0.0 && !self.flat_on_a_side(t, uv)
        })
    }

    fn flat_on_a_side(&self, t: &[u32; 3], uv: &[DVec2]) -> bool {
        let q = t.map(|l| uv[l as usize]);
        let on = |f: fn(DVec2) -> bool| q.iter().all(|&p| f(p));
        on(|p| p.x == 0.0) || on(|p| p.x == 1.0) || on(|p| p.y == 0.0) || on(|p| p.y == 1.0)
    }
}

/// The harmonic map of one patch, with a bucket grid to invert it.
pub(super) struct PatchMap<'a> {
    /// The disc's surface vertex per local vertex, its local triangles and their
    /// surface triangles (as in [`PatchDisc`]).
    vertex: &'a [u32],
    triangles: &'a [[u32; 3]],
    faces: &'a [u32],
    mesh: &'a TriMesh,
    uv: Vec<DVec2>,
    grid: TriangleGrid,
    /// Whether the cotangent map folded and Tutte's embedding was used instead.
    pub(super) folded: bool,
}

/// The bucket of coordinate `x` ∈ [0, 1] among `r`.
fn bucket(x: f64, r: usize) -> usize {
    ((x * r as f64).floor().max(0.0) as usize).min(r - 1)
}

impl<'a> PatchMap<'a> {
    fn new(disc: &'a PatchDisc, mesh: &'a TriMesh, uv: Vec<DVec2>, folded: bool) -> Self {
        let mut map = PatchMap::over(mesh, &disc.vertex, &disc.triangles, &disc.faces, uv);
        map.folded = folded;
        map
    }

    /// The map of a disc of `triangles` (local vertices of surface vertices `vertex`, on
    /// surface triangles `faces`) to `uv` in the unit square.
    pub(super) fn over(
        mesh: &'a TriMesh,
        vertex: &'a [u32],
        triangles: &'a [[u32; 3]],
        faces: &'a [u32],
        uv: Vec<DVec2>,
    ) -> Self {
        let grid = TriangleGrid::new(triangles, &uv);
        PatchMap {
            vertex,
            triangles,
            faces,
            mesh,
            uv,
            grid,
            folded: false,
        }
    }

    /// The point of the surface the map sends to `q` in the square, and its triangle.
    pub(super) fn locate(&self, q: DVec2) -> (DVec3, u32) {
        let found = match self.nearest(q, false) {
            Some(b) if b.0 >= -1e-9 => Some(b),
            _ => self.nearest(q, true),
        };
        let Some((_, i, b)) = found else {
            // Every triangle is flat in the map: take the first corner.
            return (
                self.mesh
                    .position(self.vertex[self.triangles[0][0] as usize]),
                self.faces[0],
            );
        };
        self.point(i, b)
    }

    /// Like [`PatchMap::locate`], but only where `q` lies in the map's image (within
    /// rounding): None outside it.
    pub(super) fn locate_within(&self, q: DVec2) -> Option<(DVec3, u32)> {
        let (m, i, b) = self.nearest(q, false)?;
        (m >= -1e-9).then(|| self.point(i, b))
    }

    /// [`TriangleGrid::nearest`] in the map.
    fn nearest(&self, q: DVec2, everywhere: bool) -> Option<(f64, u32, [f64; 3])> {
        self.grid.nearest(self.triangles, &self.uv, q, everywhere)
    }

    /// The surface point at barycentric coordinates `b` in triangle `i` (clamped to the
    /// triangle, so that the point lies on the surface), and its surface triangle.
    fn point(&self, i: u32, b: [f64; 3]) -> (DVec3, u32) {
        let pos = |l: u32| self.mesh.position(self.vertex[l as usize]);
        let b = b.map(|x| x.max(0.0));
        let sum = b[0] + b[1] + b[2];
        let t = self.triangles[i as usize];
        let p = (b[0] * pos(t[0]) + b[1] * pos(t[1]) + b[2] * pos(t[2])) / sum;
        (p, self.faces[i as usize])
    }
}

/// Triangles in the unit square (those of a map), binned in a grid of buckets, to find
/// the one that holds a point.
pub(super) struct TriangleGrid {
    buckets: Vec<Vec<u32>>,
    resolution: usize,
}

impl TriangleGrid {
    /// The grid of `triangles` (local vertices at `uv`), about one triangle per bucket.
    pub(super) fn new(triangles: &[[u32; 3]], uv: &[DVec2]) -> Self {
        let r = ((triangles.len() as f64).sqrt().ceil() as usize).clamp(1, 256);
        let mut buckets = vec![Vec::new(); r * r];
        for (i, t) in triangles.iter().enumerate() {
            let q = t.map(|l| uv[l as usize]);
            let lo = q[0].min(q[1]).min(q[2]);
            let hi = q[0].max(q[1]).max(q[2]);
            for by in bucket(lo.y, r)..=bucket(hi.y, r) {
                for bx in bucket(lo.x, r)..=bucket(hi.x, r) {
                    buckets[by * r + bx].push(i as u32);
                }
            }
        }
        TriangleGrid {
            buckets,
            resolution: r,
        }
    }

    /// The triangle of `triangles` (at `uv`, as the grid was built), among those in `q`'s
    /// bucket or among all, that holds `q` best (its least barycentric coordinate
    /// greatest), with that coordinate and all three.
    pub(super) fn nearest(
        &self,
        triangles: &[[u32; 3]],
        uv: &[DVec2],
        q: DVec2,
        everywhere: bool,
    ) -> Option<(f64, u32, [f64; 3])> {
        let r = self.resolution;
        let in_bucket = &self.buckets[bucket(q.y, r) * r + bucket(q.x, r)];
        let all = 0..triangles.len() as u32;
        let ids: &mut dyn Iterator<Item = u32> = if everywhere {
            &mut all.into_iter()
        } else {
            &mut in_bucket.iter().copied()
        };
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        for i in ids {
            if let Some(b) = barycentric(triangles[i as usize].map(|l| uv[l as usize]), q) {
                let m = b[0].min(b[1]).min(b[2]);
                if best.is_none_or(|(bm, _, _)| m > bm) {
                    best = Some((m, i, b));
                }
            }
        }
        best
    }
}

/// The barycentric coordinates of `q` in triangle `[a, b, c]`; None if it is flat.
fn barycentric([a, b, c]: [DVec2; 3], q: DVec2) -> Option<[f64; 3]> {
    let area = (b - a).perp_dot(c - a);
    if area.abs() <= 1e-300 {
        return None;
    }
    let wa = (b - q).perp_dot(c - q) / area;
    let wb = (c - q).perp_dot(a - q) / area;
    Some([wa, wb, 1.0 - wa - wb])
}

/// Solves the Laplace equation on `triangles` (local vertices at `pos`) for the interior
/// vertices (`interior[l]` their unknown's index, or `NONE` on the boundary), with
/// cotangent or uniform weights, the boundary fixed at `uv`.
pub(super) fn harmonic_uv(
    pos: &dyn Fn(u32) -> DVec3,
    triangles: &[[u32; 3]],
    uv: &[DVec2],
    interior: &[u32],
    n_interior: usize,
    cotangent: bool,
) -> Result<Vec<DVec2>, String> {
    let edges = triangles.iter().flat_map(|t| {
        (0..3).map(move |i| {
            let (a, b, c) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
            // The weight of edge b–c, from the angle at a.
            let w = if cotangent {
                let (u, v) = (pos(b) - pos(a), pos(c) - pos(a));
                let cross = u.cross(v).length();
                if cross <= 0.0 {
                    0.0
                } else {
                    0.5 * u.dot(v) / cross
                }
            } else {
                // Each interior edge is in two triangles: ½ from each.
                0.5
            };
            (b, c, w)
        })
    });
    laplace_uv(edges, uv, interior, n_interior)
}

/// Solves the Laplace equation of a graph whose `edges` (each `(a, b, weight)`, an edge
/// listed more than once adding up its weights) join local vertices, for the interior
/// ones (`interior[l]` their unknown's index, or `NONE` on the boundary), the boundary
/// fixed at `uv`. The weights must make the matrix positive definite (positive weights
/// and every interior vertex joined to the boundary, for one).
pub(super) fn laplace_uv(
    edges: impl IntoIterator<Item = (u32, u32, f64)>,
    uv: &[DVec2],
    interior: &[u32],
    n_interior: usize,
) -> Result<Vec<DVec2>, String> {
    let mut diag = vec![0.0f64; n_interior];
    let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::new();
    let mut rhs = vec![DVec2::ZERO; n_interior];
    for (b, c, w) in edges {
        for (x, y) in [(b, c), (c, b)] {
            let xi = interior[x as usize];
            if xi == NONE {
                continue;
            }
            diag[xi as usize] += w;
            let yi = interior[y as usize];
            if yi == NONE {
                rhs[xi as usize] += w * uv[y as usize];
            } else if xi < yi {
                triplets.push(Triplet::new(xi as usize, yi as usize, -w));
                triplets.push(Triplet::new(yi as usize, xi as usize, -w));
            }
        }
    }
    for (i, &d) in diag.iter().enumerate() {
        triplets.push(Triplet::new(i, i, d));
    }
    let matrix =
        SparseColMat::<usize, f64>::try_new_from_triplets(n_interior, n_interior, &triplets)
            .map_err(|e| format!("{e:?}"))?;
    let llt = matrix
        .sp_cholesky(faer::Side::Lower)
        .map_err(|e| format!("{e:?}"))?;
    let mut x = faer::Col::<f64>::from_fn(n_interior, |i| rhs[i].x);
    let mut y = faer::Col::<f64>::from_fn(n_interior, |i| rhs[i].y);
    llt.solve_in_place(x.as_mut());
    llt.solve_in_place(y.as_mut());
    let out: Vec<DVec2> = (0..n_interior).map(|i| DVec2::new(x[i], y[i])).collect();
    if out.iter().any(|q| !q.is_finite()) {
        return Err("the solution is not finite".into());
    }
    Ok(out)
}
