"""Throughput per grain shape (issue 8, item 1): the seed's pour with each shape family.

    .venv/bin/python benchmarks/bench_beds.py [--steps 30000] [--window 5000] [--only NAME ...]

The 1500-grain pour of runs/bench/pour_superquadric.toml (60 mm box, Table 1 material,
dt = 1e-5 s, the same insertion seed) with its grain replaced by each shape below, all
of d_eq = 5 mm. Per bed it runs --steps steps and prints, for the last --window steps
(the bed formed), particle-steps per second, contacts per second (touching element
pairs and wall contacts, counted every 100 steps, times steps, per second), the contact
count and the phase
shares, plus the whole run's wall time and the Newton iterations per solve.
"""
from __future__ import annotations

import argparse
import pathlib
import time

from pardem.scene import parse_scene
from pardem.simulation import Simulation
from phases import add_phases_option

HERE = pathlib.Path(__file__).resolve().parent
POUR = HERE.parent / "runs" / "bench" / "pour_superquadric.toml"

SHAPES = {
    "sphere": 'kind = "superquadric"\nsemi_axes = [1.0, 1.0, 1.0]\nblockiness = [2.0, 2.0]',
    "ellipsoid n=2": 'kind = "superquadric"\nsemi_axes = [1.0, 1.0, 1.5]\nblockiness = [2.0, 2.0]',
    "superquadric n=4": 'kind = "superquadric"\nsemi_axes = [1.0, 1.0, 1.5]\nblockiness = [4.0, 4.0]',
    "superquadric n=8": 'kind = "superquadric"\nsemi_axes = [1.0, 1.0, 1.5]\nblockiness = [8.0, 8.0]',
    "superquadric n=3.5": 'kind = "superquadric"\nsemi_axes = [1.0, 1.0, 1.5]\nblockiness = [3.5, 3.5]',
    "poly-superquadric": ('kind = "poly-superquadric"\nsemi_axes_plus = [1.2, 1.0, 1.5]\n'
                          'semi_axes_minus = [0.9, 0.8, 1.0]\nblockiness = [4.0, 4.0]'),
    "poly-superquadric n=2 (egg)": ('kind = "poly-superquadric"\nsemi_axes_plus = [1.0, 1.0, 1.6]\n'
                                    'semi_axes_minus = [1.0, 1.0, 1.0]\nblockiness = [2.0, 2.0]'),
    "multi-superquadric (2 spheres)": (
        'kind = "multi-superquadric"\nelements = [\n'
        '  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-0.7, 0.0, 0.0] },\n'
        '  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [0.7, 0.0, 0.0] },\n]'),
}


def scene_with(shape_text: str):
    """The pour scene with its [shapes.grain] body replaced (d_eq and material kept)."""
    text = POUR.read_text()
    start = text.index("[shapes.grain]")
    end = text.index("equal_volume_diameter", start)
    return parse_scene(text[:start] + "[shapes.grain]\n" + shape_text + "\n" + text[end:],
                       str(POUR))


def run(name: str, steps: int, window: int, phases: bool) -> None:
    sim = Simulation(scene_with(SHAPES[name]))
    sim.phase_timings = phases
    n = len(sim.bodies)
    started = time.perf_counter()
    sim.step(steps - window)
    before = dict(sim.timings)
    solves, iterations = 0, 0
    t0 = time.perf_counter()
    contact_steps = 0
    for _ in range(window // 100):
        sim.step(100)
        contact_steps += 100 * (sim.stats.contacts + sim.stats.wall_contacts)
        solves += sim.stats.solves
        iterations += sim.stats.iterations
    elapsed = time.perf_counter() - t0
    total = time.perf_counter() - started
    share = {k: (sim.timings[k] - before[k]) / elapsed for k in before}
    per_solve = iterations / solves if solves else 0.0
    print(f"| {name} | {window * n / elapsed / 1e6:.3f} | {contact_steps / elapsed / 1e6:.2f} | "
          f"{sim.stats.contacts} + {sim.stats.wall_contacts} | {per_solve:.2f} | "
          f"{share['neighbours']:.1%} | {share['forces']:.1%} | {share['integration']:.1%} | "
          f"{1.0 - sum(share.values()):.1%} | {total:.0f} s |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--window", type=int, default=5000)
    parser.add_argument("--only", nargs="*", choices=list(SHAPES), metavar="NAME")
    add_phases_option(parser)
    args = parser.parse_args()
    print(f"{args.steps} steps of the 1500-grain pour; figures over the last {args.window}")
    print("| grain | M particle-steps/s | M contacts/s | contacts (pairs + walls) | "
          "iterations per solve | neighbours | forces | integration | Python + rest | wall |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in args.only or SHAPES:
        run(name, args.steps, args.window, args.phases)


if __name__ == "__main__":
    main()
