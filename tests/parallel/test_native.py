"""The ghost refresh's Alltoallv made from inside the step kernels (pardem.parallel.native)."""
import numpy as np
import pytest

from pardem.errors import RunError
from pardem.parallel.native import native_exchange
from pardem.scene import parse_scene
from pardem.simulation import Simulation


def test_an_mpi_whose_handles_are_not_pointers_gets_no_native_exchange(monkeypatch):
    from mpi4py import MPI

    assert native_exchange(MPI.COMM_WORLD) is not None  # Debian's Open MPI
    monkeypatch.setattr(MPI, "_sizeof", lambda handle: 4)  # MPICH's int handles
    assert native_exchange(MPI.COMM_WORLD) is None


@pytest.mark.mpi(min_size=2)
def test_the_kernels_alltoallv_moves_what_mpi4pys_does():
    """Messages of different lengths to each rank (one of them empty), counted and timed."""
    from mpi4py import MPI

    from pardem.parallel.native import alltoallv_doubles_call

    comm = MPI.COMM_WORLD
    rank, ranks = comm.rank, comm.size
    send_counts = np.array([(rank + 2 * d) % 4 for d in range(ranks)], dtype=np.int32)
    recv_counts = np.array([(s + 2 * rank) % 4 for s in range(ranks)], dtype=np.int32)
    send_displs = np.concatenate([[0], np.cumsum(send_counts)[:-1]]).astype(np.int32)
    recv_displs = np.concatenate([[0], np.cumsum(recv_counts)[:-1]]).astype(np.int32)
    send = rank * 100.0 + np.arange(send_counts.sum(), dtype=np.float64) + 0.25
    expected = np.full(recv_counts.sum(), np.nan)
    comm.Alltoallv([send, (send_counts.tolist(), send_displs.tolist()), MPI.DOUBLE],
                   [expected, (recv_counts.tolist(), recv_displs.tolist()), MPI.DOUBLE])
    received = np.full(recv_counts.sum(), np.nan)
    counters = np.zeros(2)
    code = alltoallv_doubles_call(tuple(native_exchange(comm)), send, send_counts,
                                  send_displs, received, recv_counts, recv_displs, counters)
    assert code == 0
    np.testing.assert_array_equal(received, expected)
    assert counters[1] == 1.0 and 0.0 <= counters[0] < 1.0


WALL_HIT = """
[simulation]
dt = 2e-4
steps = 1
gravity = [0.0, 0.0, 0.0]
decomposition_axis = "x"
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [-0.04, 0.0, 0.0]
[[particles]]
shape = "ball"
position = [0.0505, 0.0, 0.0]
velocity = [8.0, 0.0, 0.0]
[container]
box = [[-0.05, -0.01, -0.01], [0.06, 0.01, 0.01]]
"""


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("native", [True, False])
def test_a_blow_up_that_one_rank_alone_sees_stops_every_rank_at_its_step(native):
    """Particle 1 runs into the wall in the last rank's slab; the first rank holds only
    particle 0, at rest, and learns of the blow-up from the refresh header."""
    from mpi4py import MPI

    serial = Simulation(parse_scene(WALL_HIT), comm=MPI.COMM_SELF)
    with pytest.raises(RunError) as stopped:
        serial.step(40)
    last = serial.step_index
    assert "overlap of particle 1 and wall 1" in str(stopped.value)
    sim = Simulation(parse_scene(WALL_HIT), comm=MPI.COMM_WORLD)
    sim.native_exchange = native
    assert sim.domain.parallel and sim.bodies.n_owned == (1 if sim.domain.rank in (0, sim.domain.ranks - 1) else 0)
    with pytest.raises(RunError, match=f"blow-up at step {last} .*overlap of particle 1 and wall 1"):
        sim.step(40)
