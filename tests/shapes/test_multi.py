"""Multi-superquadric unions: exact disjoint path, numerical union integration, placement."""
import dataclasses
import math
import time

import numpy as np
import pytest
from scipy import integrate, optimize

from pardem.shapes.multi import (
    DEFAULT_RESOLUTION,
    Element,
    MultiSuperquadric,
    boxes_disjoint,
)
from pardem.shapes.quaternion import quaternion_to_matrix
from pardem.shapes.superquadric import PolySuperquadric, Superquadric

UNIT_SPHERE = Superquadric(1.0, 1.0, 1.0, 2, 2)
SPHERE_VOLUME = 4.0 / 3.0 * math.pi
QUARTER_TURN_Z = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))


def two_spheres(distance, resolution=DEFAULT_RESOLUTION):
    return MultiSuperquadric(
        [Element(UNIT_SPHERE, offset=(-distance / 2, 0, 0)), Element(UNIT_SPHERE, offset=(distance / 2, 0, 0))],
        resolution=resolution,
    )


def lens_volume(radius, distance):
    """Intersection of two spheres of equal radius at this centre distance."""
    return math.pi * (4 * radius + distance) * (2 * radius - distance) ** 2 / 12


def test_one_element_multi_equals_its_element():
    poly = PolySuperquadric(plus=(1.3, 0.8, 0.6), minus=(0.7, 1.1, 0.9), n1=3, n2=5)
    multi = MultiSuperquadric([Element(poly)])
    assert multi.elements_disjoint and multi.volume_error == 0.0
    assert multi.volume == pytest.approx(poly.volume, rel=1e-12)
    np.testing.assert_allclose(multi.centroid, poly.centroid, atol=1e-12)
    np.testing.assert_allclose(multi.inertia, poly.inertia, rtol=1e-12, atol=1e-12)
    assert multi.bounding_radius == pytest.approx(poly.bounding_radius, rel=1e-12)


def test_placed_element_moves_centroid_and_keeps_principal_moments():
    poly = PolySuperquadric(plus=(1.3, 0.8, 0.6), minus=(0.7, 1.1, 0.9), n1=3, n2=5)
    orientation = np.array([0.8, 0.2, -0.4, 0.4]) / np.linalg.norm([0.8, 0.2, -0.4, 0.4])
    offset = np.array([0.3, -2.0, 1.5])
    multi = MultiSuperquadric([Element(poly, offset=offset, orientation=orientation)])
    rotation = quaternion_to_matrix(orientation)
    np.testing.assert_allclose(multi.centroid, offset + rotation @ poly.centroid, atol=1e-12)
    np.testing.assert_allclose(multi.inertia, rotation @ poly.inertia @ rotation.T, atol=1e-12)
    np.testing.assert_allclose(multi.principal_moments, poly.principal_moments, rtol=1e-12)


def test_quarter_turn_about_z_swaps_inertia_diagonal():
    ellipsoid = Superquadric(3.0, 1.0, 0.5, 2, 2)
    turned = MultiSuperquadric([Element(ellipsoid, orientation=QUARTER_TURN_Z)])
    diagonal = np.diag(ellipsoid.inertia)
    np.testing.assert_allclose(np.diag(turned.inertia), diagonal[[1, 0, 2]], rtol=1e-12)
    np.testing.assert_allclose(turned.contains([[0.0, 2.5, 0.0], [2.5, 0.0, 0.0]]), [True, False])


def test_disjoint_spheres_follow_the_parallel_axis_theorem():
    distance = 2.5
    multi = two_spheres(distance)
    assert multi.elements_disjoint and multi.volume_error == 0.0
    mass = SPHERE_VOLUME
    own = 0.4 * mass
    expected = np.diag([2 * own, 2 * (own + mass * (distance / 2) ** 2), 2 * (own + mass * (distance / 2) ** 2)])
    assert multi.volume == pytest.approx(2 * mass, rel=1e-13)
    np.testing.assert_allclose(multi.inertia, expected, rtol=1e-12, atol=1e-12)
    assert distance / 2 + 1 <= multi.bounding_radius <= (distance / 2 + 1) * (1 + 1e-8)


