//! Right prisms: a planar polygon with holes (a [`Profile`]) extruded along z, with
//! flat caps and sharp 90° rims.
//!
//! The construction: every profile edge is split into segments of about the target
//! edge length (the polygon's corners stay vertices, the other points are interpolated
//! along their edge, so they lie exactly on it); each side wall is a grid of rows about
//! an edge length apart in z times these segments, each cell split into two triangles
//! by [`split_quad`]; each cap is a constrained Delaunay triangulation of the profile
//! (spade), refined for quality and size **without** splitting the profile's segments,
//! so that the caps' boundary vertices are the walls' bottom and top rows. Every cap
//! vertex has z exactly ±height/2.

use std::collections::HashSet;

use glam::{DVec2, DVec3};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use thiserror::Error;

use super::{MAX_LENGTH, clamp_or_min, finish, length, split_quad};
use crate::mesh::TriMesh;
use crate::mesh::build::PolygonSoup;
use crate::polygon::{segments_meet, signed_area};

/// The largest extrusion resolution: the target edge length is at least the profile's
/// size (the longer side of its bounding box, or the height if larger) over this, and a flat cylinder has at most this
/// many segments around.
pub const MAX_EXTRUSION_RESOLUTION: u32 = 1024;

/// The least angle (degrees) the caps' refinement asks for.
const CAP_ANGLE: f64 = 30.0;

/// A planar polygon with holes in the xy plane: what [`extrusion`] extrudes.
///
/// `outer` is the outer boundary, `holes` the boundaries of the holes, each a closed
/// loop of points (the last point connects back to the first; a repeated closing point
/// and repeated consecutive points are ignored). The loops' orientations do not matter:
/// [`extrusion`] makes the outer loop counter-clockwise and the holes clockwise. A
/// valid profile has loops of at least 3 distinct points enclosing some area, finite
/// coordinates of magnitude at most [`MAX_LENGTH`], no two edges crossing or touching
/// (other than consecutive edges of a loop at their common point), and every hole
/// inside the outer loop and outside every other hole; [`extrusion`] reports the first
/// violation as a [`ProfileError`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Profile {
    /// The outer boundary.
    pub outer: Vec<DVec2>,
    /// The holes' boundaries.
    pub holes: Vec<Vec<DVec2>>,
}

impl Profile {
    /// The profile with boundary `outer` and the given holes.
    pub fn new(outer: Vec<DVec2>, holes: Vec<Vec<DVec2>>) -> Profile {
        Profile { outer, holes }
    }

    /// The enclosed area: the outer loop's area minus the holes' (each loop's by the
    /// shoelace formula, whatever its orientation). Meaningful for a valid profile.
    pub fn area(&self) -> f64 {
        signed_area(&self.outer).abs()
            - self.holes.iter().map(|h| signed_area(h).abs()).sum::<f64>()
    }
}

/// Why a [`Profile`] cannot be extruded. Loops are numbered 0 for the outer boundary
/// and `i + 1` for hole `i`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ProfileError {
    /// A coordinate is NaN, infinite or of magnitude above [`MAX_LENGTH`].
    #[error("loop {loop_index} has a coordinate that is not finite or beyond MAX_LENGTH")]
    OutOfRange {
        /// The loop with the coordinate.
        loop_index: usize,
    },
    /// A loop has fewer than 3 distinct consecutive points.
    #[error("loop {loop_index} has fewer than 3 distinct points")]
    TooFewPoints {
        /// The loop.
        loop_index: usize,
    },
    /// A loop encloses no area (all its points on a line).
    #[error("loop {loop_index} encloses no area")]
    ZeroArea {
        /// The loop.
        loop_index: usize,
    },
    /// Two edges of the profile cross, overlap or touch.
    #[error("edges of loops {first} and {second} cross or touch")]
    SelfIntersecting {
        /// One loop with an offending edge.
        first: usize,
        /// The other (may equal `first`).
        second: usize,
    },
    /// A hole is outside the outer loop or inside another hole.
    #[error("hole loop {loop_index} is outside the outer loop or inside another hole")]
    MisplacedHole {
        /// The hole's loop.
        loop_index: usize,
    },
    /// The triangulation of the caps or the assembled mesh failed its checks (a profile
    /// so close to degenerate that rounding changes its topology).
    #[error("the profile could not be triangulated into a valid prism")]
    Triangulation,
}

