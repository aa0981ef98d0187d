"""The layout: equal to the CLI's, independent of the thread count, and the result's
arrays consistent with its report."""

import json
import subprocess
import threading
import time

import numpy as np
import pytest

import dualloops

# Report entries that differ between two identical runs.
VOLATILE = ("timings_s", "peak_memory_bytes")


def stable(report: dict) -> dict:
    """The report without timings, memory and the input's name."""
    r = {k: v for k, v in report.items() if k not in VOLATILE}
    r["input"] = {k: v for k, v in r["input"].items() if k != "path"}
    return r


def run_cli(cli, mesh, out, *flags):
    subprocess.run(
        [str(cli), str(mesh), "-o", str(out), "--quiet", *flags],
        check=True,
        timeout=600,
    )
    with open(out / "report.json") as f:
        return json.load(f)


@pytest.fixture(scope="module")
def rockerarm(mesh_path):
    path = mesh_path("rockerarm_5k.obj")
    return path, dualloops.load(path)


@pytest.fixture(scope="module")
def rockerarm_default(rockerarm):
    """The default layout (optimized) of rockerarm_5k, computed once for the module."""
    path, (v, f) = rockerarm
    return dualloops.layout(v, f, name=str(path))


def test_equals_cli_default(cli, rockerarm, rockerarm_default, tmp_path):
    path, _ = rockerarm
    expected = run_cli(cli, path, tmp_path)
    got = rockerarm_default.report
    assert got["input"]["path"] == str(path)
    assert stable(got) == stable(expected)
    assert rockerarm_default.patches == expected["layout"]["patches"]
    assert set(got["timings_s"]) == set(expected["timings_s"])


def test_equals_cli_with_options(cli, mesh_path, tmp_path):
    """Not optimized, at a given scale and α, with extra loops, a quad mesh and no
    features, on 3holes."""
    path = mesh_path("3holes.obj")
    expected = run_cli(
        cli, path, tmp_path, "--no-optimize", "--scale", "3%", "--features", "off",
        "--quad-mesh", "--extra-loops", "--alpha", "20",
    )
    v, f = dualloops.load(path)
    result = dualloops.layout(
        v, f, optimize=False, scale="3%", features="off", quad_mesh=True,
        extra_loops=True, alpha=20,
    )
    assert stable(result.report) == stable(expected)
    assert result.patches == expected["layout"]["patches"]
    assert result.quads is not None
    qv, qf = result.quads
    assert qf.shape == (expected["quad_mesh"]["faces"], 4)
    assert len(qv) == expected["quad_mesh"]["vertices"]


def test_result_arrays_match_report(rockerarm, rockerarm_default):
    _, (v, f) = rockerarm
    r = rockerarm_default
    rep = r.report
    assert r.valid and r.problems == []
    assert r.patch_of_face.shape == (len(f),) and r.patch_of_face.dtype == np.int64
    assert r.patch_of_face.min() >= 0 and r.patch_of_face.max() < r.patches
    # Every patch holds some input faces (the patches of a 5k-face mesh are large).
    assert len(np.unique(r.patch_of_face)) == r.patches
    assert r.nodes.shape == (rep["layout"]["nodes"], 3)
    assert len(r.arcs) == rep["layout"]["arcs"]
    assert all(a.ndim == 2 and a.shape[1] == 3 and len(a) >= 2 for a in r.arcs)
    assert r.singularities.shape == (rep["field"]["singularities"], 3)
    assert r.singularity_index.shape == (rep["field"]["singularities"],)
    # Index sum 4 * χ quarter turns (χ = 2 - 2g = 0 for the genus-1 rockerarm).
    assert r.singularity_index.sum() == 4 * rep["input"]["euler_characteristic"]
    assert (r.singularity_index > 0).sum() == rep["field"]["positive"]
    assert r.quads is None and r.quad_patch is None
    assert rep["params"]["optimized"] is True
    assert "patches" in repr(r)


