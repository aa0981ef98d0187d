//! Reading and writing surface files.
//!
//! Readers produce a [`PolygonSoup`]; [`load`] then validates and repairs it into a
//! [`TriMesh`]. Supported: OBJ, OFF, PLY (ASCII, binary little and big endian) and STL
//! (ASCII and binary, vertices welded exactly). Writers: OBJ (groups and polylines) and
//! PLY (per-face properties), always atomically (temporary file, then rename).

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::{MeshError, PolygonSoup, Repairs, TriMesh};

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
pub fn read_soup_bytes(bytes: &[u8], format: Format) -> Result<PolygonSoup, ReadError> {
    let _ = (bytes, format);
    todo!("readers")
}

/// Reads, validates and repairs a surface file.
pub fn load(path: &Path) -> Result<LoadedMesh, LoadError> {
    let format = Format::from_path(path)?;
    let soup = read_soup(path)?;
    let (mesh, repairs) = TriMesh::from_soup(soup)?;
    Ok(LoadedMesh {
        mesh,
        repairs,
        format,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a
/// rename, so a failed write never leaves a half-written file in place of a good one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let _ = (path, bytes, PathBuf::new());
    todo!("atomic write")
}
