"""The frame writer (pardem.io.frames) and reader (pardem.io.reader): round trips on one
and two ranks, a layout independent of the rank count, refusal of bad rows, and the
.partial file of a run that did not finish."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from mpi4py import MPI

from pardem.io.frames import FrameWriter
from pardem.io.reader import open_output
from pardem.scene import parse_scene
from pardem.shapes.table import ShapeTable

SCENE = """
[simulation]
dt = 1e-5
t_end = 0.01
output = "out.h5"
[materials.glass]
density = 2200.0
youngs_modulus = 6e10
poisson_ratio = 0.2
[shapes.grain]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.003]
blockiness = [4.0, 3.0]
material = "glass"
[shapes.pebble]
kind = "poly-superquadric"
semi_axes_plus = [0.003, 0.0025, 0.0025]
semi_axes_minus = [0.002, 0.0025, 0.0018]
blockiness = [3.0, 3.0]
[shapes.dumbbell]
kind = "multi-superquadric"
elements = [
  { semi_axes = [0.002, 0.002, 0.002], blockiness = [2.0, 2.0], offset = [-0.0025, 0, 0] },
  { semi_axes = [0.001, 0.002, 0.002], blockiness = [2.0, 2.0], offset = [0.0025, 0, 0], orientation = [0.7071, 0, 0, 0.7071] },
]
[[particles]]
shape = "grain"
position = [0.0, 0.0, 0.01]
"""
COLUMNS = ("id", "shape", "position", "orientation", "velocity", "angular_velocity")


def scene_and_table():
    scene = parse_scene(SCENE, file="test.toml")
    return scene, ShapeTable.from_shapes([spec.shape for spec in scene.shapes.values()])


def make_rows(ids: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Deterministic rows for the given ids (the same id gives the same values)."""
    ids = np.asarray(ids, dtype=np.int64)
    values = np.random.default_rng(seed).random((int(ids.max(initial=0)) + 1, 16))[ids]
    quaternion = values[:, 3:7] - 0.5
    quaternion /= np.linalg.norm(quaternion, axis=1, keepdims=True)
    return {"id": ids, "shape": (ids % 3).astype(np.int32), "position": np.ascontiguousarray(values[:, 0:3]),
            "orientation": quaternion, "velocity": np.ascontiguousarray(values[:, 7:10]),
            "angular_velocity": np.ascontiguousarray(values[:, 10:13]),
            "contacts": (ids % 7).astype(np.int32)}


def write(writer: FrameWriter, step: int, rows: dict[str, np.ndarray], **overrides) -> None:
    arguments = dict(step=step, time=step * 1e-5, slab_bounds=np.array([0.0, 0.5, 1.0]), imbalance=1.25,
                     solver_failures=3, extra={"contacts": rows["contacts"]})
    arguments.update(overrides)
    writer.write_frame(ids=rows["id"], shape=rows["shape"], position=rows["position"],
                       orientation=rows["orientation"], velocity=rows["velocity"],
                       angular_velocity=rows["angular_velocity"], **arguments)


