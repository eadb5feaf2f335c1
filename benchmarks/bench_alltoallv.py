"""Alltoallv between two ranks against message size (pardem.parallel.mpi_env): the best
of three loops of 5,000 calls, each rank sending NBYTES to the other.

    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_alltoallv.py
    OMPI_MCA_btl_vader_eager_limit=4096 scripts/mpirun -n 2 ... (Open MPI's default)
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_alltoallv.py --work 170

--work US: instead, a step loop without pardem, each rank doing a fixed US microseconds
of arithmetic and then one 14.5 KB Alltoallv (the sphere bed's refresh), 20,000 steps:
the median time in the Alltoallv is what this machine's jitter costs a bulk-synchronous
step (compare --work 0, the calls back to back).

pardem sets the eager limit when it is imported, so this script imports pardem first,
as a run does; a variable set by the caller wins.
"""
import argparse
import os
import time

import numba
import numpy as np

import pardem  # noqa: F401  (sets the transport defaults before MPI starts)
from mpi4py import MPI

SIZES = (4000, 14500, 30000, 60000, 200000)  # bytes; 14.5 KB: the 1500-sphere bed's refresh


@numba.njit(cache=True)
def arithmetic(values, repeats):
    """A fixed amount of work: `repeats` dependent passes over `values`."""
    total = 0.0
    for _ in range(repeats):
        for i in range(values.shape[0]):
            total += values[i] * 1.0000001
            values[i] = total * 1e-9
    return total


def steps_with_work(comm, microseconds: float) -> None:
    """Rank 0 prints each rank's median compute and median Alltoallv time a step."""
    values = np.ones(2000)
    arithmetic(values, 10)
    started = time.perf_counter()
    arithmetic(values, 1000)
    per_pass = (time.perf_counter() - started) / 1000
    repeats = comm.bcast(int(round(microseconds * 1e-6 / per_pass)))
    n = 14500 // 8
    send, recv = np.ones(2 * n), np.empty(2 * n)
    counts = [0, n] if comm.rank == 0 else [n, 0]
    steps = 20000
    compute, exchange = np.empty(steps), np.empty(steps)
    comm.Barrier()
    for step in range(steps):
        started = time.perf_counter()
        arithmetic(values, repeats)
        computed = time.perf_counter()
        comm.Alltoallv([send, (counts, [0, 0]), MPI.DOUBLE], [recv, (counts, [0, 0]), MPI.DOUBLE])
        compute[step], exchange[step] = computed - started, time.perf_counter() - computed
    rows = comm.gather((np.median(compute) * 1e6, np.median(exchange) * 1e6,
                        np.mean(exchange) * 1e6))
    if comm.rank == 0:
        for rank, (work, median, mean) in enumerate(rows):
            print(f"rank {rank}: work {work:.1f} us a step, Alltoallv median {median:.1f} us "
                  f"(mean {mean:.1f})")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", type=float, default=None, metavar="US")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    if comm.size != 2:
        raise SystemExit("bench_alltoallv.py: run it on 2 ranks")
    if args.work is not None:
        steps_with_work(comm, args.work)
        return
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
