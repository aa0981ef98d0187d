//! Hostile headers: a file of about a kilobyte whose header announces 10^9 to 10^18
//! elements is refused with a clean error, at once, and without a large allocation.
//!
//! "Without a large allocation" is measured: this test binary's global allocator (below)
//! records the largest single request of each thread, a few instructions per
//! allocation. A reader that reserved from a declared count before checking it against
//! the bytes present would request gigabytes here (or abort the test binary trying).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

use dualloops::mesh::io::{self, Format, ReadError};

/// The system allocator, recording the largest request per thread.
struct LargestRequest;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    // `try_with`: the thread may be tearing down its locals (a const `Cell` has no
    // destructor, so this does not allocate).
    let _ = LARGEST.try_with(|l| l.set(l.get().max(size)));
}

// SAFETY: every call is forwarded to `System` unchanged; only a size is recorded.
unsafe impl GlobalAlloc for LargestRequest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: LargestRequest = LargestRequest;

/// A generous bound for "at once" (the real time is microseconds; allocating and
/// touching what the headers announce would take minutes, if it did not abort).
const QUICK: Duration = Duration::from_secs(1);
/// The largest single allocation allowed while reading a file of about 1 KB.
const SMALL: usize = 1 << 20;

/// Reads `bytes`, returning the error, after checking that it came at once and without
/// a large allocation.
fn refused(bytes: &[u8], format: Format) -> ReadError {
    assert!(bytes.len() <= 1100, "the test files are about 1 KB");
    LARGEST.with(|l| l.set(0));
    let start = Instant::now();
    let result = io::read_soup_bytes(bytes, format);
    let elapsed = start.elapsed();
    let largest = LARGEST.with(Cell::get);
    let err = match result {
        Ok(soup) => panic!(
            "{format:?}: accepted, {} positions and {} triangles",
            soup.positions.len(),
            soup.triangles.len()
        ),
        Err(e) => e,
    };
    assert!(
        elapsed < QUICK,
        "{format:?}: refused after {elapsed:?}: {err}"
    );
    assert!(
        largest < SMALL,
        "{format:?}: a {largest}-byte allocation before refusing: {err}"
    );
    // The whole path, validation included, refuses it the same way.
    assert!(io::load_bytes(bytes, format).is_err());
    err
}

/// `text` padded with a comment line (or spaces) to about 1 KB.
fn padded(text: &str, comment: &str) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    let pad = 1000usize.saturating_sub(bytes.len() + comment.len() + 1);
    if pad > 0 {
        bytes.extend_from_slice(comment.as_bytes());
        bytes.extend(std::iter::repeat_n(b'x', pad));
        bytes.push(b'\n');
    }
    bytes
}

#[test]
fn the_allocation_record_sees_a_large_request() {
    // Otherwise the bound checked by `refused` would say nothing.
    LARGEST.with(|l| l.set(0));
    let buffer: Vec<u8> = Vec::with_capacity(2 * SMALL);
    assert!(LARGEST.with(Cell::get) >= 2 * SMALL);
    drop(std::hint::black_box(buffer));
}

fn ply_header(format: &str, vertices: &str, faces: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment hostile\nelement vertex {vertices}\n\
         property float x\nproperty float y\nproperty float z\nelement face {faces}\n\
         property list uchar int vertex_indices\nend_header\n"
    )
}

#[test]
fn ply_declaring_a_trillion_vertices() {
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let mut bytes = ply_header(format, "1000000000000", "1").into_bytes();
        // About 1 KB of body: what 10^12 vertices are said to be.
        bytes.extend(std::iter::repeat_n(b'0', 1024 - bytes.len()));
        let err = refused(&bytes, Format::Ply);
        assert!(matches!(err, ReadError::Truncated(_)), "{format}: {err}");
        assert!(
            err.to_string().contains("1000000000000 vertex elements"),
            "{format}: {err}"
        );
    }
}

