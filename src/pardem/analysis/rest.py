"""The rest criterion of a settling bed, as a run checks it frame by frame.

A bed is at rest when the kinetic energy per body (translational + rotational) stays
below `threshold` x m g d_eq, with m and d_eq the mean body's mass and equal-volume
diameter and g = |gravity|, at every frame over the last `hold` simulated seconds
(`[simulation] stop_at_rest` and `rest_hold`; runs/beds/study.py judges its beds by the
same rule). Scaling by m g d_eq, the work of lifting the mean body by its own size, makes
one threshold serve any grain size or density.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RestMonitor:
    """Feed it each frame's (time, kinetic energy per body / m g d_eq); `at_rest` says
    whether the criterion holds at the latest frame."""

    threshold: float
    hold: float
    below_since: float | None = field(default=None, init=False)
    latest: float = field(default=float("inf"), init=False)  # the latest relative energy

    def update(self, time: float, relative_kinetic: float) -> bool:
        """Record one frame; True when every frame of the last `hold` seconds, this one
        included, was below the threshold."""
        self.latest = relative_kinetic
        if relative_kinetic < self.threshold:
            if self.below_since is None:
                self.below_since = time
        else:
            self.below_since = None
        return self.at_rest(time)

    def at_rest(self, time: float) -> bool:
        # 1e-9 s: frame times are step counts times dt, never exact decimals
        return self.below_since is not None and time - self.below_since >= self.hold - 1e-9
