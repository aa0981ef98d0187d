//! Shared pieces of the text readers: line splitting, tokens, numbers and messages.
//!
//! The readers work on raw bytes rather than `&str`: a file with a stray Latin-1 byte in a
//! comment or a name is still readable, and a non-UTF-8 byte where a number should be is
//! reported as that line's parse error instead of failing the whole file up front.

use super::ReadError;

/// The lines of a byte buffer with their 1-based numbers; `\r\n` and `\n` both end a line.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    number: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Lines {
            rest: bytes,
            number: 0,
        }
    }

    /// The bytes after the last line returned (used by PLY to find the binary body).
    pub(crate) fn rest(&self) -> &'a [u8] {
        self.rest
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    #[inline]
    fn next(&mut self) -> Option<(usize, &'a [u8])> {
        if self.rest.is_empty() {
            return None;
        }
        self.number += 1;
        let (line, rest) = match memchr::memchr(b'\n', self.rest) {
            Some(i) => (&self.rest[..i], &self.rest[i + 1..]),
            None => (self.rest, &self.rest[self.rest.len()..]),
        };
        self.rest = rest;
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Some((self.number, line))
    }
}

/// The part of a line before a `#` comment.
#[inline]
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match memchr::memchr(b'#', line) {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Whitespace as the text formats understand it (space, tab, CR, vertical tab, form feed).
#[inline]
pub(crate) fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// The whitespace-separated tokens of a line.
#[inline]
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&b| is_space(b)).filter(|t| !t.is_empty())
}

/// Whether a line holds nothing but whitespace.
#[inline]
pub(crate) fn is_blank(line: &[u8]) -> bool {
    line.iter().all(|&b| is_space(b))
}

/// A token as it should appear in a message: quoted, with control and non-ASCII bytes
/// escaped (`\xff`: a non-UTF-8 byte shows as what it is), and cut short so that a binary
/// file read as text does not produce a kilobyte of noise.
pub(crate) fn quote(token: &[u8]) -> String {
    const MAX: usize = 40;
    let ellipsis = if token.len() > MAX { "..." } else { "" };
    format!(
        "\"{}{ellipsis}\"",
        token[..token.len().min(MAX)].escape_ascii()
    )
}

/// Parses a decimal floating-point number (correctly rounded, like `str::parse`).
#[inline]
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    fast_float2::parse(token).ok()
}

/// Parses a decimal integer with an optional sign.
#[inline]
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token.first() {
        Some(b'-') => (true, &token[1..]),
        Some(b'+') => (false, &token[1..]),
        _ => (false, token),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value: i64 = 0;
    for &d in digits {
        let digit = d.wrapping_sub(b'0');
        if digit > 9 {
            return None;
        }
        value = value.checked_mul(10)?.checked_add(i64::from(digit))?;
    }
    Some(if negative { -value } else { value })
}

/// A parse error on `line`.
pub(crate) fn parse_error(line: usize, message: impl Into<String>) -> ReadError {
    ReadError::Parse {
        line,
        message: message.into(),
    }
}

/// Parses a coordinate, which must be a finite number; `what` names the element for the
/// message (e.g. "vertex").
pub(crate) fn coordinate(token: &[u8], line: usize, what: &str) -> Result<f64, ReadError> {
    let value = parse_f64(token).ok_or_else(|| {
        parse_error(
            line,
            format!("cannot parse {} as a number in {what}", quote(token)),
        )
    })?;
    if !value.is_finite() {
        return Err(parse_error(
            line,
            format!("non-finite coordinate {} in {what}", quote(token)),
        ));
    }
    Ok(value)
}

/// Parses the three coordinates at the start of `tokens`.
pub(crate) fn three_coordinates<'a>(
    mut tokens: impl Iterator<Item = &'a [u8]>,
    line: usize,
    what: &str,
) -> Result<[f64; 3], ReadError> {
    let mut xyz = [0.0; 3];
    for (i, slot) in xyz.iter_mut().enumerate() {
        let token = tokens
            .next()
            .ok_or_else(|| parse_error(line, format!("{what} needs 3 coordinates, found {i}")))?;
        *slot = coordinate(token, line, what)?;
    }
    Ok(xyz)
}

/// The capacity to reserve for `declared` items of at least `min_bytes` bytes each in a
/// buffer of `available` bytes: never more than the buffer can hold, so that a header
/// announcing billions of elements cannot make us allocate gigabytes.
#[inline]
pub(crate) fn capped_capacity(declared: u64, min_bytes: u64, available: usize) -> usize {
    let fit = available as u64 / min_bytes.max(1);
    declared.min(fit) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_number_from_one_and_strip_cr() {
        let lines: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            lines,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
    }

    #[test]
    fn integers_parse_with_sign_and_reject_overflow() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"+7"), Some(7));
        assert_eq!(parse_i64(b"-"), None);
        assert_eq!(parse_i64(b"1.0"), None);
        assert_eq!(parse_i64(b"99999999999999999999"), None);
    }

    #[test]
    fn floats_match_the_standard_parser() {
        for s in ["0.1", "-1e-300", "3.4028235e38", "1", ".5", "5.", "+2.5E+3"] {
            assert_eq!(parse_f64(s.as_bytes()), s.parse::<f64>().ok(), "{s}");
        }
        assert_eq!(parse_f64(b"1.0x"), None);
    }

    #[test]
    fn quotes_are_short() {
        assert_eq!(quote(b"1.0x"), "\"1.0x\"");
        assert!(quote(&[b'a'; 100]).ends_with("...\""));
    }
}
