"""Rolling resistance, seed Eq. 18, and its cap at the torque that stops the relative
rotation within a step."""
import numpy as np

from pardem.forces.rolling import rolling_torque

NO_CAP = 0.0
DT = 1e-5


def test_opposes_relative_rotation_with_seed_magnitude():
    rng = np.random.default_rng(7)
    for _ in range(20):
        w = rng.normal(size=3)
        m = np.array(rolling_torque(w[0], w[1], w[2], 0.05, 2e-3, 3.0, NO_CAP, DT))
        assert np.isclose(np.linalg.norm(m), 0.05 * 2e-3 * 3.0, rtol=1e-14)
        assert np.isclose(m @ w, -np.linalg.norm(m) * np.linalg.norm(w), rtol=1e-13)


def test_zero_at_zero_relative_rotation():
    assert rolling_torque(0.0, 0.0, 0.0, 0.05, 2e-3, 3.0, NO_CAP, DT) == (0.0, 0.0, 0.0)
    assert rolling_torque(0.0, 0.0, 0.0, 0.05, 2e-3, 3.0, 1e9, DT) == (0.0, 0.0, 0.0)


def test_capped_at_half_the_torque_that_stops_the_rotation_within_the_step():
    """|M| = min(mu_r R |F_n|, |omega| / (2 k dt)): one step of the capped torque on a
    body of inverse moment k halves omega, never turns it past zero; a fast rotation
    gets Eq. 18's full torque."""
    mu_r, radius, f_n, k = 0.05, 2e-3, 3.0, 2.5e9
    seed_torque = mu_r * radius * f_n
    threshold = 2.0 * seed_torque * k * DT  # |omega| below which the cap acts (0.15 rad/s)
    rng = np.random.default_rng(3)
    for scale in (1e-3, 0.5, 0.999, 1.001, 10.0):
        direction = rng.normal(size=3)
        w = scale * threshold * direction / np.linalg.norm(direction)
        m = np.array(rolling_torque(w[0], w[1], w[2], mu_r, radius, f_n, k, DT))
        expected = min(seed_torque, np.linalg.norm(w) / (2.0 * k * DT))
        assert np.isclose(np.linalg.norm(m), expected, rtol=1e-14)
        assert np.isclose(m @ w, -np.linalg.norm(m) * np.linalg.norm(w), rtol=1e-13)
        after = w + k * m * DT  # the step's change of omega under this torque alone
        if scale < 1.0:
            np.testing.assert_allclose(after, 0.5 * w, rtol=1e-12)
        else:
            assert np.isclose(np.linalg.norm(after), np.linalg.norm(w) - 0.5 * threshold,
                              rtol=1e-9)
            assert after @ w > 0.0  # slowed, not reversed


def test_half_cap_map_is_contractive_and_the_whole_one_is_not():
    """The linear map of rolling_torque's docstring, [w', tau'] = [[1 - c, -c/2],
    [-c, -c/2]] [w, tau]: c = 1 (the whole stopping torque) has the eigenvalue -1 (a
    period-2 cycle that never decays), c = 1/2 (the cap) a spectral radius of 0.64."""
    def spectral_radius(c):
        return max(abs(np.linalg.eigvals(np.array([[1 - c, -c / 2], [-c, -c / 2]]))))

    assert np.isclose(spectral_radius(1.0), 1.0)
    assert np.isclose(spectral_radius(0.5), (0.25 + np.sqrt(1.0625)) / 2)
    assert spectral_radius(0.5) < 0.65
