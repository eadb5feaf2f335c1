"""Multi-superquadric bodies (seed Eq. 2): rigid unions of placed superquadric elements.

Mass properties (`union_moments`): the exact sum of the elements' closed forms minus
the overlap excess. When every pair of elements is proven disjoint (their tight
oriented boxes are separated, `boxes_disjoint`) the excess is zero and the result is
exact, `volume_error` = 0. Otherwise the excess is integrated numerically: exact
intervals along z-columns, a randomly shifted lattice of columns in x-y, and an error
bound from the spread of independent shifts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pardem.jit import allocating
from pardem.shapes import massprops
from pardem.shapes.kernels import shape_function
from pardem.shapes.quaternion import matrix_to_quaternion, normalise_quaternion, quaternion_to_matrix
from pardem.shapes.superquadric import (
    PolySuperquadric,
    Superquadric,
    farthest_surface_distance,
    shape_function_values,
    validate_semi_axis,
)

# Columns per side of the x-y lattice. Stated volume error: 1e-5 to 1e-4 of the volume
# for two overlapping unit spheres, 2e-3 for two coincident blocky elements (the worst
# case: the whole body is overlap); 0.2 to 0.6 s on one core.
DEFAULT_RESOLUTION = 64
MIN_RESOLUTION = 4
UNION_SHIFTS = 8  # independent random lattice shifts
UNION_SEED = 20200319  # fixed, so that a shape's numbers are reproducible
# Student-t factor for 7 degrees of freedom: P(|t| > 4.0) = 0.5 %.
ERROR_STANDARD_ERRORS = 4.0
_GOLDEN_STEPS = 30  # brackets the minimum of F along a column to 0.618^30 = 5e-7 of the chord
_BISECTION_STEPS = 34  # locates each surface crossing to 2^-34 = 6e-11 of the chord


@dataclass(frozen=True)
class Element:
    """A superquadric or poly-superquadric placed in a body: own frame -> body frame is
    x_body = offset + R(orientation) x_own."""

    shape: Superquadric | PolySuperquadric
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.shape, (Superquadric, PolySuperquadric)):
            raise ValueError(
                f"an element's shape must be a Superquadric or PolySuperquadric, got {type(self.shape).__name__}"
            )
        offset = np.asarray(self.offset, dtype=np.float64).ravel()
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise ValueError(f"an element offset must be 3 finite numbers, got {offset.tolist()}")
        object.__setattr__(self, "offset", tuple(float(v) for v in offset))
        orientation = normalise_quaternion(np.asarray(self.orientation, dtype=np.float64).ravel())
        object.__setattr__(self, "orientation", tuple(float(v) for v in orientation))

    @cached_property
    def rotation(self) -> np.ndarray:
        """R(orientation): element own frame -> body frame."""
        rotation = quaternion_to_matrix(self.orientation)
        rotation.flags.writeable = False
        return rotation

    def moments(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(volume, first, second) moments of the element about the body-frame origin."""
        return massprops.transform_moments(
            *massprops.element_moments(self.shape.params()), self.rotation, np.asarray(self.offset)
        )

    def to_own_frame(self, points: np.ndarray) -> np.ndarray:
        """Body-frame points (M, 3) -> element own frame, R^T (p - offset)."""
        return (points - np.asarray(self.offset)) @ self.rotation

    def contains(self, points) -> np.ndarray:
        """(M, 3) body-frame points -> (M,) bool, strictly inside the element."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return shape_function_values(self.shape.params(), self.to_own_frame(points)) < 0.0

    def box(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centre, axes as columns, half-sizes) of the element's tight box in the body frame."""
        lo, hi = self.shape.box_lo, self.shape.box_hi
        centre = np.asarray(self.offset) + self.rotation @ (0.5 * (lo + hi))
        return centre, self.rotation, 0.5 * (hi - lo)

    def scaled(self, factor: float) -> Element:
        """Shape and offset multiplied by factor (a similar element)."""
        return Element(self.shape.scaled(factor), tuple(factor * v for v in self.offset), self.orientation)


