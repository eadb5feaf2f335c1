"""Single-element shapes: the superquadric (seed Eq. 1) and the poly-superquadric (Eqs. 3-11).

Both are one convex element described by the parameter row
(r_x+, r_x-, r_y+, r_y-, r_z+, r_z-, n1, n2) of docs/internals.md; their mass
properties are closed forms (massprops.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pardem.shapes import massprops
from pardem.shapes.quaternion import matrix_to_quaternion

MIN_BLOCKINESS = 2.0
MAX_BLOCKINESS = 10.0

# Relative safety margin added to the numerically maximised bounding radius; the
# maximiser's residual is far below it (tests/shapes/test_massprops.py measures it).
BOUNDING_RADIUS_MARGIN = 1e-9

_SEED_GRID = 129  # points per parameter in the first, global sample of each octant
_ZOOM_GRID = 15  # points per parameter in each refinement window
_ZOOM_STEPS = 32
_ZOOM_CANDIDATES = 8


def validate_semi_axis(name: str, value) -> float:
    """Return value as float; ValueError unless it is finite and > 0."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite length > 0, got {value!r}")
    return value


def validate_blockiness(name: str, value) -> float:
    """Return value as float; ValueError unless MIN_BLOCKINESS <= value <= MAX_BLOCKINESS."""
    value = float(value)
    if not math.isfinite(value) or not MIN_BLOCKINESS <= value <= MAX_BLOCKINESS:
        raise ValueError(
            f"{name} must lie in [{MIN_BLOCKINESS}, {MAX_BLOCKINESS}] (supported blockiness), got {value!r}"
        )
    return value


def shape_function_values(params: np.ndarray, points: np.ndarray) -> np.ndarray:
    """F of seed Eq. 1 at own-frame points (M, 3), with octant-dependent semi-axes.

    F = (|x/a|^n2 + |y/b|^n2)^(n1/n2) + |z/c|^n1 - 1, a = r_x+ if x >= 0 else r_x-, ...
    """
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    a = np.where(x >= 0.0, params[0], params[1])
    b = np.where(y >= 0.0, params[2], params[3])
    c = np.where(z >= 0.0, params[4], params[5])
    n1, n2 = params[6], params[7]
    planar = np.abs(x / a) ** n2 + np.abs(y / b) ** n2
    return planar ** (n1 / n2) + np.abs(z / c) ** n1 - 1.0


