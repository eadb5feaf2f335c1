"""ShapeTable: the scene's shapes flattened into fixed-dtype arrays for the Numba kernels.

Layout exactly as docs/internals.md ("Shape table"); row order follows the shape list
(index = shape id) and, within a shape, its element order.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def kernel_array(array: np.ndarray) -> np.ndarray:
    """A writeable C-contiguous copy of a table array, for the Numba kernels.

    Numba compiles a kernel separately for read-only and writeable arrays; the contact
    kernels also receive scratch shapes of their own (always writeable), so passing the
    table's read-only arrays compiles each solver kernel twice (benchmarks/README.md,
    "Start-up")."""
    return np.array(array, order="C", copy=True)


@dataclass(frozen=True, eq=False)
class ShapeTable:
    """Per-element and per-shape arrays built once per scene. Construct with
    `ShapeTable.from_shapes(shapes)`; every array is C-contiguous and read-only."""

    elem_params: np.ndarray  # (E, 8) float64
    elem_offset: np.ndarray  # (E, 3) element origin in the body frame, relative to the centroid
    elem_quat: np.ndarray  # (E, 4) element own frame -> body own frame
    elem_equal_radius: np.ndarray  # (E,) the element's own volume-equivalent radius
    elem_bound_radius: np.ndarray  # (E,) bounding radius about the element's own origin
    shape_elem_start: np.ndarray  # (S+1,) int64
    shape_volume: np.ndarray  # (S,)
    shape_centroid: np.ndarray  # (S, 3)
    shape_principal_moments: np.ndarray  # (S, 3) unit density, ascending
    shape_principal_quat: np.ndarray  # (S, 4) principal frame -> own frame
    shape_bound_radius: np.ndarray  # (S,) about the centroid
    shape_equal_radius: np.ndarray  # (S,)

    @classmethod
    def from_shapes(cls, shapes) -> ShapeTable:
        """Flatten an ordered list of Superquadric / PolySuperquadric / MultiSuperquadric."""
        shapes = list(shapes)
        if not shapes:
            raise ValueError("a shape table needs at least one shape")
        rows = [(shape, element) for shape in shapes for element in shape.elements]
        counts = [len(shape.elements) for shape in shapes]

        def frozen(values, dtype=np.float64) -> np.ndarray:
            array = np.ascontiguousarray(np.array(values, dtype=dtype))
            array.flags.writeable = False
            return array

        return cls(
            elem_params=frozen([e.shape.params() for _, e in rows]),
            elem_offset=frozen([np.asarray(e.offset) - s.centroid for s, e in rows]),
            elem_quat=frozen([e.orientation for _, e in rows]),
            elem_equal_radius=frozen([e.shape.equal_volume_radius for _, e in rows]),
            elem_bound_radius=frozen([e.shape.origin_bounding_radius for _, e in rows]),
            shape_elem_start=frozen(np.concatenate([[0], np.cumsum(counts)]), dtype=np.int64),
            shape_volume=frozen([s.volume for s in shapes]),
            shape_centroid=frozen([s.centroid for s in shapes]),
            shape_principal_moments=frozen([s.principal_moments for s in shapes]),
            shape_principal_quat=frozen([s.principal_quaternion for s in shapes]),
            shape_bound_radius=frozen([s.bounding_radius for s in shapes]),
            shape_equal_radius=frozen([s.equal_volume_radius for s in shapes]),
        )

    @property
    def n_shapes(self) -> int:
        return len(self.shape_volume)

    @property
    def n_elements(self) -> int:
        return len(self.elem_params)
