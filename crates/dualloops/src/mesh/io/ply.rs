//! Stanford PLY reader: ASCII, binary little endian and binary big endian.
//!
//! Hand-written rather than `ply-rs-bw`: that crate builds a `LinkedHashMap` of boxed
//! property values for every element (one map per vertex and per face, several times
//! slower and far more memory than the flat arrays we need), and it preallocates from the
//! header's counts, so a header announcing `element vertex 4000000000` cannot be guarded
//! from outside. Here the header is parsed first, every declared count is checked against
//! the bytes that actually follow it, and only then are the arrays reserved.

use glam::DVec3;

use super::ReadError;
use super::text::{Lines, capped_capacity, coordinate, parse_error, parse_i64, quote, tokens};
use crate::mesh::{FaceOrigin, PolygonSoup};

/// A scalar property type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// A property's type: one scalar, or a list of scalars preceded by its length.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// What a property means to us.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coordinate(usize),
    Indices,
}

#[derive(Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
    role: Role,
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    properties: Vec<Property>,
}

impl Element {
    /// The fewest bytes one instance can take in binary: fixed scalars plus list counts.
    fn min_binary_size(&self) -> u64 {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size() as u64,
                Kind::List { count, .. } => count.size() as u64,
            })
            .sum()
    }

    fn has_lists(&self) -> bool {
        self.properties
            .iter()
            .any(|p| matches!(p.kind, Kind::List { .. }))
    }

    fn label(&self) -> String {
        String::from_utf8_lossy(&self.name).into_owned()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Number of header lines, so ASCII body line numbers are file line numbers.
    lines: usize,
    /// Where the body starts.
    body: usize,
}

/// Parses a PLY file.
pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, ReadError> {
    if bytes
        .iter()
        .all(|&b| super::text::is_space(b) || b == b'\n')
    {
        return Err(ReadError::EmptyFile);
    }
    let mut header = parse_header(bytes)?;
    assign_roles(&mut header)?;
    let body = &bytes[header.body..];
    check_counts(&header, body.len())?;
    let n_vertices = header
        .elements
        .iter()
        .find(|e| e.name == b"vertex")
        .map_or(0, |e| e.count as usize);
    let n_faces = header
        .elements
        .iter()
        .find(|e| e.name == b"face")
        .map_or(0, |e| e.count);
    let mut soup = PolygonSoup::default();
    // Counts are checked against the body, so these reservations are bounded by its size
    // (a real face takes at least 4 binary bytes or 8 ASCII characters).
    soup.positions.reserve(n_vertices);
    let min_face = if header.encoding == Encoding::Ascii {
        8
    } else {
        4
    };
    let faces = capped_capacity(n_faces, min_face, body.len());
    soup.triangles.reserve(faces);
    soup.origins.reserve(faces);
    match header.encoding {
        Encoding::Ascii => read_ascii(&header, body, n_vertices, &mut soup)?,
        big_or_little => read_binary(
            &header,
            body,
            big_or_little == Encoding::BigEndian,
            n_vertices,
            &mut soup,
        )?,
    }
    Ok(soup)
}

// ------------------------------------------------------------------------- header

fn header_error(line: usize, message: impl std::fmt::Display) -> ReadError {
    ReadError::Header(format!("line {line}: {message}"))
}

