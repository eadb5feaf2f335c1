"""Separating-axis screens: the box test exact against a linear program; every screen never
separates touching shapes, and its gap never exceeds their distance."""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from scipy.optimize import linprog, minimize

from pardem.contact.obb import (BOX_REACH, EXACT_REACH, N_AXES, NO_AXIS, ORIGIN_LINE,
                                ROUNDED_REACH, SCREEN_BOXES, SCREEN_EXACT, SCREEN_ROUNDED,
                                SCREEN_SWEEP, axis_gap, direction_gap, obb_sweep,
                                separating_axis)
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


def box_distance(rot_i, centre_i, half_i, rot_j, centre_j, half_j):
    """Euclidean distance of two posed boxes (a convex QP in the box coordinates)."""
    def gap(u):
        return centre_j + rot_j @ u[3:] - centre_i - rot_i @ u[:3]
    result = minimize(lambda u: gap(u) @ gap(u), np.zeros(6), jac=lambda u: 2 * np.concatenate(
        [-rot_i.T @ gap(u), rot_j.T @ gap(u)]), bounds=[(-h, h) for h in (*half_i, *half_j)],
        method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12})
    return np.sqrt(result.fun)


def box_pair(rng, kind):
    """Two posed boxes as element parameters (a box [-r-, r+] about each element origin,
    off-centre like a poly-superquadric's) and as (axes, centre, half extents)."""
    params = []
    for _ in range(2):
        plus, minus = rng.uniform(0.05, 1.0, size=3), rng.uniform(0.05, 1.0, size=3)
        params.append(np.array([plus[0], minus[0], plus[1], minus[1], plus[2], minus[2], 4.0, 4.0]))
    rot_i = random_rotation(rng)
    if kind == "random":
        rot_j = random_rotation(rng)
    elif kind == "parallel":  # every edge cross product of equal frames is degenerate
        rot_j = rot_i.copy()
    else:  # a quarter turn about one axis: some edge pairs parallel, some not
        quarter = quaternion_to_matrix([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
        rot_j = rot_i @ quarter
    origin_i = rng.uniform(-0.2, 0.2, size=3)
    direction = rng.normal(size=3)
    origin_j = origin_i + direction / np.linalg.norm(direction) * rng.uniform(0.2, 2.5)
    boxes = []
    for p, rot, origin in ((params[0], rot_i, origin_i), (params[1], rot_j, origin_j)):
        lo, hi = -p[1:6:2], p[0:6:2]
        boxes += [rot, origin + rot @ (0.5 * (lo + hi)), 0.5 * (hi - lo)]
    return (params[0], rot_i, origin_i, params[1], rot_j, origin_j), boxes


def screen(elements, reach, cached=NO_AXIS, n_axes=N_AXES, min_gap=0.0):
    p_i, rot_i, origin_i, p_j, rot_j, origin_j = elements
    return separating_axis(p_i, rot_i, p_j, rot_j, origin_j - origin_i, cached, n_axes, reach,
                           min_gap, np.zeros(3))


@pytest.mark.parametrize("kind", ["random", "parallel", "quarter_turn"])
def test_box_reach_matches_linear_program(kind):
    rng = np.random.default_rng({"random": 0, "parallel": 1, "quarter_turn": 2}[kind])
    seen = {True: 0, False: 0}
    for _ in range(300):
        elements, boxes = box_pair(rng, kind)
        depth = largest_inset(*boxes)
        if abs(depth) < 1e-7:
            continue  # touching to LP accuracy: either answer is right
        axis, gap = screen(elements, BOX_REACH)
        assert (axis != NO_AXIS) == (depth < 0.0), (depth, axis)
        seen[axis != NO_AXIS] += 1
        # Any cached axis gives the same verdict; a separating cached axis is kept.
        for cached in range(N_AXES):
            again, _ = screen(elements, BOX_REACH, cached)
            assert (again != NO_AXIS) == (axis != NO_AXIS)
        if axis != NO_AXIS:
            assert screen(elements, BOX_REACH, axis)[0] == axis
            # the gap is a lower bound of the boxes' distance
            assert 0.0 < gap <= box_distance(*boxes) + 1e-7
            # and a larger min_gap is not met on that axis
            assert screen(elements, BOX_REACH, axis, min_gap=gap * (1 + 1e-9))[0] != axis
        # the rounded boxes lie inside the boxes: they separate whatever the boxes do
        if axis != NO_AXIS:
            assert screen(elements, ROUNDED_REACH)[0] != NO_AXIS
    assert seen[True] > 50 and seen[False] > 50


def test_touching_faces_are_not_separated():
    cube = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 4.0, 4.0])
    rot = np.eye(3)
    touching = (cube, rot, np.zeros(3), cube, rot, np.array([1.0, 0.3, 0.0]))
    apart = (cube, rot, np.zeros(3), cube, rot, np.array([1.0 + 1e-9, 0.3, 0.0]))
    assert screen(touching, BOX_REACH)[0] == NO_AXIS
    axis, gap = screen(apart, BOX_REACH)
    assert axis == 0 and gap == pytest.approx(1e-9, rel=1e-2)  # less the 1e-12 slack
    # the rounded boxes are the true faces along the face normals: the same verdicts
    assert screen(touching, ROUNDED_REACH)[0] == NO_AXIS
    assert screen(apart, ROUNDED_REACH)[0] == 0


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


