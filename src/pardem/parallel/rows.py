"""Per-body arrays as rows of 8-byte words, for messages between ranks.

A body that migrates or is sent as a ghost travels as one row holding all its arrays
(`id`, `position`, ... : bodies.STATE_ARRAYS), so a migration or a ghost exchange is one
Alltoallv whatever the fields. Every array's items are 8 bytes (int64, float64: the
fixed dtypes pardem's kernels compile for), so each array is viewed, without a copy, as
(N, w) int64 words and a row is the fields' words side by side: the kernels here move
rows between the arrays and a message in one pass over the rows. NumPy moved them a
field at a time, or concatenated the fields along the row, both a call a field: half
of a rebuild that migrates bodies went there (benchmarks/README.md, "A migration in rows
of words").
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pardem.jit import kernel

WORD_BYTES = 8


class RowLayout(NamedTuple):
    """The fields of a row in name order (the same on every rank)."""
    names: tuple[str, ...]
    dtypes: tuple[np.dtype, ...]
    trailing: tuple[tuple[int, ...], ...]   # each array's shape after its rows
    widths: tuple[int, ...]                 # words of each field in a row
    words: int                              # words in a row

    def column(self, name: str) -> int:
        """The first word of field `name` in a row."""
        return sum(self.widths[:self.names.index(name)])


_LAYOUTS: dict[tuple, RowLayout] = {}


def row_layout(arrays: dict[str, np.ndarray]) -> RowLayout:
    """The row layout of `arrays` (cached by names, dtypes and shapes: a rebuild asks
    for it several times). Raises ValueError for an array whose items are not 8 bytes."""
    signature = tuple((name, array.dtype, array.shape[1:])
                      for name, array in sorted(arrays.items()))
    layout = _LAYOUTS.get(signature)
    if layout is None:
        for name, dtype, _ in signature:
            if dtype.itemsize != WORD_BYTES:
                raise ValueError(f"per-body array {name!r} has {dtype.itemsize}-byte items "
                                 f"({dtype}): rows between ranks hold 8-byte items only "
                                 f"(int64, float64)")
        names, dtypes, trailing = zip(*signature) if signature else ((), (), ())
        widths = tuple(math.prod(shape) for shape in trailing)
        layout = RowLayout(names, dtypes, trailing, widths, sum(widths))
        _LAYOUTS[signature] = layout
    return layout


def word_views(arrays: dict[str, np.ndarray], layout: RowLayout) -> tuple[np.ndarray, ...]:
    """Each array as (N, width) int64 words, in layout order: views where the array is
    C-contiguous (writing into them writes the array), else of a copy."""
    return tuple(np.ascontiguousarray(arrays[name]).view(np.int64).reshape(-1, width)
                 if width else np.empty((len(arrays[name]), 0), dtype=np.int64)
                 for name, width in zip(layout.names, layout.widths))


def empty_arrays(layout: RowLayout, count: int) -> tuple[dict[str, np.ndarray],
                                                        tuple[np.ndarray, ...]]:
    """Uninitialised arrays of `count` rows in the layout's dtypes and shapes, and their
    word views (as word_views gives them)."""
    views = tuple(np.empty((count, width), dtype=np.int64) for width in layout.widths)
    arrays = {name: view.view(dtype).reshape((count,) + shape)
              for name, dtype, shape, view in zip(layout.names, layout.dtypes,
                                                  layout.trailing, views)}
    return arrays, views


@kernel
def gather_rows(fields, rows, out):
    """out[r] = the words of row rows[r] of the fields (a tuple of (N, w) int64 views),
    field after field; out is (len(rows), words) int64."""
    column = 0
    for field in fields:
        width = field.shape[1]
        for r in range(rows.shape[0]):
            source = rows[r]
            for c in range(width):
                out[r, column + c] = field[source, c]
        column += width


@kernel
def scatter_rows(words, fields, rows):
    """The inverse of gather_rows: row rows[r] of the fields takes the words words[r]."""
    column = 0
    for field in fields:
        width = field.shape[1]
        for r in range(rows.shape[0]):
            target = rows[r]
            for c in range(width):
                field[target, c] = words[r, column + c]
        column += width


@kernel
def copy_rows(sources, source_rows, targets, target_rows):
    """Row target_rows[r] of each target field takes row source_rows[r] of its source
    field (two tuples of views in the same layout)."""
    for k in range(len(sources)):
        source = sources[k]
        target = targets[k]
        for r in range(source_rows.shape[0]):
            i = source_rows[r]
            j = target_rows[r]
            for c in range(source.shape[1]):
                target[j, c] = source[i, c]


def gathered(views: tuple[np.ndarray, ...], rows: np.ndarray, layout: RowLayout) -> np.ndarray:
    """The rows `rows` of arrays (their word_views) as a (len(rows), words) int64 matrix."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    out = np.empty((rows.size, layout.words), dtype=np.int64)
    if layout.names:
        gather_rows(views, rows, out)
    return out


def scattered(words: np.ndarray, layout: RowLayout) -> dict[str, np.ndarray]:
    """New arrays holding the rows of a gathered matrix, in order."""
    arrays, views = empty_arrays(layout, words.shape[0])
    if layout.names:
        scatter_rows(np.ascontiguousarray(words), views,
                     np.arange(words.shape[0], dtype=np.int64))
    return arrays
