//! Reading and writing surface files.
//!
//! Readers produce a [`PolygonSoup`]; [`load`] then validates and repairs it into a
//! [`TriMesh`]. Supported: OBJ, OFF, PLY (ASCII, binary little and big endian) and STL
//! (ASCII and binary, vertices welded exactly). Writers: OBJ (groups and polylines) and
//! PLY (per-face properties), always atomically (temporary file, then rename).

use std::io::Write as _;
use std::path::Path;

use thiserror::Error;

use super::{MeshError, PolygonSoup, Repairs, TriMesh};

mod obj;
mod obj_write;
mod off;
mod ply;
mod ply_write;
mod stl;
mod text;

pub use obj_write::{ObjWriter, write_obj};
pub use ply_write::{PlyEncoding, PlyWriter};

/// A supported file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// STL, ASCII or binary.
    Stl,
}

impl Format {
    /// The format named by a path's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Format, ReadError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "obj" => Ok(Format::Obj),
            "off" => Ok(Format::Off),
            "ply" => Ok(Format::Ply),
            "stl" => Ok(Format::Stl),
            _ => Err(ReadError::UnsupportedFormat { extension: ext }),
        }
    }
}

/// Why a file could not be read into a polygon soup.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    /// The extension names no supported format.
    #[error("unsupported file type {extension:?} (expected .obj, .off, .ply or .stl)")]
    UnsupportedFormat {
        /// The extension found (lower case, may be empty).
        extension: String,
    },
    /// The file is empty.
    #[error("the file is empty")]
    EmptyFile,
    /// A line of a text format could not be parsed.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A header (PLY, OFF, binary STL) is malformed or inconsistent.
    #[error("invalid header: {0}")]
    Header(String),
    /// The file ends before the data its header announces.
    #[error("the file is truncated: {0}")]
    Truncated(String),
    /// A face of a text format refers to a vertex that does not exist (index as written
    /// in the file: 1-based or negative in OBJ, 0-based in OFF and PLY).
    #[error("line {line}: vertex index {index} is out of range ({vertices} vertices)")]
    IndexOutOfRange {
        /// 1-based line number.
        line: usize,
        /// The index as written.
        index: i64,
        /// The vertices it could refer to (for a negative OBJ index: those read so far).
        vertices: usize,
    },
    /// A face of a binary PLY refers to a vertex that does not exist.
    #[error("face {face}: vertex index {index} is out of range ({vertices} vertices)")]
    FaceIndexOutOfRange {
        /// 0-based face number.
        face: usize,
        /// The index as stored.
        index: i64,
        /// Number of vertices the header declares.
        vertices: usize,
    },
    /// A binary record is invalid (other than truncated).
    #[error("at byte {offset} of the data: {message}")]
    BinaryData {
        /// Offset from the start of the file of the record.
        offset: usize,
        /// What is wrong.
        message: String,
    },
}

/// Why [`load`] failed: the file could not be read, or its surface is invalid.
#[derive(Debug, Error)]
pub enum LoadError {
    /// Reading or parsing failed.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The surface is invalid.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// A validated mesh with what was repaired on the way.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The surface.
    pub mesh: TriMesh,
    /// What validation repaired.
    pub repairs: Repairs,
    /// The format it was read from.
    pub format: Format,
}

/// Reads a file into a polygon soup, choosing the reader by extension.
pub fn read_soup(path: &Path) -> Result<PolygonSoup, ReadError> {
    let format = Format::from_path(path)?;
    let bytes = std::fs::read(path)?;
    read_soup_bytes(&bytes, format)
}

/// Parses a file's bytes in the given format.
///
/// Never panics and never allocates more than a small multiple of `bytes.len()`,
/// whatever the input: counts announced by headers are checked against the bytes present.
pub fn read_soup_bytes(bytes: &[u8], format: Format) -> Result<PolygonSoup, ReadError> {
    if bytes.is_empty() {
        return Err(ReadError::EmptyFile);
    }
    match format {
        Format::Obj => obj::read(bytes),
        Format::Off => off::read(bytes),
        Format::Ply => ply::read(bytes),
        Format::Stl => stl::read(bytes),
    }
}

/// Reads, validates and repairs a surface file.
pub fn load(path: &Path) -> Result<LoadedMesh, LoadError> {
    let format = Format::from_path(path)?;
    // The file's bytes are freed before validation, which needs the most memory.
    let soup = read_soup(path)?;
    let (mesh, repairs) = TriMesh::from_soup(soup)?;
    Ok(LoadedMesh {
        mesh,
        repairs,
        format,
    })
}

/// Parses, validates and repairs a file's bytes in the given format (as [`load`] does
/// for a path).
pub fn load_bytes(bytes: &[u8], format: Format) -> Result<LoadedMesh, LoadError> {
    let soup = read_soup_bytes(bytes, format)?;
    let (mesh, repairs) = TriMesh::from_soup(soup)?;
    Ok(LoadedMesh {
        mesh,
        repairs,
        format,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a
/// rename, so a failed write never leaves a half-written file in place of a good one.
///
/// The temporary file is `.NAME.tmpPID-N` beside the target; it is synced to disk
/// before the rename and removed if anything fails. Written by hand rather than with
/// `tempfile`, whose files are created with mode 0600 (outputs should get the usual
/// permissions, as from `File::create`).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);

    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} does not name a file", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".tmp{}-{n}", std::process::id()));
        let tmp = dir.join(tmp_name);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp);
        let file = match file {
            Ok(f) => f,
            // Left over by a crashed run with our process id: try the next name.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        let result = fill_and_rename(file, &tmp, path, bytes);
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        return result;
    }
}

fn fill_and_rename(
    mut file: std::fs::File,
    tmp: &Path,
    path: &Path,
    bytes: &[u8],
) -> std::io::Result<()> {
    file.write_all(bytes)?;
    file.sync_all()?;
    drop(file);
    std::fs::rename(tmp, path)
}