SCREENS = [SCREEN_BOXES, SCREEN_ROUNDED, SCREEN_SWEEP, SCREEN_EXACT]


def mixed_bed(rng, n=40):
    shapes = [
        Superquadric(0.5, 0.5, 0.75, 4.0, 4.0),
        PolySuperquadric(plus=(0.6, 0.4, 0.7), minus=(0.3, 0.5, 0.35), n1=3.0, n2=5.0),
        MultiSuperquadric((
            Element(Superquadric(0.4, 0.3, 0.3, 2.0, 2.0), offset=(0.35, 0.0, 0.0)),
            Element(PolySuperquadric(plus=(0.3, 0.3, 0.5), minus=(0.2, 0.3, 0.2), n1=4.0, n2=2.0),
                    offset=(-0.3, 0.1, 0.0), orientation=(np.cos(0.4), 0.0, np.sin(0.4), 0.0)),
        )),
        Superquadric(0.3, 0.45, 0.6, 8.0, 3.5),
    ]
    table = ShapeTable.from_shapes(shapes)
    body_shape = rng.integers(0, len(shapes), size=n)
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
    return table, position, quaternion, pairs


def run_screen(table, position, quaternion, pairs, which, axis_cache=None):
    if axis_cache is None:
        axis_cache = np.full(len(pairs), NO_AXIS, dtype=np.int64)
    separated = np.zeros(len(pairs), dtype=np.bool_)
    candidates = obb_sweep(pairs, position, quaternion, table.elem_params, table.elem_offset,
                           table.elem_quat, which, axis_cache, separated)
    assert candidates == np.count_nonzero(~separated)
    assert np.array_equal(separated, axis_cache != NO_AXIS)
    return separated, axis_cache