def sorted_rows(rows: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    order = np.argsort(rows["id"])
    return {name: value[order] for name, value in rows.items()}


def test_serial_round_trip_is_bit_exact(tmp_path):
    scene, table = scene_and_table()
    path = tmp_path / "run.h5"
    permutation = np.random.default_rng(5).permutation(40)
    frames = {0: make_rows(permutation, seed=1), 250: make_rows(permutation[:31], seed=2)}
    with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
        for step, rows in frames.items():
            write(writer, step, rows)
        assert writer.partial_path.is_file() and not path.exists()
    assert path.is_file() and not Path(str(path) + ".partial").exists()

    with open_output(path) as output:
        assert not output.incomplete
        assert output.frames == [0, 250]
        assert output.attrs == {"pardem_version": "0.1.0", "scene": SCENE, "ranks": 1, "dt": 1e-5}
        assert output.shape_names == ["grain", "pebble", "dumbbell"]
        attrs = output.frame_attrs(250)
        assert attrs["step"] == 250 and attrs["time"] == 250 * 1e-5
        np.testing.assert_array_equal(attrs["slab_bounds"], [0.0, 0.5, 1.0])
        assert attrs["imbalance"] == 1.25 and attrs["solver_failures"] == 3
        for step, rows in frames.items():
            back = output.frame(step)
            expected = sorted_rows(rows)
            for name in (*COLUMNS, "contacts"):
                assert back[name].dtype == expected[name].dtype
                np.testing.assert_array_equal(back[name], expected[name], err_msg=name)
            np.testing.assert_array_equal(back["rank"], np.zeros(len(rows["id"]), dtype=np.int32))
            np.testing.assert_array_equal(back["shape_equal_volume_radius"],
                                          table.shape_equal_radius[expected["shape"]])


def test_shape_groups_hold_parameters_and_mass_properties(tmp_path):
    scene, table = scene_and_table()
    path = tmp_path / "shapes.h5"
    with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5):
        pass
    with open_output(path) as output:
        grain, pebble, dumbbell = (output.shapes[name] for name in output.shape_names)
    density = 2200.0
    spec = scene.shapes["grain"]
    assert grain["kind"] == "superquadric" and grain["material"] == "glass"
    np.testing.assert_array_equal(grain["semi_axes"], [0.002, 0.002, 0.003])
    np.testing.assert_array_equal(grain["blockiness"], [4.0, 3.0])
    assert grain["volume"] == spec.shape.volume and grain["mass"] == density * spec.shape.volume
    np.testing.assert_allclose(grain["inertia"], density * spec.shape.inertia, rtol=0, atol=0)
    np.testing.assert_array_equal(grain["principal_moments"], density * spec.shape.principal_moments)
    assert grain["equal_volume_radius"] == spec.shape.equal_volume_radius
    assert grain["bounding_radius"] == spec.shape.bounding_radius
    np.testing.assert_array_equal(pebble["semi_axes_plus"], [0.003, 0.0025, 0.0025])
    np.testing.assert_array_equal(pebble["semi_axes_minus"], [0.002, 0.0025, 0.0018])
    assert pebble["mass"] == 2500.0 * scene.shapes["pebble"].shape.volume  # the default material
    assert dumbbell["kind"] == "multi-superquadric" and "volume_error" in dumbbell
    np.testing.assert_array_equal(dumbbell["element_offset"], [[-0.0025, 0, 0], [0.0025, 0, 0]])
    np.testing.assert_array_equal(dumbbell["element_orientation"][1], table.elem_quat[3])
    np.testing.assert_array_equal(dumbbell["element_params"][1],
                                  [0.001, 0.001, 0.002, 0.002, 0.002, 0.002, 2.0, 2.0])
    np.testing.assert_array_equal(dumbbell["centroid"], scene.shapes["dumbbell"].shape.centroid)


@pytest.mark.parametrize("bad, message", [
    ({"position": np.zeros((4, 3), dtype=np.float32)}, "position is float32, must be float64"),
    ({"id": np.arange(4, dtype=np.int32)}, "id is int32, must be int64"),
    ({"shape": np.zeros(4, dtype=np.int64)}, "shape is int64, must be int32"),
    ({"orientation": np.zeros((4, 3))}, "orientation has shape (4, 3), must be (4, 4)"),
    ({"velocity": [[0.0] * 3] * 4}, "velocity is list, must be float64"),
    ({"shape": np.full(4, 3, dtype=np.int32)}, "shape index outside 0..2"),
])
def test_bad_rows_are_refused_and_the_file_stays_usable(tmp_path, bad, message):
    scene, table = scene_and_table()
    path = tmp_path / "bad.h5"
    rows = make_rows(np.arange(4), seed=3)
    with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
        with pytest.raises(ValueError, match="rank 0: " + message.replace("(", r"\(").replace(")", r"\)")):
            write(writer, 0, {**rows, **bad})
        write(writer, 0, rows)
        with pytest.raises(ValueError, match="frame 0 already written"):
            write(writer, 0, rows)
        with pytest.raises(ValueError, match="extra 'contacts' must be a numeric array with 4 rows"):
            write(writer, 1, rows, extra={"contacts": np.zeros(3)})
        with pytest.raises(ValueError, match="extra name 'rank' is reserved"):
            write(writer, 1, rows, extra={"rank": np.zeros(4)})
    with open_output(path) as output:
        assert output.frames == [0]


def test_an_exception_leaves_only_the_partial_file(tmp_path):
    scene, table = scene_and_table()
    path = tmp_path / "crash.h5"
    with pytest.raises(RuntimeError, match="unstable"):
        with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
            write(writer, 0, make_rows(np.arange(6), seed=4))
            raise RuntimeError("unstable")
    assert not path.exists() and not (tmp_path / "crash.xdmf").exists()
    with open_output(writer.partial_path) as output:
        assert output.incomplete and output.frames == [0]


