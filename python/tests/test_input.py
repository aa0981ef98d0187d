"""Reading files, mesh statistics, and bad input: clean exceptions, never a panic."""

import numpy as np
import pytest

import dualloops

# A closed tetrahedron, outward normals.
TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_version():
    assert isinstance(dualloops.__version__, str) and dualloops.__version__


def test_layout_error_is_runtime_error():
    assert issubclass(dualloops.LayoutError, RuntimeError)


def test_info_of_arrays():
    d = dualloops.info(TET_V, TET_F)
    assert d["vertices"] == 4 and d["faces"] == 4 and d["edges"] == 6
    assert d["genus"] == 0 and d["euler_characteristic"] == 2
    assert d["closed"] is True and d["components"] == 1
    assert d["layout_possible"] is True and d["layout_problem"] is None
    assert d["bounding_box"] == {"min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]}
    assert d["path"] == "<arrays>"
    assert d["repair_messages"] == []


def test_info_accepts_lists_and_other_dtypes():
    d = dualloops.info(TET_V.astype(np.float32).tolist(), TET_F.astype(np.uint16))
    assert d["faces"] == 4


def test_info_reports_repairs():
    # One face flipped, one duplicated, one degenerate, one unused vertex.
    v = np.vstack([TET_V, [[5, 5, 5]]])
    f = np.vstack([TET_F[:3], TET_F[3][::-1], TET_F[:1], [[0, 1, 1]]])
    d = dualloops.info(v, f)
    assert d["faces"] == 4 and d["vertices"] == 4
    assert d["repairs"]["faces_reoriented"] == 1
    assert d["repairs"]["duplicate_faces_removed"] == 1
    assert d["repairs"]["degenerate_faces_removed"] == 1
    assert d["repairs"]["unreferenced_vertices_removed"] == 1
    assert len(d["repair_messages"]) == 4


def test_info_open_surface_may_be_laid_out():
    d = dualloops.info(TET_V, TET_F[:3])
    assert d["closed"] is False and d["boundary_loops"] == 1
    assert d["layout_possible"] is True
    assert d["layout_problem"] is None


def test_load_and_info_of_a_file(mesh_path):
    path = mesh_path("torus.obj")
    v, f = dualloops.load(path)
    assert v.shape == (768, 3) and v.dtype == np.float64
    assert f.shape == (1536, 3) and f.dtype == np.int64
    d = dualloops.info(path)
    assert d["path"] == str(path)
    assert (d["vertices"], d["faces"], d["genus"]) == (768, 1536, 1)
    assert d["layout_possible"]
    # The same numbers from the arrays, but for the name.
    da = dualloops.info(v, f, name=str(path))
    assert da == d


def test_load_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read the file"):
        dualloops.load(tmp_path / "missing.obj")


def test_load_unsupported_and_broken_files(tmp_path):
    bad = tmp_path / "mesh.xyz"
    bad.write_text("1 2 3\n")
    with pytest.raises(ValueError, match="unsupported file type"):
        dualloops.load(bad)
    broken = tmp_path / "broken.obj"
    broken.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    with pytest.raises(ValueError, match="out of range"):
        dualloops.load(broken)
    with pytest.raises(ValueError, match="out of range"):
        dualloops.info(broken)


def test_info_needs_faces_with_arrays():
    with pytest.raises(TypeError):
        dualloops.info(TET_V)


# Every bad input, for both info (the mesh only) and layout (mesh and pipeline).
BAD_INPUTS = {
    "vertices (n, 2)": (TET_V[:, :2], TET_F, "vertices must have shape"),
    "vertices 1-d": (TET_V.ravel(), TET_F, "vertices must have shape"),
    "vertices strings": (np.full((4, 3), "a"), TET_F, "array of numbers"),
    "faces (m, 4)": (TET_V, np.hstack([TET_F, TET_F[:, :1]]), "faces must have shape"),
    "faces float": (TET_V, TET_F.astype(float), "integers"),
    "ragged faces": (TET_V, [[0, 1, 2], [0, 1]], "faces"),
    "NaN": (np.where(TET_V == 1, np.nan, TET_V), TET_F, "non-finite coordinate"),
    "infinity": (np.where(TET_V == 1, np.inf, TET_V), TET_F, "non-finite coordinate"),
    "index too large": (TET_V, np.where(TET_F == 3, 4, TET_F), "refers to vertex 4"),
    "index negative": (TET_V, np.where(TET_F == 3, -1, TET_F), "refers to vertex -1"),
    "index above int64": (
        TET_V,
        np.where(TET_F == 3, np.uint64(2**64 - 1), TET_F.astype(np.uint64)),
        "refers to vertex 18446744073709551615",
    ),
    "index above u32": (TET_V, np.where(TET_F == 3, 2**32 + 3, TET_F), "refers to vertex"),
    "empty": ([], [], "empty"),
    "no faces": (TET_V, np.zeros((0, 3), dtype=int), "no faces"),
    "zero-area face": (
        np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=float),
        [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
        "zero area",
    ),
    "non-manifold edge": (
        np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float),
        [[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        "non-manifold edge",
    ),
}

# Valid open meshes too small for a layout: no interior vertex for a dual path to
# cross, so the layout is not valid (a LayoutError, not bad input).
TOO_SMALL = {
    "single triangle": (TET_V[:3], [[0, 1, 2]]),
    "open tetrahedron": (TET_V, TET_F[:3]),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_info(case):
    v, f, message = BAD_INPUTS[case]
    with pytest.raises(ValueError, match=message):
        dualloops.info(v, f)


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_layout(case):
    v, f, message = BAD_INPUTS[case]
    with pytest.raises(ValueError, match=message):
        dualloops.layout(v, f)


@pytest.mark.parametrize("case", sorted(TOO_SMALL))
def test_too_small_open_input_is_a_layout_error(case):
    v, f = TOO_SMALL[case]
    with pytest.raises(dualloops.LayoutError, match="not valid"):
        dualloops.layout(v, f)


BAD_OPTIONS = {
    "alpha < 1": (dict(alpha=0.5), "alpha"),
    "alpha NaN": (dict(alpha=float("nan")), "alpha"),
    "alpha bool": (dict(alpha=True), "alpha"),
    "scale 0": (dict(scale=0.0), "scale must be positive"),
    "scale negative percent": (dict(scale="-2%"), "scale must be a positive length"),
    "scale text": (dict(scale="big"), "scale must be"),
    "scale and patches": (dict(scale="2%", patches=10), "exclude each other"),
    "patches 0": (dict(patches=0), "patches must be at least 1"),
    "patches float": (dict(patches=2.5), "patches must be an integer"),
    "features 180": (dict(features=180), "between 0 and 180"),
    "features text": (dict(features="sharp"), "features must be"),
    "edge length 0": (dict(edge_length=0.0), "edge length must be positive"),
    "threads 0": (dict(threads=0), "threads must be at least 1"),
    "threads negative": (dict(threads=-3), "threads must be at least 1"),
    "time limit 0": (dict(time_limit=0), "time limit must be a positive"),
    "time limit NaN": (dict(time_limit=float("nan")), "time limit must be a positive"),
    "time limit bool": (dict(time_limit=True), "time_limit"),
}


@pytest.mark.parametrize("case", sorted(BAD_OPTIONS))
def test_bad_options(case):
    kwargs, message = BAD_OPTIONS[case]
    with pytest.raises(ValueError, match=message):
        dualloops.layout(TET_V, TET_F, **kwargs)


def test_unknown_keyword():
    with pytest.raises(TypeError):
        dualloops.layout(TET_V, TET_F, colour="red")
