"""What each optional term costs in a settled bed (issue 8, "a scene pays only for what
it uses"): step time with the scene's own terms, then with one switch flipped.

    .venv/bin/python benchmarks/bench_specialise.py SCENE.toml [--settle 30000] [--steps 500] [--repeat 3]

Starts every variant from the checkpoint bench_settled.py writes (settling it first if
needed). The switches are the Simulation's kernel flags: the rolling law evaluated (with
the scene's coefficient: 0 for the seed's material, so the physics is unchanged and the
row is its pure cost) and the separation budget off (an exact skip, so again the same
physics). Skipping the tangential law is not a row: without friction the settled bed
starts to flow, so the step's work changes with the physics. Median of --repeat windows
of --steps steps.
"""
import argparse
import time

from pardem.scene import load_scene
from pardem.simulation import Simulation
from settled import settled_checkpoint

VARIANTS = (
    ("the scene's terms", {}),
    ("+ rolling law evaluated", {"with_rolling": True}),
    ("- separation budget", {"separation_budget": False}),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--settle", type=int, default=30000)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scene = load_scene(args.scene)
    state = settled_checkpoint(scene, args.scene, args.settle)
    print(f"{'variant':<26} {'ms/step':>8} {'forces ms':>10} {'ratio':>6}")
    reference = None
    for label, flags in VARIANTS:
        sim = Simulation.from_checkpoint(scene, state)
        for name, value in flags.items():
            setattr(sim, name, value)
        sim.step(20)
        runs = []
        for _ in range(args.repeat):
            forces = sim.timings["forces"]
            started = time.perf_counter()
            sim.step(args.steps)
            runs.append(((time.perf_counter() - started) / args.steps, (sim.timings["forces"] - forces) / args.steps))
        runs.sort()
        per_step, forces = runs[len(runs) // 2]
        reference = reference or per_step
        print(f"{label:<26} {per_step * 1e3:8.3f} {forces * 1e3:10.3f} {per_step / reference:6.3f}", flush=True)


if __name__ == "__main__":
    main()