#[test]
fn ply_declaring_a_trillion_faces_after_real_vertices() {
    for format in ["ascii", "binary_little_endian"] {
        let mut bytes = ply_header(format, "3", "1000000000000").into_bytes();
        if format == "ascii" {
            bytes.extend_from_slice(b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
        } else {
            bytes.extend(std::iter::repeat_n(0u8, 36));
            bytes.extend_from_slice(&[3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
        }
        bytes.extend(std::iter::repeat_n(b'0', 1024 - bytes.len()));
        let err = refused(&bytes, Format::Ply);
        assert!(matches!(err, ReadError::Truncated(_)), "{format}: {err}");
        assert!(err.to_string().contains("face elements"), "{format}: {err}");
    }
}

#[test]
fn ply_declaring_the_largest_counts() {
    // 2^63 - 1 (the largest count parsed) and a count past u64.
    let bytes = padded(
        &ply_header(
            "binary_little_endian",
            "9223372036854775807",
            "9223372036854775807",
        ),
        "",
    );
    let err = refused(&bytes, Format::Ply);
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    let bytes = ply_header("ascii", "3", "100000000000000000000");
    let err = refused(bytes.as_bytes(), Format::Ply);
    assert!(matches!(err, ReadError::Header(_)), "{err}");
}

/// A binary STL of `len` bytes whose header declares `triangles`.
fn binary_stl(header: &[u8], triangles: u32, len: usize) -> Vec<u8> {
    let mut bytes = header.to_vec();
    bytes.resize(80, b' ');
    bytes.extend_from_slice(&triangles.to_le_bytes());
    bytes.resize(len, 0);
    bytes
}

#[test]
fn binary_stl_declaring_a_billion_triangles() {
    let err = refused(&binary_stl(b"hostile", 1_000_000_000, 1024), Format::Stl);
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    assert!(
        err.to_string().contains("declares 1000000000 triangles"),
        "{err}"
    );
    // The most a header can declare.
    let err = refused(&binary_stl(b"hostile", u32::MAX, 1024), Format::Stl);
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
}

#[test]
fn binary_stl_declaring_a_billion_triangles_behind_a_solid_header() {
    // "solid" at the start makes it look ASCII; the count's zero byte says otherwise.
    let err = refused(&binary_stl(b"solid x", 1_000_000_000, 1024), Format::Stl);
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");
    // A count without zero bytes, and no zero byte anywhere: read as (bad) ASCII.
    let mut bytes = binary_stl(b"solid x", 0x4141_4141, 84);
    bytes.push(b'\n');
    bytes.extend(std::iter::repeat_n(b'A', 939));
    let err = refused(&bytes, Format::Stl);
    assert!(matches!(err, ReadError::Parse { .. }), "{err}");
}

#[test]
fn off_declaring_huge_counts() {
    for counts in [
        "1000000000000 1 0",
        "4 1000000000000 0",
        "1000000000000 1000000000000 1000000000000",
        "9223372036854775807 9223372036854775807 0",
    ] {
        let text = format!("OFF\n{counts}\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
        let err = refused(&padded(&text, "# "), Format::Off);
        assert!(
            matches!(err, ReadError::Truncated(_) | ReadError::Parse { .. }),
            "{counts}: {err}"
        );
    }
    // Past i64: not a count at all.
    let err = refused(b"OFF 100000000000000000000 1 0\n", Format::Off);
    assert!(matches!(err, ReadError::Parse { .. }), "{err}");
}

#[test]
fn face_announcing_a_billion_corners() {
    // The list length of one face, in each format that has one.
    let mut ply = ply_header("binary_little_endian", "3", "1")
        .replace("list uchar int", "list uint int")
        .into_bytes();
    ply.extend(std::iter::repeat_n(0u8, 36));
    ply.extend_from_slice(&1_000_000_000u32.to_le_bytes());
    ply.resize(1024, 0);
    let err = refused(&ply, Format::Ply);
    assert!(matches!(err, ReadError::Truncated(_)), "{err}");

    let text = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1000000000 0 1 2\n";
    let err = refused(&padded(text, "# "), Format::Off);
    assert!(matches!(err, ReadError::Parse { .. }), "{err}");
}
