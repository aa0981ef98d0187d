"""Type stubs of the compiled module ``dualloops._dualloops``.

Use the wrappers of :mod:`dualloops` instead: they accept anything ``np.asarray``
takes, convert dtypes, and build :class:`dualloops.LayoutResult`. These functions take
exactly C-contiguous float64 / int64 arrays.
"""

from typing import Any, Dict, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
DEFAULT_ALPHA: float

class LayoutError(RuntimeError):
    """A stage failed, or the layout is not valid (then ``result`` holds it)."""

    result: Any

def load(path: str) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def info_path(path: str) -> Dict[str, Any]: ...
def info_arrays(
    vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.int64], name: str
) -> Dict[str, Any]: ...
def layout(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.int64],
    *,
    scale: Union[None, float, str] = None,
    patches: Optional[int] = None,
    alpha: float = 30.0,
    features: Union[None, str, float] = None,
    extra_loops: bool = False,
    optimize: bool = True,
    quad_mesh: bool = False,
    edge_length: Optional[float] = None,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    name: str = "<arrays>",
) -> Dict[str, Any]: ...