/// The right prism over `profile`: the profile's points `(x, y)` times
/// `z ∈ [-height/2, height/2]`, with flat caps at z = ±height/2. Closed, connected,
/// orientable, outward, of genus `profile.holes.len()`. The mesh edges on the rims and
/// on the vertical lines through the profile's corners are the only ones with a
/// non-zero dihedral angle (the turning angle of the profile at a corner, 90° on the
/// rims); every vertex lies exactly on a cap plane (z = ±height/2 exactly) or on its
/// profile edge (interpolated along it).
///
/// Every profile edge is split into `max(1, round(length / edge))` equal segments, the
/// walls into `max(1, round(height / edge))` equal rows; the caps are refined to no
/// angle below 30° where the boundary segments allow (they are never split) and to
/// triangles of about the walls' size. The walls' cells are as square as the segments
/// and rows allow; a profile corner sharper than 60° or very uneven segments limit the
/// caps' angles.
///
/// Parameters: `height` is clamped like every length and to at least 1/1000 of the
/// profile's size (the longer side of its bounding box); `edge` to
/// `[d / MAX_EXTRUSION_RESOLUTION, d]` with `d` the larger of the profile's size and the
/// height (NaN counts as `d`, the coarsest; 0 and negative values as the finest). An
/// invalid profile (see [`Profile`]) is an error, never a panic.
pub fn extrusion(profile: &Profile, height: f64, edge: f64) -> Result<TriMesh, ProfileError> {
    let (positions, triangles) = prism(profile, height, edge)?;
    let holes = profile.holes.len() as i64;
    match TriMesh::from_soup(PolygonSoup::new(positions, triangles)) {
        Ok((mesh, repairs))
            if repairs.is_empty()
                && mesh.is_closed()
                && mesh.components().count == 1
                && mesh.genus() == holes
                && mesh.signed_volume() > 0.0 =>
        {
            Ok(mesh)
        }
        _ => Err(ProfileError::Triangulation),
    }
}

/// A cylinder with flat caps around the z axis: the prism over the regular polygon
/// with `resolution` vertices inscribed in the circle of `radius` (a vertex on the +x
/// axis), from z = -`height`/2 to `height`/2. Its vertical edges fold by 360°/`resolution`
/// only, so they are no features at a 60° threshold; the rims are (90°).
///
/// Analytic values of the polygon prism (what the mesh has exactly, to rounding), with
/// n = `resolution`: cap area A = n/2 · r² sin(2π/n), side 2r sin(π/n); area
/// 2A + n · side · height, volume A · height.
///
/// `resolution` is clamped to `8..=MAX_EXTRUSION_RESOLUTION`; the walls get one segment
/// per polygon side and rows about a side apart (at most [`MAX_EXTRUSION_RESOLUTION`]
/// rows, so a very long thin cylinder gets long cells). `radius` and `height` are
/// clamped like every length, `height` to at least 1/1000 of the polygon's width (about
/// `radius`/500). (The capsule with
/// hemispherical caps is [`capped_cylinder`](super::capped_cylinder).)
pub fn flat_cylinder(radius: f64, height: f64, resolution: u32) -> TriMesh {
    let r = length(radius);
    let n = resolution.clamp(8, MAX_EXTRUSION_RESOLUTION);
    let outer = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
            DVec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    let side = 2.0 * r * (std::f64::consts::PI / f64::from(n)).sin();
    convenience(&Profile::new(outer, vec![]), height, side)
}

