"""Contact history: carry by key across rebuilds, fresh rows, the rows of some bodies, merging."""
from __future__ import annotations

import numpy as np

from pardem.contact.broad import ELEMENT_BITS, element_pair_keys, expand_element_pairs, find_body_pairs
from pardem.contact.history import AXIS, LAMBDA, N_FLOAT, N_INT, TOUCHING, ContactHistory
from pardem.contact.obb import NO_AXIS


def sorted_unique_keys(rng, n, id_range=50):
    ids = rng.integers(0, id_range, size=(n, 2))
    ids.sort(axis=1)
    elems = rng.integers(0, 4, size=(n, 2))
    keys = (ids << ELEMENT_BITS) | elems
    keys = np.unique(keys, axis=0)  # lexicographic sort, duplicates removed
    return keys[keys[:, 0] >> ELEMENT_BITS != keys[:, 1] >> ELEMENT_BITS]


def filled_history(rng, keys):
    history = ContactHistory.fresh(keys)
    history.floats[:] = rng.normal(size=history.floats.shape)
    history.ints[:] = rng.integers(-1, 15, size=history.ints.shape)
    return history


def as_dict(history):
    return {tuple(k): (f.tolist(), i.tolist()) for k, f, i in zip(history.keys, history.floats, history.ints)}


def test_carry_moves_rows_by_key_fresh_for_new_drops_old():
    rng = np.random.default_rng(0)
    old = filled_history(rng, sorted_unique_keys(rng, 600))
    survivors = old.keys[rng.random(len(old)) < 0.6]
    newcomers = sorted_unique_keys(rng, 300, id_range=80)
    new_keys = np.unique(np.concatenate([survivors, newcomers]), axis=0)
    carried = old.carry(new_keys)
    assert np.array_equal(carried.keys, new_keys)
    assert carried.floats.shape == (len(new_keys), N_FLOAT) and carried.ints.shape == (len(new_keys), N_INT)
    before = as_dict(old)
    n_carried = 0
    for key, floats, ints in zip(carried.keys, carried.floats, carried.ints):
        if tuple(key) in before:
            assert (floats.tolist(), ints.tolist()) == before[tuple(key)]  # bit-exact
            n_carried += 1
        else:
            assert not floats.any()
            assert ints[AXIS] == NO_AXIS and not np.delete(ints, AXIS).any()
    assert n_carried == len({tuple(k) for k in new_keys} & set(before))
    assert n_carried > 100 and len(new_keys) - n_carried > 50


def test_carry_edge_cases():
    rng = np.random.default_rng(1)
    keys = sorted_unique_keys(rng, 50)
    assert len(ContactHistory.empty().carry(keys)) == len(keys)
    assert len(filled_history(rng, keys).carry(np.empty((0, 2), dtype=np.int64))) == 0
    # A key beyond every old key must not read past the end.
    old = filled_history(rng, keys[:-1])
    carried = old.carry(keys)
    assert not carried.floats[-1].any()


def test_involving_then_unpack_roundtrip():
    """The rows of some bodies (by their first body) and the rows of the others, merged
    again, are the history."""
    rng = np.random.default_rng(2)
    history = filled_history(rng, sorted_unique_keys(rng, 500))
    leaving = np.array([3, 17, 29, 41])
    sent = history.involving(leaving, sides=1)
    assert np.all(np.isin(sent.keys[:, 0] >> ELEMENT_BITS, leaving))
    kept = history.involving(np.setdiff1d(history.body_ids(0), leaving), sides=1)
    assert len(sent) + len(kept) == len(history) and len(sent) > 0
    assert not np.any(np.isin(kept.keys[:, 0] >> ELEMENT_BITS, leaving))
    rebuilt = kept.unpack(sent)
    assert as_dict(rebuilt) == as_dict(history)
    assert np.array_equal(rebuilt.keys, history.keys)  # sorted again


def test_unpack_keeps_own_row_for_a_shared_key():
    rng = np.random.default_rng(3)
    mine = filled_history(rng, sorted_unique_keys(rng, 100))
    theirs = filled_history(rng, mine.keys[::3].copy())
    merged = mine.unpack(theirs)
    assert as_dict(merged) == as_dict(mine)


def _joined_and_sorted(mine, theirs):
    """unpack's rule by a stable sort of all rows: per key, the first row (mine first)."""
    keys = np.concatenate([mine.keys, theirs.keys])
    floats = np.concatenate([mine.floats, theirs.floats])
    ints = np.concatenate([mine.ints, theirs.ints])
    order = np.lexsort((np.arange(len(keys)), keys[:, 1], keys[:, 0]))
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(keys[order][1:] != keys[order][:-1], axis=1)
    return keys[order[first]], floats[order[first]], ints[order[first]]


