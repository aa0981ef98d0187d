//! A chart of the surface: a disc of its triangles around some points, flattened into
//! the unit square (least squares conformal, or where that folds a triangle harmonic
//! onto the inscribed circle, its boundary by arc length), with the maps both ways. Quad vertices moved in a chart land exactly on the surface when
//! mapped back, which moves in tangent planes projected afterwards do not.

use std::cmp::Reverse;
use std::collections::HashMap;

use super::patch::{PatchMap, harmonic_uv};
use super::types::QuadMesh;
use crate::mesh::{NONE, TriMesh};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use glam::{DVec2, DVec3};

/// How far a chart reaches around each vertex, in lengths of the longest edge of its
/// quads: room to move in.
const REACH: f64 = 1.0;

/// A flattened disc of surface triangles.
pub(super) struct Chart {
    /// The surface vertex of each local vertex.
    vertex: Vec<u32>,
    /// Local triangles, counter-clockwise as on the surface.
    triangles: Vec<[u32; 3]>,
    /// The surface triangle of each local one.
    faces: Vec<u32>,
    /// Each local vertex's place in the unit square.
    uv: Vec<DVec2>,
    /// The local triangle of each surface triangle in the chart.
    local: HashMap<u32, u32>,
}

impl Chart {
    /// The chart of the surface around each `(point, triangle, radius)` seed (triangles
    /// whose centroid is within the radius, reached from the seed's triangle), with
    /// the holes that leaves filled in (every other piece of the surface that touches it
    /// but the largest, [`holes`]), if that is a disc holding every seed's triangle;
    /// None otherwise.
    pub(super) fn around(surface: &TriMesh, seeds: &[(DVec3, u32, f64)]) -> Option<Chart> {
        let nf = surface.n_faces();
        let first = seeds.first()?.1;
        if seeds.iter().any(|s| s.1 as usize >= nf) {
            return None;
        }
        let mut inside = vec![false; nf];
        let mut seen = vec![NONE; nf];
        let mut stack = Vec::new();
        for (k, &(p, f, radius)) in seeds.iter().enumerate() {
            stack.push(f);
            seen[f as usize] = k as u32;
            while let Some(g) = stack.pop() {
                inside[g as usize] = true;
                for h in surface.face_halfedges(g) {
                    let Some(t) = surface.twin(h) else { continue };
                    let n = surface.face(t);
                    if seen[n as usize] != k as u32
                        && surface.face_centroid(n).distance(p) <= radius
                    {
                        seen[n as usize] = k as u32;
                        stack.push(n);
                    }
                }
            }
        }
        // The piece of the first seed: every seed must be in it.
        let neighbours = |g: u32| surface.face_neighbours(g);
        let mut own = vec![false; nf];
        let mut stack = vec![first];
        own[first as usize] = true;
        let mut own_faces = Vec::new();
        while let Some(g) = stack.pop() {
            own_faces.push(g);
            for n in neighbours(g) {
                if inside[n as usize] && !own[n as usize] {
                    own[n as usize] = true;
                    stack.push(n);
                }
            }
        }
        if seeds.iter().any(|s| !own[s.1 as usize]) {
            return None;
        }
        // The pieces of the rest that touch it: all but the largest are holes, filled in.
        let filled = holes(surface, &own, &own_faces);
        let mut inside = own;
        for f in filled {
            inside[f as usize] = true;
        }
        Chart::flatten(surface, &inside)
    }

