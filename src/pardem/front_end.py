"""Numba's front end made quicker for pardem's kernels (issue 8: the cold start).

Most of a cold start is Numba's front end, not LLVM (benchmarks/README.md, "Start-up").
Three of its costs go without changing what it produces:

1. `TargetConfig.values()`. Every overload template tried at every call site, while
   typing and again while lowering, hashes and compares the compiler flags (an array
   load tries seven getitem overloads first: strings, lists, tuples, typed dicts...), and each hash reads all of the flags'
   22 options through a property each. The quick version reads the same dict
   straight from the stored values (`_values.get(name, default)`, which is exactly
   what each property does).
2. `ir.Loc`, a source position, is deep-copied with every statement of an inlined
   helper. Numba's own copies of `Var`, `Const` and `FreeVar` already share it: a
   Loc is never changed once made (only its lazily read source lines are filled in).
3. `ir.Scope`. Inlining copies a helper's IR block by block, and each block's copy
   deep-copies the scope, with every variable of the function in it: a cost of
   blocks x variables per inlined call. Here the copies share the scope.

The machine code is the same byte for byte, object code and LLVM bitcode alike: every
kernel of the default, sphere, egg (poly-superquadric), dumbbell (multi-superquadric)
and cylinder-like (n1 != n2) scenes was compiled with and without the changes
(benchmarks/check_front_end.py: 226 kernels), and tests/test_front_end.py does the
same for a few kernels. The changes are made only while a pardem kernel compiles
(`compiling`, which holds Numba's compiler lock, so no other thread's compile sees
them) and only when Numba's internals are the ones they were written against
(`available`). `PARDEM_FAST_FRONT_END=0`, set before pardem is imported, turns them
off.
"""
from __future__ import annotations

import os
import threading
from contextlib import contextmanager

ENABLE_VARIABLE = "PARDEM_FAST_FRONT_END"


def _quick_values(self) -> dict:
    """TargetConfig.values() without a property call per option."""
    stored = self._values
    return {name: stored.get(name, option._default) for name, option in self.options.items()}


def _shared(self, memo):
    """A deep copy that shares the object."""
    return self


def _changes() -> tuple:
    """(class, attribute, replacement, original) for each change, original None where the
    class has no attribute of its own; () when Numba's internals differ from what the
    changes were written against (then nothing is changed)."""
    try:
        from numba.core import ir, targetconfig
        from numba.core.compiler import Flags

        if any("__deepcopy__" in vars(cls) for cls in (ir.Loc, ir.Scope)):
            return ()
        sample = Flags()
        sample.nrt = True
        sample.error_model = "numpy"
        if _quick_values(sample) != targetconfig.TargetConfig.values(sample):
            return ()
        return ((targetconfig.TargetConfig, "values", _quick_values,
                 vars(targetconfig.TargetConfig)["values"]),
                (ir.Loc, "__deepcopy__", _shared, None),
                (ir.Scope, "__deepcopy__", _shared, None))
    except Exception:  # noqa: BLE001 - any surprise in Numba's internals: change nothing
        return ()


_CHANGES = _changes()
_state = threading.local()


def available() -> bool:
    """True when the changes apply to this Numba."""
    return bool(_CHANGES)


def enabled() -> bool:
    """Available, and not switched off by PARDEM_FAST_FRONT_END=0."""
    return available() and os.environ.get(ENABLE_VARIABLE, "1").strip() != "0"


def _put(replacing: bool) -> None:
    """Every change made (replacing) or undone."""
    for owner, name, replacement, original in _CHANGES:
        value = replacement if replacing else original
        if value is None:
            delattr(owner, name)
        else:
            setattr(owner, name, value)


@contextmanager
def compiling():
    """The changes in place for the duration (re-entrant: a kernel's compile compiles
    the kernels it calls), under Numba's compiler lock."""
    from numba.core.compiler_lock import global_compiler_lock

    with global_compiler_lock:
        depth = getattr(_state, "depth", 0)
        if depth == 0:
            _put(True)
        _state.depth = depth + 1
        try:
            yield
        finally:
            _state.depth = depth
            if depth == 0:
                _put(False)


def quicken(dispatcher):
    """`dispatcher` (a Numba dispatcher) with its compiles made under `compiling`: every
    compile goes through its `compile` method (a call from Python, a caller's typing,
    the compile helper's jobs), which this wraps. Unchanged when not enabled."""
    if not enabled():
        return dispatcher
    compile_signature = dispatcher.compile

    def compile(sig):
        with compiling():
            return compile_signature(sig)

    compile.__doc__ = compile_signature.__doc__
    dispatcher.compile = compile
    return dispatcher
