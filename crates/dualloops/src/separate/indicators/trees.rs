//! Per singularity, the dual shortest-path forest over the faces and the homotopy
//! generators of a tree–cotree decomposition (Erickson and Whittlesey 2005), and the
//! reduction of paths built from two forests.

use glam::DVec3;

use crate::mesh::{NONE, TriMesh};
use crate::shortest_path::{ShortestPaths, Ties};
use crate::union_find::UnionFind;

/// Per singularity: its dual shortest-path forest and its homotopy generators.
#[derive(Debug, Clone)]
pub(super) struct Tree {
    /// Per face, the half-edge of the face whose twin lies in its parent; [`NONE`] at the
    /// roots (faces around the singularity) and at unreachable faces.
    pub(super) up: Vec<u32>,
    /// Per face, the length of the tree path from the singularity (through the root
    /// face's centroid); infinite where unreachable.
    pub(super) dist: Vec<f64>,
    /// The generator half-edges, by increasing σ; each has a twin.
    pub(super) generators: Vec<u32>,
    /// Their edges, in the same order.
    pub(super) generator_edges: Vec<u32>,
    /// Whether `up` is a forest of twins ([`forest_of_twins`]), as the construction
    /// builds it; SIs on a tree that is not fall back to their materialised paths.
    pub(super) forest: bool,
}

/// What the construction shares between the singularities.
pub(super) struct Geometry<'a> {
    pub(super) mesh: &'a TriMesh,
    pub(super) centroids: Vec<DVec3>,
    /// Per half-edge, the distance between the centroids of its face and the face across
    /// (0 on the boundary).
    pub(super) step: Vec<f64>,
}

impl Geometry<'_> {
    /// The dual shortest-path forest of singular vertex `v`.
    pub(super) fn tree(&self, v: u32) -> (Vec<u32>, Vec<f64>) {
        let mesh = self.mesh;
        let twins = mesh.twins();
        let p = mesh.position(v);
        let mut paths = ShortestPaths::new(mesh.n_faces(), Ties::SmallestFirst);
        paths.run(
            mesh.vertex_faces(v)
                .map(|f| (f, self.centroids[f as usize].distance(p))),
            |f, _, relax| {
                for h in mesh.face_halfedges(f) {
                    let t = twins[h as usize];
                    if t != NONE {
                        // The parent half-edge: the twin, in the child face.
                        relax.reach(mesh.face(t), self.step[h as usize], t);
                    }
                }
            },
            |_, _| false,
        );
        paths.into_parents_and_dist()
    }

    /// The generators of singular vertex `v` with forest (`up`, `dist`): the edges in
    /// neither the forest's dual nor the maximum σ spanning tree of the rest (with `v`
    /// punctured, boundary vertices merged), as half-edges by increasing σ.
    pub(super) fn generators(&self, v: u32, up: &[u32], dist: &[f64]) -> Vec<u32> {
        let mesh = self.mesh;
        let mut dual_tree = vec![false; mesh.n_edges()];
        for &h in up {
            if h != NONE {
                dual_tree[mesh.edge(h) as usize] = true;
            }
        }
        let mut candidates: Vec<(f64, u32)> = Vec::new();
        for e in 0..mesh.n_edges() as u32 {
            let h = mesh.edge_halfedge(e);
            let Some(t) = mesh.twin(h) else { continue };
            if dual_tree[e as usize] || mesh.tail(h) == v || mesh.head(h) == v {
                continue;
            }
            let sigma =
                dist[mesh.face(h) as usize] + dist[mesh.face(t) as usize] + self.step[h as usize];
            // Edges of a component T_v never reaches close no loop through `v`.
            if sigma.is_finite() {
                candidates.push((sigma, e));
            }
        }
        // Maximum spanning tree: heaviest first, ties by edge index.
        candidates.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut sets = UnionFind::new(mesh.n_vertices());
        let mut first_boundary = NONE;
        for w in 0..mesh.n_vertices() as u32 {
            if mesh.is_boundary_vertex(w) {
                if first_boundary == NONE {
                    first_boundary = w;
                } else {
                    sets.union(first_boundary, w);
                }
            }
        }
        let mut leftover: Vec<(f64, u32)> = Vec::new();
        for &(sigma, e) in &candidates {
            let [x, y] = mesh.edge_vertices(e);
            if !sets.union(x, y) {
                leftover.push((sigma, e));
            }
        }
        leftover.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        leftover
            .into_iter()
            .map(|(_, e)| mesh.edge_halfedge(e))
            .collect()
    }
}

/// Builds a dual path step by step, cancelling immediate back-steps (… f, g, f …).
#[derive(Debug, Default)]
pub(super) struct Reducer {
    pub(super) faces: Vec<u32>,
    pub(super) crossed: Vec<u32>,
}

impl Reducer {
    /// Steps across `h` (in the current last face) into `g`.
    pub(super) fn step(&mut self, h: u32, g: u32) {
        let n = self.faces.len();
        if n >= 2 && self.faces[n - 2] == g {
            self.faces.pop();
            self.crossed.pop();
        } else {
            self.faces.push(g);
            self.crossed.push(h);
        }
    }
}

/// The length of the path in `reducer` from point `pa` to point `pb`.
pub(super) fn reduced_length(
    geometry: &Geometry<'_>,
    reducer: &Reducer,
    pa: DVec3,
    pb: DVec3,
) -> f64 {
    let (Some(&first), Some(&last)) = (reducer.faces.first(), reducer.faces.last()) else {
        return f64::INFINITY;
    };
    let inner: f64 = reducer
        .crossed
        .iter()
        .map(|&h| geometry.step[h as usize])
        .sum();
    pa.distance(geometry.centroids[first as usize])
        + inner
        + geometry.centroids[last as usize].distance(pb)
}

/// Whether `up` (per face, the half-edge whose twin lies in the parent, or [`NONE`]) is a
/// forest of twins: every parent half-edge has a twin in range and no climb cycles.
pub(super) fn forest_of_twins(up: &[u32], twin: &[u32]) -> bool {
    let nf = up.len();
    let mut done = vec![false; nf];
    let mut chain = Vec::new();
    for f in 0..nf as u32 {
        chain.clear();
        let mut cur = f;
        while !done[cur as usize] {
            chain.push(cur);
            let u = up[cur as usize];
            if u == NONE {
                break;
            }
            let Some(&x) = twin.get(u as usize) else {
                return false;
            };
            if x as usize / 3 >= nf || chain.len() > nf {
                return false; // dangling, or a cycle
            }
            cur = x / 3;
        }
        for &c in &chain {
            done[c as usize] = true;
        }
    }
    true
}