    /// The chart of the triangles marked `inside`, if they form a disc whose boundary
    /// passes each of its vertices once.
    fn flatten(surface: &TriMesh, inside: &[bool]) -> Option<Chart> {
        let faces: Vec<u32> = (0..inside.len() as u32)
            .filter(|&f| inside[f as usize])
            .collect();
        let mut local_vertex: HashMap<u32, u32> = HashMap::new();
        let mut vertex = Vec::new();
        let triangles: Vec<[u32; 3]> = faces
            .iter()
            .map(|&f| {
                surface.triangle(f).map(|v| {
                    *local_vertex.entry(v).or_insert_with(|| {
                        vertex.push(v);
                        vertex.len() as u32 - 1
                    })
                })
            })
            .collect();
        // The boundary: half-edges whose other side is not in the chart, one leaving
        // each boundary vertex (two would make the disc pinched there).
        let mut leaving: HashMap<u32, u32> = HashMap::new();
        for &f in &faces {
            for h in surface.face_halfedges(f) {
                if surface
                    .twin(h)
                    .is_none_or(|t| !inside[surface.face(t) as usize])
                    && leaving.insert(surface.tail(h), h).is_some()
                {
                    return None;
                }
            }
        }
        let boundary = leaving.len();
        let edges = (3 * faces.len() + boundary) / 2;
        if boundary < 3 || vertex.len() + faces.len() != edges + 1 {
            return None;
        }
        let start = *leaving.values().min()?;
        let mut cycle = vec![start];
        let mut h = start;
        loop {
            h = *leaving.get(&surface.head(h))?;
            if h == start {
                break;
            }
            cycle.push(h);
            if cycle.len() > boundary {
                return None;
            }
        }
        if cycle.len() != boundary {
            return None; // more than one boundary loop
        }
        let nv = vertex.len();
        // Conformal where that folds nothing: corners keep their angles, which the
        // harmonic map onto a circle does not for a long region.
        let pos = |l: u32| surface.position(vertex[l as usize]);
        let far = (cycle.len() / 2).min(cycle.len() - 1);
        let pins = [
            local_vertex[&surface.tail(cycle[0])],
            local_vertex[&surface.tail(cycle[far])],
        ];
        let uv = match least_squares_conformal(&pos, &triangles, nv, pins) {
            Some(conformal) if !folds(&triangles, &conformal) => into_unit_square(conformal),
            _ => onto_circle(surface, &triangles, &vertex, &local_vertex, &cycle)?,
        };
        let local = faces
            .iter()
            .enumerate()
            .map(|(i, &f)| (f, i as u32))
            .collect();
        Some(Chart {
            vertex,
            triangles,
            faces,
            uv,
            local,
        })
    }

    /// The map from the chart back onto the surface.
    pub(super) fn inverse<'a>(&'a self, surface: &'a TriMesh) -> PatchMap<'a> {
        PatchMap::over(
            surface,
            &self.vertex,
            &self.triangles,
            &self.faces,
            self.uv.clone(),
        )
    }

