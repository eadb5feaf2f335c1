"""Random, non-overlapping insertion of bodies with random orientations ([[insert]]).

Random sequential addition: candidates (centre uniform in the region shrunk by the
bounding radius, orientation uniform on SO(3)) are drawn from numpy's PCG64 stream of
the insertion's seed, in batches, and accepted when they overlap no body placed before
(explicit particles, earlier insertions, earlier candidates). Two bodies whose bounding
spheres overlap are tested exactly: element by element, the rounded-box
separating-axis test (contact.obb), then the midway-point solve (seed Eqs. 12-13), so
elongated or blocky grains can be inserted far denser than their bounding spheres allow.
A gap of INSERT_GAP times the smaller equal-volume radius is kept between accepted
bodies.

The stream depends on the seed only, so every rank computes the same bodies, ids and
orientations whatever the rank count (the MPI layer keeps the ones it owns).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from pardem.contact.narrow import (DEFAULT_DISTANCE_MIN_BLOCKINESS, DEFAULT_MORPH_STEPS,
                                   STATUS_CONVERGED, STATUS_RETRY_CONVERGED, WORK_ROWS,
                                   all_spheres, pose_element, solve_element_pair,
                                   solver_paths)
from pardem.contact.obb import NO_AXIS, rounded_separating_axis
from pardem.jit import allocating
from pardem.shapes.quaternion import quat_to_matrix

INSERT_GAP = 1e-3          # kept between inserted bodies, x the smaller equal-volume radius
ATTEMPTS_PER_BODY = 2000   # candidates drawn per requested body before giving up
BATCH = 4096               # candidates drawn from the stream at a time
INSERT_TOLERANCE = 1e-8    # Newton tolerance of the exact overlap test
INSERT_MAX_ITERATIONS = 60  # its iteration cap


def random_unit_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform random rotations (normalised 4-D Gaussians), w >= 0."""
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[q[:, 0] < 0] *= -1.0
    return q


@allocating
def _elements_overlap(pi, qi, pj, qj, ei, ej, elem_params, elem_offset, elem_quat,
                      elem_equal_radius, gap, work, system, morph, mats, vecs, paths):
    body_rot_i, body_rot_j, elem_rot, rot_i, rot_j = mats[0], mats[1], mats[2], mats[3], mats[4]
    origin_i, origin_j, origin_gap = vecs[0], vecs[1], vecs[2]
    midway, normal, point = vecs[3], vecs[4], vecs[5]
    quat_to_matrix(qi, body_rot_i)
    quat_to_matrix(qj, body_rot_j)
    quat_to_matrix(elem_quat[ei], elem_rot)
    pose_element(body_rot_i, pi, elem_rot, elem_offset[ei], rot_i, origin_i)
    quat_to_matrix(elem_quat[ej], elem_rot)
    pose_element(body_rot_j, pj, elem_rot, elem_offset[ej], rot_j, origin_j)
    for d in range(3):
        origin_gap[d] = origin_j[d] - origin_i[d]
    # provably more than the gap apart along an axis of the (rounded) boxes: no solve
    # (no cached axis, passed as a runtime int64: the sweep's compiled screen serves)
    axis, _ = rounded_separating_axis(elem_params[ei], rot_i, elem_params[ej], rot_j,
                                      origin_gap, np.int64(NO_AXIS), gap, point)
    if axis != NO_AXIS:
        return False
    overlap, status, _, _ = solve_element_pair(
        elem_params[ei], origin_i, rot_i, elem_equal_radius[ei],
        # int() and bool() make the constants runtime values: as literals in the signature
        # they would compile the whole solver a second time (the sweep passes variables)
        elem_params[ej], origin_j, rot_j, elem_equal_radius[ej], midway, 1.0, bool(False),
        INSERT_TOLERANCE, int(INSERT_MAX_ITERATIONS), int(DEFAULT_MORPH_STEPS),
        DEFAULT_DISTANCE_MIN_BLOCKINESS, normal, point, work, system, morph, paths)
    if status != STATUS_CONVERGED and status != STATUS_RETRY_CONVERGED:
        return True  # undecided: refuse the candidate rather than risk an overlap
    return overlap > -gap


@allocating
def _spheres_overlap(pi, qi, pj, qj, ei, ej, elem_offset, elem_quat, elem_params, gap,
                     mats, vecs):
    """_elements_overlap for two sphere elements, in closed form (no Newton solver)."""
    body_rot, elem_rot, rot = mats[0], mats[1], mats[2]
    origin_i, origin_j = vecs[0], vecs[1]
    quat_to_matrix(qi, body_rot)
    quat_to_matrix(elem_quat[ei], elem_rot)
    pose_element(body_rot, pi, elem_rot, elem_offset[ei], rot, origin_i)
    quat_to_matrix(qj, body_rot)
    quat_to_matrix(elem_quat[ej], elem_rot)
    pose_element(body_rot, pj, elem_rot, elem_offset[ej], rot, origin_j)
    distance2 = 0.0
    for d in range(3):
        distance2 += (origin_j[d] - origin_i[d]) * (origin_j[d] - origin_i[d])
    # as the general test decides it (sphere_contact's overlap against -gap)
    return elem_params[ei, 0] + elem_params[ej, 0] - np.sqrt(distance2) > -gap


