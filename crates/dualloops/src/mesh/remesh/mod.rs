//! Isotropic remeshing (Botsch and Kobbelt, "A remeshing approach to multiresolution
//! modeling", 2004): a clean proxy of a surface with edges of about one length, on which
//! the combinatorial stages can run whatever the input's size or shape (issue 27).
//!
//! Each iteration splits the edges longer than 4/3 L, collapses those shorter than
//! 4/5 L, flips edges towards valence 6 (4 on the boundary), moves every vertex towards
//! the centroid of its faces in its tangent plane and projects it back onto the input
//! surface. Sharp feature curves ([`crate::features`]) and the boundary are kept: their
//! vertices only slide along them and are projected onto the input curve they came from,
//! their corners (curve ends, junctions, sharp turns) never move, and no edit crosses a
//! curve. The output has the input's components, genus and boundary loops.
//!
//! ```
//! use dualloops::mesh::remesh::{RemeshOptions, edge_length_for_faces, remesh};
//! use dualloops::mesh::shapes::icosphere;
//!
//! let sphere = icosphere(1.0, 5); // 20 480 faces
//! let length = edge_length_for_faces(&sphere, 2000);
//! let proxy = remesh(&sphere, &RemeshOptions::with_edge_length(length)).unwrap();
//! assert!((1500..2700).contains(&proxy.mesh.n_faces()));
//! assert_eq!(proxy.mesh.genus(), 0);
//! ```

mod bvh;
mod curves;
mod halfedge;

use glam::DVec3;
use rayon::prelude::*;
use thiserror::Error;

use crate::features::{DEFAULT_FEATURE_ANGLE_DEG, FeatureOptions};
use crate::mesh::{MeshError, NONE, TriMesh};
pub use curves::SurfaceIndex;
use curves::{Curves, Reference};
use halfedge::{CURVE, FREE, HalfEdgeMesh, twin};

/// Options of [`remesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemeshOptions {
    /// The target edge length L, in model units; `0.0` means the input's mean edge
    /// length. [`edge_length_for_faces`] gives the length for a face count.
    /// Default: `0.0`.
    pub target_edge_length: f64,
    /// Number of split–collapse–flip–smooth–project rounds. Default: `5`.
    pub iterations: usize,
    /// Edges whose dihedral angle exceeds this many degrees are kept as features
    /// (pieces shorter than 3 % of the bounding-box diagonal are dropped, as in
    /// [`crate::features::Features::detect`]); `None` keeps only the boundary.
    /// Default: `Some(`[`DEFAULT_FEATURE_ANGLE_DEG`]`)` (60°).
    pub feature_angle_deg: Option<f64>,
    /// A feature or boundary vertex where its curve turns by more than this many degrees
    /// is a corner and stays where it is; the turn must also be seen between the curve's
    /// points L/2 away on either side (smaller zigzags, as on scanned boundaries, are
    /// noise at the target scale). Default: `40.0` (a 45° chamfer's ends are corners).
    pub corner_angle_deg: f64,
    /// Refuse targets that would give more faces than this (the memory): the estimate is
    /// the area over an equilateral triangle's of side L plus twice the input's total
    /// edge length over L. Default: `20_000_000`.
    pub max_faces: usize,
}

impl Default for RemeshOptions {
    fn default() -> Self {
        RemeshOptions {
            target_edge_length: 0.0,
            iterations: 5,
            feature_angle_deg: Some(DEFAULT_FEATURE_ANGLE_DEG),
            corner_angle_deg: 40.0,
            max_faces: 20_000_000,
        }
    }
}

impl RemeshOptions {
    /// The default options with target edge length `length`.
    pub fn with_edge_length(length: f64) -> RemeshOptions {
        RemeshOptions {
            target_edge_length: length,
            ..RemeshOptions::default()
        }
    }
}

