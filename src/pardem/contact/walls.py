"""Element against an infinite plane wall (and the planes of a box container).

A wall is a point w on the plane and the unit normal m pointing into the domain. For a
convex element the deepest point below the plane is its support point in direction -m
(pardem.shapes.kernels.support_point, closed form), s. With the signed distance
h = (s - w) . m the overlap is -h (> 0 touching); the contact normal, from the element
towards the wall, is -m; the contact point is the midpoint of s and its projection on
the plane, s + (overlap / 2) m (the same midpoint rule as the element pairs).
"""
from __future__ import annotations

import numpy as np

from pardem.contact.broad import ELEMENT_BITS
from pardem.contact.narrow import element_pose
from pardem.jit import allocating, kernel
from pardem.shapes.kernels import support_point


@kernel(inline="always")
def element_wall_contact(params, origin, rot, wall_point, wall_normal, own_buf, normal, point):
    """Overlap of one element (world origin, rotation) with a plane; writes normal, point."""
    # -m in the element's own frame: R^T (-m)
    dx = -(rot[0, 0] * wall_normal[0] + rot[1, 0] * wall_normal[1] + rot[2, 0] * wall_normal[2])
    dy = -(rot[0, 1] * wall_normal[0] + rot[1, 1] * wall_normal[1] + rot[2, 1] * wall_normal[2])
    dz = -(rot[0, 2] * wall_normal[0] + rot[1, 2] * wall_normal[1] + rot[2, 2] * wall_normal[2])
    support_point(params, dx, dy, dz, own_buf)
    height = 0.0
    for a in range(3):
        s = origin[a] + rot[a, 0] * own_buf[0] + rot[a, 1] * own_buf[1] + rot[a, 2] * own_buf[2]
        point[a] = s
        height += (s - wall_point[a]) * wall_normal[a]
    overlap = -height
    for a in range(3):
        normal[a] = -wall_normal[a]
        point[a] += 0.5 * overlap * wall_normal[a]
    return overlap


@kernel(inline="always")
def sphere_wall_contact(centre, radius, wall_point, wall_normal, normal, point):
    """element_wall_contact of a sphere in closed form: the deepest point is c - r m."""
    height = 0.0
    for a in range(3):
        height += (centre[a] - wall_point[a]) * wall_normal[a]
    overlap = radius - height
    for a in range(3):
        normal[a] = -wall_normal[a]
        point[a] = centre[a] - (radius - 0.5 * overlap) * wall_normal[a]
    return overlap


@allocating
def wall_sweep(
    cand_body,
    cand_elem,
    cand_wall,
    position,
    quaternion,
    elem_params,
    elem_offset,
    elem_quat,
    wall_point,
    wall_normal,
    overlap,
    normal,
    point,
):
    """Element-wall contacts of C candidates (body (C,), element row (C,), wall (C,) int64).

    position (N, 3) centre of mass, quaternion (N, 4); ShapeTable element arrays; walls
    wall_point (W, 3), wall_normal (W, 3) unit, into the domain. Outputs overlap (C,)
    (> 0 touching, < 0 the gap), normal (C, 3) = -wall normal, point (C, 3) world.
    """
    body_rot = np.zeros((3, 3))
    quat_buf = np.zeros(4)
    origin = np.zeros(3)
    rot = np.zeros((3, 3))
    own_buf = np.zeros(3)
    for k in range(cand_body.shape[0]):
        b = cand_body[k]
        e = cand_elem[k]
        element_pose(position[b], quaternion[b], elem_offset[e], elem_quat[e], body_rot, quat_buf, origin, rot)
        overlap[k] = element_wall_contact(elem_params[e], origin, rot, wall_point[cand_wall[k]], wall_normal[cand_wall[k]], own_buf, normal[k], point[k])


def box_walls(lo, hi, open_top: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Planes of the box [lo, hi] with normals into it: (points (W, 3), normals (W, 3)).

    Order: x-lo, x-hi, y-lo, y-hi, z-lo, z-hi; open_top drops z-hi (gravity along -z).
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
        raise ValueError(f"a box needs lo < hi in every coordinate, got {lo.tolist()} and {hi.tolist()}")
    points, normals = [], []
    for axis in range(3):
        for corner, sign in ((lo, 1.0), (hi, -1.0)):
            if open_top and axis == 2 and sign < 0:
                continue
            normal = np.zeros(3)
            normal[axis] = sign
            points.append(corner.copy())
            normals.append(normal)
    return np.ascontiguousarray(points), np.ascontiguousarray(normals)


@allocating
def wall_candidates(position, bound_radius, global_id, id_order, body_shape, shape_elem_start,
                    wall_point, wall_normal, skin):
    """(row, element, wall) of every element of a body whose bounding sphere is within
    `skin` of a wall, and its history key [id << ELEMENT_BITS | local element, wall],
    in key order (rows are taken in id order, id_order = argsort(global_id), then
    elements, then walls, so no sort follows). Rows are the owned bodies: walls act on
    each body on its owner's rank. The caller sorts in NumPy: a sort compiled here cost
    ~3 s of every cold start."""
    n = position.shape[0]
    walls = wall_point.shape[0]
    near = np.zeros((n, walls), dtype=np.bool_)
    count = 0
    for b in range(n):
        elements = shape_elem_start[body_shape[b] + 1] - shape_elem_start[body_shape[b]]
        for w in range(walls):
            height = 0.0
            for d in range(3):
                height += (position[b, d] - wall_point[w, d]) * wall_normal[w, d]
            if height < bound_radius[b] + skin:
                near[b, w] = True
                count += elements
    candidates = np.empty((count, 3), dtype=np.int64)
    keys = np.empty((count, 2), dtype=np.int64)
    k = 0
    for b in id_order:
        first = shape_elem_start[body_shape[b]]
        for local in range(shape_elem_start[body_shape[b] + 1] - first):
            for w in range(walls):
                if near[b, w]:
                    candidates[k, 0] = b
                    candidates[k, 1] = first + local
                    candidates[k, 2] = w
                    keys[k, 0] = (global_id[b] << ELEMENT_BITS) | local
                    keys[k, 1] = w
                    k += 1
    return candidates, keys
