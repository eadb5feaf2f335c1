"""Time step against error for friction: an oblique elastic impact of a Table 1 sphere
(d = 5 mm, 1 m/s) on a wall, mu = 0.3, C_n = C_t = 0, through the full Simulation
step at dt = "auto" times a factor, against an accurate integration of the same laws
(physics.md: Hertz, Eqs. 14 and 16-17 with the Mindlin slip ratio; the lever arm of
the contact point, R - delta / 2, as pardem's midway point has it).

Prints, for each impact angle tan(theta) = v_t / v_n and step: the rebound's tangential
velocity ratio v_t2 / v_t1 and spin term -omega_2 R / v_t1 (the contact point's velocity
from the spin, over v_t1; -1 is rolling) for pardem and the reference, their
errors and the run time of the impact. Sticking (small tan(theta)) is where the
tangential spring's integration shows; a sliding impact (tan(theta) > 3.5 mu (1 + e))
only needs the normal one.

    .venv/bin/python benchmarks/bench_oblique.py [--factors 1 0.5 0.25 0.125]
"""
import argparse
import math
import time

import numpy as np

from pardem.forces.effective import effective_modulus, effective_shear_modulus
from pardem.scene import parse_scene
from pardem.simulation import Simulation

RADIUS, DENSITY, YOUNGS, POISSON = 0.0025, 2500.0, 1e8, 0.25
SPEED, FRICTION = 1.0, 0.3
SCENE = """
[simulation]
dt = "auto"
steps = 1
gravity = [0.0, 0.0, 0.0]
[[interactions]]
materials = ["default", "default"]
restitution = 1.0
friction = {mu}
damping_tangential = 0.0
[shapes.ball]
kind = "superquadric"
semi_axes = [{r}, {r}, {r}]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [0.0, 0.0, {z}]
velocity = [{v_t}, 0.0, {v_n}]
[[walls]]
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
"""


def pardem_impact(tan_theta: float, factor: float) -> tuple[float, float, float, float]:
    """(v_t2 / v_t1, -omega_2 R / v_t1, dt, seconds) of pardem's impact."""
    theta = math.atan(tan_theta)
    v_t, v_n = SPEED * math.sin(theta), SPEED * math.cos(theta)
    text = SCENE.format(mu=FRICTION, r=RADIUS, z=RADIUS + 1e-6, v_t=v_t, v_n=-v_n)
    auto = Simulation(parse_scene(text)).dt
    sim = Simulation(parse_scene(text), dt=auto * factor)
    started = time.perf_counter()
    while True:
        sim.step(20)
        b = sim.bodies
        if b.position[0, 2] > RADIUS + 2e-6 and b.velocity[0, 2] > 0.0:
            break
    seconds = time.perf_counter() - started
    b.refresh_angular_velocity()
    return (float(b.velocity[0, 0]) / v_t, -float(b.angular_velocity[0, 1]) * RADIUS / v_t,
            sim.dt, seconds)


def reference_impact(tan_theta: float, steps_per_contact: int = 200_000) -> tuple[float, float]:
    """The same laws integrated with ~steps_per_contact semi-implicit Euler steps
    (doubling 200,000 to 400,000 changes the ratios by less than 1e-7)."""
    theta = math.atan(tan_theta)
    mass = DENSITY * 4.0 / 3.0 * math.pi * RADIUS**3
    inertia = 0.4 * mass * RADIUS**2
    e_star = float(effective_modulus(YOUNGS, POISSON, YOUNGS, POISSON))
    slip = e_star / (4.0 * float(effective_shear_modulus(YOUNGS, POISSON, YOUNGS, POISSON)))
    v_t1, v_n = SPEED * math.sin(theta), SPEED * math.cos(theta)
    contact_time = 2.9433 * (15.0 * mass * v_n**2 / (16.0 * e_star * math.sqrt(RADIUS))) ** 0.4 / v_n
    dt = contact_time / steps_per_contact
    overlap, overlap_rate, u, omega, spring = 0.0, v_n, v_t1, 0.0, 0.0
    while overlap >= 0.0:
        elastic = 4.0 / 3.0 * e_star * math.sqrt(RADIUS) * max(overlap, 0.0) ** 1.5
        lever = RADIUS - 0.5 * overlap
        spring_max = FRICTION * slip * overlap
        spring += (u - lever * omega) * dt  # the contact point's slip velocity
        spring = max(-spring_max, min(spring_max, spring))
        z = abs(spring) / spring_max if spring_max > 0.0 else 1.0
        tangential = -math.copysign(FRICTION * elastic * (1.0 - (1.0 - min(z, 1.0)) ** 1.5), spring)
        overlap_rate -= elastic / mass * dt
        overlap += overlap_rate * dt
        u += tangential / mass * dt
        omega -= lever * tangential / inertia * dt
    return u / v_t1, -omega * RADIUS / v_t1


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5, 0.25, 0.125])
    parser.add_argument("--angles", type=float, nargs="+", default=[0.02, 0.1, 0.5, 1.0, 3.0])
    args = parser.parse_args()
    pardem_impact(0.1, 1.0)  # compile
    print(f"{'tan(theta)':>10} {'dt factor':>9} {'dt [s]':>9} {'vt2/vt1':>9} {'ref':>9} {'error':>9} "
          f"{'spin':>9} {'ref':>9} {'error':>9} {'run [ms]':>9}")
    for tan_theta in args.angles:
        ratio_ref, spin_ref = reference_impact(tan_theta)
        for factor in args.factors:
            ratio, spin, dt, seconds = pardem_impact(tan_theta, factor)
            print(f"{tan_theta:10.2f} {factor:9.3f} {dt:9.2e} {ratio:9.5f} {ratio_ref:9.5f} "
                  f"{ratio - ratio_ref:9.2e} {spin:9.5f} {spin_ref:9.5f} {spin - spin_ref:9.2e} "
                  f"{seconds * 1e3:9.1f}", flush=True)


if __name__ == "__main__":
    main()
