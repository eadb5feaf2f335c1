"""Tangential law: Mindlin spring up to the Coulomb limit, history projection."""
import numpy as np
import pytest

from pardem.forces.effective import effective_shear_modulus
from pardem.forces.normal import hertz_elastic_force
from pardem.forces.tangential import (advanced_history, max_tangential_displacement,
                                      projected_history, tangential_force)


def advance_history(hist, vt_x, vt_y, vt_z, dt, d_max):
    """advanced_history on a 3-vector, in place; returns the length."""
    *hist[:], length = advanced_history(*hist, vt_x, vt_y, vt_z, dt, d_max)
    return length


def project_history(hist, n):
    hist[:] = projected_history(*hist, *n)

E, NU, R_STAR, M_STAR, MU = 1e8, 0.25, 1.25e-3, 8e-5, 0.3
E_STAR = E / (2 * (1 - NU**2))
SLIP = (2 - NU) / (2 * (1 - NU))
DELTA = 2e-5


def test_constant_slip_saturates_at_coulomb_limit():
    f_e = hertz_elastic_force(DELTA, E_STAR, R_STAR)
    d_max = max_tangential_displacement(MU, SLIP, DELTA)
    v_t, dt = np.array([0.0, 0.01, 0.0]), d_max / 0.01 / 100  # reach d_max in 100 steps
    hist = np.zeros(3)
    previous = 0.0
    for step in range(1, 201):
        length = advance_history(hist, v_t[0], v_t[1], v_t[2], dt, d_max)
        f = np.array(tangential_force(*hist, length, 0.0, 0.0, 0.0, f_e, f_e, M_STAR, MU,
                                      0.0, d_max))
        z = min(step / 100, 1.0)
        assert np.isclose(np.linalg.norm(f), MU * f_e * (1 - (1 - z) ** 1.5), rtol=1e-9)
        assert f[1] < 0 and f[0] == 0 and f[2] == 0  # opposes the slip of j relative to i
        assert np.linalg.norm(f) >= previous - 1e-15
        previous = np.linalg.norm(f)
    assert np.isclose(previous, MU * f_e, rtol=1e-14)
    assert np.isclose(np.linalg.norm(hist), d_max, rtol=1e-14)  # stored history capped


def test_initial_stiffness_is_mindlin():
    # k_t = 3/2 mu F_n^e / delta_t,max must equal Mindlin's 8 G* a, a = sqrt(R* delta)
    f_e = hertz_elastic_force(DELTA, E_STAR, R_STAR)
    d_max = max_tangential_displacement(MU, SLIP, DELTA)
    hist = np.array([1e-6 * d_max, 0.0, 0.0])
    f = tangential_force(*hist, hist[0], 0.0, 0.0, 0.0, f_e, f_e, M_STAR, MU, 0.0, d_max)
    k_t = -f[0] / hist[0]
    assert np.isclose(k_t, 8 * effective_shear_modulus(E, NU, E, NU) * np.sqrt(R_STAR * DELTA),
                      rtol=1e-5)


def test_damping_opposes_slip_and_total_is_capped():
    f_e = hertz_elastic_force(DELTA, E_STAR, R_STAR)
    d_max = max_tangential_displacement(MU, SLIP, DELTA)
    hist = np.zeros(3)
    f = np.array(tangential_force(*hist, 0.0, 0.0, 0.0, -1e-3, f_e, f_e, M_STAR, MU, 0.3, d_max))
    c_t = 0.3 * np.sqrt(6 * MU * M_STAR * f_e / d_max)
    assert np.allclose(f, [0, 0, c_t * 1e-3], rtol=1e-12)
    fast = np.array(tangential_force(*hist, 0.0, 10.0, 0.0, 0.0, f_e, 0.5 * f_e, M_STAR, MU,
                                     0.3, d_max))
    assert np.isclose(np.linalg.norm(fast), MU * 0.5 * f_e, rtol=1e-14) and fast[0] < 0


