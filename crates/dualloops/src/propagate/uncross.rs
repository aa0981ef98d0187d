//! Resolving small self crossings of embedded loops on M2 (paper section 5.1.1).
//!
//! In the discrete setting a minimal loop may cross itself locally on M2: two passes of
//! the edge path through a vertex (or along a maximal common run of edges, a *section*)
//! on the same M2 sheet, the second arriving on one side of the first and leaving on the
//! other (sides by the counter-clockwise order of the edges around the section's end
//! vertices, seen from outside). Such a crossing is cut open at the section's first
//! vertex x, where the path passes at positions p < q, and reconnected:
//!
//! * If the two strands' M4 sheets at x differ by 2 (they run along the same line in
//!   opposite directions), the part between the passes is reversed (its sheets + 2) and
//!   reconnected, so that the loop grazes itself instead of crossing: the path stays one
//!   closed lift that follows the covering.
//! * If the M4 sheets agree (a figure eight on M4), reconnecting splits the loop into two
//!   closed lifts, both of which close on M4. The one through position 0 (the start of
//!   the search) is kept; if position 0 is the cut vertex itself, both pass it and the
//!   one with more vertices is kept. The other is dropped.
//!
//! Retraced steps (`… u, v, u …`) that reconnecting leaves behind are removed. A change
//! is only kept if the result is still a valid closed lift (consecutive sheets follow the
//! covering, also across the wrap-around; at least three vertices; no retraced steps) and
//! has strictly fewer self crossings on M2, so the resolution terminates. Crossings that
//! must be decided at a boundary vertex are left alone.
//!
//! This module is independent of [`crate::crossing`], the checker the loop search is
//! tested against.

use crate::covering::Covering;
use crate::mesh::TriMesh;

/// At most this many reconnections per loop (each removes at least one crossing).
const MAX_ROUNDS: usize = 64;

/// A transversal self crossing on M2: the positions of the two passes at the first vertex
/// of their common section (first in the direction of the pass at `i`).
#[derive(Debug, Clone, Copy)]
struct Site {
    i: usize,
    j: usize,
}

/// Reusable buffers of one resolution.
#[derive(Debug, Default)]
struct Scratch {
    passes: Vec<(u32, u32)>,
    vertices: Vec<u32>,
    sheets: Vec<u8>,
}

/// Resolves the transversal self crossings on M2 of the closed lifted edge path
/// (`vertices`, `sheets`) by reconnecting it at them (see the module documentation), and
/// returns by how many its count of self crossings on M2 went down. The path must be a
/// valid closed lift without retraced steps; it stays one. A path without self
/// crossings is left untouched, and nothing is allocated for it beyond a sorted list of
/// its passes.
pub(super) fn resolve_self_crossings(
    mesh: &TriMesh,
    covering: &Covering,
    vertices: &mut Vec<u32>,
    sheets: &mut Vec<u8>,
) -> usize {
    if vertices.len() < 3 || sheets.len() != vertices.len() {
        return 0;
    }
    let mut scratch = Scratch::default();
    let mut sites = Vec::new();
    let initial = scan(
        mesh,
        vertices,
        sheets,
        &mut scratch.passes,
        Some(&mut sites),
    );
    let mut current = initial;
    for _ in 0..MAX_ROUNDS {
        if current == 0 {
            break;
        }
        let mut improved = false;
        for &site in &sites {
            scratch.vertices.clear();
            scratch.vertices.extend_from_slice(vertices);
            scratch.sheets.clear();
            scratch.sheets.extend_from_slice(sheets);
            if !reconnect(site, &mut scratch.vertices, &mut scratch.sheets) {
                continue;
            }
            remove_spikes(&mut scratch.vertices, &mut scratch.sheets);
            if !valid_lift(mesh, covering, &scratch.vertices, &scratch.sheets) {
                continue;
            }
            let count = scan(
                mesh,
                &scratch.vertices,
                &scratch.sheets,
                &mut scratch.passes,
                None,
            );
            if count < current {
                std::mem::swap(vertices, &mut scratch.vertices);
                std::mem::swap(sheets, &mut scratch.sheets);
                improved = true;
                break;
            }
        }
        if !improved {
            break;
        }
        sites.clear();
        current = scan(
            mesh,
            vertices,
            sheets,
            &mut scratch.passes,
            Some(&mut sites),
        );
    }
    initial - current
}

