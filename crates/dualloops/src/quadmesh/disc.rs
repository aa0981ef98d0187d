//! Untangling through a disc: a region of quads that the other untanglings leave folded
//! is embedded afresh, by two maps onto one circle.
//!
//! The region must be a disc of quads whose boundary, in a chart of the surface under it
//! ([`RegionChart`]), is a simple polygon P, and hold no vertex on a feature line. Then
//! - the quads are mapped onto the unit circle by Tutte's embedding (each inner vertex at
//!   the mean of its neighbours, the boundary on the circle by P's arc length): every
//!   quad is convex there (Tutte 1963);
//! - P's inside, triangulated (a constrained Delaunay triangulation of P refined to
//!   about [`TRIANGLES_PER_QUAD`] triangles per quad, no angle below [`ANGLE`]), is
//!   mapped onto the same circle with P's vertices where the quads' boundary went, by
//!   the harmonic map whose cotangent weights are kept positive: a convex combination
//!   map onto a convex polygon, so a bijection (Floater 2003);
//! - each inner quad vertex goes to the point of P whose image is its point on the
//!   circle, and from the chart onto the surface.
//!
//! No quad is folded on the circle, whatever tangle the region was in; in the chart,
//! only as far as the composed map is close to affine over each quad. It is not where
//! the quads' structure is far from the surface's shape (the quads of a long sliver
//! patch, square on the circle, are squeezed 40:1 in the chart), and there some corners
//! fold again. So the composed embedding is a new start: where corners are still
//! inverted, the variational untangling in the chart (module `foldover`) goes on from
//! it, and the result is kept only if it has fewer inverted corners by the true measure
//! ([`QuadMesh::jacobians`]) than the region had, or as many and a better worst one.
//!
//! Only regions still inverted after the local steps get here, and the counts it leaves
//! are sensitive to rounding (another point location gives others with the same maps).
//! What it cannot open lies in regions round thin parts, where the surface under the
//! region is no disc (no chart), and in regions whose composed map folds corners that
//! the untangling from it cannot open.

use std::collections::{BTreeMap, HashSet};

use super::chart::RegionChart;
use super::foldover::untangle_region_in_chart;
use super::geometry::Stars;
use super::patch::{TriangleGrid, laplace_uv};
use super::quality::{better, inverted_among};
use super::region::around_inverted;
use super::slide::Slides;
use super::types::QuadMesh;
use crate::mesh::{NONE, TriMesh};
use crate::polygon::{segments_meet, signed_area};
use glam::{DVec2, DVec3};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

/// How many rings of quads around the inverted corners make a region, tried in turn.
const DEPTHS: [usize; 3] = [8, 16, 4];

/// The least angle (in degrees) of the triangles inside P, where P's edges allow.
const ANGLE: f64 = 25.0;

/// How many triangles of P's triangulation there are per quad of the region, about.
const TRIANGLES_PER_QUAD: f64 = 8.0;

/// The least weight of an edge in the triangles' map (cotangent weights are negative
/// across edges whose opposite angles add up to more than 180°).
const MIN_WEIGHT: f64 = 1e-3;

/// Embeds afresh each region of quads around inverted corners ([`DEPTHS`] rings) that is
/// a disc with a simple boundary in a chart, through the circle (module comment); keeps
/// each where that is better. Returns whether any was kept.
pub(super) fn untangle_through_discs(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    stars: &Stars,
    rounds: u32,
) -> bool {
    around_inverted(
        quad,
        surface,
        stars,
        &DEPTHS,
        |_| true,
        |quad, _, elements| through_disc(quad, surface, slides, elements, rounds).unwrap_or(false),
    )
}

