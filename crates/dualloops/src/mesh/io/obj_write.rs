//! OBJ writing: a small builder for the pipeline's outputs (surfaces grouped by patch,
//! loops and arcs as polylines, points) and a one-call writer for a [`TriMesh`].

use std::io::Write as _;
use std::path::Path;

use glam::DVec3;

use super::write_atomic;
use crate::mesh::TriMesh;

/// Builds a Wavefront OBJ file in memory, statement by statement.
///
/// Vertex indices given to [`face`](Self::face), [`polyline`](Self::polyline) and
/// [`point`](Self::point) are 0-based indices of the vertices added to this writer
/// (they are written 1-based, as OBJ wants); they are not checked. Coordinates are
/// written in the shortest form that reads back to the same `f64`.
///
/// ```
/// use dualloops::DVec3;
/// use dualloops::mesh::io::ObjWriter;
///
/// let mut obj = ObjWriter::new();
/// obj.comment("one loop");
/// let a = obj.vertex(DVec3::new(0.0, 0.0, 0.0));
/// let b = obj.vertex(DVec3::new(1.0, 0.0, 0.0));
/// let c = obj.vertex(DVec3::new(0.0, 1.0, 0.0));
/// obj.object("loop_0").polyline(&[a, b, c, a]);
/// let text = String::from_utf8(obj.finish()).unwrap();
/// assert!(text.ends_with("o loop_0\nl 1 2 3 1\n"));
/// ```
#[derive(Debug, Clone, Default)]
pub struct ObjWriter {
    out: Vec<u8>,
    vertices: u32,
}

impl ObjWriter {
    /// An empty file.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a comment; each line of `text` becomes its own `#` line.
    pub fn comment(&mut self, text: &str) -> &mut Self {
        for line in text.lines() {
            self.out.extend_from_slice(b"# ");
            self.out.extend_from_slice(line.as_bytes());
            self.out.push(b'\n');
        }
        if text.is_empty() {
            self.out.extend_from_slice(b"#\n");
        }
        self
    }

    /// Adds a vertex and returns its 0-based index.
    pub fn vertex(&mut self, p: DVec3) -> u32 {
        self.out.push(b'v');
        for c in p.to_array() {
            self.out.push(b' ');
            push_f64(&mut self.out, c);
        }
        self.out.push(b'\n');
        self.vertices += 1;
        self.vertices - 1
    }

    /// Adds vertices and returns the 0-based index of the first.
    pub fn vertices(&mut self, points: &[DVec3]) -> u32 {
        let first = self.vertices;
        for &p in points {
            self.vertex(p);
        }
        first
    }

    /// Number of vertices added so far.
    pub fn vertex_count(&self) -> u32 {
        self.vertices
    }

    /// Adds a face (a triangle or any polygon of at least 3 corners).
    pub fn face(&mut self, corners: &[u32]) -> &mut Self {
        self.indexed(b'f', corners)
    }

    /// Adds triangles whose indices are relative to vertex `base` (e.g. the value
    /// [`vertices`](Self::vertices) returned).
    pub fn triangles(&mut self, base: u32, triangles: &[[u32; 3]]) -> &mut Self {
        for t in triangles {
            self.face(&t.map(|i| base + i));
        }
        self
    }

    /// Adds a mesh's vertices and triangles; returns the index of its first vertex.
    pub fn mesh(&mut self, mesh: &TriMesh) -> u32 {
        let base = self.vertices(mesh.positions());
        self.triangles(base, mesh.triangles());
        base
    }

    /// Starts a group: the faces after it belong to `name` (whitespace becomes `_`).
    pub fn group(&mut self, name: &str) -> &mut Self {
        self.named(b'g', name)
    }

    /// Starts an object named `name` (whitespace becomes `_`).
    pub fn object(&mut self, name: &str) -> &mut Self {
        self.named(b'o', name)
    }

    /// Adds a polyline (`l`) through the given vertices; repeat the first index at the end
    /// for a closed loop.
    pub fn polyline(&mut self, vertices: &[u32]) -> &mut Self {
        self.indexed(b'l', vertices)
    }

    /// Adds a point element (`p`) for one vertex.
    pub fn point(&mut self, vertex: u32) -> &mut Self {
        self.indexed(b'p', &[vertex])
    }

    /// The file's bytes.
    pub fn finish(self) -> Vec<u8> {
        self.out
    }

    /// Writes the file atomically (see [`write_atomic`]).
    pub fn write(self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, &self.out)
    }

    fn indexed(&mut self, keyword: u8, indices: &[u32]) -> &mut Self {
        self.out.push(keyword);
        for &i in indices {
            // Writing into a Vec cannot fail.
            let _ = write!(self.out, " {}", u64::from(i) + 1);
        }
        self.out.push(b'\n');
        self
    }

    fn named(&mut self, keyword: u8, name: &str) -> &mut Self {
        self.out.push(keyword);
        self.out.push(b' ');
        self.out.extend_from_slice(sanitize_name(name).as_bytes());
        self.out.push(b'\n');
        self
    }
}

/// Writes a mesh as an OBJ file (vertices and triangles only), atomically.
pub fn write_obj(path: &Path, mesh: &TriMesh) -> std::io::Result<()> {
    let mut obj = ObjWriter::new();
    obj.comment(&format!(
        "written by dualloops: {} vertices, {} triangles",
        mesh.n_vertices(),
        mesh.n_faces()
    ));
    obj.mesh(mesh);
    obj.write(path)
}

/// A name as one whitespace-free token, as OBJ and PLY need them.
pub(crate) fn sanitize_name(name: &str) -> String {
    if name.is_empty() {
        return "_".to_string();
    }
    name.chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// Appends the shortest decimal form of `x` that parses back to exactly `x` (`Debug`
/// switches to exponent notation for very large or small values, unlike `Display`,
/// which would print 1e-300 with 300 zeros).
pub(crate) fn push_f64(out: &mut Vec<u8>, x: f64) {
    let _ = write!(out, "{x:?}");
}
