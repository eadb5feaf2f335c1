"""Slab decomposition: ownership, the outside-the-domain error, the width rule (serial)."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.parallel.slabs import (OutsideDomainError, SlabDecomposition, domain_extent, halo_width,
                                   scene_extent)


def test_equal_slabs_split_the_extent_evenly():
    slabs = SlabDecomposition.equal(2, -1.0, 2.0, 3)
    np.testing.assert_array_equal(slabs.bounds, [-1.0, 0.0, 1.0, 2.0])
    assert (slabs.ranks, slabs.lo, slabs.hi, slabs.axis) == (3, -1.0, 2.0, 2)


def test_owner_of_uses_half_open_slabs_and_gives_the_top_face_to_the_last():
    slabs = SlabDecomposition(0, np.array([0.0, 1.0, 3.0, 4.0]))
    x = np.array([0.0, 0.999, 1.0, 2.5, 3.0, 3.999, 4.0])
    np.testing.assert_array_equal(slabs.owner_of(x), [0, 0, 1, 1, 2, 2, 2])


def test_owner_of_names_every_body_in_no_slab():
    slabs = SlabDecomposition.equal(1, 0.0, 1.0, 2)
    ids = np.array([10, 11, 12, 13, 14])
    with pytest.raises(OutsideDomainError) as caught:
        slabs.owner_of(np.array([0.5, np.inf, 0.2, np.nan, 1.5]), ids)
    np.testing.assert_array_equal(caught.value.ids, [11, 13])
    assert "2 bodies have a non-finite centre coordinate along axis 1" in str(caught.value)
    assert "ids 11, 13" in str(caught.value)


def test_the_end_slabs_are_open_ended_and_no_bodies_is_fine():
    """A centre beyond the domain's faces belongs to the end slab on its side (as on one
    rank, nothing bounds a body); only NaN and inf are in no slab."""
    slabs = SlabDecomposition.equal(0, 0.0, 1.0, 2)
    np.testing.assert_array_equal(
        slabs.slab_index(np.array([-5.0, -1e-300, 0.5, 1.0, 1.0 + 1e-15, 7.0, -np.inf])),
        [0, 0, 1, 1, 1, 1, -1])
    assert SlabDecomposition.equal(0, 0.0, 1.0, 1).slab_index(np.array([-3.0, 9.0])).tolist() == [0, 0]
    assert slabs.owner_of(np.empty(0)).shape == (0,)


def test_check_width_refuses_a_slab_narrower_than_the_halo_with_the_usable_rank_count():
    slabs = SlabDecomposition.equal(2, 0.0, 1.0, 4)          # slabs 0.25 wide
    slabs.check_width(0.25)
    with pytest.raises(ValueError) as caught:
        slabs.check_width(0.3)
    assert str(caught.value) == (
        "slab 0 along axis 2 is 0.25 wide, narrower than the halo 0.3 (largest body "
        "diameter + skin); the domain [0, 1] takes at most 3 ranks")


def test_check_width_names_the_narrow_slab_of_uneven_bounds():
    slabs = SlabDecomposition(0, np.array([0.0, 0.5, 0.6, 1.0]))
    with pytest.raises(ValueError, match=r"slab 1 .* at most 9 ranks"):
        slabs.check_width(0.1 + 1e-9)


def test_max_ranks_is_floor_of_extent_over_halo_and_at_least_one():
    slabs = SlabDecomposition.equal(0, 0.0, 1.0, 2)
    assert slabs.max_ranks(0.1) == 10       # 1 / 0.1 rounds to 9.999...: still 10 fit
    assert slabs.max_ranks(0.3) == 3
    assert slabs.max_ranks(5.0) == 1
    SlabDecomposition.equal(0, 0.0, 1.0, 1).check_width(5.0)   # one slab: no neighbours


@pytest.mark.parametrize("bounds", [[0.0], [0.0, 0.0], [1.0, 0.5], [0.0, np.inf]])
def test_bad_bounds_are_refused(bounds):
    with pytest.raises(ValueError):
        SlabDecomposition(0, np.array(bounds))



SCENE_WITHOUT_CONTAINER = """
[simulation]
steps = 10
[shapes.grain]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.003]
blockiness = [4.0, 4.0]
[[particles]]
shape = "grain"
position = [-0.02, 0.0, 0.0]
[[insert]]
shape = "grain"
count = 20
region = [[0.0, 0.0, 0.0], [0.03, 0.03, 0.03]]
"""


@pytest.mark.parametrize("container", ["", "[container]\nbox = [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]]\n"])
def test_the_extent_check_estimates_holds_the_extent_of_the_run(container):
    """`pardem check`'s extent (before insertion) against the run's (after it): the same
    box with a container; without one, the explicit body and the insertion region's
    span, grown by the margin, which holds the run's (the inserted bodies span less)."""
    from pardem.scene import parse_scene
    from pardem.simulation import Simulation

    scene = parse_scene(SCENE_WITHOUT_CONTAINER + container)
    sim = Simulation(scene)
    bound = scene.shapes["grain"].shape.bounding_radius
    for axis in range(3):
        run = domain_extent(scene, axis, sim.bodies.position,
                            sim.table.shape_bound_radius[sim.bodies.shape])
        estimate = scene_extent(scene, axis)
        if container:
            assert estimate == run == (-0.05, 0.05)
            continue
        assert estimate[0] <= run[0] and estimate[1] >= run[1]
        lo = -0.02 - bound if axis == 0 else -bound
        span = 0.03 - lo
        assert estimate == pytest.approx((lo - 0.5 * span, 0.03 + 0.5 * span), rel=1e-12)


def test_the_halo_is_a_bounding_diameter_and_the_skin():
    assert halo_width(0.002, 0.0004) == pytest.approx(0.0044)