    /// Where point `p` of surface triangle `f` lies in the chart (`p` taken to the
    /// triangle's plane and clamped to it), if `f` is in the chart.
    pub(super) fn to_uv(&self, surface: &TriMesh, p: DVec3, f: u32) -> Option<DVec2> {
        let i = *self.local.get(&f)?;
        let [a, b, c] = surface.triangle_positions(f);
        let (e1, e2, d) = (b - a, c - a, p - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = d11 * d22 - d12 * d12;
        if det <= 0.0 || !det.is_finite() {
            return None;
        }
        let (x, y) = (d.dot(e1), d.dot(e2));
        let u = ((d22 * x - d12 * y) / det).max(0.0);
        let w = ((d11 * y - d12 * x) / det).max(0.0);
        let (u, w) = if u + w > 1.0 {
            (u / (u + w), w / (u + w))
        } else {
            (u, w)
        };
        let t = self.triangles[i as usize].map(|l| self.uv[l as usize]);
        Some(t[0] * (1.0 - u - w) + t[1] * u + t[2] * w)
    }
}

/// The faces of the pieces of the surface outside `own` (a connected set of faces,
/// `own_faces`) that touch it, but the largest piece (of equal ones, the one with the
/// least face): the holes of `own`. The pieces grow in lockstep, a face each in turn,
/// until at most one still grows and it has more faces already than any other has in
/// all: that one is the largest, and only a little more of it is visited than of the
/// second largest. (On a connected surface every piece outside `own` touches it; the
/// pieces of other components are no holes.)
fn holes(surface: &TriMesh, own: &[bool], own_faces: &[u32]) -> Vec<u32> {
    #[derive(Default)]
    struct Piece {
        /// Faces found, not yet visited.
        stack: Vec<u32>,
        /// Faces visited.
        faces: Vec<u32>,
        least: u32,
    }
    let outside = |g: u32| surface.face_neighbours(g).filter(|&n| !own[n as usize]);
    let mut label = vec![NONE; own.len()];
    let mut pieces: Vec<Piece> = Vec::new();
    for &g in own_faces {
        for n in outside(g) {
            if label[n as usize] == NONE {
                label[n as usize] = pieces.len() as u32;
                pieces.push(Piece {
                    stack: vec![n],
                    faces: Vec::new(),
                    least: n,
                });
            }
        }
    }
    // Pieces found to be one are merged into the older; `merged` leads to it.
    let mut merged: Vec<u32> = (0..pieces.len() as u32).collect();
    let root = |merged: &[u32], mut i: u32| {
        while merged[i as usize] != i {
            i = merged[i as usize];
        }
        i
    };
    // The pieces still growing, in order; a finished one never grows again (its faces
    // are all found), so only its size is kept.
    let mut growing: Vec<usize> = (0..pieces.len()).collect();
    let mut most_done: Option<usize> = None;
    loop {
        growing.retain(|&i| {
            let finished = pieces[i].stack.is_empty();
            if finished && merged[i] == i as u32 {
                most_done = most_done.max(Some(pieces[i].faces.len()));
            }
            merged[i] == i as u32 && !finished
        });
        let ahead = |i: usize| pieces[i].faces.len() + pieces[i].stack.len();
        if growing.is_empty() || (growing.len() == 1 && most_done < Some(ahead(growing[0]))) {
            break;
        }
        for &i in &growing {
            let mut r = root(&merged, i as u32);
            if r != i as u32 {
                continue; // merged this round: grows as part of the older piece
            }
            let Some(g) = pieces[i].stack.pop() else {
                continue;
            };
            pieces[i].faces.push(g);
            for n in outside(g) {
                let l = label[n as usize];
                if l == NONE {
                    label[n as usize] = r;
                    pieces[r as usize].stack.push(n);
                    continue;
                }
                let other = root(&merged, l);
                if other != r {
                    let (keep, gone) = (other.min(r), other.max(r));
                    let moved = std::mem::take(&mut pieces[gone as usize]);
                    let kept = &mut pieces[keep as usize];
                    kept.stack.extend(moved.stack);
                    kept.faces.extend(moved.faces);
                    kept.least = kept.least.min(moved.least);
                    merged[gone as usize] = keep;
                    r = keep;
                }
            }
        }
    }
    let alive: Vec<usize> = (0..pieces.len())
        .filter(|&i| merged[i] == i as u32)
        .collect();
    // The largest: the one still growing, else the one with most faces (then least face).
    let largest = alive
        .iter()
        .copied()
        .find(|&i| !pieces[i].stack.is_empty())
        .or_else(|| {
            alive
                .iter()
                .copied()
                .max_by_key(|&i| (pieces[i].faces.len(), Reverse(pieces[i].least)))
        });
    alive
        .into_iter()
        .filter(|&i| Some(i) != largest)
        .flat_map(|i| std::mem::take(&mut pieces[i].faces))
        .collect()
}

/// The harmonic map of a disc of `triangles` (local vertices of surface vertices
/// `vertex`, numbered by `local_vertex`) onto the circle inscribed in the unit square,
/// its boundary half-edges `cycle` by arc length: cotangent weights, or uniform ones
/// (Tutte's embedding, which cannot fold) where the cotangent map folds a triangle.
fn onto_circle(
    surface: &TriMesh,
    triangles: &[[u32; 3]],
    vertex: &[u32],
    local_vertex: &HashMap<u32, u32>,
    cycle: &[u32],
) -> Option<Vec<DVec2>> {
    let (nv, boundary) = (vertex.len(), cycle.len());
    let pos = |l: u32| surface.position(vertex[l as usize]);
    let mut uv = vec![DVec2::ZERO; nv];
    let mut interior = vec![0u32; nv];
    let mut cum = Vec::with_capacity(boundary + 1);
    cum.push(0.0);
    for &h in cycle {
        let len = surface.halfedge_vector(h).length();
        cum.push(cum.last().copied().unwrap_or(0.0) + len);
    }
    let total = cum[boundary].max(f64::MIN_POSITIVE);
    for (k, &h) in cycle.iter().enumerate() {
        let l = local_vertex[&surface.tail(h)] as usize;
        let a = std::f64::consts::TAU * cum[k] / total;
        uv[l] = DVec2::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin());
        interior[l] = NONE;
    }
    let mut n_interior = 0u32;
    for i in interior.iter_mut().filter(|i| **i != NONE) {
        *i = n_interior;
        n_interior += 1;
    }
    if n_interior > 0 {
        let n = n_interior as usize;
        let fill = |cotangent: bool, uv: &mut [DVec2]| -> Option<()> {
            let solved = harmonic_uv(&pos, triangles, uv, &interior, n, cotangent).ok()?;
            for l in 0..nv {
                if interior[l] != NONE {
                    uv[l] = solved[interior[l] as usize];
                }
            }
            Some(())
        };
        let mut cotan = uv.clone();
        fill(true, &mut cotan)?;
        if folds(triangles, &cotan) {
            fill(false, &mut uv)?;
        } else {
            uv = cotan;
        }
    }
    Some(uv)
}