/// [`untangle_through_discs`] for the region of quads `elements`: whether its new
/// embedding was kept; None where the region is no disc, a vertex inside it is on a
/// feature line, its boundary is not simple in the chart, or a step fails.
fn through_disc(
    quad: &mut QuadMesh,
    surface: &TriMesh,
    slides: &Slides,
    elements: &[u32],
    rounds: u32,
) -> Option<bool> {
    let region = RegionChart::new(quad, surface, elements)?;
    let n = region.vertices.len();
    let quads: Vec<[u32; 4]> = elements
        .iter()
        .map(|&k| quad.quads[k as usize].map(|v| region.local[&v]))
        .collect();
    let cycle = boundary_cycle(&quads, n)?;
    let mut on_boundary = vec![false; n];
    for &l in &cycle {
        on_boundary[l as usize] = true;
    }
    // Every inner vertex moves: one held on a feature line would void the guarantee.
    if (0..n).any(|l| !on_boundary[l] && slides.freedom(region.vertices[l] as usize) != 2) {
        return None;
    }
    let polygon: Vec<DVec2> = cycle.iter().map(|&l| region.uv[l as usize]).collect();
    let area = signed_area(&polygon);
    if area <= 0.0 || !is_simple(&polygon) {
        return None;
    }
    // The boundary on the unit circle by arc length.
    let lengths: Vec<f64> = (0..polygon.len())
        .map(|i| polygon[i].distance(polygon[(i + 1) % polygon.len()]))
        .collect();
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    let mut circle = Vec::with_capacity(polygon.len());
    let mut run = 0.0;
    for &len in &lengths {
        let angle = std::f64::consts::TAU * run / total;
        circle.push(DVec2::new(angle.cos(), angle.sin()));
        run += len;
    }
    let max_area = area / (TRIANGLES_PER_QUAD * quads.len() as f64);
    let inside = Inside::new(&polygon, max_area, 40 * quads.len())?;
    let disc_points = inside.onto(&circle)?;
    // The quads' Tutte embedding.
    let mut interior = vec![NONE; n];
    let mut n_interior = 0;
    for l in 0..n {
        if !on_boundary[l] {
            interior[l] = n_interior;
            n_interior += 1;
        }
    }
    let mut fixed = vec![DVec2::ZERO; n];
    for (i, &l) in cycle.iter().enumerate() {
        fixed[l as usize] = circle[i];
    }
    let edges = quads
        .iter()
        .flat_map(|q| (0..4).map(move |i| (q[i], q[(i + 1) % 4], 0.5)));
    let on_circle = laplace_uv(edges, &fixed, &interior, n_interior as usize).ok()?;
    // The disc in the unit square, where the grid finds triangles (barycentric
    // coordinates do not change).
    let square: Vec<DVec2> = disc_points.iter().map(|&p| 0.5 * (p + 1.0)).collect();
    let grid = TriangleGrid::new(&inside.triangles, &square);
    let locate = |q: DVec2| {
        let q = 0.5 * (q + 1.0);
        let (least, t, b) = match grid.nearest(&inside.triangles, &square, q, false) {
            Some(found) if found.0 >= -1e-9 => found,
            _ => grid.nearest(&inside.triangles, &square, q, true)?,
        };
        (least >= -1e-9).then_some((t as usize, b))
    };
    let inverse = region.chart.inverse(surface);
    let mut placed = Vec::with_capacity(n_interior as usize);
    for l in 0..n {
        if on_boundary[l] {
            continue;
        }
        let (t, b) = locate(on_circle[interior[l] as usize])?;
        let uv: DVec2 = (0..3)
            .map(|i| b[i] * inside.points[inside.triangles[t][i] as usize])
            .sum();
        placed.push((region.vertices[l], inverse.locate_within(uv)?));
    }
    let count =
        |quad: &QuadMesh| inverted_among(quad, surface, elements.iter().map(|&k| k as usize));
    let before = count(quad);
    let saved: Vec<(DVec3, u32)> = placed
        .iter()
        .map(|&(v, _)| (quad.positions[v as usize], quad.anchors[v as usize]))
        .collect();
    for &(v, (p, f)) in &placed {
        quad.positions[v as usize] = p;
        quad.anchors[v as usize] = f;
    }
    let composed = count(quad);
    if composed.0 > 0 {
        let mut movable = vec![false; quad.positions.len()];
        for &(v, _) in &placed {
            movable[v as usize] = true;
        }
        untangle_region_in_chart(quad, surface, &movable, elements, rounds);
    }
    if better(count(quad), before) {
        return Some(true);
    }
    for (&(v, _), &(p, f)) in placed.iter().zip(&saved) {
        quad.positions[v as usize] = p;
        quad.anchors[v as usize] = f;
    }
    Some(false)
}

