"""Contact history, one row per element pair, aligned with the element-pair list.

Keys (P, 2) int64 are those of `broad.element_pair_keys`:
[id_i << 20 | elem_local_i, id_j << 20 | elem_local_j], sorted lexicographically (the
pair list is built in that order). Between rebuilds row p belongs to element pair p
(O(1) lookup); at a rebuild `carry` moves every surviving row to its new index by key.

Float columns (P, N_FLOAT):
    0-2  TANGENTIAL   accumulated tangential spring delta_t (world frame, kept in the
                      current tangent plane by the force law), half a step ahead:
                      with the last step's slip velocity x dt/2 (forces.pair.spring_step)
    3-5  MIDWAY       warm-start midway point X0 in body i's own frame, relative to
                      its centre of mass (survives migration)
    6    LAMBDA       warm-start Newton multiplier lambda
    7    GAP          separation budget: a proven lower bound of the pair's distance,
                      reduced each step by the fastest the gap can close; while it
                      stays positive the pair is skipped (forces.sweep)
    8-10 MIDWAY_RATE  the MIDWAY change of the last step, 11 LAMBDA_RATE LAMBDA's:
                      the next warm start extrapolates by them (WARM_WITH_RATE)
Int columns (P, N_INT):
    0    AXIS         cached OBB separating axis (obb.NO_AXIS = -1: none)
    1    WARM_VALID   0: no warm start; WARM_POINT: MIDWAY and LAMBDA hold a converged
                      solution; WARM_FRESH: one of the last step; WARM_WITH_RATE: and
                      the rates hold its change from the step before
    2    TOUCHING     1 when the pair touched at the last evaluation

A fresh row is all zeros except AXIS = -1 (so no axis is wrongly preferred).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pardem.contact.broad import ELEMENT_BITS
from pardem.contact.obb import NO_AXIS
from pardem.jit import kernel

TANGENTIAL = slice(0, 3)
MIDWAY = slice(3, 6)
LAMBDA = 6
GAP = 7
MIDWAY_RATE = slice(8, 11)
LAMBDA_RATE = 11
N_FLOAT = 12

AXIS = 0
WARM_VALID = 1
WARM_POINT = 1  # WARM_VALID values beyond 0 (none)
WARM_FRESH = 2
WARM_WITH_RATE = 3
TOUCHING = 2
N_INT = 3

_KEY_DTYPE = np.dtype([("first", "<i8"), ("second", "<i8")])


def _as_records(keys: np.ndarray) -> np.ndarray:
    """View (P, 2) int64 keys as P records that compare lexicographically."""
    return np.ascontiguousarray(keys, dtype=np.int64).view(_KEY_DTYPE).reshape(-1)


def fresh_rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    floats = np.zeros((n, N_FLOAT), dtype=np.float64)
    ints = np.zeros((n, N_INT), dtype=np.int64)
    ints[:, AXIS] = NO_AXIS
    return floats, ints


@kernel
def _copy_matching_rows(old_keys, old_floats, old_ints, new_keys, floats, ints):
    """Rows of the old history whose key is in new_keys, copied to that key's row: one
    merge of the two sorted key lists (a record searchsorted cost 40 % of a rebuild)."""
    n_old = old_keys.shape[0]
    i = 0
    for k in range(new_keys.shape[0]):
        first, second = new_keys[k, 0], new_keys[k, 1]
        while i < n_old and (old_keys[i, 0] < first
                             or (old_keys[i, 0] == first and old_keys[i, 1] < second)):
            i += 1
        if i == n_old:
            return
        if old_keys[i, 0] == first and old_keys[i, 1] == second:
            for c in range(floats.shape[1]):
                floats[k, c] = old_floats[i, c]
            for c in range(ints.shape[1]):
                ints[k, c] = old_ints[i, c]


@kernel
def _keys_sorted(keys):
    """True when the (P, 2) keys are in non-decreasing (first, second) order."""
    for k in range(1, keys.shape[0]):
        if keys[k, 0] < keys[k - 1, 0] or (keys[k, 0] == keys[k - 1, 0]
                                           and keys[k, 1] < keys[k - 1, 1]):
            return False
    return True


@kernel
def _merge_sorted_keys(mine, theirs, source):
    """Rows of two sorted key lists in key order, one per key (mine where both hold
    it, else the first of theirs), as rows of [mine; theirs] in source[:count]; returns
    count. One merge: a stable sort of the joined keys cost a rebuild that migrates
    bodies a fifth of its time (benchmarks/README.md, "The rebuild on K ranks")."""
    n_mine = mine.shape[0]
    n_theirs = theirs.shape[0]
    i = 0
    j = 0
    count = 0
    last_first = 0
    last_second = 0
    while i < n_mine or j < n_theirs:
        take_mine = j == n_theirs or (i < n_mine and (
            mine[i, 0] < theirs[j, 0]
            or (mine[i, 0] == theirs[j, 0] and mine[i, 1] <= theirs[j, 1])))
        if take_mine:
            first, second, row = mine[i, 0], mine[i, 1], i
            i += 1
        else:
            first, second, row = theirs[j, 0], theirs[j, 1], n_mine + j
            j += 1
        if count == 0 or first != last_first or second != last_second:
            source[count] = row
            count += 1
            last_first = first
            last_second = second
    return count


@kernel(inline="always")
def _contains(sorted_values, value):
    """value in sorted_values (ascending), by bisection."""
    lo = 0
    hi = sorted_values.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if sorted_values[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo < sorted_values.shape[0] and sorted_values[lo] == value


@kernel
def _rows_involving(keys, body_ids_sorted, sides, rows):
    """The rows whose key has a body of body_ids_sorted on one of its first `sides`
    columns, into rows[:count]; returns count (np.isin sorted both sides every call, and
    three masked copies followed: together a tenth of a rebuild that migrates bodies)."""
    count = 0
    for k in range(keys.shape[0]):
        if _contains(body_ids_sorted, keys[k, 0] >> ELEMENT_BITS) or (
                sides == 2 and _contains(body_ids_sorted, keys[k, 1] >> ELEMENT_BITS)):
            rows[count] = k
            count += 1
    return count


@kernel
def _take_rows(first_keys, first_floats, first_ints, second_keys, second_floats, second_ints,
               source, keys, floats, ints):
    """Row r of (keys, floats, ints) takes row source[r] of [first; second] (the two
    histories stacked), without stacking them."""
    n_first = first_keys.shape[0]
    for r in range(source.shape[0]):
        s = source[r]
        if s < n_first:
            from_keys, from_floats, from_ints, row = first_keys, first_floats, first_ints, s
        else:
            from_keys, from_floats, from_ints, row = (second_keys, second_floats, second_ints,
                                                      s - n_first)
        for c in range(keys.shape[1]):
            keys[r, c] = from_keys[row, c]
        for c in range(floats.shape[1]):
            floats[r, c] = from_floats[row, c]
        for c in range(ints.shape[1]):
            ints[r, c] = from_ints[row, c]


@dataclass
class ContactHistory:
    """Parallel arrays: keys (P, 2) sorted, floats (P, N_FLOAT), ints (P, N_INT)."""

    keys: np.ndarray
    floats: np.ndarray
    ints: np.ndarray

    @classmethod
    def empty(cls) -> "ContactHistory":
        return cls.fresh(np.empty((0, 2), dtype=np.int64))

    @classmethod
    def fresh(cls, keys: np.ndarray) -> "ContactHistory":
        floats, ints = fresh_rows(keys.shape[0])
        return cls(np.ascontiguousarray(keys, dtype=np.int64), floats, ints)

    def __len__(self) -> int:
        return self.keys.shape[0]

    def carry(self, new_keys: np.ndarray) -> "ContactHistory":
        """History aligned with new_keys (sorted): surviving keys keep their rows, new
        keys get fresh rows, keys absent from new_keys are dropped."""
        new_keys = np.ascontiguousarray(new_keys, dtype=np.int64)
        result = ContactHistory.fresh(new_keys)
        _copy_matching_rows(self.keys, np.ascontiguousarray(self.floats),
                            np.ascontiguousarray(self.ints), result.keys, result.floats,
                            result.ints)
        return result

    def body_ids(self, side: int = 0) -> np.ndarray:
        """Global id of body i (side 0) or body j (side 1) of each row."""
        return self.keys[:, side] >> ELEMENT_BITS

    def involving(self, body_ids: np.ndarray, sides: int) -> "ContactHistory":
        """Rows with a body of body_ids on one of their first `sides` key columns (2 for
        pair history, 1 for wall history, whose second column is the wall)."""
        body_ids = np.sort(np.asarray(body_ids, dtype=np.int64))
        rows = np.empty(len(self), dtype=np.int64)
        count = _rows_involving(np.ascontiguousarray(self.keys, dtype=np.int64),
                                body_ids, sides, rows)
        return self._rows_of(self, rows[:count])

    def _rows_of(self, other: "ContactHistory", source: np.ndarray) -> "ContactHistory":
        """Rows source of [self; other] as a new history."""
        count = source.shape[0]
        result = ContactHistory(np.empty((count, 2), dtype=np.int64),
                                np.empty((count, self.floats.shape[1])),
                                np.empty((count, self.ints.shape[1]), dtype=np.int64))
        tables = [np.ascontiguousarray(table, dtype=dtype) for history in (self, other)
                  for table, dtype in ((history.keys, np.int64), (history.floats, np.float64),
                                       (history.ints, np.int64))]
        _take_rows(*tables, np.ascontiguousarray(source, dtype=np.int64), result.keys,
                   result.floats, result.ints)
        return result

    def unpack(self, received: "ContactHistory") -> "ContactHistory":
        """Merge received rows (in any order) into this history (sorted, one row per
        key); a key held on both sides keeps this rank's row (both ranks evaluated the
        pair identically), a key received twice its first row. The result is sorted
        by key."""
        received_keys = np.ascontiguousarray(received.keys, dtype=np.int64)
        if len(received_keys) and not _keys_sorted(received_keys):
            # a stable sort keeps the first of equal received keys first
            order = np.argsort(_as_records(received_keys), kind="stable")
            received = ContactHistory(received_keys[order], received.floats[order],
                                      received.ints[order])
            received_keys = received.keys
        source = np.empty(len(self) + len(received), dtype=np.int64)
        count = _merge_sorted_keys(np.ascontiguousarray(self.keys, dtype=np.int64),
                                   received_keys, source)
        return self._rows_of(received, source[:count])
