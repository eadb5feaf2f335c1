"""pardem.jit.kernel: cached Numba kernels without reference counting."""
import numpy as np
import pytest
from numba import njit

from pardem.jit import NO_REFCOUNT, kernel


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