/// The least squares conformal map (Lévy et al. 2002) of `triangles` (`nv` local
/// vertices at `pos`), with `pins[0]` at (0, 0) and `pins[1]` at (1, 0); None if the
/// solve fails.
fn least_squares_conformal(
    pos: &dyn Fn(u32) -> DVec3,
    triangles: &[[u32; 3]],
    nv: usize,
    pins: [u32; 2],
) -> Option<Vec<DVec2>> {
    if pins[0] == pins[1] {
        return None;
    }
    // Unknowns: u then v of every vertex but the pins.
    let mut index = vec![NONE; nv];
    let mut n = 0usize;
    for (l, i) in index.iter_mut().enumerate() {
        if !pins.contains(&(l as u32)) {
            *i = n as u32;
            n += 1;
        }
    }
    let pinned = |l: u32| {
        if l == pins[1] { DVec2::X } else { DVec2::ZERO }
    };
    let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::new();
    let mut rhs = vec![0.0; 2 * n];
    for t in triangles {
        let [p0, p1, p2] = t.map(pos);
        let normal = (p1 - p0).cross(p2 - p0);
        let double_area = normal.length();
        if double_area <= 0.0 || !double_area.is_finite() {
            continue;
        }
        // The triangle in its own plane, counter-clockwise.
        let x = (p1 - p0).normalize();
        let y = (normal / double_area).cross(x);
        let flat = [p0, p1, p2].map(|p| DVec2::new((p - p0).dot(x), (p - p0).dot(y)));
        let c = 1.0 / (2.0 * (0.5 * double_area).sqrt());
        // The Cauchy–Riemann residuals u_x − v_y and u_y + v_x, each row's
        // coefficients per corner for (u, v): ∇λ_j = perp(e_j) / 2A, e_j the edge
        // opposite corner j.
        let mut rows = [[(0u32, 0.0, 0.0); 3]; 2];
        for j in 0..3 {
            let e = flat[(j + 2) % 3] - flat[(j + 1) % 3];
            rows[0][j] = (t[j], -e.y * c, -e.x * c);
            rows[1][j] = (t[j], e.x * c, -e.y * c);
        }
        for row in &rows {
            // Entries as (unknown, coefficient); the pinned part goes to the right.
            let mut entries: Vec<(usize, f64)> = Vec::with_capacity(6);
            let mut constant = 0.0;
            for &(l, cu, cv) in row {
                let i = index[l as usize];
                if i == NONE {
                    let p = pinned(l);
                    constant += cu * p.x + cv * p.y;
                } else {
                    entries.push((i as usize, cu));
                    entries.push((n + i as usize, cv));
                }
            }
            for &(a, ca) in &entries {
                rhs[a] -= ca * constant;
                for &(b, cb) in &entries {
                    triplets.push(Triplet::new(a, b, ca * cb));
                }
            }
        }
    }
    let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(2 * n, 2 * n, &triplets).ok()?;
    let llt = matrix.sp_cholesky(faer::Side::Lower).ok()?;
    let mut x = faer::Col::<f64>::from_fn(2 * n, |i| rhs[i]);
    llt.solve_in_place(x.as_mut());
    let uv: Vec<DVec2> = (0..nv as u32)
        .map(|l| match index[l as usize] {
            NONE => pinned(l),
            i => DVec2::new(x[i as usize], x[n + i as usize]),
        })
        .collect();
    uv.iter().all(|p| p.is_finite()).then_some(uv)
}

