"""Shared fixtures: the shared test meshes and the CLI binary.

The project's rule for the meshes: with ``DUALLOOPS_MESHES`` unset, tests that need
them are skipped (with the reason); with it set, a missing folder or file fails.
``DUALLOOPS_CLI`` names the ``dualloops`` binary to compare with (unset: those tests
are skipped; set but missing: they fail).
"""

import os
from pathlib import Path

import pytest


def _env_path(var: str):
    value = os.environ.get(var)
    return Path(value) if value else None


@pytest.fixture(scope="session")
def meshes_dir() -> Path:
    path = _env_path("DUALLOOPS_MESHES")
    if path is None:
        pytest.skip("DUALLOOPS_MESHES is not set (the folder of the shared test meshes)")
    if not path.is_dir():
        pytest.fail(f"DUALLOOPS_MESHES={path} is set but is not a folder")
    return path


@pytest.fixture(scope="session")
def mesh_path(meshes_dir):
    """``mesh_path("3holes.obj")``: the path of a shared mesh, which must exist."""

    def get(name: str) -> Path:
        path = meshes_dir / name
        if not path.is_file():
            pytest.fail(f"shared mesh {path} is missing (DUALLOOPS_MESHES={meshes_dir})")
        return path

    return get


@pytest.fixture(scope="session")
def cli() -> Path:
    path = _env_path("DUALLOOPS_CLI")
    if path is None:
        pytest.skip(
            "DUALLOOPS_CLI is not set (the dualloops binary, e.g. target/release/dualloops)"
        )
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"DUALLOOPS_CLI={path} is set but is not an executable file")
    return path
