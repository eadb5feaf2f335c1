"""Which cost proxy predicts a rank's force time best (issue 5, item 3)?

    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_proxy.py SCENE.toml [--steps 20000] [--window 500] [--axis z] [--every 2000]

Runs the scene's pour on K ranks (slabs along --axis, balanced every --every steps, 0:
never) and records per rank, per window of --window steps, the measured force-kernel
time and the per-step sums of four candidate proxies:

- bodies: owned bodies (what equal-count balancing would use);
- candidate pairs: element pairs in the rank's neighbour list (what `Simulation.balance`
  uses: 1 + candidate pairs per body);
- solves: pairs that reached the midway-point solve (not skipped on their separation
  budget or by the box test);
- contacts: touching element pairs and element-wall contacts;

and, as a fifth predictor, the force time measured in the window before (what a
time-based balancer would know; a balance in between changes the slabs it measured).

Windows before the first contact (free fall: no solve, no contact on any rank) are
left out. For each proxy it prints how well the proxy's share of the total predicts the rank's
share of the force time (mean and worst absolute error of rank 0's share over the
windows; K = 2 makes the two ranks' errors equal) and the imbalance it predicts against
the measured one. A perfect proxy has zero share error.
"""
import argparse
import dataclasses

import numpy as np
from mpi4py import MPI

from pardem.scene import load_scene
from pardem.simulation import Simulation

AXES = ("x", "y", "z")
PROXIES = ("bodies", "candidate pairs", "solves", "contacts")


def record(sim: Simulation, comm, steps: int, window: int, every: int):
    """Per window: this rank's force time and proxy sums; gathered on every rank."""
    times, proxies = [], []
    while sim.step_index < steps:
        before = sim.timings["forces"]
        sums = np.zeros(len(PROXIES))
        for _ in range(window):
            sim.step(1)
            s = sim.stats
            sums += (sim.bodies.n_owned, len(sim.pairs), s.solves, s.contacts + s.wall_contacts)
        times.append(sim.timings["forces"] - before)
        proxies.append(sums)
        if every and sim.step_index % every == 0:
            sim.balance()
    all_times = np.array(comm.allgather(np.array(times)))  # (K, W)
    all_proxies = np.array(comm.allgather(np.array(proxies)))  # (K, W, P)
    return all_times, all_proxies


def report(times: np.ndarray, proxies: np.ndarray) -> None:
    # only windows where every proxy is non-zero somewhere (the grains have landed)
    landed = np.all(proxies.sum(axis=0) > 0.0, axis=1)
    print(f"{np.count_nonzero(~landed)} windows of free fall (no contact yet) left out")
    times, proxies = times[:, landed], proxies[:, landed]
    time_share = times / times.sum(axis=0)
    measured = times.max(axis=0) / times.mean(axis=0)
    print(f"{times.shape[1]} windows; measured force-time imbalance median "
          f"{np.median(measured):.3f}, worst {measured.max():.3f}")
    print("| proxy | share error, mean | share error, worst | predicted imbalance, median | "
          "imbalance error, mean |")
    print("| --- | --- | --- | --- | --- |")
    for p, name in enumerate(PROXIES):
        values = proxies[:, :, p]
        share = values / values.sum(axis=0)
        error = np.abs(share - time_share).max(axis=0)
        predicted = values.max(axis=0) / values.mean(axis=0)
        print(f"| {name} | {error.mean():.3f} | {error.max():.3f} | {np.median(predicted):.3f} | "
              f"{np.abs(predicted - measured).mean():.3f} |")
    # the measured time itself, one window late (what a time-based balancer knows)
    error = np.abs(time_share[:, :-1] - time_share[:, 1:]).max(axis=0)
    predicted = measured[:-1]
    print(f"| force time of the window before | {error.mean():.3f} | {error.max():.3f} | "
          f"{np.median(predicted):.3f} | {np.abs(predicted - measured[1:]).mean():.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--window", type=int, default=500)
    parser.add_argument("--every", type=int, default=2000)
    parser.add_argument("--axis", choices=AXES, default="z")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    scene = load_scene(args.scene)
    simulation = dataclasses.replace(scene.simulation, decomposition_axis=args.axis)
    sim = Simulation(dataclasses.replace(scene, simulation=simulation), comm=comm)
    times, proxies = record(sim, comm, args.steps, args.window, args.every)
    if comm.rank == 0:
        print(f"{comm.size} ranks, slabs along {args.axis}, balanced every {args.every} steps, "
              f"{args.steps} steps of {args.scene}")
        report(times, proxies)


if __name__ == "__main__":
    main()
