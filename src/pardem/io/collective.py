"""Collective row writes into one HDF5 dataset from every rank, and closing such a file
after an error.

h5py's high-level ``dset[a:b] = rows`` returns early, without calling H5Dwrite, when the
selection is empty.  In a collective transfer every rank must take part, so a rank that
owns zero particles would leave the others waiting forever.  This module therefore always
goes through the low-level API, with a "none" selection on ranks that have nothing to
write, so the collective call is made on every rank.
"""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import h5py
import numpy as np

from pardem.errors import AGREED_ERRORS


def may_close_after(error: BaseException, comm) -> bool:
    """Whether a file open on `comm`'s ranks may be closed, a collective call, after
    `error`: on one rank, or after an error pardem raises on every rank together
    (AGREED_ERRORS). Any other exception only this rank may have met (a bug): the others
    may wait elsewhere, so the file stays open for the abort that follows
    (pardem.parallel.abort) to end the job."""
    return comm is None or comm.size == 1 or isinstance(error, AGREED_ERRORS)


@contextmanager
def collective_file(path: str | Path, comm) -> Iterator[h5py.File]:
    """A new HDF5 file written by `comm`'s ranks (MPI-IO; a serial file without comm),
    closed on leaving unless may_close_after forbids it."""
    options = {"driver": "mpio", "comm": comm} if comm is not None else {}
    file = h5py.File(path, "w", **options)
    try:
        yield file
    except BaseException as error:
        if may_close_after(error, comm):
            file.close()
        raise
    file.close()


def write_rows_collective(dataset: h5py.Dataset, start: int, rows: np.ndarray) -> None:
    """Write ``rows`` into ``dataset[start:start + len(rows)]``, collectively on all ranks.

    Every rank of the file's communicator must call this for the same dataset, in the
    same order, even with zero rows.  ``rows`` must already have the dataset's dtype:
    a conversion would make HDF5 quietly fall back to independent I/O.
    """
    rows = np.ascontiguousarray(rows)
    if rows.dtype != dataset.dtype:
        raise TypeError(f"{dataset.name}: rows are {rows.dtype}, dataset is {dataset.dtype}")
    if rows.shape[1:] != dataset.shape[1:]:
        raise ValueError(f"{dataset.name}: row shape {rows.shape[1:]} != {dataset.shape[1:]}")
    count = rows.shape[0]
    file_space = dataset.id.get_space()
    if count:
        file_space.select_hyperslab((start,) + (0,) * (dataset.ndim - 1), rows.shape)
        memory_space = h5py.h5s.create_simple(rows.shape)
        buffer = rows
    else:
        file_space.select_none()
        memory_space = h5py.h5s.create_simple((1,) + dataset.shape[1:])
        memory_space.select_none()
        buffer = np.zeros((1,) + dataset.shape[1:], dtype=dataset.dtype)
    transfer = h5py.h5p.create(h5py.h5p.DATASET_XFER)
    transfer.set_dxpl_mpio(h5py.h5fd.MPIO_COLLECTIVE)
    dataset.id.write(memory_space, file_space, buffer, dxpl=transfer)
