//! Validation and repair: from a polygon soup (what a reader produces) to a [`TriMesh`].
//!
//! Policy, per defect:
//!
//! | defect | action |
//! | --- | --- |
//! | no vertices / no faces | refused: [`MeshError::Empty`], [`MeshError::NoFaces`] |
//! | NaN or infinite coordinate | refused: [`MeshError::NonFiniteCoordinate`] |
//! | index out of range | refused: [`MeshError::IndexOutOfRange`] |
//! | face with a repeated vertex | **removed** and counted (it has no area and no interior) |
//! | face repeating another's vertex set | **removed** (the first one is kept) and counted |
//! | zero-area face with distinct vertices | refused: [`MeshError::ZeroAreaFace`] (removing it would open a hole) |
//! | unreferenced vertex | **removed**, the rest renumbered in order, and counted |
//! | edge with more than two faces | refused: [`MeshError::NonManifoldEdge`] |
//! | inconsistently oriented faces | **reoriented** to agree with the majority of their component, counted |
//! | non-orientable surface | refused: [`MeshError::NonOrientable`] |
//! | closed component with inward normals | **turned outward** (all its faces flipped), counted |
//! | vertex with several fans (bow-tie) | refused: [`MeshError::NonManifoldVertex`] |
//!
//! Boundaries and several components are valid meshes; the layout stage checks for them
//! with [`TriMesh::require_closed_connected`].

use glam::DVec3;
use serde::Serialize;

use super::error::{FaceOrigin, MeshError};
use super::trimesh::{NONE, TriMesh};

/// Triangles as read from a file, before validation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolygonSoup {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Triangles as 0-based vertex indices (polygons already fan-triangulated). Indices
    /// may be out of range; validation reports them.
    pub triangles: Vec<[u32; 3]>,
    /// Where each triangle came from, for messages; empty means "triangle `t` is face
    /// `t` of the file, line unknown".
    pub origins: Vec<FaceOrigin>,
    /// How many duplicate vertices the reader merged (STL welding); reported as a repair.
    pub welded_vertices: usize,
}

impl PolygonSoup {
    /// A soup with the given positions and triangles and no origin information.
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        PolygonSoup {
            positions,
            triangles,
            origins: Vec::new(),
            welded_vertices: 0,
        }
    }

    fn origin(&self, t: usize) -> FaceOrigin {
        self.origins.get(t).copied().unwrap_or(FaceOrigin {
            face: t,
            line: None,
        })
    }
}

/// What [`TriMesh::from_soup`] repaired. All counts are zero for a clean input.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Repairs {
    /// Duplicate vertices merged by the reader (STL vertex welding).
    pub vertices_welded: usize,
    /// Faces dropped because they repeat a vertex (e.g. `f 1 2 2`).
    pub degenerate_faces_removed: usize,
    /// Faces dropped because another face has the same three vertices.
    pub duplicate_faces_removed: usize,
    /// Vertices dropped because no face uses them.
    pub unreferenced_vertices_removed: usize,
    /// Faces flipped to agree with the orientation of the rest of their component.
    pub faces_reoriented: usize,
    /// Closed components whose faces were all flipped so that normals point outward.
    pub components_turned_outward: usize,
}

impl Repairs {
    /// Whether nothing was repaired.
    pub fn is_empty(&self) -> bool {
        *self == Repairs::default()
    }

    /// One human-readable line per repair made.
    pub fn messages(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut say = |n: usize, what: &str| {
            if n > 0 {
                out.push(format!("{n} {what}"));
            }
        };
        say(self.vertices_welded, "duplicate vertices welded");
        say(
            self.degenerate_faces_removed,
            "degenerate faces (repeated vertex) removed",
        );
        say(self.duplicate_faces_removed, "duplicate faces removed");
        say(
            self.unreferenced_vertices_removed,
            "unreferenced vertices removed",
        );
        say(
            self.faces_reoriented,
            "faces reoriented to a consistent orientation",
        );
        say(
            self.components_turned_outward,
            "closed components turned outward (normals pointed inward)",
        );
        out
    }
}

/// Relative height below which a triangle counts as having zero area: twice its area
/// divided by its longest edge squared. Slivers of real CAD meshes (angles of 10⁻⁴ °,
/// ratio ~10⁻⁶) stay well above it.
const ZERO_AREA_RATIO: f64 = 1e-12;

