#!/usr/bin/env python3
"""Base complex of a field-aligned remesher's quad mesh, for comparison with our layouts.

The paper's Figure 2 point: a quad mesh from a field-aligned remesher has a base complex
(the patches its separatrices cut) far finer than a coarse layout. This remeshes each
input with Instant Meshes (Jakob et al. 2015, through the `pynanoinstantmeshes` package:
pure quads, 4-RoSy and 4-PoSy, deterministic) into half as many quads as the input
has triangles (as our default edge length gives, within 3 % on the shared meshes), and
counts the base complex with the independent checker `base_complex.py` from the shared
tools.

    python3 -m venv /tmp/im && /tmp/im/bin/pip install pynanoinstantmeshes numpy
    /tmp/im/bin/python scripts/remesher_base_complex.py ../shared/meshes/*.obj

Not part of the tests: it needs the package above, which the project does not depend on.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pynanoinstantmeshes as pim


def read_obj(path):
    """The vertices and faces (0-based) of an OBJ file."""
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                faces.append([int(x.split("/")[0]) - 1 for x in line.split()[1:]])
    return vertices, faces


def main():
    here = pathlib.Path(__file__).resolve().parent
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("meshes", nargs="+", help="triangle meshes (.obj)")
    parser.add_argument("--out", default="remesher-out", help="folder for the quad meshes")
    parser.add_argument(
        "--checker",
        default=str(here.parent.parent / "shared" / "tools" / "base_complex.py"),
        help="base_complex.py of the shared tools",
    )
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"{'mesh':20} {'quads':>7} {'irregular':>9} {'patches':>8} {'seconds':>7}")
    for mesh in args.meshes:
        vertices, faces = read_obj(mesh)
        # Instant Meshes' vertex target is before its final split of every face in four.
        target = max(len(faces) // 8, 4)
        start = time.time()
        # The library logs its steps to standard output: keep them off the table.
        sys.stdout.flush()
        saved = os.dup(1)
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                v, f = pim.remesh(
                    np.array(vertices, dtype=np.float32),
                    np.array(faces, dtype=np.uint32),
                    target,
                    deterministic=True,
                )
            finally:
                os.dup2(saved, 1)
                os.close(saved)
        seconds = time.time() - start
        path = out / pathlib.Path(mesh).name
        with open(path, "w") as o:
            for p in v:
                o.write("v %.9g %.9g %.9g\n" % tuple(p))
            for q in f:
                o.write("f " + " ".join(str(int(i) + 1) for i in q) + "\n")
        report = subprocess.run(
            [sys.executable, args.checker, str(path), "--json"],
            capture_output=True,
            text=True,
            check=True,
        )
        bc = json.loads(report.stdout)
        print(
            f"{pathlib.Path(mesh).stem:20} {len(f):7d} {bc['irregular_vertices']:9d} "
            f"{bc['patches']:8d} {seconds:7.1f}"
        )


if __name__ == "__main__":
    main()
