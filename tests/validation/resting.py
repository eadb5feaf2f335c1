"""Bodies dropped flat onto a rigid floor with damping and friction (gravity on),
settling to rest. Shared by tests/validation/test_resting.py."""
from __future__ import annotations

import math

import numpy as np

import pardem
from dem_scenes import DENSITY, e_star_wall, make_sim

G = 9.81
LAW = {"friction": 0.3, "damping_normal": 0.3, "damping_tangential": 0.3,
       "rolling_friction": 0.0}


def drop(semi_axes, blockiness, drop_gap=1e-4, tilt_deg=0.0, t_end=0.05, dt=5e-6,
         rolling_friction=0.0):
    """Drop a superquadric with its c axis vertical from `drop_gap` above the floor,
    optionally tilted about x, under LAW with the given mu_r. Returns the Simulation and
    the static prediction."""
    a, b, c = semi_axes
    n1, n2 = blockiness
    sq = pardem.Superquadric(a, b, c, n1, n2)
    mass = DENSITY * sq.volume
    r_eq = sq.equal_volume_radius
    # static Hertz overlap of the support point: m g = 4/3 E* sqrt(R_eq) delta^(3/2)
    delta = (3.0 * mass * G / (4.0 * e_star_wall() * math.sqrt(r_eq))) ** (2.0 / 3.0)
    stiffness = 2.0 * e_star_wall() * math.sqrt(r_eq * delta)  # d F / d delta at rest
    half = math.radians(tilt_deg) / 2.0
    shape = {"kind": "superquadric", "semi_axes": list(semi_axes),
             "blockiness": list(blockiness), "material": "grain"}
    inter = [dict(materials=["grain", "wall"], **dict(LAW, rolling_friction=rolling_friction))]
    sim = make_sim(dt, shapes={"body": shape}, gravity=(0.0, 0.0, -G),
                   particles=[{"shape": "body", "position": [0.0, 0.0, c + drop_gap + 1e-4 * tilt_deg],
                               "orientation": [math.cos(half), math.sin(half), 0.0, 0.0]}],
                   walls=[{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                           "material": "wall"}],
                   interactions=inter)
    steps = int(round(t_end / dt))
    sim.step(steps)
    b = sim.bodies
    b.refresh_angular_velocity()
    kinetic = b.kinetic_energy()
    # residual vertical oscillation amplitude if all kinetic energy were in it
    amplitude = math.sqrt(2.0 * kinetic / mass) / math.sqrt(stiffness / mass)
    return {"sim": sim, "height": float(b.position[0, 2]), "c": c, "delta": delta,
            "amplitude": amplitude, "kinetic_ratio": kinetic / (mass * G * c),
            "drift": float(np.hypot(*b.position[0, :2])),
            "spin": float(np.linalg.norm(b.angular_velocity[0])),
            "tilt": float(2 * math.degrees(math.asin(min(1.0, np.linalg.norm(
                sim.own_orientations()[0, 1:3]))))), "mass": mass}
