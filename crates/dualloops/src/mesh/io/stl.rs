//! STL reader, ASCII and binary, with exact vertex welding.
//!
//! Hand-written rather than `stl_io`: binary STL is a fixed 50-byte record per triangle
//! (a few lines to read), `stl_io` would convert to f32 structures and index them with
//! its own welding that we would have to re-do for our counts, and its allocation from
//! the declared count would need guarding from outside anyway.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;

use super::ReadError;
use super::obj::fan;
use super::text::{Lines, is_space, parse_error, quote, three_coordinates, tokens};
use crate::mesh::{FaceOrigin, PolygonSoup};

const HEADER: usize = 80;
const RECORD: u64 = 50;

/// Parses an STL file, binary or ASCII.
pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, ReadError> {
    if bytes.iter().all(|&b| is_space(b) || b == b'\n') {
        return Err(ReadError::EmptyFile);
    }
    let declared = declared_triangles(bytes);
    // Size first: a binary file's free-form header may well start with "solid".
    if let Some(n) = declared
        && binary_size(n) == bytes.len() as u64
    {
        return Ok(read_binary(bytes, n));
    }
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid") && !bytes.contains(&0);
    if looks_ascii {
        return read_ascii(bytes);
    }
    match declared {
        Some(n) if binary_size(n) > bytes.len() as u64 => Err(ReadError::Truncated(format!(
            "the binary STL header declares {n} triangles ({} bytes), but the file has {} bytes",
            binary_size(n),
            bytes.len()
        ))),
        Some(n) => Err(ReadError::Header(format!(
            "the binary STL header declares {n} triangles ({} bytes), but the file has {} bytes",
            binary_size(n),
            bytes.len()
        ))),
        None => Err(ReadError::Header(
            "not an STL file: it neither starts with \"solid\" (ASCII) nor has the 84-byte \
             header of a binary STL"
                .into(),
        )),
    }
}

/// The triangle count of a binary header, if the file is long enough to have one.
fn declared_triangles(bytes: &[u8]) -> Option<u32> {
    let field = bytes.get(HEADER..HEADER + 4)?;
    Some(u32::from_le_bytes([field[0], field[1], field[2], field[3]]))
}

fn binary_size(n: u32) -> u64 {
    (HEADER as u64 + 4) + RECORD * u64::from(n)
}

/// Reads the records of a binary file whose size has been checked against `n`.
fn read_binary(bytes: &[u8], n: u32) -> PolygonSoup {
    let mut welder = Welder::with_capacity(3 * n as usize);
    let mut triangles = Vec::with_capacity(n as usize);
    for record in bytes[HEADER + 4..].chunks_exact(RECORD as usize) {
        // 12 bytes of normal (ignored: recomputed from the corners), 3 corners, 2 spare.
        let corner = |k: usize| {
            let at = 12 + 12 * k;
            let f = |i: usize| {
                let b = &record[at + 4 * i..at + 4 * i + 4];
                f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            };
            DVec3::new(f(0), f(1), f(2))
        };
        triangles.push([0, 1, 2].map(|k| welder.index(corner(k))));
    }
    welder.into_soup(triangles, Vec::new())
}

/// Reads `solid` / `facet` / `outer loop` / `vertex` / `endloop` / `endfacet` /
/// `endsolid`; facets with more than three vertices are fan-triangulated.
fn read_ascii(bytes: &[u8]) -> Result<PolygonSoup, ReadError> {
    let mut welder = Welder::with_capacity(0);
    // Triangles and origins only; the welder holds the positions.
    let mut soup = PolygonSoup::default();
    let mut facet: Option<(usize, Vec<u32>)> = None;
    let mut facets = 0usize;
    for (number, line) in Lines::new(bytes) {
        let mut words = tokens(line);
        let Some(keyword) = words.next() else {
            continue;
        };
        match (keyword, &mut facet) {
            (b"solid" | b"endsolid", None) => {}
            (b"facet", None) => facet = Some((number, Vec::new())),
            (b"outer" | b"endloop", Some(_)) => {}
            (b"vertex", Some((_, corners))) => {
                let [x, y, z] = three_coordinates(words, number, "vertex")?;
                corners.push(welder.index(DVec3::new(x, y, z)));
            }
            (b"endfacet", Some((start, corners))) => {
                if corners.len() < 3 {
                    return Err(parse_error(
                        number,
                        format!("a facet needs at least 3 vertices, found {}", corners.len()),
                    ));
                }
                let origin = FaceOrigin {
                    face: facets,
                    line: Some(*start),
                };
                fan(corners, origin, &mut soup);
                facets += 1;
                facet = None;
            }
            (other, _) => {
                return Err(parse_error(
                    number,
                    format!("unexpected {} in ASCII STL", quote(other)),
                ));
            }
        }
    }
    if let Some((start, _)) = facet {
        return Err(ReadError::Truncated(format!(
            "the file ends inside the facet that starts on line {start}"
        )));
    }
    Ok(welder.into_soup(soup.triangles, soup.origins))
}

/// Merges corners with bitwise-equal coordinates into one vertex, in order of first use.
struct Welder {
    index: HashMap<[u64; 3], u32, BuildHasherDefault<MixHasher>>,
    positions: Vec<DVec3>,
    corners: usize,
}

impl Welder {
    fn with_capacity(corners: usize) -> Self {
        // STL meshes have about six corners per distinct vertex.
        let vertices = corners / 4;
        Welder {
            index: HashMap::with_capacity_and_hasher(vertices, Default::default()),
            positions: Vec::with_capacity(vertices),
            corners: 0,
        }
    }

    fn index(&mut self, p: DVec3) -> u32 {
        self.corners += 1;
        // +0.0 turns -0.0 into 0.0, so the two zeros weld (they are the same point).
        let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
        let next = self.positions.len() as u32;
        let index = *self.index.entry(key).or_insert(next);
        if index == next {
            self.positions.push(p);
        }
        index
    }

    fn into_soup(self, triangles: Vec<[u32; 3]>, origins: Vec<FaceOrigin>) -> PolygonSoup {
        PolygonSoup {
            welded_vertices: self.corners - self.positions.len(),
            positions: self.positions,
            triangles,
            origins,
        }
    }
}

/// A fast multiplicative hasher for the welding keys (SipHash's protection against
/// crafted collisions costs a factor of several here, and the worst case of a crafted
/// file is only a slow load).
#[derive(Default)]
struct MixHasher(u64);

impl Hasher for MixHasher {
    fn finish(&self) -> u64 {
        // Murmur3's finaliser: coordinates converted from f32 have 29 zero low bits, and
        // the table picks buckets from the low bits of the hash.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    #[inline]
    fn write_u64(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_usize(&mut self, word: usize) {
        self.write_u64(word as u64);
    }
}
