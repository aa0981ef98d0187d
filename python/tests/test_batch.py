"""The Dask batch example: on a LocalCluster of 2 worker processes, its rows equal the
serial ones (but for the seconds)."""

import csv
import importlib.util
import shutil
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "batch_dask.py"
MESHES = ("torus.obj", "3holes.obj", "rockerarm_5k.obj")


@pytest.fixture(scope="module")
def batch():
    spec = importlib.util.spec_from_file_location("batch_dask", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def folder(mesh_path, tmp_path_factory):
    """A folder with three small shared meshes and a broken file."""
    d = tmp_path_factory.mktemp("batch")
    for name in MESHES:
        shutil.copy(mesh_path(name), d / name)
    (d / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    (d / "notes.txt").write_text("not a mesh\n")
    return d


def without_seconds(rows):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def test_dask_equals_serial(batch, folder, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    paths = batch.mesh_files(folder)
    assert [p.name for p in paths] == sorted([*MESHES, "broken.obj"])
    options = {"optimize": False, "threads": 1}
    serial = batch.run_serial(paths, options)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        rows = batch.run_dask(client, paths, options)
    assert without_seconds(rows) == without_seconds(serial)
    by_name = {r["name"]: r for r in rows}
    assert by_name["broken.obj"]["valid"] is False
    assert "out of range" in by_name["broken.obj"]["error"]
    for name in MESHES:
        r = by_name[name]
        assert r["valid"] is True and r["error"] is None, r
        assert r["patches"] > 0 and r["loops"] > 0 and r["faces"] > 0
    table = batch.format_table(rows)
    assert all(name in table for name in MESHES)
    out = tmp_path / "summary.csv"
    batch.write_csv(rows, out)
    with open(out) as f:
        read = list(csv.DictReader(f))
    assert [r["name"] for r in read] == [r["name"] for r in rows]
    assert list(read[0]) == list(batch.COLUMNS)


def test_command_line_serial(batch, folder, tmp_path, capsys):
    out = tmp_path / "s.csv"
    code = batch.main([str(folder), "--serial", "--no-optimize", "--glob", "torus*",
                       "--csv", str(out)])
    assert code == 0
    assert "torus.obj" in capsys.readouterr().out
    assert out.is_file()