@allocating
def place_candidates(cand_position, cand_quat, cand_shape, needed, placed_position,
                     placed_quat, placed_shape, n_placed, bound_radius, shape_elem_start,
                     elem_params, elem_offset, elem_quat, elem_equal_radius, grid_lo,
                     cell_edge, grid_dims, cell_head, next_in_cell, paths):
    """Accept candidates in order until `needed` are placed or the batch is used up.

    placed_* (capacity rows) hold the bodies so far (n_placed of them) and receive the
    accepted ones; cell_head / next_in_cell are a linked-list cell grid over them.
    paths: contact.narrow.solver_paths of the table (PLAIN_ONLY compiles no general
    solver). Returns (n_placed after, candidates consumed).
    """
    return _place_candidates(cand_position, cand_quat, cand_shape, needed, placed_position,
                             placed_quat, placed_shape, n_placed, bound_radius,
                             shape_elem_start, elem_params, elem_offset, elem_quat,
                             elem_equal_radius, grid_lo, cell_edge,
                             grid_dims, cell_head, next_in_cell, False, paths)


@allocating
def place_sphere_candidates(cand_position, cand_quat, cand_shape, needed, placed_position,
                            placed_quat, placed_shape, n_placed, bound_radius,
                            shape_elem_start, elem_params, elem_offset, elem_quat,
                            elem_equal_radius, grid_lo, cell_edge,
                            grid_dims, cell_head, next_in_cell, paths):
    """place_candidates when every element is a sphere: the overlap test in closed form,
    so no Newton solver is compiled (forces.sweep.select_pair_sweep does the same);
    paths is unused."""
    return _place_candidates(cand_position, cand_quat, cand_shape, needed, placed_position,
                             placed_quat, placed_shape, n_placed, bound_radius,
                             shape_elem_start, elem_params, elem_offset, elem_quat,
                             elem_equal_radius, grid_lo, cell_edge,
                             grid_dims, cell_head, next_in_cell, True, paths)


@njit(inline="always")
def _place_candidates(cand_position, cand_quat, cand_shape, needed, placed_position,
                      placed_quat, placed_shape, n_placed, bound_radius, shape_elem_start,
                      elem_params, elem_offset, elem_quat, elem_equal_radius, grid_lo,
                      cell_edge, grid_dims, cell_head, next_in_cell, spheres, paths):
    """The placement loop; spheres (a constant) picks the overlap test, and Numba
    compiles only that one."""
    work = np.zeros((WORK_ROWS, 3))
    system = np.zeros((4, 5))
    morph = np.zeros((2, 8))
    mats = np.zeros((5, 3, 3))
    vecs = np.zeros((6, 3))
    accepted = 0
    used = 0
    for c in range(cand_position.shape[0]):
        if accepted == needed:
            break
        used += 1
        s_c = cand_shape[c]
        r_c = bound_radius[s_c]
        cell = np.empty(3, dtype=np.int64)
        for d in range(3):
            cell[d] = min(max(int((cand_position[c, d] - grid_lo[d]) / cell_edge), 0),
                          grid_dims[d] - 1)
        clear = True
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1, 2):
                    cx, cy, cz = cell[0] + dx, cell[1] + dy, cell[2] + dz
                    if (cx < 0 or cy < 0 or cz < 0 or cx >= grid_dims[0]
                            or cy >= grid_dims[1] or cz >= grid_dims[2]):
                        continue
                    b = cell_head[(cx * grid_dims[1] + cy) * grid_dims[2] + cz]
                    while b >= 0 and clear:
                        s_b = placed_shape[b]
                        dist2 = 0.0
                        for d in range(3):
                            diff = placed_position[b, d] - cand_position[c, d]
                            dist2 += diff * diff
                        reach = r_c + bound_radius[s_b]
                        if dist2 < reach * reach:
                            for ea in range(shape_elem_start[s_c], shape_elem_start[s_c + 1]):
                                for eb in range(shape_elem_start[s_b], shape_elem_start[s_b + 1]):
                                    gap = INSERT_GAP * min(elem_equal_radius[ea],
                                                           elem_equal_radius[eb])
                                    if spheres:
                                        overlapping = _spheres_overlap(
                                            cand_position[c], cand_quat[c], placed_position[b],
                                            placed_quat[b], ea, eb, elem_offset, elem_quat,
                                            elem_params, gap, mats, vecs)
                                    else:
                                        overlapping = _elements_overlap(
                                            cand_position[c], cand_quat[c], placed_position[b],
                                            placed_quat[b], ea, eb, elem_params, elem_offset,
                                            elem_quat, elem_equal_radius, gap, work, system,
                                            morph, mats, vecs, paths)
                                    if overlapping:
                                        clear = False
                                        break
                                if not clear:
                                    break
                        b = next_in_cell[b]
        if not clear:
            continue
        row = n_placed + accepted
        for d in range(3):
            placed_position[row, d] = cand_position[c, d]
        for d in range(4):
            placed_quat[row, d] = cand_quat[c, d]
        placed_shape[row] = s_c
        flat = (cell[0] * grid_dims[1] + cell[1]) * grid_dims[2] + cell[2]
        next_in_cell[row] = cell_head[flat]
        cell_head[flat] = row
        accepted += 1
    return n_placed + accepted, used


