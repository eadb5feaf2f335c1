"""pardem.jit.kernel: cached Numba kernels without reference counting; pardem.jit.select."""
import re

import numpy as np
import pytest
from numba import njit

from pardem.jit import NO_REFCOUNT, kernel, select


@njit
def _row_sum(row):
    return row[0] + row[1] + row[2]


@kernel
def _row_sums(values, out):
    for k in range(values.shape[0]):
        # a view handed to a call: with NRT an atomic incref / decref per row
        out[k] = _row_sum(values[k])


@njit
def _row_sums_refcounted(values, out):
    for k in range(values.shape[0]):
        out[k] = _row_sum(values[k])


def _llvm(dispatcher, *args):
    """LLVM of a fresh, uncached compile with the dispatcher's options (a kernel loaded
    from the on-disk cache has no IR to inspect)."""
    options = {k: v for k, v in dispatcher.targetoptions.items() if k != "nopython"}
    fresh = njit(**options)(dispatcher.py_func)
    fresh(*args)
    return fresh.inspect_llvm(fresh.signatures[0])


def test_kernel_takes_views_without_reference_counting():
    values = np.arange(12.0).reshape(4, 3)
    out = np.zeros(4)
    _row_sums(values, out)
    np.testing.assert_array_equal(out, values.sum(axis=1))
    assert NO_REFCOUNT == {"_nrt": False}, "this Numba has no _nrt option: kernels run refcounted"
    # the control proves the check can fail: the ordinary njit loop increfs its views
    assert "NRT_incref" in _llvm(_row_sums_refcounted, values, out)
    assert "NRT_incref" not in _llvm(_row_sums, values, out)


def test_kernel_refuses_to_allocate():
    @kernel
    def allocating(n):
        return np.zeros(n).sum()

    with pytest.raises(Exception, match="NRT|Only accept returning of array"):
        allocating(3)


def test_hot_sweeps_are_kernels():
    from pardem.forces import batch, sweep
    from pardem import stepping
    for loop in (sweep._pair_sweep, sweep._sphere_pair_sweep, sweep._wall_sweep,
                 sweep._flush_pairs, batch.evaluate_queue, stepping.advance_spheres,
                 stepping.advance_general):
        assert loop.targetoptions.get("_nrt") is False


def test_kernels_divide_by_zero_as_numpy_does():
    """NumPy's error model: no zero test or exception path on a division (what lets the
    batched laws vectorise), so 1 / 0 is inf and 0 / 0 is nan."""
    @kernel
    def ratio(a, b):
        return a / b

    assert ratio(1.0, 0.0) == np.inf
    assert np.isnan(ratio(0.0, 0.0))


@kernel
def _octant_axes(x, plus, minus, out):
    for k in range(x.size):
        out[k] = select(x[k] >= 0.0, plus, minus)


def test_select_is_a_conditional_expression_without_a_branch():
    """pardem.jit.select: the value of `if_true if condition else if_false` (-0.0 picks
    the positive octant, as the conditional expression does), and a loop of it is one
    vectorised block with no branch of its own."""
    x = np.array([-2.0, -0.0, 0.0, 3.0, np.nan] * 4)
    out = np.empty_like(x)
    _octant_axes(x, 1.5, 0.5, out)
    np.testing.assert_array_equal(out, [1.5 if v >= 0.0 else 0.5 for v in x])
    text = _llvm(_octant_axes, x, 1.5, 0.5, out)
    assert re.search(r"select <\d+ x i1>", text)
