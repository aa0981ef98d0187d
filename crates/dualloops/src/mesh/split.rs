//! A mesh cut into its connected components, and meshes joined into one: the layout runs
//! on each component of its input on its own, and its files show them together.
//!
//! Both are exact re-indexings of the half-edge arrays, not rebuilds from a soup, so that
//! a component keeps its triangles' corner order, its orientation and its edges as they
//! were (a rebuild could repair or reorder them).

use super::trimesh::{NONE, TriMesh};

/// One connected component of a mesh as a mesh of its own.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentMesh {
    /// The component: its faces in the order they have in the whole mesh, its vertices
    /// in the order of their ids there.
    pub mesh: TriMesh,
    /// The whole mesh's face of each of the component's faces.
    pub faces: Vec<u32>,
    /// The whole mesh's vertex of each of the component's vertices.
    pub vertices: Vec<u32>,
}

impl TriMesh {
    /// The connected components (as [`TriMesh::components`] numbers them, in order of
    /// their first face), each as a mesh of its own. A mesh of one component gives one
    /// copy of itself.
    pub fn split_components(&self) -> Vec<ComponentMesh> {
        let components = self.components();
        let mut faces: Vec<Vec<u32>> = vec![Vec::new(); components.count];
        for (f, &c) in components.face_component.iter().enumerate() {
            faces[c as usize].push(f as u32);
        }
        faces.into_iter().map(|faces| self.submesh(faces)).collect()
    }

    /// The mesh of `faces`, a union of whole components in increasing order (every
    /// half-edge's twin among them).
    fn submesh(&self, faces: Vec<u32>) -> ComponentMesh {
        // New ids in the order of the old: vertices and edges by their old id.
        let mut vertex_new = vec![NONE; self.n_vertices()];
        let mut edge_new = vec![NONE; self.n_edges()];
        let mut face_new = vec![NONE; self.n_faces()];
        for (i, &f) in faces.iter().enumerate() {
            face_new[f as usize] = i as u32;
            for h in self.face_halfedges(f) {
                vertex_new[self.tail(h) as usize] = 0;
                edge_new[self.edge(h) as usize] = 0;
            }
        }
        let vertices = number_marked(&mut vertex_new);
        let edges = number_marked(&mut edge_new);
        let new_halfedge = |h: u32| 3 * face_new[(h / 3) as usize] + h % 3;
        let positions = vertices.iter().map(|&v| self.position(v)).collect();
        let triangles = faces
            .iter()
            .map(|&f| self.triangle(f).map(|v| vertex_new[v as usize]))
            .collect();
        let mut twin = Vec::with_capacity(3 * faces.len());
        let mut he_edge = Vec::with_capacity(3 * faces.len());
        for &f in &faces {
            for h in self.face_halfedges(f) {
                twin.push(self.twin(h).map_or(NONE, new_halfedge));
                he_edge.push(edge_new[self.edge(h) as usize]);
            }
        }
        let edge_he = edges
            .iter()
            .map(|&e| new_halfedge(self.edge_halfedge(e)))
            .collect();
        let vertex_he = vertices
            .iter()
            .map(|&v| new_halfedge(self.vertex_halfedge(v)))
            .collect();
        ComponentMesh {
            mesh: TriMesh::from_parts(positions, triangles, twin, he_edge, edge_he, vertex_he),
            faces,
            vertices,
        }
    }

    /// The meshes side by side as one: the vertices, faces and edges of each after those
    /// of the ones before it, in order. The inverse of [`TriMesh::split_components`] up
    /// to the numbering, when no two of the meshes' faces share an edge there.
    pub fn disjoint_union<'a>(meshes: impl IntoIterator<Item = &'a TriMesh>) -> TriMesh {
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        let (mut twin, mut he_edge, mut edge_he, mut vertex_he) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for mesh in meshes {
            let (v0, h0, e0) = (
                positions.len() as u32,
                3 * triangles.len() as u32,
                edge_he.len() as u32,
            );
            positions.extend_from_slice(mesh.positions());
            triangles.extend(mesh.triangles().iter().map(|t| t.map(|v| v + v0)));
            twin.extend(
                mesh.twins()
                    .iter()
                    .map(|&t| if t == NONE { NONE } else { t + h0 }),
            );
            he_edge.extend((0..mesh.n_halfedges() as u32).map(|h| mesh.edge(h) + e0));
            edge_he.extend((0..mesh.n_edges() as u32).map(|e| mesh.edge_halfedge(e) + h0));
            vertex_he.extend((0..mesh.n_vertices() as u32).map(|v| mesh.vertex_halfedge(v) + h0));
        }
        TriMesh::from_parts(positions, triangles, twin, he_edge, edge_he, vertex_he)
    }
}