/// `uv` moved and scaled alike in both directions into the unit square.
fn into_unit_square(uv: Vec<DVec2>) -> Vec<DVec2> {
    let lo = uv.iter().fold(DVec2::INFINITY, |a, &b| a.min(b));
    let hi = uv.iter().fold(DVec2::NEG_INFINITY, |a, &b| a.max(b));
    let size = (hi - lo).max_element();
    if size <= 0.0 || !size.is_finite() {
        return uv;
    }
    uv.into_iter().map(|p| (p - lo) / size).collect()
}

/// Whether some triangle has non-positive area at `uv`.
fn folds(triangles: &[[u32; 3]], uv: &[DVec2]) -> bool {
    triangles.iter().any(|t| {
        let [a, b, c] = t.map(|l| uv[l as usize]);
        (b - a).perp_dot(c - a) <= 0.0
    })
}

/// A region of quads and the chart of the surface under it.
pub(super) struct RegionChart {
    /// The region's vertices (those of its quads), in the order first met.
    pub(super) vertices: Vec<u32>,
    /// Each vertex's index in `vertices`.
    pub(super) local: HashMap<u32, u32>,
    /// Per vertex: its position, its anchor, and how far the chart reaches around it.
    pub(super) seeds: Vec<(DVec3, u32, f64)>,
    /// The chart of the surface around every vertex.
    pub(super) chart: Chart,
    /// Each vertex's place in the chart.
    pub(super) uv: Vec<DVec2>,
}