/// An L-shaped prism: the profile (0,0), (2,0), (2,1), (1,1), (1,2), (0,2) scaled by
/// `size`/2 and centred, i.e. the square `[-size/2, size/2]²` without its quadrant
/// `x > 0, y > 0`, with one reflex (270°) corner at the origin; from z = -`height`/2
/// to `height`/2. Area 2 · 3/4 size² + 4 size · height, volume 3/4 size² · height.
///
/// `resolution` is the number of segments along a long side (`size`), clamped to
/// `1..=MAX_EXTRUSION_RESOLUTION` (every side gets at least one); the edge length is
/// `size / resolution`. `size` and `height` are clamped like every length, `height` to
/// at least `size`/1000.
pub fn l_extrusion(size: f64, height: f64, resolution: u32) -> TriMesh {
    let s = length(size);
    let h = s / 2.0;
    let outer = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
        .map(|(x, y)| DVec2::new(h * (f64::from(x) - 1.0), h * (f64::from(y) - 1.0)))
        .into();
    let n = resolution.clamp(1, MAX_EXTRUSION_RESOLUTION);
    convenience(&Profile::new(outer, vec![]), height, s / f64::from(n))
}

/// The box `[-size/2, size/2]` with its vertical edge at `x = y = +` cut off by a 45°
/// chamfer: the prism over the pentagon that removes the right triangle with legs
/// `chamfer` from the rectangle's `(+x, +y)` corner (so the chamfer face is
/// `chamfer · √2` wide). The chamfer's two vertical edges fold by 45°: features at a
/// 30° threshold, not at 60°; the other two vertical edges and the rims fold by 90°.
///
/// With sides a, b, c and chamfer t: cap area A = ab − t²/2, area
/// 2A + c (2a + 2b − 2t + t√2), volume A · c.
///
/// `resolution` is the number of segments along the longest side (clamped to
/// `1..=MAX_EXTRUSION_RESOLUTION`), the edge length that side over it; every profile
/// edge gets at least one. Sides are clamped like every length and to at least 1/1000 of
/// the longest; `chamfer` to `[s/1000, s/2]` with `s` the shorter of the x and y sides.
pub fn chamfered_box(size: DVec3, chamfer: f64, resolution: u32) -> TriMesh {
    let s = clamp_sides(size);
    let (a, b) = (s.x / 2.0, s.y / 2.0);
    let short = s.x.min(s.y);
    let t = clamp_or_min(chamfer, 1e-3 * short, 0.5 * short);
    let outer = vec![
        DVec2::new(-a, -b),
        DVec2::new(a, -b),
        DVec2::new(a, b - t),
        DVec2::new(a - t, b),
        DVec2::new(-a, b),
    ];
    let n = resolution.clamp(1, MAX_EXTRUSION_RESOLUTION);
    convenience(
        &Profile::new(outer, vec![]),
        s.z,
        s.max_element() / f64::from(n),
    )
}

/// The box `[-size/2, size/2]` with a square through-hole `[-hole/2, hole/2]²` along z
/// (genus 1): the prism over a square ring. All its vertical edges (outside and in the
/// hole) and its rims fold by 90°.
///
/// With sides a, b, c and hole side w: cap area A = ab − w², area
/// 2A + 2c (a + b + 2w), volume A · c.
///
/// `resolution` is the number of segments along the longest side (clamped to
/// `1..=MAX_EXTRUSION_RESOLUTION`), the edge length that side over it; every profile
/// edge gets at least one. Sides are clamped like every length and to at least 1/1000 of
/// the longest; `hole` to `[s/1000, 0.998 s]` with `s` the shorter of the x and y sides
/// (so the walls around the hole are at least s/1000 thick).
pub fn holed_box(size: DVec3, hole: f64, resolution: u32) -> TriMesh {
    let s = clamp_sides(size);
    let (a, b) = (s.x / 2.0, s.y / 2.0);
    let short = s.x.min(s.y);
    let w = clamp_or_min(hole, 1e-3 * short, 0.998 * short) / 2.0;
    let square = |hx: f64, hy: f64| {
        vec![
            DVec2::new(-hx, -hy),
            DVec2::new(hx, -hy),
            DVec2::new(hx, hy),
            DVec2::new(-hx, hy),
        ]
    };
    let n = resolution.clamp(1, MAX_EXTRUSION_RESOLUTION);
    let profile = Profile::new(square(a, b), vec![square(w, w)]);
    convenience(&profile, s.z, s.max_element() / f64::from(n))
}