/// Numbers the marked entries (not [`NONE`]) of `new` 0, 1, … in order, and returns the
/// old id of each new one.
fn number_marked(new: &mut [u32]) -> Vec<u32> {
    let mut old = Vec::new();
    for (i, slot) in new.iter_mut().enumerate() {
        if *slot != NONE {
            *slot = old.len() as u32;
            old.push(i as u32);
        }
    }
    old
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DVec3;
    use crate::mesh::shapes;

    /// Two shapes moved apart, joined: the union has both, and splitting it gives them
    /// back exactly (same positions, triangles and half-edge arrays).
    #[test]
    fn split_undoes_the_union() {
        let a = shapes::torus(1.0, 0.4, 12, 8);
        let b = shapes::icosphere(1.0, 1);
        let mut moved: Vec<DVec3> = b.positions().to_vec();
        for p in &mut moved {
            *p += DVec3::new(5.0, 0.0, 0.0);
        }
        let b = TriMesh::new(moved, b.triangles().to_vec()).expect("a valid sphere");
        let joined = TriMesh::disjoint_union([&a, &b]);
        assert_eq!(joined.n_faces(), a.n_faces() + b.n_faces());
        assert_eq!(joined.n_edges(), a.n_edges() + b.n_edges());
        assert_eq!(joined.components().count, 2);
        assert_eq!(
            joined.euler_characteristic(),
            a.euler_characteristic() + b.euler_characteristic()
        );
        let parts = joined.split_components();
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].mesh, a);
        assert_eq!(parts[1].mesh, b);
        let n = a.n_faces() as u32;
        assert_eq!(
            parts[1].faces,
            (n..n + b.n_faces() as u32).collect::<Vec<_>>()
        );
        for part in &parts {
            for (i, &f) in part.faces.iter().enumerate() {
                let mapped = part
                    .mesh
                    .triangle(i as u32)
                    .map(|v| part.vertices[v as usize]);
                assert_eq!(mapped, joined.triangle(f));
            }
        }
    }

    /// Interleaved components (faces of two shapes alternating in the file): each part's
    /// connectivity agrees with the whole mesh's, half-edge by half-edge.
    #[test]
    fn interleaved_components_keep_their_connectivity() {
        let a = shapes::torus(1.0, 0.4, 10, 6);
        let b = shapes::icosphere(1.0, 1);
        let na = a.n_vertices() as u32;
        let mut positions = a.positions().to_vec();
        positions.extend(b.positions().iter().map(|&p| p + DVec3::new(4.0, 0.0, 0.0)));
        let mut triangles = Vec::new();
        let (ta, tb) = (a.triangles(), b.triangles());
        for i in 0..ta.len().max(tb.len()) {
            if let Some(t) = ta.get(i) {
                triangles.push(*t);
            }
            if let Some(t) = tb.get(i) {
                triangles.push(t.map(|v| v + na));
            }
        }
        let whole = TriMesh::new(positions, triangles).expect("two valid shapes");
        let parts = whole.split_components();
        assert_eq!(parts.len(), 2);
        let mut seen = vec![false; whole.n_faces()];
        for part in &parts {
            let m = &part.mesh;
            assert!(m.is_closed());
            assert_eq!(m.components().count, 1);
            for h in 0..m.n_halfedges() as u32 {
                let old = 3 * part.faces[(h / 3) as usize] + h % 3;
                assert_eq!(part.vertices[m.tail(h) as usize], whole.tail(old));
                let t = m.twin(h).expect("closed");
                let old_t = whole.twin(old).expect("closed");
                assert_eq!(3 * part.faces[(t / 3) as usize] + t % 3, old_t);
                assert_eq!(m.edge(h), m.edge(t));
            }
            for e in 0..m.n_edges() as u32 {
                assert_eq!(m.edge(m.edge_halfedge(e)), e);
            }
            for v in 0..m.n_vertices() as u32 {
                let ring: Vec<u32> = m.one_ring(v).map(|w| part.vertices[w as usize]).collect();
                let old: Vec<u32> = whole.one_ring(part.vertices[v as usize]).collect();
                assert_eq!(ring, old);
            }
            for &f in &part.faces {
                assert!(!seen[f as usize]);
                seen[f as usize] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(parts[0].mesh.genus(), 1);
        assert_eq!(parts[1].mesh.genus(), 0);
    }
}
