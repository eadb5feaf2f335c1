"""Separating-axis screens of element pairs: boxes (Gottschalk 1996) rounded to the shapes.

Two convex elements are apart when, along some axis L, the gap between the projections
of their element origins exceeds the sum of their support functions,

    |L . (o_j - o_i)| > h_i(L) + h_j(-L),

and that excess over |L| is then a proven lower bound of their distance. Candidate axes,
by index:

    0-2   element i's own x, y, z (the face normals of its tight box)
    3-5   element j's own x, y, z
    6-14  edge cross products  axis_i[a] x axis_j[b]  at 6 + 3 a + b
    15    the line between the element origins (ORIGIN_LINE)

Cross products of (nearly) parallel edges are skipped: they are degenerate and the face
normals already cover that case. Three ways to take h (the `reach` argument):

    BOX_REACH      the tight box [-r-, r+] (a|L_x| + b|L_y| + c|L_z|): the classic OBB
                   test, exact for boxes
    ROUNDED_REACH  kernels.support_bound, between the true h and the box, square roots
                   only: a box with its corners rounded off towards the shape
    EXACT_REACH    kernels.support_point, the true h of the convex element (n1, n2 >= 2)

A box of a blocky-but-rounded element sticks out at the corners (n = 4: the corner is
30 % further out than the surface), so in a packed bed many non-touching pairs have
overlapping boxes; the rounded boxes catch most of them at the cost of the box test.
Every screen is conservative: a touching pair is never separated (a relative slack of
1e-12 keeps round-off from separating shapes that just touch).

The contact sweep (forces.sweep) screens a pair that did not touch last step with the
15 box axes at ROUNDED_REACH (its cached axis first) and then `origin_line_gap` on the
true shapes; the larger gap is the pair's separation budget. `obb_sweep(...,
SCREEN_SWEEP)` is that screen for tests and benchmarks.
"""
from __future__ import annotations

import numpy as np

from pardem.contact.narrow import pose_element
from pardem.jit import allocating, kernel
from pardem.shapes.kernels import support_bound, support_point
from pardem.shapes.quaternion import quat_to_matrix

NO_AXIS = -1
N_AXES = 15           # the box family 0-14
ORIGIN_LINE = N_AXES  # axis 15
# |axis_i x axis_j|^2 below this (unit axes; about 1e-6 rad) counts as parallel.
PARALLEL_TOL = 1e-12

BOX_REACH = 0
ROUNDED_REACH = 1
EXACT_REACH = 2

# obb_sweep's screens: the 15 box axes with box or rounded reach; the sweep's screen
# (rounded axes, then the origin line on the true shapes); all 16 axes on the true shapes.
SCREEN_BOXES = 0
SCREEN_ROUNDED = 1
SCREEN_SWEEP = 2
SCREEN_EXACT = 3


@kernel(inline="always")
def _reach(params, rot, lx, ly, lz, reach, point):
    """h(L) of an element posed with axes rot, for the world direction L (module doc)."""
    dx = rot[0, 0] * lx + rot[1, 0] * ly + rot[2, 0] * lz
    dy = rot[0, 1] * lx + rot[1, 1] * ly + rot[2, 1] * lz
    dz = rot[0, 2] * lx + rot[1, 2] * ly + rot[2, 2] * lz
    if reach == ROUNDED_REACH:
        return support_bound(params, dx, dy, dz)
    if reach == BOX_REACH:
        return ((params[0] if dx >= 0.0 else params[1]) * abs(dx)
                + (params[2] if dy >= 0.0 else params[3]) * abs(dy)
                + (params[4] if dz >= 0.0 else params[5]) * abs(dz))
    support_point(params, dx, dy, dz, point)
    return dx * point[0] + dy * point[1] + dz * point[2]


