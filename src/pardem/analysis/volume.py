"""Volume of posed bodies inside an axis-aligned box region, with a stated error bound.

A body whose bounding sphere lies inside the region counts its closed-form volume
(exact for the single-element kinds; a multi-superquadric's union volume carries its
own stated ``volume_error``); a body whose bounding sphere misses the region counts
zero.  Only bodies cut by the region's faces are integrated:

* along every world z-column (x, y) each element's inside part is one interval
  (elements are convex), found to round-off by the compiled line search of
  pardem.shapes.multi; it is clipped to the region's z-range, and the union of the
  elements' clipped intervals is measured exactly;
* the x-y integral of that length runs over the region's x-y rectangle intersected with
  the body's bounding square, by a midpoint rule on a ``resolution`` x ``resolution``
  lattice shifted by ``shifts`` independent uniform random offsets.  Each shifted
  lattice is an unbiased estimate; the result is their mean, and the error bound is
  ERROR_STANDARD_ERRORS standard errors of that mean (a 99.5 % Student-t bound for
  8 shifts).  tests/analysis/test_volume.py checks the bound against exact volumes.

Frames (docs/interface.md): a point p of the shape's own frame lies in the world at
position + R(q) (p - centroid); an element's own point u lies at offset + R_e u in the
shape's own frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pardem.shapes import Element, MultiSuperquadric
from pardem.shapes.multi import ERROR_STANDARD_ERRORS, _column_interval, _union_column_moments
from pardem.shapes.quaternion import matrix_to_quaternion, normalise_quaternion, quaternion_to_matrix

DEFAULT_RESOLUTION = 24  # columns per side of the x-y lattice of one cut body
DEFAULT_SHIFTS = 8  # independent random lattice shifts (ERROR_STANDARD_ERRORS is for 8)
DEFAULT_SEED = 20240607  # fixed, so that an analysis is reproducible


@dataclass(frozen=True)
class Box:
    """Axis-aligned box [lo, hi] in the world frame."""

    lo: np.ndarray
    hi: np.ndarray

    def __post_init__(self) -> None:
        lo = np.asarray(self.lo, dtype=np.float64).reshape(3)
        hi = np.asarray(self.hi, dtype=np.float64).reshape(3)
        if not np.all(hi > lo):
            raise ValueError(f"a box needs hi > lo on every axis, got lo {lo.tolist()}, hi {hi.tolist()}")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @property
    def volume(self) -> float:
        return float(np.prod(self.hi - self.lo))


@dataclass(frozen=True)
class VolumeEstimate:
    """Volume [m^3] and a bound on |volume - true volume| [m^3]."""

    volume: float
    error: float


def world_elements(shape, position, orientation) -> list[Element]:
    """The shape's elements posed in the world: an Element whose offset and orientation
    map the element's own frame straight to the world frame."""
    rotation = quaternion_to_matrix(normalise_quaternion(np.asarray(orientation, dtype=np.float64)))
    centroid = np.asarray(shape.centroid)
    position = np.asarray(position, dtype=np.float64)
    return [
        Element(element.shape,
                offset=tuple(position + rotation @ (np.asarray(element.offset) - centroid)),
                orientation=tuple(matrix_to_quaternion(rotation @ element.rotation)))
        for element in shape.elements
    ]


def sphere_box_relation(centre: np.ndarray, radius: float, box: Box) -> str:
    """'inside' (the sphere lies in the box), 'outside' (they are disjoint) or 'cut'."""
    if np.all(centre - radius >= box.lo) and np.all(centre + radius <= box.hi):
        return "inside"
    nearest = np.clip(centre, box.lo, box.hi)
    if float(np.sum((nearest - centre) ** 2)) >= radius * radius:
        return "outside"
    return "cut"