/// The boundary of a disc of `quads` (on local vertices `0..n`, each counter-clockwise)
/// as one cycle of vertices, counter-clockwise about the disc, starting at its least
/// vertex; None where the quads are no disc or its boundary passes a vertex twice.
fn boundary_cycle(quads: &[[u32; 4]], n: usize) -> Option<Vec<u32>> {
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for q in quads {
        for i in 0..4 {
            if !directed.insert((q[i], q[(i + 1) % 4])) {
                return None; // an edge twice in one direction: not a manifold
            }
        }
    }
    let mut next = vec![NONE; n];
    let mut n_boundary = 0;
    for &(a, b) in &directed {
        if !directed.contains(&(b, a)) {
            if next[a as usize] != NONE {
                return None; // pinched
            }
            next[a as usize] = b;
            n_boundary += 1;
        }
    }
    let n_edges = (directed.len() + n_boundary) / 2;
    if n_boundary < 3 || n + quads.len() != n_edges + 1 {
        return None;
    }
    let start = (0..n as u32).find(|&l| next[l as usize] != NONE)?;
    let mut cycle = vec![start];
    loop {
        let l = next[*cycle.last()? as usize];
        if l == start {
            break;
        }
        if l == NONE || cycle.len() >= n_boundary {
            return None;
        }
        cycle.push(l);
    }
    (cycle.len() == n_boundary).then_some(cycle)
}

/// Whether a closed polygon is simple: no two of its edges meet but neighbours at their
/// shared vertex, and no neighbours fold back onto each other.
fn is_simple(polygon: &[DVec2]) -> bool {
    let m = polygon.len();
    if m < 3 {
        return false;
    }
    let edge = |i: usize| (polygon[i], polygon[(i + 1) % m]);
    for i in 0..m {
        let (a, b) = edge(i);
        let (_, c) = edge((i + 1) % m);
        let (u, v) = (b - a, c - b);
        if u.perp_dot(v) == 0.0 && u.dot(v) <= 0.0 {
            return false;
        }
        for j in i + 2..m {
            if i == 0 && j == m - 1 {
                continue;
            }
            let (p, q) = edge(j);
            if segments_meet(a, b, p, q) {
                return false;
            }
        }
    }
    true
}

/// The inside of a simple counter-clockwise polygon, triangulated: its vertices first
/// (in order), then the points the refinement added, inside it or on its edges.
struct Inside {
    points: Vec<DVec2>,
    triangles: Vec<[u32; 3]>,
    /// How many of the points are the polygon's.
    n_polygon: usize,
    /// Per point added on the polygon's boundary: the polygon edge it lies on (from
    /// vertex i to i + 1) and where along it, from 0 to 1.
    on_edge: Vec<Option<(usize, f64)>>,
}

