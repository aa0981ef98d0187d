//! Tests of the crossing checker: exact cases on a torus and hand-built grids, and
//! seeded random cases against oracles that share no logic with it (planar
//! point-in-polygon parity, segment intersections of a translated copy, Whitney's
//! turning-number parity for self crossings, intersection numbers of homology classes
//! on the torus, evenness on spheres).

use crate::common::Rng;

use std::collections::VecDeque;
use std::f64::consts::TAU;

use dualloops::crossing::{
    CrossingError, Crossings, PathId, PathRef, count_crossings, count_self_crossings,
};
use dualloops::mesh::shapes::{icosphere, sharp_box, torus};
use dualloops::{DVec3, TriMesh};

// ------------------------------------------------------------------ helpers

/// A planar `w` × `h` vertex grid at integer coordinates, vertex `y * w + x`, each cell
/// split along a diagonal chosen by `rng` (or always the same one without it).
fn grid(w: u32, h: u32, mut rng: Option<&mut Rng>) -> TriMesh {
    let mut positions = Vec::new();
    for y in 0..h {
        for x in 0..w {
            positions.push(DVec3::new(x as f64, y as f64, 0.0));
        }
    }
    let at = |x: u32, y: u32| y * w + x;
    let mut triangles = Vec::new();
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1));
            let flip = rng.as_deref_mut().is_some_and(|r| r.below(2) == 1);
            if flip {
                triangles.extend([[a, b, d], [b, c, d]]);
            } else {
                triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
    }
    TriMesh::new(positions, triangles).expect("a grid is a valid mesh")
}

fn xy(mesh: &TriMesh, v: u32) -> (f64, f64) {
    let p = mesh.position(v);
    (p.x, p.y)
}

/// Vertex of a `w`-wide grid.
fn g(w: u32, x: u32, y: u32) -> u32 {
    y * w + x
}

fn count(mesh: &TriMesh, a: PathRef, b: PathRef) -> Crossings {
    count_crossings(mesh, a, b).expect("valid paths")
}

fn on_m(mesh: &TriMesh, a: PathRef, b: PathRef) -> usize {
    count(mesh, a, b).on_m
}

fn self_on_m(mesh: &TriMesh, a: PathRef) -> usize {
    count_self_crossings(mesh, a).expect("valid path").on_m
}

fn reversed(v: &[u32]) -> Vec<u32> {
    v.iter().rev().copied().collect()
}

fn rotated(v: &[u32], k: usize) -> Vec<u32> {
    let k = k % v.len();
    v[k..].iter().chain(&v[..k]).copied().collect()
}

/// A random walk of `len` steps from `start` that never turns straight back and stays
/// on vertices `allowed` accepts; stops early where it cannot go on. `bias` scores each
/// candidate step (higher is likelier to be taken).
fn walk(
    mesh: &TriMesh,
    rng: &mut Rng,
    allowed: &dyn Fn(u32) -> bool,
    bias: &dyn Fn(u32, u32) -> f64,
    start: Vec<u32>,
    len: usize,
) -> Vec<u32> {
    let mut path = start;
    for _ in 0..len {
        let cur = path[path.len() - 1];
        let prev = (path.len() >= 2).then(|| path[path.len() - 2]);
        let options: Vec<u32> = mesh
            .one_ring(cur)
            .filter(|&w| allowed(w) && Some(w) != prev)
            .collect();
        if options.is_empty() {
            break;
        }
        let best = options
            .iter()
            .copied()
            .max_by(|&p, &q| {
                let sp = rng.unit() + bias(cur, p);
                let sq = rng.unit() + bias(cur, q);
                sp.total_cmp(&sq)
            })
            .unwrap();
        path.push(best);
    }
    path
}

/// A shortest path from `from` to `to` over allowed vertices (both ends included).
fn bfs(mesh: &TriMesh, allowed: &dyn Fn(u32) -> bool, from: u32, to: u32) -> Option<Vec<u32>> {
    let mut parent = vec![u32::MAX; mesh.n_vertices()];
    parent[from as usize] = from;
    let mut queue = VecDeque::from([from]);
    while let Some(v) = queue.pop_front() {
        if v == to {
            let mut path = vec![to];
            let mut cur = to;
            while cur != from {
                cur = parent[cur as usize];
                path.push(cur);
            }
            path.reverse();
            return Some(path);
        }
        for w in mesh.one_ring(v) {
            if allowed(w) && parent[w as usize] == u32::MAX {
                parent[w as usize] = v;
                queue.push_back(w);
            }
        }
    }
    None
}