def _cut_volume_shifts(elements: list[Element], centre: np.ndarray, radius: float, box: Box,
                       resolution: int, shifts: int, rng: np.random.Generator) -> np.ndarray:
    """(shifts,) estimates of the union's volume inside the box, one per lattice shift."""
    lo = np.maximum(box.lo[:2], centre[:2] - radius)
    hi = np.minimum(box.hi[:2], centre[:2] + radius)
    if np.any(hi <= lo):
        return np.zeros(shifts)
    cell = (hi - lo) / resolution
    offsets = rng.random((shifts, 2))
    index = np.arange(resolution)
    x = lo[0] + (index[None, :, None] + offsets[:, 0, None, None]) * cell[0]
    y = lo[1] + (index[None, None, :] + offsets[:, 1, None, None]) * cell[1]
    x, y = (a.reshape(-1) for a in np.broadcast_arrays(x, y))
    intervals = [_column_interval(element, x, y) for element in elements]
    # A column that misses an element has start = end = 0: clipping keeps it empty.
    starts = np.clip(np.array([s for s, _ in intervals]), box.lo[2], box.hi[2])
    ends = np.clip(np.array([e for _, e in intervals]), box.lo[2], box.hi[2])
    length = _union_column_moments(starts, ends)[0]
    return cell[0] * cell[1] * length.reshape(shifts, -1).sum(axis=1)


def volume_in_box(shape, position, orientation, box: Box, *, resolution: int = DEFAULT_RESOLUTION,
                  shifts: int = DEFAULT_SHIFTS, rng: np.random.Generator | None = None) -> VolumeEstimate:
    """Volume of one posed body inside ``box`` (module docstring: method and error)."""
    estimate, _ = _body_volume(shape, position, orientation, box, resolution, shifts,
                               rng if rng is not None else np.random.default_rng(DEFAULT_SEED))
    return estimate


def _body_volume(shape, position, orientation, box: Box, resolution: int, shifts: int,
                 rng: np.random.Generator) -> tuple[VolumeEstimate, str]:
    """(estimate, relation): the relation is sphere_box_relation of the bounding sphere."""
    if shifts < 2:
        raise ValueError(f"shifts must be >= 2 to state an error, got {shifts}")
    centre = np.asarray(position, dtype=np.float64)
    radius = float(shape.bounding_radius)
    relation = sphere_box_relation(centre, radius, box)
    if relation == "inside":
        systematic = float(shape.volume_error) if isinstance(shape, MultiSuperquadric) else 0.0
        return VolumeEstimate(float(shape.volume), systematic), relation
    if relation == "outside":
        return VolumeEstimate(0.0, 0.0), relation
    per_shift = _cut_volume_shifts(world_elements(shape, centre, orientation), centre, radius, box,
                                   resolution, shifts, rng)
    standard_error = float(per_shift.std(ddof=1)) / math.sqrt(shifts)
    return VolumeEstimate(float(per_shift.mean()), ERROR_STANDARD_ERRORS * standard_error), relation


@dataclass(frozen=True)
class RegionVolume:
    """Total body volume inside a region and how the bodies met it."""

    volume: float
    error: float  # bound on |volume - true volume|
    inside: int  # bodies wholly inside (closed-form volume)
    cut: int  # bodies cut by a face (integrated)


def volume_in_region(shapes, shape_index: np.ndarray, position: np.ndarray, orientation: np.ndarray,
                     box: Box, *, resolution: int = DEFAULT_RESOLUTION, shifts: int = DEFAULT_SHIFTS,
                     seed: int = DEFAULT_SEED) -> RegionVolume:
    """Sum of volume_in_box over bodies (shapes[shape_index[k]] at position[k], orientation[k]).

    The cut bodies' random errors are independent: their standard errors add in
    quadrature; the systematic volume errors of whole multi-superquadrics add linearly.
    """
    rng = np.random.default_rng(seed)
    total = 0.0
    systematic = 0.0
    variance = 0.0
    counts = {"inside": 0, "cut": 0, "outside": 0}
    for k in range(len(shape_index)):
        estimate, relation = _body_volume(shapes[int(shape_index[k])], position[k], orientation[k], box,
                                          resolution, shifts, rng)
        counts[relation] += 1
        total += estimate.volume
        if relation == "cut":
            variance += (estimate.error / ERROR_STANDARD_ERRORS) ** 2
        else:
            systematic += estimate.error
    error = systematic + ERROR_STANDARD_ERRORS * math.sqrt(variance)
    return RegionVolume(total, error, counts["inside"], counts["cut"])
