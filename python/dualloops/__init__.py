"""Coarse quad layouts of triangle meshes that follow principal curvature.

After "Dual Loops Meshing: Quality Quad Layouts on Manifolds" (Campen, Bommes, Kobbelt,
SIGGRAPH 2012). The computation is the Rust library ``dualloops``, the same code as the
``dualloops`` command-line tool, which it matches number for number.

>>> import dualloops, trimesh                                        # doctest: +SKIP
>>> mesh = trimesh.load("rockerarm.obj")                             # doctest: +SKIP
>>> result = dualloops.layout(mesh.vertices, mesh.faces)             # doctest: +SKIP
>>> result.patches, result.patch_of_face.shape                       # doctest: +SKIP

Functions: :func:`layout`, :func:`layout_trimesh`, :func:`load`, :func:`info`.
Errors: ``ValueError`` for bad input (arrays, options, or a surface the layout cannot
run on), :class:`LayoutError` when a stage fails or the layout is not valid.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dualloops
from ._dualloops import DEFAULT_ALPHA, LayoutError, __version__

__all__ = [
    "DEFAULT_ALPHA",
    "LayoutError",
    "LayoutResult",
    "__version__",
    "info",
    "layout",
    "layout_trimesh",
    "load",
]

# A LayoutError from a failed stage has no result; one for an invalid layout gets its
# own (see `layout`).
LayoutError.result = None

# The layout's name for arrays in ``report["input"]["path"]`` when none is given.
_ARRAYS_NAME = "<arrays>"


def _vertices_array(vertices: Any) -> np.ndarray:
    """``vertices`` as a C-contiguous (n, 3) float64 array, or ``ValueError``."""
    try:
        v = np.asarray(vertices)
    except (TypeError, ValueError) as e:
        raise ValueError(f"vertices must be an (n, 3) array of numbers: {e}") from None
    if v.size == 0 and v.ndim == 1:
        v = v.reshape(0, 3)
    if v.dtype.kind not in "fiu" or v.dtype == np.bool_:
        raise ValueError(f"vertices must be an (n, 3) array of numbers, got dtype {v.dtype}")
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
    return np.ascontiguousarray(v, dtype=np.float64)


def _faces_array(faces: Any, n_vertices: int) -> np.ndarray:
    """``faces`` as a C-contiguous (m, 3) int64 array, or ``ValueError``.

    Indices are checked against ``n_vertices`` here only where the cast to int64 could
    change them (unsigned values above 2**63); the extension checks the rest.
    """
    try:
        f = np.asarray(faces)
    except (TypeError, ValueError) as e:
        raise ValueError(f"faces must be an (m, 3) array of integers: {e}") from None
    if f.size == 0 and f.ndim == 1:
        f = f.reshape(0, 3).astype(np.int64)
    if f.dtype.kind not in "iu":
        raise ValueError(
            f"faces must be an (m, 3) array of integers (vertex indices), got dtype {f.dtype}"
        )
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if f.dtype.kind == "u" and f.size and int(f.max()) > np.iinfo(np.int64).max:
        face, corner = np.argwhere(f >= n_vertices)[0]
        raise ValueError(
            f"face {face} refers to vertex {int(f[face, corner])}, "
            f"but there are only {n_vertices} vertices"
        )
    return np.ascontiguousarray(f, dtype=np.int64)


def _arrays(vertices: Any, faces: Any) -> Tuple[np.ndarray, np.ndarray]:
    v = _vertices_array(vertices)
    return v, _faces_array(faces, len(v))


def _check_not_bool(name: str, value: Any) -> None:
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a number, got {value!r}")


class LayoutResult:
    """The quad layout of a surface, as :func:`layout` returns it.

    Attributes
    ----------
    patch_of_face : ndarray, (m,) int64
        The layout patch of every input face (row of ``faces``), in ``0..patches``; -1
        for a face in no patch (only in an invalid layout) or one the input repair
        removed (a face with a repeated vertex). A face the layout's refined surface
        splits between patches gets the patch of most of its area.
    nodes : ndarray, (k, 3) float64
        The layout's nodes (patch corners).
    arcs : list of ndarray, each (p, 3) float64
        The layout's arcs (patch sides) as polylines from node to node, p ≥ 2.
    singularities : ndarray, (s, 3) float64
        The positions of the cross field's singular vertices.
    singularity_index : ndarray, (s,) int64
        Their indices in quarter turns: -1 is a valence-5 node (index -1/4), +1 a
        valence-3 node (index +1/4). ``singularity_index / 4`` is the index as a
        fraction; the sum over all of them is ``4 * (2 - 2 * genus)``.
    quads : tuple (V, Q) or None
        The quad mesh when it was asked for (``quad_mesh=True`` or ``edge_length``):
        V (N, 3) float64 positions, Q (M, 4) int64 quads (vertex indices,
        counter-clockwise seen from outside). ``None`` otherwise.
    quad_patch : ndarray, (M,) int64, or None
        The layout patch of each quad of ``quads``.
    report : dict
        The numbers of the CLI's ``report.json``, key for key (``json.load`` of that
        file for the same surface and options gives the same dict, but for the timings,
        the peak memory and ``input.path``).
    valid : bool
        Whether the layout passed all its checks (always ``True`` for a result that
        :func:`layout` returned; see :class:`LayoutError`).
    problems : list of str
        Why it is not valid (empty when it is).
    warnings : list of str
        What the library worked around (e.g. an optimization that failed, so that the
        initial embedding is delivered).
    """

    __slots__ = (
        "patch_of_face",
        "nodes",
        "arcs",
        "singularities",
        "singularity_index",
        "quads",
        "quad_patch",
        "report",
        "valid",
        "problems",
        "warnings",
    )

    patch_of_face: np.ndarray
    nodes: np.ndarray
    arcs: List[np.ndarray]
    singularities: np.ndarray
    singularity_index: np.ndarray
    quads: Optional[Tuple[np.ndarray, np.ndarray]]
    quad_patch: Optional[np.ndarray]
    report: Dict[str, Any]
    valid: bool
    problems: List[str]
    warnings: List[str]

    def __init__(self, d: Dict[str, Any]) -> None:
        for key in self.__slots__:
            setattr(self, key, d[key])

    @property
    def patches(self) -> int:
        """The number of patches."""
        return int(self.report["layout"]["patches"])

    @property
    def loops(self) -> int:
        """The number of dual loops."""
        return int(self.report["loops"]["count"])

    def __getstate__(self) -> Dict[str, Any]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(state)

    def __repr__(self) -> str:
        quads = "" if self.quads is None else f", {len(self.quads[1])} quads"
        return (
            f"<LayoutResult {self.patches} patches, {len(self.nodes)} nodes, "
            f"{len(self.arcs)} arcs, {len(self.singularities)} singularities{quads}, "
            f"{'valid' if self.valid else 'NOT valid'}>"
        )


def layout(
    vertices: Any,
    faces: Any,
    *,
    scale: Union[None, float, str] = None,
    patches: Optional[int] = None,
    alpha: float = DEFAULT_ALPHA,
    features: Union[str, float] = "auto",
    extra_loops: bool = False,
    optimize: bool = True,
    quad_mesh: bool = False,
    edge_length: Optional[float] = None,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    name: Optional[str] = None,
) -> LayoutResult:
    """The coarse quad layout of a closed triangle mesh.

    The same computation as ``dualloops MESH`` on the command line, with the same
    defaults; the options correspond to its flags.

    Parameters
    ----------
    vertices : array_like, (n, 3)
        Vertex positions (converted to float64).
    faces : array_like, (m, 3)
        Triangles as 0-based vertex indices (any integer dtype). The surface must be
        closed, manifold and orientable; each of its connected components is laid
        out on its own, and the arrays number their patches on from one component to
        the next (``report["components"]`` has each one's counts). It is validated and repaired as
        the CLI's readers do: faces with a repeated vertex, duplicate faces and unused
        vertices are dropped, inconsistent orientations fixed.
    scale : float or str, optional
        The feature size the layout resolves: a length in model units, or a string
        such as ``"2%"`` (percent of the bounding-box diagonal). Larger gives fewer (or
        equal) singularities and patches. Default: 2% of the diagonal.
    patches : int, optional
        Aim at about this many patches: the scale is searched (several whole runs).
        Exclusive with ``scale``.
    alpha : float
        Anisotropy α ≥ 1 of the loop cost (default 30, the paper's).
    features : "auto", "off" or float
        Sharp features: ``"auto"`` (on at 60° when the surface has long sharp
        curves), ``"off"``, or an angle in degrees in (0, 180).
    extra_loops : bool
        Add loops that improve alignment (paper section 6).
    optimize : bool
        Deliver the optimized layout (paper 5.4); ``False`` gives the initial
        embedding along the surface's edges, faster.
    quad_mesh : bool
        Also refine the layout into a quad mesh (``result.quads``).
    edge_length : float, optional
        The quad mesh's target edge length (implies ``quad_mesh=True``). Default: the
        one giving about half as many quads as the input has triangles.
    time_limit : float, optional
        Stop after this many seconds with a ``LayoutError`` that names the stage and
        what it had done (e.g. the loops added so far). Default: no limit.
    threads : int, optional
        Worker threads (default: all cores). Results do not depend on it.
    name : str, optional
        The name in ``report["input"]["path"]`` (default ``"<arrays>"``).

    Returns
    -------
    LayoutResult

    Raises
    ------
    ValueError
        Bad arrays (shape, dtype, NaN, index out of range), a surface the layout cannot
        run on (non-manifold, non-orientable, open, zero-area faces), or options out of range.
    LayoutError
        A stage failed, or the layout it made is not valid, or the quad mesh asked for
        could not be built. In the latter two cases ``e.result`` is the
        :class:`LayoutResult` (with ``valid``, ``problems``, and the arrays), else
        ``None``.
    """
    v, f = _arrays(vertices, faces)
    for key, value in (
        ("alpha", alpha),
        ("scale", scale),
        ("edge_length", edge_length),
        ("time_limit", time_limit),
    ):
        _check_not_bool(key, value)
    if isinstance(features, (bool, np.bool_)):
        raise ValueError(f'features must be "auto", "off" or an angle, got {features!r}')
    for key, value in (("patches", patches), ("threads", threads)):
        if value is not None and (
            isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer))
        ):
            raise ValueError(f"{key} must be an integer, got {value!r}")
    if scale is not None and not isinstance(scale, str):
        scale = float(scale)
    if not isinstance(features, str):
        features = float(features)
    d = _dualloops.layout(
        v,
        f,
        scale=scale,
        patches=None if patches is None else int(patches),
        alpha=float(alpha),
        features=features,
        extra_loops=bool(extra_loops),
        optimize=bool(optimize),
        quad_mesh=bool(quad_mesh),
        edge_length=None if edge_length is None else float(edge_length),
        time_limit=None if time_limit is None else float(time_limit),
        threads=None if threads is None else int(threads),
        name=_ARRAYS_NAME if name is None else str(name),
    )
    error = d.pop("error")
    result = LayoutResult(d)
    if error is not None:
        e = LayoutError(error)
        e.result = result
        raise e
    return result


def layout_trimesh(mesh: Any, **kwargs: Any) -> LayoutResult:
    """:func:`layout` of a ``trimesh.Trimesh`` (its ``vertices`` and ``faces``).

    Keyword arguments are those of :func:`layout`; ``name`` defaults to the path or
    name of the file trimesh loaded the mesh from, when it knows it. trimesh is imported only here.
    """
    import trimesh  # noqa: F401  (lazily: only this helper needs it)

    if not isinstance(mesh, trimesh.Trimesh):
        raise TypeError(
            f"layout_trimesh expects a trimesh.Trimesh, got {type(mesh).__name__} "
            "(a trimesh.Scene: use scene.to_geometry() or trimesh.load(..., force='mesh'))"
        )
    if "name" not in kwargs:
        source = getattr(getattr(mesh, "source", None), "file_path", None)
        metadata = getattr(mesh, "metadata", None) or {}
        candidates = (source, *(metadata.get(k) for k in ("file_path", "file_name", "name")))
        for candidate in candidates:
            if candidate:
                kwargs["name"] = str(candidate)
                break
    return layout(mesh.vertices, mesh.faces, **kwargs)


def load(path: Union[str, "os.PathLike[str]"]) -> Tuple[np.ndarray, np.ndarray]:
    """Reads a surface file (.obj, .off, .ply, .stl) with the library's readers.

    The surface is validated and repaired as the CLI does (see :func:`layout`).

    Returns
    -------
    (vertices, faces) : (n, 3) float64 and (m, 3) int64 arrays

    Raises
    ------
    FileNotFoundError, OSError
        The file cannot be read.
    ValueError
        Unsupported extension, a parse error, or an invalid surface.
    """
    return _dualloops.load(os.fspath(path))


def info(
    path_or_vertices: Any,
    faces: Any = None,
    *,
    name: Optional[str] = None,
) -> Dict[str, Any]:
    """Mesh statistics, as ``dualloops info --json`` prints them.

    ``info(path)`` reads a file; ``info(vertices, faces)`` takes arrays. The dict has
    the keys of the report's ``input`` section (``path``, ``vertices``, ``faces``,
    ``edges``, ``genus``, ``boundary_loops``, ``euler_characteristic``, ``sharp_edges``
    above 60°, ``components``, ...) plus ``closed``, ``bounding_box`` (``min``,
    ``max``), ``surface_area``, ``mean_edge_length``, ``repairs`` (counts),
    ``repair_messages``, ``layout_possible`` and ``layout_problem`` (why not, or
    ``None``). Raises as :func:`load` and :func:`layout` do for bad input.
    """
    if faces is None:
        if isinstance(path_or_vertices, (str, os.PathLike)):
            return _dualloops.info_path(os.fspath(path_or_vertices))
        raise TypeError("info() takes a path, or vertices and faces")
    v, f = _arrays(path_or_vertices, faces)
    return _dualloops.info_arrays(v, f, _ARRAYS_NAME if name is None else str(name))
