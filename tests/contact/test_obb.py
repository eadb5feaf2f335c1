"""OBB separating-axis test: exact against a linear program, consistent with true shapes."""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from scipy.optimize import linprog

from pardem.contact.obb import (N_AXES, N_SUPPORT_AXES, NO_AXIS, SUPPORT_AXIS, obb_separating_axis,
                                obb_sweep)
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric, ShapeTable
from pardem.shapes.kernels import shape_function
from pardem.shapes.quaternion import quat_to_matrix, quaternion_to_matrix


def random_rotation(rng):
    q = rng.normal(size=4)
    return quaternion_to_matrix(q / np.linalg.norm(q))


def largest_inset(rot_i, centre_i, half_i, rot_j, centre_j, half_j):
    """Max t such that both boxes shrunk by t on every face still share a point (LP).

    t > 0: the boxes overlap with depth t; t < 0: they are disjoint (by about |t|)."""
    rows = []
    rhs = []
    for rot, centre, half in ((rot_i, centre_i, half_i), (rot_j, centre_j, half_j)):
        for k in range(3):
            axis = rot[:, k]
            # |axis . (x - centre)| <= half_k - t, as two linear rows in (x, t).
            rows.append(np.concatenate([axis, [1.0]]))
            rhs.append(half[k] + axis @ centre)
            rows.append(np.concatenate([-axis, [1.0]]))
            rhs.append(half[k] - axis @ centre)
    result = linprog(c=[0, 0, 0, -1.0], A_ub=np.array(rows), b_ub=np.array(rhs),
                     bounds=[(None, None)] * 3 + [(-10.0, 10.0)], method="highs")
    assert result.status == 0
    return result.x[3]