impl RegionChart {
    /// The chart under the quads `elements`, reaching [`REACH`] times the longest edge
    /// of its quads around each vertex (room to move in); None where that is no disc.
    pub(super) fn new(quad: &QuadMesh, surface: &TriMesh, elements: &[u32]) -> Option<Self> {
        let mut local: HashMap<u32, u32> = HashMap::new();
        let mut vertices: Vec<u32> = Vec::new();
        for &k in elements {
            for &v in &quad.quads[k as usize] {
                local.entry(v).or_insert_with(|| {
                    vertices.push(v);
                    vertices.len() as u32 - 1
                });
            }
        }
        let mut reach = vec![0.0f64; vertices.len()];
        for &k in elements {
            let q = quad.quads[k as usize];
            let at = |i: usize| quad.positions[q[i] as usize];
            let longest = (0..4)
                .map(|i| at(i).distance(at((i + 1) % 4)))
                .fold(0.0, f64::max);
            for v in q {
                let r = &mut reach[local[&v] as usize];
                *r = r.max(REACH * longest);
            }
        }
        let seeds: Vec<(DVec3, u32, f64)> = vertices
            .iter()
            .zip(&reach)
            .map(|(&v, &r)| (quad.positions[v as usize], quad.anchors[v as usize], r))
            .collect();
        let chart = Chart::around(surface, &seeds)?;
        let uv = seeds
            .iter()
            .map(|&(p, f, _)| chart.to_uv(surface, p, f))
            .collect::<Option<Vec<DVec2>>>()?;
        Some(RegionChart {
            vertices,
            local,
            seeds,
            chart,
            uv,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// On a sphere, the chart around a point is a disc, every triangle keeps its
    /// orientation, and points go to the chart and back to where they were.
    #[test]
    fn a_chart_maps_points_there_and_back() {
        let mesh = shapes::icosphere(1.0, 3);
        let f = 0u32;
        let p = mesh.face_centroid(f);
        let chart = Chart::around(&mesh, &[(p, f, 0.6)]).expect("a disc");
        assert!(chart.faces.len() > 10 && chart.faces.len() < mesh.n_faces());
        assert!(!folds(&chart.triangles, &chart.uv));
        let back = chart.inverse(&mesh);
        for &g in chart.faces.iter().step_by(7) {
            let [a, b, c] = mesh.triangle_positions(g);
            let q = 0.2 * a + 0.3 * b + 0.5 * c;
            let uv = chart.to_uv(&mesh, q, g).expect("in the chart");
            let (r, h) = back.locate_within(uv).expect("inside");
            assert!(r.distance(q) < 1e-9, "{r} vs {q}");
            assert_eq!(h, g);
        }
        assert!(back.locate_within(DVec2::new(0.01, 0.01)).is_none());
    }

    /// The holes of a face set by the obvious way: label every piece of the rest of the
    /// surface, and all but the largest (then the one of least face) are holes.
    fn holes_by_labeling_all(surface: &TriMesh, own: &[bool]) -> Vec<u32> {
        let nf = own.len();
        let mut label = vec![NONE; nf];
        let mut pieces: Vec<Vec<u32>> = Vec::new();
        for s in 0..nf as u32 {
            if own[s as usize] || label[s as usize] != NONE {
                continue;
            }
            let id = pieces.len() as u32;
            label[s as usize] = id;
            let (mut stack, mut faces) = (vec![s], Vec::new());
            while let Some(g) = stack.pop() {
                faces.push(g);
                for h in surface.face_halfedges(g) {
                    let n = surface.face(surface.twin(h).expect("closed"));
                    if !own[n as usize] && label[n as usize] == NONE {
                        label[n as usize] = id;
                        stack.push(n);
                    }
                }
            }
            pieces.push(faces);
        }
        let largest = (0..pieces.len()).max_by_key(|&i| (pieces[i].len(), usize::MAX - i));
        let mut out: Vec<u32> = (0..pieces.len())
            .filter(|&i| Some(i) != largest)
            .flat_map(|i| pieces[i].clone())
            .collect();
        out.sort_unstable();
        out
    }

    /// On a sphere and a torus, for seeded random connected face sets (balls with bites
    /// taken out of them and with islands left in their complement, and rings round the
    /// torus's tube, whose complement has two large pieces), the lockstep search finds
    /// the same holes as labelling the whole rest of the surface.
    #[test]
    fn holes_match_labelling_everything() {
        let meshes = [shapes::icosphere(1.0, 3), shapes::torus(1.0, 0.35, 24, 10)];
        let mut rng = crate::test_rng::Lcg(11);
        let mut next = |n: usize| rng.below(n);
        let mut compared = 0;
        for mesh in &meshes {
            let nf = mesh.n_faces();
            for case in 0..60 {
                let centre = mesh.face_centroid(next(nf) as u32);
                let radius = [0.3, 0.7, 1.1, 1.6][case % 4];
                // A ball, less some small balls inside it and at its rim.
                let bites: Vec<(DVec3, f64)> = (0..next(4))
                    .map(|_| {
                        (
                            mesh.face_centroid(next(nf) as u32),
                            0.05 + 0.05 * next(4) as f64,
                        )
                    })
                    .collect();
                let mut member: Vec<bool> = (0..nf as u32)
                    .map(|f| {
                        let c = mesh.face_centroid(f);
                        c.distance(centre) <= radius
                            && bites.iter().all(|&(b, r)| c.distance(b) > r)
                    })
                    .collect();
                // Islands: a few faces of the ball's complement.
                for _ in 0..next(5) {
                    member[next(nf)] = true;
                }
                let Some(first) = (0..nf).find(|&f| member[f]) else {
                    continue;
                };
                // The connected piece of the first member face.
                let mut own = vec![false; nf];
                own[first] = true;
                let (mut stack, mut own_faces) = (vec![first as u32], Vec::new());
                while let Some(g) = stack.pop() {
                    own_faces.push(g);
                    for h in mesh.face_halfedges(g) {
                        let n = mesh.face(mesh.twin(h).expect("closed")) as usize;
                        if member[n] && !own[n] {
                            own[n] = true;
                            stack.push(n as u32);
                        }
                    }
                }
                let mut fast = holes(mesh, &own, &own_faces);
                fast.sort_unstable();
                assert_eq!(fast, holes_by_labeling_all(mesh, &own), "case {case}");
                compared += usize::from(!fast.is_empty());
            }
        }
        assert!(compared >= 20, "only {compared} cases had holes");
        // A long strip (three quarters of a band round the equator) and a cap apart from
        // it, the rest of the sphere as the face set: all of the strip's faces touch the
        // set and the cap's inside does not, but the strip is the larger piece, so the
        // cap is the hole.
        let mesh = &meshes[0];
        let nf = mesh.n_faces();
        let centre = DVec3::new(0.0, 0.0, 1.0);
        let own: Vec<bool> = (0..nf as u32)
            .map(|f| {
                let c = mesh.face_centroid(f).normalize();
                let on_strip = c.z.abs() < 0.12 && c.y.atan2(c.x) > -1.5;
                !on_strip && c.distance(centre) > 0.45
            })
            .collect();
        let own_faces: Vec<u32> = (0..nf as u32).filter(|&f| own[f as usize]).collect();
        let mut fast = holes(mesh, &own, &own_faces);
        fast.sort_unstable();
        let slow = holes_by_labeling_all(mesh, &own);
        let in_disc = |f: &u32| mesh.face_centroid(*f).normalize().distance(centre) <= 0.45;
        assert!(
            !slow.is_empty() && slow.iter().all(in_disc),
            "the disc is the hole"
        );
        assert_eq!(fast, slow);
    }

    /// A chart as large as a closed surface would not be a disc: its complement fills in
    /// as a hole, and the whole sphere is no disc.
    #[test]
    fn no_chart_of_a_whole_closed_surface() {
        let mesh = shapes::icosphere(1.0, 2);
        let p = mesh.face_centroid(0);
        assert!(Chart::around(&mesh, &[(p, 0, 10.0)]).is_none());
    }

    /// On a flat surface the chart is conformal, so a similarity: every distance in it
    /// is the same multiple of the distance on the surface.
    #[test]
    fn a_flat_chart_is_a_similarity() {
        let n = 12u32;
        let mesh = super::super::test_support::grid_surface(n, |i, j| {
            // A skewed, rotated grid in a tilted plane.
            let (x, y) = (i as f64 + 0.3 * j as f64, 0.8 * j as f64);
            DVec3::new(x, 0.6 * y, 0.8 * y) + DVec3::new(0.0, 0.0, 0.1 * x)
        });
        let f = 2 * (6 * n + 6);
        let chart = Chart::around(&mesh, &[(mesh.face_centroid(f), f, 4.0)]).expect("a disc");
        let pairs: Vec<(u32, u32)> = (0..chart.vertex.len() as u32)
            .step_by(5)
            .map(|l| (l, (l * 7 + 3) % chart.vertex.len() as u32))
            .filter(|(a, b)| a != b)
            .collect();
        let ratio = |(a, b): (u32, u32)| {
            let d3 = mesh
                .position(chart.vertex[a as usize])
                .distance(mesh.position(chart.vertex[b as usize]));
            chart.uv[a as usize].distance(chart.uv[b as usize]) / d3
        };
        let r0 = ratio(pairs[0]);
        for &p in &pairs {
            assert!((ratio(p) / r0 - 1.0).abs() < 1e-6, "{} vs {r0}", ratio(p));
        }
    }
}
