"""Rank-count invariance of a decomposed run: the same scene on 1 and on K ranks gives
bit-identical trajectories (canonical pair order, per-body sums in partner-id order,
ghosts refreshed with the owners' exact values)."""
import numpy as np
import pytest

from pardem.scene import parse_scene
from pardem.simulation import Simulation

from mixed_bed import mixed_bed

MIXED_BED = mixed_bed(14, (0.03, 0.015, 0.06), 0.05)


def _by_id(sim):
    b = sim.bodies
    n = b.n_owned
    order = np.argsort(b.id[:n])
    return {name: getattr(b, name)[:n][order] for name in
            ("id", "position", "velocity", "quaternion", "angular_momentum")}


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("rolling_friction", [0.0, 0.05])
def test_two_ranks_reproduce_one_rank_bit_for_bit(rolling_friction):
    """With rolling friction too: its cap (forces.rolling) reads the ghosts' moments."""
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(MIXED_BED if rolling_friction == 0.0 else
                        mixed_bed(14, (0.03, 0.015, 0.06), 0.05,
                                  rolling_friction=rolling_friction))
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    assert decomposed.domain.parallel
    # bodies straddle the slab boundary: some rank holds ghosts
    assert world.allreduce(len(decomposed.bodies) - decomposed.bodies.n_owned) > 0
    touching_across = 0  # touching pairs with a ghost, summed over the legs
    for _ in range(8):
        reference.step(500)
        decomposed.step(500)
        touching = decomposed.pair_history.ints[:, 2] == 1
        ghost_row = decomposed.pairs[:, [0, 2]].max(axis=1) >= decomposed.bodies.n_owned
        touching_across += world.allreduce(int(np.count_nonzero(touching & ghost_row)))
    assert world.allreduce(decomposed.bodies.n_owned) == len(reference.bodies)
    assert reference.contact_count() > 20
    mine = _by_id(decomposed)
    full = _by_id(reference)
    rows = np.searchsorted(full["id"], mine["id"])
    for name, values in mine.items():
        np.testing.assert_array_equal(values, full[name][rows], err_msg=name)
    assert decomposed.contact_count() == reference.contact_count()
    # counters and energies: a pair across the boundary, evaluated on both ranks, counts once
    counted = np.array([decomposed.stats.contacts, decomposed.stats.solves,
                        decomposed.stats.iterations, decomposed.stats.total_solver_failures],
                       dtype=np.float64)
    np.testing.assert_array_equal(world.allreduce(counted), [
        reference.stats.contacts, reference.stats.solves, reference.stats.iterations,
        reference.stats.total_solver_failures])
    assert reference.stats.contacts > 10
    # ... and touching pairs did cross it during the run
    assert touching_across > 0
    # most rebuilds kept the ghosts (parallel.domain.redistribute), some did not
    assert 0 < decomposed.domain.unchanged_rebuilds < decomposed.stats.rebuilds
    assert abs(decomposed.mechanical_energy() / reference.mechanical_energy() - 1) < 1e-12


# Spheres on their centres, thrown down into a box across the x slabs: rotating, with
# friction, against each other and the walls.
SPHERE_BED = """
[simulation]
dt = 1e-5
steps = 1
gravity = [0.0, 0.0, -9.81]
decomposition_axis = "x"
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[insert]]
shape = "ball"
count = 60
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.05]]
seed = 11
velocity = [0.3, 0.0, -1.0]
[container]
box = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.06]]
"""


@pytest.mark.mpi(min_size=2)
def test_a_bed_of_centred_spheres_refreshes_no_orientation_and_reproduces_one_rank():
    """Nothing reads a centred sphere's orientation off a ghost, so its refresh leaves the
    quaternion out (9 float64 a ghost, not 13); the run is still one rank's bit for bit,
    orientations included."""
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(SPHERE_BED)
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    assert decomposed.domain.unrefreshed == ("quaternion",)
    assert Simulation(parse_scene(MIXED_BED), comm=world).domain.unrefreshed == ()
    touching_across = 0
    for count in (1, 499, 1500, 2000):
        reference.step(count)
        decomposed.step(count)
        plan = decomposed.domain.plan
        assert plan.refresh_widths == (3, 0, 3, 3)
        touching = decomposed.pair_history.ints[:, 2] == 1
        ghost_row = decomposed.pairs[:, [0, 2]].max(axis=1) >= decomposed.bodies.n_owned
        touching_across += world.allreduce(int(np.count_nonzero(touching & ghost_row)))
    assert touching_across > 0 and reference.contact_count() > 20
    assert np.any(reference.bodies.angular_momentum != 0.0)  # the balls do turn
    mine, full = _by_id(decomposed), _by_id(reference)
    rows = np.searchsorted(full["id"], mine["id"])
    for name, values in mine.items():
        np.testing.assert_array_equal(values, full[name][rows], err_msg=name)
    assert 0 < decomposed.domain.unchanged_rebuilds < decomposed.stats.rebuilds


