"""Rank-aware, verbosity-aware printing: under MPI only rank 0 prints."""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass

QUIET, NORMAL, VERBOSE = 0, 1, 2

# Set by Open MPI, MPICH/Hydra and PMIx launchers respectively.
_MPI_LAUNCH_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")


def launched_under_mpi() -> bool:
    return any(name in os.environ for name in _MPI_LAUNCH_VARIABLES)


def mpi_rank() -> int:
    """This process's rank; mpi4py is imported only under an MPI launch (it is slow)."""
    if not launched_under_mpi():
        return 0
    from mpi4py import MPI

    return MPI.COMM_WORLD.rank


@dataclass(frozen=True)
class Console:
    verbosity: int
    is_root: bool

    def info(self, line: str) -> None:
        """Normal output (stdout); silenced by --quiet."""
        if self.is_root and self.verbosity >= NORMAL:
            print(line, flush=True)

    def detail(self, line: str) -> None:
        """Extra output (stdout) shown only with --verbose."""
        if self.is_root and self.verbosity >= VERBOSE:
            print(line, flush=True)

    def warn(self, line: str) -> None:
        """A warning (stderr); silenced by --quiet."""
        if self.is_root and self.verbosity >= NORMAL:
            print(line, file=sys.stderr, flush=True)

    def error(self, line: str) -> None:
        """An error (stderr); always shown."""
        if self.is_root:
            print(line, file=sys.stderr, flush=True)
