"""The mixed bed of the rank-invariance checks (tests/parallel/test_invariance.py and
runs/validation/rank_invariance.py): n = 4 superquadrics, poly-superquadrics and
two-sphere multi-superquadrics of d_eq = 5 mm, `count` of each, inserted in the box up to
`fill_height` and thrown down at 1 m/s; Table 1 material, slabs along x; rolling friction
mu_r = `rolling_friction` (seed Eq. 18) when it is not 0."""
from __future__ import annotations


def mixed_bed(count: int, box: tuple[float, float, float], fill_height: float,
              steps: int = 1, rolling_friction: float = 0.0) -> str:
    x, y, z = box
    rolling = "" if rolling_friction == 0.0 else f"""
[[interactions]]
materials = ["default", "default"]
rolling_friction = {rolling_friction}
"""
    region = f"[[0.0, 0.0, 0.0], [{x}, {y}, {fill_height}]]"
    inserts = "".join(f"""
[[insert]]
shape = "{shape}"
count = {count}
region = {region}
seed = {seed}
velocity = [0.0, 0.0, -1.0]
""" for seed, shape in enumerate(("grain", "pebble", "peanut"), start=1))
    return f"""
[simulation]
dt = 1e-5
steps = {steps}
gravity = [0.0, 0.0, -9.81]
decomposition_axis = "x"
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]
equal_volume_diameter = 0.005
[shapes.pebble]
kind = "poly-superquadric"
semi_axes_plus = [1.5, 1.0, 1.0]
semi_axes_minus = [0.8, 1.0, 0.7]
blockiness = [3.0, 3.0]
equal_volume_diameter = 0.005
[shapes.peanut]
kind = "multi-superquadric"
elements = [
  {{ semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-0.7, 0.0, 0.0] }},
  {{ semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [0.7, 0.0, 0.0] }},
]
equal_volume_diameter = 0.005
{inserts}{rolling}
[container]
box = [[0.0, 0.0, 0.0], [{x}, {y}, {z}]]
"""