def test_unpack_merges_rows_in_any_order_as_a_stable_sort_would():
    """Received rows sorted (a migration from one rank) or not (several ranks, a
    checkpoint), with keys this rank holds and keys received twice: one row per key,
    this rank's where it has one, else the first received."""
    rng = np.random.default_rng(5)
    for shuffle in (False, True):
        mine = filled_history(rng, sorted_unique_keys(rng, 400))
        extra = sorted_unique_keys(rng, 200, id_range=70)
        received_keys = np.concatenate([extra, mine.keys[::4], extra[::3]])
        if shuffle:
            received_keys = received_keys[rng.permutation(len(received_keys))]
        else:
            received_keys = np.unique(received_keys, axis=0)
        theirs = filled_history(rng, received_keys)
        merged = mine.unpack(theirs)
        keys, floats, ints = _joined_and_sorted(mine, theirs)
        np.testing.assert_array_equal(merged.keys, keys)
        np.testing.assert_array_equal(merged.floats, floats)
        np.testing.assert_array_equal(merged.ints, ints)
        assert len(np.unique(merged.keys, axis=0)) == len(merged)
    empty = ContactHistory.empty().unpack(ContactHistory.empty())
    assert len(empty) == 0


def test_history_follows_pairs_through_a_rebuild():
    # Build, tag each pair's row with its own key, move, rebuild, carry: every surviving
    # pair still finds its own tag; the new pairs are fresh.
    rng = np.random.default_rng(4)
    n = 300
    start = np.array([0, 1, 3], dtype=np.int64)  # a single and a two-element shape
    offset = np.array([[0.0, 0, 0], [0.15, 0, 0], [-0.15, 0, 0]])
    elem_radius = np.array([0.3, 0.18, 0.18])
    shape_radius = np.array([0.3, 0.33])
    position = rng.uniform(0.0, 4.0, size=(n, 3))
    quaternion = np.tile([1.0, 0, 0, 0], (n, 1))
    shape = rng.integers(0, 2, size=n).astype(np.int64)
    gid = rng.permutation(n).astype(np.int64)

    def keys_at(pos, rows):
        body_pairs = find_body_pairs(pos[rows], shape_radius[shape[rows]], gid[rows], n, 0.05)
        pairs = expand_element_pairs(body_pairs, pos[rows], quaternion, shape[rows], start, offset,
                                     elem_radius, 0.05)
        return element_pair_keys(pairs, gid[rows], shape[rows], start)

    keys = keys_at(position, np.arange(n))
    history = ContactHistory.fresh(keys)
    history.floats[:, LAMBDA] = keys[:, 0] * 1.0e-3 + keys[:, 1] * 1.0e-9
    history.ints[:, TOUCHING] = 1
    moved = position + rng.normal(size=(n, 3)) * 0.1
    shuffled_rows = rng.permutation(n)  # rows reorder at a rebuild (migration)
    new_keys = keys_at(moved, shuffled_rows)
    carried = history.carry(new_keys)
    survived = carried.ints[:, TOUCHING] == 1
    assert survived.sum() > 50 and (~survived).sum() > 10
    assert np.array_equal(carried.floats[survived, LAMBDA],
                          new_keys[survived, 0] * 1.0e-3 + new_keys[survived, 1] * 1.0e-9)
    old_set = {tuple(k) for k in keys}
    assert all((tuple(k) in old_set) == s for k, s in zip(new_keys, survived))


def test_involving_keeps_the_rows_with_a_listed_body_on_the_sides_asked():
    """Against np.isin: ids unsorted, absent, repeated; pair rows by either body, wall
    rows (second column a wall) by the first only; an empty id list keeps nothing."""
    rng = np.random.default_rng(7)
    history = filled_history(rng, sorted_unique_keys(rng, 400))
    first, second = history.keys[:, 0] >> ELEMENT_BITS, history.keys[:, 1] >> ELEMENT_BITS
    for ids in (rng.choice(200, 40), np.array([10**9, 3, 3, 150]), np.empty(0, dtype=np.int64)):
        for sides in (1, 2):
            keep = np.isin(first, ids) | (np.isin(second, ids) if sides == 2 else False)
            kept = history.involving(ids, sides)
            np.testing.assert_array_equal(kept.keys, history.keys[keep])
            np.testing.assert_array_equal(kept.floats, history.floats[keep])
            np.testing.assert_array_equal(kept.ints, history.ints[keep])