def test_threads_do_not_change_the_result(mesh_path):
    v, f = dualloops.load(mesh_path("3holes.obj"))
    one = dualloops.layout(v, f, optimize=False, threads=1)
    two = dualloops.layout(v, f, optimize=False, threads=2)
    assert stable(one.report) == stable(two.report)
    assert np.array_equal(one.patch_of_face, two.patch_of_face)
    assert np.array_equal(one.nodes, two.nodes)
    assert len(one.arcs) == len(two.arcs)
    assert all(np.array_equal(a, b) for a, b in zip(one.arcs, two.arcs))
    assert np.array_equal(one.singularities, two.singularities)
    assert np.array_equal(one.singularity_index, two.singularity_index)


def test_gil_is_released(mesh_path):
    """Another Python thread runs while the layout computes."""
    v, f = dualloops.load(mesh_path("3holes.obj"))
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=tick)
    t.start()
    start = time.perf_counter()
    try:
        dualloops.layout(v, f, optimize=False, threads=1)
    finally:
        elapsed = time.perf_counter() - start
        done.set()
        t.join()
    during = [x for x in ticks if start < x < start + elapsed]
    # Held GIL: the ticker would get in a tick per switch interval at best (5 ms);
    # released, it ticks every ~5 ms throughout.
    assert elapsed > 0.2
    assert len(during) > 0.3 * elapsed / 0.005


def test_repaired_input_keeps_the_face_numbering(mesh_path):
    """patch_of_face is per row of the caller's faces, also after repairs."""
    v, f = dualloops.load(mesh_path("torus.obj"))
    plain = dualloops.layout(v, f, optimize=False)
    # An unused vertex first (renumbers all), a degenerate face and a duplicate face
    # inserted, and one face flipped.
    v2 = np.vstack([[[9.0, 9.0, 9.0]], v])
    f2 = f + 1
    f2[5] = f2[5][::-1]
    f2 = np.vstack([f2[:10], [[1, 2, 2]], f2[10:], f2[3:4]])
    repaired = dualloops.layout(v2, f2, optimize=False)
    assert stable(repaired.report) == stable(plain.report)
    assert repaired.patch_of_face.shape == (len(f2),)
    assert repaired.patch_of_face[10] == -1
    expected = np.concatenate(
        [plain.patch_of_face[:10], [-1], plain.patch_of_face[10:], plain.patch_of_face[3:4]]
    )
    assert np.array_equal(repaired.patch_of_face, expected)
    # A vertex used only by a degenerate face is dropped too (renumbering the rest).
    n = len(v2)
    v3 = np.vstack([v2, [[7.0, 7.0, 7.0]]])
    f3 = np.vstack([[[0, n, n]], f2])
    again = dualloops.layout(v3, f3, optimize=False)
    assert np.array_equal(again.patch_of_face, np.concatenate([[-1], expected]))


