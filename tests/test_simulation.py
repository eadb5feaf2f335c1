"""The run loop (pardem.simulation.run): stopping early once a bed is at rest."""
from __future__ import annotations

import numpy as np

from pardem.analysis.bed import relative_kinetic_history
from pardem.io.checkpoint import read_checkpoint
from pardem.io.paths import checkpoint_path_for
from pardem.scene import parse_scene
from pardem.simulation import run

# Four spheres dropped into a box: they bounce (e = 0.42), roll and settle.
DROP = """
[simulation]
dt = 2e-5
t_end = 1.0
output_every = 0.005
checkpoint_every = 0.5
stop_at_rest = {threshold:g}
rest_hold = 0.02
[[interactions]]
materials = ["default", "default"]
rolling_friction = 0.05
[shapes.ball]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.0]
blockiness = [2.0, 2.0]
equal_volume_diameter = 0.005
[[insert]]
shape = "ball"
count = 4
region = [[0.0, 0.0, 0.003], [0.02, 0.02, 0.02]]
seed = 5
[container]
box = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.03]]
"""


def test_a_run_stops_at_the_first_frame_that_completes_the_rest_criterion(tmp_path):
    threshold, hold = 1e-6, 0.02
    scene = parse_scene(DROP.format(threshold=threshold), str(tmp_path / "drop.toml"))
    out = tmp_path / "drop.h5"
    sim = run(scene, str(out))
    times, relative = relative_kinetic_history(out)  # from the output alone
    assert times[-1] < 0.9 * scene.simulation.t_end  # it did stop early
    assert sim.time == times[-1]
    below = relative < threshold
    # the stop is the first frame that ends a streak of below-threshold frames of `hold`
    first = next(k for k in range(len(times)) if _streak_start(times, below, k) is not None
                 and times[k] - _streak_start(times, below, k) >= hold - 1e-9)
    assert first == len(times) - 1, (times[first], times[-1])
    assert relative[:first].max() > threshold  # it was moving before
    # the checkpoint is the state at the stop, so the run can be continued from it
    assert read_checkpoint(checkpoint_path_for(str(out))).step == sim.step_index


def _streak_start(times: np.ndarray, below: np.ndarray, k: int) -> float | None:
    """Time of the first frame of the run of below-threshold frames ending at frame k."""
    if not below[k]:
        return None
    start = k
    while start > 0 and below[start - 1]:
        start -= 1
    return float(times[start])


def test_without_stop_at_rest_a_run_goes_to_t_end(tmp_path):
    text = DROP.format(threshold=0.0).replace("t_end = 1.0", "t_end = 0.05")
    scene = parse_scene(text, str(tmp_path / "drop.toml"))
    sim = run(scene, str(tmp_path / "drop.h5"))
    assert sim.step_index == int(round(0.05 / 2e-5))
