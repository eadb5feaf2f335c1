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


def _sphere_on_floor(mu_r, dt, velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0)):
    r, m = RADIUS, sphere_mass()
    delta = (3.0 * m * G / (4.0 * e_star_wall() * math.sqrt(r))) ** (2.0 / 3.0)
    inter = [{"materials": ["grain", "wall"], "friction": 0.3, "rolling_friction": mu_r,
              "damping_normal": 0.3, "damping_tangential": 0.3}]
    return make_sim(dt, shapes={"ball": sphere_shape()}, gravity=(0.0, 0.0, -G),
                    particles=[{"shape": "ball", "position": [0.0, 0.0, r - delta],
                                "velocity": list(velocity),
                                "angular_velocity": list(angular_velocity)}],
                    walls=[{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                            "material": "wall"}],
                    interactions=inter)


def test_spinning_sphere_stops_at_the_predicted_time_and_stays_stopped():
    """A sphere spinning about the floor's normal: the contact point is on the spin axis,
    so only Eq. 18 acts, a constant torque mu_r R m g against I = 2/5 m R^2: the spin
    falls linearly at mu_r g / (0.4 R) and stops at t_s = 0.4 R w0 / (mu_r g). Then it
    must stay at zero. Eq. 18 uncapped would reverse it every step and leave it
    spinning back and forth at mu_r g dt / (0.4 R) = 4.9e-3 rad/s here (the limit cycle
    the cap in forces.rolling removes)."""
    mu_r, w0, dt = 0.1, 5.0, 5e-6
    sim = _sphere_on_floor(mu_r, dt, angular_velocity=(0.0, 0.0, w0))
    rate = mu_r * G / (0.4 * RADIUS)
    t_stop = w0 / rate
    t, w = [], []
    while sim.time < 0.8 * t_stop:
        sim.step(20)
        sim.bodies.refresh_angular_velocity()
        t.append(sim.time)
        w.append(sim.bodies.angular_velocity[0, 2])
    slope = np.polyfit(t[len(t) // 10:], w[len(w) // 10:], 1)[0]
    assert abs(-slope / rate - 1) < 2e-3, (slope, rate)
    sim.step(int(round(0.4 * t_stop / dt)))
    jitter = []
    for _ in range(200):
        sim.step(1)
        sim.bodies.refresh_angular_velocity()
        jitter.append(np.linalg.norm(sim.bodies.angular_velocity[0]))
    assert max(jitter) < 1e-9 * w0, max(jitter)


def test_rolling_sphere_comes_to_rest():
    """The rolling sphere of test_rolling_sphere_decelerates, slow enough to stop within
    the run (at v0 / (mu_r g / 1.4) = 29 ms), where it stays, after rolling
    v0^2 / (2 mu_r g / 1.4). Eq. 18 uncapped crept on at 3.8e-4 v0 (7.6e-6 m/s); capped at
    the whole stopping torque it crept at 2.0e-5 v0 (a period-2 cycle of the torque,
    the tangential spring and the end-of-step velocity prediction); at half of it
    (forces.rolling) speed and spin decay to 1e-80 of their start by 90 ms."""
    mu_r, v0, dt = 0.1, 0.02, 5e-6
    lever = RADIUS
    sim = _sphere_on_floor(mu_r, dt, velocity=(v0, 0.0, 0.0),
                           angular_velocity=(0.0, v0 / lever, 0.0))
    sim.step(int(round(0.06 / dt)))
    b = sim.bodies
    b.refresh_angular_velocity()
    assert np.linalg.norm(b.velocity[0]) < 1e-12 * v0
    assert np.linalg.norm(b.angular_velocity[0]) < 1e-12 * v0 / lever
    stopped_at = b.position[0, 0]
    expected = v0 * v0 / (2.0 * mu_r * G / 1.4)  # distance rolled at constant deceleration
    assert abs(stopped_at / expected - 1) < 0.01, (stopped_at, expected)
