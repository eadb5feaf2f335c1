"""Broad phase: cell list of bounding spheres, Verlet skin, element-pair expansion.

Bodies are the rows of a rank's body arrays: rows 0..n_owned-1 are owned, the rest are
ghosts (design.md). A body pair is listed when the two bounding spheres are within
`skin` of touching and at least one body is owned, once, in canonical order (lower
global id first), and the whole list is sorted by (id_lo, id_hi), so the list is a
function of the set of bodies, not of their row order (rank-count invariance).

Element pairs: every element pair of a listed body pair (`prune=False`, the default), or
only those whose element bounding spheres, posed at build time, are within `skin`
(`prune=True`). Keeping all needs nothing but the body criterion of `needs_rebuild`,
because a body's rotation never moves its bounding sphere; pruning also needs the
rotation term of `needs_rebuild` (element centres swing by up to the rotation chord
times their offset from the centroid). benchmarks/bench_broad.py measures both.
"""
from __future__ import annotations

import numpy as np

from pardem.jit import allocating, kernel
from pardem.shapes.quaternion import quat_to_matrix

# History keys pack (global id, element index within its shape) into one int64:
# key = id << ELEMENT_BITS | element_local.  Ids below 2**(63 - ELEMENT_BITS) = 2**43
# (8.8e12 bodies) and shapes of fewer than 2**20 elements keep it exact and keep the
# packed order equal to the (id, element) order.
ELEMENT_BITS = 20
MAX_ELEMENTS_PER_SHAPE = 1 << ELEMENT_BITS
MAX_GLOBAL_ID = 1 << (63 - ELEMENT_BITS)

# A grid finer than this many cells per body wastes memory on empty cells (sparse or
# spread-out ghosts); the cell edge is then enlarged, which stays correct.
MAX_CELLS_PER_BODY = 8


def cell_edge_for(bound_radius: np.ndarray, skin: float) -> float:
    """Smallest valid cell edge: the largest bounding diameter plus the skin."""
    return float(2.0 * np.max(bound_radius) + skin) if bound_radius.size else float(skin)


@allocating
def _build_cells(position, cell_edge, max_cells_per_body):
    """Counting sort of the rows into a uniform grid.

    Returns (cell_of_row, cell_start, rows_by_cell, dims, origin, edge): rows of cell c
    are rows_by_cell[cell_start[c]:cell_start[c + 1]].
    """
    n = position.shape[0]
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = position[0, d]
        hi[d] = position[0, d]
    for i in range(1, n):
        for d in range(3):
            lo[d] = min(lo[d], position[i, d])
            hi[d] = max(hi[d], position[i, d])
    edge = cell_edge
    dims = np.empty(3, dtype=np.int64)
    limit = max_cells_per_body * n + 64
    while True:
        # counted in float64 first: bodies flung far apart (1e20 m/s) would overflow
        # an int64 product of the dimensions
        cells = 1.0
        for d in range(3):
            cells *= np.floor((hi[d] - lo[d]) / edge) + 1.0
        if cells <= limit:
            break
        edge *= 1.25
    total = 1
    for d in range(3):
        dims[d] = np.int64((hi[d] - lo[d]) / edge) + 1
        total *= dims[d]
    cell_of_row = np.empty(n, dtype=np.int64)
    counts = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        cx = min(np.int64((position[i, 0] - lo[0]) / edge), dims[0] - 1)
        cy = min(np.int64((position[i, 1] - lo[1]) / edge), dims[1] - 1)
        cz = min(np.int64((position[i, 2] - lo[2]) / edge), dims[2] - 1)
        c = (cx * dims[1] + cy) * dims[2] + cz
        cell_of_row[i] = c
        counts[c + 1] += 1
    cell_start = np.cumsum(counts)
    fill = cell_start[:-1].copy()
    rows_by_cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell_of_row[i]
        rows_by_cell[fill[c]] = i
        fill[c] += 1
    return cell_of_row, cell_start, rows_by_cell, dims, lo, edge