/// Clamps box sides: lengths in range, none thinner than 1/1000 of the longest.
fn clamp_sides(size: DVec3) -> DVec3 {
    let s = DVec3::new(length(size.x), length(size.y), length(size.z));
    s.max(DVec3::splat(1e-3 * s.max_element()))
}

/// [`prism`] for a profile valid by construction, validated by [`finish`].
fn convenience(profile: &Profile, height: f64, edge: f64) -> TriMesh {
    match prism(profile, height, edge) {
        Ok((positions, triangles)) => finish(positions, triangles),
        Err(e) => panic!("bug in mesh::shapes: a procedural profile is invalid: {e}"),
    }
}

/// The prism's positions and triangles (see [`extrusion`] for the clamping).
fn prism(
    profile: &Profile,
    height: f64,
    edge: f64,
) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), ProfileError> {
    let (loops, extent) = checked_loops(profile)?;
    // Sizes and clamping.
    let height = length(height).max(1e-3 * extent).min(MAX_LENGTH);
    let d = extent.max(height);
    let max_count = MAX_EXTRUSION_RESOLUTION as usize;
    let edge = if edge.is_nan() {
        d
    } else {
        edge.clamp(d / f64::from(MAX_EXTRUSION_RESOLUTION), d)
    };
    let boundary = split_loops(&loops, edge);
    let rows = ((height / edge).round() as usize).clamp(1, max_count);
    let half = height / 2.0;
    let mut zs: Vec<f64> = (0..=rows)
        .map(|j| -half + height * j as f64 / rows as f64)
        .collect();
    zs[0] = -half;
    zs[rows] = half;

    // The walls: per loop, rows 0..=rows of its boundary points.
    let mut positions = Vec::new();
    let mut bases = Vec::with_capacity(boundary.len());
    for points in &boundary {
        bases.push(positions.len());
        for &z in &zs {
            positions.extend(points.iter().map(|p| p.extend(z)));
        }
    }
    let mut triangles = Vec::new();
    for (points, &base) in boundary.iter().zip(&bases) {
        let m = points.len();
        let at = |k: usize, j: usize| (base + j * m + k % m) as u32;
        for j in 0..rows {
            for k in 0..m {
                // Outer loop counter-clockwise, holes clockwise: the solid is on the
                // left of a→b, so (b − a) × ẑ points out.
                let q = [at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1)];
                split_quad(&positions, q, (j + k) % 2 == 0, &mut triangles);
            }
        }
    }

    // The caps.
    let (interior, cap) = cap_triangulation(&boundary, edge)?;
    let n_boundary: usize = boundary.iter().map(Vec::len).sum();
    // Cap point i (boundary points loop by loop, then the interior points) as a mesh
    // vertex on the bottom (row 0) or top (row `rows`) cap.
    let mut boundary_vertex = Vec::with_capacity(n_boundary);
    for (points, &base) in boundary.iter().zip(&bases) {
        boundary_vertex
            .extend((0..points.len()).map(|k| (base + k, base + rows * points.len() + k)));
    }
    let first_interior = positions.len();
    for &p in &interior {
        positions.push(p.extend(-half));
        positions.push(p.extend(half));
    }
    let vertex = |i: u32, top: bool| -> u32 {
        let i = i as usize;
        let v = if i < n_boundary {
            let (bottom, upper) = boundary_vertex[i];
            if top { upper } else { bottom }
        } else {
            first_interior + 2 * (i - n_boundary) + usize::from(top)
        };
        v as u32
    };
    for t in &cap {
        triangles.push(t.map(|i| vertex(i, true)));
        let [a, b, c] = t.map(|i| vertex(i, false));
        triangles.push([a, c, b]);
    }
    Ok((positions, triangles))
}

