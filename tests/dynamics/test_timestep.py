"""pardem.dynamics.timestep: Rayleigh step, Hertz impact, and the dt = "auto" choice."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pardem.dynamics.timestep import (
    HERTZ_STEPS_PER_CONTACT,
    choose_time_step,
    effective_modulus,
    hertz_contact_time,
    hertz_max_force,
    hertz_max_overlap,
    rayleigh_time_step,
)
from pardem.errors import InputError
from pardem.scene import parse_scene


def test_rayleigh_step_of_table1_matches_physics_md():
    # physics.md: Table 1 and R = 2.5 mm give about 6.8e-5 s.
    dt = rayleigh_time_step(0.0025, 2500.0, 1e8, 0.25)
    assert dt == pytest.approx(6.8e-5, rel=0.01)
    shear = 1e8 / 2.5
    assert dt == pytest.approx(math.pi * 0.0025 * math.sqrt(2500.0 / shear) / (0.1631 * 0.25 + 0.8766), rel=1e-14)


def test_effective_modulus_of_equal_materials_and_a_rigid_wall():
    assert effective_modulus(1e8, 0.25, 1e8, 0.25) == pytest.approx(1e8 / (2 * (1 - 0.25**2)))
    assert effective_modulus(1e8, 0.25, math.inf, 0.3) == pytest.approx(1e8 / (1 - 0.25**2))


def test_hertz_impact_against_direct_integration():
    """Integrate m x'' = -4/3 E* sqrt(R) x^1.5 from x = 0, x' = v until x returns to 0."""
    mass, modulus, radius, speed = 1.6e-4, 5.3e7, 1.25e-3, 2.0
    stiffness = 4.0 / 3.0 * modulus * math.sqrt(radius)

    def rhs(_t, y):
        return [y[1], -stiffness * max(y[0], 0.0) ** 1.5 / mass]

    def leaves(_t, y):
        return y[0]

    leaves.terminal, leaves.direction = True, -1
    guess = hertz_contact_time(mass, modulus, radius, speed)
    solution = solve_ivp(rhs, (0.0, 3 * guess), [1e-30, speed], events=leaves, rtol=1e-10, atol=1e-16,
                         max_step=guess / 200)
    assert solution.t_events[0][0] == pytest.approx(guess, rel=1e-3)
    assert np.max(solution.y[0]) == pytest.approx(hertz_max_overlap(mass, modulus, radius, speed), rel=1e-4)
    peak_overlap = hertz_max_overlap(mass, modulus, radius, speed)
    assert hertz_max_force(modulus, radius, peak_overlap) == pytest.approx(stiffness * peak_overlap**1.5)


SCENE = """
[simulation]
t_end = 0.1
{dt}
{gravity}
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[container]
box = [[0.0, 0.0, 0.0], [0.05, 0.05, 0.5]]
[[insert]]
shape = "ball"
count = 10
region = [[0.0, 0.0, 0.0], [0.05, 0.05, {top}]]
"""


def test_auto_uses_the_hertz_bound_for_a_high_drop():
    scene = parse_scene(SCENE.format(dt="", gravity="", top=0.4))
    choice = choose_time_step(scene)
    assert choice.impact_speed == pytest.approx(math.sqrt(2 * 9.81 * 0.4))
    mass = 2500.0 * 4 / 3 * math.pi * 0.0025**3
    pair_time = hertz_contact_time(mass / 2, 1e8 / (2 * (1 - 0.0625)), 0.00125, choice.impact_speed)
    assert choice.contact_time == pytest.approx(pair_time)
    assert choice.dt == pytest.approx(pair_time / HERTZ_STEPS_PER_CONTACT)
    assert choice.dt < 0.2 * choice.rayleigh_dt
    assert choice.reason.startswith("auto: Hertz contact time") and choice.warning is None


def test_auto_uses_the_rayleigh_bound_without_impacts():
    scene = parse_scene(SCENE.format(dt="", gravity="gravity = [0.0, 0.0, 0.0]", top=0.4))
    choice = choose_time_step(scene)
    assert math.isinf(choice.contact_time)
    assert choice.dt == pytest.approx(0.2 * rayleigh_time_step(0.0025, 2500.0, 1e8, 0.25))
    assert choice.reason.startswith("auto: 0.2 x Rayleigh step")


def test_a_given_step_above_the_safe_one_warns():
    scene = parse_scene(SCENE.format(dt="dt = 1e-4", gravity="", top=0.4), file="drop.toml")
    choice = choose_time_step(scene)
    assert choice.dt == 1e-4 and choice.safe_dt < 1e-4
    assert choice.warning.startswith("drop.toml: simulation.dt: warning: 0.0001 s exceeds the safe step")
    small = choose_time_step(parse_scene(SCENE.format(dt="dt = 1e-7", gravity="", top=0.4)))
    assert small.dt == 1e-7 and small.warning is None


def test_auto_without_shapes_is_bad_input():
    with pytest.raises(InputError, match="simulation.dt"):
        choose_time_step(parse_scene("[simulation]\nt_end = 1.0\n"))


IMPACT = """
[simulation]
dt = "auto"
steps = 10
gravity = [0.0, 0.0, 0.0]
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [0.01, 0.01, 0.01]
velocity = [{v}, 0.0, 0.0]
[container]
box = [[0.0, 0.0, 0.0], [0.1, 0.02, 0.02]]
"""


def test_an_impact_too_hard_for_the_material_is_warned_of_and_its_speed_inverts_delta_max():
    from pardem.dynamics.timestep import impact_speed_for_overlap

    scene = parse_scene(IMPACT.format(v=1.0))
    radius = 0.0025
    mass = 2500.0 * 4.0 / 3.0 * math.pi * radius**3
    e_star = effective_modulus(1e8, 0.25, 1e8, 0.25)  # the walls are of the default material, Table 1
    on_wall = impact_speed_for_overlap(scene, "ball", "default", 0.3, on_wall=True)
    assert hertz_max_overlap(mass, e_star, radius, on_wall) == pytest.approx(0.3 * radius, rel=1e-12)
    head_on = impact_speed_for_overlap(scene, "ball", "ball", 0.3)
    assert hertz_max_overlap(mass / 2, e_star, radius / 2, head_on) == pytest.approx(0.3 * radius, rel=1e-12)
    assert choose_time_step(scene).impact_warning is None
    # one ball at 20 m/s can only meet a wall: past 16.4 m/s
    warning = choose_time_step(parse_scene(IMPACT.format(v=20.0))).impact_warning
    assert warning is not None and "shape 'ball' on a 'default' wall at 20 m/s" in warning
    assert "raise youngs_modulus" in warning
    assert choose_time_step(parse_scene(IMPACT.format(v=15.0))).impact_warning is None
    # two at 15 m/s: 2 x 15 m/s head-on is the estimate for two bodies, past 19.5 m/s
    second = "[[particles]]\nshape = \"ball\"\nposition = [0.05, 0.01, 0.01]\n"
    warning = choose_time_step(parse_scene(IMPACT.format(v=15.0) + second)).impact_warning
    assert warning is not None and "shapes 'ball' and 'ball' at 30 m/s" in warning


def test_a_shape_with_one_body_is_not_sized_for_meeting_itself():
    one = choose_time_step(parse_scene(IMPACT.format(v=1.0)))
    assert "shape 'ball' on a 'default' wall" in one.reason
    second = "[[particles]]\nshape = \"ball\"\nposition = [0.05, 0.01, 0.01]\n"
    two = choose_time_step(parse_scene(IMPACT.format(v=1.0) + second))
    assert "shapes 'ball' and 'ball'" in two.reason and two.dt < one.dt