pub(crate) fn build(soup: PolygonSoup) -> Result<(TriMesh, Repairs), MeshError> {
    let mut repairs = Repairs {
        vertices_welded: soup.welded_vertices,
        ..Repairs::default()
    };
    let n_in = soup.positions.len();
    if n_in == 0 && soup.triangles.is_empty() {
        return Err(MeshError::Empty);
    }
    if soup.triangles.is_empty() {
        return Err(MeshError::NoFaces { vertices: n_in });
    }
    // Half-edge ids are u32 with u32::MAX reserved.
    let max = (u32::MAX / 3 - 1) as usize;
    if n_in > max {
        return Err(MeshError::TooLarge {
            what: "the vertex count",
            max,
        });
    }
    if soup.triangles.len() > max {
        return Err(MeshError::TooLarge {
            what: "the face count",
            max,
        });
    }
    if let Some((v, p)) = soup
        .positions
        .iter()
        .enumerate()
        .find(|(_, p)| !p.is_finite())
    {
        return Err(MeshError::NonFiniteCoordinate {
            vertex: v,
            x: p.x,
            y: p.y,
            z: p.z,
        });
    }
    for (t, tri) in soup.triangles.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n_in) {
            return Err(MeshError::IndexOutOfRange {
                origin: soup.origin(t),
                index: i64::from(i),
                vertices: n_in,
            });
        }
    }

    // Faces that repeat a vertex, then faces that repeat another face's vertex set.
    let mut kept: Vec<u32> = (0..soup.triangles.len() as u32)
        .filter(|&t| {
            let [a, b, c] = soup.triangles[t as usize];
            a != b && b != c && a != c
        })
        .collect();
    repairs.degenerate_faces_removed = soup.triangles.len() - kept.len();
    {
        let mut keyed: Vec<([u32; 3], u32)> = kept
            .iter()
            .map(|&t| {
                let mut k = soup.triangles[t as usize];
                k.sort_unstable();
                (k, t)
            })
            .collect();
        keyed.sort_unstable();
        let mut duplicate = vec![false; soup.triangles.len()];
        for w in keyed.windows(2) {
            if w[0].0 == w[1].0 {
                duplicate[w[1].1 as usize] = true;
            }
        }
        let before = kept.len();
        kept.retain(|&t| !duplicate[t as usize]);
        repairs.duplicate_faces_removed = before - kept.len();
    }

    for &t in &kept {
        let [a, b, c] = soup.triangles[t as usize];
        let [pa, pb, pc] = [a, b, c].map(|i| soup.positions[i as usize]);
        let twice_area = (pb - pa).cross(pc - pa).length();
        let longest = (pb - pa)
            .length_squared()
            .max((pc - pb).length_squared())
            .max((pa - pc).length_squared());
        // Written so that a NaN area also counts as zero.
        let positive = twice_area.partial_cmp(&(ZERO_AREA_RATIO * longest))
            == Some(std::cmp::Ordering::Greater);
        if !positive {
            return Err(MeshError::ZeroAreaFace {
                origin: soup.origin(t as usize),
                a: a as usize,
                b: b as usize,
                c: c as usize,
            });
        }
    }

    // Drop unreferenced vertices, keeping the order of the rest.
    let mut new_index = vec![NONE; n_in];
    for &t in &kept {
        for i in soup.triangles[t as usize] {
            new_index[i as usize] = 0;
        }
    }
    let mut original: Vec<u32> = Vec::with_capacity(n_in);
    for (v, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = original.len() as u32;
            original.push(v as u32);
        }
    }
    repairs.unreferenced_vertices_removed = n_in - original.len();
    let positions: Vec<DVec3> = original
        .iter()
        .map(|&v| soup.positions[v as usize])
        .collect();
    let mut triangles: Vec<[u32; 3]> = kept
        .iter()
        .map(|&t| soup.triangles[t as usize].map(|i| new_index[i as usize]))
        .collect();
    let orig = |v: u32| original[v as usize] as usize;
    let tail = |tris: &[[u32; 3]], h: u32| tris[(h / 3) as usize][(h % 3) as usize];

    // Undirected edges: sort the half-edges by their vertex pair.
    let nh = triangles.len() * 3;
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(nh);
    for (f, tri) in triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
            keyed.push((key, (3 * f + i) as u32));
        }
    }
    keyed.sort_unstable();
    let mut twin = vec![NONE; nh];
    let mut runs: Vec<u32> = Vec::new(); // start of each edge's run in `keyed`
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i + 1;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            j += 1;
        }
        let key = keyed[i].0;
        if j - i > 2 {
            return Err(MeshError::NonManifoldEdge {
                a: orig((key >> 32) as u32),
                b: orig(key as u32),
                faces: j - i,
            });
        }
        if j - i == 2 {
            let (h1, h2) = (keyed[i].1, keyed[i + 1].1);
            twin[h1 as usize] = h2;
            twin[h2 as usize] = h1;
        }
        runs.push(i as u32);
        i = j;
    }

    // Consistent orientation by a breadth-first walk over each component.
    let nf = triangles.len();
    const UNSET: u8 = 2;
    let mut flip = vec![UNSET; nf];
    let mut component = vec![NONE; nf];
    let mut queue = std::collections::VecDeque::new();
    let mut members: Vec<u32> = Vec::new();
    let mut n_components = 0u32;
    for seed in 0..nf {
        if flip[seed] != UNSET {
            continue;
        }
        flip[seed] = 0;
        component[seed] = n_components;
        members.clear();
        queue.push_back(seed as u32);
        while let Some(f) = queue.pop_front() {
            members.push(f);
            for h in 3 * f..3 * f + 3 {
                let t = twin[h as usize];
                if t == NONE {
                    continue;
                }
                let g = (t / 3) as usize;
                // Twins must run in opposite directions once flips are applied.
                let opposite = tail(&triangles, h) != tail(&triangles, t);
                let want = flip[f as usize] ^ u8::from(!opposite);
                if flip[g] == UNSET {
                    flip[g] = want;
                    component[g] = n_components;
                    queue.push_back(t / 3);
                } else if flip[g] != want {
                    let head = if h % 3 == 2 { h - 2 } else { h + 1 };
                    let (a, b) = (tail(&triangles, h), tail(&triangles, head));
                    let (a, b) = (orig(a.min(b)), orig(a.max(b)));
                    return Err(MeshError::NonOrientable { a, b });
                }
            }
        }
        // Keep the orientation most of the component's faces already had, then turn a
        // closed component outward.
        let flipped = members.iter().filter(|&&f| flip[f as usize] == 1).count();
        let mut invert = 2 * flipped > members.len();
        repairs.faces_reoriented += if invert {
            members.len() - flipped
        } else {
            flipped
        };
        let closed = members
            .iter()
            .all(|&f| (3 * f..3 * f + 3).all(|h| twin[h as usize] != NONE));
        if closed {
            let volume: f64 = members
                .iter()
                .map(|&f| {
                    let [a, b, c] = triangles[f as usize].map(|v| positions[v as usize]);
                    let v = a.dot(b.cross(c));
                    if (flip[f as usize] == 1) != invert {
                        -v
                    } else {
                        v
                    }
                })
                .sum();
            if volume < 0.0 {
                invert = !invert;
                repairs.components_turned_outward += 1;
            }
        }
        if invert {
            for &f in &members {
                flip[f as usize] ^= 1;
            }
        }
        n_components += 1;
    }

    // Apply the flips: reversing (a, b, c) to (a, c, b) maps local half-edge i to 2 − i.
    let remap = |h: u32| -> u32 {
        if flip[(h / 3) as usize] == 1 {
            h - h % 3 + (2 - h % 3)
        } else {
            h
        }
    };
    for (f, tri) in triangles.iter_mut().enumerate() {
        if flip[f] == 1 {
            tri.swap(1, 2);
        }
    }
    let mut new_twin = vec![NONE; nh];
    for (h, &t) in twin.iter().enumerate() {
        if t != NONE {
            new_twin[remap(h as u32) as usize] = remap(t);
        }
    }
    let twin = new_twin;

    // Edge ids in vertex-pair order; the representative half-edge is the first of its run.
    let mut he_edge = vec![NONE; nh];
    let mut edge_he = Vec::with_capacity(runs.len());
    for (e, &start) in runs.iter().enumerate() {
        let h = remap(keyed[start as usize].1);
        edge_he.push(h);
        he_edge[h as usize] = e as u32;
        if twin[h as usize] != NONE {
            he_edge[twin[h as usize] as usize] = e as u32;
        }
    }

    // Fans around each vertex: a manifold vertex has exactly one.
    let nv = positions.len();
    let next = |h: u32| if h % 3 == 2 { h - 2 } else { h + 1 };
    let prev = |h: u32| if h.is_multiple_of(3) { h + 2 } else { h - 1 };
    let mut visited = vec![false; nh];
    let mut fans = vec![0u32; nv];
    let mut vertex_he = vec![NONE; nv];
    for h in 0..nh as u32 {
        if visited[h as usize] {
            continue;
        }
        // Rotate clockwise to the start of the fan (or all the way round).
        let mut start = h;
        loop {
            let t = twin[start as usize];
            if t == NONE {
                break;
            }
            let n = next(t);
            if n == h {
                break;
            }
            start = n;
        }
        let mut cur = start;
        loop {
            visited[cur as usize] = true;
            let t = twin[prev(cur) as usize];
            if t == NONE || t == start {
                break;
            }
            cur = t;
        }
        let v = tail(&triangles, h) as usize;
        fans[v] += 1;
        vertex_he[v] = start;
    }
    if let Some(v) = fans.iter().position(|&n| n > 1) {
        return Err(MeshError::NonManifoldVertex {
            vertex: orig(v as u32),
            fans: fans[v] as usize,
        });
    }

    Ok((
        TriMesh::from_parts(positions, triangles, twin, he_edge, edge_he, vertex_he),
        repairs,
    ))
}
