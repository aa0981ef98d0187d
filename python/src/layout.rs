//! `layout`: the whole pipeline on arrays, through the library's facade
//! ([`dualloops::facade`]).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use dualloops::Layouts;
use dualloops::facade::{self, FeatureChoice, Options, ParseError, Pipeline, Scale};
use dualloops::primal::NO_PATCH;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{
    LayoutError, input_face_map, points_array, rows_array, to_python, value_error, vec_array,
};

/// The `scale` argument: a length in model units, or a string `"S"` or `"S%"`.
#[derive(FromPyObject)]
pub enum ScaleArg {
    /// `"2%"` (a percentage of the bounding-box diagonal) or `"0.5"` (model units).
    Text(String),
    /// A length in model units.
    Number(f64),
}

/// The scale `arg` stands for; its range is checked by [`Options::validate`].
fn scale_of(arg: &ScaleArg) -> PyResult<Scale> {
    match arg {
        ScaleArg::Number(x) => Ok(Scale::Length(*x)),
        ScaleArg::Text(s) => s
            .parse()
            .map_err(|e: ParseError| value_error(e.to_string())),
    }
}

/// The `features` argument: `"auto"`, `"off"` or an angle in degrees.
#[derive(FromPyObject)]
pub enum FeaturesArg {
    /// `"auto"`, `"off"`, or an angle written as a string.
    Text(String),
    /// An angle in degrees, in (0, 180).
    Angle(f64),
}

/// The feature choice `arg` stands for; the angle's range is checked by
/// [`Options::validate`].
fn features_of(arg: &FeaturesArg) -> PyResult<FeatureChoice> {
    match arg {
        FeaturesArg::Angle(deg) => Ok(FeatureChoice::Angle(*deg)),
        FeaturesArg::Text(s) => s
            .parse()
            .map_err(|e: ParseError| value_error(e.to_string())),
    }
}

/// A count argument that must be at least 1 (`what` names it in the message).
fn count_of(what: &str, n: i64) -> PyResult<usize> {
    usize::try_from(n)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| value_error(format!("{what} must be at least 1, got {n}")))
}

/// The text of a panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// What the computation gives back to Python.
enum Outcome {
    /// The pipeline made an output (valid or not), from the mesh built in `seconds`.
    Done {
        output: Box<Layouts>,
        face_map: Vec<i64>,
        load_seconds: f64,
    },
    /// The input or the options are unusable (a `ValueError`).
    BadInput(String),
    /// A stage failed (a `LayoutError`).
    Failed(String),
}

/// Builds the mesh and runs the pipeline on it, on `threads` worker threads (rayon's
/// global pool when `None`). Runs without the Python thread state.
fn compute(
    soup: dualloops::mesh::PolygonSoup,
    options: &Options,
    name: &str,
    threads: Option<usize>,
) -> Outcome {
    let run = || {
        let start = Instant::now();
        let triangles = soup.triangles.clone();
        let n_vertices = soup.positions.len();
        let mesh = match dualloops::TriMesh::from_soup(soup) {
            Ok((mesh, _repairs)) => mesh,
            Err(e) => return Outcome::BadInput(e.to_string()),
        };
        let load_seconds = start.elapsed().as_secs_f64();
        let face_map = input_face_map(&triangles, n_vertices, &mesh);
        match Pipeline::new(options).named(name).run_components(&mesh) {
            Ok(output) => Outcome::Done {
                output: Box::new(output),
                face_map,
                load_seconds,
            },
            Err(e) if e.stage().is_none() => Outcome::BadInput(e.to_string()),
            Err(e) => Outcome::Failed(e.to_string()),
        }
    };
    // A panic is a bug of the library; it becomes a `LayoutError` rather than a
    // `PanicException`, which `except Exception` does not catch (batch jobs would die).
    let guarded = || {
        catch_unwind(AssertUnwindSafe(run)).unwrap_or_else(|payload| {
            Outcome::Failed(format!(
                "internal error (please report it): {}",
                panic_message(payload.as_ref())
            ))
        })
    };
    match threads {
        None => guarded(),
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
            Ok(pool) => pool.install(guarded),
            Err(e) => Outcome::Failed(format!("cannot start {n} worker threads: {e}")),
        },
    }
}