/// Removes back-turns (`… u, v, u …` becomes `… u …`) from a cyclic vertex sequence
/// until there are none; the result is empty if nothing is left of it.
fn reduce_cyclic(mut v: Vec<u32>) -> Vec<u32> {
    loop {
        let n = v.len();
        if n < 3 {
            return Vec::new();
        }
        let Some(i) = (0..n).find(|&i| v[(i + n - 1) % n] == v[(i + 1) % n]) else {
            return v;
        };
        // Drop v[i] and the repeated v[i + 1]; remove the higher position first.
        let (p, q) = (i, (i + 1) % n);
        v.remove(p.max(q));
        v.remove(p.min(q));
    }
}

/// A random loop (no back-turns) over allowed vertices: a biased walk closed by a
/// shortest path, optionally starting with a run of `along` (forwards or backwards) so
/// that loops often share edges.
fn random_loop(
    mesh: &TriMesh,
    rng: &mut Rng,
    allowed: &dyn Fn(u32) -> bool,
    bias: &dyn Fn(u32, u32) -> f64,
    along: Option<&[u32]>,
    max_len: usize,
) -> Vec<u32> {
    loop {
        let start = match along {
            Some(other) if rng.below(3) > 0 => {
                let run = 2 + rng.below(other.len().min(8));
                let k = rng.below(other.len());
                let mut r = rotated(other, k);
                if rng.below(2) == 1 {
                    r = reversed(&r);
                }
                r.truncate(run);
                r
            }
            _ => {
                let candidates: Vec<u32> = (0..mesh.n_vertices() as u32)
                    .filter(|&v| allowed(v))
                    .collect();
                vec![candidates[rng.below(candidates.len())]]
            }
        };
        let len = 1 + rng.below(max_len);
        let path = walk(mesh, rng, allowed, bias, start, len);
        let (first, last) = (path[0], path[path.len() - 1]);
        let Some(back) = bfs(mesh, allowed, last, first) else {
            continue;
        };
        let mut cyc = path;
        if back.len() >= 2 {
            cyc.extend(&back[1..back.len() - 1]);
        } else {
            // The walk came back to its start by itself.
            cyc.pop();
        }
        let cyc = reduce_cyclic(cyc);
        if cyc.len() >= 3 {
            return cyc;
        }
    }
}

/// A random open path (no back-turns) over allowed vertices from one of `ends0` to one
/// of `ends1`: random detours joined by shortest paths, through a run of `along`
/// (forwards or backwards) or a random walk in the middle.
fn random_open(
    mesh: &TriMesh,
    rng: &mut Rng,
    allowed: &dyn Fn(u32) -> bool,
    along: &[u32],
    (ends0, ends1): (&[u32], &[u32]),
    max_len: usize,
) -> Vec<u32> {
    let ends = ends0;
    let zero = |_: u32, _: u32| 0.0;
    loop {
        let (p0, p1) = (ends0[rng.below(ends0.len())], ends1[rng.below(ends1.len())]);
        let mid = if rng.below(3) > 0 {
            let mut r = rotated(along, rng.below(along.len()));
            if rng.below(2) == 1 {
                r = reversed(&r);
            }
            r.truncate(2 + rng.below(along.len().min(8)));
            r
        } else {
            let start = ends[rng.below(ends.len())];
            let len = rng.below(max_len);
            walk(mesh, rng, allowed, &zero, vec![start], len)
        };
        let l1 = rng.below(max_len / 2 + 1);
        let mut path = walk(mesh, rng, allowed, &zero, vec![p0], l1);
        let Some(to_mid) = bfs(mesh, allowed, path[path.len() - 1], mid[0]) else {
            continue;
        };
        path.extend(&to_mid[1..]);
        path.extend(&mid[1..]);
        let l2 = rng.below(max_len / 2 + 1);
        let mut path = walk(mesh, rng, allowed, &zero, path, l2);
        let Some(to_end) = bfs(mesh, allowed, path[path.len() - 1], p1) else {
            continue;
        };
        path.extend(&to_end[1..]);
        // Remove back-turns; dropping v[i] and v[i + 1] keeps the end vertices, since
        // v[i + 1] repeats v[i − 1].
        while let Some(i) = (1..path.len().saturating_sub(1)).find(|&i| path[i - 1] == path[i + 1])
        {
            path.drain(i..i + 2);
        }
        if path.len() >= 2 {
            return path;
        }
    }
}

