"""Kinematics of electrohydraulic Stewart-Gough platforms.

SI units everywhere (m, rad, N); quaternions in (w, x, y, z) order. The
algorithms live in the Rust crate stewart-core; this package wraps them.
"""

from ._stewart import (
    ConvergenceError,
    FkSolution,
    Geometry,
    LimitError,
    Pose,
    SingularityError,
    StewartError,
    __version__,
)

__all__ = [
    "ConvergenceError",
    "FkSolution",
    "Geometry",
    "LimitError",
    "Pose",
    "SingularityError",
    "StewartError",
    "__version__",
]