/// The result dict of the layouts of a surface's components: arrays (in the combined
/// numbering of [`Layouts`]), the report (as `json.load` reads the CLI's report.json),
/// validity, problems, warnings, and `error`, the message of [`Layouts::check`] (`None`
/// when every layout is valid and its quad mesh, if asked for, was built).
fn result_dict<'py>(
    py: Python<'py>,
    layouts: &Layouts,
    face_map: &[i64],
    load_seconds: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let patch_of_mesh_face = layouts.patch_of_input_face();
    let patch_of_face: Vec<i64> = face_map
        .iter()
        .map(|&f| {
            usize::try_from(f)
                .ok()
                .and_then(|f| patch_of_mesh_face.get(f))
                .filter(|&&p| p != NO_PATCH)
                .map_or(-1, |&p| i64::from(p))
        })
        .collect();
    d.set_item("patch_of_face", vec_array(py, patch_of_face))?;
    d.set_item("nodes", points_array(py, &layouts.node_positions())?)?;
    let arcs = PyList::empty(py);
    for arc in &layouts.arc_polylines() {
        arcs.append(points_array(py, arc)?)?;
    }
    d.set_item("arcs", arcs)?;
    let singularities = layouts.singularities();
    let positions: Vec<_> = singularities.iter().map(|s| s.0).collect();
    d.set_item("singularities", points_array(py, &positions)?)?;
    let index: Vec<i64> = singularities.iter().map(|s| i64::from(s.1)).collect();
    d.set_item("singularity_index", vec_array(py, index))?;
    match layouts.quads() {
        Some(q) => {
            let flat: Vec<i64> = q.quads.iter().flat_map(|c| c.map(i64::from)).collect();
            let patch: Vec<i64> = q.quad_patch.iter().map(|&p| i64::from(p)).collect();
            d.set_item(
                "quads",
                (points_array(py, &q.positions)?, rows_array(py, flat, 4)?),
            )?;
            d.set_item("quad_patch", vec_array(py, patch))?;
        }
        None => {
            d.set_item("quads", py.None())?;
            d.set_item("quad_patch", py.None())?;
        }
    }
    let mut report = layouts.report.clone();
    report.timings_s.load = Some(load_seconds);
    d.set_item("report", to_python(py, &report)?)?;
    d.set_item("valid", layouts.is_valid())?;
    let several = layouts.parts.len() > 1;
    let in_component = |c: usize, text: String| {
        if several {
            format!("component {} of {}: {text}", c + 1, layouts.parts.len())
        } else {
            text
        }
    };
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    for (c, part) in layouts.parts.iter().enumerate() {
        let output = &part.output;
        for p in &output.layout().checks.problems {
            problems.push(in_component(c, p.to_string()));
        }
        for w in &output.warnings {
            warnings.push(in_component(c, w.to_string()));
        }
    }
    d.set_item("problems", problems)?;
    d.set_item("warnings", warnings)?;
    d.set_item("error", layouts.check().err().map(|e| e.to_string()))?;
    Ok(d)
}

/// The quad layout of the surface `vertices` (n, 3) float64, `faces` (m, 3) int64:
/// a dict of arrays and the report (see `dualloops.layout` for the meaning of every
/// argument and entry). Bad input raises `ValueError`, a failed stage `LayoutError`;
/// an invalid layout is returned, with its message in `error`.
#[pyfunction]
#[pyo3(signature = (
    vertices, faces, *, scale=None, patches=None, alpha=facade::DEFAULT_ALPHA,
    features=None, extra_loops=false, optimize=true, quad_mesh=false, edge_length=None,
    time_limit=None, threads=None, name="<arrays>",
))]
#[allow(clippy::too_many_arguments)]
fn layout<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    scale: Option<ScaleArg>,
    patches: Option<i64>,
    alpha: f64,
    features: Option<FeaturesArg>,
    extra_loops: bool,
    optimize: bool,
    quad_mesh: bool,
    edge_length: Option<f64>,
    time_limit: Option<f64>,
    threads: Option<i64>,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mut options = Options::default()
        .with_alpha(alpha)
        .with_extra_loops(extra_loops)
        .with_optimize(optimize)
        .with_quad_mesh(quad_mesh);
    if let Some(f) = &features {
        options = options.with_features(features_of(f)?);
    }
    if let Some(s) = &scale {
        options = options.with_scale(scale_of(s)?);
    }
    if let Some(n) = patches {
        options = options.with_target_patches(count_of("patches", n)?);
    }
    if let Some(e) = edge_length {
        options = options.with_edge_length(e);
    }
    if let Some(seconds) = time_limit {
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(value_error(format!(
                "the time limit must be a positive number of seconds, got {seconds}"
            )));
        }
        // A limit too long for a `Duration` is none.
        if let Ok(limit) = std::time::Duration::try_from_secs_f64(seconds) {
            options = options.with_time_limit(limit);
        }
    }
    options.validate().map_err(|e| value_error(e.to_string()))?;
    let threads = threads.map(|n| count_of("threads", n)).transpose()?;
    let soup = crate::soup_of(vertices.as_array(), faces.as_array())?;
    let name = name.to_owned();
    match py.detach(|| compute(soup, &options, &name, threads)) {
        Outcome::Done {
            output,
            face_map,
            load_seconds,
        } => result_dict(py, &output, &face_map, load_seconds),
        Outcome::BadInput(message) => Err(value_error(message)),
        Outcome::Failed(message) => Err(LayoutError::new_err(message)),
    }
}

/// Adds the layout functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(layout, m)?)?;
    m.add("DEFAULT_ALPHA", facade::DEFAULT_ALPHA)?;
    Ok(())
}