/// Even-odd point-in-polygon by a ray towards +x (half-open rule at vertices).
fn inside(mesh: &TriMesh, p: (f64, f64), lp: &[u32]) -> bool {
    let mut odd = false;
    for k in 0..lp.len() {
        let (u, w) = (xy(mesh, lp[k]), xy(mesh, lp[(k + 1) % lp.len()]));
        if (u.1 > p.1) != (w.1 > p.1) {
            let x = u.0 + (p.1 - u.1) * (w.0 - u.0) / (w.1 - u.1);
            if x > p.0 {
                odd = !odd;
            }
        }
    }
    odd
}

fn segments(mesh: &TriMesh, v: &[u32], closed: bool, shift: (f64, f64)) -> Vec<[(f64, f64); 2]> {
    let n_edges = if closed { v.len() } else { v.len() - 1 };
    (0..n_edges)
        .map(|k| {
            let (p, q) = (xy(mesh, v[k]), xy(mesh, v[(k + 1) % v.len()]));
            [
                (p.0 + shift.0, p.1 + shift.1),
                (q.0 + shift.0, q.1 + shift.1),
            ]
        })
        .collect()
}

fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    let o = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    assert!(o.abs() > 1e-12, "the translation is not generic");
    o
}

/// The number of intersection points between planar path `a` and a copy of `b` moved
/// by a tiny generic vector: the crossings of one particular perturbation.
fn translated_intersections(mesh: &TriMesh, a: &[u32], ac: bool, b: &[u32], bc: bool) -> usize {
    let delta = (1e-3 * 2f64.sqrt() / 1.7, 1e-3 * 3f64.sqrt() / 2.9);
    let sa = segments(mesh, a, ac, (0.0, 0.0));
    let sb = segments(mesh, b, bc, delta);
    let mut n = 0;
    for [p, q] in &sa {
        for [r, s] in &sb {
            let straddle_b = orient(*p, *q, *r) * orient(*p, *q, *s) < 0.0;
            let straddle_a = orient(*r, *s, *p) * orient(*r, *s, *q) < 0.0;
            n += usize::from(straddle_a && straddle_b);
        }
    }
    n
}

/// The turning number of a closed planar polygon without back-turns.
fn turning_number(mesh: &TriMesh, lp: &[u32]) -> i64 {
    let n = lp.len();
    let e = |k: usize| {
        let (p, q) = (xy(mesh, lp[k % n]), xy(mesh, lp[(k + 1) % n]));
        (q.0 - p.0, q.1 - p.1)
    };
    let total: f64 = (0..n)
        .map(|k| {
            let (u, w) = (e(k + n - 1), e(k));
            (u.0 * w.1 - u.1 * w.0).atan2(u.0 * w.0 + u.1 * w.1)
        })
        .sum();
    (total / TAU).round() as i64
}

// ------------------------------------------------------------------ torus, exact cases

const NU: u32 = 24;
const NV: u32 = 12;

fn torus_mesh() -> TriMesh {
    torus(2.0, 0.7, NU as usize, NV as usize)
}

/// Vertex (i, j) of the torus grid: i around the z axis, j around the tube.
fn t(i: u32, j: u32) -> u32 {
    (j % NV) * NU + i % NU
}

fn meridian(i: u32) -> Vec<u32> {
    (0..NV).map(|j| t(i, j)).collect()
}

fn parallel(j: u32) -> Vec<u32> {
    (0..NU).map(|i| t(i, j)).collect()
}

#[test]
fn torus_meridian_and_parallel_cross_once() {
    let m = torus_mesh();
    let (a, b) = (meridian(3), parallel(5));
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&b)), 1);
    assert_eq!(on_m(&m, PathRef::closed(&b), PathRef::closed(&a)), 1);
    let rb = reversed(&b);
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&rb)), 1);
    assert_eq!(
        on_m(
            &m,
            PathRef::closed(&meridian(0)),
            PathRef::closed(&parallel(0))
        ),
        1
    );
}

#[test]
fn torus_two_meridians_and_identical_loops_do_not_cross() {
    let m = torus_mesh();
    let (a, b) = (meridian(0), meridian(5));
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&b)), 0);
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&a)), 0);
    // The same loop started elsewhere or reversed is still the same loop.
    let r = rotated(&a, 4);
    let rr = reversed(&r);
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&r)), 0);
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&rr)), 0);
    let p = parallel(7);
    assert_eq!(
        on_m(&m, PathRef::closed(&p), PathRef::closed(&rotated(&p, 9))),
        0
    );
    // A loop traversed twice runs along itself everywhere: no crossing with its copy.
    let twice: Vec<u32> = a.iter().chain(&a).copied().collect();
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&twice)), 0);
}