/// A remeshed surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Remeshed {
    /// The new surface.
    pub mesh: TriMesh,
    /// For each face of `mesh`, the input face nearest to its centroid.
    pub source_face: Vec<u32>,
    /// The target edge length used, in model units.
    pub target_edge_length: f64,
}

/// Why [`remesh`] gave no surface.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RemeshError {
    /// The target edge length is negative or not finite.
    #[error("the target edge length must be a finite non-negative number, not {0}")]
    BadEdgeLength(f64),
    /// The feature angle is not in (0°, 180°).
    #[error("the feature angle must lie strictly between 0 and 180 degrees, not {0}")]
    BadFeatureAngle(f64),
    /// The corner angle is not in [0°, 180°].
    #[error("the corner angle must lie between 0 and 180 degrees, not {0}")]
    BadCornerAngle(f64),
    /// The target edge length is so small for the surface that the output would have
    /// more faces than [`RemeshOptions::max_faces`].
    #[error("edge length {length} would give about {faces:.0} faces, more than the limit {limit}")]
    TooManyFaces {
        /// The target edge length.
        length: f64,
        /// The expected face count.
        faces: f64,
        /// The limit.
        limit: usize,
    },
    /// The input has no edge of positive length (cannot happen for a valid mesh).
    #[error("the surface has no edge of positive length")]
    Degenerate,
    /// The remeshed faces did not make a valid mesh (a bug).
    #[error("the remeshed surface is invalid: {0}")]
    Invalid(#[from] MeshError),
    /// The remeshed surface has another topology than the input (a bug).
    #[error("the remeshed surface changed {what}: {input} in the input, {output} after")]
    TopologyChanged {
        /// What changed: "components", "Euler characteristic" or "boundary loops".
        what: &'static str,
        /// The input's number.
        input: i64,
        /// The output's.
        output: i64,
    },
}

/// The target edge length that gives about `faces` faces on `mesh`: equilateral
/// triangles of side L have area √3/4 L², so L = √(4 A / (√3 faces)) for area A.
/// `faces = 0` gives infinity.
pub fn edge_length_for_faces(mesh: &TriMesh, faces: usize) -> f64 {
    (4.0 * mesh.area() / (3f64.sqrt() * faces as f64)).sqrt()
}

/// The least [`quality`] a collapse may give a face (about 1.5° for its smallest angle),
/// unless it was worse before.
const MIN_QUALITY: f64 = 0.05;

/// A triangle's shape quality: 4√3 area over the sum of its squared sides, 1 for an
/// equilateral triangle, 0 for a degenerate one.
fn quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s <= 0.0 {
        return 0.0;
    }
    2.0 * 3f64.sqrt() * (b - a).cross(c - a).length() / s
}

/// Minimum cosine between a face's normal before and after a collapse or flip.
const MIN_NORMAL_COS: f64 = 0.5;
/// A flip may not make the angle between its two faces exceed this cosine's angle,
/// unless the angle was already larger.
const FLIP_DIHEDRAL_COS: f64 = 0.866;

