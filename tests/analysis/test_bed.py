"""Bed analysis on constructed packings with known fractions, contacts and energies."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pardem.analysis.bed import Bed, analyze_bed, contact_pairs, free_surface_height, kinetic_energies
from pardem.analysis.volume import Box
from pardem.shapes import Superquadric
from pardem.shapes.quaternion import quaternion_to_matrix

RADIUS = 1e-3
DENSITY = 2500.0
SQUEEZE = 1e-4  # neighbours overlap by 2 SQUEEZE RADIUS: in contact without doubt
SPACING = 2.0 * RADIUS * (1.0 - SQUEEZE)
SPHERE = Superquadric(RADIUS, RADIUS, RADIUS, 2.0, 2.0)


def _bed(shape, position, container: Box, velocity=None, angular_velocity=None, orientation=None) -> Bed:
    count = len(position)
    return Bed(
        shapes=(shape,), mass=np.array([DENSITY * shape.volume]), inertia=DENSITY * np.asarray(shape.inertia)[None],
        shape_index=np.zeros(count, dtype=np.int64), position=np.asarray(position, dtype=np.float64),
        orientation=np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)) if orientation is None else orientation,
        velocity=np.zeros((count, 3)) if velocity is None else velocity,
        angular_velocity=np.zeros((count, 3)) if angular_velocity is None else angular_velocity,
        container=container, gravity=9.81, newton_tolerance=1e-10, newton_max_iterations=20)


def _cubic_lattice():
    """8 x 8 x 8 simple cubic spheres; a container and margin that put every bulk-region
    face through a plane of sphere centres, the region spanning whole lattice periods."""
    layers = 8
    index = np.arange(layers)
    i, j, k = np.meshgrid(index - 1, index - 1, index, indexing="ij")
    position = SPACING * np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)
    # surface z_s = top centre + R = 7 s + R; the region top z_s - m must be 5 s.
    margin = RADIUS + 2.0 * SPACING
    lo = SPACING - margin  # region lo = s on every axis
    container = Box((lo, lo, lo), (lo + 3 * SPACING + 2 * margin,) * 2 + (1.0,))
    return position, container, margin / (2.0 * RADIUS)


def test_simple_cubic_lattice_bulk_fraction_is_pi_over_6():
    position, container, margin_diameters = _cubic_lattice()
    result = analyze_bed(_bed(SPHERE, position, container), margin_diameters=margin_diameters, resolution=16)
    assert result.region.lo == pytest.approx([SPACING] * 3, rel=1e-12)
    assert result.region.hi == pytest.approx([4 * SPACING, 4 * SPACING, 5 * SPACING], rel=1e-12)
    exact = (math.pi / 6.0) / (1.0 - SQUEEZE) ** 3
    assert result.region_volume.cut > 0 and result.region_volume.inside > 0
    assert abs(result.bulk_fraction - exact) <= result.bulk_fraction_error < 2e-3


def test_simple_cubic_lattice_global_fraction_and_heights():
    position, container, margin_diameters = _cubic_lattice()
    result = analyze_bed(_bed(SPHERE, position, container), margin_diameters=margin_diameters, resolution=8)
    floor = container.lo[2]
    height = 7 * SPACING + RADIUS - floor
    assert result.bed_height == pytest.approx(height, rel=1e-12)
    assert result.surface == pytest.approx(7 * SPACING + RADIUS, rel=1e-12)
    extent = container.hi - container.lo
    assert result.global_fraction == pytest.approx(512 * SPHERE.volume / (extent[0] * extent[1] * height), rel=1e-12)


def test_simple_cubic_lattice_coordination_six_in_the_bulk():
    position, container, margin_diameters = _cubic_lattice()
    result = analyze_bed(_bed(SPHERE, position, container), margin_diameters=margin_diameters, resolution=8)
    n = 8
    contacts = 3 * n * n * (n - 1)  # neighbour pairs along x, y and z
    assert result.contacts == contacts
    assert result.coordination == pytest.approx(2 * contacts / n ** 3)
    # Centres strictly inside: 2 x 2 x 3; those on the faces may fall either side.
    assert 2 * 2 * 3 <= result.bulk_bodies <= 4 * 4 * 5 and result.bulk_coordination == 6.0


def test_spheres_apart_by_a_hair_are_not_in_contact():
    gap = 2.0 * RADIUS * (1.0 + 1e-6)
    position = np.array([[0.0, 0.0, 0.0], [gap, 0.0, 0.0], [0.0, 2.0 * RADIUS * (1 - 1e-6), 0.0]])
    pairs = contact_pairs(_bed(SPHERE, position, Box((-1, -1, -1), (1, 1, 1))))
    assert pairs.tolist() == [[0, 2]]


def test_tilted_block_contacts_follow_the_orientation():
    block = Superquadric(2e-3, 0.5e-3, 0.5e-3, 6.0, 6.0)
    # Along x at 2.5 mm apart: lying along x they overlap; turned 90 degrees about z, apart.
    position = np.array([[0.0, 0.0, 0.0], [3.5e-3, 0.0, 0.0]])
    turned = np.array([[1.0, 0.0, 0.0, 0.0], [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]])
    assert len(contact_pairs(_bed(block, position, Box((-1, -1, -1), (1, 1, 1))))) == 1
    assert len(contact_pairs(_bed(block, position, Box((-1, -1, -1), (1, 1, 1)), orientation=turned))) == 0


def test_kinetic_energy_translational_and_rotational_in_the_world_frame():
    block = Superquadric(2e-3, 1e-3, 0.5e-3, 4.0, 4.0)
    q = np.array([0.8, 0.1, -0.5, 0.3]) / np.linalg.norm([0.8, 0.1, -0.5, 0.3])
    omega = np.array([[3.0, -1.0, 2.0]])
    bed = _bed(block, [[0.0, 0.0, 0.0]], Box((-1, -1, -1), (1, 1, 1)), velocity=np.array([[0.1, 0.2, -0.3]]),
               angular_velocity=omega, orientation=q[None])
    translational, rotational = kinetic_energies(bed)
    mass = DENSITY * block.volume
    assert translational[0] == pytest.approx(0.5 * mass * 0.14)
    rotation = quaternion_to_matrix(q)
    world_inertia = rotation @ (DENSITY * np.asarray(block.inertia)) @ rotation.T
    assert rotational[0] == pytest.approx(0.5 * omega[0] @ world_inertia @ omega[0])
    # A sphere's is 1/5 m R^2 w^2 whatever the orientation.
    sphere_bed = _bed(SPHERE, [[0.0, 0.0, 0.0]], Box((-1, -1, -1), (1, 1, 1)), angular_velocity=omega,
                      orientation=q[None])
    sphere_mass = DENSITY * SPHERE.volume
    assert kinetic_energies(sphere_bed)[1][0] == pytest.approx(0.2 * sphere_mass * RADIUS ** 2 * 14.0)


def test_a_stray_grain_raises_the_bed_height_but_not_the_free_surface():
    position, container, _ = _cubic_lattice()
    stray = np.vstack([position, [[3 * SPACING, 3 * SPACING, 30 * SPACING]]])
    bed = _bed(SPHERE, stray, container)
    surface, columns = free_surface_height(bed)
    assert surface == pytest.approx(7 * SPACING + RADIUS) and columns[0] * columns[1] >= 9
    assert analyze_bed(bed, resolution=8).bed_height == pytest.approx(30 * SPACING + RADIUS - container.lo[2])


def test_a_bed_too_shallow_for_the_margins_has_no_bulk_region():
    position = SPACING * np.array([[i, j, 0.0] for i in range(6) for j in range(6)])
    result = analyze_bed(_bed(SPHERE, position, Box((-RADIUS,) * 3, (6 * SPACING,) * 2 + (1.0,))))
    assert result.region is None and math.isnan(result.bulk_fraction) and math.isnan(result.bulk_coordination)
    assert result.global_fraction > 0.0
