//! Wavefront OBJ reader.
//!
//! Hand-written rather than `tobj`: `tobj` reports no line numbers, and exact messages
//! ("line 57: cannot parse "1.0x" as a number in vertex") are part of the contract. Only
//! `v` and `f` carry geometry; every other statement (a keyword made of letters, digits
//! and underscores) is accepted and ignored, and `#` starts a comment anywhere.

use glam::DVec3;

use super::ReadError;
use super::text::{Lines, parse_error, parse_i64, quote, strip_comment, three_coordinates, tokens};
use crate::mesh::{FaceOrigin, PolygonSoup};

/// Parses an OBJ file.
pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, ReadError> {
    let mut soup = PolygonSoup::default();
    let (vertex_lines, face_lines) = count_statements(bytes);
    soup.positions.reserve(vertex_lines);
    soup.triangles.reserve(face_lines);
    soup.origins.reserve(face_lines);

    let mut polygon = Vec::new();
    let mut statements = 0usize;
    let mut faces = 0usize;
    for (number, line) in Lines::new(bytes) {
        let line = strip_comment(line);
        let mut words = tokens(line);
        let Some(keyword) = words.next() else {
            continue;
        };
        statements += 1;
        match keyword {
            b"v" => {
                let [x, y, z] = three_coordinates(words, number, "vertex")?;
                soup.positions.push(DVec3::new(x, y, z));
            }
            b"f" => {
                polygon.clear();
                for word in words {
                    polygon.push(face_index(word, number, soup.positions.len())?);
                }
                if polygon.len() < 3 {
                    return Err(parse_error(
                        number,
                        format!("a face needs at least 3 vertices, found {}", polygon.len()),
                    ));
                }
                let origin = FaceOrigin {
                    face: faces,
                    line: Some(number),
                };
                fan(&polygon, origin, &mut soup);
                faces += 1;
            }
            // vt, vn, g, o, s, usemtl, mtllib, l, p, curv, ...: no triangle geometry.
            _ if is_identifier(keyword) => {}
            _ => {
                return Err(parse_error(
                    number,
                    format!("{} is not an OBJ statement", quote(keyword)),
                ));
            }
        }
    }
    if statements == 0 {
        return Err(ReadError::EmptyFile);
    }
    check_forward_references(&soup)?;
    Ok(soup)
}

/// Rough counts of `v` and `f` lines, to reserve the arrays once instead of growing
/// them (which would briefly hold up to twice the memory). Bounded by the file size.
fn count_statements(bytes: &[u8]) -> (usize, usize) {
    let (mut v, mut f) = (0, 0);
    for (_, line) in Lines::new(bytes) {
        match line {
            [b'v', b' ' | b'\t', ..] => v += 1,
            [b'f', b' ' | b'\t', ..] => f += 1,
            _ => {}
        }
    }
    (v, f)
}

/// An unknown statement made of letters, digits and underscores is some OBJ extension we
/// can ignore; anything else (binary noise, a stray number) means this is not an OBJ.
fn is_identifier(word: &[u8]) -> bool {
    word.first().is_some_and(u8::is_ascii_alphabetic)
        && word.iter().all(|&b| b.is_ascii_alphanumeric() || b == b'_')
}

/// Resolves one face corner (`i`, `i/t`, `i/t/n` or `i//n`) to a 0-based position index.
///
/// Negative indices count back from the last vertex read so far. Positive ones may refer
/// forward (some exporters write faces first); [`check_forward_references`] checks those
/// once all vertices are known.
fn face_index(word: &[u8], line: usize, vertices: usize) -> Result<u32, ReadError> {
    let index_part = word.split(|&b| b == b'/').next().unwrap_or(word);
    let index = parse_i64(index_part).ok_or_else(|| {
        parse_error(
            line,
            format!("cannot parse {} as a vertex index in face", quote(word)),
        )
    })?;
    let out_of_range = || ReadError::IndexOutOfRange {
        line,
        index,
        vertices,
    };
    let resolved = match index {
        0 => {
            return Err(parse_error(
                line,
                "vertex index 0 in face (OBJ indices start at 1; negative ones count back)",
            ));
        }
        i if i > 0 => i - 1,
        i => vertices as i64 + i,
    };
    if resolved < 0 {
        return Err(out_of_range());
    }
    u32::try_from(resolved).map_err(|_| out_of_range())
}

/// Fan-triangulates a polygon (v0, vi, vi+1), recording where each triangle came from.
pub(crate) fn fan(polygon: &[u32], origin: FaceOrigin, soup: &mut PolygonSoup) {
    for pair in polygon[1..].windows(2) {
        soup.triangles.push([polygon[0], pair[0], pair[1]]);
        soup.origins.push(origin);
    }
}

/// Reports the first face corner that refers past the last vertex of the file.
fn check_forward_references(soup: &PolygonSoup) -> Result<(), ReadError> {
    let n = soup.positions.len();
    let bad = soup
        .triangles
        .iter()
        .zip(&soup.origins)
        .find_map(|(tri, origin)| tri.iter().find(|&&i| i as usize >= n).map(|&i| (i, origin)));
    match bad {
        Some((index, origin)) => Err(ReadError::IndexOutOfRange {
            line: origin.line.unwrap_or(0),
            index: i64::from(index) + 1,
            vertices: n,
        }),
        None => Ok(()),
    }
}