def test_box_overlapping_but_disjoint_elements_integrate_to_the_closed_form():
    """Boxes overlap (numerical path) but the spheres do not: the excess must vanish."""
    offset = 1.05 / math.sqrt(2)
    multi = MultiSuperquadric(
        [Element(UNIT_SPHERE, offset=(-offset, -offset, 0)), Element(UNIT_SPHERE, offset=(offset, offset, 0))]
    )
    assert not multi.elements_disjoint
    assert multi.volume == pytest.approx(2 * SPHERE_VOLUME, rel=1e-12)
    own = 0.4 * SPHERE_VOLUME
    shift = SPHERE_VOLUME * offset**2
    expected = np.array([[2 * (own + shift), -2 * shift, 0], [-2 * shift, 2 * (own + shift), 0], [0, 0, 2 * (own + 2 * shift)]])
    np.testing.assert_allclose(multi.inertia, expected, atol=1e-10)


def test_overlapping_spheres_inertia_against_slice_integration():
    """Union of two unit spheres on the x-axis: its slice at x is the larger disc."""
    distance = 1.0
    multi = two_spheres(distance)

    def disc_radius_squared(x):
        return max(1 - (x - distance / 2) ** 2, 1 - (x + distance / 2) ** 2, 0.0)

    reach = 1 + distance / 2
    quad = lambda f: integrate.quad(f, -reach, reach, points=[0.0], epsabs=1e-13, limit=200)[0]
    volume = quad(lambda x: math.pi * disc_radius_squared(x))
    inertia_xx = quad(lambda x: math.pi * disc_radius_squared(x) ** 2 / 2)
    inertia_yy = quad(lambda x: math.pi * disc_radius_squared(x) ** 2 / 4 + math.pi * disc_radius_squared(x) * x * x)
    assert abs(multi.volume - volume) <= multi.volume_error
    np.testing.assert_allclose(np.diag(multi.inertia), [inertia_xx, inertia_yy, inertia_yy], rtol=5e-4)
    np.testing.assert_allclose(multi.inertia[np.triu_indices(3, 1)], 0.0, atol=5e-4 * inertia_xx)


@pytest.mark.parametrize("distance", [0.4, 1.0, 1.6])
def test_overlapping_spheres_have_the_lens_corrected_volume(distance):
    start = time.perf_counter()
    multi = two_spheres(distance)
    volume, error = multi.volume, multi.volume_error
    elapsed = time.perf_counter() - start
    expected = 2 * SPHERE_VOLUME - lens_volume(1.0, distance)
    assert not multi.elements_disjoint
    assert abs(volume - expected) <= error
    assert error < 1e-3 * expected
    assert elapsed < 1.5
    # Symmetric about the mid-plane: centroid at the origin; inertia about x is exact-ish.
    np.testing.assert_allclose(multi.centroid, 0.0, atol=1e-3)


def test_coincident_elements_count_once():
    shape = Superquadric(1.0, 0.7, 0.5, 6, 4)
    multi = MultiSuperquadric([Element(shape), Element(shape)])
    # The worst case for the integrator: the whole body is overlap.
    assert abs(multi.volume - shape.volume) <= multi.volume_error < 3e-3 * shape.volume
    np.testing.assert_allclose(multi.inertia, shape.inertia, atol=3e-3 * np.trace(shape.inertia))


def test_error_falls_as_resolution_rises():
    expected = 2 * SPHERE_VOLUME - lens_volume(1.0, 1.0)
    stated, actual = [], []
    for resolution in (12, 32, 96):
        multi = two_spheres(1.0, resolution)
        stated.append(multi.volume_error)
        actual.append(abs(multi.volume - expected))
    assert stated[0] > stated[1] > stated[2]
    assert all(a <= s for a, s in zip(actual, stated))
    assert actual[2] < actual[0]