/// The boundary points of `loops`: each loop's corners and the points splitting its
/// edges into `round(length / edge)` equal segments (at least 1, at most
/// [`MAX_EXTRUSION_RESOLUTION`]), interpolated along the edge.
pub(super) fn split_loops(loops: &[Vec<DVec2>], edge: f64) -> Vec<Vec<DVec2>> {
    let max_count = MAX_EXTRUSION_RESOLUTION as usize;
    loops
        .iter()
        .map(|l| {
            let mut points = Vec::new();
            for (i, &a) in l.iter().enumerate() {
                let b = l[(i + 1) % l.len()];
                let n = ((a.distance(b) / edge).round() as usize).clamp(1, max_count);
                points.push(a);
                points.extend((1..n).map(|k| a + (b - a) * (k as f64 / n as f64)));
            }
            points
        })
        .collect()
}

/// The constrained Delaunay triangulation of the region bounded by `boundary` (loops
/// of points, consecutive points joined), refined to no angle below [`CAP_ANGLE`] where
/// the segments allow and to triangles of about an equilateral one of side `edge`,
/// without splitting the segments. Returns the points added inside and the triangles
/// (counter-clockwise) on the points numbered boundary loop by loop, then the added
/// ones.
pub(super) fn cap_triangulation(
    boundary: &[Vec<DVec2>],
    edge: f64,
) -> Result<(Vec<DVec2>, Vec<[u32; 3]>), ProfileError> {
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::new();
    let mut count = 0;
    for points in boundary {
        let mut loop_handles = Vec::with_capacity(points.len());
        for p in points {
            let h = cdt
                .insert(Point2::new(p.x, p.y))
                .map_err(|_| ProfileError::Triangulation)?;
            count += 1;
            if cdt.num_vertices() != count {
                return Err(ProfileError::Triangulation); // two points at one place
            }
            loop_handles.push(h);
        }
        handles.push(loop_handles);
    }
    for loop_handles in &handles {
        let m = loop_handles.len();
        for k in 0..m {
            let (a, b) = (loop_handles[k], loop_handles[(k + 1) % m]);
            let added = cdt.try_add_constraint(a, b);
            // Exactly one new edge from a to b: none crossed, no point on the segment.
            if added.len() != 1 || !cdt.exists_constraint(a, b) {
                return Err(ProfileError::Triangulation);
            }
        }
    }
    let n_boundary = cdt.num_vertices();
    let area = boundary.iter().map(|l| signed_area(l)).sum::<f64>().abs();
    let target = 3f64.sqrt() / 4.0 * edge * edge;
    let expected = (area / target).ceil() as usize;
    let refined = cdt.refine(
        RefinementParameters::<f64>::new()
            .exclude_outer_faces(true)
            .keep_constraint_edges()
            .with_angle_limit(AngleLimit::from_deg(CAP_ANGLE))
            .with_max_allowed_area(1.5 * target)
            .with_max_additional_vertices(4 * expected + 10 * n_boundary + 100),
    );
    let outside: HashSet<_> = refined.excluded_faces.into_iter().collect();
    let kept: Vec<[usize; 3]> = cdt
        .inner_faces()
        .filter(|f| !outside.contains(&f.fix()))
        .map(|f| f.vertices().map(|v| v.fix().index()))
        .collect();
    // The added points some kept triangle uses, renumbered in spade's order.
    let mut index = vec![u32::MAX; cdt.num_vertices()];
    for (i, slot) in index.iter_mut().enumerate().take(n_boundary) {
        *slot = i as u32;
    }
    let mut used = vec![false; cdt.num_vertices()];
    for t in &kept {
        for &v in t {
            used[v] = true;
        }
    }
    let mut interior = Vec::new();
    for (v, position) in cdt.vertices().enumerate().skip(n_boundary) {
        if used[v] {
            index[v] = (n_boundary + interior.len()) as u32;
            let p = position.position();
            interior.push(DVec2::new(p.x, p.y));
        }
    }
    let triangles = kept.iter().map(|t| t.map(|v| index[v])).collect();
    Ok((interior, triangles))
}