fn parse_header(bytes: &[u8]) -> Result<Header, ReadError> {
    let mut lines = Lines::new(bytes);
    let magic = lines.next().map(|(_, l)| l.trim_ascii_end());
    if magic != Some(b"ply") {
        return Err(ReadError::Header(
            "not a PLY file: the first line is not \"ply\"".into(),
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (number, line) in lines.by_ref() {
        let words: Vec<&[u8]> = tokens(line).collect();
        match words.first().copied() {
            None | Some(b"comment" | b"obj_info") => {}
            Some(b"format") => encoding = Some(parse_format(&words, number)?),
            Some(b"element") => elements.push(parse_element(&words, number)?),
            Some(b"property") => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| header_error(number, "a property comes before any element"))?;
                element.properties.push(parse_property(&words, number)?);
            }
            Some(b"end_header") => {
                let encoding =
                    encoding.ok_or_else(|| ReadError::Header("no format line".to_string()))?;
                return Ok(Header {
                    encoding,
                    elements,
                    lines: number,
                    body: bytes.len() - lines.rest().len(),
                });
            }
            Some(other) => {
                return Err(header_error(
                    number,
                    format!("unknown header keyword {}", quote(other)),
                ));
            }
        }
    }
    Err(ReadError::Header(
        "the header has no end_header line".to_string(),
    ))
}

fn parse_format(words: &[&[u8]], line: usize) -> Result<Encoding, ReadError> {
    let encoding = match words.get(1).copied() {
        Some(b"ascii") => Encoding::Ascii,
        Some(b"binary_little_endian") => Encoding::LittleEndian,
        Some(b"binary_big_endian") => Encoding::BigEndian,
        Some(other) => {
            return Err(header_error(
                line,
                format!(
                    "unknown format {} (expected ascii, binary_little_endian or \
                     binary_big_endian)",
                    quote(other)
                ),
            ));
        }
        None => return Err(header_error(line, "the format line names no format")),
    };
    if words.get(2).copied() != Some(b"1.0") {
        return Err(header_error(line, "unsupported PLY version (expected 1.0)"));
    }
    Ok(encoding)
}

fn parse_element(words: &[&[u8]], line: usize) -> Result<Element, ReadError> {
    let (Some(name), Some(count)) = (words.get(1), words.get(2)) else {
        return Err(header_error(line, "expected \"element NAME COUNT\""));
    };
    let count = parse_i64(count)
        .and_then(|c| u64::try_from(c).ok())
        .ok_or_else(|| {
            header_error(
                line,
                format!("cannot parse {} as an element count", quote(count)),
            )
        })?;
    Ok(Element {
        name: name.to_vec(),
        count,
        properties: Vec::new(),
    })
}

fn parse_property(words: &[&[u8]], line: usize) -> Result<Property, ReadError> {
    let scalar = |w: Option<&&[u8]>| {
        let w = w.copied().unwrap_or_default();
        Scalar::from_name(w)
            .ok_or_else(|| header_error(line, format!("unknown property type {}", quote(w))))
    };
    let (kind, name) = if words.get(1).copied() == Some(b"list") {
        let count = scalar(words.get(2))?;
        let item = scalar(words.get(3))?;
        if !count.is_integer() {
            return Err(header_error(
                line,
                "a list's length type must be an integer type",
            ));
        }
        (Kind::List { count, item }, words.get(4))
    } else {
        (Kind::Scalar(scalar(words.get(1))?), words.get(2))
    };
    let name = name.ok_or_else(|| header_error(line, "the property has no name"))?;
    Ok(Property {
        name: name.to_vec(),
        kind,
        role: Role::Skip,
    })
}

/// Marks the vertex coordinates and the face index list; everything else is skipped.
fn assign_roles(header: &mut Header) -> Result<(), ReadError> {
    for name in [&b"vertex"[..], b"face"] {
        if header.elements.iter().filter(|e| e.name == name).count() > 1 {
            return Err(ReadError::Header(format!(
                "the header declares more than one {} element",
                quote(name)
            )));
        }
    }
    let mut seen_vertex = false;
    for element in &mut header.elements {
        match element.name.as_slice() {
            b"vertex" => {
                seen_vertex = true;
                for (axis, name) in [b"x", b"y", b"z"].iter().enumerate() {
                    let p = element
                        .properties
                        .iter_mut()
                        .find(|p| p.name == *name && matches!(p.kind, Kind::Scalar(_)))
                        .ok_or_else(|| {
                            ReadError::Header(format!(
                                "the vertex element has no scalar property {}",
                                quote(*name)
                            ))
                        })?;
                    p.role = Role::Coordinate(axis);
                }
            }
            b"face" => {
                let p = element
                    .properties
                    .iter_mut()
                    .find(|p| p.name == b"vertex_indices" || p.name == b"vertex_index")
                    .ok_or_else(|| {
                        ReadError::Header("the face element has no vertex_indices list".to_string())
                    })?;
                match p.kind {
                    Kind::List { item, .. } if item.is_integer() => p.role = Role::Indices,
                    _ => {
                        return Err(ReadError::Header(
                            "the face element's vertex_indices must be a list of integers"
                                .to_string(),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    if !seen_vertex {
        return Err(ReadError::Header(
            "the header declares no vertex element".into(),
        ));
    }
    Ok(())
}

/// Refuses a header whose element counts cannot fit in the bytes after it, before any
/// allocation: each binary instance needs at least its fixed-size part, each ASCII
/// property value at least one character and a separator.
fn check_counts(header: &Header, body_len: usize) -> Result<(), ReadError> {
    let mut needed: u128 = 0;
    for element in &header.elements {
        let per = match header.encoding {
            Encoding::Ascii => 2 * element.properties.len() as u64,
            _ => element.min_binary_size(),
        };
        needed += u128::from(element.count) * u128::from(per);
        // The last ASCII value may lack its separator.
        let slack = u128::from(header.encoding == Encoding::Ascii);
        if needed > body_len as u128 + slack {
            return Err(ReadError::Truncated(format!(
                "the header declares {} {} elements (at least {per} bytes each), but only \
                 {body_len} bytes follow the header",
                element.count,
                element.label(),
            )));
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------- binary

/// A read position in a binary body.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl Cursor<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let chunk = self.bytes.get(self.pos..self.pos + N)?;
        self.pos += N;
        let mut out = [0u8; N];
        out.copy_from_slice(chunk);
        if self.big_endian {
            out.reverse();
        }
        Some(out)
    }

    /// Reads a scalar as f64 (exact for every PLY type).
    #[inline]
    fn float(&mut self, ty: Scalar) -> Option<f64> {
        Some(match ty {
            Scalar::F32 => f64::from(f32::from_le_bytes(self.take()?)),
            Scalar::F64 => f64::from_le_bytes(self.take()?),
            _ => self.int(ty)? as f64,
        })
    }

    /// Reads a scalar as an integer (floats are refused by the header checks).
    #[inline]
    fn int(&mut self, ty: Scalar) -> Option<i64> {
        Some(match ty {
            Scalar::I8 => i64::from(i8::from_le_bytes(self.take()?)),
            Scalar::U8 => i64::from(u8::from_le_bytes(self.take()?)),
            Scalar::I16 => i64::from(i16::from_le_bytes(self.take()?)),
            Scalar::U16 => i64::from(u16::from_le_bytes(self.take()?)),
            Scalar::I32 => i64::from(i32::from_le_bytes(self.take()?)),
            Scalar::U32 => i64::from(u32::from_le_bytes(self.take()?)),
            Scalar::F32 => f32::from_le_bytes(self.take()?) as i64,
            Scalar::F64 => f64::from_le_bytes(self.take()?) as i64,
        })
    }

    /// Skips `n` bytes, or fails if fewer remain.
    #[inline]
    fn skip(&mut self, n: u64) -> Option<()> {
        let end = (self.pos as u64).checked_add(n)?;
        if end > self.bytes.len() as u64 {
            return None;
        }
        self.pos = end as usize;
        Some(())
    }
}

fn read_binary(
    header: &Header,
    body: &[u8],
    big_endian: bool,
    n_vertices: usize,
    soup: &mut PolygonSoup,
) -> Result<(), ReadError> {
    let mut cursor = Cursor {
        bytes: body,
        pos: 0,
        big_endian,
    };
    let mut polygon = Vec::new();
    let mut faces = 0usize;
    for element in &header.elements {
        let truncated = |i: u64| {
            ReadError::Truncated(format!(
                "the data ends in {} {i} of {}",
                element.label(),
                element.count
            ))
        };
        let interesting = element.properties.iter().any(|p| p.role != Role::Skip);
        if !interesting && !element.has_lists() {
            // Fixed-size records we do not need: one jump (checked against the size above).
            cursor
                .skip(element.count * element.min_binary_size())
                .ok_or_else(|| {
                    ReadError::Truncated(format!(
                        "the data ends inside the {} elements",
                        element.label()
                    ))
                })?;
            continue;
        }
        for i in 0..element.count {
            let start = header.body + cursor.pos;
            let mut xyz = [0.0; 3];
            for property in &element.properties {
                match (property.kind, property.role) {
                    (Kind::Scalar(ty), Role::Coordinate(axis)) => {
                        xyz[axis] = cursor.float(ty).ok_or_else(|| truncated(i))?;
                    }
                    (Kind::Scalar(ty), _) => {
                        cursor.skip(ty.size() as u64).ok_or_else(|| truncated(i))?;
                    }
                    (Kind::List { count, item }, role) => {
                        let n = cursor.int(count).ok_or_else(|| truncated(i))?;
                        let n = u64::try_from(n).map_err(|_| {
                            binary_error(
                                start,
                                format!("{} {i}: negative list length {n}", element.label()),
                            )
                        })?;
                        if role == Role::Indices {
                            read_binary_face(&mut cursor, item, n, n_vertices, &mut polygon)
                                .map_err(|e| e.locate(start, faces, n_vertices, truncated(i)))?;
                            super::obj::fan(
                                &polygon,
                                FaceOrigin {
                                    face: faces,
                                    line: None,
                                },
                                soup,
                            );
                        } else {
                            cursor
                                .skip(n.saturating_mul(item.size() as u64))
                                .ok_or_else(|| truncated(i))?;
                        }
                    }
                }
            }
            if element.name == b"vertex" {
                soup.positions.push(DVec3::from_array(xyz));
            } else if element.name == b"face" {
                faces += 1;
            }
        }
    }
    Ok(())
}

/// What can go wrong inside one binary face, located by the caller.
enum FaceProblem {
    Truncated,
    TooFew(u64),
    OutOfRange(i64),
}

impl FaceProblem {
    fn locate(
        self,
        offset: usize,
        face: usize,
        vertices: usize,
        truncated: ReadError,
    ) -> ReadError {
        match self {
            FaceProblem::Truncated => truncated,
            FaceProblem::TooFew(n) => binary_error(
                offset,
                format!("face {face}: a face needs at least 3 vertices, found {n}"),
            ),
            FaceProblem::OutOfRange(index) => ReadError::FaceIndexOutOfRange {
                face,
                index,
                vertices,
            },
        }
    }
}

fn read_binary_face(
    cursor: &mut Cursor<'_>,
    item: Scalar,
    n: u64,
    n_vertices: usize,
    polygon: &mut Vec<u32>,
) -> Result<(), FaceProblem> {
    if n < 3 {
        return Err(FaceProblem::TooFew(n));
    }
    // The indices must be there before we reserve room for them.
    if n.saturating_mul(item.size() as u64) > (cursor.bytes.len() - cursor.pos) as u64 {
        return Err(FaceProblem::Truncated);
    }
    polygon.clear();
    for _ in 0..n {
        let index = cursor.int(item).ok_or(FaceProblem::Truncated)?;
        match u32::try_from(index) {
            Ok(i) if (i as usize) < n_vertices => polygon.push(i),
            _ => return Err(FaceProblem::OutOfRange(index)),
        }
    }
    Ok(())
}

fn binary_error(offset: usize, message: String) -> ReadError {
    ReadError::BinaryData { offset, message }
}

// ------------------------------------------------------------------------- ASCII

/// The tokens of an ASCII body with their line numbers.
struct AsciiTokens<'a> {
    lines: Lines<'a>,
    line_offset: usize,
    line: usize,
    rest: &'a [u8],
}

impl<'a> AsciiTokens<'a> {
    #[inline]
    fn next(&mut self) -> Option<(usize, &'a [u8])> {
        loop {
            let start = self.rest.iter().position(|&b| !super::text::is_space(b));
            if let Some(start) = start {
                let rest = &self.rest[start..];
                let end = rest
                    .iter()
                    .position(|&b| super::text::is_space(b))
                    .unwrap_or(rest.len());
                self.rest = &rest[end..];
                return Some((self.line, &rest[..end]));
            }
            let (number, line) = self.lines.next()?;
            self.line = number + self.line_offset;
            self.rest = line;
        }
    }
}

fn read_ascii(
    header: &Header,
    body: &[u8],
    n_vertices: usize,
    soup: &mut PolygonSoup,
) -> Result<(), ReadError> {
    let mut words = AsciiTokens {
        lines: Lines::new(body),
        line_offset: header.lines,
        line: header.lines,
        rest: &[],
    };
    let mut polygon = Vec::new();
    let mut faces = 0usize;
    for element in &header.elements {
        let label = element.label();
        let truncated = |i: u64| {
            ReadError::Truncated(format!("the data ends in {label} {i} of {}", element.count))
        };
        if element.properties.is_empty() {
            continue;
        }
        for i in 0..element.count {
            let mut xyz = [0.0; 3];
            for property in &element.properties {
                let (line, word) = words.next().ok_or_else(|| truncated(i))?;
                match (property.kind, property.role) {
                    (Kind::Scalar(_), Role::Coordinate(axis)) => {
                        xyz[axis] = coordinate(word, line, "vertex")?;
                    }
                    (Kind::Scalar(_), _) => {}
                    (Kind::List { .. }, role) => {
                        let n = list_length(word, line)?;
                        if role == Role::Indices {
                            read_ascii_face(&mut words, n, line, n_vertices, &mut polygon)
                                .map_err(|e| e.unwrap_or_else(|| truncated(i)))?;
                            super::obj::fan(
                                &polygon,
                                FaceOrigin {
                                    face: faces,
                                    line: Some(line),
                                },
                                soup,
                            );
                        } else {
                            for _ in 0..n {
                                words.next().ok_or_else(|| truncated(i))?;
                            }
                        }
                    }
                }
            }
            if element.name == b"vertex" {
                soup.positions.push(DVec3::from_array(xyz));
            } else if element.name == b"face" {
                faces += 1;
            }
        }
    }
    if let Some((line, _)) = words.next() {
        return Err(parse_error(
            line,
            "unexpected data after the last element the header declares",
        ));
    }
    Ok(())
}

fn list_length(word: &[u8], line: usize) -> Result<u64, ReadError> {
    parse_i64(word)
        .and_then(|n| u64::try_from(n).ok())
        .ok_or_else(|| {
            parse_error(
                line,
                format!("cannot parse {} as a list length", quote(word)),
            )
        })
}

/// Reads `n` face indices; `Err(None)` means the data ended.
fn read_ascii_face(
    words: &mut AsciiTokens<'_>,
    n: u64,
    line: usize,
    n_vertices: usize,
    polygon: &mut Vec<u32>,
) -> Result<(), Option<ReadError>> {
    if n < 3 {
        return Err(Some(parse_error(
            line,
            format!("a face needs at least 3 vertices, found {n}"),
        )));
    }
    polygon.clear();
    for _ in 0..n {
        let (line, word) = words.next().ok_or(None)?;
        let index = parse_i64(word).ok_or_else(|| {
            Some(parse_error(
                line,
                format!("cannot parse {} as a vertex index in face", quote(word)),
            ))
        })?;
        match u32::try_from(index) {
            Ok(i) if (i as usize) < n_vertices => polygon.push(i),
            _ => {
                return Err(Some(ReadError::IndexOutOfRange {
                    line,
                    index,
                    vertices: n_vertices,
                }));
            }
        }
    }
    Ok(())
}
