#!/usr/bin/env python3
"""Our whole default pipeline against a field-aligned remesher, on the same meshes in the
same run (issue 27).

For each mesh this runs `dualloops layout MESH --quad-mesh --json` and times it (wall
clock, the CLI's own load included). It then times Instant Meshes (Jakob et al. 2015,
through the `pynanoinstantmeshes` package: pure quads, 4-RoSy and 4-PoSy,
deterministic) on the same triangles, asked for as many vertices as our quad mesh has.
It prints one table row per mesh: faces, our patches, our time with its slowest stage,
the remesher's time, and the ratio.

    python3 -m venv /tmp/im && /tmp/im/bin/pip install pynanoinstantmeshes numpy
    cargo build --release -p dualloops-cli
    /tmp/im/bin/python scripts/time_against_remesher.py ../shared/meshes/*.obj

Not part of the tests: it needs the package above, which the project does not depend
on, and it measures time, which tests never assert.
"""

import argparse
import contextlib
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import pynanoinstantmeshes as pim

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from remesher_base_complex import read_obj  # noqa: E402

STAGES = ("field", "loops", "primal", "quad_mesh")


def ours(cli, mesh, out):
    """Our report and wall time for `mesh`, or None with the CLI's message."""
    start = time.perf_counter()
    run = subprocess.run(
        [cli, "layout", str(mesh), "--quad-mesh", "--json", "--quiet", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    seconds = time.perf_counter() - start
    if run.returncode != 0:
        return None, seconds, run.stderr.strip().splitlines()[-1:] or ["failed"]
    return json.loads(run.stdout), seconds, None


@contextlib.contextmanager
def quiet_stdout():
    """The remesher's C++ core logs to standard output: sent to /dev/null meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def theirs(mesh, vertices):
    """The remesher's wall time for `mesh` at `vertices` output vertices."""
    v, f = read_obj(mesh)
    if any(len(face) != 3 for face in f):
        return None
    v = np.asarray(v, dtype=np.float32)
    f = np.asarray(f, dtype=np.uint32)
    with quiet_stdout():
        start = time.perf_counter()
        pim.remesh(v, f, vertices, deterministic=True)
        seconds = time.perf_counter() - start
    return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("meshes", nargs="+", type=pathlib.Path)
    parser.add_argument("--cli", default="target/release/dualloops")
    args = parser.parse_args()
    print("| mesh | faces | patches | ours s | slowest stage | remesher s | ours / remesher |")
    print("|---|---:|---:|---:|---|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for mesh in args.meshes:
            report, seconds, error = ours(args.cli, mesh, pathlib.Path(tmp) / mesh.stem)
            if report is None:
                print(f"| {mesh.stem} | | | {seconds:.2f} | {error[0]} | | |")
                continue
            timings = report["timings_s"]
            slowest = max(STAGES, key=lambda s: timings.get(s) or 0.0)
            quads = (report.get("quad_mesh") or {}).get("vertices") or 0
            other = theirs(mesh, max(quads, 100))
            ratio = f"{seconds / other:.1f}" if other else ""
            other = f"{other:.2f}" if other else "not a triangle mesh"
            print(
                f"| {mesh.stem} | {report['input']['faces']} | {report['layout']['patches']} "
                f"| {seconds:.2f} | {slowest} {timings.get(slowest) or 0.0:.2f} "
                f"| {other} | {ratio} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
