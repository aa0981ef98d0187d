//! PLY writing: a [`TriMesh`] with optional per-face integer properties and colours.

use std::io::{Error, ErrorKind, Write as _};
use std::path::Path;

use super::obj_write::push_f64;
use super::write_atomic;
use crate::mesh::TriMesh;

/// How a PLY file stores its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// Text, one element per line: readable, about three times larger.
    Ascii,
    /// Binary little endian: compact and exact (positions as `double`).
    #[default]
    BinaryLittleEndian,
}

/// Writes a mesh as PLY, with optional per-face properties.
///
/// Positions are written as `double` (bitwise exact in binary, shortest round-trip
/// decimals in ASCII), faces as `list uchar int vertex_indices`, then each integer
/// property in the order added, then `red green blue` if colours were given.
///
/// ```
/// use dualloops::mesh::{TriMesh, io::PlyWriter};
/// use dualloops::DVec3;
///
/// let mesh = TriMesh::new(
///     vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
///     vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
/// ).unwrap();
/// let patch = [0, 0, 1, 1];
/// let colour = [[255, 0, 0], [255, 0, 0], [0, 0, 255], [0, 0, 255]];
/// let bytes = PlyWriter::new(&mesh)
///     .face_property_i32("patch", &patch)
///     .face_colors(&colour)
///     .to_bytes()
///     .unwrap();
/// assert!(bytes.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
/// ```
#[derive(Debug, Clone)]
pub struct PlyWriter<'a> {
    mesh: &'a TriMesh,
    encoding: PlyEncoding,
    comments: Vec<String>,
    int_properties: Vec<(String, &'a [i32])>,
    colors: Option<&'a [[u8; 3]]>,
}

impl<'a> PlyWriter<'a> {
    /// A binary little-endian writer for `mesh` with no extra properties.
    pub fn new(mesh: &'a TriMesh) -> Self {
        PlyWriter {
            mesh,
            encoding: PlyEncoding::default(),
            comments: Vec::new(),
            int_properties: Vec::new(),
            colors: None,
        }
    }

    /// Chooses the encoding.
    pub fn encoding(mut self, encoding: PlyEncoding) -> Self {
        self.encoding = encoding;
        self
    }

    /// Shorthand for ASCII encoding.
    pub fn ascii(self) -> Self {
        self.encoding(PlyEncoding::Ascii)
    }

    /// Adds a header comment (one per line of `text`).
    pub fn comment(mut self, text: &str) -> Self {
        self.comments.extend(text.lines().map(str::to_owned));
        self
    }

    /// Adds a per-face `int` property; `values` needs one entry per face.
    pub fn face_property_i32(mut self, name: &str, values: &'a [i32]) -> Self {
        self.int_properties.push((name.to_owned(), values));
        self
    }

    /// Adds per-face colours (`uchar red green blue`); one entry per face.
    pub fn face_colors(mut self, rgb: &'a [[u8; 3]]) -> Self {
        self.colors = Some(rgb);
        self
    }

    /// The file's bytes; fails (`InvalidInput`) if a property has the wrong number of
    /// values or a name that is empty, contains whitespace or is used twice.
    pub fn to_bytes(&self) -> std::io::Result<Vec<u8>> {
        self.check()?;
        let mut out = self.header();
        match self.encoding {
            PlyEncoding::Ascii => self.ascii_body(&mut out),
            PlyEncoding::BinaryLittleEndian => self.binary_body(&mut out),
        }
        Ok(out)
    }

    /// Writes the file atomically (see [`write_atomic`]).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, &self.to_bytes()?)
    }

    fn check(&self) -> std::io::Result<()> {
        let faces = self.mesh.n_faces();
        let invalid = |message: String| Err(Error::new(ErrorKind::InvalidInput, message));
        let mut names: Vec<&str> = vec!["vertex_indices", "red", "green", "blue"];
        for (name, values) in &self.int_properties {
            if name.is_empty() || name.chars().any(|c| c.is_whitespace() || c.is_control()) {
                return invalid(format!("invalid PLY property name {name:?}"));
            }
            if names.contains(&name.as_str()) {
                return invalid(format!("PLY face property {name:?} is given twice"));
            }
            names.push(name);
            if values.len() != faces {
                return invalid(format!(
                    "face property {name:?} has {} values but the mesh has {faces} faces",
                    values.len()
                ));
            }
        }
        if let Some(rgb) = self.colors
            && rgb.len() != faces
        {
            return invalid(format!(
                "{} face colours given but the mesh has {faces} faces",
                rgb.len()
            ));
        }
        Ok(())
    }

    fn header(&self) -> Vec<u8> {
        let mut h = String::from("ply\n");
        h += match self.encoding {
            PlyEncoding::Ascii => "format ascii 1.0\n",
            PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
        };
        for c in &self.comments {
            h += &format!("comment {c}\n");
        }
        h += &format!("element vertex {}\n", self.mesh.n_vertices());
        h += "property double x\nproperty double y\nproperty double z\n";
        h += &format!("element face {}\n", self.mesh.n_faces());
        h += "property list uchar int vertex_indices\n";
        for (name, _) in &self.int_properties {
            h += &format!("property int {name}\n");
        }
        if self.colors.is_some() {
            h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        }
        h += "end_header\n";
        h.into_bytes()
    }

    fn binary_body(&self, out: &mut Vec<u8>) {
        let extra = 4 * self.int_properties.len() + if self.colors.is_some() { 3 } else { 0 };
        out.reserve(24 * self.mesh.n_vertices() + (13 + extra) * self.mesh.n_faces());
        for p in self.mesh.positions() {
            for c in p.to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        for (f, tri) in self.mesh.triangles().iter().enumerate() {
            out.push(3);
            for &i in tri {
                // Vertex counts are below i32::MAX (TriMesh caps them at u32::MAX / 3).
                out.extend_from_slice(&(i as i32).to_le_bytes());
            }
            for (_, values) in &self.int_properties {
                out.extend_from_slice(&values[f].to_le_bytes());
            }
            if let Some(rgb) = self.colors {
                out.extend_from_slice(&rgb[f]);
            }
        }
    }

    fn ascii_body(&self, out: &mut Vec<u8>) {
        for p in self.mesh.positions() {
            push_f64(out, p.x);
            out.push(b' ');
            push_f64(out, p.y);
            out.push(b' ');
            push_f64(out, p.z);
            out.push(b'\n');
        }
        for (f, [a, b, c]) in self.mesh.triangles().iter().enumerate() {
            // Writing into a Vec cannot fail.
            let _ = write!(out, "3 {a} {b} {c}");
            for (_, values) in &self.int_properties {
                let _ = write!(out, " {}", values[f]);
            }
            if let Some(rgb) = self.colors {
                let [r, g, b] = rgb[f];
                let _ = write!(out, " {r} {g} {b}");
            }
            out.push(b'\n');
        }
    }
}