class InsertionFailed(Exception):
    """An insertion could not place all its bodies within its attempt budget."""

    def __init__(self, index: int, placed: int, wanted: int, attempts: int):
        super().__init__(f"placed {placed} of {wanted} bodies after {attempts} random "
                         f"candidates; enlarge the region or lower the count")
        self.index, self.placed, self.wanted = index, placed, wanted


def insert_bodies(fixed_position: np.ndarray, fixed_quat: np.ndarray, fixed_shape: np.ndarray,
                  insertions: list[tuple[int, int, np.ndarray, np.ndarray, int]],
                  table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Place every insertion after the fixed (explicit) bodies.

    fixed_*: the explicit particles (principal quaternions). insertions: per [[insert]]
    (shape index, count, centre-region lo (3,), hi (3,), seed). table: the simulation's
    PrincipalElementTable (writeable arrays, the types the contact sweep compiles for). Returns the inserted
    bodies' (position (M, 3), principal quaternion (M, 4), shape (M,)) in insertion order.
    Raises InsertionFailed.
    """
    total = len(fixed_shape) + sum(count for _, count, _, _, _ in insertions)
    bound = np.ascontiguousarray(table.shape_bound_radius, dtype=np.float64)
    placed_position = np.zeros((total, 3))
    placed_quat = np.zeros((total, 4))
    placed_shape = np.zeros(total, dtype=np.int64)
    n_fixed = len(fixed_shape)
    placed_position[:n_fixed] = fixed_position
    placed_quat[:n_fixed] = fixed_quat
    placed_shape[:n_fixed] = fixed_shape

    corners = [np.asarray(fixed_position).reshape(-1, 3)]
    corners += [np.array([lo, hi]) for _, _, lo, hi, _ in insertions]
    every = np.concatenate(corners)
    grid_lo = every.min(axis=0)
    cell_edge = 2.0 * float(bound.max())
    grid_dims = np.maximum(1, np.ceil((every.max(axis=0) - grid_lo) / cell_edge)).astype(np.int64)
    # keep the grid's memory modest for very flat or tall regions
    while np.prod(grid_dims) > max(8 * total, 1 << 16):
        cell_edge *= 1.5
        grid_dims = np.maximum(1, np.ceil((every.max(axis=0) - grid_lo) / cell_edge)).astype(np.int64)
    cell_head = np.full(int(np.prod(grid_dims)), -1, dtype=np.int64)
    next_in_cell = np.full(total, -1, dtype=np.int64)
    for row in range(n_fixed):  # set-up only: link the explicit particles into the grid
        cell = np.clip(((placed_position[row] - grid_lo) / cell_edge).astype(np.int64), 0,
                       grid_dims - 1)
        flat = (cell[0] * grid_dims[1] + cell[1]) * grid_dims[2] + cell[2]
        next_in_cell[row] = cell_head[flat]
        cell_head[flat] = row

    place = place_sphere_candidates if all_spheres(table.elem_params) else place_candidates
    paths = solver_paths(table.elem_params)
    n_placed = n_fixed
    for index, (shape, count, lo, hi, seed) in enumerate(insertions):
        rng = np.random.default_rng(seed)
        wanted_end = n_placed + count
        attempts = 0
        while n_placed < wanted_end:
            if attempts >= ATTEMPTS_PER_BODY * count:
                raise InsertionFailed(index, n_placed - (wanted_end - count), count, attempts)
            position = lo + (hi - lo) * rng.random((BATCH, 3))
            quat = random_unit_quaternions(rng, BATCH)
            shapes = np.full(BATCH, shape, dtype=np.int64)
            n_placed, used = place(
                position, quat, shapes, wanted_end - n_placed, placed_position, placed_quat,
                placed_shape, n_placed, bound, table.shape_elem_start, table.elem_params,
                table.elem_offset, table.elem_quat, table.elem_equal_radius,
                grid_lo, cell_edge, grid_dims,
                cell_head, next_in_cell, paths)
            attempts += used
    return (placed_position[n_fixed:], placed_quat[n_fixed:], placed_shape[n_fixed:])