/// Reconnects the path at `site` (see the module documentation); `false` if the strands'
/// sheets there fit neither reconnection.
fn reconnect(site: Site, vertices: &mut Vec<u32>, sheets: &mut Vec<u8>) -> bool {
    let n = vertices.len();
    let (p, q) = (site.i.min(site.j), site.i.max(site.j));
    match (sheets[p] + 4 - sheets[q]) % 4 {
        2 => {
            // Reverse the part strictly between the passes, which does not contain
            // position 0: the start keeps its place, sheet and direction.
            vertices[p + 1..q].reverse();
            sheets[p + 1..q].reverse();
            for s in &mut sheets[p + 1..q] {
                *s = (*s + 2) % 4;
            }
            true
        }
        0 => {
            if p > 0 {
                // Keep …, v[p-1], x = v[q], v[q+1], …: the part through position 0.
                vertices.drain(p..q);
                sheets.drain(p..q);
            } else if q >= n - q {
                vertices.truncate(q);
                sheets.truncate(q);
            } else {
                // v[q..] starts at x = v[0] on the same sheet.
                vertices.drain(..q);
                sheets.drain(..q);
            }
            true
        }
        _ => false,
    }
}

/// Counts the transversal self crossings on M2 of the closed path, each pair of passes
/// once, and lists where they are if `sites` is given.
fn scan(
    mesh: &TriMesh,
    v: &[u32],
    s: &[u8],
    passes: &mut Vec<(u32, u32)>,
    mut sites: Option<&mut Vec<Site>>,
) -> usize {
    let n = v.len();
    let at = |i: usize, d: isize| (i + n).wrapping_add_signed(d) % n;
    let pair = |i: usize, j: usize| i != j && v[i] == v[j];
    passes.clear();
    passes.extend(v.iter().zip(0u32..).map(|(&x, i)| (x, i)));
    passes.sort_unstable();
    let mut count = 0;
    let mut g = 0;
    while g < n {
        let mut e = g + 1;
        while e < n && passes[e].0 == passes[g].0 {
            e += 1;
        }
        for a in g..e {
            for b in g..e {
                let (i, j) = (passes[a].1 as usize, passes[b].1 as usize);
                if i == j || s[i] % 2 != s[j] % 2 {
                    continue;
                }
                // Only from the start of a section.
                if pair(at(i, -1), at(j, -1)) || pair(at(i, -1), at(j, 1)) {
                    continue;
                }
                let d: isize = if pair(at(i, 1), at(j, 1)) {
                    1
                } else if pair(at(i, 1), at(j, -1)) {
                    -1
                } else {
                    0
                };
                let (mut ik, mut jk) = (i, j);
                if d != 0 {
                    let mut budget = n;
                    while budget > 0 && pair(at(ik, 1), at(jk, d)) {
                        (ik, jk) = (at(ik, 1), at(jk, d));
                        budget -= 1;
                    }
                }
                // The same section seen from the other pass starts at the mirrored pair.
                let mirror = if d == -1 { (jk, ik) } else { (j, i) };
                if (i, j) > mirror {
                    continue;
                }
                // The other pass's edges off the section, read in the direction of pass i.
                let back = if d == -1 { 1 } else { -1 };
                let enter = v[at(j, back)];
                let leave = v[at(jk, -back)];
                let sides = (
                    on_left(mesh, v[i], v[at(i, 1)], v[at(i, -1)], enter),
                    on_left(mesh, v[ik], v[at(ik, 1)], v[at(ik, -1)], leave),
                );
                if let (Some(l0), Some(l1)) = sides
                    && l0 != l1
                {
                    count += 1;
                    if let Some(sites) = sites.as_deref_mut() {
                        sites.push(Site { i, j });
                    }
                }
            }
        }
        g = e;
    }
    count
}