def box_pair(rng, kind):
    half_i = rng.uniform(0.1, 1.0, size=3)
    half_j = rng.uniform(0.1, 1.0, size=3)
    rot_i = random_rotation(rng)
    if kind == "random":
        rot_j = random_rotation(rng)
    elif kind == "parallel":  # every edge cross product of equal frames is degenerate
        rot_j = rot_i.copy()
    else:  # a quarter turn about one axis: some edge pairs parallel, some not
        quarter = quaternion_to_matrix([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
        rot_j = rot_i @ quarter
    centre_i = rng.uniform(-0.2, 0.2, size=3)
    direction = rng.normal(size=3)
    centre_j = centre_i + direction / np.linalg.norm(direction) * rng.uniform(0.2, 2.5)
    return rot_i, centre_i, half_i, rot_j, centre_j, half_j


@pytest.mark.parametrize("kind", ["random", "parallel", "quarter_turn"])
def test_sat_matches_linear_program(kind):
    rng = np.random.default_rng({"random": 0, "parallel": 1, "quarter_turn": 2}[kind])
    seen = {True: 0, False: 0}
    for _ in range(300):
        boxes = box_pair(rng, kind)
        depth = largest_inset(*boxes)
        if abs(depth) < 1e-7:
            continue  # touching to LP accuracy: either answer is right
        axis = obb_separating_axis(*boxes, NO_AXIS)
        assert (axis != NO_AXIS) == (depth < 0.0), (depth, axis)
        seen[axis != NO_AXIS] += 1
        # Any cached axis gives the same verdict; a separating cached axis is kept.
        for cached in range(N_AXES):
            again = obb_separating_axis(*boxes, cached)
            assert (again != NO_AXIS) == (axis != NO_AXIS)
        if axis != NO_AXIS:
            assert obb_separating_axis(*boxes, axis) == axis
    assert seen[True] > 50 and seen[False] > 50


def test_touching_faces_are_not_separated():
    rot = np.eye(3)
    half = np.array([0.5, 0.5, 0.5])
    assert obb_separating_axis(rot, np.zeros(3), half, rot, np.array([1.0, 0.3, 0.0]), half, NO_AXIS) == NO_AXIS
    assert obb_separating_axis(rot, np.zeros(3), half, rot, np.array([1.0 + 1e-9, 0.3, 0.0]), half, NO_AXIS) == 0


@njit(cache=True)
def _min_shape_value_of_surface_samples(directions, params_a, rot_a, centre_a, params_b, rot_b,
                                        centre_b):
    """Min over surface samples of element a of F_b (< 0: a sample lies inside b)."""
    lowest = np.inf
    for s in range(directions.shape[0]):
        d = directions[s]
        # F + 1 is homogeneous of degree n1 along a ray (per octant), so the ray meets
        # the surface at t = (F(d) + 1)^(-1/n1).
        t = (shape_function(params_a, d[0], d[1], d[2]) + 1.0) ** (-1.0 / params_a[6])
        world = centre_a + rot_a @ (t * d)
        local = rot_b.T @ (world - centre_b)
        lowest = min(lowest, shape_function(params_b, local[0], local[1], local[2]))
    return lowest


def element_pose(table, position, rot_body, e):
    rot_e = np.empty((3, 3))
    quat_to_matrix(np.ascontiguousarray(table.elem_quat[e]), rot_e)
    return rot_body @ rot_e, position + rot_body @ table.elem_offset[e]


@pytest.mark.parametrize("support_axes", [0, 1, N_SUPPORT_AXES])
def test_obb_separated_implies_shapes_separated(support_axes):
    rng = np.random.default_rng(7)
    shapes = [
        Superquadric(0.5, 0.5, 0.75, 4.0, 4.0),
        PolySuperquadric(plus=(0.6, 0.4, 0.7), minus=(0.3, 0.5, 0.35), n1=3.0, n2=5.0),
        MultiSuperquadric((
            Element(Superquadric(0.4, 0.3, 0.3, 2.0, 2.0), offset=(0.35, 0.0, 0.0)),
            Element(PolySuperquadric(plus=(0.3, 0.3, 0.5), minus=(0.2, 0.3, 0.2), n1=4.0, n2=2.0),
                    offset=(-0.3, 0.1, 0.0), orientation=(np.cos(0.4), 0.0, np.sin(0.4), 0.0)),
        )),
    ]
    table = ShapeTable.from_shapes(shapes)
    n = 40
    body_shape = rng.integers(0, 3, size=n)
    position = rng.uniform(0.0, 1.6, size=(n, 3))
    quaternion = rng.normal(size=(n, 4))
    quaternion /= np.linalg.norm(quaternion, axis=1, keepdims=True)
    rows = np.array([(i, j) for i in range(n) for j in range(i + 1, n)
                     if np.linalg.norm(position[i] - position[j])
                     <= table.shape_bound_radius[body_shape[i]] + table.shape_bound_radius[body_shape[j]]])
    start = table.shape_elem_start
    pairs = np.array([(i, a, j, b) for i, j in rows
                      for a in range(start[body_shape[i]], start[body_shape[i] + 1])
                      for b in range(start[body_shape[j]], start[body_shape[j] + 1])], dtype=np.int64)
    axis_cache = np.full(len(pairs), NO_AXIS, dtype=np.int64)
    separated = np.zeros(len(pairs), dtype=np.bool_)
    candidates = obb_sweep(pairs, position, quaternion, table.elem_params, table.elem_offset,
                           table.elem_quat, table.elem_box_lo, table.elem_box_hi, support_axes,
                           axis_cache, separated)
    assert candidates == np.count_nonzero(~separated)
    assert np.array_equal(separated, axis_cache != NO_AXIS)
    directions = rng.normal(size=(1500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    overlapping_found = 0
    for p, (i, a, j, b) in enumerate(pairs):
        rot_i = quaternion_to_matrix(quaternion[i])
        rot_j = quaternion_to_matrix(quaternion[j])
        rot_a, centre_a = element_pose(table, position[i], rot_i, a)
        rot_b, centre_b = element_pose(table, position[j], rot_j, b)
        inside = min(
            _min_shape_value_of_surface_samples(directions, table.elem_params[a], rot_a, centre_a,
                                                table.elem_params[b], rot_b, centre_b),
            _min_shape_value_of_surface_samples(directions, table.elem_params[b], rot_b, centre_b,
                                                table.elem_params[a], rot_a, centre_a))
        if separated[p]:
            assert inside >= 0.0, (p, inside)
        overlapping_found += inside < 0.0
        # The sweep's posed boxes agree with the single-pair test on numpy poses.
        mid_a = 0.5 * (table.elem_box_lo[a] + table.elem_box_hi[a])
        mid_b = 0.5 * (table.elem_box_lo[b] + table.elem_box_hi[b])
        axis = obb_separating_axis(rot_a, centre_a + rot_a @ mid_a,
                                   0.5 * (table.elem_box_hi[a] - table.elem_box_lo[a]),
                                   rot_b, centre_b + rot_b @ mid_b,
                                   0.5 * (table.elem_box_hi[b] - table.elem_box_lo[b]), NO_AXIS)
        if support_axes:  # box-separated pairs stay separated; the rest may be caught by support
            assert separated[p] >= (axis != NO_AXIS)
        else:
            assert (axis != NO_AXIS) == separated[p]
    # The scene has both outcomes, so the implication is not tested vacuously.
    assert overlapping_found > 10 and np.count_nonzero(separated) > 10
    if support_axes:
        assert np.any(axis_cache >= SUPPORT_AXIS)  # the support stage did separate some
        # A second sweep from the filled cache gives the same verdicts.
        again = np.zeros_like(separated)
        obb_sweep(pairs, position, quaternion, table.elem_params, table.elem_offset, table.elem_quat,
                  table.elem_box_lo, table.elem_box_hi, support_axes, axis_cache, again)
        assert np.array_equal(again, separated)
