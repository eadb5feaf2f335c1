"""Issue 4, item 6: single impacts through the Simulation against Hertz theory, the
restitution law and the rigid-body sliding limit of an oblique impact."""
import math

import pytest

from impacts import head_on, oblique_wall, sliding_impulses
from pardem.forces.normal import CLIP_NORMAL_FORCE, restitution_from_damping
from pardem.scene import parse_scene
from dem_scenes import scene_toml, sphere_shape


@pytest.mark.parametrize("target", ["sphere", "wall"])
@pytest.mark.parametrize("steps_per_contact", [50, 100])
def test_elastic_head_on_matches_hertz(target, steps_per_contact):
    r = head_on(target, speed=1.0, steps_per_contact=steps_per_contact)
    assert abs(r["delta_max"] / r["delta_theory"] - 1) < 0.01
    assert abs(r["force_max"] / r["force_theory"] - 1) < 0.01
    assert abs(r["contact_time"] / r["contact_time_theory"] - 1) < 0.01
    assert abs(r["restitution"] - 1) < 1e-3
    assert r["energy_gain"] < 1e-3


# The damping force is evaluated with the predicted end-of-step velocity
# (dynamics.integrator.predict_velocities), so the damped impact is second-order accurate
# and the 1 % checks hold at the default t_c/50 (t_c: the undamped Hertz contact time).
DAMPED_STEPS = 50


@pytest.mark.parametrize("c_n", [0.1, 0.3, 0.6, 1.0])
def test_damped_restitution_matches_law(c_n):
    expected = restitution_from_damping(c_n, clipped=CLIP_NORMAL_FORCE)
    for target in ("wall", "sphere"):
        r = head_on(target, speed=0.5, steps_per_contact=DAMPED_STEPS, damping_normal=c_n)
        assert abs(r["restitution"] / expected - 1) < 0.01, (target, r["restitution"], expected)


@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.9, 1.0])
def test_scene_restitution_is_obeyed(e):
    r = head_on("wall", speed=1.0, steps_per_contact=DAMPED_STEPS, restitution=e)
    assert abs(r["restitution"] / e - 1) < 0.01


def test_low_restitution_within_1_percent_at_default_and_fine_dt():
    errors = [abs(head_on("wall", 1.0, steps, restitution=0.1)["restitution"] / 0.1 - 1)
              for steps in (50, 200)]
    assert errors[1] < 0.01 and errors[0] < 0.01


def test_restitution_is_speed_independent():
    slow = head_on("wall", speed=0.1, restitution=0.5)["restitution"]
    fast = head_on("wall", speed=2.0, restitution=0.5)["restitution"]
    assert abs(slow / fast - 1) < 0.005


def test_scene_restitution_maps_to_damping():
    inter = [{"materials": ["grain", "wall"], "restitution": 0.42}]
    scene = parse_scene(scene_toml(shapes={"ball": sphere_shape()}, interactions=inter))
    c_n = scene.interaction("grain", "wall").damping_normal
    assert abs(restitution_from_damping(c_n, clipped=CLIP_NORMAL_FORCE) - 0.42) < 1e-6


@pytest.mark.parametrize("theta, mu", [(70.0, 0.3), (60.0, 0.1)])
def test_oblique_elastic_sliding_limit(theta, mu):
    """e = 1: tangential restitution 1 - mu (1 + e) / tan(theta), spin 2.5 mu (1 + e)
    v cos(theta) / R (physics.md; positive about +y here: motion along +x)."""
    r = oblique_wall(theta, mu)
    assert r["sliding_margin"] > 1.3
    assert abs(r["restitution"] - 1) < 1e-3
    assert abs(r["tangential_restitution"] / r["tangential_theory"] - 1) < 0.02
    assert abs(r["spin"] / r["spin_theory"] - 1) < 0.02
    assert r["spin_other"] < 1e-9 * r["spin_theory"]


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_oblique_damped_sliding_follows_implemented_law(e):
    """With damping the seed's Eq. 16 saturates at mu |F_n^e| (elastic part) and the
    Coulomb cap at mu |f_n|, so the friction impulse is mu * integral of
    min(F_n^e, f_n), not mu (1 + e) m v_n: compare with that impulse from the
    independent impact ODE. (The rigid-body formula with (1 + e) is the lead's call:
    see runs/validation/impacts.py for the size of the difference.)"""
    theta, mu = 72.0, 0.2
    r = oblique_wall(theta, mu, restitution=e)
    assert abs(r["restitution"] / e - 1) < 0.01
    from pardem.scene import normal_damping_from_restitution
    normal, friction = sliding_impulses(normal_damping_from_restitution(e))
    assert abs(normal / (1 + e) - 1) < 0.01  # the ODE agrees with the restitution law
    v_t_ratio = 1 - mu * friction / math.tan(math.radians(theta))
    assert abs(r["tangential_restitution"] / v_t_ratio - 1) < 0.02
    spin = 2.5 * mu * friction * r["spin_theory"] / (2.5 * mu * (1 + r["restitution"]))
    assert abs(r["spin"] / spin - 1) < 0.02