@allocating
def _sweep_cells(position, bound_radius, global_id, id_order, id_rank, n_owned, skin,
                 cell_of_row, cell_start, rows_by_cell, dims, out_pairs):
    """Visit each row's 27 neighbour cells and write the canonical near pairs, already
    sorted by (id_lo, id_hi): rows are taken in id order (id_order, id_rank: the
    permutation and its inverse) and each row's partners are insertion-sorted, so no
    global sort follows. Writes at most out_pairs.shape[0] pairs; returns how many
    there are (the caller retries with room for all when that is more).

    The bodies are read from copies in cell order, so three cells adjacent in z are
    one run of memory: nine runs a row, not 27 cells of scattered rows.

    A pair is taken from the row with the lower global id only, so it appears once.
    """
    n = position.shape[0]
    capacity = out_pairs.shape[0]
    x = np.empty(n)
    y = np.empty(n)
    z = np.empty(n)
    radius = np.empty(n)
    rank_in_cell_order = np.empty(n, dtype=np.int64)
    id_in_cell_order = np.empty(n, dtype=np.int64)
    for k in range(n):
        j = rows_by_cell[k]
        x[k], y[k], z[k] = position[j, 0], position[j, 1], position[j, 2]
        radius[k] = bound_radius[j] + skin
        rank_in_cell_order[k] = id_rank[j]
        id_in_cell_order[k] = global_id[j]
    found = 0
    for r in range(n):
        i = id_order[r]
        first = found
        xi, yi, zi = position[i, 0], position[i, 1], position[i, 2]
        radius_i = bound_radius[i]
        ghost_i = i >= n_owned
        c = cell_of_row[i]
        cz = c % dims[2]
        cy = (c // dims[2]) % dims[1]
        cx = c // (dims[1] * dims[2])
        z_lo = max(cz - 1, 0)
        z_hi = min(cz + 1, dims[2] - 1)
        for ox in range(max(cx - 1, 0), min(cx + 2, dims[0])):
            for oy in range(max(cy - 1, 0), min(cy + 2, dims[1])):
                column = (ox * dims[1] + oy) * dims[2]
                for k in range(cell_start[column + z_lo], cell_start[column + z_hi + 1]):
                    if rank_in_cell_order[k] <= r:
                        continue
                    reach = radius_i + radius[k]
                    dx = x[k] - xi
                    dy = y[k] - yi
                    dz = z[k] - zi
                    if dx * dx + dy * dy + dz * dz <= reach * reach:
                        j = rows_by_cell[k]
                        if (ghost_i and j >= n_owned) or id_in_cell_order[k] == global_id[i]:
                            continue
                        if found < capacity:
                            out_pairs[found, 0] = i
                            out_pairs[found, 1] = j
                        found += 1
        # this row's partners by id: a short insertion sort
        for a in range(first + 1, min(found, capacity)):
            j = out_pairs[a, 1]
            b = a
            while b > first and id_rank[out_pairs[b - 1, 1]] > id_rank[j]:
                out_pairs[b, 1] = out_pairs[b - 1, 1]
                b -= 1
            out_pairs[b, 1] = j
    return found


# Room for this many pairs per body before the sweep runs once more with room for all
# (a dense bed of spheres has about 3.5).
PAIRS_PER_BODY_GUESS = 8


def find_body_pairs(position: np.ndarray, bound_radius: np.ndarray, global_id: np.ndarray,
                    n_owned: int, skin: float) -> np.ndarray:
    """Body pairs (P, 2) int64 of rows [row_lo, row_hi] within `skin` of touching.

    row_lo holds the lower global id; rows are sorted by (id_lo, id_hi). O(N): one cell
    list of edge >= 2 max(bound_radius) + skin, one sweep (two when the pairs outnumber
    PAIRS_PER_BODY_GUESS per body).
    """
    position = np.ascontiguousarray(position, dtype=np.float64)
    bound_radius = np.ascontiguousarray(bound_radius, dtype=np.float64)
    global_id = np.ascontiguousarray(global_id, dtype=np.int64)
    n = position.shape[0]
    if n < 2:
        return np.empty((0, 2), dtype=np.int64)
    cell_of_row, cell_start, rows_by_cell, dims, _, _ = _build_cells(
        position, cell_edge_for(bound_radius, skin), MAX_CELLS_PER_BODY)
    id_order = np.argsort(global_id, kind="stable")
    id_rank = np.empty(n, dtype=np.int64)
    id_rank[id_order] = np.arange(n, dtype=np.int64)
    args = (position, bound_radius, global_id, id_order, id_rank, np.int64(n_owned),
            float(skin), cell_of_row, cell_start, rows_by_cell, dims)
    pairs = np.empty((PAIRS_PER_BODY_GUESS * n, 2), dtype=np.int64)
    count = _sweep_cells(*args, pairs)
    if count > pairs.shape[0]:
        pairs = np.empty((count, 2), dtype=np.int64)
        _sweep_cells(*args, pairs)
    return pairs[:count].copy()  # not the spare room


@allocating
def _element_centres(position, quaternion, body_shape, shape_elem_start, elem_offset):
    """World centre of every element of every row, at row_elem_start[row] + local."""
    n = position.shape[0]
    row_elem_start = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        s = body_shape[i]
        row_elem_start[i + 1] = row_elem_start[i] + shape_elem_start[s + 1] - shape_elem_start[s]
    centres = np.empty((row_elem_start[n], 3))
    rot = np.empty((3, 3))
    for i in range(n):
        quat_to_matrix(quaternion[i], rot)
        first = shape_elem_start[body_shape[i]]
        for k in range(row_elem_start[i + 1] - row_elem_start[i]):
            off = elem_offset[first + k]
            for d in range(3):
                centres[row_elem_start[i] + k, d] = (position[i, d] + rot[d, 0] * off[0]
                                                     + rot[d, 1] * off[1] + rot[d, 2] * off[2])
    return centres, row_elem_start


@allocating
def _expand(body_pairs, body_shape, shape_elem_start, centres, row_elem_start,
            elem_bound_radius, skin, prune, out, count_only):
    """Count (or write) element pairs [row_i, elem_i, row_j, elem_j] of the body pairs.

    Body pairs sharing row_i are contiguous (sorted by id_lo); within such a group the
    loop runs element of i outermost, so the output follows (id_i, elem_i, id_j, elem_j),
    the order of the history keys.
    """
    found = 0
    group_begin = 0
    n_pairs = body_pairs.shape[0]
    while group_begin < n_pairs:
        i = body_pairs[group_begin, 0]
        group_end = group_begin + 1
        while group_end < n_pairs and body_pairs[group_end, 0] == i:
            group_end += 1
        first_i = shape_elem_start[body_shape[i]]
        n_i = shape_elem_start[body_shape[i] + 1] - first_i
        for a in range(n_i):
            for p in range(group_begin, group_end):
                j = body_pairs[p, 1]
                first_j = shape_elem_start[body_shape[j]]
                n_j = shape_elem_start[body_shape[j] + 1] - first_j
                for b in range(n_j):
                    if prune:
                        ca = row_elem_start[i] + a
                        cb = row_elem_start[j] + b
                        reach = elem_bound_radius[first_i + a] + elem_bound_radius[first_j + b] + skin
                        dist2 = 0.0
                        for d in range(3):
                            diff = centres[cb, d] - centres[ca, d]
                            dist2 += diff * diff
                        if dist2 > reach * reach:
                            continue
                    if not count_only:
                        out[found, 0] = i
                        out[found, 1] = first_i + a
                        out[found, 2] = j
                        out[found, 3] = first_j + b
                    found += 1
        group_begin = group_end
    return found


def expand_element_pairs(body_pairs: np.ndarray, position: np.ndarray, quaternion: np.ndarray,
                         body_shape: np.ndarray, shape_elem_start: np.ndarray,
                         elem_offset: np.ndarray, elem_bound_radius: np.ndarray, skin: float,
                         prune: bool = False) -> np.ndarray:
    """Element pairs (P, 4) int64 [row_i, elem_i, row_j, elem_j] (elem: ShapeTable row).

    For body pairs from `find_body_pairs` (sorted by (id_lo, id_hi)) the output is
    sorted by (id_i, elem_i, id_j, elem_j), i.e. by its history keys. prune=True drops pairs whose
    element spheres are more than `skin` apart now; then rebuild with the rotation
    term of `needs_rebuild`.
    """
    body_pairs = np.ascontiguousarray(body_pairs, dtype=np.int64)
    body_shape = np.ascontiguousarray(body_shape, dtype=np.int64)
    shape_elem_start = np.ascontiguousarray(shape_elem_start, dtype=np.int64)
    elem_bound_radius = np.ascontiguousarray(elem_bound_radius, dtype=np.float64)
    if prune:
        centres, row_elem_start = _element_centres(
            np.ascontiguousarray(position, dtype=np.float64),
            np.ascontiguousarray(quaternion, dtype=np.float64), body_shape, shape_elem_start,
            np.ascontiguousarray(elem_offset, dtype=np.float64))
    else:
        centres = np.empty((0, 3))
        row_elem_start = np.empty(0, dtype=np.int64)
    args = (body_pairs, body_shape, shape_elem_start, centres, row_elem_start,
            elem_bound_radius, float(skin), bool(prune))
    count = _expand(*args, np.empty((0, 4), dtype=np.int64), True)
    out = np.empty((count, 4), dtype=np.int64)
    _expand(*args, out, False)
    return out


def element_pair_keys(element_pairs: np.ndarray, global_id: np.ndarray, body_shape: np.ndarray,
                      shape_elem_start: np.ndarray) -> np.ndarray:
    """History keys (P, 2) int64: [id_i << 20 | elem_local_i, id_j << 20 | elem_local_j].

    Lexicographic order of the keys is the order of (id_i, elem_i, id_j, elem_j);
    elem_local is the element's index within its own shape, so keys survive migration.
    """
    global_id = np.asarray(global_id, dtype=np.int64)
    shape_elem_start = np.asarray(shape_elem_start, dtype=np.int64)
    if global_id.size and (global_id.min() < 0 or global_id.max() >= MAX_GLOBAL_ID):
        raise ValueError(f"global ids must lie in [0, 2**{63 - ELEMENT_BITS}) to pack history keys")
    if np.diff(shape_elem_start).max(initial=0) > MAX_ELEMENTS_PER_SHAPE:
        raise ValueError(f"a shape may have at most {MAX_ELEMENTS_PER_SHAPE} elements")
    keys = np.empty((element_pairs.shape[0], 2), dtype=np.int64)
    for side, (row_col, elem_col) in enumerate(((0, 1), (2, 3))):
        rows = element_pairs[:, row_col]
        local = element_pairs[:, elem_col] - shape_elem_start[np.asarray(body_shape, dtype=np.int64)[rows]]
        keys[:, side] = (global_id[rows] << ELEMENT_BITS) | local
    return keys


@kernel
def _needs_rebuild(position, position_at_build, quaternion, quaternion_at_build, offset_reach,
                   half_skin, with_rotation):
    for i in range(position.shape[0]):
        moved2 = 0.0
        for d in range(3):
            diff = position[i, d] - position_at_build[i, d]
            moved2 += diff * diff
        if not with_rotation:
            if moved2 > half_skin * half_skin:  # no root needed
                return True
            continue
        # |R - R0| applied to an offset r moves it by at most 2 sin(theta/2) |r|,
        # and 2 sin(theta/2) = 2 |vector part of q conj(q0)|.
        w0, x0, y0, z0 = quaternion_at_build[i, 0], quaternion_at_build[i, 1], \
            quaternion_at_build[i, 2], quaternion_at_build[i, 3]
        w, x, y, z = quaternion[i, 0], quaternion[i, 1], quaternion[i, 2], quaternion[i, 3]
        vx = -w * x0 + x * w0 - y * z0 + z * y0
        vy = -w * y0 + y * w0 - z * x0 + x * z0
        vz = -w * z0 + z * w0 - x * y0 + y * x0
        moved = np.sqrt(moved2) + 2.0 * np.sqrt(vx * vx + vy * vy + vz * vz) * offset_reach[i]
        if moved > half_skin:
            return True
    return False


@kernel(inline="always")
def moved_beyond(position, position_at_build, half_skin):
    """True when some row of position is farther than half_skin from position_at_build
    (needs_rebuild's body criterion, for the step kernels; the rotation arrays it does
    not read are stand-ins)."""
    return _needs_rebuild(position, position_at_build, position, position, position[:, 0],
                          half_skin, False)


def needs_rebuild(position: np.ndarray, position_at_build: np.ndarray, skin: float,
                  quaternion: np.ndarray | None = None,
                  quaternion_at_build: np.ndarray | None = None,
                  offset_reach: np.ndarray | None = None) -> bool:
    """True when some body (or, with the rotation arguments, some element centre) moved
    more than skin / 2 since the lists were built.

    offset_reach (N,): per row, the largest |elem_offset| of its shape. Pass the rotation
    arguments only when element pairs were built with prune=True.
    """
    with_rotation = quaternion is not None
    n = np.asarray(position).shape[0]
    empty_q = np.empty((n, 4))
    return bool(_needs_rebuild(
        np.ascontiguousarray(position, dtype=np.float64),
        np.ascontiguousarray(position_at_build, dtype=np.float64),
        np.ascontiguousarray(quaternion if with_rotation else empty_q, dtype=np.float64),
        np.ascontiguousarray(quaternion_at_build if with_rotation else empty_q, dtype=np.float64),
        np.ascontiguousarray(offset_reach if with_rotation else np.zeros(n), dtype=np.float64),
        0.5 * float(skin), with_rotation))
