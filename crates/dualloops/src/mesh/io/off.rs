//! Object File Format (OFF) reader.
//!
//! Read line by line, as most OFF writers lay it out: one vertex per line (values after
//! x y z, such as colours of `COFF` or normals of `NOFF`, are ignored) and one face per
//! line (`n i0 .. in-1`, then optional colour values).

use glam::DVec3;

use super::ReadError;
use super::obj::fan;
use super::text::{
    Lines, capped_capacity, is_blank, parse_error, parse_i64, quote, strip_comment,
    three_coordinates, tokens,
};
use crate::mesh::{FaceOrigin, PolygonSoup};

/// The smallest vertex line, `0 0 0\n`, and face line, `3 0 1 2\n`, in bytes.
const MIN_VERTEX_BYTES: u64 = 6;
const MIN_FACE_BYTES: u64 = 8;

/// Parses an OFF file.
pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, ReadError> {
    let mut lines = Lines::new(bytes)
        .map(|(n, line)| (n, strip_comment(line)))
        .filter(|(_, line)| !is_blank(line));
    let Some((first_line, first)) = lines.next() else {
        return Err(ReadError::EmptyFile);
    };
    let counts = header(first, first_line, &mut lines)?;
    let (n_vertices, n_faces) = counts;

    let mut soup = PolygonSoup::default();
    soup.positions.reserve(capped_capacity(
        n_vertices as u64,
        MIN_VERTEX_BYTES,
        bytes.len(),
    ));
    let face_capacity = capped_capacity(n_faces as u64, MIN_FACE_BYTES, bytes.len());
    soup.triangles.reserve(face_capacity);
    soup.origins.reserve(face_capacity);

    let truncated = |what: &str, found: usize| {
        ReadError::Truncated(format!(
            "the header announces {n_vertices} vertices and {n_faces} faces, but the file \
             ends after {found} {what}"
        ))
    };
    for i in 0..n_vertices {
        let (number, line) = lines.next().ok_or_else(|| truncated("vertices", i))?;
        let [x, y, z] = three_coordinates(tokens(line), number, "vertex")?;
        soup.positions.push(DVec3::new(x, y, z));
    }
    let mut polygon = Vec::new();
    for face in 0..n_faces {
        let (number, line) = lines.next().ok_or_else(|| truncated("faces", face))?;
        read_face(line, number, n_vertices, &mut polygon)?;
        fan(
            &polygon,
            FaceOrigin {
                face,
                line: Some(number),
            },
            &mut soup,
        );
    }
    if let Some((number, _)) = lines.next() {
        return Err(parse_error(
            number,
            format!(
                "unexpected data after the {n_faces} faces the header announces (are the \
                 header's counts right?)"
            ),
        ));
    }
    Ok(soup)
}

/// Reads the `OFF` keyword and the vertex and face counts, which may follow the keyword
/// on its line or stand on the next one. A file that starts directly with the counts is
/// accepted too.
fn header<'a>(
    first: &'a [u8],
    first_line: usize,
    lines: &mut impl Iterator<Item = (usize, &'a [u8])>,
) -> Result<(usize, usize), ReadError> {
    let mut words = tokens(first).peekable();
    let keyword = words.peek().copied().unwrap_or_default();
    if parse_i64(keyword).is_none() {
        check_keyword(keyword, first_line)?;
        words.next();
    }
    let rest: Vec<&[u8]> = words.collect();
    if rest
        .first()
        .is_some_and(|w| w.eq_ignore_ascii_case(b"BINARY"))
    {
        return Err(ReadError::Header(
            "binary OFF files are not supported".into(),
        ));
    }
    if !rest.is_empty() {
        return counts(&rest, first_line);
    }
    let (number, line) = lines.next().ok_or_else(|| {
        ReadError::Truncated("the file ends before the vertex and face counts".into())
    })?;
    counts(&tokens(line).collect::<Vec<_>>(), number)
}

/// Accepts `OFF` with the optional prefixes `ST`, `C` and `N` (texture coordinates,
/// colours, normals: extra vertex values we skip); refuses 4D and n-D variants.
fn check_keyword(keyword: &[u8], line: usize) -> Result<(), ReadError> {
    let upper = keyword.to_ascii_uppercase();
    let Some(prefix) = upper.strip_suffix(b"OFF") else {
        return Err(ReadError::Header(format!(
            "line {line}: expected the OFF keyword, found {}",
            quote(keyword)
        )));
    };
    if keyword.contains(&b'4') || keyword.contains(&b'n') {
        return Err(ReadError::Header(format!(
            "line {line}: {} is a 4D or n-dimensional OFF; only 3D is supported",
            quote(keyword)
        )));
    }
    let known = prefix
        .strip_prefix(b"ST")
        .unwrap_or(prefix)
        .iter()
        .all(|b| matches!(b, b'C' | b'N'));
    if !known {
        return Err(ReadError::Header(format!(
            "line {line}: unknown OFF variant {}",
            quote(keyword)
        )));
    }
    Ok(())
}

/// Parses `vertices faces [edges]`; the edge count is not needed and not checked.
fn counts(words: &[&[u8]], line: usize) -> Result<(usize, usize), ReadError> {
    if words.len() < 2 {
        return Err(parse_error(
            line,
            "expected the vertex and face counts (\"vertices faces edges\")",
        ));
    }
    let count = |w: &[u8], what: &str| {
        parse_i64(w)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| parse_error(line, format!("cannot parse {} as the {what}", quote(w))))
    };
    Ok((
        count(words[0], "vertex count")?,
        count(words[1], "face count")?,
    ))
}

/// Reads `n i0 .. in-1` into `polygon`, checking every index; values after the `n`
/// indices (a colour) are ignored.
fn read_face(
    line: &[u8],
    number: usize,
    n_vertices: usize,
    polygon: &mut Vec<u32>,
) -> Result<(), ReadError> {
    let mut words = tokens(line);
    let first = words.next().unwrap_or_default();
    let n = parse_i64(first).ok_or_else(|| {
        parse_error(
            number,
            format!(
                "cannot parse {} as the vertex count of a face (are the header's counts \
                 right?)",
                quote(first)
            ),
        )
    })?;
    if n < 3 {
        return Err(parse_error(
            number,
            format!("a face needs at least 3 vertices, found {n}"),
        ));
    }
    polygon.clear();
    for word in words.take(usize::try_from(n).unwrap_or(usize::MAX)) {
        let index = parse_i64(word).ok_or_else(|| {
            parse_error(
                number,
                format!("cannot parse {} as a vertex index in face", quote(word)),
            )
        })?;
        match u32::try_from(index) {
            Ok(i) if (i as usize) < n_vertices => polygon.push(i),
            _ => {
                return Err(ReadError::IndexOutOfRange {
                    line: number,
                    index,
                    vertices: n_vertices,
                });
            }
        }
    }
    if (polygon.len() as i64) < n {
        return Err(parse_error(
            number,
            format!(
                "the face announces {n} vertices but lists {}",
                polygon.len()
            ),
        ));
    }
    Ok(())
}
