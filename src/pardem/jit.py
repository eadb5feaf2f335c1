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
`njit(cache=True)` (correct, only slower). A kernel compiles with pardem.front_end's
changes to Numba's front end (the same machine code, sooner).
"""
from __future__ import annotations

import pickle
from pathlib import Path

from numba import njit, types
from numba.core.options import DefaultOptions
from numba.extending import intrinsic

from pardem.front_end import quicken

NO_REFCOUNT = {"_nrt": False} if hasattr(DefaultOptions, "_nrt") else {}


def kernel(func=None, *, inline: str = "never"):
    """`@kernel` or `@kernel(inline="always")`: a cached, non-allocating Numba kernel,
    compiled with pardem.front_end's quicker front end."""
    options = dict(cache=True, inline=inline, error_model="numpy", **NO_REFCOUNT)

    def compiled(f):
        return quicken(njit(**options)(f))
    return compiled if func is None else compiled(func)


def allocating(func):
    """`@allocating`: a cached Numba function with reference counting, so it may allocate
    (the thin wrappers that make a kernel's scratch arrays), compiled with
    pardem.front_end's quicker front end."""
    return quicken(njit(cache=True)(func))


@intrinsic
def select(typingctx, condition, if_true, if_false):
    """`if_true if condition else if_false` as one LLVM select: both values are computed,
    and the kernel gets no branch. A conditional expression is a branch and a join in
    Numba's IR, and its front end's time grows with their number in an inlined kernel
    (the batched warm solves: benchmarks/README.md, "The octant pick without a branch").
    For values without side effects only (a kernel's arithmetic under NumPy's error
    model)."""
    if not isinstance(condition, types.Boolean) or if_true != if_false:
        return None

    def codegen(context, builder, signature, args):
        return builder.select(args[0], args[1], args[2])
    return if_true(condition, if_true, if_false), codegen


def cached_signatures(cache_dir: str | Path) -> dict[str, list[str]]:
    """The argument-type signatures of every kernel in a Numba cache folder (its `.nbi`
    index files: a pickled Numba version, then (source stamp, {(signature, target,
    bytecode hashes): data file})), keyed by the index file's name
    (`module.function-line.pyXY.nbi`). A kernel that a scene compiles under two
    signatures shows two: an integer constant passed to a kernel call is a
    `Literal[int]` type of its own, so it compiles the callee once more
    (benchmarks/README.md, "Start-up")."""
    found = {}
    for index in sorted(Path(cache_dir).rglob("*.nbi")):
        with open(index, "rb") as f:
            pickle.load(f)  # Numba's version
            _, overloads = pickle.loads(f.read())
        found[index.name] = sorted(str(key[0]) for key in overloads)
    return found


def cached_object_code(cache_dir: str | Path) -> dict[str, bytes]:
    """The compiled code of every kernel in a Numba cache folder, keyed by data file name
    (`module.function-line.pyXY.K.nbc`, one per signature): each file is a pickle whose
    first item is the serialised code library (name, "object", (object code, LLVM
    bitcode)), returned as the two joined (another kind of library is a ValueError).
    Two compiles whose files here are equal produced the same machine code
    (pardem.front_end). The pickles name the kernels' modules: they must be importable
    here."""
    found = {}
    for data in sorted(Path(cache_dir).rglob("*.nbc")):
        with open(data, "rb") as f:
            _, kind, payload = pickle.loads(f.read())[0]
        if kind != "object":  # another serialisation: nothing to compare byte for byte
            raise ValueError(f"{data}: a code library of kind {kind!r}, not 'object'")
        object_code, bitcode = payload
        found[data.name] = object_code + bitcode
    return found
