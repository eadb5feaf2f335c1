"""Rotation helpers (dynamics.rotation): the small-angle cosine and sine, renormalization."""
import numpy as np
from numba import njit

from pardem.dynamics.rotation import SMALL_ANGLE, cos_sin, cos_sinc_of_square, quat_renormalize


@njit
def _cos_sin_all(angles, out):
    for k in range(angles.shape[0]):
        out[k, 0], out[k, 1] = cos_sin(angles[k])


def _evaluate(angles):
    out = np.empty((len(angles), 2))
    _cos_sin_all(angles, out)
    return out


def test_small_angle_polynomials_agree_with_the_library_to_an_ulp():
    rng = np.random.default_rng(7)
    angles = np.concatenate([rng.uniform(-SMALL_ANGLE, SMALL_ANGLE, 20000),
                             SMALL_ANGLE * np.logspace(-12, 0, 200),
                             [0.0, SMALL_ANGLE, -SMALL_ANGLE, 1e-300]])
    out = _evaluate(angles)
    cos_ulps = np.abs(out[:, 0] - np.cos(angles)) / np.spacing(np.cos(angles))
    sin_ulps = np.abs(out[:, 1] - np.sin(angles)) / np.spacing(np.abs(np.sin(angles)) + 1e-320)
    assert cos_ulps.max() <= 1.0
    assert sin_ulps.max() <= 1.0
    assert np.mean(cos_ulps == 0.0) > 0.9 and np.mean(sin_ulps == 0.0) > 0.8
    # sin^2 + cos^2 = 1 to round-off: the turns stay rotations
    assert np.abs(out[:, 0] ** 2 + out[:, 1] ** 2 - 1.0).max() < 4e-16


def test_large_angles_take_the_library_values():
    angles = np.array([SMALL_ANGLE * 1.0001, -0.5, 2.0, 100.0])
    out = _evaluate(angles)
    np.testing.assert_array_equal(out[:, 0], np.cos(angles))
    np.testing.assert_array_equal(out[:, 1], np.sin(angles))


@njit
def _renormalize_all(quaternions):
    for k in range(quaternions.shape[0]):
        quat_renormalize(quaternions[k])


def test_renormalization_brings_near_unit_quaternions_to_unit_length():
    rng = np.random.default_rng(3)
    q = rng.standard_normal((5000, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    q *= 1.0 + rng.uniform(-1e-9, 1e-9, (5000, 1))  # far more drift than a step makes
    direction = q / np.linalg.norm(q, axis=1)[:, None]
    _renormalize_all(q)
    assert np.abs(np.einsum("ij,ij->i", q, q) - 1.0).max() < 5e-16
    np.testing.assert_allclose(q, direction, rtol=0, atol=1e-15)  # only the length changed
    far = np.array([[2.0, 0.0, 0.0, 0.0], [0.1, 0.1, 0.1, 0.1]])  # not near unit: divides
    _renormalize_all(far)
    np.testing.assert_allclose(far, [[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5]], rtol=1e-15)


@njit
def _cos_sinc_all(squares, out):
    for k in range(squares.shape[0]):
        out[k, 0], out[k, 1] = cos_sinc_of_square(squares[k])


def test_cos_and_sinc_from_the_squared_angle_agree_with_the_library():
    rng = np.random.default_rng(8)
    angles = np.concatenate([rng.uniform(0.0, 2.0 * SMALL_ANGLE, 20000),
                             SMALL_ANGLE * np.logspace(-12, 0, 200),
                             [0.0, SMALL_ANGLE, SMALL_ANGLE * 1.0001, 0.5, 3.0]])
    out = np.empty((len(angles), 2))
    _cos_sinc_all(angles * angles, out)
    sinc = np.sinc(angles / np.pi)  # sin(x) / x, 1 at 0
    cos_ulps = np.abs(out[:, 0] - np.cos(angles)) / np.spacing(np.cos(angles))
    sinc_ulps = np.abs(out[:, 1] - sinc) / np.spacing(sinc)
    # the square of the angle is itself rounded: a relative 1e-16 in x^2 moves cos by
    # less than an ulp and sin(x) / x by far less
    assert cos_ulps.max() <= 2.0
    assert sinc_ulps.max() <= 2.0
    assert out[-5, 0] == 1.0 and out[-5, 1] == 1.0
