"""What each optional term costs in a settled bed (issue 8, "a scene pays only for what
it uses"): step time with the scene's own terms, then with one switch flipped.

    .venv/bin/python benchmarks/bench_specialise.py SCENE.toml [--settle 30000] [--steps 500] [--repeat 3]

Starts every variant from the checkpoint bench_settled.py writes (settling it first if
needed). The switches are the Simulation's kernel flags: the rolling law evaluated (with
the scene's coefficient: 0 for the seed's material, so the physics is unchanged and the
row is its pure cost), the separation budget off (an exact skip, so again the same
physics), the warm starts not extrapolated (the same solutions to the Newton tolerance;
it pays in a bed in motion, --settle 15000), the warm solves one at a time instead of in
SIMD batches (the same results bit for bit: contact.warm_batch) and every blockiness
moved 1e-9 off its integer (the same shapes to 1e-9, but every power through pow instead
of repeated squaring, and no batch). Then the element-wall sweep's
cost: a force evaluation with the bed's wall candidates against one with none (a scene
without walls). Skipping the tangential law is not a row: without friction the settled bed
starts to flow, so the step's work changes with the physics. Median of --repeat windows
of --steps steps.
"""
import argparse
import time

from pardem.scene import load_scene
from pardem.simulation import Simulation
from settled import settled_checkpoint

BLOCKINESS_NUDGE = "blockiness + "  # not a Simulation flag: added to every element's n1, n2

VARIANTS = (
    ("the scene's terms", {}),
    ("+ rolling law evaluated", {"with_rolling": True}),
    ("- separation budget", {"separation_budget": False}),
    ("- extrapolated warm start", {"extrapolate_warm_start": False}),
    ("- batched warm solves", {"batch_warm_solves": False}),
    ("non-integer n (n + 1e-9)", {BLOCKINESS_NUDGE: 1e-9}),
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
            if name == BLOCKINESS_NUDGE:  # the same shapes to 1e-9, off the integer path
                sim.elements.elem_params[:, 6:8] += value
            else:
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
    wall_sweep_cost(scene, state, reference, args.repeat)


def wall_sweep_cost(scene, state, step_time: float, repeat: int) -> None:
    """What a scene with walls pays per step: one force evaluation with the bed's wall
    candidates against one with none (what a scene without walls runs), at a frozen
    state, so the difference is the element-wall sweep alone."""
    sim = Simulation.from_checkpoint(scene, state)
    sim.step(1)
    with_walls = sim.wall_candidates
    costs = {}
    for label, candidates in (("walls", with_walls), ("none", with_walls[:0])):
        sim.wall_candidates = candidates
        times = []
        for _ in range(repeat):
            started = time.perf_counter()
            for _ in range(200):
                sim._compute_forces()
            times.append((time.perf_counter() - started) / 200)
        costs[label] = sorted(times)[len(times) // 2]
    sim.wall_candidates = with_walls
    cost = costs["walls"] - costs["none"]
    print(f"{'wall sweep, ' + str(len(with_walls)) + ' candidates':<40} {cost * 1e6:8.1f} us "
          f"per step = {cost / step_time:.1%} of the step (force evaluation "
          f"{costs['walls'] * 1e3:.3f} ms with them, {costs['none'] * 1e3:.3f} ms without)",
          flush=True)

if __name__ == "__main__":
    main()
