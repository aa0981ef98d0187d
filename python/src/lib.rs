//! `dualloops._dualloops`: the compiled half of the Python package `dualloops`.
//!
//! The functions here take and return plain numpy arrays, numbers, strings and dicts;
//! `dualloops/__init__.py` wraps them in the public API (argument conversion with
//! `np.asarray`, the result class, the trimesh helper). Every check of user input is
//! made here too, so that calling this module directly cannot panic on bad input:
//! bad arrays and options raise `ValueError`, unreadable files `OSError`, failed stages
//! [`LayoutError`].
//!
//! The computation runs with the Python thread state detached (the GIL released), on a
//! rayon pool of the requested size or on rayon's global pool.

#![warn(missing_docs)]

use std::collections::HashMap;
use std::path::PathBuf;

use dualloops::DVec3;
use dualloops::mesh::io::{self, LoadError, ReadError};
use dualloops::mesh::{FaceOrigin, MeshError, PolygonSoup, Repairs, TriMesh};
use dualloops::report::{INFO_SHARP_ANGLE_DEG, InputReport};
use numpy::ndarray::{Array1, Array2, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod layout;

pyo3::create_exception!(
    _dualloops,
    LayoutError,
    PyRuntimeError,
    "A stage of the layout failed, or the layout it made is not valid (then the \
     exception's `result` attribute holds it)."
);

/// A `ValueError` with `message`.
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The triangles of a `(m, 3)` int64 array as `u32` indices into `n_vertices` vertices:
/// a negative or too large index is refused with the library's message for an index out
/// of range, before any cast.
fn triangles_of(faces: ArrayView2<'_, i64>, n_vertices: usize) -> Result<Vec<[u32; 3]>, MeshError> {
    let mut triangles = Vec::with_capacity(faces.nrows());
    for (face, row) in faces.rows().into_iter().enumerate() {
        let mut t = [0u32; 3];
        for (slot, &index) in t.iter_mut().zip(row.iter()) {
            let in_range = usize::try_from(index).ok().filter(|&i| i < n_vertices);
            // `n_vertices` fits in u32 (checked by the caller), so any in-range index does.
            match in_range.and_then(|i| u32::try_from(i).ok()) {
                Some(i) => *slot = i,
                None => {
                    return Err(MeshError::IndexOutOfRange {
                        origin: FaceOrigin { face, line: None },
                        index,
                        vertices: n_vertices,
                    });
                }
            }
        }
        triangles.push(t);
    }
    Ok(triangles)
}

/// A polygon soup from a `(n, 3)` float64 and a `(m, 3)` int64 array, checking the
/// shapes and the indices (the library checks the rest when it builds the mesh).
fn soup_of(vertices: ArrayView2<'_, f64>, faces: ArrayView2<'_, i64>) -> PyResult<PolygonSoup> {
    if vertices.ncols() != 3 {
        return Err(value_error(format!(
            "vertices must have shape (n, 3), got {:?}",
            vertices.shape()
        )));
    }
    if faces.ncols() != 3 {
        return Err(value_error(format!(
            "faces must have shape (m, 3), got {:?}",
            faces.shape()
        )));
    }
    let n = vertices.nrows();
    if u32::try_from(n).is_err() {
        return Err(value_error(
            MeshError::TooLarge {
                what: "the vertex count",
                max: u32::MAX as usize,
            }
            .to_string(),
        ));
    }
    let positions: Vec<DVec3> = vertices
        .rows()
        .into_iter()
        .map(|r| DVec3::new(r[0], r[1], r[2]))
        .collect();
    let triangles = triangles_of(faces, n).map_err(|e| value_error(e.to_string()))?;
    Ok(PolygonSoup::new(positions, triangles))
}

/// For each triangle of `soup`, the face of `mesh` (built from it by
/// [`TriMesh::from_soup`]) with the same three vertices, or -1 for a triangle the
/// repair removed (a repeated vertex). Repairs renumber vertices (unreferenced ones are
/// dropped, the rest keep their order), may drop a duplicate face (its copy gets the
/// kept face) and may reorient faces, so faces are matched by their vertex sets.
fn input_face_map(soup_triangles: &[[u32; 3]], n_soup_vertices: usize, mesh: &TriMesh) -> Vec<i64> {
    let identity = soup_triangles.len() == mesh.n_faces()
        && n_soup_vertices == mesh.n_vertices()
        && soup_triangles.iter().zip(mesh.triangles()).all(|(a, b)| {
            let (mut a, mut b) = (*a, *b);
            a.sort_unstable();
            b.sort_unstable();
            a == b
        });
    if identity {
        return (0..soup_triangles.len() as i64).collect();
    }
    // Referenced vertices keep their order: the new index is the rank among them.
    let mut used = vec![false; n_soup_vertices];
    for t in soup_triangles {
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            for &v in t {
                used[v as usize] = true;
            }
        }
    }
    let mut new_index = vec![u32::MAX; n_soup_vertices];
    let mut next = 0u32;
    for (v, &u) in used.iter().enumerate() {
        if u {
            new_index[v] = next;
            next += 1;
        }
    }
    let key = |mut t: [u32; 3]| {
        t.sort_unstable();
        t
    };
    let faces: HashMap<[u32; 3], i64> = mesh
        .triangles()
        .iter()
        .enumerate()
        .map(|(f, &t)| (key(t), f as i64))
        .collect();
    soup_triangles
        .iter()
        .map(|t| {
            let mapped = t.map(|v| new_index[v as usize]);
            if mapped.contains(&u32::MAX) {
                return -1;
            }
            faces.get(&key(mapped)).copied().unwrap_or(-1)
        })
        .collect()
}

