"""``pardem info FILE.h5``: the summary, and one-line exit-2 errors for bad files."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).parent / "io"))
from test_frames import SCENE, make_rows, scene_and_table, write  # noqa: E402

from pardem.cli import main  # noqa: E402
from pardem.io.frames import FrameWriter  # noqa: E402


def _output(path: Path, finish: bool = True) -> Path:
    scene, table = scene_and_table()
    writer = FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5)
    write(writer, 0, make_rows(np.arange(20), seed=1), time=0.0)
    write(writer, 500, make_rows(np.arange(18), seed=2), time=0.005, solver_failures=2)
    if finish:
        writer.close()
        return path
    writer.abandon()
    return writer.partial_path


def test_info_summarises_frames_particles_shapes_and_metadata(tmp_path, capsys):
    path = _output(tmp_path / "bed.h5")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    scene, _ = scene_and_table()
    grain = scene.shapes["grain"].shape
    assert out[0] == f"file        {path}"
    assert out[1] == "pardem      0.1.0, 1 rank, dt 1e-05 s"
    assert out[2] == 'simulation  dt = 1e-05, t_end = 0.01, output = "out.h5"'
    assert out[3] == "frames      2 (step 0 at t = 0 s to step 500 at t = 0.005 s)"
    assert out[4] == "particles   18 in the last frame (first frame 20)"
    assert out[5] == "last frame  solver failures 2, imbalance 1.25"
    assert out[6] == "shapes      3"
    assert out[7] == f"  0 grain: superquadric, volume {grain.volume:.6g} m^3, mass {2200 * grain.volume:.6g} kg"
    assert out[8].startswith("  1 pebble: poly-superquadric, volume ")
    assert out[9].startswith("  2 dumbbell: multi-superquadric, volume ")
    assert len(out) == 10


def test_info_accepts_a_partial_file_with_a_note(tmp_path, capsys):
    partial = _output(tmp_path / "cut.h5", finish=False)
    assert partial.name == "cut.h5.partial"
    assert main(["info", str(partial)]) == 0
    out = capsys.readouterr().out
    assert "incomplete run" in out.splitlines()[0]
    assert "frames      2" in out


def test_missing_file_names_a_partial_left_by_the_run(tmp_path, capsys):
    _output(tmp_path / "cut.h5", finish=False)
    assert main(["info", str(tmp_path / "cut.h5")]) == 2
    assert capsys.readouterr().err == f"{tmp_path / 'cut.h5'}: file not found (an unfinished run left cut.h5.partial)\n"


def _foreign_hdf5(path: Path) -> None:
    with h5py.File(path, "w") as f:
        f["data"] = np.arange(3)


def _not_hdf5(path: Path) -> None:
    path.write_text("[simulation]\nt_end = 1\n")


def _without_shape_names(path: Path) -> None:
    _output(path)
    with h5py.File(path, "r+") as f:
        del f["shapes/names"]


def _wrong_id_dtype(path: Path) -> None:
    _output(path)
    with h5py.File(path, "r+") as f:
        ids = f["frames/000000500/id"][...]
        del f["frames/000000500/id"]
        f["frames/000000500/id"] = ids.astype(np.float64)


def _truncated(path: Path) -> None:
    _output(path)
    with open(path, "r+b") as f:
        f.truncate(os.path.getsize(path) // 2)


def _stray_frame_name(path: Path) -> None:
    _output(path)
    with h5py.File(path, "r+") as f:
        f.create_group("frames/latest")


def _checkpoint(path: Path) -> None:
    from pardem.io.checkpoint import write_checkpoint
    from pardem.scene import parse_scene
    from pardem.simulation import Simulation

    write_checkpoint(path, Simulation(parse_scene(SCENE)))


@pytest.mark.parametrize("make, message", [
    (None, "file not found"),
    (_checkpoint, "a pardem checkpoint, not an output file: it restarts a run (pardem run "
                  "SCENE.toml --restart FILE); its frames are in the output beside it"),
    (_foreign_hdf5, "not a pardem output file (no pardem_version attribute)"),
    (_not_hdf5, "not a pardem output file (not an HDF5 file)"),
    (_without_shape_names, "/shapes/names: missing"),
    (_wrong_id_dtype, "/frames/000000500/id: is float64 (18,), must be int64 (N)"),
    (_stray_frame_name, "/frames/latest: not a frame (a 9-digit step group)"),
    (_truncated, None),
])
def test_bad_files_exit_2_with_one_line(tmp_path, capsys, make, message):
    path = tmp_path / "bad.h5"
    if make is not None:
        make(path)
    assert main(["info", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert len(captured.err.splitlines()) == 1 and captured.err.startswith(f"{path}: ")
    if message is not None:
        assert captured.err == f"{path}: {message}\n"


def test_info_from_the_shell_prints_no_traceback(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 64)  # an HDF5 signature and nothing valid after it
    env = {k: v for k, v in os.environ.items() if k not in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")}
    result = subprocess.run([sys.executable, "-m", "pardem", "info", str(path)], capture_output=True, text=True,
                            env=env, timeout=120)
    assert result.returncode == 2
    assert result.stderr.startswith(f"{path}: not a pardem output file") and "Traceback" not in result.stderr
    assert len(result.stderr.splitlines()) == 1


def test_info_reports_the_stored_scene(tmp_path):
    from pardem.io.reader import open_output

    with open_output(_output(tmp_path / "s.h5")) as output:
        assert output.attrs["scene"] == SCENE
        assert output.simulation_settings() == {"dt": 1e-5, "t_end": 0.01, "output": "out.h5"}
