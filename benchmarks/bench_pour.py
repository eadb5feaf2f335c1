"""Throughput of the seed's pour (issue 4): 1500 grains poured into the 60 mm box at
dt = 1e-5 s (runs/bench/pour_*.toml), with the share of each phase.

    .venv/bin/python benchmarks/bench_pour.py [superquadric|sphere] [--steps N] [--window W] [--phases]
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_pour.py ... [--python-exchange]

On K ranks the slabs are balanced every balance_every, as `pardem run` does; the shares
are rank 0's, with communication (the ghost refresh's Alltoallv and waiting for the
other ranks, migration and ghost exchange at rebuilds) in the python column's place;
--python-exchange makes the refresh's Alltoallv in Python (one kernel call a step)
instead of in the kernel (pardem.parallel.native).

Runs N steps (default: the scene's 100,000) and prints, every W steps, the throughput
of that window in particle-steps/s, the contact count and the phase shares: neighbour
lists (cell list + element-pair expansion + history merge), contacts and forces (the
fused OBB + midway-point + force-law kernel), integration, and Python overhead (the
rest of the step loop). No frames are written. One rank runs the steps between two
rebuilds in one kernel call (pardem.stepping), whose time counts as forces: --phases
splits each step into its calls so that integration and Python show apart (slower).
"""
import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from pardem.scene import load_scene
from pardem.simulation import Simulation
from phases import add_phases_option

HERE = pathlib.Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("kind", nargs="?", default="superquadric", choices=["superquadric", "sphere"])
    parser.add_argument("--steps", type=int, default=None)
    parser.add_argument("--window", type=int, default=5000)
    parser.add_argument("--python-exchange", action="store_true")
    add_phases_option(parser)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    scene = load_scene(HERE.parent / "runs" / "bench" / f"pour_{args.kind}.toml")
    started = time.perf_counter()
    sim = Simulation(scene, comm=comm)
    sim.phase_timings = args.phases
    sim.native_exchange = not args.python_exchange
    setup = time.perf_counter() - started
    steps = args.steps or scene.simulation.steps
    balance_every = sim.balance_every_steps
    n = int(sim.domain.sum(np.array([float(sim.bodies.n_owned)]))[0])
    exchange = " (Python exchange)" if args.python_exchange and comm.size > 1 else ""
    say(f"{args.kind}: {n} bodies on {comm.size} rank(s){exchange}, dt {sim.dt:g} s, "
        f"set-up (insertion, compile or cache) {setup:.1f} s")
    last = "comm" if comm.size > 1 else "python"
    say(f"{'step':>7} {'Mpart-steps/s':>13} {'contacts':>8} {'walls':>6} {'fail':>5} "
        f"{'neigh':>6} {'forces':>6} {'integ':>6} {last:>6}")
    comm.Barrier()
    total_started = time.perf_counter()
    while sim.step_index < steps:
        before = dict(sim.timings)
        window_start = sim.step_index
        t0 = time.perf_counter()
        window_end = min(steps, sim.step_index + args.window)
        while sim.step_index < window_end:
            stop = window_end
            if balance_every:
                stop = min(stop, (sim.step_index // balance_every + 1) * balance_every)
            sim.step(stop - sim.step_index)
            if balance_every and sim.step_index % balance_every == 0:
                sim.balance()
        elapsed = time.perf_counter() - t0
        share = {k: (sim.timings[k] - before[k]) / elapsed for k in before}
        rest = share["communication"] if comm.size > 1 else 1.0 - sum(share.values())
        contacts = sim.contact_count()
        say(f"{sim.step_index:7d} {(sim.step_index - window_start) * n / elapsed / 1e6:13.3f} {contacts:8d} "
            f"{sim.stats.wall_contacts:6d} {sim.stats.total_solver_failures:5d} "
            f"{share['neighbours']:6.1%} {share['forces']:6.1%} {share['integration']:6.1%} "
            f"{rest:6.1%}", flush=True)
    comm.Barrier()
    total = time.perf_counter() - total_started
    say(f"total {total:.1f} s for {sim.step_index} steps: "
        f"{sim.step_index * n / total / 1e6:.3f} M particle-steps/s; rebuilds {sim.stats.rebuilds}")


if __name__ == "__main__":
    main()