/// A loop that comes up meridian 3 onto parallel 5, runs along it to meridian 8 and
/// leaves up (crossing) or back down (touching), closing along parallel 0.
fn runner(crossing: bool) -> Vec<u32> {
    let mut b: Vec<u32> = (0..=5).map(|j| t(3, j)).collect();
    b.extend((4..=8).map(|i| t(i, 5)));
    if crossing {
        b.extend((6..NV).map(|j| t(8, j)));
    } else {
        b.extend((1..5).rev().map(|j| t(8, j)));
    }
    b.extend((4..=8).rev().map(|i| t(i, 0)));
    b
}

#[test]
fn torus_runs_along_and_leaves() {
    let m = torus_mesh();
    let a = parallel(5);
    let ra = reversed(&a);
    for (crossing, expected) in [(true, 1), (false, 0)] {
        let b = runner(crossing);
        let rb = reversed(&b);
        for a in [&a, &ra] {
            for b in [&b, &rb] {
                let (pa, pb) = (PathRef::closed(a), PathRef::closed(b));
                assert_eq!(on_m(&m, pa, pb), expected, "crossing {crossing}");
                assert_eq!(on_m(&m, pb, pa), expected, "crossing {crossing}");
                // Where the loops start must not matter (wrap-around of the sections).
                for k in [1, 5, 7, 11] {
                    let b2 = rotated(b, k);
                    assert_eq!(on_m(&m, pa, PathRef::closed(&b2)), expected);
                }
            }
        }
        // The runner has no self crossings.
        assert_eq!(self_on_m(&m, PathRef::closed(&b)), 0);
    }
}

#[test]
fn torus_open_paths() {
    let m = torus_mesh();
    let a = parallel(5);
    // Through the parallel, and along it before leaving on either side.
    let through: Vec<u32> = (2..=8).map(|j| t(3, j)).collect();
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::open(&through)), 1);
    let mut along: Vec<u32> = (2..=5).map(|j| t(3, j)).collect();
    along.extend((4..=6).map(|i| t(i, 5)));
    let mut up = along.clone();
    up.extend((6..9).map(|j| t(6, j)));
    let mut down = along;
    down.extend((2..5).rev().map(|j| t(6, j)));
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::open(&up)), 1);
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::open(&down)), 0);
    assert_eq!(
        on_m(&m, PathRef::open(&reversed(&up)), PathRef::closed(&a)),
        1
    );
    // Endpoints are branch points: a path ending on the loop, or running along it up to
    // its end, does not cross it.
    let ends_on: Vec<u32> = (2..=5).map(|j| t(3, j)).collect();
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::open(&ends_on)), 0);
    let mut ends_along: Vec<u32> = (2..=5).map(|j| t(3, j)).collect();
    ends_along.extend((4..=6).map(|i| t(i, 5)));
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::open(&ends_along)), 0);
}

#[test]
fn sheets_decide_crossings_on_m2() {
    let m = torus_mesh();
    let (a, b) = (meridian(3), parallel(5));
    let (s0, s1, s2) = (vec![0u8; a.len()], vec![1u8; b.len()], vec![2u8; b.len()]);
    let pa = PathRef::closed(&a).with_sheets(&s0);
    let differ = count(&m, pa, PathRef::closed(&b).with_sheets(&s1));
    assert_eq!(differ, Crossings { on_m: 1, on_m2: 0 });
    // Sheets 0 and 2 are the same line of the cross: the same M2 sheet.
    let agree = count(&m, pa, PathRef::closed(&b).with_sheets(&s2));
    assert_eq!(agree, Crossings { on_m: 1, on_m2: 1 });
    // Sheets on one path only cannot be compared: every crossing counts.
    let one = count(&m, pa, PathRef::closed(&b));
    assert_eq!(one, Crossings { on_m: 1, on_m2: 1 });
    // The sheet that matters is the one at the crossing vertex t(3, 5).
    let mut mixed = vec![1u8; b.len()];
    mixed[3] = 0;
    let at_crossing = count(&m, pa, PathRef::closed(&b).with_sheets(&mixed));
    assert_eq!(at_crossing, Crossings { on_m: 1, on_m2: 1 });
}

// ------------------------------------------------------------------ self crossings