@pytest.mark.mpi(min_size=2)
def test_too_many_ranks_for_the_domain_is_bad_input_naming_the_usable_count():
    from mpi4py import MPI

    from pardem.errors import InputError

    narrow = mixed_bed(2, (0.012, 0.015, 0.06), 0.05)
    with pytest.raises(InputError, match=r"simulation.decomposition_axis: .*at most 1 rank"):
        Simulation(parse_scene(narrow), comm=MPI.COMM_WORLD)


def _element_pair_ids(sim) -> set[tuple[int, int, int, int]]:
    """The listed element pairs as (id, element, id, element), lower id first."""
    ids = sim.bodies.id
    found = set()
    for bi, ei, bj, ej in sim.pairs.tolist():
        a, b = (int(ids[bi]), ei), (int(ids[bj]), ej)
        found.add(min(a, b) + max(a, b))
    return found


@pytest.mark.mpi(min_size=2)
def test_ghosts_are_the_bodies_within_the_pair_reach_of_another_slab():
    """A body is a ghost of the slabs within its bounding radius + the largest one + the
    skin: enough for every pair the one-rank run lists (the union over the ranks is its
    list), and no ghost further out (the slab halo's reach, a whole largest bounding
    diameter + the skin, sent 46 % more ghosts in the settled 1500-sphere bed)."""
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(MIXED_BED)
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    for _ in range(4):
        listed = set().union(*world.allgather(_element_pair_ids(decomposed)))
        assert listed == _element_pair_ids(reference)
        b = decomposed.bodies
        bounds = decomposed.domain.slab_bounds
        lo, hi = bounds[world.rank], bounds[world.rank + 1]
        x = b.position[b.n_owned:, decomposed._axis]
        outside = np.maximum(lo - x, x - hi)  # each ghost's distance to this slab
        bound = decomposed.table.shape_bound_radius
        reach = bound[b.shape[b.n_owned:]] + bound.max() + decomposed.skin
        assert np.all(outside <= reach * (1 + 1e-9))
        assert world.allreduce(len(x)) > 0
        reference.step(1000)
        decomposed.step(1000)


# No container: two grains collide, then fly out of the span the slabs were cut over
# (the domain is the bodies' span plus a margin) along the slab axis, one each way.
FLY_APART = """
[simulation]
dt = 1e-5
steps = 1
gravity = [0.0, 0.0, 0.0]
decomposition_axis = "x"
[shapes.grain]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.003]
blockiness = [4.0, 4.0]
[[particles]]
shape = "grain"
position = [0.0, 0.0, 0.0]
velocity = [0.5, 0.0, 0.0]
[[particles]]
shape = "grain"
position = [0.0046, 0.0005, 0.0]
velocity = [-0.5, 0.0, 0.0]
angular_velocity = [0.0, 30.0, 10.0]
"""


@pytest.mark.mpi(min_size=2)
def test_bodies_that_leave_the_slabs_span_go_on_as_on_one_rank():
    """The end slabs are open-ended (parallel.slabs): bodies beyond the span are the end
    ranks', not lost, and the run is the one-rank run bit for bit."""
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(FLY_APART)
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    lo, hi = decomposed.domain.slab_bounds[0], decomposed.domain.slab_bounds[-1]
    for _ in range(20):
        reference.step(1000)
        decomposed.step(1000)
    x = reference.bodies.position[:, 0]
    assert x.min() < lo and x.max() > hi  # both ends left behind
    assert reference.stats.contacts == 0 and reference.stats.rebuilds > 2
    mine, full = _by_id(decomposed), _by_id(reference)
    rows = np.searchsorted(full["id"], mine["id"])
    assert world.allreduce(len(rows)) == 2
    for name, values in mine.items():
        np.testing.assert_array_equal(values, full[name][rows], err_msg=name)