/// Remeshes `mesh` to an isotropic surface with edges of about
/// [`RemeshOptions::target_edge_length`], keeping its boundary and sharp features (see
/// the [module](self) documentation). Deterministic: the result does not depend on the
/// thread count.
pub fn remesh(mesh: &TriMesh, options: &RemeshOptions) -> Result<Remeshed, RemeshError> {
    let l = options.target_edge_length;
    if !(l.is_finite() && l >= 0.0) {
        return Err(RemeshError::BadEdgeLength(l));
    }
    if let Some(a) = options.feature_angle_deg
        && !(a > 0.0 && a < 180.0)
    {
        return Err(RemeshError::BadFeatureAngle(a));
    }
    let corner = options.corner_angle_deg;
    if !(0.0..=180.0).contains(&corner) {
        return Err(RemeshError::BadCornerAngle(corner));
    }
    let l = if l == 0.0 { mesh.mean_edge_length() } else { l };
    if !(l.is_finite() && l > 0.0) {
        return Err(RemeshError::Degenerate);
    }
    // The output's faces, and those the splits make along long thin triangles' sides
    // before the collapses remove them.
    let total_length = (0..mesh.n_edges() as u32)
        .map(|e| mesh.edge_length(e))
        .sum::<f64>();
    let faces = mesh.area() / l / (0.25 * 3f64.sqrt() * l) + 2.0 * total_length / l;
    if faces.is_nan() || faces > options.max_faces as f64 {
        return Err(RemeshError::TooManyFaces {
            length: l,
            faces,
            limit: options.max_faces,
        });
    }
    let curves = Curves::find(
        mesh,
        options.feature_angle_deg.map(FeatureOptions::at_angle),
        corner,
        0.5 * l,
    );
    let reference = Reference::new(mesh, &curves);
    let mut hm = HalfEdgeMesh::from_trimesh(mesh, &curves.edge_curve, curves.kind.clone());
    let (lo, hi) = (0.8 * l, 4.0 / 3.0 * l);
    for _ in 0..options.iterations {
        split_long_edges(&mut hm, hi, l);
        collapse_short_edges(&mut hm, lo, hi, l);
        flip_edges(&mut hm, l);
        let before = hm.pos.clone();
        smooth(&mut hm);
        project(&mut hm, &reference);
        undo_folds(&mut hm, &before, l);
    }
    let (positions, triangles, _, _) = hm.compact();
    let out = TriMesh::new(positions, triangles)?;
    check_topology(mesh, &out)?;
    let source_face = (0..out.n_faces() as u32)
        .into_par_iter()
        .map(|f| {
            reference
                .closest_on_surface(out.face_centroid(f))
                .map_or(0, |(g, _)| g)
        })
        .collect();
    Ok(Remeshed {
        mesh: out,
        source_face,
        target_edge_length: l,
    })
}

/// Components, Euler characteristic and boundary loops agree.
fn check_topology(input: &TriMesh, output: &TriMesh) -> Result<(), RemeshError> {
    let pairs = [
        (
            "components",
            input.components().count as i64,
            output.components().count as i64,
        ),
        (
            "Euler characteristic",
            input.euler_characteristic(),
            output.euler_characteristic(),
        ),
        (
            "boundary loops",
            input.boundary_loops().len() as i64,
            output.boundary_loops().len() as i64,
        ),
    ];
    for (what, a, b) in pairs {
        if a != b {
            return Err(RemeshError::TopologyChanged {
                what,
                input: a,
                output: b,
            });
        }
    }
    Ok(())
}

/// Splits every edge longer than `hi` at its midpoint. Edges over twice that are split
/// first in rounds: each splits the edges long at its start once, turns the new edges
/// from old to new vertices into edges between new ones where it can (so that a face with
/// its three sides split becomes four, as in Loop's subdivision), and flips towards the
/// valences after the rounds that split much; a coarse input's pieces stay well shaped.
fn split_long_edges(hm: &mut HalfEdgeMesh, hi: f64, l: f64) {
    subdivide_long_edges(hm, 2.0 * hi, l);
    // Then one sweep as Botsch and Kobbelt do it, the new edges included: the crossing
    // edges of various lengths make a denser mesh than the last halving would.
    let hi2 = hi * hi;
    let mut e = 0;
    while e < hm.n_edges() as u32 {
        if hm.alive[e as usize] {
            let (a, b) = (hm.from(2 * e), hm.to[2 * e as usize]);
            let (pa, pb) = (hm.pos[a as usize], hm.pos[b as usize]);
            if (pb - pa).length_squared() > hi2 {
                hm.split(e, 0.5 * (pa + pb));
            }
        }
        e += 1;
    }
}

