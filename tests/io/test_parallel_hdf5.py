"""Parallel HDF5 through h5py's mpio driver: the foundation of the collective frame writer."""
import numpy as np
import pytest


def test_h5py_is_built_against_parallel_hdf5():
    import h5py

    assert h5py.get_config().mpi, "h5py must be built with HDF5_MPI=ON (scripts/setup)"


@pytest.mark.mpi(min_size=2)
def test_collective_write_of_rows_from_every_rank(mpi_tmp_path):
    import h5py
    from mpi4py import MPI

    from pardem.io.collective import write_rows_collective

    comm = MPI.COMM_WORLD
    # Uneven row counts per rank, as owned particles are; rank 1 deliberately owns none
    # on the second dataset to exercise the zero-row case of a collective write.
    counts = [3 + 2 * r for r in range(comm.size)]
    mine = counts[comm.rank]
    start = sum(counts[: comm.rank])
    rows = np.arange(start, start + mine, dtype=np.int64)
    values = np.column_stack([rows * 1.5, rows * -2.0, rows + 0.25]).astype(np.float64)

    path = mpi_tmp_path / "rows.h5"
    with h5py.File(path, "w", driver="mpio", comm=comm) as f:
        ids = f.create_dataset("id", (sum(counts),), dtype=np.int64)
        pos = f.create_dataset("position", (sum(counts), 3), dtype=np.float64)
        empty_on_one = f.create_dataset("sparse", (sum(counts) - counts[1],), dtype=np.float64)
        write_rows_collective(ids, start, rows)
        write_rows_collective(pos, start, values)
        # Rank 1 writes zero rows (h5py's high-level write would hang the other ranks).
        sparse_start = start if comm.rank < 1 else start - counts[1]
        n_sparse = 0 if comm.rank == 1 else mine
        write_rows_collective(empty_on_one, sparse_start, rows[:n_sparse] * 2.0)
    comm.Barrier()

    with h5py.File(path, "r") as f:
        all_rows = np.arange(sum(counts))
        np.testing.assert_array_equal(f["id"][...], all_rows)
        np.testing.assert_array_equal(f["position"][:, 0], all_rows * 1.5)
        np.testing.assert_array_equal(f["position"][:, 2], all_rows + 0.25)
        expected_sparse = np.concatenate(
            [np.arange(sum(counts[:r]), sum(counts[: r + 1])) * 2.0
             for r in range(comm.size) if r != 1])
        np.testing.assert_array_equal(f["sparse"][...], expected_sparse)


@pytest.mark.mpi(min_size=2)
def test_ranks_agree_on_a_reduction():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    assert comm.allreduce(comm.rank + 1) == comm.size * (comm.size + 1) // 2


def test_mismatched_dtype_is_refused(tmp_path):
    import h5py

    from pardem.io.collective import write_rows_collective

    with h5py.File(tmp_path / "x.h5", "w") as f:
        d = f.create_dataset("x", (4,), dtype=np.float64)
        with pytest.raises(TypeError):
            write_rows_collective(d, 0, np.arange(4, dtype=np.int64))
