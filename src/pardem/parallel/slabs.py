"""Slab decomposition along one axis (design.md "Ghosts", "Load balance").

Rank r owns the bodies whose centre coordinate along `axis` lies in
[bounds[r], bounds[r + 1]). The first and the last slab are open-ended: a centre below
the domain's lower face belongs to the first, one on or above its upper face to the
last, so a body that flies out of a scene without a container goes on as it does on one
rank (where nothing bounds the bodies) instead of being lost. [lo, hi] is where the
boundaries are placed and balanced. Pure numpy: no MPI here, so the rules are testable
on one process.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Relative slack on the width test, so boundaries placed exactly one halo apart by
# arithmetic (balance.py) are not refused over a rounding error.
WIDTH_TOLERANCE = 1e-12


class OutsideDomainError(ValueError):
    """Body centres that are in no slab (a non-finite coordinate along the axis); `ids`
    names them (sorted)."""

    def __init__(self, ids: np.ndarray, axis: int, lo: float, hi: float) -> None:
        self.ids = np.asarray(ids, dtype=np.int64)
        shown = ", ".join(str(i) for i in self.ids[:20])
        more = f" and {self.ids.size - 20} more" if self.ids.size > 20 else ""
        super().__init__(f"{self.ids.size} bodies have a non-finite centre coordinate along "
                         f"axis {axis} (the slabs cover [{lo:g}, {hi:g}] and beyond): ids "
                         f"{shown}{more}")


@dataclass(frozen=True)
class SlabDecomposition:
    """K slabs along `axis`; bounds (K+1,) strictly increasing, bounds[0] = domain lo,
    bounds[K] = domain hi."""

    axis: int
    bounds: np.ndarray

    def __post_init__(self) -> None:
        bounds = np.array(self.bounds, dtype=np.float64).reshape(-1)
        if self.axis not in (0, 1, 2):
            raise ValueError(f"slab axis must be 0, 1 or 2, got {self.axis}")
        if bounds.size < 2 or not np.all(np.isfinite(bounds)):
            raise ValueError("slab bounds need at least two finite values")
        if not np.all(np.diff(bounds) > 0.0):
            raise ValueError(f"slab bounds must increase strictly, got {bounds.tolist()}")
        bounds.setflags(write=False)
        object.__setattr__(self, "bounds", bounds)

    @classmethod
    def equal(cls, axis: int, lo: float, hi: float, ranks: int) -> "SlabDecomposition":
        """`ranks` slabs of equal width over [lo, hi]."""
        if ranks < 1:
            raise ValueError(f"need at least one rank, got {ranks}")
        return cls(axis, np.linspace(float(lo), float(hi), ranks + 1))

    @property
    def ranks(self) -> int:
        return self.bounds.size - 1

    @property
    def lo(self) -> float:
        return float(self.bounds[0])

    @property
    def hi(self) -> float:
        return float(self.bounds[-1])

    def slab_index(self, coordinates: np.ndarray) -> np.ndarray:
        """Slab of each coordinate (int64), the end slabs open-ended; -1 for NaN or inf."""
        x = np.asarray(coordinates, dtype=np.float64).reshape(-1)
        index = np.searchsorted(self.bounds[1:-1], x, side="right").astype(np.int64)
        index[~np.isfinite(x)] = -1
        return index

    def owner_of(self, coordinates: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """Owning rank of each body centre coordinate along the axis.

        Raises OutsideDomainError naming the offending `ids` (row numbers without ids);
        the step loop turns it into a RunError (exit 1).
        """
        owner = self.slab_index(coordinates)
        outside = owner < 0
        if np.any(outside):
            names = np.flatnonzero(outside) if ids is None else np.asarray(ids)[outside]
            raise OutsideDomainError(np.sort(names), self.axis, self.lo, self.hi)
        return owner

    def max_ranks(self, halo: float) -> int:
        """Most equal slabs of at least one halo that fit in [lo, hi] (at least 1)."""
        extent = self.hi - self.lo
        count = max(1, int(np.floor(extent / halo)))
        # floor of a rounded quotient can overshoot by one
        while count > 1 and extent / count < halo * (1.0 - WIDTH_TOLERANCE):
            count -= 1
        return count

    def check_width(self, halo: float) -> None:
        """Refuse a slab narrower than the halo (largest bounding diameter + skin).

        A single slab has no neighbours and is always accepted. The ValueError gives
        the largest usable rank count; the command line turns it into exit 2.
        """
        if not halo > 0.0:
            raise ValueError(f"halo must be positive, got {halo}")
        if self.ranks == 1:
            return
        widths = np.diff(self.bounds)
        narrow = np.flatnonzero(widths < halo * (1.0 - WIDTH_TOLERANCE))
        if narrow.size:
            slab = int(narrow[0])
            raise ValueError(
                f"slab {slab} along axis {self.axis} is {widths[slab]:g} wide, narrower "
                f"than the halo {halo:g} (largest body diameter + skin); the domain "
                f"[{self.lo:g}, {self.hi:g}] takes at most {self.max_ranks(halo)} ranks")


DOMAIN_MARGIN = 0.5  # without a container: the bodies' span grown by this on each side


def domain_extent(scene, axis: int, positions: np.ndarray, bound_radius: np.ndarray) -> tuple[float, float]:
    """The decomposed axis's extent: the container's box when there is one (bodies above
    an open top along z are covered up to the highest body), else the bodies' span; the
    bodies' bounding spheres are always inside it."""
    if len(positions):
        lo = float(np.min(positions[:, axis] - bound_radius))
        hi = float(np.max(positions[:, axis] + bound_radius))
    else:
        lo, hi = 0.0, 1.0
    if scene.container is not None:
        lo = min(lo, scene.container.lo[axis])
        hi = max(hi, scene.container.hi[axis])
    else:  # nothing holds the bodies: leave them room to spread
        margin = DOMAIN_MARGIN * max(hi - lo, float(np.max(bound_radius, initial=0.0)))
        lo, hi = lo - margin, hi + margin
    return lo, hi


def halo_width(largest_bounding_radius: float, skin: float) -> float:
    """The narrowest slab: a body's ghost must reach no further than the next slab."""
    return 2.0 * largest_bounding_radius + skin


def scene_extent(scene, axis: int) -> tuple[float, float]:
    """domain_extent before any body exists (`pardem check`): the explicit particles'
    bounding spheres and the insertion regions (inserted bounding spheres stay inside
    theirs). Without a container this can be wider than the run's, whose inserted
    bodies span less than their regions."""
    bound = {name: spec.shape.bounding_radius for name, spec in scene.shapes.items()}
    points = [p.position for p in scene.particles]
    radii = [bound[p.shape] for p in scene.particles]
    for insertion in scene.insertions:
        points += [insertion.region[0], insertion.region[1]]
        radii += [0.0, 0.0]
    return domain_extent(scene, axis, np.array(points, dtype=np.float64).reshape(-1, 3),
                         np.array(radii, dtype=np.float64))
