"""One-rank step time of a settled bed, median over repeats, with the phase shares and
the solver's work (issues 3, 4, 8): the figure to compare kernel changes by.

    .venv/bin/python benchmarks/bench_settled.py SCENE.toml [--settle 30000] [--steps 1000] [--repeat 3] [--phases]

The bed is settled once (--settle steps from the scene's insertion) and kept as
/tmp/<scene>.settled<N>.restart.h5 (the checkpoint bench_scaling.py uses too); every call
restarts from it, so two source trees time the same dense state (--phases: the
per-phase shares, from one kernel call per phase; slower):

    PYTHONPATH=/path/to/other/checkout/src .venv/bin/python benchmarks/bench_settled.py ...
"""
import argparse
import pathlib
import time

import pardem
from pardem.scene import load_scene
from pardem.simulation import Simulation
from settled import settled_checkpoint
from phases import add_phases_option


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--settle", type=int, default=30000)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    add_phases_option(parser)
    args = parser.parse_args()
    scene = load_scene(args.scene)
    sim = Simulation.from_checkpoint(scene, settled_checkpoint(scene, args.scene, args.settle))
    sim.step(20)  # compile (or load the cache), first rebuild
    sim.phase_timings = args.phases
    runs = []
    for _ in range(args.repeat):
        before = dict(sim.timings)
        started = time.perf_counter()
        sim.step(args.steps)
        elapsed = time.perf_counter() - started
        runs.append((elapsed / args.steps, {k: (sim.timings[k] - before[k]) / elapsed for k in before}))
    runs.sort(key=lambda run: run[0])
    per_step, share = runs[len(runs) // 2]
    n = sim.bodies.n_owned
    s = sim.stats
    print(f"source {pathlib.Path(pardem.__file__).parent}")
    print(f"{n} bodies, {s.contacts} contacts, {s.wall_contacts} wall contacts, {s.solves} solves, "
          f"{s.iterations / max(s.solves, 1):.2f} Newton iterations per solve")
    print(f"ms/step {per_step * 1e3:.3f} (median of {args.repeat}: "
          + " ".join(f"{run[0] * 1e3:.3f}" for run in runs) + ")")
    print(f"M particle-steps/s {n / per_step / 1e6:.3f}; "
          f"us per contact, all costs {per_step * 1e6 / max(s.contacts + s.wall_contacts, 1):.3f}")
    print("shares " + " ".join(f"{k} {v:.1%}" for k, v in share.items())
          + f" python+rest {1.0 - sum(share.values()):.1%}")


if __name__ == "__main__":
    main()