/// Whether neighbour `q` of interior vertex `v` lies left of a path through `v` from
/// neighbour `from` to neighbour `to`: strictly between `to` and `from` counter-clockwise.
/// `None` at a boundary vertex (no cyclic order) or for a non-neighbour.
fn on_left(mesh: &TriMesh, v: u32, to: u32, from: u32, q: u32) -> Option<bool> {
    if mesh.is_boundary_vertex(v) {
        return None;
    }
    let (mut pt, mut pf, mut pq, mut degree) = (None, None, None, 0);
    for (k, h) in mesh.outgoing(v).enumerate() {
        let w = mesh.head(h);
        if w == to {
            pt = Some(k);
        }
        if w == from {
            pf = Some(k);
        }
        if w == q {
            pq = Some(k);
        }
        degree = k + 1;
    }
    let (pt, pf, pq) = (pt?, pf?, pq?);
    let ccw = |p: usize| (p + degree - pt) % degree;
    Some(ccw(pq) < ccw(pf))
}

/// Removes retraced steps (`… u, v, u …`) of a closed path, also across the wrap-around.
/// Sheets agree at both ends of a retraced edge of a lift, so it stays consistent.
fn remove_spikes(v: &mut Vec<u32>, s: &mut Vec<u8>) {
    let mut k = 0;
    for i in 0..v.len() {
        if k >= 2 && v[k - 2] == v[i] {
            k -= 1;
            continue;
        }
        v[k] = v[i];
        s[k] = s[i];
        k += 1;
    }
    v.truncate(k);
    s.truncate(k);
    while v.len() > 2 {
        let k = v.len();
        if v[k - 1] == v[1] {
            // …, x, [v0, x, …]: drop the tip v0 and one x.
            v.remove(0);
            s.remove(0);
            v.pop();
            s.pop();
        } else if v[k - 2] == v[0] {
            // …, v0, y, [v0, …]: drop the tip y and the copy of v0.
            v.truncate(k - 2);
            s.truncate(k - 2);
        } else {
            break;
        }
    }
}

/// Whether the closed path is a valid lift: at least three vertices, consecutive ones
/// joined by a half-edge along which the sheets follow the covering (wrap-around
/// included), no branch points and no retraced steps.
fn valid_lift(mesh: &TriMesh, covering: &Covering, v: &[u32], s: &[u8]) -> bool {
    let n = v.len();
    if n < 3 || s.len() != n {
        return false;
    }
    (0..n).all(|i| {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if covering.is_branch_point(a) || v[(i + n - 1) % n] == b {
            return false;
        }
        mesh.halfedge_between(a, b)
            .is_some_and(|h| covering.step(h, s[i]) == s[(i + 1) % n])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spikes_are_removed_across_the_wrap_around() {
        let (mut v, mut s) = (vec![1, 2, 3, 2, 4, 5], vec![0, 1, 2, 1, 3, 0]);
        remove_spikes(&mut v, &mut s);
        assert_eq!((v, s), (vec![1, 2, 4, 5], vec![0, 1, 3, 0]));
        let (mut v, mut s) = (vec![7, 1, 2, 3, 1], vec![0, 1, 2, 3, 1]);
        remove_spikes(&mut v, &mut s);
        assert_eq!((v, s), (vec![1, 2, 3], vec![1, 2, 3]));
        let (mut v, mut s) = (vec![1, 2, 3, 4, 1, 9], vec![0; 6]);
        remove_spikes(&mut v, &mut s);
        assert_eq!(v, vec![1, 2, 3, 4]);
    }

    #[test]
    fn reversal_keeps_the_start_and_shifts_the_middle() {
        let (mut v, mut s) = (vec![0, 1, 5, 2, 3, 5, 4], vec![0, 1, 2, 3, 0, 0, 1]);
        assert!(reconnect(Site { i: 5, j: 2 }, &mut v, &mut s));
        assert_eq!(v, vec![0, 1, 5, 3, 2, 5, 4]);
        assert_eq!(s, vec![0, 1, 2, 2, 1, 0, 1]);
    }

    #[test]
    fn a_figure_eight_keeps_the_part_through_the_start() {
        let (mut v, mut s) = (vec![0, 1, 5, 2, 3, 5, 4], vec![0, 1, 2, 3, 0, 2, 1]);
        assert!(reconnect(Site { i: 2, j: 5 }, &mut v, &mut s));
        assert_eq!((v, s), (vec![0, 1, 5, 4], vec![0, 1, 2, 1]));
    }
}
