"""Scene builders and measurement helpers shared by tests/validation and runs/validation.

Every scene is written as TOML text and parsed with pardem.scene.parse_scene, so the
validations exercise the scene reader, the material / interaction tables and the
Simulation exactly as a user's file would.
"""
from __future__ import annotations

import math

import numpy as np

from pardem.scene import parse_scene
from pardem.simulation import Simulation

# Table 1 of the seed
DENSITY = 2500.0
YOUNGS = 1e8
POISSON = 0.25
RADIUS = 2.5e-3


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def _table(header: str, entries: dict) -> str:
    lines = [header]
    lines += [f"{k} = {_value(v)}" for k, v in entries.items()]
    return "\n".join(lines) + "\n"


def scene_toml(*, shapes: dict, particles: list = (), walls: list = (), container=None,
               materials=None, interactions: list = (), inserts: list = (),
               gravity=(0.0, 0.0, 0.0), skin=None, extra_simulation=None) -> str:
    """TOML text of a scene. shapes: name -> dict of shape keys (the element list of a
    multi-superquadric as a list of dicts); the rest map one-to-one onto interface.md."""
    materials = materials or {"grain": {"density": DENSITY, "youngs_modulus": YOUNGS,
                                        "poisson_ratio": POISSON},
                              "wall": {"density": DENSITY, "rigid": True,
                                       "poisson_ratio": POISSON}}
    sim = {"steps": 1, "dt": 1e-6, "gravity": list(gravity)}
    sim.update(extra_simulation or {})
    text = _table("[simulation]", sim)
    if skin is not None:
        text += _table("[contact]", {"skin": skin})
    for name, m in materials.items():
        text += _table(f"[materials.{name}]", m)
    for inter in interactions:
        text += _table("[[interactions]]", inter)
    for name, s in shapes.items():
        s = dict(s)
        elements = s.pop("elements", None)
        text += _table(f"[shapes.{name}]", s)
        if elements is not None:
            items = ", ".join("{ " + ", ".join(f"{k} = {_value(v)}" for k, v in e.items()) + " }"
                              for e in elements)
            text += f"elements = [{items}]\n"
    for p in particles:
        text += _table("[[particles]]", p)
    for w in walls:
        text += _table("[[walls]]", w)
    if container is not None:
        text += _table("[container]", container)
    for ins in inserts:
        text += _table("[[insert]]", ins)
    return text


def sphere_shape(radius=RADIUS, material="grain") -> dict:
    return {"kind": "superquadric", "semi_axes": [radius] * 3, "blockiness": [2.0, 2.0],
            "material": material}


def make_sim(dt: float, **kwargs) -> Simulation:
    return Simulation(parse_scene(scene_toml(**kwargs)), dt=dt)


# ---------------------------------------------------------------- Hertz theory

def e_star_pair(e=YOUNGS, nu=POISSON) -> float:
    return e / (2.0 * (1.0 - nu * nu))


def e_star_wall(e=YOUNGS, nu=POISSON) -> float:
    return e / (1.0 - nu * nu)


def sphere_mass(radius=RADIUS, density=DENSITY) -> float:
    return density * 4.0 / 3.0 * math.pi * radius ** 3


def hertz(m_star, e_star, r_star, v):
    """(delta_max, F_max, t_c) of an undamped head-on Hertz impact (physics.md)."""
    d = (15.0 * m_star * v * v / (16.0 * e_star * math.sqrt(r_star))) ** 0.4
    f = 4.0 / 3.0 * e_star * math.sqrt(r_star) * d ** 1.5
    return d, f, 2.9433 * d / v


def parabola_peak(values: np.ndarray) -> float:
    """Peak of a sampled smooth curve: the vertex of the parabola through the largest
    sample and its two neighbours (error O(dt^3) instead of O(dt^2))."""
    k = int(np.argmax(values))
    if k == 0 or k == len(values) - 1:
        return float(values[k])
    a, b, c = values[k - 1], values[k], values[k + 1]
    denom = a - 2.0 * b + c
    if denom == 0.0:
        return float(b)
    return float(b - 0.125 * (a - c) ** 2 / denom)


def contact_duration(times: np.ndarray, gap: np.ndarray) -> float:
    """Time between the first and last sign change of the geometric overlap (> 0 in
    contact), each located by linear interpolation between samples."""
    inside = gap > 0.0
    idx = np.nonzero(inside)[0]
    first, last = idx[0], idx[-1]
    t_in = times[first - 1] + (times[first] - times[first - 1]) * (
        -gap[first - 1] / (gap[first] - gap[first - 1]))
    t_out = times[last] + (times[last + 1] - times[last]) * (
        gap[last] / (gap[last] - gap[last + 1]))
    return float(t_out - t_in)
