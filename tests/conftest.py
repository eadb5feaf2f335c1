"""Test harness shared by the serial and the two-rank runs.

Under ``mpirun -n K pytest --with-mpi`` a test that fails on one rank while the other
ranks wait in a collective would hang CI until its time limit.  So whenever a test
fails on any rank of a multi-rank run, this rank prints the failure and calls
MPI_Abort, which ends every rank at once.  The per-test time limit (pytest-timeout,
``timeout`` in pyproject.toml) turns a hang into such a failure.
"""
from __future__ import annotations

import os
import sys

import pytest


def _launched_under_mpi() -> bool:
    return any(k in os.environ for k in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"))


def _world():
    if not _launched_under_mpi():
        return None
    from mpi4py import MPI

    return MPI.COMM_WORLD if MPI.COMM_WORLD.size > 1 else None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if not report.failed:
        return
    world = _world()
    if world is None:
        return
    sys.stderr.write(
        f"\n[rank {world.rank}/{world.size}] FAILED {item.nodeid} ({report.when}); "
        "aborting all ranks\n"
    )
    sys.stderr.write(str(report.longrepr) + "\n")
    sys.stderr.flush()
    world.Abort(1)


@pytest.fixture
def mpi_tmp_path(tmp_path_factory):
    """A temporary folder shared by all ranks (rank 0 makes it, the others learn its name)."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    path = str(tmp_path_factory.mktemp("mpi")) if comm.rank == 0 else None
    import pathlib

    return pathlib.Path(comm.bcast(path, root=0))
