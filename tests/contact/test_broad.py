"""Broad phase against brute force: body pairs, element pairs, keys, Verlet criterion."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact.broad import (
    ELEMENT_BITS,
    PAIRS_PER_BODY_GUESS,
    element_pair_keys,
    expand_element_pairs,
    find_body_pairs,
    needs_rebuild,
)


def random_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rotate(q, v):
    """Rotate rows of v by the unit quaternions q (numpy, for reference only)."""
    w = q[:, :1]
    u = q[:, 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def brute_force_pairs(position, radius, gid, n_owned, skin):
    n = position.shape[0]
    found = set()
    for i in range(n):
        for j in range(i + 1, n):
            if i >= n_owned and j >= n_owned:
                continue
            if np.linalg.norm(position[i] - position[j]) <= radius[i] + radius[j] + skin:
                found.add((min(gid[i], gid[j]), max(gid[i], gid[j])))
    return found


def random_bodies(rng, n, box=10.0):
    position = rng.uniform(0.0, box, size=(n, 3))
    radius = rng.uniform(0.1, 0.6, size=n)
    gid = rng.permutation(np.arange(1000, 1000 + 3 * n))[:n].astype(np.int64)
    return position, radius, gid


@pytest.mark.parametrize("seed, box", [(0, 10.0), (1, 10.0), (2, 10.0), (3, 2.5)])
def test_body_pairs_equal_brute_force(seed, box):
    """box 2.5: about 40 pairs per body, beyond PAIRS_PER_BODY_GUESS (the second sweep)."""
    rng = np.random.default_rng(seed)
    n = 400
    position, radius, gid = random_bodies(rng, n, box)
    n_owned = 250
    skin = 0.15
    pairs = find_body_pairs(position, radius, gid, n_owned, skin)
    as_ids = {(gid[a], gid[b]) for a, b in pairs}
    assert len(as_ids) == len(pairs)  # each pair once
    assert (len(pairs) > PAIRS_PER_BODY_GUESS * n) == (box < 5.0)
    assert as_ids == brute_force_pairs(position, radius, gid, n_owned, skin)
    assert np.all(gid[pairs[:, 0]] < gid[pairs[:, 1]])  # canonical order
    assert not np.any((pairs[:, 0] >= n_owned) & (pairs[:, 1] >= n_owned))  # no ghost-ghost
    id_pairs = np.column_stack([gid[pairs[:, 0]], gid[pairs[:, 1]]])
    order = np.lexsort((id_pairs[:, 1], id_pairs[:, 0]))
    assert np.array_equal(order, np.arange(len(pairs)))  # sorted by (id_lo, id_hi)


def test_far_outlier_keeps_grid_small_and_exact():
    # One ghost far away would make a dense grid huge; the enlarged cells stay exact.
    rng = np.random.default_rng(5)
    position, radius, gid = random_bodies(rng, 300, box=6.0)
    position[-1] = [1e6, -1e6, 3e5]
    pairs = find_body_pairs(position, radius, gid, 200, 0.1)
    assert {(gid[a], gid[b]) for a, b in pairs} == brute_force_pairs(position, radius, gid, 200, 0.1)


@pytest.mark.parametrize("far", [1e18, 1e200])
def test_bodies_flung_beyond_any_grid_keep_the_list_exact(far):
    """Outliers so far (a body at 1e20 m/s) that the product of the grid's dimensions
    would overflow an int64: the grid is sized in float64 and stays exact."""
    rng = np.random.default_rng(6)
    position, radius, gid = random_bodies(rng, 200, box=4.0)
    position[0] = [-far, 0.0, 0.0]
    position[1] = [far, far, -far]
    pairs = find_body_pairs(position, radius, gid, 200, 0.1)
    with np.errstate(over="ignore"):  # the reference's distances to them are inf
        expected = brute_force_pairs(position, radius, gid, 200, 0.1)
    assert {(gid[a], gid[b]) for a, b in pairs} == expected


def test_pair_list_invariant_under_row_permutation():
    rng = np.random.default_rng(3)
    n = 500
    position, radius, gid = random_bodies(rng, n)
    n_owned = 300
    pairs = find_body_pairs(position, radius, gid, n_owned, 0.2)
    # Shuffle owned rows among themselves and ghost rows among themselves.
    perm = np.concatenate([rng.permutation(n_owned), n_owned + rng.permutation(n - n_owned)])
    pairs_p = find_body_pairs(position[perm], radius[perm], gid[perm], n_owned, 0.2)
    ids = np.column_stack([gid[pairs[:, 0]], gid[pairs[:, 1]]])
    ids_p = np.column_stack([gid[perm][pairs_p[:, 0]], gid[perm][pairs_p[:, 1]]])
    assert np.array_equal(ids, ids_p)  # same list, same order


def test_tiny_inputs():
    assert find_body_pairs(np.zeros((1, 3)), np.ones(1), np.array([7]), 1, 0.1).shape == (0, 2)
    two = find_body_pairs(np.array([[0.0, 0, 0], [2.05, 0, 0]]), np.ones(2), np.array([9, 4]), 1, 0.1)
    assert two.tolist() == [[1, 0]]  # id 4 (row 1) first
    apart = find_body_pairs(np.array([[0.0, 0, 0], [2.11, 0, 0]]), np.ones(2), np.array([9, 4]), 2, 0.1)
    assert apart.shape == (0, 2)


def test_needs_rebuild_translation_threshold():
    position = np.zeros((4, 3))
    moved = position.copy()
    moved[2, 1] = 0.049
    assert not needs_rebuild(moved, position, 0.1)
    moved[2, 1] = 0.051
    assert needs_rebuild(moved, position, 0.1)


def test_needs_rebuild_rotation_term():
    position = np.zeros((2, 3))
    q0 = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])
    reach = np.array([2.0, 2.0])
    skin = 0.1
    # An element at distance 2 swings by the chord 2 * 2 sin(theta/2); threshold 0.05.
    theta_ok = 2.0 * np.arcsin(0.049 / 4.0)
    theta_bad = 2.0 * np.arcsin(0.051 / 4.0)
    for theta, expected in ((theta_ok, False), (theta_bad, True)):
        q = q0.copy()
        q[1] = [np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)]
        assert needs_rebuild(position, position, skin, q, q0, reach) is expected
        # The sign of a quaternion does not change the rotation.
        assert needs_rebuild(position, position, skin, -q, q0, reach) is expected
    # Without the rotation term a pure rotation never triggers.
    assert not needs_rebuild(position, position, skin)


def multi_element_table(rng, n_shapes=3):
    """Shape-table arrays (per docs/internals.md) of shapes with 1..4 offset elements."""
    counts = rng.integers(1, 5, size=n_shapes)
    counts[0] = 1
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    n_elem = int(start[-1])
    offset = rng.uniform(-0.4, 0.4, size=(n_elem, 3))
    offset[start[:-1][counts == 1]] = 0.0
    elem_radius = rng.uniform(0.1, 0.3, size=n_elem)
    shape_radius = np.array([
        np.max(np.linalg.norm(offset[start[s]:start[s + 1]], axis=1) + elem_radius[start[s]:start[s + 1]])
        for s in range(n_shapes)])
    return start, offset, elem_radius, shape_radius


@pytest.mark.parametrize("prune", [False, True])
def test_element_pairs_and_keys(prune):
    rng = np.random.default_rng(11)
    start, offset, elem_radius, shape_radius = multi_element_table(rng)
    n = 300
    position = rng.uniform(0.0, 5.0, size=(n, 3))
    quaternion = random_quaternions(rng, n)
    shape = rng.integers(0, len(shape_radius), size=n).astype(np.int64)
    gid = rng.permutation(n).astype(np.int64) * 3 + 1
    skin = 0.1
    n_owned = 200
    body_pairs = find_body_pairs(position, shape_radius[shape], gid, n_owned, skin)
    pairs = expand_element_pairs(body_pairs, position, quaternion, shape, start, offset,
                                 elem_radius, skin, prune=prune)
    expected = set()
    for i, j in body_pairs:
        for a in range(start[shape[i]], start[shape[i] + 1]):
            for b in range(start[shape[j]], start[shape[j] + 1]):
                ci = position[i] + rotate(quaternion[i:i + 1], offset[a:a + 1])[0]
                cj = position[j] + rotate(quaternion[j:j + 1], offset[b:b + 1])[0]
                if not prune or np.linalg.norm(ci - cj) <= elem_radius[a] + elem_radius[b] + skin:
                    expected.add((i, a, j, b))
    assert {tuple(p) for p in pairs} == expected
    assert len(pairs) == len(expected)
    keys = element_pair_keys(pairs, gid, shape, start)
    # Keys decode to (id, local element) and come sorted, so history merges need no sort.
    assert np.array_equal(keys[:, 0] >> ELEMENT_BITS, gid[pairs[:, 0]])
    assert np.array_equal(keys[:, 1] & ((1 << ELEMENT_BITS) - 1), pairs[:, 3] - start[shape[pairs[:, 2]]])
    order = np.lexsort((keys[:, 1], keys[:, 0]))
    assert np.array_equal(order, np.arange(len(keys)))
    assert len(np.unique(keys, axis=0)) == len(keys)


def test_pruned_list_stays_valid_until_rebuild():
    # After any motion that needs_rebuild (with rotation) accepts, every element pair
    # whose spheres now touch is still in the list built before the motion.
    rng = np.random.default_rng(21)
    start, offset, elem_radius, shape_radius = multi_element_table(rng)
    n = 250
    position = rng.uniform(0.0, 4.0, size=(n, 3))
    quaternion = random_quaternions(rng, n)
    shape = rng.integers(0, len(shape_radius), size=n).astype(np.int64)
    gid = np.arange(n, dtype=np.int64)
    skin = 0.2
    reach = np.array([np.max(np.linalg.norm(offset[start[s]:start[s + 1]], axis=1))
                      for s in shape])
    body_pairs = find_body_pairs(position, shape_radius[shape], gid, n, skin)
    built = {tuple(p) for p in expand_element_pairs(body_pairs, position, quaternion, shape, start,
                                                    offset, elem_radius, skin, prune=True)}
    accepted = 0
    for trial in range(20):
        scale = rng.uniform(0.002, 0.03)  # some trials stay below the threshold, some not
        step = rng.normal(size=(n, 3)) * scale
        spin = np.column_stack([np.ones(n), rng.normal(size=(n, 3)) * scale])
        spin /= np.linalg.norm(spin, axis=1, keepdims=True)
        q_new = spin.copy()
        # q_new = spin * quaternion (Hamilton product), a small extra rotation.
        w1, v1 = spin[:, :1], spin[:, 1:]
        w2, v2 = quaternion[:, :1], quaternion[:, 1:]
        q_new[:, :1] = w1 * w2 - np.sum(v1 * v2, axis=1, keepdims=True)
        q_new[:, 1:] = w1 * v2 + w2 * v1 + np.cross(v1, v2)
        moved = position + step
        if needs_rebuild(moved, position, skin, q_new, quaternion, reach):
            continue
        accepted += 1
        now_touching = expand_element_pairs(body_pairs, moved, q_new, shape, start, offset,
                                            elem_radius, 0.0, prune=True)
        assert {tuple(p) for p in now_touching} <= built
        # Body pairs too: the full search with zero skin finds nothing new.
        fresh = find_body_pairs(moved, shape_radius[shape], gid, n, 0.0)
        assert {tuple(p) for p in fresh} <= {tuple(p) for p in body_pairs}
    assert 3 < accepted < 20
