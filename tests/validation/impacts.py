"""Head-on and oblique impacts of one sphere on another or on a rigid wall, recorded step
by step (shared by tests/validation/test_impacts.py and runs/validation/impacts.py)."""
from __future__ import annotations

import math

import numpy as np

from dem_scenes import (RADIUS, contact_duration, e_star_pair, e_star_wall, hertz,
                        make_sim, parabola_peak, sphere_mass, sphere_shape)


def _interactions(**law):
    base = {"friction": 0.0, "damping_tangential": 0.0, "rolling_friction": 0.0}
    base.update(law)
    if "restitution" not in base and "damping_normal" not in base:
        base["damping_normal"] = 0.0
    return [dict(materials=["grain", "grain"], **base), dict(materials=["grain", "wall"], **base)]


def head_on(target: str, speed: float = 1.0, steps_per_contact: float = 50.0, **law) -> dict:
    """One head-on impact at closing speed `speed`: target "sphere" (two equal spheres,
    each at speed/2... no: each moving at `speed` towards the other) or "wall".

    Returns measured and theoretical delta_max, F_max, t_c and the restitution."""
    r = RADIUS
    m = sphere_mass()
    if target == "sphere":
        closing = 2.0 * speed
        d, f, tc = hertz(m / 2.0, e_star_pair(), r / 2.0, closing)
        gap = 0.25 * d
        particles = [{"shape": "ball", "position": [-r - gap, 0.0, 0.0], "velocity": [speed, 0.0, 0.0]},
                     {"shape": "ball", "position": [r + gap, 0.0, 0.0], "velocity": [-speed, 0.0, 0.0]}]
        walls = []
    else:
        closing = speed
        d, f, tc = hertz(m, e_star_wall(), r, closing)
        gap = 0.5 * d
        particles = [{"shape": "ball", "position": [0.0, 0.0, r + gap], "velocity": [0.0, 0.0, -speed]}]
        walls = [{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "material": "wall"}]
    dt = tc / steps_per_contact
    sim = make_sim(dt, shapes={"ball": sphere_shape()}, particles=particles, walls=walls,
                   interactions=_interactions(**law))

    def overlap():
        p = sim.bodies.position
        if target == "sphere":
            return 2.0 * r - float(np.linalg.norm(p[1] - p[0]))
        return r - float(p[0, 2])

    times, gaps, forces = [sim.time], [overlap()], [0.0]
    energy0 = sim.mechanical_energy()
    energy_max = energy0
    while True:
        sim.step(1)
        times.append(sim.time)
        gaps.append(overlap())
        forces.append(float(np.linalg.norm(sim.bodies.force[0])))
        energy_max = max(energy_max, sim.mechanical_energy())
        if gaps[-1] < 0.0 and max(gaps) > 0.0:
            break
        if len(times) > 100 * steps_per_contact:
            raise AssertionError("the impact did not end")
    times, gaps, forces = map(np.asarray, (times, gaps, forces))
    v_after = sim.bodies.velocity[0, 0 if target == "sphere" else 2]
    v_before = speed if target == "sphere" else -speed
    return {"delta_max": parabola_peak(gaps), "delta_theory": d,
            "force_max": parabola_peak(forces), "force_theory": f,
            "contact_time": contact_duration(times, gaps), "contact_time_theory": tc,
            "restitution": -v_after / v_before, "energy_gain": energy_max / energy0 - 1.0,
            "dt": dt}


def oblique_wall(theta_deg: float, friction: float, speed: float = 1.0,
                 steps_per_contact: float = 100.0, **law) -> dict:
    """A sphere hits a rigid floor at incidence angle theta from the normal, without spin.
    Returns the normal and tangential restitution and the rebound spin (about +y for a
    sphere moving in +x) with the rigid-body sliding-limit predictions (physics.md),
    evaluated with the measured normal restitution."""
    r = RADIUS
    m = sphere_mass()
    theta = math.radians(theta_deg)
    vn, vt = speed * math.cos(theta), speed * math.sin(theta)
    d, _, tc = hertz(m, e_star_wall(), r, vn)
    dt = tc / steps_per_contact
    particles = [{"shape": "ball", "position": [0.0, 0.0, r + 0.5 * d], "velocity": [vt, 0.0, -vn]}]
    walls = [{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "material": "wall"}]
    sim = make_sim(dt, shapes={"ball": sphere_shape()}, particles=particles, walls=walls,
                   interactions=_interactions(friction=friction, **law))
    touched = False
    for _ in range(int(100 * steps_per_contact)):
        sim.step(1)
        touched |= sim.stats.wall_contacts > 0
        if touched and sim.bodies.position[0, 2] > r:
            break
    else:
        raise AssertionError("the impact did not end")
    b = sim.bodies
    b.refresh_angular_velocity()
    e = b.velocity[0, 2] / vn
    ratio = mu_term = friction * (1.0 + e) / math.tan(theta)
    return {"restitution": e, "tangential_restitution": b.velocity[0, 0] / vt,
            "tangential_theory": 1.0 - ratio, "spin": b.angular_velocity[0, 1],
            "spin_theory": 2.5 * friction * (1.0 + e) * vn / r,
            "sliding_margin": math.tan(theta) / (3.5 * friction * (1.0 + e)),
            "spin_other": float(np.abs(b.angular_velocity[0, [0, 2]]).max()),
            "mu_term": mu_term}


def sliding_impulses(c_n: float) -> tuple[float, float]:
    """(normal impulse, friction impulse / mu) of a head-on wall impact in units of
    m v_n, for the law pardem implements: f_n = max(F^e - c v_n, 0) (clipped) and, in
    gross sliding, |F_t| = mu min(|F_n^e|, |f_n|) (seed Eq. 16 saturates at mu |F_n^e|,
    the Coulomb cap at mu |f_n|). Dimensionless impact ODE (m = E* = R* = v = 1),
    integrated independently of the code with scipy (DOP853)."""
    from scipy.integrate import solve_ivp

    damping = c_n * math.sqrt(8.0)

    def forces(x, v):
        x = max(x, 0.0)
        elastic = 4.0 / 3.0 * x ** 1.5
        total = max(elastic + damping * x ** 0.25 * v, 0.0)  # v = -v_n: v > 0 approaching
        return elastic, total

    def rhs(_, y):
        elastic, total = forces(y[0], y[1])
        return [y[1], -total, total, min(elastic, total)]

    def out(_, y):
        return y[0]
    out.terminal, out.direction = True, -1
    sol = solve_ivp(rhs, [0.0, 50.0], [0.0, 1.0, 0.0, 0.0], method="DOP853", rtol=1e-10,
                    atol=1e-12, events=out, first_step=1e-6)
    y = sol.y[:, -1]
    return float(y[2]), float(y[3])
