"""The plain n1 = n2 scalar path of the narrow phase equals the general path, for
superquadrics and for poly-superquadrics (each octant's semi-axes)."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact import narrow
from pardem.shapes.quaternion import quat_to_matrix


def random_rotation(rng):
    q = rng.normal(size=4)
    rot = np.zeros((3, 3))
    quat_to_matrix(q / np.linalg.norm(q), rot)
    return rot


def plain(rng, n, bed, poly=False):
    """n1 = n2 = n; poly: each negative semi-axis 0.5 - 1 times the positive one."""
    a = rng.uniform(0.5, 1.5)
    axes = (a, a, 1.5 * a) if bed else tuple(a * rng.uniform(1.0, 3.0, 3))
    minus = np.array(axes) * (rng.uniform(0.5, 1.0, 3) if poly else 1.0)
    return np.array([axes[0], minus[0], axes[1], minus[1], axes[2], minus[2], n, n])


def mean_radius(p):
    """The cube root of the mean octant's semi-axes product (the equal-volume radius of
    a plain superquadric's box proportions; any positive scale serves the solve)."""
    return np.cbrt(np.prod((p[0:6:2] + p[1:6:2]) / 2))


def solve(plain_path, p_i, o_i, R_i, p_j, o_j, R_j, X, lam, warm):
    work, system, morph = narrow.make_workspace()
    normal = np.zeros(3)
    point = np.zeros(3)
    r_i = mean_radius(p_i)
    r_j = mean_radius(p_j)
    X = X.copy()
    overlap, status, iterations, lam = narrow.solve_element_pair_on(
        plain_path, p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam, warm, narrow.DEFAULT_TOLERANCE,
        narrow.DEFAULT_MAX_ITERATIONS, narrow.DEFAULT_MORPH_STEPS, narrow.DEFAULT_DISTANCE_MIN_BLOCKINESS,
        normal, point, work, system, morph)
    return overlap, status, iterations, lam, X, normal, point


def check_equal(fast, general):
    assert fast[1] == general[1]
    assert abs(fast[0] - general[0]) <= 1e-9 * abs(general[0])
    np.testing.assert_allclose(fast[5], general[5], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast[6], general[6], rtol=0, atol=1e-9)


@pytest.mark.parametrize("poly", [False, True], ids=["superquadric", "poly"])
@pytest.mark.parametrize("n", [2.0, 3.5, 4.0, 6.0, 8.0, "mixed"])
def test_plain_path_equals_general_path_cold_and_warm(n, poly):
    rng = np.random.default_rng(7)
    for k in range(150):
        n_i, n_j = rng.choice([2.0, 3.5, 4.0, 6.0, 8.0], 2) if n == "mixed" else (n, n)
        bed = k % 2 == 0
        p_i, p_j = plain(rng, n_i, bed, poly), plain(rng, n_j, bed, poly)
        if n_i == 2.0 and n_j == 2.0 and bed and not poly:
            p_j[4] = p_j[5] = p_j[0]  # one sphere is enough to leave the analytic path
        assert narrow.is_plain_separable(p_i) and narrow.is_plain_separable(p_j)
        R_i, R_j = random_rotation(rng), random_rotation(rng)
        o_i = rng.normal(size=3)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        reach = p_i[:6].max() + p_j[:6].max()
        o_j = o_i + rng.uniform(0.4, 1.1) * reach * direction
        cold = [solve(path, p_i, o_i, R_i, p_j, o_j, R_j, np.zeros(3), 1.0, False) for path in (True, False)]
        check_equal(*cold)
        if k % 10 == 0:  # PLAIN_ONLY (a table of plain elements) is the plain path exactly
            only = solve(narrow.PLAIN_ONLY, p_i, o_i, R_i, p_j, o_j, R_j, np.zeros(3), 1.0, False)
            for a, b in zip(only, cold[0]):
                np.testing.assert_array_equal(a, b)
        # warm: both paths from the same previous solution after a DEM-step-like motion
        moved = o_j + 1e-4 * reach * rng.normal(size=3)
        warm = [solve(path, p_i, o_i, R_i, p_j, moved, R_j, cold[1][4], cold[1][3], True) for path in (True, False)]
        check_equal(*warm)
        assert warm[0][2] == warm[1][2]


def test_selection_needs_equal_exponents():
    p = np.array([1.0, 1.0, 0.8, 0.8, 1.5, 1.5, 4.0, 4.0])
    assert narrow.is_plain_separable(p)
    for k, value in ((1, 1.1), (3, 0.7), (5, 1.4)):  # poly-superquadric octants
        q = p.copy()
        q[k] = value
        assert narrow.is_plain_separable(q)
    for k, value in ((6, 3.5), (7, 3.5)):  # n1 != n2: the nested function
        q = p.copy()
        q[k] = value
        assert not narrow.is_plain_separable(q)


def test_solver_paths_is_plain_only_for_a_table_of_plain_elements():
    p = np.array([[1.0, 1.0, 0.8, 0.8, 1.5, 1.5, 4.0, 4.0], [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]])
    assert narrow.solver_paths(p) is narrow.PLAIN_ONLY
    poly = p.copy()
    poly[1, 3] = 1.5  # r_y- != r_y+: a poly-superquadric, plain too
    assert narrow.solver_paths(poly) is narrow.PLAIN_ONLY
    nested = p.copy()
    nested[0, 7] = 3.0  # n1 != n2
    assert narrow.solver_paths(nested) is narrow.SOME_GENERAL
