"""The command line (pardem.cli): exit codes, one-line errors, check's numbers, run's hand-off."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pardem.cli import main
from pardem import simulation
from pardem.cli.console import Console
from pardem.scene import parse_scene

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = REPO / "src" / "pardem" / "data" / "default.toml"
SPHERE = """
[simulation]
t_end = 0.1
[materials.glass]
density = 2200.0
youngs_modulus = 6e10
poisson_ratio = 0.2
[shapes.ball]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.002]
blockiness = [2.0, 2.0]
material = "glass"
[[particles]]
shape = "ball"
position = [0.0, 0.0, 0.01]
"""


def _pardem(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")}
    return subprocess.run([sys.executable, "-m", "pardem", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=120)


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _value(output: str, label: str) -> str:
    return next(line for line in output.splitlines() if line.strip().startswith(label)).split(None, len(label.split()))[-1]


def test_check_reports_sphere_mass_and_inertia(tmp_path, capsys):
    assert main(["check", _write(tmp_path, SPHERE)]) == 0
    out = capsys.readouterr().out
    mass = 2200.0 * 4.0 / 3.0 * math.pi * 0.002**3
    assert float(_value(out, "mass").split()[0]) == pytest.approx(mass, rel=1e-5)
    assert float(_value(out, "volume").split()[0]) == pytest.approx(4.0 / 3.0 * math.pi * 0.002**3, rel=1e-5)
    moments = _value(out, "principal moments").split("]")[0].strip("[").split(",")
    assert [float(m) for m in moments] == pytest.approx([0.4 * mass * 0.002**2] * 3, rel=1e-5)
    assert float(_value(out, "bounding radius").split()[0]) == pytest.approx(0.002, rel=1e-5)
    assert "particles          1 (1 explicit, 0 inserted)" in out
    assert out.rstrip().endswith("ok")


def test_check_quiet_prints_nothing_and_verbose_prints_elements(tmp_path, capsys):
    scene = _write(tmp_path, SPHERE)
    assert main(["--quiet", "check", scene]) == 0
    assert capsys.readouterr().out == ""
    assert main(["check", scene, "--verbose"]) == 0
    assert "element 0: params [0.002, 0.002" in capsys.readouterr().out


def test_default_scene_passes_check(capsys):
    assert main(["check", str(DEFAULT_SCENE)]) == 0
    out = capsys.readouterr().out
    assert "particles          200 (0 explicit, 200 inserted)" in out
    assert float(_value(out, "equal-vol. radius").split()[0]) == pytest.approx(0.0025)
    assert out.rstrip().endswith("ok")


def test_shape_library_passes_check(capsys):
    assert main(["check", str(REPO / "runs" / "shapes.toml")]) == 0
    out = capsys.readouterr().out
    for name in ("sphere", "cylinder", "cube", "egg", "dumbbell", "cross", "L", "tetrahedral-cluster"):
        assert f"shape '{name}'" in out
    radii = [float(line.split()[2]) for line in out.splitlines() if "equal-vol. radius" in line]
    assert len(radii) >= 16 and radii == pytest.approx([0.0025] * len(radii), rel=1e-9)
    assert out.rstrip().endswith("ok")


@pytest.mark.parametrize("argv_tail, key", [
    (("check",), "shapes.ball.blockiness[0]: must be between 2 and 10, got 1.5"),
    (("run",), "shapes.ball.blockiness[0]: must be between 2 and 10, got 1.5"),
])
def test_bad_scene_is_one_line_exit_2(tmp_path, capsys, argv_tail, key):
    scene = _write(tmp_path, SPHERE.replace("[2.0, 2.0]", "[1.5, 2.0]"))
    assert main([*argv_tail, scene]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"{scene}: {key}\n" and captured.out == ""


def test_missing_scene_file_subprocess(tmp_path):
    result = _pardem("run", "nothere.toml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr == "nothere.toml: file not found\n"


def test_toml_syntax_error_subprocess(tmp_path):
    _write(tmp_path, "[simulation]\nt_end = 1.0\n[shapes.ball\n")
    result = _pardem("check", "scene.toml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith("scene.toml: line 3, column 13: TOML syntax error")
    assert "Traceback" not in result.stderr and len(result.stderr.splitlines()) == 1


def test_check_imports_neither_h5py_nor_mpi4py(tmp_path):
    code = ("import sys; from pardem.cli import main; code = main(['-q', 'check', sys.argv[1]]); "
            "print(code, 'h5py' in sys.modules, 'mpi4py' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code, _write(tmp_path, SPHERE)], capture_output=True, text=True,
                            timeout=120, env={k: v for k, v in os.environ.items() if k != "OMPI_COMM_WORLD_SIZE"})
    assert result.stdout.split() == ["0", "False", "False"], result.stderr


def test_run_hands_the_scene_to_the_simulator(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(simulation, "run", lambda scene, out, restart, console, stops=None: calls.append((scene, out, restart)))
    restart = _write(tmp_path, "", "bed.restart.h5")
    assert main(["run", _write(tmp_path, SPHERE), "--out", str(tmp_path / "o.h5"), "--restart", restart]) == 0
    (scene, out, given_restart), = calls
    assert scene.shape_names == ("ball",) and out == str(tmp_path / "o.h5") and given_restart == restart


def test_no_arguments_runs_the_default_scene(capsys, monkeypatch):
    calls = []
    monkeypatch.setattr(simulation, "run", lambda scene, out, restart, console, stops=None: calls.append((scene, out)))
    assert main([]) == 0
    (scene, out), = calls
    assert scene.particle_count == 200 and out == "default.h5"


def test_run_rejects_missing_restart_and_output_folder(tmp_path, capsys):
    scene = _write(tmp_path, SPHERE)
    assert main(["run", scene, "--restart", str(tmp_path / "gone.h5")]) == 2
    assert capsys.readouterr().err == f"{tmp_path / 'gone.h5'}: file not found\n"
    assert main(["run", scene, "--out", str(tmp_path / "no" / "o.h5")]) == 2
    assert "cannot write: folder" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "check"])
def test_an_output_that_is_a_folder_is_refused_before_the_run(tmp_path, capsys, command):
    scene = _write(tmp_path, SPHERE)
    (tmp_path / "taken").mkdir()
    assert main([command, scene, "--out", str(tmp_path / "taken")]) == 2
    assert capsys.readouterr().err == (f"{tmp_path / 'taken'}: cannot write: '{tmp_path / 'taken'}' "
                                       f"is a folder; name a file\n")
    (tmp_path / "o.restart.h5").mkdir()  # a file the run writes beside its output
    assert main([command, scene, "--out", str(tmp_path / "o.h5")]) == 2
    assert "o.restart.h5' is a folder" in capsys.readouterr().err
    assert main([command, scene, "--out", str(tmp_path / "no" / "o.h5")]) == 2
    assert "cannot write: folder" in capsys.readouterr().err


def test_a_scene_without_particles_checks_with_a_warning_and_does_not_run(tmp_path, capsys):
    scene = _write(tmp_path, SPHERE.split("[[particles]]")[0])
    assert main(["check", scene]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith(f"{scene}: particles: warning: none given")
    assert captured.out.rstrip().endswith("ok")
    assert main(["run", scene]) == 2
    assert capsys.readouterr().err == (f"{scene}: particles: the scene has no particles to run: "
                                       "give [[particles]] or [[insert]]\n")


def test_check_counts_the_frames_a_run_writes(tmp_path, capsys):
    # dt 1e-4, 250 steps: frames at 0, 100, 200 and the last step; and at most one a step
    text = SPHERE.replace("t_end = 0.1", "steps = 250\ndt = 1e-4\noutput_every = 0.01")
    assert main(["check", _write(tmp_path, text)]) == 0
    assert "(4 frames to" in capsys.readouterr().out
    assert main(["check", _write(tmp_path, text.replace("0.01", "1e-6"))]) == 0
    assert "(251 frames to" in capsys.readouterr().out


def test_check_counts_the_steps_a_run_takes(tmp_path, capsys):
    # 0.1 / 1e-5 is 10000.000000000002 in floating point: the run takes 10000 steps
    text = SPHERE.replace("t_end = 0.1", "t_end = 0.1\ndt = 1e-5\noutput_every = 0.01")
    assert main(["check", _write(tmp_path, text)]) == 0
    out = capsys.readouterr().out
    assert "steps              10000\n" in out and "(11 frames to" in out
    assert parse_scene(text).simulation.step_count(1e-5) == 10000


def test_check_tells_how_many_ranks_the_scene_takes(tmp_path, capsys):
    # a 0.1 m box along x, balls of 2 mm radius: slabs of at least 4 mm + the skin
    text = SPHERE + "[container]\nbox = [[-0.05, -0.05, 0.0], [0.05, 0.05, 0.1]]\n"
    assert main(["check", _write(tmp_path, text)]) == 0
    halo = 0.004 + 0.1 * 0.004
    assert f"ranks              at most {int(0.1 // halo)} (slabs along x at least {halo:.4g} m wide)" \
        in capsys.readouterr().out


def test_run_warns_when_dt_exceeds_the_safe_step(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(simulation, "run", lambda scene, out, restart, console, stops=None: None)
    scene = _write(tmp_path, SPHERE.replace("t_end = 0.1", "t_end = 0.1\ndt = 1e-3"))
    assert main(["run", scene]) == 0
    assert f"{scene}: simulation.dt: warning: 0.001 s exceeds the safe step" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["analyze", "render"])
def test_file_commands_on_a_missing_file_exit_2_one_line(command, tmp_path, capsys):
    missing = tmp_path / "x.h5"
    argv = [command, str(missing)] + (["-o", str(tmp_path / "x.png")] if command == "render" else [])
    assert main(argv) == 2
    assert capsys.readouterr().err == f"{missing}: file not found\n"


@pytest.mark.parametrize("command", ["run", "check", "info", "analyze", "render"])
def test_every_command_has_help(command, capsys):
    assert main([command, "--help"]) == 0
    assert f"usage: pardem {command}" in capsys.readouterr().out


def test_usage_error_is_one_line_exit_2(capsys):
    assert main(["check"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "required: SCENE.toml" in err


def test_keyboard_interrupt_exits_130(tmp_path, capsys, monkeypatch):
    def interrupted(scene, out, restart, console, stops=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(simulation, "run", interrupted)
    assert main(["run", _write(tmp_path, SPHERE)]) == 130


def test_only_the_root_rank_prints(capsys):
    Console(verbosity=2, is_root=False).info("x")
    Console(verbosity=2, is_root=False).error("x")
    assert capsys.readouterr() == ("", "")


BLOCKED_INSERTION = """
[simulation]
steps = 1
dt = 1e-6
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[shapes.boulder]
kind = "superquadric"
semi_axes = [0.0105, 0.0105, 0.0105]
blockiness = [2.0, 2.0]
[[particles]]
shape = "boulder"
position = [0.01, 0.01, 0.01]
[[insert]]
shape = "ball"
count = 1
region = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.02]]
seed = 3
"""


def test_an_insertion_its_region_cannot_take_is_one_line_exit_2(tmp_path, capsys):
    """The boulder fills the region but its corners, and no ball fits there: the scene
    asks for more than it leaves room for (bad input), not a failed run."""
    scene = _write(tmp_path, BLOCKED_INSERTION)
    assert main(["run", scene, "--out", str(tmp_path / "out.h5")]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(f"{scene}: insert[0].count: placed 0 of 1 bodies after ")
    assert captured.err.endswith("random candidates; enlarge the region or lower the count\n")
    assert len(captured.err.splitlines()) == 1
    assert not (tmp_path / "out.h5").exists()
