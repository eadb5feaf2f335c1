"""Load balance: cost quantiles (serial) and a settled bed in a tall box (2+ ranks)."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.parallel.balance import cost_histogram, imbalance, quantile_bounds
from pardem.parallel.slabs import SlabDecomposition


def test_imbalance_is_max_over_mean():
    assert imbalance(np.array([1.0, 1.0, 1.0])) == 1.0
    assert imbalance(np.array([3.0, 0.0, 0.0])) == 3.0
    assert imbalance(np.array([2.0, 1.0, 3.0])) == 1.5
    assert imbalance(np.zeros(4)) == 1.0


def test_uniform_cost_gives_equal_slabs():
    np.testing.assert_array_equal(quantile_bounds(np.ones(8), 0.0, 8.0, 4, 0.5),
                                  [0.0, 2.0, 4.0, 6.0, 8.0])


def test_boundaries_interpolate_inside_a_bin():
    histogram = np.zeros(10)
    histogram[3] = 4.0                      # all the cost in [3, 4)
    np.testing.assert_array_equal(quantile_bounds(histogram, 0.0, 10.0, 4, 0.01),
                                  [0.0, 3.25, 3.5, 3.75, 10.0])


def test_boundaries_keep_every_slab_one_halo_wide():
    histogram = np.zeros(10)
    histogram[3] = 4.0
    bounds = quantile_bounds(histogram, 0.0, 10.0, 4, 1.0)
    np.testing.assert_array_equal(bounds, [0.0, 3.25, 4.25, 5.25, 10.0])
    histogram = np.zeros(10)
    histogram[9] = 1.0                      # all the cost at the top: pushed down
    np.testing.assert_array_equal(quantile_bounds(histogram, 0.0, 10.0, 3, 2.0),
                                  [0.0, 6.0, 8.0, 10.0])
    SlabDecomposition(2, bounds).check_width(1.0)


def test_no_cost_keeps_equal_slabs_and_too_many_slabs_are_refused():
    np.testing.assert_array_equal(quantile_bounds(np.zeros(16), 0.0, 3.0, 3, 0.1),
                                  [0.0, 1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="4 slabs of at least 1 do not fit"):
        quantile_bounds(np.ones(16), 0.0, 3.0, 4, 1.0)


def test_cost_histogram_sums_cost_per_bin_and_clips_the_faces():
    slabs = SlabDecomposition.equal(0, 0.0, 4.0, 2)
    histogram = cost_histogram(slabs, np.array([0.0, 0.5, 1.5, 3.99, 4.0]),
                               np.array([1.0, 2.0, 4.0, 8.0, 16.0]), 4)
    np.testing.assert_array_equal(histogram, [3.0, 4.0, 0.0, 24.0])


def settled_bed(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """z and cost (contact count + 1) of a bed 0.8 deep at the bottom of a box 10 tall:
    about six contacts inside the bed, fewer in its top layer."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.02, 0.8, count)
    contacts = np.where(z > 0.74, rng.integers(0, 4, count), rng.integers(4, 9, count))
    return z, contacts + 1.0


@pytest.mark.mpi(min_size=2)
def test_one_balance_evens_out_a_bed_at_the_bottom_of_a_tall_box():
    """On every rank count from 2 to the world size (sub-communicators)."""
    from mpi4py import MPI

    from pardem.parallel.balance import balance, rank_costs

    world = MPI.COMM_WORLD
    z, cost = settled_bed(6000, seed=21)
    halo = 0.05                                         # diameter 0.04 + skin 0.01
    for ranks in range(2, world.size + 1):
        comm = world.Split(0 if world.rank < ranks else MPI.UNDEFINED, world.rank)
        if comm != MPI.COMM_NULL:
            mine = np.arange(z.size) % ranks == comm.rank
            equal = SlabDecomposition.equal(2, 0.0, 10.0, ranks)
            before = imbalance(rank_costs(comm, equal, z[mine], cost[mine]))
            balanced = balance(comm, equal, z[mine], cost[mine], halo)
            after_costs = rank_costs(comm, balanced, z[mine], cost[mine])
            assert before == pytest.approx(ranks)      # everything in the bottom slab
            assert imbalance(after_costs) <= 1.1, (ranks, after_costs)
            assert after_costs.sum() == pytest.approx(cost.sum())
            balanced.check_width(halo)
            assert balanced.hi == 10.0 and balanced.bounds[-2] < 0.8
            # Every rank computes the same boundaries.
            everywhere = np.empty((comm.size, ranks + 1))
            comm.Allgather(balanced.bounds, everywhere)
            assert np.all(everywhere == balanced.bounds)
            comm.Free()
        world.Barrier()


@pytest.mark.mpi(min_size=2)
def test_a_negative_cost_on_one_rank_raises_on_every_rank():
    from mpi4py import MPI

    from pardem.parallel.balance import balance

    comm = MPI.COMM_WORLD
    cost = np.ones(10)
    if comm.rank == 1:
        cost[4] = -1.0
    with pytest.raises(ValueError, match="1 bodies have a negative or non-finite cost"):
        balance(comm, SlabDecomposition.equal(2, 0.0, 1.0, comm.size),
                np.linspace(0.0, 1.0, 10), cost, 0.1)


ROW_OF_BALLS = """
[simulation]
dt = 1e-5
steps = 1
decomposition_axis = "x"
[shapes.ball]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.0]
blockiness = [2.0, 2.0]
equal_volume_diameter = 0.002
[container]
box = [[0.0, 0.0, 0.0], [0.12, 0.01, 0.01]]
""" + "".join(f"""
[[particles]]
shape = "ball"
position = [{0.003 + 0.006 * k}, 0.005, 0.005]
""" for k in range(20))


@pytest.mark.mpi(min_size=2)
def test_balance_by_time_gives_the_slower_rank_fewer_bodies():
    """20 balls in a row, 10 per rank: rank 0 measured 2.5 s of force time, rank 1 1.5 s,
    so rank 0's bodies cost 0.25 each against 0.15 and half the total (2.0) is reached
    after 8 of them; on the counts alone (no contacts, equal costs) the split stays even."""
    from mpi4py import MPI

    from pardem.scene import parse_scene
    from pardem.simulation import Simulation

    world = MPI.COMM_WORLD
    comm = world.Split(0 if world.rank < 2 else MPI.UNDEFINED, world.rank)
    if comm != MPI.COMM_NULL:
        for by_time, rank0_expected in ((False, 10), (True, 8)):
            sim = Simulation(parse_scene(ROW_OF_BALLS), comm=comm)
            assert comm.allgather(sim.bodies.n_owned) == [10, 10]
            sim.timings["forces"] = 2.5 if comm.rank == 0 else 1.5
            sim.balance(by_time=by_time)
            owned = comm.allgather(sim.bodies.n_owned)
            assert sum(owned) == 20
            assert owned[0] == rank0_expected, (by_time, owned)
        comm.Free()
    world.Barrier()