impl Inside {
    /// The constrained Delaunay triangulation of `polygon`'s inside, refined (no angle
    /// below [`ANGLE`], no triangle larger than `max_area`, at most `max_points` points
    /// added; the polygon's edges may be split). None where two of its vertices
    /// coincide or its edges cross.
    fn new(polygon: &[DVec2], max_area: f64, max_points: usize) -> Option<Inside> {
        let m = polygon.len();
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        let mut handles = Vec::with_capacity(m);
        for p in polygon {
            let h = cdt.insert(Point2::new(p.x, p.y)).ok()?;
            if cdt.num_vertices() != handles.len() + 1 {
                return None; // two vertices at one place
            }
            handles.push(h);
        }
        for i in 0..m {
            let (a, b) = (handles[i], handles[(i + 1) % m]);
            if !cdt.can_add_constraint(a, b) {
                return None;
            }
            cdt.add_constraint(a, b);
        }
        let refined = cdt.refine(
            RefinementParameters::<f64>::new()
                .exclude_outer_faces(true)
                .with_angle_limit(AngleLimit::from_deg(ANGLE))
                .with_max_allowed_area(max_area)
                .with_max_additional_vertices(max_points),
        );
        let outer: HashSet<_> = refined.excluded_faces.into_iter().collect();
        let points: Vec<DVec2> = cdt
            .vertices()
            .map(|v| DVec2::new(v.position().x, v.position().y))
            .collect();
        if points[..m] != *polygon {
            return None;
        }
        let triangles: Vec<[u32; 3]> = cdt
            .inner_faces()
            .filter(|f| !outer.contains(&f.fix()))
            .map(|f| f.vertices().map(|v| v.fix().index() as u32))
            .collect();
        // The points the refinement put on the polygon's edges: those of the edges that
        // bound one triangle only.
        let mut sides: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for t in &triangles {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                *sides.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let mut on_edge = vec![None; points.len()];
        for (&(a, b), &count) in &sides {
            if count != 1 {
                continue;
            }
            for x in [a, b] {
                if x as usize >= m && on_edge[x as usize].is_none() {
                    on_edge[x as usize] = Some(nearest_edge(polygon, points[x as usize]));
                }
            }
        }
        Some(Inside {
            points,
            triangles,
            n_polygon: m,
            on_edge,
        })
    }

    /// Every point's place on the unit circle's disc: Tutte's embedding, the polygon's
    /// vertices at `circle`.
    fn onto(&self, circle: &[DVec2]) -> Option<Vec<DVec2>> {
        let m = self.n_polygon;
        let n = self.points.len();
        let mut uv = vec![DVec2::ZERO; n];
        uv[..m].copy_from_slice(circle);
        // The points on the polygon's edges go to the chords between its vertices'
        // places, so the disc is the same convex polygon as the quads'.
        let mut interior = vec![NONE; n];
        let mut n_interior = 0u32;
        for i in m..n {
            match self.on_edge[i] {
                Some((e, t)) => uv[i] = circle[e].lerp(circle[(e + 1) % m], t),
                None => {
                    interior[i] = n_interior;
                    n_interior += 1;
                }
            }
        }
        if n_interior > 0 {
            // Cotangent weights (the harmonic map, which the refined triangles resolve),
            // kept positive so that the map stays a convex combination one.
            let mut weights: BTreeMap<(u32, u32), f64> = BTreeMap::new();
            for t in &self.triangles {
                for i in 0..3 {
                    let (a, b, c) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
                    let (u, v) = (
                        self.points[b as usize] - self.points[a as usize],
                        self.points[c as usize] - self.points[a as usize],
                    );
                    let cross = u.perp_dot(v).abs();
                    let w = if cross > 0.0 {
                        0.5 * u.dot(v) / cross
                    } else {
                        0.0
                    };
                    *weights.entry((b.min(c), b.max(c))).or_default() += w;
                }
            }
            let edges = weights
                .into_iter()
                .map(|((a, b), w)| (a, b, w.max(MIN_WEIGHT)));
            let inner = laplace_uv(edges, &uv, &interior, n_interior as usize).ok()?;
            for i in m..n {
                if interior[i] != NONE {
                    uv[i] = inner[interior[i] as usize];
                }
            }
        }
        Some(uv)
    }
}

/// The edge of `polygon` nearest to point `x` (from vertex i to i + 1), and where along
/// it the nearest point is, from 0 to 1.
fn nearest_edge(polygon: &[DVec2], x: DVec2) -> (usize, f64) {
    let m = polygon.len();
    let mut best = (f64::INFINITY, 0, 0.0);
    for i in 0..m {
        let (a, b) = (polygon[i], polygon[(i + 1) % m]);
        let d = b - a;
        let t = ((x - a).dot(d) / d.length_squared().max(1e-300)).clamp(0.0, 1.0);
        let dist = x.distance(a + t * d);
        if dist < best.0 {
            best = (dist, i, t);
        }
    }
    (best.1, best.2)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{assert_kept_and_on_surface, inverted, twisted_grid};
    use super::*;
    use crate::test_rng::Lcg;

    /// A seeded star-shaped polygon of `m` vertices round the origin, counter-clockwise,
    /// stretched by `aspect` along y: simple by construction.
    fn star(m: usize, aspect: f64, rng: &mut Lcg) -> Vec<DVec2> {
        let mut next = || rng.unit();
        (0..m)
            .map(|i| {
                let angle = std::f64::consts::TAU * (i as f64 + 0.8 * next()) / m as f64;
                let r = 0.3 + 0.7 * next();
                DVec2::new(r * angle.cos(), aspect * r * angle.sin())
            })
            .collect()
    }

    /// On seeded star polygons (round and long thin ones), the refined triangulation
    /// covers the polygon exactly (its triangles' areas add up to the polygon's, none
    /// degenerate), the points it adds on the boundary lie on the polygon's edges, and
    /// the map onto the circle folds no triangle (all keep one orientation) and keeps
    /// every point in the disc.
    #[test]
    fn the_polygon_map_onto_the_circle_is_one_to_one() {
        let mut rng = Lcg(7);
        for case in 0..24 {
            let aspect = [1.0, 0.2, 0.05][case % 3];
            let polygon = star(12 + 3 * case, aspect, &mut rng);
            assert!(is_simple(&polygon) && signed_area(&polygon) > 0.0);
            let area = signed_area(&polygon);
            let inside = Inside::new(&polygon, area / 300.0, 20_000).expect("triangulated");
            let tri_area = |t: &[u32; 3], p: &[DVec2]| {
                let [a, b, c] = t.map(|i| p[i as usize]);
                (b - a).perp_dot(c - a) / 2.0
            };
            let total: f64 = inside
                .triangles
                .iter()
                .map(|t| tri_area(t, &inside.points).abs())
                .sum();
            assert!(
                (total - area).abs() < 1e-9 * area,
                "case {case}: {total} vs {area}"
            );
            assert!(inside.triangles.len() >= 300, "case {case}: refined");
            for (i, e) in inside.on_edge.iter().enumerate() {
                if let Some((k, t)) = *e {
                    let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
                    assert!(inside.points[i].distance(a.lerp(b, t)) < 1e-9 * (b - a).length());
                }
            }
            let m = polygon.len();
            let circle: Vec<DVec2> = (0..m)
                .map(|i| {
                    let angle = std::f64::consts::TAU * i as f64 / m as f64;
                    DVec2::new(angle.cos(), angle.sin())
                })
                .collect();
            let disc = inside.onto(&circle).expect("mapped");
            let sign = |t: &[u32; 3]| tri_area(t, &inside.points).signum();
            for t in &inside.triangles {
                let mapped = tri_area(t, &disc);
                assert!(mapped * sign(t) > 0.0, "case {case}: a triangle folds");
            }
            assert!(disc.iter().all(|p| p.length() <= 1.0 + 1e-12));
        }
    }

    /// Polygons that touch or cross themselves are not simple; the boundary of a grid
    /// of quads is one counter-clockwise cycle, and a grid with a hole has none.
    #[test]
    fn simple_polygons_and_boundary_cycles() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        let bowtie = [p(0.0, 0.0), p(1.0, 1.0), p(1.0, 0.0), p(0.0, 1.0)];
        assert!(!is_simple(&bowtie));
        let square = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
        assert!(is_simple(&square));
        // A vertex on another edge.
        let touching = [
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 2.0),
            p(1.0, 0.0),
            p(0.0, 2.0),
        ];
        assert!(!is_simple(&touching));
        // A spike folding back on its own edge.
        let spike = [p(0.0, 0.0), p(2.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)];
        assert!(!is_simple(&spike));
        let n = 4u32;
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let grid: Vec<[u32; 4]> = (0..n)
            .flat_map(|j| {
                (0..n).map(move |i| [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)])
            })
            .collect();
        let nv = ((n + 1) * (n + 1)) as usize;
        let cycle = boundary_cycle(&grid, nv).expect("a disc");
        assert_eq!(cycle.len(), 4 * n as usize);
        assert_eq!(cycle[0], 0);
        let planar: Vec<DVec2> = cycle
            .iter()
            .map(|&v| p(f64::from(v % (n + 1)), f64::from(v / (n + 1))))
            .collect();
        assert!(signed_area(&planar) > 0.0);
        let holed: Vec<[u32; 4]> = grid.iter().copied().filter(|q| q[0] != at(1, 1)).collect();
        assert!(boundary_cycle(&holed, nv).is_none());
    }

    /// The twisted grid on flat and bent squares: the embedding through the disc alone
    /// (no rounds of the variational untangling after it) leaves no corner inverted,
    /// does not move the rim, and leaves every vertex on the surface; again, the same
    /// bits.
    #[test]
    fn untangles_a_twisted_grid_through_the_disc() {
        for bend in [0.0, 0.15] {
            let (surface, mut quad, slides, rim) = twisted_grid(bend);
            assert!(inverted(&quad, &surface) >= 8, "bend {bend}");
            let before = quad.positions.clone();
            let stars = Stars::new(&quad);
            let mut again = quad.clone();
            assert!(untangle_through_discs(
                &mut quad, &surface, &slides, &stars, 0
            ));
            assert_eq!(inverted(&quad, &surface), 0, "bend {bend}");
            assert_kept_and_on_surface(&quad, &surface, &rim, &before);
            untangle_through_discs(&mut again, &surface, &slides, &stars, 0);
            assert_eq!(again.positions, quad.positions);
        }
    }
}
