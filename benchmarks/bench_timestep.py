"""Time step against error: a head-on Hertz impact of two Table 1 spheres (d = 5 mm,
1.1 m/s, the default scene's free-fall speed) at dt = t_c / k for several k, through
the full Simulation step. Prints the relative errors of the maximum overlap, maximum
force and contact time against Hertz theory (physics.md) and the restitution error
against forces.normal.restitution_from_damping, with the run time per contact.

    .venv/bin/python benchmarks/bench_timestep.py
"""
import math
import time

import numpy as np

from pardem.forces.normal import CLIP_NORMAL_FORCE, restitution_from_damping
from pardem.scene import parse_scene
from pardem.simulation import Simulation

RADIUS, SPEED = 0.0025, 1.1
SCENE = """
[simulation]
dt = 1e-6
t_end = 1.0
gravity = [0.0, 0.0, 0.0]
[[interactions]]
materials = ["default", "default"]
friction = 0.0
damping_normal = {c_n}
damping_tangential = 0.0
[shapes.ball]
kind = "superquadric"
semi_axes = [{r}, {r}, {r}]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [0.0, 0.0, 0.0]
velocity = [{v}, 0.0, 0.0]
[[particles]]
shape = "ball"
position = [{gap}, 0.0, 0.0]
velocity = [-{v}, 0.0, 0.0]
"""


def hertz(mass: float, e_star: float) -> tuple[float, float, float]:
    m_star, r_star, v = mass / 2, RADIUS / 2, 2 * SPEED
    delta = (15 * m_star * v * v / (16 * e_star * math.sqrt(r_star))) ** 0.4
    return delta, 4 / 3 * e_star * math.sqrt(r_star) * delta ** 1.5, 2.9433 * delta / v


def impact(steps_per_contact: float, c_n: float):
    text = SCENE.format(c_n=c_n, r=RADIUS, v=SPEED, gap=2 * RADIUS + 1e-5)
    probe = Simulation(parse_scene(text), dt=1e-7)
    delta_t, force_t, t_c = hertz(probe.bodies.mass[0], probe.pair_e_star[0, 0])
    sim = Simulation(parse_scene(text), dt=t_c / steps_per_contact)
    b = sim.bodies
    max_overlap = max_force = 0.0
    touching_steps = 0
    started = time.perf_counter()
    for _ in range(int(4 * steps_per_contact) + int(1e-5 / (2 * SPEED) / sim.dt) + 10):
        sim.step()
        overlap = 2 * RADIUS - (b.position[1, 0] - b.position[0, 0])
        if overlap > 0:
            touching_steps += 1
            max_overlap = max(max_overlap, overlap)
            max_force = max(max_force, abs(b.force[0, 0]))
    elapsed = time.perf_counter() - started
    rebound = (b.velocity[1, 0] - b.velocity[0, 0]) / (2 * SPEED)
    return (max_overlap / delta_t - 1, max_force / force_t - 1,
            touching_steps * sim.dt / t_c - 1, rebound, elapsed)


def main() -> None:
    print(f"{'steps/t_c':>9} {'overlap':>10} {'force':>10} {'t_contact':>10} "
          f"{'e error (C_n=0.3)':>18}")
    expected = restitution_from_damping(0.3, CLIP_NORMAL_FORCE)
    for k in (10, 20, 30, 50, 100):
        d, f, t, _, _ = impact(k, 0.0)
        *_, e, _ = impact(k, 0.3)
        print(f"{k:9d} {d:10.2e} {f:10.2e} {t:10.2e} {e / expected - 1:18.2e}")


if __name__ == "__main__":
    main()
