"""Work against precision for the whole bed (issue 8, item 3): each setting's step time
against the error it causes, from the settled 1500-grain bed.

    .venv/bin/python benchmarks/bench_precision.py SCENE.toml [--settle 30000] [--time 0.01]

Every variant restarts from the settled checkpoint of bench_settled.py and runs --time of
simulated time. Two references run the same time with a tight solve (Newton tolerance
1e-13, iteration cap 100): one at the scene's dt (what the solver settings are measured
against: the time step's own error would hide theirs) and one at dt / 4 (for the time
step). Errors at the end:

- position: the largest difference of a body's centre, in equal-volume diameters, against
  each reference;
- elastic energy: the relative difference of the total elastic contact energy (sum of
  the Hertz potentials) against the same-dt reference, a measure of the overlaps the
  solver returned;
- contacts: the relative difference of the touching element-pair count (same dt).

A settled bed is nearly static, so differences grow from the settings, not from chaos
(the same variant run twice is bit-identical). Rows: the scene's defaults; Newton
tolerance 1e-4 ... 1e-12; iteration caps; morph steps (cold starts only); the skin
(neighbour-list rebuilds); warm start off (every solve cold) and not extrapolated (from
the last step's point); dt x 2 and / 2. Step time is
the median of --repeat runs of each variant.
"""
import argparse
import dataclasses
import time

import numpy as np

from pardem.contact.history import WARM_VALID
from pardem.errors import RunError
from pardem.scene import load_scene
from pardem.shapes.table import ShapeTable
from pardem.simulation import Simulation
from settled import settled_checkpoint

TIGHT = {"tolerance": 1e-13, "max_iterations": 100}
FINE_DT = 0.25


def variants(scene):
    contact = scene.contact
    yield "defaults", {}
    for tolerance in (1e-4, 1e-6, 1e-8, 1e-12):
        yield f"tolerance {tolerance:g}", {"tolerance": tolerance}
    for cap in (2, 4, 8):
        yield f"iteration cap {cap}", {"max_iterations": cap}
    for morph in (0, 4):
        yield f"morph steps {morph}", {"morph_steps": morph}
    for factor in (0.5, 2.0):
        yield f"skin x {factor:g} ({contact.skin * factor * 1e3:.2g} mm)", {"skin_factor": factor}
    yield "warm start off", {"cold": True}
    yield "warm start not extrapolated", {"extrapolate": False}
    for factor in (2.0, 0.5):
        yield f"dt x {factor:g}", {"dt_factor": factor}


def run(scene, state, settings: dict, duration: float):
    """(final positions by id, elastic energy, contacts, seconds per simulated step)."""
    if "skin_factor" in settings:
        contact = dataclasses.replace(scene.contact, skin=scene.contact.skin * settings["skin_factor"])
        scene = dataclasses.replace(scene, contact=contact)
    sim = Simulation.from_checkpoint(scene, state)
    sim.tolerance = settings.get("tolerance", sim.tolerance)
    sim.max_iterations = settings.get("max_iterations", sim.max_iterations)
    sim.morph_steps = settings.get("morph_steps", sim.morph_steps)
    sim.dt = state.dt * settings.get("dt_factor", 1.0)
    sim.extrapolate_warm_start = settings.get("extrapolate", True)
    steps = int(round(duration / sim.dt))
    started = time.perf_counter()
    if settings.get("cold"):
        for _ in range(steps):
            sim.pair_history.ints[:, WARM_VALID] = 0
            sim.step(1)
    else:
        sim.step(steps)
    elapsed = time.perf_counter() - started
    b = sim.bodies
    order = np.argsort(b.id[:b.n_owned])
    return (b.position[order].copy(), sim.stats.elastic_energy,
            sim.stats.contacts, elapsed / steps * state.dt / sim.dt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--settle", type=int, default=30000)
    parser.add_argument("--time", type=float, default=0.01, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scene = load_scene(args.scene)
    state = settled_checkpoint(scene, args.scene, args.settle)
    d_eq = 2.0 * float(np.max(ShapeTable.from_shapes(
        [spec.shape for spec in scene.shapes.values()]).shape_equal_radius))
    ref_position, ref_energy, ref_contacts, _ = run(scene, state, TIGHT, args.time)
    fine_position = run(scene, state, dict(TIGHT, dt_factor=FINE_DT), args.time)[0]
    print(f"{args.time} s of the settled bed ({ref_contacts} contacts, dt {state.dt:g} s); "
          f"references: tolerance {TIGHT['tolerance']:g}, cap {TIGHT['max_iterations']}, at dt "
          f"and at dt x {FINE_DT:g}")
    print("| setting | ms per step of the scene's dt | position error (d_eq), same dt | "
          "position error (d_eq), vs dt / 4 | elastic energy error | contact count error |")
    print("| --- | --- | --- | --- | --- | --- |")
    for label, settings in variants(scene):
        times = []
        try:
            for _ in range(args.repeat):
                position, energy, contacts, seconds = run(scene, state, settings, args.time)
                times.append(seconds)
        except RunError as error:  # a setting too loose to run: that is its row
            print(f"| {label} | stopped: {str(error).split(':', 1)[0]} | | | | |", flush=True)
            continue
        error = np.abs(position - ref_position).max() / d_eq
        fine_error = np.abs(position - fine_position).max() / d_eq
        print(f"| {label} | {np.median(times) * 1e3:.3f} | {error:.2e} | {fine_error:.2e} | "
              f"{abs(energy / ref_energy - 1.0):.2e} | {abs(contacts / ref_contacts - 1.0):.2e} |",
              flush=True)


if __name__ == "__main__":
    main()
