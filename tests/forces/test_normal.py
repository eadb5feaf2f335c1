"""Normal law: a head-on sphere impact integrated with the pair kernel against Hertz."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pardem.forces.normal import (damping_from_restitution, hertz_contact_time,
                                  hertz_elastic_force, hertz_max_overlap,
                                  restitution_from_damping, restitution_from_damping_unclipped)
from pardem.forces.pair import effective_parameters, interaction_parameters, pair_force_normal

# glass sphere (R = 2.5 mm) against a stiffer, heavier sphere (R = 4 mm): mixed materials
R_I, R_J = 0.0025, 0.004
E_I, NU_I, E_J, NU_J = 1e8, 0.25, 3e8, 0.3
M_I = 2500.0 * 4.0 / 3.0 * np.pi * R_I**3
M_J = 7800.0 * 4.0 / 3.0 * np.pi * R_J**3
SPEED = 0.5


def impact(c_n, clip, steps_per_contact=200):
    """Velocity Verlet on x_i, x_j along x; returns delta_max, f_max, t_contact, e."""
    eff = effective_parameters(E_I, NU_I, R_I, M_I, E_J, NU_J, R_J, M_J)
    inter = interaction_parameters(c_n, 0.0, 0.0, 0.0, E_I, NU_I, E_J, NU_J)
    t_c = hertz_contact_time(SPEED, eff[0], eff[1], eff[2])
    dt = t_c / steps_per_contact
    x_i, x_j = np.zeros(3), np.array([R_I + R_J, 0.0, 0.0])  # touching at t = 0
    v_i, v_j = np.array([SPEED * M_J / (M_I + M_J), 0, 0]), np.array([-SPEED * M_I / (M_I + M_J), 0, 0])
    zero, normal, hist = np.zeros(3), np.array([1.0, 0.0, 0.0]), np.zeros(3)
    force_i, torque_i, torque_j = np.zeros(3), np.zeros(3), np.zeros(3)
    f_i = np.zeros(3)
    t, delta_max, f_max, prev_gap = 0.0, 0.0, 0.0, 0.0
    while True:
        # the two half kicks around each force evaluation, merged (f = 0 at t = 0)
        v_i += dt * f_i / M_I
        v_j -= dt * f_i / M_J
        x_i += dt * v_i
        x_j += dt * v_j
        t += dt
        delta = R_I + R_J - (x_j[0] - x_i[0])
        f_i[:] = 0.0
        if delta > 0.0:
            point = x_i + (R_I - 0.5 * delta) * normal
            pair_force_normal(delta, normal, point, x_i, v_i, zero, x_j, v_j, zero, eff, inter,
                              hist, dt, clip, force_i, torque_i, torque_j)
            f_i[:] = force_i
            delta_max, f_max = max(delta_max, delta), max(f_max, -force_i[0])
        elif t > dt:  # separated again: interpolate the zero crossing of the overlap
            t_end = t - dt * (-delta) / (-delta + prev_gap)
            break
        prev_gap = delta
        assert t < 10 * t_c
    return eff, delta_max, f_max, t_end, (v_i[0] - v_j[0]) / (-SPEED), t_c


def test_undamped_impact_matches_hertz():
    eff, delta_max, f_max, t_end, e, t_c = impact(0.0, False)
    delta_theory = hertz_max_overlap(SPEED, eff[0], eff[1], eff[2])
    f_theory = hertz_elastic_force(delta_theory, eff[0], eff[1])
    assert abs(delta_max / delta_theory - 1) < 1e-3
    assert abs(f_max / f_theory - 1) < 2e-3
    assert abs(t_end / t_c - 1) < 1e-3
    assert abs(e - 1.0) < 1e-3


@pytest.mark.parametrize("c_n", [0.05, 0.1, 0.3, 0.5])
def test_unclipped_restitution_is_exact(c_n):
    e = impact(c_n, False)[4]
    assert abs(e / restitution_from_damping_unclipped(c_n) - 1) < 1e-2


@pytest.mark.parametrize("c_n", [0.1, 0.3, 0.6])
def test_clipped_restitution_matches_ode(c_n):
    e = impact(c_n, True)[4]
    assert abs(e / restitution_from_damping(c_n, clipped=True) - 1) < 1e-2
    # clipping removes the attractive tail of the damping, so e rises
    assert e > 1.02 * restitution_from_damping(c_n, clipped=False)


def test_clipped_restitution_against_scipy():
    c_n = 0.3

    def rhs(t, y):
        x = max(y[0], 0.0)
        return [y[1], -max(4 / 3 * x**1.5 + c_n * np.sqrt(8) * x**0.25 * y[1], 0.0)]

    back = lambda t, y: y[0]
    back.terminal, back.direction = True, -1
    sol = solve_ivp(rhs, [0, 100], [1e-14, 1.0], events=back, rtol=1e-11, atol=1e-14,
                    max_step=0.01)
    assert abs(restitution_from_damping(c_n, True) + sol.y_events[0][0][1]) < 1e-6


def test_restitution_damping_round_trip():
    # physics.md: C_n = 0.3 gives e = 0.3352 without clipping
    assert abs(restitution_from_damping(0.3, False) - 0.3352) < 1e-4
    for e in (0.1, 0.5, 0.9):
        for clipped in (False, True):
            c_n = damping_from_restitution(e, clipped)
            assert abs(restitution_from_damping(c_n, clipped) - e) < 1e-8
