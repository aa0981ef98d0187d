//! Plane polygons: signed areas and segment contacts, shared by the quad mesh's discs
//! and the procedural prisms.

use glam::DVec2;

/// The signed area of a polygon: positive where it is counter-clockwise.
pub(crate) fn signed_area(polygon: &[DVec2]) -> f64 {
    (0..polygon.len())
        .map(|i| polygon[i].perp_dot(polygon[(i + 1) % polygon.len()]))
        .sum::<f64>()
        / 2.0
}

/// Whether the closed segments a–b and p–q share a point.
pub(crate) fn segments_meet(a: DVec2, b: DVec2, p: DVec2, q: DVec2) -> bool {
    let lo = a.min(b).max(p.min(q));
    let hi = a.max(b).min(p.max(q));
    if lo.x > hi.x || lo.y > hi.y {
        return false;
    }
    let side = |o: DVec2, d: DVec2, x: DVec2| (d - o).perp_dot(x - o);
    let (d1, d2) = (side(a, b, p), side(a, b, q));
    let (d3, d4) = (side(p, q, a), side(p, q, b));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Touching or collinear: within the boxes already, so a zero side means contact.
    let on = |o: DVec2, d: DVec2, x: DVec2, s: f64| {
        s == 0.0 && x.cmpge(o.min(d)).all() && x.cmple(o.max(d)).all()
    };
    on(a, b, p, d1) || on(a, b, q, d2) || on(p, q, a, d3) || on(p, q, b, d4)
}
