"""pardem.front_end: Numba's front end made quicker, the machine code unchanged."""
import json
import os
import subprocess
import sys
import textwrap

from numba.core import ir, targetconfig
from numba.core.compiler import Flags

from pardem import front_end
from pardem.jit import cached_object_code

# A module of kernels in the shapes pardem's take: inlined helpers called from several
# sites and nested, a loop with branches, and an overload inlined by argument type
# (contact.narrow.plain_path's pattern).
KERNELS = '''
import numpy as np
from numba import types
from numba.extending import overload

from pardem.jit import kernel


def by_type(x):
    return 0.0


@overload(by_type, inline="always")
def _by_type(x):
    if isinstance(x, types.NoneType):
        return lambda x: 0.0
    return lambda x: 2.0 * x


@kernel(inline="always")
def square(x):
    return x * x


@kernel(inline="always")
def norm(a, b, c):
    return square(a) + square(b) + square(c)


@kernel
def mixed(values, out, flag):
    for i in range(values.shape[0]):
        s = norm(values[i], 1.0, 2.0)
        if s > 3.0:
            out[i] = norm(s, values[i], 0.5) + by_type(flag)
        else:
            out[i] = by_type(flag) - s
'''

# Compiles the kernels above and one of pardem's (the surface distance, plain and general
# shape kernels inlined), and says whether the changes were in place during the compile.
SCRIPT = '''
import json, sys
import numpy as np
from numba.core import event, ir
sys.path.insert(0, sys.argv[1])
import front_end_kernels as kernels
from pardem import front_end
from pardem.contact.narrow import surface_distance

seen = []
class Listener(event.Listener):
    def on_start(self, ev):
        seen.append(vars(ir.Scope).get("__deepcopy__") is front_end._shared)
    def on_end(self, ev):
        pass
event.register("numba:compile", Listener())
out = np.zeros(4)
kernels.mixed(np.arange(4.0), out, None)
kernels.mixed(np.arange(4.0), out, 1.5)
params = np.array([1.0, 1.2, 1.5, 1.0, 1.2, 1.5, 4.0, 4.0])
t, ok = surface_distance(params, np.zeros(3), np.eye(3), np.array([0.2, 0.1, 0.3]),
                         np.array([0.0, 0.6, 0.8]), 0.5, 1e-12, np.zeros(3), False)
print(json.dumps({"changed": seen, "t": t, "ok": bool(ok), "out": out.tolist()}))
'''


def test_the_changes_apply_to_this_numba():
    """If Numba's internals move on, the speed-up goes silently: this says so."""
    assert front_end.available()


def test_quick_values_are_numbas():
    flags = Flags()
    assert front_end._quick_values(flags) == targetconfig.TargetConfig.values(flags)
    flags.nrt = True
    flags.error_model = "numpy"
    flags.inline = "always"
    flags.fastmath = True
    assert front_end._quick_values(flags) == targetconfig.TargetConfig.values(flags)
    assert front_end._quick_values(flags)["error_model"] == "numpy"


def test_the_changes_last_for_the_compile_only():
    original_values = targetconfig.TargetConfig.values
    with front_end.compiling():
        assert targetconfig.TargetConfig.values is front_end._quick_values
        with front_end.compiling():  # a kernel's compile compiles the kernels it calls
            assert vars(ir.Scope)["__deepcopy__"] is front_end._shared
        assert vars(ir.Loc)["__deepcopy__"] is front_end._shared
    assert targetconfig.TargetConfig.values is original_values
    assert "__deepcopy__" not in vars(ir.Loc)
    assert "__deepcopy__" not in vars(ir.Scope)


def test_a_failed_compile_restores_numba():
    try:
        with front_end.compiling():
            raise RuntimeError("a compile failed")
    except RuntimeError:
        pass
    assert "__deepcopy__" not in vars(ir.Scope)
    assert getattr(front_end._state, "depth", 0) == 0


def _compile(tmp_path, quick: bool):
    (tmp_path / "front_end_kernels.py").write_text(textwrap.dedent(KERNELS))
    cache = tmp_path / f"cache-{quick}"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
               PARDEM_FAST_FRONT_END="1" if quick else "0")
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1]), cached_object_code(cache)


def test_kernels_compile_to_the_same_machine_code(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))  # the cached code's pickles name the module
    quick, quick_code = _compile(tmp_path, True)
    plain, plain_code = _compile(tmp_path, False)
    assert quick["changed"] and all(quick["changed"])
    assert plain["changed"] and not any(plain["changed"])
    # mixed twice (flag None and float), surface_distance once
    assert sum(name.startswith("front_end_kernels.mixed") for name in quick_code) == 2
    assert any(name.startswith("narrow.surface_distance") for name in quick_code)
    assert quick_code.keys() == plain_code.keys()
    for name in quick_code:
        assert quick_code[name], name
        assert quick_code[name] == plain_code[name], name
    assert quick["ok"] and quick["t"] == plain["t"] and quick["out"] == plain["out"]