#[test]
fn figure_eight_and_simple_loops() {
    let w = 10;
    let m = grid(w, w, None);
    let c = g(w, 5, 5);
    // Counter-clockwise around the cell north-east of c, then clockwise around the cell
    // south-west of it: the lobes cross at c.
    let eight = [
        c,
        g(w, 6, 5),
        g(w, 6, 6),
        g(w, 5, 6),
        c,
        g(w, 5, 4),
        g(w, 4, 4),
        g(w, 4, 5),
    ];
    assert_eq!(self_on_m(&m, PathRef::closed(&eight)), 1);
    assert_eq!(self_on_m(&m, PathRef::closed(&reversed(&eight))), 1);
    assert_eq!(self_on_m(&m, PathRef::closed(&rotated(&eight, 3))), 1);
    // Both lobes counter-clockwise: they only touch at c.
    let touching = [
        c,
        g(w, 6, 5),
        g(w, 6, 6),
        g(w, 5, 6),
        c,
        g(w, 4, 5),
        g(w, 4, 4),
        g(w, 5, 4),
    ];
    assert_eq!(self_on_m(&m, PathRef::closed(&touching)), 0);
    let square = [g(w, 2, 2), g(w, 5, 2), g(w, 5, 5), g(w, 2, 5)];
    let square: Vec<u32> = square
        .iter()
        .zip(square.iter().cycle().skip(1))
        .flat_map(|(&p, &q)| bfs(&m, &|_| true, p, q).unwrap().split_off(1))
        .collect();
    assert_eq!(self_on_m(&m, PathRef::closed(&square)), 0);
    // An open figure eight (the crossing is an interior pass) and an open path ending on
    // itself (an endpoint: not counted).
    let open_eight: Vec<u32> = eight.iter().chain(&eight[..1]).copied().collect();
    let open8 = [
        g(w, 4, 5),
        c,
        g(w, 6, 5),
        g(w, 6, 6),
        g(w, 5, 6),
        c,
        g(w, 5, 4),
    ];
    assert_eq!(self_on_m(&m, PathRef::open(&open8)), 1);
    assert_eq!(self_on_m(&m, PathRef::open(&open_eight)), 0);
    // Sheets: the two passes through c on different M2 sheets do not cross on M2.
    let mut sheets = [0u8; 8];
    sheets[4] = 3;
    let s = count_self_crossings(&m, PathRef::closed(&eight).with_sheets(&sheets)).unwrap();
    assert_eq!(s, Crossings { on_m: 1, on_m2: 0 });
    sheets[4] = 2;
    let s = count_self_crossings(&m, PathRef::closed(&eight).with_sheets(&sheets)).unwrap();
    assert_eq!(s, Crossings { on_m: 1, on_m2: 1 });
}

#[test]
fn loops_traversed_several_times() {
    let w = 8;
    let m = grid(w, w, None);
    let sq = [g(w, 3, 3), g(w, 4, 3), g(w, 4, 4), g(w, 3, 4)];
    for k in 1..=4usize {
        let lp: Vec<u32> = sq.iter().cycle().take(4 * k).copied().collect();
        assert_eq!(self_on_m(&m, PathRef::closed(&lp)), k - 1, "{k} times");
        // Whitney: self crossings ≡ turning number + 1 (mod 2).
        assert_eq!(turning_number(&m, &lp), k as i64);
    }
    let twice: Vec<u32> = sq.iter().cycle().take(8).copied().collect();
    let same_m2 = [0, 0, 0, 0, 2, 2, 2, 2];
    let other_m2 = [0, 0, 0, 0, 1, 1, 1, 1];
    let c = |s: &[u8]| count_self_crossings(&m, PathRef::closed(&twice).with_sheets(s)).unwrap();
    assert_eq!(c(&same_m2), Crossings { on_m: 1, on_m2: 1 });
    assert_eq!(c(&other_m2), Crossings { on_m: 1, on_m2: 0 });
}

// ------------------------------------------------------------------ random, against oracles