def boxes_disjoint(box_a, box_b) -> bool:
    """True when two oriented boxes (centre, axes, half-sizes) are proven disjoint.

    Separating-axis theorem (Gottschalk, Lin & Manocha 1996): the 3 + 3 face normals and
    the 9 edge cross products; strict inequality, so touching boxes count as overlapping.
    """
    centre_a, axes_a, half_a = box_a
    centre_b, axes_b, half_b = box_b
    candidates = [axes_a[:, i] for i in range(3)] + [axes_b[:, i] for i in range(3)]
    candidates += [np.cross(axes_a[:, i], axes_b[:, j]) for i in range(3) for j in range(3)]
    gap = centre_b - centre_a
    for axis in candidates:
        norm = np.linalg.norm(axis)
        if norm < 1e-12:  # parallel edges: already covered by the face normals
            continue
        axis = axis / norm
        reach_a = np.sum(half_a * np.abs(axes_a.T @ axis))
        reach_b = np.sum(half_b * np.abs(axes_b.T @ axis))
        if abs(gap @ axis) > reach_a + reach_b:
            return True
    return False


@allocating
def _line_intervals(params, base, direction, half):
    """Per line base[k] + tau direction, tau in [-half[k], half[k]]: the inside interval
    (entry, exit) and whether the line hits the element at all. Golden-section search
    for the minimum of the convex F, then bisection for each surface crossing."""
    count = half.shape[0]
    entry = np.zeros(count)
    exit_ = np.zeros(count)
    hit = np.zeros(count, dtype=np.bool_)
    golden = (math.sqrt(5.0) - 1.0) / 2.0

    def along(k, tau):
        return shape_function(params, base[k, 0] + tau * direction[0],
                              base[k, 1] + tau * direction[1], base[k, 2] + tau * direction[2])

    for k in range(count):
        lo, hi = -half[k], half[k]
        inner_lo, inner_hi = hi - golden * (hi - lo), lo + golden * (hi - lo)
        f_lo, f_hi = along(k, inner_lo), along(k, inner_hi)
        for _ in range(_GOLDEN_STEPS):
            if f_lo < f_hi:
                hi = inner_hi
                inner_hi, f_hi = inner_lo, f_lo
                inner_lo = hi - golden * (hi - lo)
                f_lo = along(k, inner_lo)
            else:
                lo = inner_lo
                inner_lo, f_lo = inner_hi, f_hi
                inner_hi = lo + golden * (hi - lo)
                f_hi = along(k, inner_hi)
        lowest = 0.5 * (lo + hi)
        if not along(k, lowest) < 0.0:
            continue
        hit[k] = True
        for side in range(2):
            outside = -half[k] if side == 0 else half[k]
            inside = lowest
            for _ in range(_BISECTION_STEPS):
                middle = 0.5 * (outside + inside)
                if along(k, middle) < 0.0:
                    inside = middle
                else:
                    outside = middle
            if side == 0:
                entry[k] = 0.5 * (outside + inside)
            else:
                exit_[k] = 0.5 * (outside + inside)
    return entry, exit_, hit


