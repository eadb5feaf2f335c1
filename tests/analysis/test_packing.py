import math

import numpy as np
import pytest

from pardem.analysis.packing import bed_height, global_packing_fraction


def test_simple_cubic_lattice_of_spheres_packs_pi_over_six():
    radius, layers, side = 1.0, 4, 5
    grid = np.arange(side) * 2 * radius + radius
    x, y, z = np.meshgrid(grid, grid, np.arange(layers) * 2 * radius + radius, indexing="ij")
    count = x.size
    volume = np.full(count, 4 / 3 * math.pi * radius**3)
    area = (side * 2 * radius) ** 2
    fraction = global_packing_fraction(volume, z.ravel(), np.full(count, radius), 0.0, area)
    assert fraction == pytest.approx(math.pi / 6, rel=1e-12)


def test_bed_height_counts_the_top_body_whole():
    z = np.array([0.5, 2.0, 1.0])
    assert bed_height(z, np.array([0.5, 0.25, 0.5]), floor_z=-1.0) == 3.25


def test_empty_bed_is_nan():
    assert math.isnan(global_packing_fraction(np.array([]), np.array([]), np.array([]), 0.0, 1.0))
