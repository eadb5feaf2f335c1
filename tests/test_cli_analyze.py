"""``pardem analyze FILE.h5 [--frame N]`` on a written file of a known packing; bad input exits 2."""
from __future__ import annotations

import math
import re
from pathlib import Path

import h5py
import numpy as np
from mpi4py import MPI

from pardem.cli import main
from pardem.io.frames import FrameWriter
from pardem.scene import parse_scene
from pardem.shapes import ShapeTable

RADIUS = 1e-3
LATTICE_SCENE = f"""
[simulation]
t_end = 0.01

[shapes.ball]
kind = "superquadric"
semi_axes = [{RADIUS}, {RADIUS}, {RADIUS}]
blockiness = [2.0, 2.0]

[[particles]]
shape = "ball"
position = [0.0, 0.0, 0.0]

[container]
box = [[{-RADIUS}, {-RADIUS}, {-RADIUS}], [{11 * RADIUS}, {11 * RADIUS}, 0.1]]
open_top = true
"""


def write_lattice(path: Path, frames: int = 1, scene_text: str = LATTICE_SCENE) -> Path:
    """6 x 6 x 7 touching spheres (spacing 2 R) in a box whose walls touch them: the bulk
    region (2 d_eq margins) is [3R, 7R]^2 x [3R, 9R], whole lattice periods: pi / 6."""
    scene = parse_scene(scene_text, file="lattice.toml")
    table = ShapeTable.from_shapes([spec.shape for spec in scene.shapes.values()])
    i, j, k = np.meshgrid(np.arange(6), np.arange(6), np.arange(7), indexing="ij")
    position = 2.0 * RADIUS * np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)
    count = len(position)
    velocity = np.zeros((count, 3))
    velocity[:, 2] = 0.01
    with FrameWriter(path, MPI.COMM_SELF, scene, table, dt=1e-5) as writer:
        for frame in range(frames):
            writer.write_frame(100 * frame, 1e-3 * frame, np.arange(count, dtype=np.int64),
                               np.zeros(count, dtype=np.int32), position,
                               np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)), velocity, np.zeros((count, 3)),
                               np.array([0.0, 1.0]), 1.0, 0)
    return path


def test_analyze_reports_the_lattice_numbers(tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5", frames=2)
    assert main(["analyze", str(path)]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert "frame         1 of 2 (step 100, t = 0.001 s), 252 particles, d_eq 2 mm" in out
    assert "bed height    h = 14 mm" in out
    volume = 4.0 / 3.0 * math.pi * RADIUS ** 3
    assert f"packing fraction {252 * volume / (12e-3 * 12e-3 * 14e-3):.4f} " in lines["global"]
    assert "bulk region   [3, 7] x [3, 7] x [3, 9] mm" in out
    fraction, error = map(float, re.search(r"packing fraction (\S+) \+- (\S+)", lines["bulk"]).groups())
    assert abs(fraction - math.pi / 6) <= error + 5e-5  # the report rounds to 4 digits
    assert lines["coordination"].startswith("coordination  ")
    energy = 0.5 * 2500.0 * volume * 0.01 ** 2
    assert f"kinetic       {energy:.4g} J per particle" in out


def test_without_a_container_or_gravity_analyze_reports_what_needs_neither(tmp_path, capsys):
    """No box: no height, fractions or bulk region, but the same contacts and energy; no
    gravity: the energy without its m g d_eq ratio."""
    assert main(["analyze", str(write_lattice(tmp_path / "boxed.h5"))]) == 0
    boxed = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    free = LATTICE_SCENE.split("[container]")[0].replace("t_end = 0.01", "t_end = 0.01\ngravity = [0.0, 0.0, 0.0]")
    assert main(["analyze", str(write_lattice(tmp_path / "free.h5", scene_text=free))]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert lines["packing"].startswith("packing       none: the scene has no [container]")
    assert not {"bed", "global", "free", "bulk"} & set(lines)
    assert lines["coordination"] == boxed["coordination"].split(";")[0]  # no bulk without a box
    energy = 0.5 * 2500.0 * 4.0 / 3.0 * math.pi * RADIUS ** 3 * 0.01 ** 2
    assert lines["kinetic"] == (f"kinetic       {energy:.4g} J per particle (translational {energy:.4g} J, "
                                f"rotational 0 J)")


def test_analyze_takes_a_frame_index(tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5", frames=2)
    assert main(["analyze", str(path), "--frame", "0"]) == 0
    assert "frame         0 of 2 (step 0, t = 0 s)" in capsys.readouterr().out


def test_a_frame_that_does_not_exist_exits_2_one_line(tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5")
    assert main(["analyze", str(path), "--frame", "3"]) == 2
    assert capsys.readouterr().err == f"{path}: --frame: no frame 3; frames 0..0 (or -1 for the last)\n"


def test_a_foreign_file_exits_2_one_line(tmp_path, capsys):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f["data"] = np.arange(3)
    assert main(["analyze", str(path)]) == 2
    assert capsys.readouterr().err == f"{path}: not a pardem output file (no pardem_version attribute)\n"
