"""One-rank throughput of the seed's pour (issue 4): 1500 grains poured into the 60 mm
box at dt = 1e-5 s (runs/bench/pour_*.toml), with the share of each phase.

    .venv/bin/python benchmarks/bench_pour.py [superquadric|sphere] [--steps N] [--window W] [--phases]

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

from pardem.scene import load_scene
from pardem.simulation import Simulation
from phases import add_phases_option

HERE = pathlib.Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("kind", nargs="?", default="superquadric", choices=["superquadric", "sphere"])
    parser.add_argument("--steps", type=int, default=None)
    parser.add_argument("--window", type=int, default=5000)
    add_phases_option(parser)
    args = parser.parse_args()
    scene = load_scene(HERE.parent / "runs" / "bench" / f"pour_{args.kind}.toml")
    started = time.perf_counter()
    sim = Simulation(scene)
    sim.phase_timings = args.phases
    setup = time.perf_counter() - started
    steps = args.steps or scene.simulation.steps
    n = len(sim.bodies)
    print(f"{args.kind}: {n} bodies, dt {sim.dt:g} s, set-up (insertion, compile or cache) {setup:.1f} s")
    print(f"{'step':>7} {'Mpart-steps/s':>13} {'contacts':>8} {'walls':>6} {'fail':>5} "
          f"{'neigh':>6} {'forces':>6} {'integ':>6} {'python':>6}")
    total_started = time.perf_counter()
    while sim.step_index < steps:
        before = dict(sim.timings)
        t0 = time.perf_counter()
        chunk = min(args.window, steps - sim.step_index)
        sim.step(chunk)
        elapsed = time.perf_counter() - t0
        share = {k: (sim.timings[k] - before[k]) / elapsed for k in before}
        python = 1.0 - sum(share.values())
        print(f"{sim.step_index:7d} {chunk * n / elapsed / 1e6:13.3f} {sim.stats.contacts:8d} "
              f"{sim.stats.wall_contacts:6d} {sim.stats.total_solver_failures:5d} "
              f"{share['neighbours']:6.1%} {share['forces']:6.1%} {share['integration']:6.1%} "
              f"{python:6.1%}", flush=True)
    total = time.perf_counter() - total_started
    print(f"total {total:.1f} s for {sim.step_index} steps: "
          f"{sim.step_index * n / total / 1e6:.3f} M particle-steps/s; rebuilds {sim.stats.rebuilds}")


if __name__ == "__main__":
    main()
