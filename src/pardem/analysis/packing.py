"""Packing fraction of a bed in a box container.

Global fraction: the total particle volume over the container's floor area times the
bed height h. h is defined here as the height above the floor of the highest centre of
mass plus that body's equal-volume radius, so loose grains on the surface count fully:
the value is a lower bound of the bulk fraction (a bulk measurement away from the walls
and the surface is the analysis issue's job).
"""
from __future__ import annotations

import numpy as np


def bed_height(position_z: np.ndarray, equal_radius: np.ndarray, floor_z: float) -> float:
    """h = max(z_com - floor) + the equal-volume radius of that body."""
    top = int(np.argmax(position_z))
    return float(position_z[top] - floor_z + equal_radius[top])


def global_packing_fraction(volume: np.ndarray, position_z: np.ndarray,
                            equal_radius: np.ndarray, floor_z: float,
                            floor_area: float) -> float:
    """Total particle volume / (floor_area x bed_height); nan for an empty bed."""
    if len(volume) == 0:
        return float("nan")
    height = bed_height(position_z, equal_radius, floor_z)
    return float(np.sum(volume) / (floor_area * height))
