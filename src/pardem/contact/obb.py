"""Oriented-bounding-box separating-axis test per element pair (Gottschalk 1996).

Each element's box is its tight box [elem_box_lo, elem_box_hi] in the element's own
frame (off-centre for a poly-superquadric), posed in the world by the body pose and
the element's offset and orientation in the body. Axis indices:

    0-2   face normals of box i (element i's own x, y, z)
    3-5   face normals of box j
    6-14  edge cross products  axis_i[a] x axis_j[b]  at 6 + 3 a + b

Cross products of (nearly) parallel edges are skipped: they are degenerate and the
face normals already cover that case. A pair is separated only when some axis shows a
strict gap, so boxes that touch or intersect are never separated.

Boxes of blocky-but-rounded elements stick out at the corners (n = 4: the box corner
is 30% further out than the surface), so in a packed bed many non-touching pairs have
overlapping boxes. `obb_sweep(..., support_axes=k)` then tries the line between the
element origins and then the same 15 axes (the first k of these 16) with the elements'
exact support functions (kernels.support_point; exact for the convex shapes n1, n2 >= 2):
separated when L . (o_j - o_i) > h_i(L) + h_j(-L). Those axes are cached as
SUPPORT_AXIS + k (k = 15: the centre line). Still conservative: a touching pair is never
separated. The contact sweep (forces.sweep) uses the boxes and the centre line.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from pardem.contact.narrow import pose_element
from pardem.jit import kernel
from pardem.shapes.kernels import support_point
from pardem.shapes.quaternion import quat_to_matrix

NO_AXIS = -1
N_AXES = 15
SUPPORT_AXIS = N_AXES  # SUPPORT_AXIS + k: axis k (k = N_AXES: centre line) on true shapes
N_SUPPORT_AXES = N_AXES + 1
# |axis_i x axis_j|^2 below this (unit axes; about 1e-6 rad) counts as parallel.
PARALLEL_TOL = 1e-12


@kernel(inline="always")
def _gap_on_axis(axis_index, rot_i, half_i, rot_j, half_j, centre_gap):
    """Gap (> 0: separated) of the two boxes along one axis, scaled by |axis|.

    Returns -1.0 for a skipped degenerate cross product.
    """
    lx = 0.0
    ly = 0.0
    lz = 0.0
    if axis_index < 3:
        lx = rot_i[0, axis_index]
        ly = rot_i[1, axis_index]
        lz = rot_i[2, axis_index]
    elif axis_index < 6:
        lx = rot_j[0, axis_index - 3]
        ly = rot_j[1, axis_index - 3]
        lz = rot_j[2, axis_index - 3]
    else:
        a = (axis_index - 6) // 3
        b = (axis_index - 6) % 3
        ax, ay, az = rot_i[0, a], rot_i[1, a], rot_i[2, a]
        bx, by, bz = rot_j[0, b], rot_j[1, b], rot_j[2, b]
        lx = ay * bz - az * by
        ly = az * bx - ax * bz
        lz = ax * by - ay * bx
        if lx * lx + ly * ly + lz * lz < PARALLEL_TOL:
            return -1.0
    reach = 0.0
    for k in range(3):
        reach += half_i[k] * abs(rot_i[0, k] * lx + rot_i[1, k] * ly + rot_i[2, k] * lz)
        reach += half_j[k] * abs(rot_j[0, k] * lx + rot_j[1, k] * ly + rot_j[2, k] * lz)
    distance = abs(centre_gap[0] * lx + centre_gap[1] * ly + centre_gap[2] * lz)
    # The relative slack keeps round-off from separating boxes that just touch.
    return distance - reach * (1.0 + 1e-12)


@njit(cache=True)
def obb_separating_axis(rot_i, centre_i, half_i, rot_j, centre_j, half_j, cached_axis):
    """Index of a separating axis of two posed boxes, or NO_AXIS if they intersect.

    rot: box axes as columns (world), centre: world box centre, half: half extents.
    The cached axis, if any, is tried first (it usually still separates next step).
    """
    centre_gap = np.empty(3)
    for d in range(3):
        centre_gap[d] = centre_j[d] - centre_i[d]
    return box_separating_axis(rot_i, half_i, rot_j, half_j, centre_gap, cached_axis)


@kernel(inline="always")
def box_separating_axis(rot_i, half_i, rot_j, half_j, centre_gap, cached_axis):
    if 0 <= cached_axis < N_AXES:
        if _gap_on_axis(cached_axis, rot_i, half_i, rot_j, half_j, centre_gap) > 0.0:
            return cached_axis
    for axis in range(N_AXES):
        if axis != cached_axis:
            if _gap_on_axis(axis, rot_i, half_i, rot_j, half_j, centre_gap) > 0.0:
                return axis
    return NO_AXIS


@kernel
def _axis_vector(axis_index, rot_i, rot_j, origin_gap, out):
    """Axis k of the box family (see the module doc), or the origin line for k = 15."""
    if axis_index < 3:
        for d in range(3):
            out[d] = rot_i[d, axis_index]
    elif axis_index < 6:
        for d in range(3):
            out[d] = rot_j[d, axis_index - 3]
    elif axis_index < N_AXES:
        a = (axis_index - 6) // 3
        b = (axis_index - 6) % 3
        out[0] = rot_i[1, a] * rot_j[2, b] - rot_i[2, a] * rot_j[1, b]
        out[1] = rot_i[2, a] * rot_j[0, b] - rot_i[0, a] * rot_j[2, b]
        out[2] = rot_i[0, a] * rot_j[1, b] - rot_i[1, a] * rot_j[0, b]
    else:
        for d in range(3):
            out[d] = origin_gap[d]


@kernel
def _support_gap(axis_index, params_i, rot_i, params_j, rot_j, origin_gap, axis, local, point):
    """Gap of the true element shapes along one axis (> 0: separated), scaled by |axis|."""
    _axis_vector(axis_index, rot_i, rot_j, origin_gap, axis)
    norm2 = axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]
    if norm2 < PARALLEL_TOL * (1.0 if axis_index < N_AXES else
                               origin_gap[0] ** 2 + origin_gap[1] ** 2 + origin_gap[2] ** 2):
        return -1.0
    along = axis[0] * origin_gap[0] + axis[1] * origin_gap[1] + axis[2] * origin_gap[2]
    sign = 1.0 if along >= 0.0 else -1.0
    # h_i(L) with L = sign * axis, in element i's frame; then h_j(-L).
    reach = 0.0
    for side in range(2):
        rot = rot_i if side == 0 else rot_j
        params = params_i if side == 0 else params_j
        direction = sign if side == 0 else -sign
        for c in range(3):
            local[c] = direction * (rot[0, c] * axis[0] + rot[1, c] * axis[1] + rot[2, c] * axis[2])
        support_point(params, local[0], local[1], local[2], point)
        reach += local[0] * point[0] + local[1] * point[1] + local[2] * point[2]
    return abs(along) - reach * (1.0 + 1e-12)


@kernel
def _support_separating_axis(params_i, rot_i, params_j, rot_j, origin_gap, cached_axis,
                             n_axes, axis, local, point):
    """SUPPORT_AXIS + k of a separating axis of the true shapes among the first n_axes
    (centre line first), or NO_AXIS."""
    cached = cached_axis - SUPPORT_AXIS
    if 0 <= cached < N_SUPPORT_AXES:
        if _support_gap(cached, params_i, rot_i, params_j, rot_j, origin_gap, axis, local, point) > 0.0:
            return cached_axis
    # The centre line first: for near-contact pairs it is the most likely separator.
    for k in range(n_axes):
        candidate = N_AXES if k == 0 else k - 1
        if candidate != cached:
            if _support_gap(candidate, params_i, rot_i, params_j, rot_j, origin_gap, axis, local,
                            point) > 0.0:
                return SUPPORT_AXIS + candidate
    return NO_AXIS


@kernel(inline="always")
def pose_element_box(body_rot, position, elem_rot, offset, box_lo, box_hi, rot_out, origin_out,
                     centre_out, half_out):
    """World axes, origin, box centre and half extents of one element."""
    pose_element(body_rot, position, elem_rot, offset, rot_out, origin_out)
    box_in_world(rot_out, origin_out, box_lo, box_hi, centre_out, half_out)


@kernel(inline="always")
def box_in_world(rot, origin, box_lo, box_hi, centre_out, half_out):
    """World centre and half extents of an element's own-frame box [box_lo, box_hi],
    the element posed at origin with axes rot."""
    for d in range(3):
        half_out[d] = 0.5 * (box_hi[d] - box_lo[d])
    for d in range(3):
        centre_out[d] = origin[d]
        for c in range(3):
            centre_out[d] += rot[d, c] * 0.5 * (box_lo[c] + box_hi[c])


@njit(cache=True)
def obb_sweep(element_pairs, position, quaternion, elem_params, elem_offset, elem_quat,
              elem_box_lo, elem_box_hi, support_axes, axis_cache, separated):
    """Separating-axis test of every element pair; writes separated[p] and the cache.

    element_pairs (P, 4) [row_i, elem_i, row_j, elem_j]; axis_cache (P,) int64 is read
    as the first axis to try and overwritten with the separating axis or NO_AXIS.
    support_axes: how many of the true-shape support axes to try when the boxes overlap
    (0: boxes only; 1: the centre line; N_SUPPORT_AXES: all).
    Returns the number of pairs not separated (candidates for the narrow phase).
    """
    n_rows = position.shape[0]
    n_elem = elem_quat.shape[0]
    body_rot = np.empty((n_rows, 3, 3))
    for i in range(n_rows):
        quat_to_matrix(quaternion[i], body_rot[i])
    elem_rot = np.empty((n_elem, 3, 3))
    for e in range(n_elem):
        quat_to_matrix(elem_quat[e], elem_rot[e])
    rot_i = np.empty((3, 3))
    rot_j = np.empty((3, 3))
    origin_i = np.empty(3)
    origin_j = np.empty(3)
    centre_i = np.empty(3)
    centre_j = np.empty(3)
    half_i = np.empty(3)
    half_j = np.empty(3)
    centre_gap = np.empty(3)
    origin_gap = np.empty(3)
    axis = np.empty(3)
    local = np.empty(3)
    point = np.empty(3)
    candidates = 0
    for p in range(element_pairs.shape[0]):
        i = element_pairs[p, 0]
        a = element_pairs[p, 1]
        j = element_pairs[p, 2]
        b = element_pairs[p, 3]
        pose_element_box(body_rot[i], position[i], elem_rot[a], elem_offset[a], elem_box_lo[a],
                      elem_box_hi[a], rot_i, origin_i, centre_i, half_i)
        pose_element_box(body_rot[j], position[j], elem_rot[b], elem_offset[b], elem_box_lo[b],
                      elem_box_hi[b], rot_j, origin_j, centre_j, half_j)
        for d in range(3):
            centre_gap[d] = centre_j[d] - centre_i[d]
            origin_gap[d] = origin_j[d] - origin_i[d]
        cached = axis_cache[p]
        found = NO_AXIS
        # A cached support axis is retried before the boxes: it separated last step.
        if support_axes > 0 and cached >= SUPPORT_AXIS:
            found = _support_separating_axis(elem_params[a], rot_i, elem_params[b], rot_j,
                                             origin_gap, cached, support_axes, axis, local, point)
            if found == NO_AXIS:
                found = box_separating_axis(rot_i, half_i, rot_j, half_j, centre_gap, NO_AXIS)
        else:
            found = box_separating_axis(rot_i, half_i, rot_j, half_j, centre_gap, cached)
            if support_axes > 0 and found == NO_AXIS:
                found = _support_separating_axis(elem_params[a], rot_i, elem_params[b], rot_j,
                                                 origin_gap, NO_AXIS, support_axes, axis, local,
                                                 point)
        axis_cache[p] = found
        separated[p] = found != NO_AXIS
        if found == NO_AXIS:
            candidates += 1
    return candidates