def test_invalid_layout_is_a_layout_error_with_the_result():
    """A tetrahedron is too coarse for a layout: its loops give one region that is not
    a disc. The LayoutError carries the invalid result."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(dualloops.LayoutError, match="the layout is not valid") as info:
        dualloops.layout(v, f, optimize=False)
    result = info.value.result
    assert isinstance(result, dualloops.LayoutResult)
    assert result.valid is False and result.report["layout"]["valid"] is False
    assert any("not discs" in p for p in result.problems)
    assert result.patch_of_face.shape == (4,)


def test_two_components_are_laid_out_each_on_its_own(cli, mesh_path, tmp_path):
    """torus.obj and 3holes.obj in one surface, the second moved away and its faces
    first: the patches of both, each face in a patch of its own shape, equal to the
    CLI on the same file."""
    tv, tf = dualloops.load(mesh_path("torus.obj"))
    hv, hf = dualloops.load(mesh_path("3holes.obj"))
    hv = hv + (tv.max(axis=0) - hv.min(axis=0)) + 1.0
    v = np.vstack([tv, hv])
    f = np.vstack([hf + len(tv), tf])
    both = dualloops.layout(v, f, optimize=False, quad_mesh=True)
    torus = dualloops.layout(tv, tf, optimize=False, quad_mesh=True)
    holes = dualloops.layout(hv, hf, optimize=False, quad_mesh=True)
    assert both.valid
    assert both.patches == torus.patches + holes.patches
    components = both.report["components"]
    assert [c["faces"] for c in components] == [len(hf), len(tf)]
    assert [c["patches"] for c in components] == [holes.patches, torus.patches]
    # 3holes comes first (its faces do): its patches first, the torus's after them.
    first = both.patch_of_face[: len(hf)]
    assert np.array_equal(first, holes.patch_of_face)
    assert np.array_equal(both.patch_of_face[len(hf):], torus.patch_of_face + holes.patches)
    v_quads, q = both.quads
    assert len(q) == len(holes.quads[1]) + len(torus.quads[1])
    assert len(both.nodes) == len(holes.nodes) + len(torus.nodes)
    path = tmp_path / "both.obj"
    with open(path, "w") as out:
        out.writelines(f"v {float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in v)
        out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    expected = run_cli(cli, path, tmp_path / "out", "--no-optimize", "--quad-mesh")
    assert stable(both.report) == stable(expected)


def test_time_limit_stops_with_a_layout_error_naming_the_stage(rockerarm):
    _, (v, f) = rockerarm
    with pytest.raises(dualloops.LayoutError, match="stage stopped at the time limit of 0.000001 s") as info:
        dualloops.layout(v, f, time_limit=1e-6)
    assert info.value.result is None


def test_failed_stage_has_no_result():
    e = dualloops.LayoutError("x")
    assert isinstance(e, RuntimeError)
    assert e.result is None


def test_trimesh_helper():
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.creation.torus(major_radius=1.0, minor_radius=0.4,
                                  major_sections=48, minor_sections=24)
    assert mesh.is_watertight
    result = dualloops.layout_trimesh(mesh, optimize=False)
    direct = dualloops.layout(mesh.vertices, mesh.faces, optimize=False)
    assert result.valid and result.patches > 0
    assert result.report["input"]["genus"] == 1
    assert stable(result.report) == stable(direct.report)
    assert result.patch_of_face.shape == (len(mesh.faces),)
    assert result.report["input"]["path"] == "<arrays>"
    with pytest.raises(TypeError, match="trimesh.Trimesh"):
        dualloops.layout_trimesh((mesh.vertices, mesh.faces))


def test_result_pickles(rockerarm_default):
    import pickle

    r = pickle.loads(pickle.dumps(rockerarm_default))
    assert r.report == rockerarm_default.report
    assert np.array_equal(r.patch_of_face, rockerarm_default.patch_of_face)


def test_trimesh_helper_names_the_file(mesh_path):
    trimesh = pytest.importorskip("trimesh")
    path = mesh_path("torus.obj")
    mesh = trimesh.load(path)
    result = dualloops.layout_trimesh(mesh, optimize=False)
    assert result.report["input"]["path"] == str(path)
    forced = trimesh.load(path, force="mesh")  # keeps only the file's name
    assert dualloops.layout_trimesh(forced, optimize=False).report["input"]["path"].endswith(
        "torus.obj"
    )
    assert dualloops.layout_trimesh(mesh, optimize=False, name="t").report["input"]["path"] == "t"


def test_patch_search_equals_cli(cli, mesh_path, tmp_path):
    """patches=N (the scale search) as --patches N, on the coarse torus."""
    path = mesh_path("torus.obj")
    expected = run_cli(cli, path, tmp_path, "--patches", "12", "--no-optimize")
    v, f = dualloops.load(path)
    result = dualloops.layout(v, f, patches=12, optimize=False)
    assert stable(result.report) == stable(expected)
    assert result.report["params"]["target_patches"] == 12
