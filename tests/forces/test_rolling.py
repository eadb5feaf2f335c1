"""Rolling resistance, seed Eq. 18."""
import numpy as np

from pardem.forces.rolling import rolling_torque


def test_opposes_relative_rotation_with_seed_magnitude():
    rng = np.random.default_rng(7)
    for _ in range(20):
        w = rng.normal(size=3)
        m = np.array(rolling_torque(w[0], w[1], w[2], 0.05, 2e-3, 3.0))
        assert np.isclose(np.linalg.norm(m), 0.05 * 2e-3 * 3.0, rtol=1e-14)
        assert np.isclose(m @ w, -np.linalg.norm(m) * np.linalg.norm(w), rtol=1e-13)


def test_zero_at_zero_relative_rotation():
    assert rolling_torque(0.0, 0.0, 0.0, 0.05, 2e-3, 3.0) == (0.0, 0.0, 0.0)