#[test]
fn planar_random_against_oracles() {
    let mut rng = Rng(0x5EED_C0FF_EE00_0001);
    let mut nontrivial = [0usize; 3];
    for case in 0..400 {
        let w = [7, 9, 12][case % 3];
        let m = grid(w, w, Some(&mut rng));
        let interior = |v: u32| !m.is_boundary_vertex(v);
        let max_len = [6, 15, 40][rng.below(3)];
        let a = random_loop(&m, &mut rng, &interior, &|_, _| 0.0, None, max_len);
        let b = random_loop(&m, &mut rng, &interior, &|_, _| 0.0, Some(&a), max_len);
        let (pa, pb) = (PathRef::closed(&a), PathRef::closed(&b));
        let ab = on_m(&m, pa, pb);
        let ctx = format!("case {case}: a {a:?} b {b:?}");
        // Two closed curves in the plane cross an even number of times.
        assert_eq!(ab % 2, 0, "{ctx}");
        assert_eq!(on_m(&m, pb, pa), ab, "symmetry, {ctx}");
        let rb = reversed(&b);
        assert_eq!(on_m(&m, pa, PathRef::closed(&rb)), ab, "reversal, {ctx}");
        let rot = rotated(&b, rng.below(b.len()));
        assert_eq!(on_m(&m, pa, PathRef::closed(&rot)), ab, "rotation, {ctx}");
        // A translated copy is one perturbation: the same parity, at least as many.
        let tr = translated_intersections(&m, &a, true, &b, true);
        assert!(
            tr >= ab && (tr - ab).is_multiple_of(2),
            "translation {tr} vs {ab}, {ctx}"
        );
        nontrivial[0] += usize::from(ab > 0);

        // Whitney: a closed curve's self crossings ≡ its turning number + 1 (mod 2).
        let sa = self_on_m(&m, pa);
        let turns = turning_number(&m, &a);
        assert_eq!(sa as i64 % 2, (turns + 1).rem_euclid(2), "self, {ctx}");
        let ra = reversed(&a);
        assert_eq!(
            self_on_m(&m, PathRef::closed(&ra)),
            sa,
            "self reversal, {ctx}"
        );
        nontrivial[1] += usize::from(sa > 0);

        // An open path crosses a loop an odd number of times iff its endpoints lie on
        // different sides (endpoints off the loop, so they are interior to the test).
        // Endpoints off the loop; often one inside and one outside, for odd counts.
        let off = |lp: &[u32]| -> Vec<u32> {
            (0..m.n_vertices() as u32)
                .filter(|&v| interior(v) && !lp.contains(&v))
                .collect()
        };
        let off_a = off(&a);
        let (ins, outs): (Vec<u32>, Vec<u32>) =
            off_a.iter().partition(|&&v| inside(&m, xy(&m, v), &a));
        let ends = if !ins.is_empty() && !outs.is_empty() && rng.below(2) == 0 {
            (&ins[..], &outs[..])
        } else {
            (&off_a[..], &off_a[..])
        };
        let p = random_open(&m, &mut rng, &interior, &a, ends, max_len);
        let (p0, p1) = (p[0], p[p.len() - 1]);
        if !a.contains(&p0) && !a.contains(&p1) {
            let ap = on_m(&m, pa, PathRef::open(&p));
            let ctx = format!("case {case}: loop {a:?} open {p:?}");
            let differ = inside(&m, xy(&m, p0), &a) != inside(&m, xy(&m, p1), &a);
            assert_eq!(ap % 2 == 1, differ, "point in polygon, {ctx}");
            assert_eq!(on_m(&m, PathRef::open(&p), pa), ap, "symmetry, {ctx}");
            let tr = translated_intersections(&m, &a, true, &p, false);
            assert!(
                tr >= ap && (tr - ap).is_multiple_of(2),
                "translation {tr} vs {ap}, {ctx}"
            );
            nontrivial[2] += usize::from(ap % 2 == 1);
            // Open against open, endpoints off the other path.
            let off_p = off(&p);
            let q = random_open(&m, &mut rng, &interior, &p, (&off_p, &off_p), max_len);
            let (q0, q1) = (q[0], q[q.len() - 1]);
            if ![q0, q1].iter().any(|v| p.contains(v)) && ![p0, p1].iter().any(|v| q.contains(v)) {
                let pq = on_m(&m, PathRef::open(&p), PathRef::open(&q));
                let tr = translated_intersections(&m, &p, false, &q, false);
                assert!(
                    tr >= pq && (tr - pq).is_multiple_of(2),
                    "open/open {tr} vs {pq}"
                );
            }
        }
    }
    // The oracles must have been exercised, not passed vacuously.
    assert!(nontrivial.iter().all(|&n| n > 20), "{nontrivial:?}");
}