def surface_points(params: np.ndarray, signs: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Surface points (..., 3) of one octant for parameters s, t in [0, 1].

    rho = (1-t)^(1/n1), w = t^(1/n1), p = s^(1/n2), q = (1-s)^(1/n2) give
    (x/a, y/b, z/c) = (rho p, rho q, w), which satisfies Eq. 1 exactly:
    (p^n2 + q^n2)^(n1/n2) rho^n1 + w^n1 = (1 - t) + t = 1.
    """
    a, b, c = massprops.octant_semi_axes(params, signs)
    n1, n2 = params[6], params[7]
    rho = (1.0 - t) ** (1.0 / n1)
    return np.stack(
        [
            signs[0] * a * rho * s ** (1.0 / n2),
            signs[1] * b * rho * (1.0 - s) ** (1.0 / n2),
            signs[2] * c * t ** (1.0 / n1),
        ],
        axis=-1,
    )


def farthest_surface_distance(params: np.ndarray, center) -> float:
    """Max distance from `center` (own frame) to the element surface, never under-estimated.

    The squared distance is sampled on a _SEED_GRID^2 grid of (s, t) in each octant;
    the best _ZOOM_CANDIDATES samples are refined by repeated zooming (a window two
    cells wide, resampled on _ZOOM_GRID^2 points, shrinking 3.5x per step, down to
    round-off). Every sample lies on the surface, so the result is a lower bound that
    converges to the maximum; the relative margin BOUNDING_RADIUS_MARGIN makes it an
    upper bound.
    """
    center = np.asarray(center, dtype=np.float64)
    seed_axis = np.linspace(0.0, 1.0, _SEED_GRID)
    s, t = np.meshgrid(seed_axis, seed_axis, indexing="ij")
    seeds = []
    for octant, signs in enumerate(massprops.OCTANT_SIGNS):
        squared = np.sum((surface_points(params, signs, s, t) - center) ** 2, axis=-1)
        best = np.argsort(squared, axis=None)[-_ZOOM_CANDIDATES:]
        seeds.extend((squared.flat[i], octant, s.flat[i], t.flat[i]) for i in best)
    seeds.sort(reverse=True)
    best_squared = seeds[0][0]
    offsets = np.linspace(-1.0, 1.0, _ZOOM_GRID)
    for _, octant, s0, t0 in seeds[:_ZOOM_CANDIDATES]:
        signs = massprops.OCTANT_SIGNS[octant]
        half_width = 2.0 / (_SEED_GRID - 1)
        for _ in range(_ZOOM_STEPS):
            ws = np.clip(s0 + half_width * offsets, 0.0, 1.0)
            wt = np.clip(t0 + half_width * offsets, 0.0, 1.0)
            gs, gt = np.meshgrid(ws, wt, indexing="ij")
            squared = np.sum((surface_points(params, signs, gs, gt) - center) ** 2, axis=-1)
            i = int(np.argmax(squared))
            s0, t0 = gs.flat[i], gt.flat[i]
            best_squared = max(best_squared, float(squared.flat[i]))
            half_width *= 2.0 / (_ZOOM_GRID - 1) * 2.0
    return math.sqrt(best_squared) * (1.0 + BOUNDING_RADIUS_MARGIN)


class _ConvexElementShape:
    """Mass properties and geometry shared by the single-element kinds, from params()."""

    @cached_property
    def _moments(self) -> tuple[float, np.ndarray, np.ndarray]:
        return massprops.element_moments(self.params())

    @cached_property
    def volume(self) -> float:
        return self._moments[0]

    @cached_property
    def _central(self) -> tuple[np.ndarray, np.ndarray]:
        return massprops.central_inertia(*self._moments)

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
        """Max distance from the centroid to the surface (see farthest_surface_distance)."""
        return farthest_surface_distance(self.params(), self._central[0])

    @cached_property
    def origin_bounding_radius(self) -> float:
        """Max distance from the element's own origin to its surface."""
        return farthest_surface_distance(self.params(), np.zeros(3))

    @cached_property
    def equal_volume_radius(self) -> float:
        return massprops.equal_volume_radius(self.volume)

    @property
    def box_lo(self) -> np.ndarray:
        """Lower corner (-r_x-, -r_y-, -r_z-) of the tight own-frame box."""
        return -self.params()[[1, 3, 5]]

    @property
    def box_hi(self) -> np.ndarray:
        """Upper corner (r_x+, r_y+, r_z+) of the tight own-frame box."""
        return self.params()[[0, 2, 4]]

    @property
    def elements(self) -> tuple:
        """One Element at the origin with the identity orientation."""
        from pardem.shapes.multi import Element  # multi imports this module

        return (Element(self),)

    def contains(self, points) -> np.ndarray:
        """(M, 3) own-frame points -> (M,) bool, True where F < 0 (strictly inside)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return shape_function_values(self.params(), points) < 0.0

    def scaled_to_equal_volume_diameter(self, diameter: float):
        """The same shape scaled uniformly so that its equal-volume sphere has this diameter."""
        diameter = validate_semi_axis("equal-volume diameter", diameter)
        return self.scaled(diameter / (2.0 * self.equal_volume_radius))


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class Superquadric(_ConvexElementShape):
    """Superquadric of seed Eq. 1 with semi-axes a, b, c and blockiness n1 (z), n2 (x-y)."""

    a: float
    b: float
    c: float
    n1: float
    n2: float

    def __post_init__(self) -> None:
        for name in ("a", "b", "c"):
            object.__setattr__(self, name, validate_semi_axis(name, getattr(self, name)))
        for name in ("n1", "n2"):
            object.__setattr__(self, name, validate_blockiness(name, getattr(self, name)))

    def params(self) -> np.ndarray:
        """float64[8] = [a, a, b, b, c, c, n1, n2]."""
        return np.array([self.a, self.a, self.b, self.b, self.c, self.c, self.n1, self.n2])

    def scaled(self, factor: float) -> Superquadric:
        """All lengths multiplied by factor, blockiness unchanged."""
        return Superquadric(factor * self.a, factor * self.b, factor * self.c, self.n1, self.n2)


@dataclass(frozen=True)
class PolySuperquadric(_ConvexElementShape):
    """Poly-superquadric (seed Eqs. 3-11): semi-axes plus = (r_x+, r_y+, r_z+) on the
    positive side of each own axis, minus = (r_x-, r_y-, r_z-) on the negative side."""

    plus: tuple[float, float, float]
    minus: tuple[float, float, float]
    n1: float
    n2: float

    def __post_init__(self) -> None:
        for side in ("plus", "minus"):
            values = tuple(np.asarray(getattr(self, side), dtype=np.float64).ravel())
            if len(values) != 3:
                raise ValueError(f"{side} must hold 3 semi-axes (x, y, z), got {len(values)}")
            checked = tuple(validate_semi_axis(f"{side}[{i}]", v) for i, v in enumerate(values))
            object.__setattr__(self, side, checked)
        for name in ("n1", "n2"):
            object.__setattr__(self, name, validate_blockiness(name, getattr(self, name)))

    def params(self) -> np.ndarray:
        """float64[8] = [r_x+, r_x-, r_y+, r_y-, r_z+, r_z-, n1, n2]."""
        (xp, yp, zp), (xm, ym, zm) = self.plus, self.minus
        return np.array([xp, xm, yp, ym, zp, zm, self.n1, self.n2])

    def scaled(self, factor: float) -> PolySuperquadric:
        """All lengths multiplied by factor, blockiness unchanged."""
        return PolySuperquadric(
            plus=tuple(factor * r for r in self.plus),
            minus=tuple(factor * r for r in self.minus),
            n1=self.n1,
            n2=self.n2,
        )
