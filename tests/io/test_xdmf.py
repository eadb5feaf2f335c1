"""The XDMF sidecar, read back by a real XDMF reader (meshio), not compared as text."""
from __future__ import annotations

import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).parent))
from test_frames import make_rows, scene_and_table, sorted_rows, write  # noqa: E402

from pardem.io.frames import FrameWriter  # noqa: E402


def read_every_frame(xdmf_path: Path) -> list[tuple[float, np.ndarray, dict[str, np.ndarray]]]:
    """(time, points, point data) of every grid of the temporal collection.

    meshio's TimeSeriesReader takes points and cells from one grid only (it assumes a
    fixed mesh); pointing it at each frame's grid in turn makes its own parser read
    every frame's Geometry and Topology as well as its Attributes.
    """
    frames = []
    with meshio.xdmf.TimeSeriesReader(xdmf_path) as reader:
        for k in range(reader.num_steps):
            reader.mesh_grid = reader.collection[k]
            points, cells = reader.read_points_cells()
            time, point_data, _ = reader.read_data(k)
            assert [block.type for block in cells] == ["vertex"]
            _check_dimensions(reader.collection[k], xdmf_path.parent)
            np.testing.assert_array_equal(cells[0].data.ravel(), np.arange(len(points)))
            frames.append((time, points, point_data))
    return frames


def _check_dimensions(grid, folder: Path) -> None:
    """meshio reads whole HDF5 datasets; ParaView trusts Dimensions, so check those too."""
    import h5py

    for item in grid.iter("DataItem"):
        file_name, dataset = item.text.strip().split(":")
        with h5py.File(folder / file_name, "r") as f:
            assert tuple(int(d) for d in item.get("Dimensions").split()) == f[dataset].shape, dataset
            assert int(item.get("Precision")) == f[dataset].dtype.itemsize, dataset


def check_frame(frame, rows, step, table) -> None:
    time, points, data = frame
    assert time == step * 1e-5
    assert points.shape == (len(rows["id"]), 3)
    # The file's row order is the writer's; compare through the ids it carries.
    order = np.argsort(data["id"])
    expected = sorted_rows(rows)
    np.testing.assert_array_equal(data["id"][order], expected["id"])
    np.testing.assert_array_equal(points[order], expected["position"])
    for name in ("shape", "orientation", "velocity", "angular_velocity", "contacts"):
        np.testing.assert_array_equal(data[name][order], expected[name], err_msg=name)
    assert data["orientation"].shape == (len(rows["id"]), 4)
    shape = expected["shape"]
    first = table.elem_params[table.shape_elem_start[shape]]
    np.testing.assert_allclose(data["shape_semi_axes"][order], 0.5 * (first[:, 0:6:2] + first[:, 1:6:2]),
                               rtol=1e-15)
    np.testing.assert_array_equal(data["shape_blockiness"][order], first[:, 6:8])
    np.testing.assert_array_equal(data["shape_equal_volume_radius"][order], table.shape_equal_radius[shape])


def test_meshio_reads_every_frame(tmp_path):
    scene, table = scene_and_table()
    path = tmp_path / "bed.h5"
    frames = {0: make_rows(np.arange(12), seed=1), 40: make_rows(np.arange(30)[::-1].copy(), seed=2),
              80: make_rows(np.arange(7), seed=3)}
    with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
        for step, rows in frames.items():
            write(writer, step, rows)
    xdmf = tmp_path / "bed.xdmf"
    assert xdmf.is_file()
    assert "bed.h5.partial" not in xdmf.read_text()  # the sidecar names the final file
    read = read_every_frame(xdmf)
    assert len(read) == 3
    for frame, (step, rows) in zip(read, frames.items()):
        check_frame(frame, rows, step, table)
    # A poly-superquadric's glyph uses its mean semi-axes: (r+ + r-) / 2 per axis.
    pebble = read[0][2]["shape_semi_axes"][read[0][2]["shape"] == 1][0]
    np.testing.assert_allclose(pebble, [0.0025, 0.0025, 0.00215], rtol=1e-15)


@pytest.mark.mpi(min_size=2)
def test_meshio_reads_a_two_rank_file(mpi_tmp_path):
    comm = MPI.COMM_WORLD
    scene, table = scene_and_table()
    path = mpi_tmp_path / "two.h5"
    everything = {0: make_rows(np.arange(25), seed=4), 1: make_rows(np.arange(9), seed=5)}
    with FrameWriter(path, comm, scene, table, dt=1e-5) as writer:
        write(writer, 0, make_rows(np.arange(25)[comm.rank::comm.size], seed=4))
        write(writer, 1, make_rows(np.arange(9) if comm.rank == 0 else np.arange(0), seed=5))
    comm.Barrier()
    if comm.rank == 0:
        read = read_every_frame(mpi_tmp_path / "two.xdmf")
        assert len(read) == 2
        for frame, (step, rows) in zip(read, everything.items()):
            check_frame(frame, rows, step, table)
    comm.Barrier()
