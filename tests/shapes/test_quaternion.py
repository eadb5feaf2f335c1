"""Quaternion helpers: numpy and Numba versions agree and round-trip."""
import math

import numpy as np
import pytest

from pardem.shapes.quaternion import matrix_to_quaternion, normalise_quaternion, quat_to_matrix, quaternion_to_matrix


def test_round_trip_and_numba_twin():
    rng = np.random.default_rng(2)
    out = np.empty((3, 3))
    for q in rng.normal(size=(200, 4)):
        q = normalise_quaternion(q)
        rotation = quaternion_to_matrix(q)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-14)
        back = matrix_to_quaternion(rotation)
        np.testing.assert_allclose(back, q * np.sign(q[0]), atol=1e-13)
        quat_to_matrix(q, out)
        np.testing.assert_allclose(out, rotation, atol=1e-15)


def test_quarter_turn_about_z_maps_x_to_y():
    rotation = quaternion_to_matrix((math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)))
    np.testing.assert_allclose(rotation @ [1, 0, 0], [0, 1, 0], atol=1e-15)


@pytest.mark.parametrize("bad", [(0, 0, 0, 0), (1, 0, 0), (math.nan, 0, 0, 1)])
def test_invalid_quaternions_raise(bad):
    with pytest.raises(ValueError):
        normalise_quaternion(bad)


def test_batched_matrices_match_one_by_one():
    from pardem.shapes.quaternion import quats_to_matrices
    rng = np.random.default_rng(3)
    quats = rng.standard_normal((17, 4))
    quats /= np.linalg.norm(quats, axis=1)[:, None]
    out = np.empty((17, 3, 3))
    quats_to_matrices(quats, out)
    for q, m in zip(quats, out):
        np.testing.assert_allclose(m, quaternion_to_matrix(q), atol=1e-15)