/// The rounds of [`split_long_edges`] for the edges longer than `hi`.
fn subdivide_long_edges(hm: &mut HalfEdgeMesh, hi: f64, l: f64) {
    let hi2 = hi * hi;
    let min_area = 1e-10 * l * l;
    loop {
        let first_new = hm.pos.len() as u32;
        let mut spokes = Vec::new();
        for e in 0..hm.n_edges() as u32 {
            if !hm.alive[e as usize] {
                continue;
            }
            let (a, b) = (hm.from(2 * e), hm.to[2 * e as usize]);
            let (pa, pb) = (hm.pos[a as usize], hm.pos[b as usize]);
            if (pb - pa).length_squared() > hi2 {
                let before = hm.n_edges() as u32;
                hm.split(e, 0.5 * (pa + pb));
                // The first new edge is the far half, the others cross the faces.
                spokes.extend(before + 1..hm.n_edges() as u32);
            }
        }
        if spokes.is_empty() {
            return;
        }
        // A pass over every edge only after a round that changed much of the surface.
        let flip_all = 20 * spokes.len() > hm.n_edges();
        for e in spokes {
            if !hm.alive[e as usize] || hm.is_boundary_edge(e) || hm.curve[e as usize] != NONE {
                continue;
            }
            let h = 2 * e;
            let (a, b) = (hm.from(h), hm.to[h as usize]);
            if (a < first_new) == (b < first_new) {
                continue;
            }
            let c = hm.to[hm.next[h as usize] as usize];
            let d = hm.to[hm.next[(h + 1) as usize] as usize];
            if c < first_new || d < first_new || c == d || hm.find_halfedge(c, d).is_some() {
                continue;
            }
            let [pa, pb, pc, pd] = [a, b, c, d].map(|v| hm.pos[v as usize]);
            let n = (pb - pa).cross(pc - pa) + (pa - pb).cross(pd - pb);
            let m1 = (pd - pa).cross(pc - pa);
            let m2 = (pc - pb).cross(pd - pb);
            if m1.length() > min_area
                && m2.length() > min_area
                && m1.dot(n) > 0.0
                && m2.dot(n) > 0.0
            {
                hm.flip(e);
            }
        }
        if flip_all {
            flip_edges(hm, l);
        }
    }
}

/// Whether the vertex `v` may be removed by collapsing edge `e` at it: free vertices
/// along any edge, curve vertices only along their curve, corners never.
fn removable(hm: &HalfEdgeMesh, v: u32, e: u32) -> bool {
    match hm.kind[v as usize] {
        FREE => true,
        CURVE => hm.curve[e as usize] != NONE,
        _ => false,
    }
}

/// Where collapsing `h` puts the kept vertex: the midpoint if both ends are free or both
/// slide on the curve of the edge, else the more constrained end.
fn collapse_position(hm: &HalfEdgeMesh, h: u32) -> DVec3 {
    let a = hm.from(h);
    let b = hm.to[h as usize];
    let (ka, kb) = (hm.kind[a as usize], hm.kind[b as usize]);
    if ka == kb && (ka == FREE || ka == CURVE && hm.curve[(h / 2) as usize] != NONE) {
        0.5 * (hm.pos[a as usize] + hm.pos[b as usize])
    } else {
        hm.pos[b as usize]
    }
}

