"""Per-body arrays as rows of words (pardem.parallel.rows): bit-exact both ways."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.parallel.rows import (copy_rows, empty_arrays, gathered, row_layout, scattered,
                                  word_views)


def awkward_arrays(count: int, seed: int) -> dict[str, np.ndarray]:
    """Float bit patterns NumPy arithmetic would not keep (NaN payloads, -0.0,
    subnormals, inf), int64 extremes, trailing shapes of 0 to 4 dims."""
    rng = np.random.default_rng(seed)
    floats = rng.normal(size=(count, 3))
    special = np.array([np.nan, -0.0, 5e-324, np.inf, -np.inf])
    floats.reshape(-1)[: special.size] = special
    payload_nan = np.array([0x7FF0000000000ABC], dtype=np.int64).view(np.float64)[0]
    floats[count - 1, 2] = payload_nan
    return {
        "id": rng.permutation(10 * count)[:count].astype(np.int64),
        "big": np.array([np.iinfo(np.int64).min, np.iinfo(np.int64).max, -1, 0] * count,
                        dtype=np.int64)[:count],
        "position": floats,
        "scalar": rng.uniform(size=count),
        "block": rng.normal(size=(count, 2, 2)),
        "nothing": np.zeros((count, 0)),
    }


def bits(array: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(array).view(np.uint8)


def test_layout_is_in_name_order_with_word_columns():
    arrays = awkward_arrays(5, seed=1)
    layout = row_layout(arrays)
    assert layout.names == tuple(sorted(arrays))
    assert layout.words == 1 + 4 + 1 + 0 + 3 + 1
    assert layout.column("block") == 1 and layout.column("position") == 1 + 4 + 1 + 0
    assert row_layout(arrays) is layout  # cached


def test_rows_travel_bit_exactly_both_ways():
    arrays = awkward_arrays(40, seed=2)
    layout = row_layout(arrays)
    rows = np.array([39, 0, 7, 7, 12])
    words = gathered(word_views(arrays, layout), rows, layout)
    back = scattered(words, layout)
    for name, array in arrays.items():
        assert back[name].dtype == array.dtype and back[name].shape == (rows.size,) + array.shape[1:]
        assert back[name].flags.c_contiguous
        np.testing.assert_array_equal(bits(back[name]), bits(array[rows]), err_msg=name)


def test_word_views_are_views_of_the_arrays():
    arrays = awkward_arrays(6, seed=3)
    layout = row_layout(arrays)
    views = word_views(arrays, layout)
    views[layout.names.index("scalar")][2, 0] = np.float64(0.25).view(np.int64)
    assert arrays["scalar"][2] == 0.25


def test_copy_rows_places_rows_and_leaves_the_others():
    arrays = awkward_arrays(30, seed=4)
    layout = row_layout(arrays)
    target, target_views = empty_arrays(layout, 10)
    for array in target.values():
        array.reshape(-1).view(np.uint8)[:] = 0xAB
    untouched = {name: array.copy() for name, array in target.items()}
    source_rows = np.array([29, 3, 17], dtype=np.int64)
    target_rows = np.array([9, 0, 4], dtype=np.int64)
    copy_rows(word_views(arrays, layout), source_rows, target_views, target_rows)
    for name, array in arrays.items():
        np.testing.assert_array_equal(bits(target[name][target_rows]), bits(array[source_rows]))
        others = np.setdiff1d(np.arange(10), target_rows)
        np.testing.assert_array_equal(bits(target[name][others]), bits(untouched[name][others]))


def test_no_rows_and_no_fields():
    arrays = awkward_arrays(4, seed=5)
    layout = row_layout(arrays)
    words = gathered(word_views(arrays, layout), np.empty(0, dtype=np.int64), layout)
    assert words.shape == (0, layout.words)
    assert all(len(array) == 0 for array in scattered(words, layout).values())
    empty = {name: array[:0] for name, array in arrays.items()}
    assert gathered(word_views(empty, layout), np.empty(0, dtype=np.int64), layout).shape == (0, layout.words)


@pytest.mark.parametrize("dtype", [np.int32, np.float32, np.bool_, np.uint8, np.complex128])
def test_items_other_than_eight_bytes_are_refused_by_name(dtype):
    arrays = {"id": np.arange(3, dtype=np.int64), "tag": np.zeros(3, dtype=dtype)}
    with pytest.raises(ValueError, match="'tag'"):
        row_layout(arrays)
