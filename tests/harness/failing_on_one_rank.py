"""Not collected by the suite (no test_ prefix): run by test_mpi_abort.py to show that a
failure on one rank ends all ranks instead of hanging the others in a collective."""
import pytest


@pytest.mark.mpi(min_size=2)
def test_fails_on_rank_one_while_rank_zero_waits():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    if comm.rank == 1:
        assert False, "deliberate failure on rank 1"
    comm.Barrier()  # rank 0 would wait here forever without the abort