/// Whether moving both ends of `h` to `p` (collapsing it) keeps their faces'
/// orientation and shape, makes no edge longer than `hi`, and doubles no curve edge.
fn collapse_is_geometrically_ok(hm: &HalfEdgeMesh, h: u32, p: DVec3, hi: f64, l: f64) -> bool {
    let hi2 = hi * hi;
    let min_area = 1e-10 * l * l;
    for (v, w) in [
        (hm.from(h), hm.to[h as usize]),
        (hm.to[h as usize], hm.from(h)),
    ] {
        let pv = hm.pos[v as usize];
        for hv in hm.outgoing(v) {
            let x = hm.to[hv as usize];
            if x == w {
                continue;
            }
            let px = hm.pos[x as usize];
            if (px - p).length_squared() > hi2 {
                return false;
            }
            if hm.face[hv as usize] == NONE {
                continue;
            }
            let y = hm.to[hm.next[hv as usize] as usize];
            if y == w {
                continue;
            }
            let py = hm.pos[y as usize];
            let old = (px - pv).cross(py - pv);
            let new = (px - p).cross(py - p);
            let new_len = new.length();
            if new_len <= min_area {
                return false;
            }
            if quality(p, px, py) < MIN_QUALITY && quality(pv, px, py) >= MIN_QUALITY {
                return false;
            }
            if old.dot(new) < MIN_NORMAL_COS * old.length() * new_len {
                return false;
            }
        }
    }
    // Curve edges of a face that vanishes may not both be on curves (the curve would
    // fold onto itself).
    for side in [h, twin(h)] {
        if hm.face[side as usize] == NONE {
            continue;
        }
        let n = hm.next[side as usize];
        let p = hm.prev[side as usize];
        if hm.curve[(n / 2) as usize] != NONE && hm.curve[(p / 2) as usize] != NONE {
            return false;
        }
    }
    true
}

/// Collapses edges shorter than `lo`, in edge order, at [`collapse_position`], unless
/// the collapse would make an edge longer than `hi`, fold a face, change the topology or
/// cross a curve.
fn collapse_short_edges(hm: &mut HalfEdgeMesh, lo: f64, hi: f64, l: f64) {
    let lo2 = lo * lo;
    for e in 0..hm.n_edges() as u32 {
        if !hm.alive[e as usize] {
            continue;
        }
        let h = 2 * e;
        let (a, b) = (hm.from(h), hm.to[h as usize]);
        if (hm.pos[a as usize] - hm.pos[b as usize]).length_squared() >= lo2 {
            continue;
        }
        // Remove the less constrained end first.
        let order = if hm.kind[b as usize] < hm.kind[a as usize] {
            [twin(h), h]
        } else {
            [h, twin(h)]
        };
        for c in order {
            if !removable(hm, hm.from(c), e) || !hm.collapse_is_topologically_ok(c) {
                continue;
            }
            let p = collapse_position(hm, c);
            if collapse_is_geometrically_ok(hm, c, p, hi, l) {
                let kept = hm.to[c as usize];
                hm.pos[kept as usize] = p;
                hm.collapse(c);
                break;
            }
        }
    }
}

/// The valence a vertex should have: 6 inside, 4 on the boundary.
fn target_valence(hm: &HalfEdgeMesh, v: u32) -> i64 {
    if hm.is_boundary_vertex(v) { 4 } else { 6 }
}