/// The Python exception for a failed [`io::load`] of `path`.
fn load_error(path: &std::path::Path, e: LoadError) -> PyErr {
    let message = format!("{}: {e}", path.display());
    match e {
        LoadError::Read(ReadError::Io(io)) if io.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        LoadError::Read(ReadError::Io(_)) => PyOSError::new_err(message),
        _ => value_error(message),
    }
}

/// `(vertices, faces)` as `(n, 3)` float64 and `(m, 3)` int64 arrays.
type MeshArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

/// The vertices and faces of a mesh as `(n, 3)` float64 and `(m, 3)` int64 arrays.
fn mesh_arrays<'py>(py: Python<'py>, mesh: &TriMesh) -> PyResult<MeshArrays<'py>> {
    let v = points_array(py, mesh.positions())?;
    let f: Vec<i64> = mesh
        .triangles()
        .iter()
        .flat_map(|t| t.map(i64::from))
        .collect();
    Ok((v, rows_array(py, f, 3)?))
}

/// `points` as an `(n, 3)` float64 array.
fn points_array<'py>(py: Python<'py>, points: &[DVec3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| p.to_array()).collect();
    rows_array(py, flat, 3)
}

/// A flat row-major vector as an `(len / width, width)` array.
fn rows_array<T: numpy::Element>(
    py: Python<'_>,
    flat: Vec<T>,
    width: usize,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    let rows = flat.len() / width;
    Array2::from_shape_vec((rows, width), flat)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyRuntimeError::new_err(format!("internal error: array shape: {e}")))
}

/// A vector as a 1-D array.
fn vec_array<T: numpy::Element>(py: Python<'_>, v: Vec<T>) -> Bound<'_, PyArray1<T>> {
    Array1::from_vec(v).into_pyarray(py)
}

/// A serde value as a Python object (through JSON, parsed by Python's `json` module, so
/// that the dict is exactly what `json.load` gives for the CLI's file).
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot serialize the report: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Reads, validates and repairs a surface file (.obj, .off, .ply, .stl): returns
/// `(vertices, faces)` as `(n, 3)` float64 and `(m, 3)` int64 arrays.
#[pyfunction]
fn load<'py>(py: Python<'py>, path: PathBuf) -> PyResult<MeshArrays<'py>> {
    let loaded = py
        .detach(|| io::load(&path))
        .map_err(|e| load_error(&path, e))?;
    mesh_arrays(py, &loaded.mesh)
}

/// Statistics of a validated mesh, as a dict: the report's `input` section plus what
/// `dualloops info --json` adds (closed, bounding box, area, mean edge length, repairs,
/// and whether the layout can run on it).
fn info_dict<'py>(
    py: Python<'py>,
    name: &str,
    mesh: &TriMesh,
    repairs: &Repairs,
) -> PyResult<Bound<'py, PyDict>> {
    let input = py.detach(|| InputReport::from_mesh(name, mesh, INFO_SHARP_ANGLE_DEG));
    let d = to_python(py, &input)?.cast_into::<PyDict>()?;
    let (lo, hi) = mesh.bounding_box();
    d.set_item("closed", mesh.is_closed())?;
    let bbox = PyDict::new(py);
    bbox.set_item("min", lo.to_array().to_vec())?;
    bbox.set_item("max", hi.to_array().to_vec())?;
    d.set_item("bounding_box", bbox)?;
    d.set_item("surface_area", mesh.area())?;
    d.set_item("mean_edge_length", mesh.mean_edge_length())?;
    d.set_item("repairs", to_python(py, repairs)?)?;
    d.set_item("repair_messages", repairs.messages())?;
    // Every valid mesh may be laid out: closed or open, one or several components
    // (what the input checks refuse never gets this far). The keys stay for scripts.
    d.set_item("layout_possible", true)?;
    d.set_item("layout_problem", None::<String>)?;
    Ok(d)
}

/// [`info_dict`] of a file.
#[pyfunction]
fn info_path<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let loaded = py
        .detach(|| io::load(&path))
        .map_err(|e| load_error(&path, e))?;
    info_dict(
        py,
        &path.display().to_string(),
        &loaded.mesh,
        &loaded.repairs,
    )
}

/// Builds the mesh of `vertices` and `faces` with the thread state detached; bad input
/// is a `ValueError` with the library's message.
fn array_mesh(
    py: Python<'_>,
    vertices: &PyReadonlyArray2<'_, f64>,
    faces: &PyReadonlyArray2<'_, i64>,
) -> PyResult<(TriMesh, Repairs)> {
    let soup = soup_of(vertices.as_array(), faces.as_array())?;
    py.detach(|| TriMesh::from_soup(soup))
        .map_err(|e| value_error(e.to_string()))
}

/// [`info_dict`] of arrays, named `name` in the dict's `path`.
#[pyfunction]
fn info_arrays<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let (mesh, repairs) = array_mesh(py, &vertices, &faces)?;
    info_dict(py, name, &mesh, &repairs)
}

/// The module `dualloops._dualloops`.
#[pymodule]
fn _dualloops(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LayoutError", m.py().get_type::<LayoutError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(info_path, m)?)?;
    m.add_function(wrap_pyfunction!(info_arrays, m)?)?;
    layout::register(m)?;
    Ok(())
}
