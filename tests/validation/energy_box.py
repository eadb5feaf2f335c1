"""A closed elastic gas of spheres in a box (no friction, damping or gravity), shared by
tests/validation/test_energy.py (fast) and runs/validation/energy_box.py (10^4
collisions)."""
from __future__ import annotations

import numpy as np

from dem_scenes import RADIUS, e_star_pair, hertz, make_sim, sphere_mass, sphere_shape


def box_gas(n_side: int = 3, fraction: float = 0.2, speed: float = 1.0, seed: int = 7,
            rigid_walls: bool = True, steps_per_contact: float = 50.0):
    """n_side^3 spheres on a jittered lattice in a closed box at this solid fraction,
    random velocities of rms `speed`. dt = t_c / steps_per_contact with t_c of a head-on
    impact at 3x the rms speed (a closing speed few pairs exceed)."""
    rng = np.random.default_rng(seed)
    n = n_side ** 3
    r = RADIUS
    side = (n * 4.0 / 3.0 * np.pi * r ** 3 / fraction) ** (1.0 / 3.0)
    pitch = side / n_side
    grid = (np.arange(n_side) + 0.5) * pitch
    pos = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T
    pos += rng.uniform(-1, 1, pos.shape) * 0.4 * (pitch - 2.0 * r) / 2.0
    vel = rng.standard_normal((n, 3))
    vel -= vel.mean(axis=0)
    vel *= speed / np.sqrt((vel ** 2).sum(axis=1).mean())
    spin = rng.standard_normal((n, 3)) * speed / r  # spin is conserved without friction
    _, _, tc = hertz(sphere_mass() / 2.0, e_star_pair(), r / 2.0, 3.0 * speed)
    dt = tc / steps_per_contact
    law = {"friction": 0.0, "damping_normal": 0.0, "damping_tangential": 0.0,
           "rolling_friction": 0.0}
    wall_material = "wall" if rigid_walls else "grain"
    inter = [dict(materials=["grain", "grain"], **law), dict(materials=["grain", "wall"], **law)]
    particles = [{"shape": "ball", "position": list(p), "velocity": list(v),
                  "angular_velocity": list(w)} for p, v, w in zip(pos, vel, spin)]
    sim = make_sim(dt, shapes={"ball": sphere_shape()}, particles=particles,
                   container={"box": [[0.0, 0.0, 0.0], [side] * 3], "material": wall_material},
                   interactions=inter)
    return sim


def run_gas(sim, collisions: int, sample_every: int = 1, max_steps: int = 10 ** 7):
    """Step until `collisions` contacts have begun (counted as rises in the number of
    touching pairs and wall contacts, a lower bound). Returns (collisions, steps,
    max relative energy deviation, max relative energy gain)."""
    energy0 = sim.mechanical_energy()
    worst, gain = 0.0, 0.0
    count, steps = 0, 0
    previous = sim.stats.contacts + sim.stats.wall_contacts
    while count < collisions and steps < max_steps:
        sim.step(sample_every)
        steps += sample_every
        now = sim.stats.contacts + sim.stats.wall_contacts
        count += max(0, now - previous)
        previous = now
        rel = sim.mechanical_energy() / energy0 - 1.0
        worst = max(worst, abs(rel))
        gain = max(gain, rel)
    return count, steps, worst, gain
