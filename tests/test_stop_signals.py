"""A run stopped by a signal writes its checkpoint and exits 128 + the signal's number;
its restart goes on as the whole run would, bit for bit (pardem.stop_signals)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pardem.errors import RunStopped
from pardem.io.checkpoint import read_checkpoint
from pardem.io.paths import checkpoint_path_for
from pardem.io.reader import open_output
from pardem.scene import parse_scene
from pardem.simulation import run
from pardem.stop_signals import STOP_POLL_SECONDS, STOP_POLL_STEPS, StopRequests

REPO = Path(__file__).resolve().parents[1]

# Spheres poured into a box: 1,700 steps, frames every 200, checkpoints every 1,000.
POUR = """
[simulation]
dt = 1e-5
steps = {steps}
output_every = 0.002
checkpoint_every = 0.01
gravity = [0.0, 0.0, -9.81]
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[insert]]
shape = "ball"
count = 40
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.04]]
seed = 4
velocity = [0.0, 0.0, -1.0]
[container]
box = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.06]]
"""


class SignalledAt(StopRequests):
    """Stop requests as if `number` arrived on the given ranks just before the run
    loop's look at the signals number `call` (1, 2, ...: one after every stretch, which
    ends at a frame, a checkpoint or a poll step)."""

    def __init__(self, number: int, call: int, ranks: tuple[int, ...] = (0,)):
        super().__init__()
        self.number, self.call, self.ranks = number, call, ranks
        self.calls = 0

    def agreed(self, domain, seconds_per_step: float = 0.0) -> int:
        self.calls += 1
        if self.calls >= self.call and domain.rank in self.ranks:
            self.received = self.number
        return super().agreed(domain, 0.0)  # polls every STOP_POLL_STEPS, however slow


def _last_frame(path) -> dict[str, np.ndarray]:
    with open_output(path) as output:
        return output.frame(output.frames[-1])


def test_stop_requests_keep_the_first_signal_and_give_the_handlers_back():
    before = {number: signal.getsignal(number) for number in (signal.SIGTERM, signal.SIGUSR1)}
    with StopRequests() as stops:
        os.kill(os.getpid(), signal.SIGUSR2)
        os.kill(os.getpid(), signal.SIGUSR1)
        assert stops.received == signal.SIGUSR2
    assert {number: signal.getsignal(number) for number in before} == before


def test_a_slow_run_looks_at_the_signals_every_few_seconds():
    from pardem.parallel.domain import Domain

    serial = Domain(None, 0, 0.0, 1.0, 0.1, "scene.toml", 0.1)
    stops = StopRequests()
    assert stops.poll_steps == STOP_POLL_STEPS
    stops.agreed(serial, 1e-4)  # 500 steps: 0.05 s
    assert stops.poll_steps == STOP_POLL_STEPS
    stops.agreed(serial, 0.5)   # a large bed: a look every STOP_POLL_SECONDS
    assert stops.poll_steps == int(STOP_POLL_SECONDS / 0.5)
    stops.agreed(serial, 60.0)  # slower than that: every step
    assert stops.poll_steps == 1


def test_a_stopped_run_checkpoints_and_its_restart_ends_as_the_whole_run(tmp_path):
    scene = parse_scene(POUR.format(steps=1700), str(tmp_path / "pour.toml"))
    run(scene, str(tmp_path / "whole.h5"))
    out = tmp_path / "stopped.h5"
    # the stretches end at the frames (every 200 steps) and the polls (every 500): the
    # fourth look is after step 600, between the scene's own checkpoints (every 1,000)
    assert STOP_POLL_STEPS == 500
    with pytest.raises(RunStopped) as stopped:
        run(scene, str(out), stops=SignalledAt(signal.SIGUSR1, call=4))
    assert stopped.value.exit_code == 128 + signal.SIGUSR1
    assert "stopped by SIGUSR1 at step 600" in stopped.value.message
    # the frames so far stay under the name of an incomplete file
    assert not out.exists() and Path(str(out) + ".partial").exists()
    checkpoint = checkpoint_path_for(out)
    assert read_checkpoint(checkpoint).step == 600
    run(scene, str(tmp_path / "rest.h5"), restart=str(checkpoint))
    whole, rest = _last_frame(tmp_path / "whole.h5"), _last_frame(tmp_path / "rest.h5")
    for name, values in whole.items():
        np.testing.assert_array_equal(rest[name], values, err_msg=name)
    # step 600 is a frame's: the stopped run wrote it, the restart the ones after it, so
    # the two files hold every frame of the whole run once
    import h5py

    frames = {}
    for path in (Path(str(out) + ".partial"), tmp_path / "rest.h5", tmp_path / "whole.h5"):
        with h5py.File(path, "r") as file:
            frames[path.name] = sorted(file["frames"])
    assert frames["stopped.h5.partial"][-1] == "000000600"
    assert frames["stopped.h5.partial"] + frames["rest.h5"] == frames["whole.h5"]


def test_without_stop_requests_a_run_stops_only_at_its_frames(tmp_path):
    """The looks at the signals add no frames or checkpoints: the same file as a run that
    polls."""
    scene = parse_scene(POUR.format(steps=1700), str(tmp_path / "pour.toml"))
    run(scene, str(tmp_path / "plain.h5"))
    run(scene, str(tmp_path / "polled.h5"), stops=StopRequests())
    with open_output(tmp_path / "plain.h5") as plain, open_output(tmp_path / "polled.h5") as polled:
        assert plain.frames == polled.frames
        assert len(plain.frames) == 10  # steps 0, 200, ..., 1600 and the last, 1700
        np.testing.assert_array_equal(plain.frame(plain.frames[-1])["position"],
                                      polled.frame(polled.frames[-1])["position"])


@pytest.mark.mpi(min_size=2)
def test_one_rank_signalled_stops_every_rank_after_the_same_step(mpi_tmp_path):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(POUR.format(steps=1700), str(mpi_tmp_path / "pour.toml"))
    out = mpi_tmp_path / "two.h5"
    with pytest.raises(RunStopped) as stopped:
        run(scene, str(out), stops=SignalledAt(signal.SIGTERM, call=1, ranks=(1,)))
    assert stopped.value.exit_code == 128 + signal.SIGTERM
    assert world.allgather(stopped.value.message) == [stopped.value.message] * world.size
    assert "at step 200" in stopped.value.message  # the first stretch's end
    world.Barrier()
    assert read_checkpoint(checkpoint_path_for(out)).step == 200


def test_sigterm_to_pardem_run_writes_a_checkpoint_and_exits_143(tmp_path):
    """A real signal, sent once the run writes its frames: one line, exit 128 + 15."""
    scene = tmp_path / "long.toml"
    scene.write_text(POUR.format(steps=10_000_000))
    out = tmp_path / "long.h5"
    env = {**os.environ, "PARDEM_COMPILE_AHEAD": "0"}
    process = subprocess.Popen([sys.executable, "-m", "pardem", "-q", "run", str(scene),
                                "--out", str(out)], cwd=tmp_path, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240.0  # a cold cache compiles first
        while not Path(str(out) + ".partial").exists():
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "the run wrote no frame"
            time.sleep(0.1)
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + signal.SIGTERM
    stops = [line for line in stderr.splitlines() if "stopped by SIGTERM" in line]
    assert len(stops) == 1 and "Traceback" not in stderr, stderr
    step = read_checkpoint(checkpoint_path_for(out)).step
    assert step > 0 and f"at step {step} " in stops[0]
    assert not out.exists() and Path(str(out) + ".partial").exists()


def test_a_signal_during_the_set_up_stops_the_run_at_its_first_look(tmp_path):
    """SIGUSR1 while the scene is still being read (before any compile or insertion; here
    sent by the process to itself from inside load_scene): recorded, not fatal, and the
    run stops at its first look at the signals with a checkpoint, exit 128 + 10."""
    scene = tmp_path / "long.toml"
    scene.write_text(POUR.format(steps=10_000_000))
    out = tmp_path / "long.h5"
    code = (
        "import os, signal, sys\n"
        "import pardem.cli.run as run\n"
        "load = run.load_scene\n"
        "def signalled(path):\n"
        "    os.kill(os.getpid(), signal.SIGUSR1)\n"
        "    return load(path)\n"
        "run.load_scene = signalled\n"
        "from pardem.cli import main\n"
        f"sys.exit(main(['-q', 'run', {str(scene)!r}, '--out', {str(out)!r}]))\n")
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=240)
    assert result.returncode == 128 + signal.SIGUSR1, result.stderr
    assert "stopped by SIGUSR1" in result.stderr and "Traceback" not in result.stderr
    assert read_checkpoint(checkpoint_path_for(out)).step <= STOP_POLL_STEPS
