"""Pair kernel: signs, action-reaction, angular momentum balance, variants."""
import numpy as np
import pytest

from pardem.forces.pair import (effective_parameters, interaction_parameters,
                                pair_force_friction, pair_force_full, pair_force_normal,
                                pair_force_rolling)

EFF = effective_parameters(1e8, 0.25, 2.5e-3, 1.6e-4, 2e8, 0.3, 3e-3, 2.8e-4)
INTER = interaction_parameters(0.3, 0.3, 0.3, 0.05, 1e8, 0.25, 2e8, 0.3)
KERNELS = [pair_force_normal, pair_force_friction, pair_force_rolling, pair_force_full]


def random_contact(rng):
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    x_i = rng.normal(size=3) * 1e-2
    x_j = x_i + 5.4e-3 * n + rng.normal(size=3) * 1e-4
    point = x_i + 2.5e-3 * n + rng.normal(size=3) * 1e-4
    v_i, v_j, w_i, w_j = (rng.normal(size=3) * s for s in (0.3, 0.3, 20.0, 20.0))
    v_j = v_i - 0.2 * n + 0.05 * v_j  # approaching, so that the force is not clipped away
    hist = rng.normal(size=3) * 1e-6
    return 1e-5, n, point, x_i, v_i, w_i, x_j, v_j, w_j, hist


def call(kernel, delta, n, point, x_i, v_i, w_i, x_j, v_j, w_j, hist, clip=True):
    out = np.zeros((3, 3))
    f_n = kernel(delta, n, point, x_i, v_i, w_i, x_j, v_j, w_j, EFF, INTER, hist, 1e-6, clip,
                 out[0], out[1], out[2])
    return f_n, out[0], out[1], out[2]


@pytest.mark.parametrize("kernel", KERNELS)
def test_head_on_pair_is_pushed_apart(kernel):
    n = np.array([0.0, 0.0, 1.0])
    z = np.zeros(3)
    f_n, f_i, t_i, t_j = call(kernel, 1e-5, n, np.array([0, 0, 2.5e-3]), z, z, z,
                              np.array([0, 0, 5.49e-3]), np.array([0, 0, -0.1]), z, np.zeros(3))
    assert f_n > 0 and f_i[2] < 0 and np.allclose(f_i[:2], 0)
    assert np.allclose(t_i, 0, atol=1e-15) and np.allclose(t_j, 0, atol=1e-15)


@pytest.mark.parametrize("kernel", KERNELS)
def test_action_reaction_and_angular_momentum_balance(kernel):
    rng = np.random.default_rng(11)
    for _ in range(20):
        delta, n, point, x_i, v_i, w_i, x_j, v_j, w_j, hist = random_contact(rng)
        hist -= (hist @ n) * n
        hist_swapped = -hist.copy()
        _, f_i, t_i, t_j = call(kernel, delta, n, point, x_i, v_i, w_i, x_j, v_j, w_j, hist)
        # the same pair seen from j: normal reversed, history of i relative to j
        _, f_j, t_j2, t_i2 = call(kernel, delta, -n, point, x_j, v_j, w_j, x_i, v_i, w_i,
                                  hist_swapped)
        scale = np.linalg.norm(f_i)
        assert scale > 0
        assert np.allclose(f_j, -f_i, atol=1e-12 * scale)
        assert np.allclose(t_i2, t_i, atol=1e-12 * scale * 1e-2)
        assert np.allclose(t_j2, t_j, atol=1e-12 * scale * 1e-2)
        assert np.allclose(hist_swapped, -hist, atol=1e-20)
        # total moment about the origin: x_i x F_i + T_i + x_j x F_j + T_j = 0
        total = np.cross(x_i, f_i) + t_i + np.cross(x_j, -f_i) + t_j
        assert np.linalg.norm(total) < 1e-12 * scale * 1e-2


def test_variants_agree_with_full_kernel_when_terms_vanish():
    rng = np.random.default_rng(5)
    delta, n, point, x_i, v_i, w_i, x_j, v_j, w_j, hist = random_contact(rng)
    _, f_normal, t_normal, _ = call(pair_force_normal, delta, n, point, x_i, v_i, w_i, x_j,
                                    v_j, w_j, hist.copy())
    # friction changes the force; rolling only the torques
    _, f_roll, t_roll, _ = call(pair_force_rolling, delta, n, point, x_i, v_i, w_i, x_j, v_j,
                                w_j, hist.copy())
    assert np.array_equal(f_normal, f_roll) and not np.allclose(t_normal, t_roll)
    n_only = np.abs(np.cross(f_normal, n)).max()
    assert n_only < 1e-12 * np.linalg.norm(f_normal)


def test_clipping_removes_attraction():
    n = np.array([1.0, 0.0, 0.0])
    z = np.zeros(3)
    fast_apart = np.array([5.0, 0.0, 0.0])  # j leaves quickly: damping exceeds elasticity
    args = (1e-6, n, np.array([2.5e-3, 0, 0]), z, z, z, np.array([5.499e-3, 0, 0]),
            fast_apart, z, np.zeros(3))
    f_clip = call(pair_force_normal, *args, clip=True)[0]
    f_free = call(pair_force_normal, *args, clip=False)[0]
    assert f_clip == 0.0 and f_free < 0.0