#[test]
fn torus_random_against_intersection_numbers() {
    let m = torus_mesh();
    let mut rng = Rng(0x70_5EED);
    let wrap = |d: u32, n: u32| -> i64 { ((d + 1) % n) as i64 - 1 };
    // The homology class of a loop: how often it winds around each circle.
    let class = |lp: &[u32]| -> (i64, i64) {
        let (mut di, mut dj) = (0, 0);
        for k in 0..lp.len() {
            let (u, v) = (lp[k], lp[(k + 1) % lp.len()]);
            di += wrap(v % NU + NU - u % NU, NU);
            dj += wrap(v / NU + NV - u / NU, NV);
        }
        (di / NU as i64, dj / NV as i64)
    };
    let mut odd = 0;
    for case in 0..150 {
        // A drift makes the walks wind around the torus in random directions.
        let (ci, cj) = (rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0);
        let bias = move |u: u32, v: u32| {
            let di = wrap(v % NU + NU - u % NU, NU) as f64;
            let dj = wrap(v / NU + NV - u / NU, NV) as f64;
            1.5 * (ci * di + cj * dj)
        };
        let a = random_loop(&m, &mut rng, &|_| true, &bias, None, 80);
        let b = random_loop(&m, &mut rng, &|_| true, &|_, _| 0.0, Some(&a), 60);
        let b = if rng.below(2) == 0 {
            b
        } else {
            // Or a fresh loop with its own drift, for more varied classes.
            let (di, dj) = (rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0);
            let bias = move |u: u32, v: u32| {
                let x = wrap(v % NU + NU - u % NU, NU) as f64;
                let y = wrap(v / NU + NV - u / NU, NV) as f64;
                1.5 * (di * x + dj * y)
            };
            random_loop(&m, &mut rng, &|_| true, &bias, Some(&a), 80)
        };
        let ((p1, q1), (p2, q2)) = (class(&a), class(&b));
        let n = on_m(&m, PathRef::closed(&a), PathRef::closed(&b));
        let ctx = format!("case {case}: a {a:?} b {b:?}");
        assert_eq!(n as i64 % 2, (p1 * q2 - p2 * q1).rem_euclid(2), "{ctx}");
        assert_eq!(
            on_m(&m, PathRef::closed(&b), PathRef::closed(&a)),
            n,
            "{ctx}"
        );
        odd += n % 2;
    }
    assert!(odd > 15, "only {odd} odd cases");
}

#[test]
fn spheres_random_loops_cross_evenly() {
    let mut rng = Rng(0x5_9E7E);
    for m in [icosphere(1.0, 3), sharp_box(DVec3::new(1.0, 2.0, 1.5), 6)] {
        let mut crossing = 0;
        for case in 0..80 {
            let a = random_loop(&m, &mut rng, &|_| true, &|_, _| 0.0, None, 40);
            let b = random_loop(&m, &mut rng, &|_| true, &|_, _| 0.0, Some(&a), 40);
            let n = on_m(&m, PathRef::closed(&a), PathRef::closed(&b));
            assert_eq!(n % 2, 0, "case {case}: a {a:?} b {b:?}");
            crossing += usize::from(n > 0);
        }
        assert!(crossing > 10, "only {crossing} crossing pairs");
    }
}

// ------------------------------------------------------------------ invalid input

