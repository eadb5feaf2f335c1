"""Load imbalance over a pour on K ranks, with and without balancing (issue 5).

    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_balance.py SCENE.toml [--steps 30000] [--window 1000] [--axis z] [--every 1000]

Runs the scene's pour three times from its insertion, slabs cut along --axis: with equal
slabs never moved, and balanced every --every steps (Simulation.balance, as `pardem run`
does every balance_every) on the candidate-pair counts alone and on the measured force
time (the default). Per window of --window steps it records the
force-kernel time of each rank and prints, per run, the imbalance max/mean of that time
(median and worst over the windows after the first) and the wall time.
"""
import argparse
import dataclasses
import time

import numpy as np
from mpi4py import MPI

from pardem.scene import load_scene
from pardem.simulation import Simulation

AXES = ("x", "y", "z")


def pour(scene, comm, steps: int, window: int, every: int,
         by_time: bool) -> tuple[list[float], float]:
    sim = Simulation(scene, comm=comm)
    imbalances = []
    comm.Barrier()
    started = time.perf_counter()
    while sim.step_index < steps:
        before = sim.timings["forces"]
        sim.step(window)
        costs = np.array(comm.allgather(sim.timings["forces"] - before))
        imbalances.append(float(costs.max() / costs.mean()))
        if every and sim.step_index % every == 0:
            sim.balance(by_time=by_time)
    comm.Barrier()
    return imbalances, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--window", type=int, default=1000)
    parser.add_argument("--every", type=int, default=1000)
    parser.add_argument("--axis", choices=AXES, default="z")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    scene = load_scene(args.scene)
    simulation = dataclasses.replace(scene.simulation, decomposition_axis=args.axis)
    scene = dataclasses.replace(scene, simulation=simulation)
    for label, every, by_time in (
            ("equal slabs", 0, False),
            (f"balanced every {args.every} steps on candidate-pair counts", args.every, False),
            (f"balanced every {args.every} steps on measured force time", args.every, True)):
        imbalances, wall = pour(scene, comm, args.steps, args.window, every, by_time)
        if comm.rank == 0:
            later = np.array(imbalances[1:]) if len(imbalances) > 1 else np.array(imbalances)
            print(f"{comm.size} ranks, slabs along {args.axis}, {label}: {args.steps} steps in "
                  f"{wall:.1f} s; force-time imbalance median {np.median(later):.3f}, "
                  f"worst {later.max():.3f} (windows of {args.window} steps after the first)",
                  flush=True)


if __name__ == "__main__":
    main()
