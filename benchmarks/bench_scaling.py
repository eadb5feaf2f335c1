"""Speed-up on K ranks (issue 5) for a settled bed: step time, communication share,
bytes and ghosts exchanged per step, imbalance.

    .venv/bin/python benchmarks/bench_scaling.py SCENE.toml --settle 30000 --steps 2000
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_scaling.py SCENE.toml ...
        [--python-exchange]

--python-exchange: one kernel call and one mpi4py Alltoallv a step, instead of the
kernel making the Alltoallv itself (pardem.parallel.native), to compare the two.

The first call settles the bed (--settle steps, on whatever ranks it runs) and writes
SCENE.settled.restart.h5 beside /tmp; every call then restarts from that checkpoint, so
1 and 2 ranks time the same dense state (restarts are bit-identical on any rank count).
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

from pardem.scene import load_scene
from pardem.simulation import Simulation
from settled import settled_checkpoint
from phases import add_phases_option


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scene")
    parser.add_argument("--settle", type=int, default=30000)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--python-exchange", action="store_true")
    add_phases_option(parser)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    scene = load_scene(args.scene)
    sim = Simulation.from_checkpoint(scene, settled_checkpoint(scene, args.scene, args.settle, comm),
                                     comm=comm)
    sim.native_exchange = not args.python_exchange
    sim.step(10)  # compile, first rebuild
    sim.phase_timings = args.phases
    sim.balance()  # as a run does every balance_every (the checkpoint's slabs may be from another rank count)
    before = dict(sim.timings)
    bytes_before = sim.domain.bytes_exchanged
    comm.Barrier()
    started = time.perf_counter()
    sim.step(args.steps)
    comm.Barrier()
    elapsed = time.perf_counter() - started
    share = {k: (sim.timings[k] - before[k]) / elapsed for k in before}
    force_times = comm.allgather(sim.timings["forces"] - before["forces"])
    ghosts = comm.allgather(len(sim.bodies) - sim.bodies.n_owned)
    sent = comm.allgather(sim.domain.bytes_exchanged - bytes_before)
    contacts = sim.contact_count()
    total_bodies = sum(comm.allgather(sim.bodies.n_owned))
    if comm.rank == 0:
        exchange = " (Python exchange)" if args.python_exchange and comm.size > 1 else ""
        print(f"{args.scene}: {comm.size} rank(s){exchange}, {total_bodies} bodies, {contacts} contacts: "
              f"{elapsed / args.steps * 1e3:.3f} ms/step, "
              f"{args.steps * total_bodies / elapsed / 1e6:.3f} M particle-steps/s; "
              f"communication {share['communication']:.1%}, forces {share['forces']:.1%}, "
              f"neighbours {share['neighbours']:.1%}, integration {share['integration']:.1%}; "
              f"ghosts per rank {ghosts}, bytes sent per step per rank "
              f"{[int(s / args.steps) for s in sent]}; force-time imbalance "
              f"{max(force_times) / np.mean(force_times):.3f}")


if __name__ == "__main__":
    main()