/// The profile's loops with repeated consecutive points dropped, the outer one
/// counter-clockwise and the holes clockwise; checks coordinates, counts and areas.
/// The profile's loops, normalized and checked (simple, holes inside and apart), and
/// its size: the longer side of the outer loop's bounding box.
pub(super) fn checked_loops(profile: &Profile) -> Result<(Vec<Vec<DVec2>>, f64), ProfileError> {
    let loops = normalized_loops(profile)?;
    check_simple(&loops)?;
    check_holes(&loops)?;
    let (lo, hi) = loops[0].iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    Ok((loops, (hi - lo).max_element()))
}

fn normalized_loops(profile: &Profile) -> Result<Vec<Vec<DVec2>>, ProfileError> {
    let mut loops = Vec::with_capacity(1 + profile.holes.len());
    for (loop_index, points) in std::iter::once(&profile.outer)
        .chain(&profile.holes)
        .enumerate()
    {
        let in_range = |p: &DVec2| p.is_finite() && p.abs().max_element() <= MAX_LENGTH;
        if !points.iter().all(in_range) {
            return Err(ProfileError::OutOfRange { loop_index });
        }
        let mut l: Vec<DVec2> = Vec::with_capacity(points.len());
        for &p in points {
            if l.last() != Some(&p) {
                l.push(p);
            }
        }
        while l.len() > 1 && l.first() == l.last() {
            l.pop();
        }
        if l.len() < 3 {
            return Err(ProfileError::TooFewPoints { loop_index });
        }
        let area = signed_area(&l);
        if area == 0.0 || !area.is_finite() {
            return Err(ProfileError::ZeroArea { loop_index });
        }
        // The outer loop counter-clockwise (area > 0), holes clockwise.
        if (area > 0.0) != (loop_index == 0) {
            l.reverse();
        }
        loops.push(l);
    }
    Ok(loops)
}

/// Errors if two edges of the loops cross, overlap or touch, other than consecutive
/// edges of a loop at their common point (which must not fold back onto each other).
fn check_simple(loops: &[Vec<DVec2>]) -> Result<(), ProfileError> {
    // Every edge with its loop, its index in the loop and its bounding box; sorted by
    // the box's least x so that only overlapping boxes are compared.
    struct Segment {
        l: usize,
        i: usize,
        a: DVec2,
        b: DVec2,
        lo: DVec2,
        hi: DVec2,
    }
    let mut segments: Vec<Segment> = Vec::new();
    for (l, points) in loops.iter().enumerate() {
        let n = points.len();
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            segments.push(Segment {
                l,
                i,
                a,
                b,
                lo: a.min(b),
                hi: a.max(b),
            });
        }
    }
    segments.sort_by(|s, t| {
        s.lo.x
            .total_cmp(&t.lo.x)
            .then(s.l.cmp(&t.l))
            .then(s.i.cmp(&t.i))
    });
    for (k, s) in segments.iter().enumerate() {
        for t in &segments[k + 1..] {
            if t.lo.x > s.hi.x {
                break;
            }
            if t.lo.y > s.hi.y || t.hi.y < s.lo.y {
                continue;
            }
            let bad = if s.l == t.l && adjacent(s.i, t.i, loops[s.l].len()) {
                // Consecutive: they share one point; they must not overlap beyond it.
                let (shared, p, q) = if s.b == t.a {
                    (s.b, s.a, t.b)
                } else {
                    (s.a, s.b, t.a)
                };
                let (u, v) = (p - shared, q - shared);
                u.perp_dot(v) == 0.0 && u.dot(v) > 0.0
            } else {
                segments_meet(s.a, s.b, t.a, t.b)
            };
            if bad {
                return Err(ProfileError::SelfIntersecting {
                    first: s.l.min(t.l),
                    second: s.l.max(t.l),
                });
            }
        }
    }
    Ok(())
}