def _column_interval(element: Element, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame z-interval [start, end] where the column (x, y, .) is inside the element.

    The element is convex (n1, n2 >= 2), so F along a line is convex and its inside part
    is one interval (`_line_intervals`, compiled: this is the cost of a multi's mass
    properties).
    Columns that miss the element get start = end = 0 (a zero-length interval).
    """
    params = element.shape.params()
    offset = np.asarray(element.offset)
    radius = element.shape.origin_bounding_radius
    start = np.zeros_like(x)
    end = np.zeros_like(x)
    dx, dy = x - offset[0], y - offset[1]
    squared = dx * dx + dy * dy
    active = squared < radius * radius
    if not np.any(active):
        return start, end
    half = np.sqrt(radius * radius - squared[active])
    # Own-frame line q(tau) = base + tau * direction, tau = z - offset_z.
    base = np.stack([dx[active], dy[active], np.zeros_like(half)], axis=1) @ element.rotation
    direction = element.rotation[2]

    entry, exit_, hit = _line_intervals(np.ascontiguousarray(params, dtype=np.float64),
                                        np.ascontiguousarray(base), np.ascontiguousarray(direction),
                                        np.ascontiguousarray(half))
    start[active] = np.where(hit, entry + offset[2], 0.0)
    end[active] = np.where(hit, exit_ + offset[2], 0.0)
    return start, end


def _union_column_moments(starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """int 1, z, z^2 dz over the union of intervals (E, M) per column (M,).

    Intervals are swept in order of their start; a run closes when the next interval
    starts beyond its end, so overlapping parts count once.
    """
    order = np.argsort(starts, axis=0)
    starts = np.take_along_axis(starts, order, axis=0)
    ends = np.take_along_axis(ends, order, axis=0)
    moments = [np.zeros(starts.shape[1]) for _ in range(3)]

    def close(lo: np.ndarray, hi: np.ndarray, where: np.ndarray) -> None:
        for power in range(3):
            moments[power] += np.where(where, (hi ** (power + 1) - lo ** (power + 1)) / (power + 1), 0.0)

    run_lo, run_hi = starts[0].copy(), ends[0].copy()
    for k in range(1, starts.shape[0]):
        gap = starts[k] > run_hi
        close(run_lo, run_hi, gap)
        run_lo = np.where(gap, starts[k], run_lo)
        run_hi = np.where(gap, ends[k], np.maximum(run_hi, ends[k]))
    close(run_lo, run_hi, np.ones(starts.shape[1], dtype=bool))
    return moments[0], moments[1], moments[2]


def _exact_sum(elements) -> tuple[float, np.ndarray, np.ndarray]:
    """Sum of the elements' closed-form moments, body frame (overlaps counted repeatedly)."""
    parts = [element.moments() for element in elements]
    return sum(p[0] for p in parts), sum(p[1] for p in parts), sum(p[2] for p in parts)


def _aabb(element: Element) -> tuple[np.ndarray, np.ndarray]:
    centre, axes, half = element.box()
    reach = np.abs(axes) @ half
    return centre - reach, centre + reach


def overlapping_pairs(elements) -> list[tuple[int, int]]:
    """Index pairs (i < j) of elements whose tight boxes are not proven disjoint."""
    boxes = [element.box() for element in elements]
    count = len(boxes)
    return [(i, j) for i in range(count) for j in range(i + 1, count) if not boxes_disjoint(boxes[i], boxes[j])]


def union_moments(
    elements, resolution: int = DEFAULT_RESOLUTION, shifts: int = UNION_SHIFTS, seed: int = UNION_SEED
) -> tuple[float, np.ndarray, np.ndarray, float]:
    """(volume, first, second, volume_error) of the union of elements, body frame.

    Control variate: union = (exact sum of element closed forms) - excess, where the
    excess integrand sum_e 1_e - 1_union vanishes outside the overlaps, so only it is
    integrated numerically. Pairs proven disjoint (`boxes_disjoint`) are skipped; the
    lattice spans the x-y box of the remaining pairs' box intersections. Along each
    z-column the element intervals and their union are integrated exactly (1, z, z^2);
    the x-y integral is a midpoint rule on a resolution^2 lattice, shifted by `shifts`
    independent uniform random offsets. Each shifted lattice is unbiased; the result
    is their mean and volume_error is ERROR_STANDARD_ERRORS standard errors of it (a
    99.5 % Student-t bound). It falls as resolution rises (about resolution^-1.5 for
    blocky silhouettes, faster for smooth ones; tests/shapes/test_multi.py measures it).
    """
    elements = tuple(elements)
    exact_volume, exact_first, exact_second = _exact_sum(elements)
    pairs = overlapping_pairs(elements)
    if not pairs:
        return exact_volume, exact_first, exact_second, 0.0
    aabbs = [_aabb(element) for element in elements]
    overlap_lo = np.array([np.maximum(aabbs[i][0], aabbs[j][0]) for i, j in pairs])
    overlap_hi = np.array([np.minimum(aabbs[i][1], aabbs[j][1]) for i, j in pairs])
    lo, hi = overlap_lo.min(axis=0), overlap_hi.max(axis=0)
    involved = sorted({k for pair in pairs for k in pair})
    reference = 0.5 * (lo + hi)  # moments about the lattice centre are well conditioned
    cell = (hi - lo)[:2] / resolution
    offsets = np.random.default_rng(seed).random((shifts, 2))
    index = np.arange(resolution)
    x = lo[0] + (index[None, :, None] + offsets[:, 0, None, None]) * cell[0]
    y = lo[1] + (index[None, None, :] + offsets[:, 1, None, None]) * cell[1]
    x, y = np.broadcast_arrays(x, y)
    x, y = x.reshape(-1), y.reshape(-1)
    intervals = [_column_interval(elements[k], x, y) for k in involved]
    starts = np.array([s for s, _ in intervals]) - reference[2]
    ends = np.array([e for _, e in intervals]) - reference[2]
    union = _union_column_moments(starts, ends)
    m0, m1, m2 = (
        sum((ends ** (p + 1) - starts ** (p + 1)) / (p + 1)) - union[p] for p in range(3)
    )
    rx, ry = x - reference[0], y - reference[1]
    area = cell[0] * cell[1]
    per_shift = area * np.stack(
        [m0, rx * m0, ry * m0, m1, rx * rx * m0, rx * ry * m0, rx * m1, ry * ry * m0, ry * m1, m2]
    ).reshape(10, shifts, -1).sum(axis=2)
    mean = per_shift.mean(axis=1)
    volume_error = ERROR_STANDARD_ERRORS * per_shift[0].std(ddof=1) / math.sqrt(shifts)
    xx, xy, xz, yy, yz, zz = mean[4:]
    excess = massprops.transform_moments(
        mean[0], mean[1:4], np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]), np.eye(3), reference
    )
    return (
        float(exact_volume - excess[0]),
        exact_first - excess[1],
        exact_second - excess[2],
        float(volume_error),
    )


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class MultiSuperquadric:
    """Rigid union of Elements (seed Eq. 2); elements may overlap and the union may be concave.

    `resolution` sets the column lattice of `union_moments`, used only when some pair of
    elements is not proven disjoint; the default gives a stated volume error of about
    1e-4 to 2e-3 of the volume in well under a second (see DEFAULT_RESOLUTION).
    """

    elements: tuple[Element, ...]
    resolution: int = DEFAULT_RESOLUTION

    def __post_init__(self) -> None:
        elements = tuple(self.elements)
        if not elements:
            raise ValueError("a multi-superquadric needs at least one element")
        for i, element in enumerate(elements):
            if not isinstance(element, Element):
                raise ValueError(f"element {i} must be an Element, got {type(element).__name__}")
        object.__setattr__(self, "elements", elements)
        if int(self.resolution) != self.resolution or self.resolution < MIN_RESOLUTION:
            raise ValueError(f"resolution must be an integer >= {MIN_RESOLUTION}, got {self.resolution!r}")
        object.__setattr__(self, "resolution", int(self.resolution))

    @cached_property
    def elements_disjoint(self) -> bool:
        """True when every pair of element boxes is separated (then the moments are exact)."""
        return not overlapping_pairs(self.elements)

    @cached_property
    def _moments(self) -> tuple[float, np.ndarray, np.ndarray, float]:
        return union_moments(self.elements, self.resolution)

    @cached_property
    def volume(self) -> float:
        return self._moments[0]

    @cached_property
    def volume_error(self) -> float:
        """Stated bound on |volume - true volume| (0 when the exact disjoint path is used)."""
        return self._moments[3]

    @cached_property
    def _central(self) -> tuple[np.ndarray, np.ndarray]:
        return massprops.central_inertia(*self._moments[:3])

    @cached_property
    def centroid(self) -> np.ndarray:
        return _read_only(self._central[0])

    @cached_property
    def inertia(self) -> np.ndarray:
        return _read_only(self._central[1])

    @cached_property
    def _principal(self) -> tuple[np.ndarray, np.ndarray]:
        return massprops.principal_frame(self._central[1])

    @cached_property
    def principal_moments(self) -> np.ndarray:
        return _read_only(self._principal[0])

    @cached_property
    def principal_axes(self) -> np.ndarray:
        return _read_only(self._principal[1])

    @cached_property
    def principal_quaternion(self) -> np.ndarray:
        return _read_only(matrix_to_quaternion(self._principal[1]))

    @cached_property
    def bounding_radius(self) -> float:
        """Max over elements of the farthest surface point from the body centroid."""
        centroid = self._central[0]
        return max(
            farthest_surface_distance(e.shape.params(), e.to_own_frame(centroid[None, :])[0]) for e in self.elements
        )

    @cached_property
    def equal_volume_radius(self) -> float:
        return massprops.equal_volume_radius(self.volume)

    def contains(self, points) -> np.ndarray:
        """(M, 3) own-frame points -> (M,) bool, strictly inside some element."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        inside = np.zeros(len(points), dtype=bool)
        for element in self.elements:
            inside |= element.contains(points)
        return inside

    def scaled(self, factor: float) -> MultiSuperquadric:
        """All lengths (element shapes and offsets) multiplied by factor."""
        return MultiSuperquadric(tuple(e.scaled(factor) for e in self.elements), self.resolution)

    def scaled_to_equal_volume_diameter(self, diameter: float) -> MultiSuperquadric:
        """The same body scaled uniformly so that its equal-volume sphere has this diameter."""
        diameter = validate_semi_axis("equal-volume diameter", diameter)
        return self.scaled(diameter / (2.0 * self.equal_volume_radius))
