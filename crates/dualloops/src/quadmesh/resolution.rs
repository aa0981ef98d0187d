//! How fine the quad mesh is: the segments per arc of every loop (its resolution) for a
//! target edge length, and the edge length at which the mesh has about a given number of
//! quads.

use super::types::QuadMeshOptions;
use crate::primal::Layout;

/// The default target edge length: the one at which `layout`'s quad mesh has about half
/// as many quads as the input surface has triangles (`input_faces`), by
/// [`edge_length_for_quads`] with `options.min_resolution`.
///
/// `input_faces` is the input's count, not that of [`Layout::mesh`], which may be a
/// subdivision of it. (An edge length from the area alone, √(2A / F), misses F / 2 quads
/// by a wide margin either way: a loop has one resolution, from its arcs' mean length,
/// so strips of uneven width get more than their area's share.)
pub fn default_edge_length(layout: &Layout, input_faces: usize, options: &QuadMeshOptions) -> f64 {
    edge_length_for_quads(layout, input_faces / 2, options.min_resolution)
}

/// The edge length at which `layout`'s quad mesh has about `quads` quads, with the
/// resolutions [`quad_mesh`](super::quad_mesh) gives it (and `min_resolution`).
///
/// A patch where loops a and b cross has n_a × n_b quads, so the count follows from the
/// loops' resolutions alone, and those from the arcs' lengths: the search costs no
/// embedding. It bisects on the logarithm of the edge length between one that gives at
/// least `quads` and one that gives at most, and returns whichever of the two ends has
/// the count nearer to `quads` (by ratio). The count is a step function of the edge
/// length, so it is met only approximately, and not at all below the fewest quads the
/// layout can have (every loop at `min_resolution`).
pub fn edge_length_for_quads(layout: &Layout, quads: usize, min_resolution: u32) -> f64 {
    let mean = loop_mean_arc_length(layout);
    let count = |l: f64| {
        quad_count(
            layout,
            &resolution_of_means(layout, &mean, l, min_resolution),
        )
    };
    let target = quads.max(1) as f64;
    // A start from the area: quads of side L cover the patches' area with A / L² quads.
    let area: f64 = layout.patches.iter().map(|p| p.area).sum();
    let start = (area / target).sqrt();
    let longest = mean.iter().copied().fold(0.0, f64::max);
    // No area or no arcs to count by: nothing to search.
    if !(start.is_finite() && start > 0.0) {
        return 1.0;
    }
    if longest <= 0.0 {
        return start;
    }
    let (mut lo, mut hi) = (start, start);
    // Every loop is at its fewest segments once the edge length is twice its arcs'
    // length; no coarser edge length changes the count.
    while count(hi) > target && hi < 2.0 * longest {
        hi *= 2.0;
    }
    // Resolutions stop at 2^20 segments, so a length below the shortest loop's arcs'
    // over 2^20 changes nothing either.
    let shortest = mean.iter().copied().fold(f64::INFINITY, f64::min);
    while count(lo) < target && lo > shortest / f64::from(1u32 << 20) {
        lo /= 2.0;
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if mid <= lo || mid >= hi {
            break;
        }
        if count(mid) >= target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let off = |l: f64| (count(l) / target).ln().abs();
    if off(lo) <= off(hi) { lo } else { hi }
}

/// The quads of a quad mesh of `layout` whose loops have resolutions `n`: n_a × n_b per
/// patch (as a float: at the finest resolutions it would not fit an integer).
fn quad_count(layout: &Layout, n: &[u32]) -> f64 {
    let n_of = |a: u32| f64::from(n[layout.arcs[a as usize].loop_id as usize]);
    layout
        .patches
        .iter()
        .map(|p| n_of(p.arcs[0]) * n_of(p.arcs[1]))
        .sum()
}

/// The mean length of the arcs crossing each loop, on the layout's surface.
fn loop_mean_arc_length(layout: &Layout) -> Vec<f64> {
    let n_loops = layout
        .arcs
        .iter()
        .map(|a| a.loop_id as usize + 1)
        .max()
        .unwrap_or(0);
    let mut length = vec![0.0f64; n_loops];
    let mut arcs = vec![0usize; n_loops];
    for arc in &layout.arcs {
        let len: f64 = arc
            .path
            .windows(2)
            .map(|w| {
                layout
                    .mesh
                    .position(w[0])
                    .distance(layout.mesh.position(w[1]))
            })
            .sum();
        length[arc.loop_id as usize] += len;
        arcs[arc.loop_id as usize] += 1;
    }
    for (l, a) in length.iter_mut().zip(arcs) {
        *l /= a.max(1) as f64;
    }
    length
}

/// The segments per arc of every loop: the mean length of the arcs crossing it over the
/// edge length, rounded, at least `min`; raised where two quad edges would join the same
/// two vertices (to 3 for an arc from a node to itself, to 2 for arcs of one segment
/// between the same two nodes).
pub(super) fn loop_resolution(layout: &Layout, edge_length: f64, min: u32) -> Vec<u32> {
    resolution_of_means(layout, &loop_mean_arc_length(layout), edge_length, min)
}

/// [`loop_resolution`] from the loops' mean arc lengths.
fn resolution_of_means(layout: &Layout, mean: &[f64], edge_length: f64, min: u32) -> Vec<u32> {
    let mut n: Vec<u32> = mean
        .iter()
        .map(|&mean| {
            ((mean / edge_length).round().min(f64::from(1u32 << 20)) as u32).max(min.max(1))
        })
        .collect();
    // An arc from a node back to itself needs 3 segments (with 2, its two edges would
    // join the same two vertices); arcs of 1 segment between the same two nodes would be
    // one edge twice, so they get 2.
    for arc in &layout.arcs {
        if arc.nodes[0] == arc.nodes[1] {
            let l = arc.loop_id as usize;
            n[l] = n[l].max(3);
        }
    }
    loop {
        let mut seen = std::collections::HashMap::new();
        let mut raise = Vec::new();
        for (a, arc) in layout.arcs.iter().enumerate() {
            if n[arc.loop_id as usize] != 1 {
                continue;
            }
            let [x, y] = arc.nodes;
            if let Some(b) = seen.insert((x.min(y), x.max(y)), a) {
                raise.push(arc.loop_id);
                raise.push(layout.arcs[b].loop_id);
            }
        }
        if raise.is_empty() {
            return n;
        }
        for l in raise {
            n[l as usize] = 2;
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::super::quad_mesh;
    use super::*;
    use crate::quadmesh::QuadMeshOptions;

    /// The quads of `layout`'s mesh at edge length `l`, counted the slow way: the
    /// resolutions from scratch at every call.
    fn quads_at(layout: &Layout, l: f64) -> f64 {
        quad_count(layout, &loop_resolution(layout, l, 1))
    }

    /// The bisection finds an edge length whose count is as near the target as any on a
    /// dense scan of edge lengths over six decades, and the quad mesh made at it has
    /// that count.
    #[test]
    fn edge_length_for_quads_is_as_good_as_a_scan() {
        use crate::field::{FieldOptions, cross_field};
        use crate::mesh::shapes;
        use crate::pipeline::{PipelineOptions, loops_and_layout};
        let meshes = [
            shapes::rounded_box(DVec3::new(1.0, 1.5, 2.0), 0.25, 8),
            shapes::torus(1.0, 0.4, 48, 16),
            shapes::demo(),
        ];
        let bare = QuadMeshOptions::unrelaxed();
        for mesh in meshes {
            let field = cross_field(&mesh, &FieldOptions::default()).unwrap();
            let run = loops_and_layout(field, &PipelineOptions::default(), |_| {}).unwrap();
            let layout = &run.layout;
            let scale = (mesh.area() / 1000.0).sqrt();
            let scan: Vec<f64> = (0..=3000)
                .map(|k| {
                    quads_at(
                        layout,
                        scale * 10f64.powf(-3.0 + 6.0 * f64::from(k) / 3000.0),
                    )
                })
                .collect();
            for target in [0, 1, 7, 60, 500, 3000, 40_000] {
                let l = edge_length_for_quads(layout, target, 1);
                assert!(l.is_finite() && l > 0.0, "{target}: {l}");
                let t = target.max(1) as f64;
                let off = |count: f64| (count / t).ln().abs();
                let found = off(quads_at(layout, l));
                let best = scan.iter().map(|&c| off(c)).fold(f64::INFINITY, f64::min);
                assert!(
                    found <= best + 1e-12,
                    "target {target}: {} quads at {l}, a scan finds {best}",
                    quads_at(layout, l)
                );
            }
            let l = default_edge_length(layout, mesh.n_faces(), &bare);
            let quads = quad_mesh(layout, l, &bare).unwrap();
            assert_eq!(quads.quads.len() as f64, quads_at(layout, l));
            let half = mesh.n_faces() as f64 / 2.0;
            let got = quads.quads.len() as f64;
            assert!(
                (got / half - 1.0).abs() < 0.15,
                "{got} quads for {} triangles",
                mesh.n_faces()
            );
        }
    }
}
