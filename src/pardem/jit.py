"""The Numba decorator of pardem's loop and physics kernels.

`kernel` is `numba.njit(cache=True)` without Numba's reference counting (NRT). With NRT
every array view taken inside a loop (`position[i]`, a workspace row) costs an atomic
increment and decrement of its parent's counter: in the contact sweep that was half of
the time of a sphere contact and most of a warm superquadric solve (benchmarks/README.md,
"Reference counting"). A `kernel` therefore must not allocate: callers that need scratch
arrays allocate them in an ordinary `njit` wrapper (or in Python) and pass them in.
Views of the arguments are safe: the caller owns the arrays for the call's duration.

Kernels also take NumPy's error model: a float division by zero gives inf or nan (which
the kernels guard against where it matters) instead of raising. Python's model puts a
zero test and an exception path on every division; without them the superquadric step is
about 4 % faster, the default scene compiles about 12 % quicker (benchmarks/README.md,
"Start-up"), and loops of divisions can be vectorised (forces.batch).

Numba exposes the switch as the target option `_nrt`; a Numba without it gets plain
`njit(cache=True)` (correct, only slower).
"""
from __future__ import annotations

from numba import njit
from numba.core.options import DefaultOptions

NO_REFCOUNT = {"_nrt": False} if hasattr(DefaultOptions, "_nrt") else {}


def kernel(func=None, *, inline: str = "never"):
    """`@kernel` or `@kernel(inline="always")`: a cached, non-allocating Numba kernel."""
    options = dict(cache=True, inline=inline, error_model="numpy", **NO_REFCOUNT)
    if func is None:
        return njit(**options)
    return njit(**options)(func)
