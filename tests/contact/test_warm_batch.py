"""Warm solves in SIMD batches (contact.warm_batch): the scalar solve's results bit for
bit, a fallback for every lane the batch cannot finish, and a vectorised loop."""
import re

import numpy as np
import pytest
from numba import njit

from pardem.contact import narrow
from pardem.contact import warm_batch as wb
from pardem.forces.batch import BATCH, QUEUE_ROWS
from pardem.shapes.quaternion import quat_to_matrix

OUTPUTS = ("overlap", "normal", "point", "midway", "lambda", "iterations")


def plain(semi_axes, n, minus=None):
    """n1 = n2 = n; minus: the negative semi-axes of a poly-superquadric."""
    a, b, c = semi_axes
    am, bm, cm = semi_axes if minus is None else minus
    return np.array([a, am, b, bm, c, cm, n, n], dtype=float)


def mean_radius(p):
    """The cube root of the mean octant's semi-axes product (a plain superquadric's
    equal-volume proportions; any positive scale serves the solve)."""
    return np.prod((p[0:6:2] + p[1:6:2]) / 2) ** (1 / 3)


def random_rotation(rng):
    q = rng.normal(size=4)
    rot = np.zeros((3, 3))
    quat_to_matrix(q / np.linalg.norm(q), rot)
    return rot


def warm_pairs(rng, count, n, motion, overlaps, poly=False):
    """Pairs of random plain elements (aspect ratios up to 3; poly: each negative
    semi-axis 0.5 - 1 times the positive one) in random poses, placed
    along their contact normal so that the overlap is uniform in `overlaps` (fractions
    of the smaller equal-volume radius; negative: apart), each solved cold, then moved
    by `motion` (of that radius) and turned by as much: the warm solve of the next step.
    Returns the solve_element_pair arguments per pair."""
    work, system, morph = narrow.make_workspace()
    pairs = []
    while len(pairs) < count:
        plus_i, plus_j = rng.uniform(0.5, 1.5, 3), rng.uniform(0.5, 1.5, 3)
        shrink_i, shrink_j = (rng.uniform(0.5, 1.0, (2, 3)) if poly else np.ones((2, 3)))
        p_i = plain(plus_i, n, plus_i * shrink_i)
        p_j = plain(plus_j, n, plus_j * shrink_j)
        r_i, r_j = mean_radius(p_i), mean_radius(p_j)
        scale = min(r_i, r_j)
        R_i, R_j = random_rotation(rng), random_rotation(rng)
        o_i = rng.normal(size=3)
        direction = rng.normal(size=3)
        o_j = o_i + direction / np.linalg.norm(direction) * (r_i + r_j) * 0.9
        target = rng.uniform(*overlaps) * scale
        X, normal, point = np.zeros(3), np.zeros(3), np.zeros(3)
        for _ in range(3):  # move j along the normal until the overlap is the target's
            overlap, status, _, lam = narrow.solve_element_pair_on(
                True, p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, 1.0, False, 1e-12, 40, 2,
                2.0, normal, point, work, system, morph)
            o_j = o_j + (overlap - target) * normal
        overlap, status, _, lam = narrow.solve_element_pair_on(
            True, p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, 1.0, False, 1e-10, 20, 2, 2.0,
            normal, point, work, system, morph)
        if status != narrow.STATUS_CONVERGED:
            continue
        o_j = o_j + motion * scale * rng.normal(size=3)
        angle = motion * rng.normal(size=3)
        turn = np.eye(3) + np.array([[0, -angle[2], angle[1]], [angle[2], 0, -angle[0]],
                                     [-angle[1], angle[0], 0]])
        q, r = np.linalg.qr(turn @ R_j)
        R_j = q * np.sign(np.diag(r))  # the nearest rotation's columns, det +1
        pairs.append((p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam))
    return pairs


def scalar_solves(pairs, tolerance):
    work, system, morph = narrow.make_workspace()
    results = []
    for p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam in pairs:
        midway, normal, point = X.copy(), np.zeros(3), np.zeros(3)
        overlap, status, iterations, new_lam = narrow.solve_element_pair(
            p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, midway, lam, True, tolerance, 20, 2,
            2.0, normal, point, work, system, morph, narrow.PLAIN_ONLY)
        results.append((status, dict(zip(OUTPUTS, (overlap, normal, point, midway, new_lam,
                                                  float(iterations))))))
    return results


def batch_solves(pairs, tolerance):
    batch = np.zeros(wb.WB_ROWS * wb.WARM_BATCH)
    results = []
    for start in range(0, len(pairs), wb.WARM_BATCH):
        chunk = pairs[start:start + wb.WARM_BATCH]
        for column, (p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam) in enumerate(chunk):
            wb.queue_warm_pair(batch, column, o_i, R_i, o_j, R_j, X, lam, p_i, p_j,
                               min(r_i, r_j))
        wb.solve_warm_batch(batch, len(chunk), tolerance, 20)
        rows = batch.reshape(wb.WB_ROWS, wb.WARM_BATCH).copy()  # the next chunk reuses it
        for c in range(len(chunk)):
            results.append((rows[wb.WB_OK, c] != 0.0, dict(zip(OUTPUTS, (
                rows[wb.WB_OVERLAP, c], rows[wb.WB_NORMAL:wb.WB_NORMAL + 3, c],
                rows[wb.WB_POINT:wb.WB_POINT + 3, c], rows[wb.WB_MIDWAY:wb.WB_MIDWAY + 3, c],
                rows[wb.WB_NEW_LAM, c], rows[wb.WB_ITERATIONS, c])))))
    return results