def test_contains_is_the_union_and_bounding_radius_covers_it():
    multi = two_spheres(1.0)
    points = np.array([[-1.4, 0, 0], [1.4, 0, 0], [0, 0.8, 0], [0, 0.9, 0], [1.6, 0, 0]])
    np.testing.assert_array_equal(multi.contains(points), [True, True, True, False, False])
    rng = np.random.default_rng(5)
    samples = rng.uniform(-2, 2, (200_000, 3))
    inside = samples[multi.contains(samples)]
    assert np.max(np.linalg.norm(inside - multi.centroid, axis=1)) <= multi.bounding_radius
    assert multi.bounding_radius == pytest.approx(1.5, abs=2e-3)


def test_boxes_disjoint_separating_axes():
    identity = np.eye(3)
    half = np.ones(3)
    assert boxes_disjoint((np.zeros(3), identity, half), (np.array([2.01, 0, 0]), identity, half))
    assert not boxes_disjoint((np.zeros(3), identity, half), (np.array([1.99, 0, 0]), identity, half))
    turned = quaternion_to_matrix((math.cos(math.pi / 8), 0, 0, math.sin(math.pi / 8)))
    # A box turned 45 deg reaches sqrt(2) along x: separated at 2.5, overlapping at 2.3.
    assert boxes_disjoint((np.zeros(3), identity, half), (np.array([2.5, 0, 0]), turned, half))
    assert not boxes_disjoint((np.zeros(3), identity, half), (np.array([2.3, 0, 0]), turned, half))



def _boxes_intersect_by_linear_programming(box_a, box_b):
    """Independent check: is there a point inside both boxes? (|axes^T (p - c)| <= half)."""
    rows, bounds = [], []
    for centre, axes, half in (box_a, box_b):
        rows += [axes.T, -axes.T]
        bounds += [half + axes.T @ centre, half - axes.T @ centre]
    result = optimize.linprog(np.zeros(3), A_ub=np.vstack(rows), b_ub=np.concatenate(bounds), bounds=[(None, None)] * 3)
    return result.status == 0


def test_boxes_disjoint_agrees_with_linear_programming():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(300):
        boxes = []
        for _ in range(2):
            q = rng.normal(size=4)
            boxes.append((rng.uniform(-1.5, 1.5, 3), quaternion_to_matrix(q / np.linalg.norm(q)), rng.uniform(0.1, 1.0, 3)))
        separated = boxes_disjoint(*boxes)
        intersect = _boxes_intersect_by_linear_programming(*boxes)
        assert separated != intersect
        checked += separated
    assert 30 < checked < 270  # both outcomes exercised


def test_scaled_to_equal_volume_diameter():
    multi = two_spheres(1.0).scaled_to_equal_volume_diameter(0.004)
    assert 2 * multi.equal_volume_radius == pytest.approx(0.004, rel=1e-3)
    assert multi.elements[1].offset[0] == pytest.approx(-multi.elements[0].offset[0])


def test_validation_and_immutability():
    with pytest.raises(ValueError, match="at least one element"):
        MultiSuperquadric([])
    with pytest.raises(ValueError, match="resolution"):
        MultiSuperquadric([Element(UNIT_SPHERE)], resolution=2)
    with pytest.raises(ValueError, match="Superquadric or PolySuperquadric"):
        Element(two_spheres(1.0))
    with pytest.raises(ValueError, match="offset"):
        Element(UNIT_SPHERE, offset=(0, math.nan, 0))
    with pytest.raises(ValueError, match="non-zero"):
        Element(UNIT_SPHERE, orientation=(0, 0, 0, 0))
    multi = two_spheres(3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        multi.resolution = 8
    assert isinstance(multi.elements, tuple)
    assert Element(UNIT_SPHERE, orientation=(2, 0, 0, 0)).orientation == (1, 0, 0, 0)