def test_a_killed_run_keeps_the_frames_flushed_so_far(tmp_path):
    # os._exit skips every close and destructor, as SIGKILL would.
    script = f"""
import os, sys
import numpy as np
from mpi4py import MPI
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_frames import FrameWriter, make_rows, scene_and_table, write
scene, table = scene_and_table()
writer = FrameWriter({str(tmp_path / 'killed.h5')!r}, MPI.COMM_SELF, scene, table, dt=1e-5)
write(writer, 0, make_rows(np.arange(8), seed=1))
write(writer, 10, make_rows(np.arange(9), seed=2))
os._exit(9)
"""
    env = {k: v for k, v in os.environ.items() if k not in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")}
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 9, result.stderr
    assert not (tmp_path / "killed.h5").exists()
    with open_output(tmp_path / "killed.h5.partial") as output:
        assert output.frames == [0, 10]
        np.testing.assert_array_equal(output.frame(10)["position"], make_rows(np.arange(9), seed=2)["position"])


# ----------------------------------------------------------------------------- two ranks


def _owned(ids: np.ndarray, comm) -> np.ndarray:
    """Every rank's share of ids: round robin, so offsets and orders differ between ranks."""
    return np.ascontiguousarray(ids[comm.rank::comm.size])


@pytest.mark.mpi(min_size=2)
def test_two_rank_frames_with_a_rank_owning_nothing(mpi_tmp_path):
    comm = MPI.COMM_WORLD
    scene, table = scene_and_table()
    path = mpi_tmp_path / "two.h5"
    all_ids = np.random.default_rng(7).permutation(57)
    everything = {5: make_rows(all_ids, seed=1), 10: make_rows(all_ids[:20], seed=2)}
    with FrameWriter(path, comm, scene, table, dt=1e-5) as writer:
        # Frame 5: only rank 0 owns rows (a collective write with an empty rank).
        mine = everything[5] if comm.rank == 0 else make_rows(all_ids[:0], seed=1)
        write(writer, 5, mine)
        write(writer, 10, make_rows(_owned(all_ids[:20], comm), seed=2))
    comm.Barrier()
    with open_output(path) as output:
        assert output.frames == [5, 10] and output.attrs["ranks"] == comm.size
        for step, rows in everything.items():
            back, expected = output.frame(step), sorted_rows(rows)
            for name in (*COLUMNS, "contacts"):
                np.testing.assert_array_equal(back[name], expected[name], err_msg=f"{step} {name}")
        np.testing.assert_array_equal(output.frame(5)["rank"], np.zeros(57, dtype=np.int32))
        owner = {int(i): k % comm.size for k, i in enumerate(all_ids[:20])}
        back = output.frame(10)
        np.testing.assert_array_equal(back["rank"], [owner[int(i)] for i in back["id"]])
    comm.Barrier()


@pytest.mark.mpi(min_size=2)
def test_layout_does_not_depend_on_the_number_of_ranks(mpi_tmp_path):
    comm = MPI.COMM_WORLD
    scene, table = scene_and_table()
    ids = np.random.default_rng(8).permutation(33)
    rows = make_rows(ids, seed=9)
    parallel, serial = mpi_tmp_path / "parallel.h5", mpi_tmp_path / "serial.h5"
    with FrameWriter(parallel, comm, scene, table, dt=1e-5) as writer:
        write(writer, 3, make_rows(_owned(ids, comm), seed=9))
    if comm.rank == 0:
        with FrameWriter(serial, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
            write(writer, 3, rows)
    comm.Barrier()

    def layout(path):
        items = {}
        with h5py.File(path, "r") as f:
            f.visititems(lambda name, obj: items.__setitem__(
                name, (obj.dtype, obj.shape) if isinstance(obj, h5py.Dataset) else "group"))
            attrs = {name: f.attrs[name] for name in f.attrs if name != "ranks"}
        return items, attrs

    one, two = layout(serial), layout(parallel)
    assert one == two
    with open_output(serial) as a, open_output(parallel) as b:
        assert a.attrs["ranks"] == 1 and b.attrs["ranks"] == comm.size
        frame_a, frame_b = a.frame(3), b.frame(3)
        assert frame_a.keys() == frame_b.keys()
        for name in frame_a:
            if name != "rank":
                np.testing.assert_array_equal(frame_a[name], frame_b[name], err_msg=name)
        for name in a.shape_names:
            for key, value in a.shapes[name].items():
                np.testing.assert_array_equal(value, b.shapes[name][key])
    comm.Barrier()


@pytest.mark.mpi(min_size=2)
def test_a_problem_on_one_rank_is_raised_on_every_rank(mpi_tmp_path):
    comm = MPI.COMM_WORLD
    scene, table = scene_and_table()
    path = mpi_tmp_path / "agree.h5"
    rows = make_rows(_owned(np.arange(12), comm), seed=1)
    with FrameWriter(path, comm, scene, table, dt=1e-5) as writer:
        bad = {**rows, "velocity": rows["velocity"].astype(np.float32)} if comm.rank == 1 else rows
        with pytest.raises(ValueError, match="rank 1: velocity is float32"):
            write(writer, 0, bad)
        with pytest.raises(ValueError, match="differ between ranks"):
            write(writer, 0, rows, time=float(comm.rank))
        with pytest.raises(ValueError, match="differ between ranks"):
            write(writer, 0, rows, extra={} if comm.rank == 0 else {"contacts": rows["contacts"]})
        write(writer, 0, rows)
    comm.Barrier()
    with open_output(path) as output:
        np.testing.assert_array_equal(output.frame(0)["id"], np.arange(12))
    comm.Barrier()