@pytest.mark.parametrize("poly", [False, True], ids=["superquadric", "poly"])
@pytest.mark.parametrize("n", [4.0, 2.0])
def test_a_lane_is_the_scalar_solve_bit_for_bit(n, poly):
    """Every lane the batch finishes equals solve_element_pair's result in every bit:
    overlap, normal, contact point, midway point, multiplier and iteration count. The
    small motions and overlaps of a bed (up to 1e-4 of the size: two Newton steps) are
    nearly all finished in the batch; larger motions and deep overlaps leave lanes to
    the scalar fallback. Touching and separated pairs are both covered, for
    superquadrics and for poly-superquadrics (a lane picks the octants' semi-axes)."""
    rng = np.random.default_rng(int(n) + (10 if poly else 0))
    tolerance = 1e-10
    bed = (-0.02, 0.02)
    # deep overlaps (0.1 - 0.3 of the radius, rare in a bed) leave more lanes to the
    # fallback: finished 92 - 94 % of n = 4 superquadric pairs, 83 - 91 % of poly ones
    # (four seeds)
    deep = 0.75 if poly else 0.9
    for motion, overlaps, least_finished in ((1e-9, bed, 0.95), (1e-7, bed, 0.95),
                                             (1e-4, bed, 0.9), (1e-2, bed, 0.0),
                                             (1e-9, (0.1, 0.3), deep)):
        pairs = warm_pairs(rng, 96, n, motion, overlaps, poly)
        scalar = scalar_solves(pairs, tolerance)
        batched = batch_solves(pairs, tolerance)
        finished = [ok for ok, _ in batched]
        assert np.mean(finished) >= least_finished, motion
        for (ok, lane), (status, reference) in zip(batched, scalar):
            if not ok:
                continue
            assert status == narrow.STATUS_CONVERGED
            for name in OUTPUTS:
                assert np.array_equal(np.float64(lane[name]).view(np.int64),
                                      np.float64(reference[name]).view(np.int64)), name
        touching = np.array([lane["overlap"] > 0.0 for ok, lane in batched if ok])
        if overlaps == bed and least_finished > 0.0:
            assert touching.any() and (~touching).any()
        if motion == 1e-2:
            assert not all(finished)  # the fallback is exercised


def test_only_the_pairs_the_lane_covers_are_batchable():
    grain = plain((1.0, 1.0, 1.5), 4.0)
    ellipsoid = plain((1.0, 0.8, 1.5), 2.0)
    sphere = plain((1.0, 1.0, 1.0), 2.0)
    assert wb.batchable(grain, grain, 2.0)
    assert wb.batchable(ellipsoid, ellipsoid, 2.0)
    assert wb.batchable(sphere, ellipsoid, 2.0)
    assert not wb.batchable(sphere, sphere, 2.0)  # the closed form
    assert not wb.batchable(grain, ellipsoid, 2.0)  # the exponent is not both n
    assert not wb.batchable(plain((1.0, 1.0, 1.5), 3.5), plain((1.0, 1.0, 1.5), 3.5), 2.0)
    assert not wb.batchable(plain((1.0, 1.0, 1.5), 8.0), plain((1.0, 1.0, 1.5), 8.0), 2.0)
    assert not wb.batchable(grain, grain, 5.0)  # raw F (m = 1)
    poly = grain.copy()
    poly[1] = 0.7  # r+ != r-: a poly-superquadric, its octants picked by the lane
    assert wb.batchable(poly, grain, 2.0) and wb.batchable(grain, poly, 2.0)
    egg = plain((1.0, 1.0, 1.6), 2.0, (1.0, 1.0, 1.0))  # a poly-superquadric of n = 2,
    assert wb.batchable(egg, sphere, 2.0)               # not a sphere
    assert not wb.batchable(plain((1.0, 1.0, 1.5), 3.5, (0.8, 1.0, 1.0)), grain, 2.0)
    nested = grain.copy()
    nested[7] = 3.0  # n1 != n2
    assert not wb.batchable(nested, grain, 2.0)


def test_the_warm_batch_is_a_simd_loop():
    """The point of the batch: LLVM vectorises the lane loop, square roots included
    (the control of the same check is in tests/forces/test_batch.py)."""
    options = {k: v for k, v in wb.solve_warm_batch.targetoptions.items()
               if k not in ("nopython", "cache")}
    fresh = njit(**options)(wb.solve_warm_batch.py_func)
    fresh(np.ones(wb.WB_ROWS * wb.WARM_BATCH), wb.WARM_BATCH, 1e-10, 20)
    assert re.search(r"llvm\.sqrt\.v\d+f64", fresh.inspect_llvm(fresh.signatures[0]))


def test_both_batches_fit_the_first_level_cache():
    assert (wb.WB_ROWS * wb.WARM_BATCH + QUEUE_ROWS * BATCH) * 8 <= 32 * 1024
    assert wb.WARM_BATCH >= 8  # several SIMD widths per batch