@kernel(inline="always")
def axis_gap(axis_index, params_i, rot_i, params_j, rot_j, origin_gap, reach, point):
    """Lower bound of the distance of the two elements from one axis (> 0: separated);
    -1.0 for a degenerate axis (parallel edges, coincident origins).

    rot: element axes as columns (world); origin_gap: o_j - o_i.
    """
    # Scalars only: with the axis returned by a helper as a tuple, or flipped as one,
    # the box screen took 3.5x as long (measured; benchmarks/README.md).
    lx = 0.0
    ly = 0.0
    lz = 0.0
    scale = 1.0
    if axis_index < 3:
        lx = rot_i[0, axis_index]
        ly = rot_i[1, axis_index]
        lz = rot_i[2, axis_index]
    elif axis_index < 6:
        lx = rot_j[0, axis_index - 3]
        ly = rot_j[1, axis_index - 3]
        lz = rot_j[2, axis_index - 3]
    elif axis_index < N_AXES:
        a = (axis_index - 6) // 3
        b = (axis_index - 6) % 3
        lx = rot_i[1, a] * rot_j[2, b] - rot_i[2, a] * rot_j[1, b]
        ly = rot_i[2, a] * rot_j[0, b] - rot_i[0, a] * rot_j[2, b]
        lz = rot_i[0, a] * rot_j[1, b] - rot_i[1, a] * rot_j[0, b]
    else:
        lx = origin_gap[0]
        ly = origin_gap[1]
        lz = origin_gap[2]
        scale = lx * lx + ly * ly + lz * lz
    norm2 = lx * lx + ly * ly + lz * lz
    if norm2 < PARALLEL_TOL * scale or norm2 == 0.0:
        return -1.0
    along = lx * origin_gap[0] + ly * origin_gap[1] + lz * origin_gap[2]
    sign = 1.0 if along >= 0.0 else -1.0
    span = (_reach(params_i, rot_i, sign * lx, sign * ly, sign * lz, reach, point)
            + _reach(params_j, rot_j, -sign * lx, -sign * ly, -sign * lz, reach, point))
    excess = abs(along) - span * (1.0 + 1e-12)
    if axis_index < 6 or excess <= 0.0:  # unit axes, or no conclusion: no division
        return excess
    return excess / np.sqrt(norm2)


@kernel(inline="always")
def separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis, n_axes, reach,
                    min_gap, point):
    """(axis, gap): the first of axes 0 .. n_axes-1 (the cached one tried first: it
    usually still separates next step) along which the elements are more than min_gap
    (>= 0) apart, and the distance bound it gives; (NO_AXIS, 0.0) if none is.
    point: float64[3] scratch."""
    # one loop, the cached axis as its first turn: axis_gap is inlined once, not twice
    first = cached_axis if 0 <= cached_axis < n_axes else NO_AXIS
    for turn in range(n_axes + 1):
        axis = first if turn == 0 else turn - 1
        if axis == NO_AXIS or (turn > 0 and axis == first):
            continue
        gap = axis_gap(axis, params_i, rot_i, params_j, rot_j, origin_gap, reach, point)
        if gap > min_gap:
            return axis, gap
    return NO_AXIS, 0.0


# The screens as called functions (not inlined): each compiles once, not once per caller
# and unrolled into it, which nearly doubled the default scene's cold start.
@kernel
def box_separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis, point):
    """separating_axis on the 15 box axes with the tight boxes."""
    return separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis, N_AXES,
                           BOX_REACH, 0.0, point)


@kernel
def rounded_separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis,
                            min_gap, point):
    """separating_axis on the 15 box axes with the rounded boxes: the contact sweep's and
    insertion's screen."""
    return separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis, N_AXES,
                           ROUNDED_REACH, min_gap, point)


@kernel
def exact_separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis, point):
    """separating_axis on all 16 axes with the true shapes."""
    return separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis,
                           N_AXES + 1, EXACT_REACH, 0.0, point)