/// Flips interior non-curve edges where that brings the four vertices' valences closer
/// to their targets and keeps the surface's shape.
fn flip_edges(hm: &mut HalfEdgeMesh, l: f64) {
    let min_area = 1e-10 * l * l;
    let mesh = &*hm;
    let mut valence: Vec<i64> = (0..mesh.pos.len() as u32)
        .into_par_iter()
        .map(|v| {
            if mesh.vertex_alive(v) {
                mesh.valence(v) as i64
            } else {
                0
            }
        })
        .collect();
    for e in 0..hm.n_edges() as u32 {
        if !hm.alive[e as usize] || hm.curve[e as usize] != NONE || hm.is_boundary_edge(e) {
            continue;
        }
        let h = 2 * e;
        let o = h + 1;
        let a = hm.from(h);
        let b = hm.to[h as usize];
        let c = hm.to[hm.next[h as usize] as usize];
        let d = hm.to[hm.next[o as usize] as usize];
        if c == d || hm.find_halfedge(c, d).is_some() {
            continue;
        }
        let val = |v: u32| valence[v as usize];
        let (va, vb, vc, vd) = (val(a), val(b), val(c), val(d));
        // a and b keep at least three edges (two faces on the boundary).
        if va <= 3 || vb <= 3 {
            continue;
        }
        // Half-edges of the quad's sides: a→d, d→b, b→c, c→a.
        let on = hm.next[o as usize];
        let op = hm.prev[o as usize];
        let hn = hm.next[h as usize];
        let hp = hm.prev[h as usize];
        let on_curve = |x: u32| hm.curve[(x / 2) as usize] != NONE;
        // No new ear: a face whose two sides at a curve vertex are curve edges.
        let ear_at =
            |v: u32, x: u32, y: u32| hm.kind[v as usize] == CURVE && on_curve(x) && on_curve(y);
        if ear_at(a, on, hp) || ear_at(b, hn, op) {
            continue;
        }
        // An ear is always opened (smoothing would flatten it).
        let ear = ear_at(c, hn, hp) || ear_at(d, on, op);
        let (ta, tb, tc, td) = (
            target_valence(hm, a),
            target_valence(hm, b),
            target_valence(hm, c),
            target_valence(hm, d),
        );
        let before = (va - ta).abs() + (vb - tb).abs() + (vc - tc).abs() + (vd - td).abs();
        let after =
            (va - 1 - ta).abs() + (vb - 1 - tb).abs() + (vc + 1 - tc).abs() + (vd + 1 - td).abs();
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| hm.pos[v as usize]);
        let old_quality = quality(pa, pb, pc).min(quality(pb, pa, pd));
        let new_quality = quality(pa, pd, pc).min(quality(pb, pc, pd));
        // Towards the valences without spoiling the shapes, or a much better shape
        // (a sliver's diagonal) whatever the valences.
        let better_valence = after < before && new_quality >= 0.5 * old_quality;
        let better_shape = after == before && new_quality > old_quality
            || new_quality > 2.0 * old_quality && old_quality < 0.3;
        if !(better_valence || better_shape || ear) {
            continue;
        }
        let n1 = (pb - pa).cross(pc - pa);
        let n2 = (pa - pb).cross(pd - pb);
        let m1 = (pd - pa).cross(pc - pa);
        let m2 = (pc - pb).cross(pd - pb);
        let (l1, l2) = (m1.length(), m2.length());
        if l1 <= min_area || l2 <= min_area {
            continue;
        }
        // Area-weighted: a sliver's normal says little.
        let n = (n1 + n2).normalize_or_zero();
        let (m1, m2) = (m1 / l1, m2 / l2);
        if m1.dot(n) < MIN_NORMAL_COS || m2.dot(n) < MIN_NORMAL_COS {
            continue;
        }
        let sliver = old_quality < MIN_QUALITY || ear;
        let old_cos = n1.normalize_or_zero().dot(n2.normalize_or_zero());
        if !sliver && m1.dot(m2) < old_cos.min(FLIP_DIHEDRAL_COS) {
            continue;
        }
        hm.flip(e);
        valence[a as usize] -= 1;
        valence[b as usize] -= 1;
        valence[c as usize] += 1;
        valence[d as usize] += 1;
    }
}

/// The other ends of a curve vertex's two curve edges.
fn curve_neighbours(hm: &HalfEdgeMesh, v: u32) -> Option<(u32, u32, u32)> {
    let mut found = [NONE; 2];
    let mut curve = NONE;
    let mut k = 0;
    for h in hm.outgoing(v) {
        let c = hm.curve[(h / 2) as usize];
        if c != NONE {
            if k < 2 {
                found[k] = hm.to[h as usize];
            }
            k += 1;
            curve = c;
        }
    }
    (k == 2).then_some((found[0], found[1], curve))
}

