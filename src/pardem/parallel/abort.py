"""Never hang: a failure on one rank ends every rank.

When an MPI launch has more than one rank, a rank that fails while the others wait in a
collective would leave them waiting forever. `abort_all_ranks` prints the failure (from
rank 0 when it fails too, so the message appears once in the usual case) and calls
MPI_Abort, which ends the whole job with the given exit status.
"""
from __future__ import annotations

import sys
import time

from pardem.cli.console import launched_under_mpi

# A failing non-root rank waits this long so that, when every rank fails the same way,
# rank 0's message comes out alone before the job is aborted.
GRACE_SECONDS = 0.5


def world_size() -> int:
    if not launched_under_mpi():
        return 1
    from mpi4py import MPI

    return MPI.COMM_WORLD.size


def abort_all_ranks(message: str, exit_code: int) -> None:
    """Print `message` and abort the MPI job with `exit_code` (returns only outside an
    MPI launch). Under `mpirun -n 1` too: a plain non-zero exit there gets mpirun's
    "non-zero exit code" banner after the message, an abort nothing (pardem sets
    Open MPI's quiet mode, parallel.mpi_env)."""
    if not launched_under_mpi():
        return
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    if world.rank != 0:
        time.sleep(GRACE_SECONDS)
        message = f"[rank {world.rank}] {message}"
    sys.stderr.write(message.rstrip("\n") + "\n")
    sys.stderr.flush()
    world.Abort(exit_code)
