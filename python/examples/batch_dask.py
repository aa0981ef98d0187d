"""Lay out every mesh of a folder with Dask distributed: one summary row per mesh.

    python batch_dask.py MESH_FOLDER [--csv summary.csv] [--workers 4]
    python batch_dask.py MESH_FOLDER --scheduler tcp://host:8786   # an existing cluster

Each mesh is one task: it is read on the worker (``dualloops.load``, so only paths
travel), laid out with ``dualloops.layout``, and turned into a small row (name, faces,
singularities, loops, patches, valid, seconds, error); the rows are gathered into one
table, printed, and written as CSV with ``--csv``. Without ``--scheduler`` a
``LocalCluster`` of worker processes is started (one thread each: the meshes are the
parallelism, so each layout runs on ``--threads`` threads, 1 by default). Every worker
needs ``dualloops`` installed (``pip install ./python[dask]``) and the mesh folder at
the same path. A mesh that fails gives a row with its error, not a failed batch.

Results do not depend on where or with how many threads a mesh ran: the rows equal
those of ``--serial`` (which runs in this process, without Dask) but for the seconds.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence

import dualloops

# The columns of the summary table, in order.
COLUMNS = ("name", "faces", "singularities", "loops", "patches", "valid", "seconds", "error")

SUFFIXES = (".obj", ".off", ".ply", ".stl")


def mesh_files(folder: Path, pattern: Optional[str] = None) -> List[Path]:
    """The mesh files of ``folder`` (by extension, or matching ``pattern``), sorted."""
    folder = Path(folder)
    files = folder.glob(pattern) if pattern else folder.iterdir()
    return sorted(p for p in files if p.is_file() and p.suffix.lower() in SUFFIXES)


def layout_row(path: str, options: Dict[str, Any]) -> Dict[str, Any]:
    """Reads and lays out one mesh; its summary row. Runs on a worker."""
    row: Dict[str, Any] = dict.fromkeys(COLUMNS)
    row["name"] = Path(path).name
    start = time.perf_counter()
    try:
        vertices, faces = dualloops.load(path)
        row["faces"] = len(faces)
        result = dualloops.layout(vertices, faces, name=str(path), **options)
    except dualloops.LayoutError as e:
        result = getattr(e, "result", None)
        row["error"] = str(e)
    except (ValueError, OSError) as e:
        result = None
        row["error"] = str(e)
    row["seconds"] = round(time.perf_counter() - start, 3)
    if result is not None:
        row["singularities"] = len(result.singularities)
        row["loops"] = result.loops
        row["patches"] = result.patches
        row["valid"] = result.valid
    else:
        row["valid"] = False
    return row


def run_serial(paths: Iterable[Path], options: Dict[str, Any]) -> List[Dict[str, Any]]:
    """The rows, one mesh after another in this process."""
    return [layout_row(str(p), options) for p in paths]


def run_dask(client, paths: Iterable[Path], options: Dict[str, Any]) -> List[Dict[str, Any]]:
    """The rows, one task per mesh on the cluster of ``client``, in the order of
    ``paths``."""
    if __name__ != "__main__":
        # Imported (as by the tests): let the workers import this module too.
        client.upload_file(__file__)
    futures = client.map(layout_row, [str(p) for p in paths], options=options, pure=False)
    return client.gather(futures)


def format_table(rows: Sequence[Dict[str, Any]]) -> str:
    """The rows as an aligned text table (without the error column, errors below)."""
    cols = COLUMNS[:-1]
    cells = [[("" if r[c] is None else str(r[c])) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    line = lambda values: "  ".join(  # noqa: E731
        v.ljust(w) if i == 0 else v.rjust(w) for i, (v, w) in enumerate(zip(values, widths))
    )
    out = [line(cols), line(["-" * w for w in widths])]
    out += [line(c) for c in cells]
    out += [f"{r['name']}: {r['error']}" for r in rows if r["error"]]
    return "\n".join(out)


def write_csv(rows: Sequence[Dict[str, Any]], path: Path) -> None:
    """The rows as a CSV file with a header line."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder", type=Path, help="folder of .obj/.off/.ply/.stl meshes")
    p.add_argument("--glob", help='only files matching this pattern, e.g. "*_5k.obj"')
    p.add_argument("--csv", type=Path, help="also write the table to this CSV file")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (2)")
    p.add_argument("--serial", action="store_true", help="no Dask: one after another")
    p.add_argument("--threads", type=int, default=1, help="threads per layout (1)")
    p.add_argument("--no-optimize", action="store_true", help="the initial embedding")
    p.add_argument("--scale", help='feature size, e.g. "2%%" or 0.01')
    args = p.parse_args(argv)

    paths = mesh_files(args.folder, args.glob)
    if not paths:
        print(f"no meshes in {args.folder}", file=sys.stderr)
        return 2
    options: Dict[str, Any] = {"threads": args.threads, "optimize": not args.no_optimize}
    if args.scale:
        options["scale"] = args.scale
    start = time.perf_counter()
    if args.serial:
        rows = run_serial(paths, options)
    else:
        from dask.distributed import Client, LocalCluster

        if args.scheduler:
            with Client(args.scheduler) as client:
                rows = run_dask(client, paths, options)
        else:
            with LocalCluster(
                n_workers=args.workers, threads_per_worker=1, processes=True
            ) as cluster, Client(cluster) as client:
                rows = run_dask(client, paths, options)
    print(format_table(rows))
    print(f"{len(rows)} meshes in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    if args.csv:
        write_csv(rows, args.csv)
    return 0 if all(r["valid"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