#[test]
fn invalid_input_is_an_error() {
    let w = 8;
    let m = grid(w, w, None);
    let ok = [g(w, 2, 2), g(w, 3, 2), g(w, 3, 3), g(w, 2, 3)];
    let err = |a: PathRef, b: PathRef| count_crossings(&m, a, b).unwrap_err();
    assert_eq!(
        err(PathRef::closed(&[]), PathRef::closed(&ok)),
        CrossingError::Empty {
            path: PathId::First
        }
    );
    assert!(matches!(
        err(PathRef::closed(&ok), PathRef::open(&[0, 999])),
        CrossingError::VertexOutOfRange {
            path: PathId::Second,
            index: 1,
            vertex: 999,
            ..
        }
    ));
    // Not adjacent, including the closing edge of a loop and a repeated vertex.
    let gap = [g(w, 2, 2), g(w, 4, 2), g(w, 4, 3)];
    assert!(matches!(
        err(PathRef::open(&gap), PathRef::closed(&ok)),
        CrossingError::NotAdjacent { index: 0, .. }
    ));
    let line = [g(w, 2, 2), g(w, 3, 2), g(w, 4, 2)];
    assert!(count_crossings(&m, PathRef::open(&line), PathRef::closed(&ok)).is_ok());
    assert!(matches!(
        err(PathRef::closed(&line), PathRef::closed(&ok)),
        CrossingError::NotAdjacent { index: 2, .. }
    ));
    assert!(matches!(
        err(PathRef::open(&[5, 5]), PathRef::closed(&ok)),
        CrossingError::NotAdjacent { .. }
    ));
    // Back-turns, also across the closing edge.
    let spike = [g(w, 2, 2), g(w, 3, 2), g(w, 2, 2)];
    assert!(matches!(
        err(PathRef::open(&spike), PathRef::closed(&ok)),
        CrossingError::Backtrack { index: 1, .. }
    ));
    assert!(matches!(
        err(
            PathRef::closed(&ok),
            PathRef::closed(&[g(w, 2, 2), g(w, 3, 2)])
        ),
        CrossingError::Backtrack {
            path: PathId::Second,
            ..
        }
    ));
    // Sheets.
    assert_eq!(
        err(
            PathRef::closed(&ok).with_sheets(&[0, 1]),
            PathRef::closed(&ok)
        ),
        CrossingError::SheetCount {
            path: PathId::First,
            vertices: 4,
            sheets: 2
        }
    );
    assert!(matches!(
        err(
            PathRef::closed(&ok),
            PathRef::closed(&ok).with_sheets(&[0, 1, 4, 0])
        ),
        CrossingError::SheetOutOfRange {
            index: 2,
            sheet: 4,
            ..
        }
    ));
    // Meeting where only a boundary vertex can decide: the loops share the boundary
    // vertex (3, 0) as the end of a section.
    let a = [
        g(w, 2, 0),
        g(w, 3, 0),
        g(w, 4, 0),
        g(w, 4, 1),
        g(w, 3, 1),
        g(w, 2, 1),
    ];
    let b = [g(w, 3, 0), g(w, 2, 0), g(w, 2, 1), g(w, 3, 1)];
    assert_eq!(
        err(PathRef::closed(&a), PathRef::closed(&b)),
        CrossingError::BoundaryCrossingSite { vertex: g(w, 3, 0) }
    );
    // Only one path on the boundary is fine.
    assert_eq!(on_m(&m, PathRef::closed(&a), PathRef::closed(&ok)), 0);
    // Self crossings validate the same way.
    assert!(count_self_crossings(&m, PathRef::closed(&line)).is_err());
    // Errors have messages.
    assert!(
        err(PathRef::open(&spike), PathRef::closed(&ok))
            .to_string()
            .contains("turns back")
    );
}

#[test]
fn garbage_never_panics() {
    let meshes = [grid(6, 6, Some(&mut Rng(3))), torus(2.0, 0.7, 6, 4)];
    let mut rng = Rng(0x06A7_BA6E);
    let mut valid = 0;
    for case in 0..3000 {
        let m = &meshes[case % 2];
        let nv = m.n_vertices();
        let make = |rng: &mut Rng| -> (Vec<u32>, Vec<u8>, bool) {
            let n = rng.below(9);
            let v: Vec<u32> = if rng.below(2) == 0 {
                // Pure garbage, partly out of range.
                (0..n).map(|_| rng.below(nv + 3) as u32).collect()
            } else {
                // A plausible walk, sometimes corrupted.
                let start = rng.below(nv) as u32;
                let mut p = walk(m, rng, &|_| true, &|_, _| 0.0, vec![start], n);
                if rng.below(3) == 0 && !p.is_empty() {
                    let k = rng.below(p.len());
                    p[k] = rng.below(nv) as u32;
                }
                p
            };
            let s = (0..v.len() + rng.below(3) - usize::from(rng.below(4) == 0 && !v.is_empty()))
                .map(|_| rng.below(6) as u8)
                .collect();
            (v, s, rng.below(2) == 0)
        };
        let (va, sa, ca) = make(&mut rng);
        let (vb, sb, cb) = make(&mut rng);
        let mut pa = PathRef {
            vertices: &va,
            sheets: None,
            closed: ca,
        };
        let mut pb = PathRef {
            vertices: &vb,
            sheets: None,
            closed: cb,
        };
        if rng.below(2) == 0 {
            pa = pa.with_sheets(&sa);
            pb = pb.with_sheets(&sb);
        }
        let ab = count_crossings(m, pa, pb);
        let _ = count_self_crossings(m, pa);
        if let Ok(c) = ab {
            valid += 1;
            assert!(c.on_m2 <= c.on_m);
            assert_eq!(count_crossings(m, pb, pa).map(|c| c.on_m), Ok(c.on_m));
        }
    }
    assert!(valid > 100, "only {valid} valid cases");
}