/// Moves every free vertex to the area-weighted centroid of its faces in its tangent
/// plane, and every curve vertex towards the midpoint of its curve neighbours along the
/// curve; corners stay. All at once (Jacobi), in parallel.
fn smooth(hm: &mut HalfEdgeMesh) {
    move_vertices(hm, |mesh, v, p| match mesh.kind[v as usize] {
        FREE => {
            let (mut sum, mut area, mut normal) = (DVec3::ZERO, 0.0, DVec3::ZERO);
            for h in mesh.outgoing(v) {
                let f = mesh.face[h as usize];
                if f == NONE {
                    continue;
                }
                let q = mesh.pos[mesh.to[h as usize] as usize];
                let r = mesh.pos[mesh.to[mesh.next[h as usize] as usize] as usize];
                let an = (q - p).cross(r - p);
                let a = an.length();
                sum += a * (p + q + r) / 3.0;
                area += a;
                normal += an;
            }
            let n = normal.normalize_or_zero();
            if area <= 0.0 || n == DVec3::ZERO {
                return p;
            }
            let d = sum / area - p;
            p + d - n * n.dot(d)
        }
        CURVE => match curve_neighbours(mesh, v) {
            Some((a, b, _)) => {
                let (pa, pb) = (mesh.pos[a as usize], mesh.pos[b as usize]);
                let t = (pb - pa).normalize_or_zero();
                let d = 0.5 * (pa + pb) - p;
                p + t * t.dot(d)
            }
            None => p,
        },
        _ => p,
    });
}

/// Moves every live vertex to `to(mesh, v, position)`, all at once (Jacobi), in
/// parallel; dead vertices stay.
fn move_vertices(hm: &mut HalfEdgeMesh, to: impl Fn(&HalfEdgeMesh, u32, DVec3) -> DVec3 + Sync) {
    let mesh = &*hm;
    let new: Vec<DVec3> = (0..mesh.pos.len() as u32)
        .into_par_iter()
        .map(|v| {
            let p = mesh.pos[v as usize];
            if mesh.vertex_alive(v) {
                to(mesh, v, p)
            } else {
                p
            }
        })
        .collect();
    hm.pos = new;
}

/// Puts back to `before` the vertices of every face that the last moves made degenerate
/// (no area, or a sliver worse than before) or turned over, until there is none.
fn undo_folds(hm: &mut HalfEdgeMesh, before: &[DVec3], l: f64) {
    let min_area = 1e-10 * l * l;
    loop {
        let mesh = &*hm;
        let bad: Vec<u32> = (0..mesh.fhe.len() as u32)
            .into_par_iter()
            .filter(|&f| {
                if mesh.fhe[f as usize] == NONE {
                    return false;
                }
                let v = mesh.face_vertices(f);
                let [a, b, c] = v.map(|v| mesh.pos[v as usize]);
                let [oa, ob, oc] = v.map(|v| before[v as usize]);
                let new = (b - a).cross(c - a);
                let old = (ob - oa).cross(oc - oa);
                let q = quality(a, b, c);
                new.length() <= min_area
                    || new.dot(old) <= 0.0
                    || q < 0.2 * MIN_QUALITY && q < quality(oa, ob, oc)
            })
            .collect();
        if bad.is_empty() {
            return;
        }
        let mut moved = false;
        for f in bad {
            for v in hm.face_vertices(f) {
                if hm.pos[v as usize] != before[v as usize] {
                    hm.pos[v as usize] = before[v as usize];
                    moved = true;
                }
            }
        }
        if !moved {
            return;
        }
    }
}

/// Puts every free vertex on the nearest point of the input surface and every curve
/// vertex on the nearest point of its input curve; corners stay.
fn project(hm: &mut HalfEdgeMesh, reference: &Reference) {
    move_vertices(hm, |mesh, v, p| match mesh.kind[v as usize] {
        FREE => reference.closest_on_surface(p).map_or(p, |(_, q)| q),
        CURVE => curve_neighbours(mesh, v)
            .and_then(|(_, _, c)| reference.closest_on_curve(p, c))
            .unwrap_or(p),
        _ => p,
    });
}

#[cfg(test)]
mod tests {
    use super::halfedge::{CORNER, HalfEdgeMesh};
    use super::*;
    use crate::mesh::shapes;

