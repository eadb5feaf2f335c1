"""Alltoallv between two ranks against message size (pardem.parallel.mpi_env): the best
of three loops of 5,000 calls, each rank sending NBYTES to the other.

    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_alltoallv.py
    OMPI_MCA_btl_vader_eager_limit=4096 scripts/mpirun -n 2 ... (Open MPI's default)

pardem sets the eager limit when it is imported, so this script imports pardem first,
as a run does; a variable set by the caller wins.
"""
import os
import time

import numpy as np

import pardem  # noqa: F401  (sets the transport defaults before MPI starts)
from mpi4py import MPI

SIZES = (4000, 14500, 30000, 60000, 200000)  # bytes; 14.5 KB: the 1500-sphere bed's refresh


def main() -> None:
    comm = MPI.COMM_WORLD
    if comm.size != 2:
        raise SystemExit("bench_alltoallv.py: run it on 2 ranks")
    row = []
    for nbytes in SIZES:
        n = nbytes // 8
        send, recv = np.ones(2 * n), np.empty(2 * n)
        counts = [0, n] if comm.rank == 0 else [n, 0]
        displacements = [0, 0]
        best = float("inf")
        for _ in range(3):
            comm.Barrier()
            started = time.perf_counter()
            for _ in range(5000):
                comm.Alltoallv([send, (counts, displacements), MPI.DOUBLE],
                               [recv, (counts, displacements), MPI.DOUBLE])
            best = min(best, (time.perf_counter() - started) / 5000)
        row.append(f"{nbytes} B {best * 1e6:.1f} us")
    if comm.rank == 0:
        limit = os.environ.get("OMPI_MCA_btl_vader_eager_limit", "unset")
        print(f"eager limit {limit}: " + ", ".join(row))


if __name__ == "__main__":
    main()