/// Whether edges `i` and `j` of a loop of `n` edges are consecutive.
fn adjacent(i: usize, j: usize, n: usize) -> bool {
    (i + 1) % n == j || (j + 1) % n == i
}

/// Errors unless every hole (loops `1..`) is inside the outer loop and outside every
/// other hole. The loops are simple and do not touch, so one point of each decides.
fn check_holes(loops: &[Vec<DVec2>]) -> Result<(), ProfileError> {
    for (k, hole) in loops.iter().enumerate().skip(1) {
        let p = hole[0];
        let misplaced = !inside(&loops[0], p)
            || loops
                .iter()
                .enumerate()
                .skip(1)
                .any(|(j, other)| j != k && inside(other, p));
        if misplaced {
            return Err(ProfileError::MisplacedHole { loop_index: k });
        }
    }
    Ok(())
}

/// Whether `p` is inside the closed loop `l` (crossing number; `p` not on `l`).
fn inside(l: &[DVec2], p: DVec2) -> bool {
    let n = l.len();
    let mut odd = false;
    for i in 0..n {
        let (a, b) = (l[i], l[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                odd = !odd;
            }
        }
    }
    odd
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(h: f64) -> Vec<DVec2> {
        vec![
            DVec2::new(-h, -h),
            DVec2::new(h, -h),
            DVec2::new(h, h),
            DVec2::new(-h, h),
        ]
    }

    #[test]
    fn invalid_profiles_are_errors() {
        let e = |outer: Vec<DVec2>, holes: Vec<Vec<DVec2>>| {
            extrusion(&Profile::new(outer, holes), 1.0, 0.3).err()
        };
        assert_eq!(
            e(vec![], vec![]),
            Some(ProfileError::TooFewPoints { loop_index: 0 })
        );
        assert_eq!(
            e(vec![DVec2::ZERO, DVec2::X, DVec2::X * 2.0], vec![]),
            Some(ProfileError::ZeroArea { loop_index: 0 })
        );
        assert_eq!(
            e(vec![DVec2::ZERO, DVec2::NAN, DVec2::Y], vec![]),
            Some(ProfileError::OutOfRange { loop_index: 0 })
        );
        // A bow tie (lopsided, so that its signed area is not 0).
        let bow = vec![
            DVec2::ZERO,
            DVec2::new(3.0, 1.0),
            DVec2::new(3.0, 0.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!(matches!(
            e(bow, vec![]),
            Some(ProfileError::SelfIntersecting { .. })
        ));
        // A hole outside, a hole crossing the boundary, a hole around the outer loop, nested
        // holes, a touching hole.
        let far: Vec<DVec2> = square(0.1).iter().map(|p| *p + DVec2::X * 5.0).collect();
        assert_eq!(
            e(square(1.0), vec![far]),
            Some(ProfileError::MisplacedHole { loop_index: 1 })
        );
        let crossing: Vec<DVec2> = square(0.5).iter().map(|p| *p + DVec2::X * 0.8).collect();
        assert!(matches!(
            e(square(1.0), vec![crossing]),
            Some(ProfileError::SelfIntersecting { .. })
        ));
        assert_eq!(
            e(square(1.0), vec![square(1.5)]),
            Some(ProfileError::MisplacedHole { loop_index: 1 })
        );
        assert_eq!(
            e(square(1.0), vec![square(0.5), square(0.2)]),
            Some(ProfileError::MisplacedHole { loop_index: 2 })
        );
        let touching = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.5),
            DVec2::new(0.0, 0.5),
        ];
        assert!(matches!(
            e(square(1.0), vec![touching]),
            Some(ProfileError::SelfIntersecting { .. })
        ));
        // A repeated closing point and the orientation do not matter.
        let mut closed = square(1.0);
        closed.push(closed[0]);
        closed.reverse();
        let m = extrusion(&Profile::new(closed, vec![]), 1.0, 0.3).unwrap();
        assert!((m.signed_volume() - 4.0).abs() < 1e-12);
    }
}
