"""Effective pair properties: mixed materials and rigid-wall limits."""
import numpy as np

from pardem.forces.effective import (effective_mass, effective_modulus, effective_radius,
                                     effective_shear_modulus, slip_ratio)


def test_equal_materials_give_seed_modulus():
    e, nu = 1e8, 0.25
    assert np.isclose(effective_modulus(e, nu, e, nu), e / (2.0 * (1.0 - nu**2)), rtol=1e-14)


def test_mixed_materials_modulus():
    # glass on steel, by hand: 1/E* = (1 - 0.25^2)/1e8 + (1 - 0.3^2)/2e11
    expected = 1.0 / (0.9375 / 1e8 + 0.91 / 2e11)
    assert np.isclose(effective_modulus(1e8, 0.25, 2e11, 0.3), expected, rtol=1e-14)
    assert np.isclose(effective_modulus(2e11, 0.3, 1e8, 0.25), expected, rtol=1e-14)


def test_rigid_wall_limits():
    e, nu, r, m = 1e8, 0.25, 0.0025, 1.6e-4
    assert effective_modulus(e, nu, np.inf, 0.3) == e / (1.0 - nu**2)
    assert effective_radius(r, np.inf) == r
    assert effective_mass(m, np.inf) == m
    # the Mindlin slip ratio of a body on a rigid wall is its own (2 - nu) / (2 (1 - nu))
    assert np.isclose(slip_ratio(e, nu, np.inf, 0.3), (2 - nu) / (2 * (1 - nu)), rtol=1e-14)


def test_radius_and_mass_harmonic_means():
    assert np.isclose(effective_radius(1.0, 3.0), 0.75, rtol=1e-15)
    assert np.isclose(effective_mass(2.0, 2.0), 1.0, rtol=1e-15)


def test_slip_ratio_equal_materials_and_shear_modulus():
    e, nu = 1e8, 0.25
    g = e / (2 * (1 + nu))
    assert np.isclose(effective_shear_modulus(e, nu, e, nu), g / (2 * (2 - nu)), rtol=1e-14)
    assert np.isclose(slip_ratio(e, nu, e, nu), (2 - nu) / (2 * (1 - nu)), rtol=1e-14)
