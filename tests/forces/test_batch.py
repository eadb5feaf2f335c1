"""forces.batch: the contact laws of a queue of contacts in one vectorised loop, bit for
bit the one-contact kernels' (forces.pair)."""
import re

import numpy as np
import pytest
from numba import njit

from pardem.forces import batch
from pardem.forces.batch import (BATCH, Q_FN, Q_FN_ELASTIC, Q_FX, Q_FY, Q_FZ, Q_HX, Q_HY,
                                 Q_HZ, QUEUE_ROWS, evaluate_queue, queue_contact)
from pardem.forces.pair import (effective_parameters, interaction_parameters,
                                pair_force_friction, pair_force_normal)


def _contacts(count, seed):
    """Random contacts: touching, with a stored spring of any length and tilt (some
    sliding, some new, some parallel to the normal), approaching and separating."""
    rng = np.random.default_rng(seed)
    contacts = []
    for c in range(count):
        normal = rng.normal(size=3)
        normal /= np.linalg.norm(normal)
        x_i = rng.normal(scale=1e-3, size=3)
        x_j = x_i + 5e-3 * normal
        point = x_i + 2.5e-3 * normal + rng.normal(scale=1e-5, size=3)
        history = rng.normal(scale=10.0 ** rng.uniform(-9, -5), size=3)
        if c % 7 == 0:
            history[:] = 0.0  # a new contact
        elif c % 11 == 0:
            history = 3e-7 * normal  # no tangent direction
        contacts.append(dict(
            overlap=10.0 ** rng.uniform(-8, -4.5), normal=normal, point=point, x_i=x_i,
            v_i=rng.normal(scale=0.1, size=3), w_i=rng.normal(scale=10.0, size=3), x_j=x_j,
            v_j=rng.normal(scale=0.1, size=3), w_j=rng.normal(scale=10.0, size=3),
            effective=effective_parameters(1e8, 0.25, rng.uniform(1e-3, 4e-3),
                                           rng.uniform(1e-5, 1e-4), 1e8, 0.25,
                                           rng.uniform(1e-3, 4e-3), rng.uniform(1e-5, 1e-4)),
            interaction=interaction_parameters(rng.uniform(0.0, 0.5), rng.uniform(0.0, 0.5),
                                               rng.uniform(0.1, 0.6), 0.0, 1e8, 0.25,
                                               1e8, 0.25),
            history=history))
    return contacts


@pytest.mark.parametrize("with_tangential, one_at_a_time",
                         [(True, pair_force_friction), (False, pair_force_normal)])
def test_a_batch_is_the_one_contact_kernel_bit_for_bit(with_tangential, one_at_a_time):
    contacts = _contacts(BATCH, seed=1)
    queue = np.zeros(QUEUE_ROWS * BATCH)
    for column, c in enumerate(contacts):
        queue_contact(queue, column, c["overlap"], c["normal"], c["point"], c["x_i"], c["v_i"],
                      c["w_i"], c["x_j"], c["v_j"], c["w_j"], *c["effective"],
                      c["interaction"], c["history"])
    n = BATCH - 3  # a batch need not be full
    evaluate_queue(queue, n, 1e-5, True, with_tangential)
    force_i, torque_i, torque_j = np.zeros(3), np.zeros(3), np.zeros(3)
    for column, c in enumerate(contacts[:n]):
        history = c["history"].copy()
        f_n = one_at_a_time(c["overlap"], c["normal"], c["point"], c["x_i"], c["v_i"],
                            c["w_i"], c["x_j"], c["v_j"], c["w_j"], c["effective"],
                            c["interaction"], history, 1e-5, True, force_i, torque_i,
                            torque_j)
        assert queue[Q_FN * BATCH + column] == f_n
        assert queue[Q_FN_ELASTIC * BATCH + column] > 0.0
        np.testing.assert_array_equal(
            [queue[row * BATCH + column] for row in (Q_FX, Q_FY, Q_FZ)], -force_i)
        np.testing.assert_array_equal(
            [queue[row * BATCH + column] for row in (Q_HX, Q_HY, Q_HZ)], history)
    # the columns past n are untouched
    assert queue[Q_FN * BATCH + n] == 0.0


def test_the_batched_laws_are_a_simd_loop():
    """The point of the queue's layout (one row per quantity, BATCH a constant stride,
    so LLVM sees that the rows never overlap): the loop is vectorised, square roots
    included. The control proves the check can fail: a loop whose every turn waits on
    the one before stays scalar."""
    options = {k: v for k, v in evaluate_queue.targetoptions.items() if k != "nopython"}
    queue = np.random.default_rng(2).uniform(1e-6, 1e-3, QUEUE_ROWS * BATCH)
    fresh = njit(**options)(evaluate_queue.py_func)
    fresh(queue, BATCH, 1e-5, True, True)
    assert re.search(r"llvm\.sqrt\.v\d+f64", fresh.inspect_llvm(fresh.signatures[0]))

    @njit(**options)
    def chained(queue, n):
        for c in range(1, n):
            queue[c] = np.sqrt(queue[c - 1] + queue[c])

    chained(queue, BATCH)
    assert not re.search(r"llvm\.sqrt\.v\d+f64", chained.inspect_llvm(chained.signatures[0]))


def test_batch_fits_the_first_level_cache():
    assert QUEUE_ROWS * BATCH * 8 <= 32 * 1024
    assert batch.BATCH >= 8  # several SIMD widths per batch
