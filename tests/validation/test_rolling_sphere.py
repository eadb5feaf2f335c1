"""Issue 4, item 6: rolling resistance (seed Eq. 18). A sphere rolls without slip on a
rigid floor (friction mu_s = 0.3, rolling_friction mu_r), gravity g.

Derivation. Sphere moving along +x, spin w about +y; contact point X below the centre at
lever L = R - delta/2 (the code puts X midway through the overlap delta); normal force
N = m g; static friction f (x component) at X; rolling torque M_r = -mu_r R* N about +y
with R* = R against a wall.
    m dv/dt = f,      I dw/dt = -L f - mu_r R N      (torque of f at X: -L f about +y)
    no slip: v = L w  =>  dv/dt = L dw/dt
    => a = dv/dt = -mu_r g R L / (L^2 + I/m) = -mu_r g (R/L) / (1 + I/(m L^2))
which for delta -> 0 is -mu_r g / (1 + 2/5) = -mu_r g / 1.4. The friction needed,
|f| / N = 0.4 mu_r / 1.4 << mu_s, so the sphere indeed does not slip."""
import math

import numpy as np
import pytest

from dem_scenes import RADIUS, e_star_wall, make_sim, sphere_mass, sphere_shape

G = 9.81


@pytest.mark.parametrize("mu_r", [0.02, 0.1])
def test_rolling_sphere_decelerates(mu_r):
    r, m = RADIUS, sphere_mass()
    delta = (3.0 * m * G / (4.0 * e_star_wall() * math.sqrt(r))) ** (2.0 / 3.0)
    lever = r - 0.5 * delta
    v0 = 0.1
    inter = [{"materials": ["grain", "wall"], "friction": 0.3, "rolling_friction": mu_r,
              "damping_normal": 0.3, "damping_tangential": 0.3}]
    dt = 5e-6
    sim = make_sim(dt, shapes={"ball": sphere_shape()}, gravity=(0.0, 0.0, -G),
                   particles=[{"shape": "ball", "position": [0.0, 0.0, r - delta],
                               "velocity": [v0, 0.0, 0.0],
                               "angular_velocity": [0.0, v0 / lever, 0.0]}],
                   walls=[{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                           "material": "wall"}],
                   interactions=inter)
    sim.step(400)  # let the tangential spring load
    t, v, slip = [], [], []
    for _ in range(60):
        sim.step(100)
        b = sim.bodies
        b.refresh_angular_velocity()
        t.append(sim.time)
        v.append(b.velocity[0, 0])
        slip.append(b.velocity[0, 0] - lever * b.angular_velocity[0, 1])
    a = np.polyfit(t, v, 1)[0]
    expected = -mu_r * G * (r / lever) / (1.0 + 0.4 * r * r / (lever * lever))
    assert abs(a / expected - 1) < 1e-3, (a, expected)  # measured 4e-11
    assert abs(expected / (-mu_r * G / 1.4) - 1) < 0.005  # the delta correction is small
    assert np.abs(slip).max() < 1e-3 * v0                 # rolls without slip
    assert v[-1] > 0.5 * v0
