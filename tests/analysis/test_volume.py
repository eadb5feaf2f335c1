"""Volume of posed bodies inside a box region: exact cases and the stated error bound."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pardem.analysis.volume import Box, volume_in_box, volume_in_region
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric
from pardem.shapes.quaternion import quaternion_to_matrix

IDENTITY = (1.0, 0.0, 0.0, 0.0)
SPHERE = Superquadric(1.0, 1.0, 1.0, 2.0, 2.0)
BLOCK = Superquadric(1.0, 0.7, 0.5, 8.0, 4.0)
TILT = np.array([0.9, 0.2, -0.3, 0.1]) / np.linalg.norm([0.9, 0.2, -0.3, 0.1])


def test_whole_body_inside_counts_its_closed_form_volume_exactly():
    estimate = volume_in_box(BLOCK, (0.0, 0.0, 0.0), TILT, Box((-2, -2, -2), (2, 2, 2)))
    assert estimate.volume == BLOCK.volume and estimate.error == 0.0


def test_body_outside_counts_zero():
    estimate = volume_in_box(SPHERE, (0.0, 0.0, 0.0), IDENTITY, Box((1.01, -2, -2), (3, 2, 2)))
    assert estimate.volume == 0.0 and estimate.error == 0.0


@pytest.mark.parametrize("box, fraction", [
    (Box((-2, -2, -2), (2, 2, 0)), 0.5),  # cut by a z face: half
    (Box((0, -2, -2), (2, 2, 2)), 0.5),  # cut by an x face: half
    (Box((0, 0, -2), (2, 2, 2)), 0.25),  # two faces: a quarter
    (Box((0, 0, 0), (2, 2, 2)), 0.125),  # three faces: an octant
])
def test_sphere_cut_by_faces_has_its_share_within_the_stated_error(box, fraction):
    estimate = volume_in_box(SPHERE, (0.0, 0.0, 0.0), IDENTITY, box, resolution=32)
    exact = fraction * 4.0 / 3.0 * math.pi
    assert abs(estimate.volume - exact) <= estimate.error
    assert estimate.error < 0.02 * exact


def test_spherical_cap_against_its_closed_form():
    # The region keeps z > 0.4 of a unit sphere: cap volume pi h^2 (3 - h) / 3, h = 0.6.
    estimate = volume_in_box(SPHERE, (0.0, 0.0, 0.0), IDENTITY, Box((-2, -2, 0.4), (2, 2, 2)), resolution=32)
    exact = math.pi * 0.6 ** 2 * (3.0 - 0.6) / 3.0
    assert abs(estimate.volume - exact) <= estimate.error < 0.01 * exact


def _independent_cut_volume(shape, position, orientation, z_cut, samples=1_200_000, seed=3):
    """Plain Monte Carlo in the shape's own frame: volume with world z < z_cut, and 4 sigma."""
    rng = np.random.default_rng(seed)
    radius = shape.bounding_radius
    own = shape.centroid + rng.uniform(-radius, radius, (samples, 3))
    world = np.asarray(position) + (own - shape.centroid) @ quaternion_to_matrix(orientation).T
    hits = shape.contains(own) & (world[:, 2] < z_cut)
    p = hits.mean()
    cube = (2.0 * radius) ** 3
    return cube * p, 4.0 * cube * math.sqrt(p * (1.0 - p) / samples)


@pytest.mark.parametrize("shape", [
    BLOCK,
    PolySuperquadric(plus=(0.003, 0.0025, 0.0025), minus=(0.002, 0.0025, 0.0018), n1=3.0, n2=3.0),
])
def test_tilted_superquadric_cut_by_a_plane_against_monte_carlo(shape):
    scale = shape.bounding_radius
    position = np.array([0.1, -0.2, 0.3]) * scale
    z_cut = position[2] + 0.35 * scale
    estimate = volume_in_box(shape, position, TILT, Box(position - 3 * scale, (*(position[:2] + 3 * scale), z_cut)),
                             resolution=48)
    reference, reference_error = _independent_cut_volume(shape, position, TILT, z_cut)
    assert abs(estimate.volume - reference) <= estimate.error + reference_error
    assert 0.2 * shape.volume < estimate.volume < 0.95 * shape.volume  # really cut
    assert estimate.error < 2e-3 * shape.volume


def test_error_bound_holds_over_many_random_cuts():
    # Half-spaces through a sphere at random heights: exact cap volumes; the 99.5 % bound
    # may fail now and then, so allow 2 of 40.
    rng = np.random.default_rng(11)
    misses = 0
    for _ in range(40):
        height = rng.uniform(-0.9, 0.9)
        estimate = volume_in_box(SPHERE, (0.0, 0.0, 0.0), IDENTITY, Box((-2, -2, height), (2, 2, 2)),
                                 resolution=16, rng=rng)
        h = 1.0 - height
        misses += abs(estimate.volume - math.pi * h * h * (3.0 - h) / 3.0) > estimate.error
    assert misses <= 2


def test_multi_superquadric_overlap_counted_once():
    # Two unit spheres whose centres are 1 apart, cut by the plane through both centres:
    # half of the union, V_union = 2 V - lens, lens = 5 pi / 12 for d = 1.
    sphere = Superquadric(1.0, 1.0, 1.0, 2.0, 2.0)
    dumbbell = MultiSuperquadric([Element(sphere, offset=(-0.5, 0.0, 0.0)), Element(sphere, offset=(0.5, 0.0, 0.0))])
    union = 2 * 4.0 / 3.0 * math.pi - 5.0 * math.pi / 12.0
    estimate = volume_in_box(dumbbell, (0.0, 0.0, 0.0), IDENTITY, Box((-3, -3, -3), (3, 3, 0)), resolution=32)
    assert abs(estimate.volume - 0.5 * union) <= estimate.error < 0.01 * union


def test_region_sum_counts_inside_and_cut_bodies():
    positions = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 0.0, 0.0]])
    orientations = np.tile(IDENTITY, (4, 1))
    box = Box((-2.0, -2.0, -2.0), (10.0, 2.0, 2.0))  # body 2 cut in half, body 3 outside
    total = volume_in_region([SPHERE], np.zeros(4, dtype=int), positions, orientations, box, resolution=32)
    assert (total.inside, total.cut) == (2, 1)
    assert abs(total.volume - 2.5 * SPHERE.volume) <= total.error < 0.01 * SPHERE.volume
