"""Rank-count invariance of a decomposed run: the same scene on 1 and on K ranks gives
bit-identical trajectories (canonical pair order, per-body sums in partner-id order,
ghosts refreshed with the owners' exact values)."""
import numpy as np
import pytest

from pardem.scene import parse_scene
from pardem.simulation import Simulation

MIXED_BED = """
[simulation]
dt = 1e-5
steps = 1
gravity = [0.0, 0.0, -9.81]
decomposition_axis = "x"
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]
equal_volume_diameter = 0.005
[shapes.pebble]
kind = "poly-superquadric"
semi_axes_plus = [1.5, 1.0, 1.0]
semi_axes_minus = [0.8, 1.0, 0.7]
blockiness = [3.0, 3.0]
equal_volume_diameter = 0.005
[shapes.peanut]
kind = "multi-superquadric"
elements = [
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-0.7, 0.0, 0.0] },
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [0.7, 0.0, 0.0] },
]
equal_volume_diameter = 0.005
[[insert]]
shape = "grain"
count = 14
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.05]]
seed = 1
velocity = [0.0, 0.0, -1.0]
[[insert]]
shape = "pebble"
count = 14
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.05]]
seed = 2
velocity = [0.0, 0.0, -1.0]
[[insert]]
shape = "peanut"
count = 14
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.05]]
seed = 3
velocity = [0.0, 0.0, -1.0]
[container]
box = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.06]]
"""


def _by_id(sim):
    b = sim.bodies
    n = b.n_owned
    order = np.argsort(b.id[:n])
    return {name: getattr(b, name)[:n][order] for name in
            ("id", "position", "velocity", "quaternion", "angular_momentum")}


@pytest.mark.mpi(min_size=2)
def test_two_ranks_reproduce_one_rank_bit_for_bit():
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(MIXED_BED)
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    assert decomposed.domain.parallel
    # bodies straddle the slab boundary: some rank holds ghosts
    assert world.allreduce(len(decomposed.bodies) - decomposed.bodies.n_owned) > 0
    for _ in range(8):
        reference.step(500)
        decomposed.step(500)
    assert world.allreduce(decomposed.bodies.n_owned) == len(reference.bodies)
    assert reference.contact_count() > 20
    mine = _by_id(decomposed)
    full = _by_id(reference)
    rows = np.searchsorted(full["id"], mine["id"])
    for name, values in mine.items():
        np.testing.assert_array_equal(values, full[name][rows], err_msg=name)
    assert decomposed.contact_count() == reference.contact_count()


@pytest.mark.mpi(min_size=2)
def test_too_many_ranks_for_the_domain_is_bad_input_naming_the_usable_count():
    from mpi4py import MPI

    from pardem.errors import InputError

    narrow = MIXED_BED.replace("[0.03, 0.015, 0.06]", "[0.012, 0.015, 0.06]").replace(
        "[0.03, 0.015, 0.05]", "[0.012, 0.015, 0.05]").replace("count = 14", "count = 2")
    with pytest.raises(InputError, match=r"simulation.decomposition_axis: .*at most 1 rank"):
        Simulation(parse_scene(narrow), comm=MPI.COMM_WORLD)