def test_screens_never_separate_touching_shapes_and_nest():
    rng = np.random.default_rng(7)
    table, position, quaternion, pairs = mixed_bed(rng)
    verdicts = {which: run_screen(table, position, quaternion, pairs, which) for which in SCREENS}
    directions = rng.normal(size=(1500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    overlapping = np.zeros(len(pairs), dtype=bool)
    for p, (i, a, j, b) in enumerate(pairs):
        rot_a, centre_a = element_pose(table, position[i], quaternion_to_matrix(quaternion[i]), a)
        rot_b, centre_b = element_pose(table, position[j], quaternion_to_matrix(quaternion[j]), b)
        overlapping[p] = min(
            _min_shape_value_of_surface_samples(directions, table.elem_params[a], rot_a, centre_a,
                                                table.elem_params[b], rot_b, centre_b),
            _min_shape_value_of_surface_samples(directions, table.elem_params[b], rot_b, centre_b,
                                                table.elem_params[a], rot_a, centre_a)) < 0.0
    # The scene has both outcomes, so the implication is not tested vacuously.
    assert np.count_nonzero(overlapping) > 10
    for which, (separated, _) in verdicts.items():
        assert not np.any(separated & overlapping), which
    boxes, rounded = verdicts[SCREEN_BOXES][0], verdicts[SCREEN_ROUNDED][0]
    sweep, exact = verdicts[SCREEN_SWEEP][0], verdicts[SCREEN_EXACT][0]
    # each screen separates whatever the one before does, and strictly more pairs
    assert np.all(rounded >= boxes) and np.all(sweep >= rounded) and np.all(exact >= rounded)
    assert np.count_nonzero(boxes) > 10
    assert np.count_nonzero(rounded) > np.count_nonzero(boxes)
    assert np.count_nonzero(sweep) > np.count_nonzero(rounded)
    assert np.any(verdicts[SCREEN_SWEEP][1] == ORIGIN_LINE)
    # A second sweep from the filled cache gives the same verdicts.
    for which, (separated, cache) in verdicts.items():
        again, _ = run_screen(table, position, quaternion, pairs, which, cache.copy())
        assert np.array_equal(again, separated)


def _surface_samples(params, origin, rot, count, rng):
    """World points on the element surface (radial bisection on F along random rays)."""
    directions = rng.standard_normal((count, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    points = np.empty((count, 3))
    for k, d in enumerate(directions):
        lo, hi = 0.0, 10.0 * max(params[:6])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if shape_function(params, *(mid * d)) < 0.0:
                lo = mid
            else:
                hi = mid
        points[k] = origin + rot @ (lo * d)
    return points


@pytest.mark.parametrize("seed", range(6))
def test_gaps_never_exceed_the_true_distance(seed):
    """Every axis's gap, with every reach, and direction_gap along a random direction, is
    at most the sampled distance of the two surfaces (which is at least the true one)."""
    rng = np.random.default_rng(seed)
    n1, n2 = rng.uniform(2, 8, size=2)
    if seed % 3 == 0:
        n1 = n2 = [4.0, 2.0, 8.0][seed // 3]  # the square-root bounds
    p_i = np.array([1.0, 1.0, 0.7, 0.7, 1.5, 1.5, n1, n2])
    p_j = np.array([0.8, 1.2, 1.0, 0.6, 0.9, 0.9, n2, n1])
    rot_i = quaternion_to_matrix(rng.standard_normal(4))
    rot_j = quaternion_to_matrix(rng.standard_normal(4))
    origin_i = np.zeros(3)
    direction = rng.standard_normal(3)
    direction /= np.linalg.norm(direction)
    origin_j = direction * rng.uniform(3.2, 5.0)
    a = _surface_samples(p_i, origin_i, rot_i, 1500, rng)
    b = _surface_samples(p_j, origin_j, rot_j, 1500, rng)
    sampled = np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2))
    point = np.zeros(3)
    gap = direction_gap(p_i, origin_i, rot_i, p_j, origin_j, rot_j, *direction, point)
    assert gap <= sampled
    # and it is a useful bound: well above zero for these well-separated pairs
    assert gap > 0.0 or sampled < 0.5
    for axis in range(N_AXES + 1):
        gaps = [axis_gap(axis, p_i, rot_i, p_j, rot_j, origin_j - origin_i, reach, point)
                for reach in (BOX_REACH, ROUNDED_REACH, EXACT_REACH)]
        assert gaps[0] <= gaps[1] * (1 + 1e-12) + 1e-15 <= gaps[2] * (1 + 1e-12) + 2e-15
        assert gaps[2] <= sampled
    assert axis_gap(ORIGIN_LINE, p_i, rot_i, p_j, rot_j, origin_j - origin_i, EXACT_REACH,
                    point) == pytest.approx(gap, rel=1e-11)  # less the 1e-12 slack