@kernel(inline="always")
def direction_gap(params_i, origin_i, rot_i, params_j, origin_j, rot_j, ux, uy, uz, point):
    """The true shapes' gap along the unit direction u, from i towards j: a proven lower
    bound of their distance (<= 0: no conclusion). point: float64[3] scratch."""
    along = (ux * (origin_j[0] - origin_i[0]) + uy * (origin_j[1] - origin_i[1])
             + uz * (origin_j[2] - origin_i[2]))
    return (along - _reach(params_i, rot_i, ux, uy, uz, EXACT_REACH, point)
            - _reach(params_j, rot_j, -ux, -uy, -uz, EXACT_REACH, point))


@kernel(inline="always")
def origin_line_gap(params_i, origin_i, rot_i, params_j, origin_j, rot_j, point):
    """direction_gap along the line between the element origins (0.0 if they coincide)."""
    gx = origin_j[0] - origin_i[0]
    gy = origin_j[1] - origin_i[1]
    gz = origin_j[2] - origin_i[2]
    length = np.sqrt(gx * gx + gy * gy + gz * gz)
    if length == 0.0:
        return 0.0
    return direction_gap(params_i, origin_i, rot_i, params_j, origin_j, rot_j, gx / length,
                         gy / length, gz / length, point)


@allocating
def obb_sweep(element_pairs, position, quaternion, elem_params, elem_offset, elem_quat, screen,
              axis_cache, separated):
    """One screen (SCREEN_*) of every element pair; writes separated[p] and the cache.

    element_pairs (P, 4) [row_i, elem_i, row_j, elem_j]; axis_cache (P,) int64 is read
    as the first axis to try and overwritten with the separating axis or NO_AXIS
    (SCREEN_SWEEP: ORIGIN_LINE when only the origin line separates).
    Returns the number of pairs not separated (candidates for the narrow phase).
    """
    body_rot = np.empty((position.shape[0], 3, 3))
    for i in range(position.shape[0]):
        quat_to_matrix(quaternion[i], body_rot[i])
    elem_rot = np.empty((elem_quat.shape[0], 3, 3))
    for e in range(elem_quat.shape[0]):
        quat_to_matrix(elem_quat[e], elem_rot[e])
    scratch = np.empty((10, 3))
    return _screen_pairs(element_pairs, position, body_rot, elem_params, elem_offset, elem_rot,
                         screen, axis_cache, separated, scratch)


@kernel
def _screen_pairs(element_pairs, position, body_rot, elem_params, elem_offset, elem_rot, screen,
                  axis_cache, separated, scratch):
    rot_i = scratch[0:3]
    rot_j = scratch[3:6]
    origin_i = scratch[6]
    origin_j = scratch[7]
    origin_gap = scratch[8]
    point = scratch[9]
    candidates = 0
    for p in range(element_pairs.shape[0]):
        i, a = element_pairs[p, 0], element_pairs[p, 1]
        j, b = element_pairs[p, 2], element_pairs[p, 3]
        pose_element(body_rot[i], position[i], elem_rot[a], elem_offset[a], rot_i, origin_i)
        pose_element(body_rot[j], position[j], elem_rot[b], elem_offset[b], rot_j, origin_j)
        for d in range(3):
            origin_gap[d] = origin_j[d] - origin_i[d]
        cached = axis_cache[p]
        if screen == SCREEN_EXACT:
            found, _ = exact_separating_axis(elem_params[a], rot_i, elem_params[b], rot_j,
                                             origin_gap, cached, point)
        elif screen == SCREEN_BOXES:
            found, _ = box_separating_axis(elem_params[a], rot_i, elem_params[b], rot_j,
                                           origin_gap, cached, point)
        else:
            found, _ = rounded_separating_axis(elem_params[a], rot_i, elem_params[b], rot_j,
                                               origin_gap, cached, 0.0, point)
            if (screen == SCREEN_SWEEP and found == NO_AXIS
                    and origin_line_gap(elem_params[a], origin_i, rot_i, elem_params[b], origin_j,
                                        rot_j, point) > 0.0):
                found = ORIGIN_LINE
        axis_cache[p] = found
        separated[p] = found != NO_AXIS
        if found == NO_AXIS:
            candidates += 1
    return candidates