    fn half_edge_mesh(mesh: &TriMesh) -> HalfEdgeMesh {
        let curves = Curves::find(mesh, Some(FeatureOptions::default()), 50.0, 0.0);
        HalfEdgeMesh::from_trimesh(mesh, &curves.edge_curve, curves.kind)
    }

    fn rebuilt(hm: &HalfEdgeMesh) -> TriMesh {
        let (p, t, _, _) = hm.compact();
        TriMesh::new(p, t).expect("a valid mesh")
    }

    #[test]
    fn conversion_round_trip() {
        for mesh in [
            shapes::icosphere(1.0, 2),
            shapes::torus(2.0, 0.5, 12, 8),
            open_sphere(),
        ] {
            let hm = half_edge_mesh(&mesh);
            hm.check().expect("valid");
            let back = rebuilt(&hm);
            assert_eq!(back.triangles(), mesh.triangles());
        }
    }

    /// An icosphere with its top cap removed: one boundary loop.
    fn open_sphere() -> TriMesh {
        let s = shapes::icosphere(1.0, 3);
        let tris: Vec<[u32; 3]> = (0..s.n_faces() as u32)
            .filter(|&f| s.face_centroid(f).z < 0.6)
            .map(|f| s.triangle(f))
            .collect();
        let used: std::collections::BTreeSet<u32> = tris.iter().flatten().copied().collect();
        let map: std::collections::BTreeMap<u32, u32> = used
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i as u32))
            .collect();
        let pos = used.iter().map(|&v| s.position(v)).collect();
        let tris = tris.iter().map(|t| t.map(|v| map[&v])).collect();
        TriMesh::new(pos, tris).expect("open sphere")
    }

    #[test]
    fn edits_keep_the_structure_valid() {
        for mesh in [shapes::torus(2.0, 0.5, 16, 10), open_sphere()] {
            let chi = mesh.euler_characteristic();
            let mut hm = half_edge_mesh(&mesh);
            // Split every edge once, flip what the pass flips, collapse back.
            let ne = hm.n_edges() as u32;
            for e in 0..ne {
                let (a, b) = (hm.from(2 * e), hm.to[2 * e as usize]);
                let p = 0.5 * (hm.pos[a as usize] + hm.pos[b as usize]);
                hm.split(e, p);
                hm.check().expect("valid after a split");
            }
            let l = rebuilt(&hm).mean_edge_length();
            flip_edges(&mut hm, l);
            hm.check().expect("valid after flips");
            collapse_short_edges(&mut hm, 1.5 * l, 10.0 * l, l);
            hm.check().expect("valid after collapses");
            let out = rebuilt(&hm);
            assert_eq!(out.euler_characteristic(), chi);
            assert_eq!(out.boundary_loops().len(), mesh.boundary_loops().len());
        }
    }

    #[test]
    fn collapses_stop_at_a_tetrahedron() {
        let mesh = shapes::icosphere(1.0, 1);
        let mut hm = half_edge_mesh(&mesh);
        for _ in 0..10 {
            collapse_short_edges(&mut hm, 100.0, 1000.0, 1.0);
            hm.check().expect("valid");
        }
        let out = rebuilt(&hm);
        assert_eq!(out.euler_characteristic(), 2);
        assert!(out.n_faces() >= 4);
    }

    #[test]
    fn curves_of_a_box() {
        let mesh = shapes::sharp_box(DVec3::ONE, 4);
        let curves = Curves::find(&mesh, Some(FeatureOptions::default()), 50.0, 0.0);
        // 12 edges of the box between 8 corners.
        let count = curves
            .edge_curve
            .iter()
            .filter(|&&c| c != NONE)
            .max()
            .map_or(0, |&c| c + 1);
        assert_eq!(count, 12);
        assert_eq!(curves.kind.iter().filter(|&&k| k == CORNER).count(), 8);
    }
}
