"""Python entry points to the narrow phase: `pardem.contacts(...)` and ElementPairBatch.

Both build the arrays of `narrow_phase_sweep` and call it, so they run exactly the
kernels the simulation runs.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pardem.contact.narrow import (
    DEFAULT_DISTANCE_MIN_BLOCKINESS,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_MORPH_STEPS,
    DEFAULT_TOLERANCE,
    narrow_phase_sweep,
)
from pardem.shapes import massprops
from pardem.shapes.quaternion import normalise_quaternion, quaternion_to_matrix
from pardem.shapes.table import ShapeTable, kernel_array


@dataclass(frozen=True)
class Contact:
    """One element-pair contact. normal is unit, from element i towards element j.

    status: narrow.STATUS_* (0 converged); iterations: Newton iterations spent.
    """

    overlap: float
    normal: np.ndarray
    point: np.ndarray
    element_i: int
    element_j: int
    status: int = 0
    iterations: int = 0


def element_equal_radius(params) -> float:
    """Radius of the sphere with the element's volume (seed Eqs. 14-15, R_i)."""
    volume = massprops.element_moments(np.asarray(params, dtype=np.float64))[0]
    return massprops.equal_volume_radius(volume)


@dataclass
class ElementPairBatch:
    """P independent element pairs, each element placed as its own body (offset 0).

    params_i/j (P, 8), origin_i/j (P, 3), quat_i/j (P, 4). Keeps the warm-start arrays
    between `solve` calls, as the contact history does in a run.
    """

    params_i: np.ndarray
    origin_i: np.ndarray
    quat_i: np.ndarray
    params_j: np.ndarray
    origin_j: np.ndarray
    quat_j: np.ndarray
    tolerance: float = DEFAULT_TOLERANCE
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    morph_steps: int = DEFAULT_MORPH_STEPS
    distance_min_blockiness: float = DEFAULT_DISTANCE_MIN_BLOCKINESS
    arrays: dict = field(init=False, repr=False)

    def __post_init__(self) -> None:
        P = len(self.params_i)
        f64 = lambda a, shape: np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(shape))
        params = np.concatenate([f64(self.params_i, (P, 8)), f64(self.params_j, (P, 8))])
        radii = {}
        equal = np.array([radii.setdefault(tuple(p), element_equal_radius(p)) for p in params])
        quats = np.concatenate([f64(self.quat_i, (P, 4)), f64(self.quat_j, (P, 4))])
        quats /= np.linalg.norm(quats, axis=1)[:, None]
        self.arrays = dict(
            pair_body_i=np.arange(P, dtype=np.int64),
            pair_body_j=np.arange(P, 2 * P, dtype=np.int64),
            position=np.concatenate([f64(self.origin_i, (P, 3)), f64(self.origin_j, (P, 3))]),
            quaternion=np.ascontiguousarray(quats),
            elem_params=np.ascontiguousarray(params),
            elem_offset=np.zeros((2 * P, 3)),
            elem_quat=np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (2 * P, 1)),
            elem_equal_radius=equal,
            warm_point=np.zeros((P, 3)),
            warm_lambda=np.zeros(P),
            warm_valid=np.zeros(P, dtype=np.int64),
            overlap=np.zeros(P),
            normal=np.zeros((P, 3)),
            point=np.zeros((P, 3)),
            status=np.zeros(P, dtype=np.int64),
            iterations=np.zeros(P, dtype=np.int64),
        )

    def move(self, origin_i=None, quat_i=None, origin_j=None, quat_j=None) -> None:
        """New poses for the same pairs (warm starts kept)."""
        P = len(self.params_i)
        a = self.arrays
        for value, rows, key in ((origin_i, slice(0, P), "position"), (origin_j, slice(P, 2 * P), "position"),
                                 (quat_i, slice(0, P), "quaternion"), (quat_j, slice(P, 2 * P), "quaternion")):
            if value is not None:
                value = np.asarray(value, dtype=np.float64)
                if key == "quaternion":
                    value = value / np.linalg.norm(value, axis=1)[:, None]
                a[key][rows] = value

    def forget(self) -> None:
        """Drop the warm starts: the next solve is cold for every pair."""
        self.arrays["warm_valid"][:] = 0

    def solve(self) -> dict:
        """Run narrow_phase_sweep; returns the arrays (overlap, normal, point, status, iterations, ...)."""
        a = self.arrays
        narrow_phase_sweep(
            a["pair_body_i"], a["pair_body_j"], a["pair_body_i"], a["pair_body_j"],
            a["position"], a["quaternion"],
            a["elem_params"], a["elem_offset"], a["elem_quat"], a["elem_equal_radius"],
            a["warm_point"], a["warm_lambda"], a["warm_valid"],
            a["overlap"], a["normal"], a["point"], a["status"], a["iterations"],
            float(self.tolerance), int(self.max_iterations), int(self.morph_steps), float(self.distance_min_blockiness),
        )
        return a


def contacts(
    shape_i,
    position_i,
    orientation_i,
    shape_j,
    position_j,
    orientation_j,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    morph_steps: int = DEFAULT_MORPH_STEPS,
) -> list[Contact]:
    """All touching element pairs of two bodies (docs/interface.md, Python API).

    Shapes are Superquadric / PolySuperquadric (one element) or MultiSuperquadric
    (several); position is the centre of mass, orientation (w, x, y, z). Element pairs
    whose bounding spheres are apart are skipped (they cannot touch); every other pair
    is solved cold by narrow_phase_sweep. Returns the pairs with overlap > 0, in
    (element_i, element_j) order.
    """
    table = ShapeTable.from_shapes([shape_i, shape_j])
    n_i = len(shape_i.elements)
    position = np.array([position_i, position_j], dtype=np.float64).reshape(2, 3)
    quaternion = np.array([normalise_quaternion(orientation_i), normalise_quaternion(orientation_j)])
    rotation = [quaternion_to_matrix(q) for q in quaternion]
    centres = [position[b] + rotation[b] @ table.elem_offset[e]
               for b, elems in ((0, range(n_i)), (1, range(n_i, table.n_elements))) for e in elems]
    pairs = [(ei, ej) for ei in range(n_i) for ej in range(n_i, table.n_elements)
             if np.linalg.norm(centres[ej] - centres[ei]) <= table.elem_bound_radius[ei] + table.elem_bound_radius[ej]]
    if not pairs:
        return []
    P = len(pairs)
    elem_i = np.array([p[0] for p in pairs], dtype=np.int64)
    elem_j = np.array([p[1] for p in pairs], dtype=np.int64)
    overlap, normal, point = np.zeros(P), np.zeros((P, 3)), np.zeros((P, 3))
    status, iterations = np.zeros(P, dtype=np.int64), np.zeros(P, dtype=np.int64)
    narrow_phase_sweep(
        np.zeros(P, dtype=np.int64), np.ones(P, dtype=np.int64), elem_i, elem_j,
        position, quaternion,
        kernel_array(table.elem_params), kernel_array(table.elem_offset),
        kernel_array(table.elem_quat), kernel_array(table.elem_equal_radius),
        np.zeros((P, 3)), np.zeros(P), np.zeros(P, dtype=np.int64),
        overlap, normal, point, status, iterations,
        float(tolerance), int(max_iterations), int(morph_steps), float(DEFAULT_DISTANCE_MIN_BLOCKINESS),
    )
    return [
        Contact(float(overlap[k]), normal[k].copy(), point[k].copy(), int(elem_i[k]), int(elem_j[k] - n_i),
                int(status[k]), int(iterations[k]))
        for k in range(P) if overlap[k] > 0.0
    ]