def test_projection_keeps_length_and_tangency():
    rng = np.random.default_rng(3)
    for _ in range(50):
        hist = rng.normal(size=3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        length = np.linalg.norm(hist)
        before = hist.copy()
        project_history(hist, n)
        assert np.isclose(np.linalg.norm(hist), length, rtol=1e-13)
        assert abs(hist @ n) < 1e-13 * length
        # it is the rescaled projection, not another tangent vector
        tangent = before - (before @ n) * n
        assert np.allclose(hist / length, tangent / np.linalg.norm(tangent), atol=1e-13)
    hist = np.array([0.0, 0.0, 2.0])
    project_history(hist, np.array([0.0, 0.0, 1.0]))
    assert np.all(hist == 0.0)


def test_a_sliding_spring_has_no_damping():
    """At the cap (z = 1) the damping factor sqrt(1 - z) is exactly zero, for any
    rounding of the cap's length: the force is mu F_n^e against the spring."""
    f_e = hertz_elastic_force(DELTA, E_STAR, R_STAR)
    rng = np.random.default_rng(5)
    for _ in range(200):
        d_max = max_tangential_displacement(MU, SLIP, DELTA * rng.uniform(0.5, 2.0))
        hist = np.zeros(3)
        length = advance_history(hist, 0.0, 1.0, 0.0, 2.0 * d_max, d_max)  # capped
        f = tangential_force(*hist, length, 0.0, 0.3, 0.0, f_e, f_e, M_STAR, MU, 0.3, d_max)
        assert f[0] == 0.0 and f[2] == 0.0
        assert abs(f[1] / (-MU * f_e) - 1.0) < 1e-15


def test_small_tilt_series_keeps_the_length_to_round_off():
    """Below SMALL_TILT the rescale is a series: the same vector as the exact formula
    to round-off, for tilts from 1e-12 up to the threshold."""
    from pardem.forces.tangential import SMALL_TILT
    rng = np.random.default_rng(9)
    for tilt in np.concatenate([np.logspace(-12, np.log10(SMALL_TILT) - 1e-9, 60), [0.0]]):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        tangent = rng.normal(size=3)
        tangent -= (tangent @ n) * n
        tangent /= np.linalg.norm(tangent)
        length = rng.uniform(1e-7, 1e-4)
        hist = length * (np.sqrt(1.0 - tilt) * tangent + np.sqrt(tilt) * n)
        exact = hist - (hist @ n) * n
        exact *= np.linalg.norm(hist) / np.linalg.norm(exact)
        project_history(hist, n)
        np.testing.assert_allclose(hist, exact, rtol=0, atol=4e-16 * length)
        assert abs(np.linalg.norm(hist) / length - 1.0) < 1e-15  # a few ulp


def test_the_spring_is_stored_half_a_step_ahead_of_the_force():
    """forces.pair.contact_law with a steady slip v along x: a new contact (no history)
    is driven over the part of the step it touched (overlap / |v_n| of it) before the
    force, and stored dt/2 further on; from then on each step's velocity drives it dt/2
    before the force and dt/2 after, so the force's spring is exactly v x the time in
    contact (the trapezoid of a steady velocity)."""
    from pardem.forces.pair import contact_law

    dt, v, v_n, overlap = 1e-6, 0.01, -0.5, 2e-7  # touched 2e-7 / 5e-7 = 0.4 of the step
    args = (1e8, 1e-3, 1e-4, 0.0, 0.0, 0.5, 0.429, dt, True, True)  # E*, R*, m*, C_n, C_t, mu, s
    h = (0.0, 0.0, 0.0)
    springs = []
    for step in range(3):
        out = contact_law(overlap, 0.0, 0.0, 1.0, v, 0.0, v_n if step == 0 else 0.0, *h, *args)
        h = out[5:8]
        springs.append(h[0])
    assert springs[0] == pytest.approx((0.4 + 0.5) * v * dt, rel=1e-12)
    assert springs[1] == pytest.approx((0.4 + 1.5) * v * dt, rel=1e-12)
    assert springs[2] == pytest.approx((0.4 + 2.5) * v * dt, rel=1e-12)
    assert h[1] == h[2] == 0.0
