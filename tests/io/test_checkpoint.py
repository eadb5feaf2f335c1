"""Checkpoint and restart (pardem.io.checkpoint, Simulation.from_checkpoint, pardem run
--restart): a restart on any rank count continues the uninterrupted run bit for bit, a
killed checkpoint write leaves the previous checkpoint whole, bad files are refused."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from pardem.io.checkpoint import read_checkpoint, write_checkpoint
from pardem.io.reader import open_output
from pardem.scene import parse_scene
from pardem.simulation import Simulation

# Grains and peanuts (two elements) falling into a box: contacts, wall history and
# bodies across the x = 0.015 slab boundary of two equal slabs.
BED = """
[simulation]
dt = 1e-5
steps = 3000
output_every = 0.005
checkpoint_every = 0.01
gravity = [0.0, 0.0, -9.81]
decomposition_axis = "x"
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]
equal_volume_diameter = 0.005
[shapes.peanut]
kind = "multi-superquadric"
elements = [
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-0.7, 0.0, 0.0] },
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [0.7, 0.0, 0.0] },
]
equal_volume_diameter = 0.005
[[insert]]
shape = "grain"
count = 14
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.04]]
seed = 1
velocity = [0.0, 0.0, -1.0]
[[insert]]
shape = "peanut"
count = 12
region = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.04]]
seed = 3
velocity = [0.0, 0.0, -1.0]
[container]
box = [[0.0, 0.0, 0.0], [0.03, 0.015, 0.06]]
"""
FIRST_LEG = 1500   # steps before the checkpoint
SECOND_LEG = 1500  # steps after it
COMPARED = ("id", "position", "velocity", "quaternion", "angular_momentum")
REPO = Path(__file__).resolve().parents[2]


def _by_id(sim: Simulation) -> dict[str, np.ndarray]:
    b = sim.bodies
    n = b.n_owned
    order = np.argsort(b.id[:n])
    return {name: getattr(b, name)[:n][order] for name in COMPARED}


def _assert_same_owned_state(sim: Simulation, reference: Simulation) -> None:
    """sim's owned bodies equal the reference's bodies of the same ids, bit for bit."""
    mine, full = _by_id(sim), _by_id(reference)
    rows = np.searchsorted(full["id"], mine["id"])
    for name, values in mine.items():
        np.testing.assert_array_equal(values, full[name][rows], err_msg=name)


def _env() -> dict[str, str]:
    """A subprocess that is not part of the test's MPI job."""
    return {k: v for k, v in os.environ.items() if k not in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")}


def _pardem(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pardem", *args], capture_output=True, text=True,
                          env=_env(), cwd=REPO, timeout=240)


def test_a_restart_continues_the_run_bit_for_bit(tmp_path):
    scene = parse_scene(BED)
    reference = Simulation(scene)
    reference.step(FIRST_LEG)
    write_checkpoint(tmp_path / "bed.restart.h5", reference)
    restarted = Simulation.from_checkpoint(scene, read_checkpoint(tmp_path / "bed.restart.h5"))
    assert not (tmp_path / "bed.restart.h5.tmp").exists()
    assert restarted.step_index == FIRST_LEG and restarted.time == reference.time
    np.testing.assert_array_equal(restarted.pairs, reference.pairs)
    reference.step(SECOND_LEG)
    restarted.step(SECOND_LEG)
    assert reference.contact_count() >= 5  # several touching pairs carried through the restart
    _assert_same_owned_state(restarted, reference)
    assert restarted.contact_count() == reference.contact_count()
    assert restarted.stats.rebuilds == reference.stats.rebuilds


def test_one_checkpoint_starts_two_runs_alike(tmp_path):
    """A run restarted from a Checkpoint must not write into it: a second run from the
    same object continues exactly like the first."""
    scene = parse_scene(BED)
    reference = Simulation(scene)
    reference.step(FIRST_LEG)
    write_checkpoint(tmp_path / "bed.restart.h5", reference)
    checkpoint = read_checkpoint(tmp_path / "bed.restart.h5")
    first = Simulation.from_checkpoint(scene, checkpoint)
    first.step(SECOND_LEG)
    second = Simulation.from_checkpoint(scene, checkpoint)
    second.step(SECOND_LEG)
    _assert_same_owned_state(second, first)


@pytest.mark.mpi(min_size=2)
def test_a_two_rank_checkpoint_restarts_on_one_rank_and_on_two(mpi_tmp_path):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(BED)
    path = mpi_tmp_path / "bed.restart.h5"
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    decomposed = Simulation(scene, comm=world)
    reference.step(FIRST_LEG)
    decomposed.step(FIRST_LEG)
    # unequal slabs, which a restart on as many ranks must keep
    reference.balance()
    decomposed.balance()
    assert decomposed.domain.slab_bounds[1] != 0.015  # not the equal split of the box
    assert world.allreduce(len(decomposed.bodies) - decomposed.bodies.n_owned) > 0
    write_checkpoint(path, decomposed)
    checkpoint = read_checkpoint(path)
    assert checkpoint.ranks == world.size
    np.testing.assert_array_equal(checkpoint.slab_bounds, decomposed.domain.slab_bounds)
    on_one = Simulation.from_checkpoint(scene, checkpoint, comm=MPI.COMM_SELF)
    on_two = Simulation.from_checkpoint(scene, checkpoint, comm=world)
    np.testing.assert_array_equal(on_two.domain.slab_bounds, decomposed.domain.slab_bounds)
    for sim in (reference, decomposed, on_one, on_two):
        sim.step(SECOND_LEG)
    _assert_same_owned_state(on_one, reference)
    _assert_same_owned_state(on_two, reference)
    _assert_same_owned_state(decomposed, reference)
    assert world.allreduce(on_two.bodies.n_owned) == len(reference.bodies)
    assert on_two.contact_count() == reference.contact_count() == on_one.contact_count()


@pytest.mark.mpi(min_size=2)
def test_a_one_rank_checkpoint_restarts_on_two_ranks(mpi_tmp_path):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(BED)
    path = mpi_tmp_path / "bed.restart.h5"
    reference = Simulation(scene, comm=MPI.COMM_SELF)
    reference.step(FIRST_LEG)
    if world.rank == 0:
        write_checkpoint(path, reference)
    world.Barrier()
    checkpoint = read_checkpoint(path)
    assert checkpoint.ranks == 1
    restarted = Simulation.from_checkpoint(scene, checkpoint, comm=world)
    # the scene may change the slabs' axis too
    across_z = Simulation.from_checkpoint(
        parse_scene(BED.replace('decomposition_axis = "x"', 'decomposition_axis = "z"')),
        checkpoint, comm=world)
    assert restarted.domain.ranks == across_z.domain.ranks == world.size
    assert across_z.domain.axis == 2
    # across x the bed straddles the slab boundary (along z the equal slabs leave the
    # settled bed in the lower one, beyond the ghost reach of the upper)
    assert world.allreduce(len(restarted.bodies) - restarted.bodies.n_owned) > 0
    for sim in (reference, restarted, across_z):
        sim.step(SECOND_LEG)
    _assert_same_owned_state(restarted, reference)
    _assert_same_owned_state(across_z, reference)
    assert restarted.contact_count() == reference.contact_count() == across_z.contact_count()


def _last_frame_by_id(path: Path) -> tuple[int, dict[str, np.ndarray]]:
    with open_output(path) as output:
        step = output.frames[-1]
        frame = output.frame(step)
        order = np.argsort(frame["id"])
        return step, {name: np.asarray(frame[name])[order] for name in
                      ("id", "position", "velocity", "orientation", "angular_velocity")}


def test_a_run_killed_while_writing_a_checkpoint_restarts_from_the_previous_one(tmp_path):
    scene_file = tmp_path / "bed.toml"
    scene_file.write_text(BED)
    # SIGKILL between writing the second checkpoint (step 2000) and renaming it into place
    script = f"""
import os, signal
from pardem.io import checkpoint
from pardem.scene import load_scene
from pardem.simulation import run
publish = checkpoint._publish
written = []
def publish_then_die_on_the_second(tmp, path):
    written.append(tmp)
    if len(written) == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    publish(tmp, path)
checkpoint._publish = publish_then_die_on_the_second
run(load_scene({str(scene_file)!r}), {str(tmp_path / 'killed.h5')!r})
"""
    killed = subprocess.run([sys.executable, "-c", script], env=_env(), capture_output=True,
                            text=True, timeout=240)
    assert killed.returncode == -9, killed.stderr
    assert (tmp_path / "killed.restart.h5.tmp").exists()
    assert read_checkpoint(tmp_path / "killed.restart.h5").step == 1000
    full = _pardem("run", str(scene_file), "--out", str(tmp_path / "full.h5"))
    assert full.returncode == 0, full.stderr
    resumed = _pardem("run", str(scene_file), "--restart", str(tmp_path / "killed.restart.h5"),
                      "--out", str(tmp_path / "resumed.h5"))
    assert resumed.returncode == 0, resumed.stderr
    with open_output(tmp_path / "resumed.h5") as output:
        assert output.frames == list(range(1500, 3001, 500))  # frames after the restart only
    step, expected = _last_frame_by_id(tmp_path / "full.h5")
    resumed_step, got = _last_frame_by_id(tmp_path / "resumed.h5")
    assert resumed_step == step == 3000
    for name, values in got.items():
        np.testing.assert_array_equal(values, expected[name], err_msg=name)
    assert read_checkpoint(tmp_path / "resumed.restart.h5").step == 3000


def test_a_restarted_run_reports_the_rate_of_its_own_steps(tmp_path, monkeypatch):
    """The progress line of a run restarted at step 1500 counts from step 1500: its
    steps/s and ETA are not inflated by the steps before the checkpoint."""
    import pardem.cli.progress as progress
    import pardem.simulation as simulation
    from pardem.cli.console import Console

    scene = parse_scene(BED)
    reference = Simulation(scene)
    reference.step(FIRST_LEG)
    write_checkpoint(tmp_path / "bed.restart.h5", reference)
    started_at = []
    real_progress = progress.Progress

    def recording_progress(total, start_step=0, **options):
        started_at.append(start_step)
        return real_progress(total, start_step=start_step, **options)

    monkeypatch.setattr(progress, "Progress", recording_progress)
    simulation.run(scene, str(tmp_path / "resumed.h5"), str(tmp_path / "bed.restart.h5"),
                   Console(verbosity=0, is_root=True))
    assert started_at == [FIRST_LEG]


def test_a_restart_never_replaces_an_existing_output(tmp_path, capsys):
    """A restart writes only the frames after its checkpoint, so an --out (or the scene's
    output) that exists, e.g. the run before the checkpoint, is refused with exit 2 and
    left as it was."""
    from pardem.cli import main

    scene_file = tmp_path / "bed.toml"
    scene_file.write_text(BED.replace("steps = 3000", "steps = 20"))
    sim = Simulation(parse_scene(scene_file.read_text()))
    sim.step(10)
    write_checkpoint(tmp_path / "bed.restart.h5", sim)
    earlier = tmp_path / "bed.h5"
    earlier.write_bytes(b"the frames before the checkpoint")
    stopped = tmp_path / "stopped.h5.partial"  # the frames of a run a signal stopped
    stopped.write_bytes(b"the frames before the stop")
    for out, existing in ((earlier, earlier), (tmp_path / "bed.restart.h5",) * 2,
                          (tmp_path / "stopped.h5", stopped)):
        before = existing.read_bytes()
        assert main(["-q", "run", str(scene_file), "--restart",
                     str(tmp_path / "bed.restart.h5"), "--out", str(out)]) == 2
        assert capsys.readouterr().err == (
            f"{existing}: exists; a restart writes only the frames after the checkpoint and "
            "would replace it: name a new file with --out\n")
        assert existing.read_bytes() == before
    assert main(["-q", "run", str(scene_file), "--restart", str(tmp_path / "bed.restart.h5"),
                 "--out", str(tmp_path / "more.h5")]) == 0
    with open_output(tmp_path / "more.h5") as output:
        assert output.frames == [20]


def test_a_restart_whose_scene_gives_another_body_count_goes_on_with_a_warning(tmp_path, capsys):
    """The bodies come from the checkpoint; a scene edited to insert more (or fewer)
    does not change them, and the run says so instead of silently ignoring the edit."""
    import pardem.simulation as simulation
    from pardem.cli.console import Console

    scene = parse_scene(BED.replace("steps = 3000", "steps = 12"))
    sim = Simulation(scene)
    sim.step(10)
    write_checkpoint(tmp_path / "bed.restart.h5", sim)
    held = scene.particle_count
    edited = parse_scene(BED.replace("steps = 3000", "steps = 12").replace("count = 14", "count = 15"))
    assert edited.particle_count == held + 1
    resumed = simulation.run(edited, str(tmp_path / "more.h5"), str(tmp_path / "bed.restart.h5"),
                             Console(verbosity=1, is_root=True))
    assert resumed.step_index == 12 and resumed.bodies.n_owned == held
    assert (f"bed.restart.h5: bodies: warning: the checkpoint holds {held} bodies, the scene's "
            f"particles and inserts {held + 1}" in capsys.readouterr().err)


def test_a_restart_at_the_scenes_end_runs_nothing_and_writes_no_output(tmp_path, capsys):
    import pardem.simulation as simulation
    from pardem.cli.console import Console

    scene = parse_scene(BED.replace("steps = 3000", "steps = 10"))
    sim = Simulation(scene)
    sim.step(10)
    write_checkpoint(tmp_path / "bed.restart.h5", sim)
    resumed = simulation.run(scene, str(tmp_path / "more.h5"), str(tmp_path / "bed.restart.h5"),
                             Console(verbosity=1, is_root=True))
    assert resumed.step_index == 10
    assert not (tmp_path / "more.h5").exists() and not (tmp_path / "more.restart.h5").exists()
    captured = capsys.readouterr()
    assert ("the checkpoint is at step 10, the scene's end is step 10: nothing is left to "
            "run (raise the scene's t_end or steps to go on); no output written"
            in captured.out + captured.err)


def test_bad_restart_files_are_refused_with_one_line(tmp_path):
    scene_file = tmp_path / "bed.toml"
    scene_file.write_text(BED)
    good = tmp_path / "good.restart.h5"
    write_checkpoint(good, Simulation(parse_scene(BED)))
    corrupt = tmp_path / "corrupt.h5"
    corrupt.write_bytes(b"not HDF5 at all\n" * 64)
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as file:
        file["data"] = np.arange(3)
    other_scene = tmp_path / "other.toml"
    other_scene.write_text(BED.replace("[shapes.peanut]", "[shapes.bean]").replace(
        'shape = "peanut"', 'shape = "bean"'))
    cases = [
        (scene_file, corrupt, f"{corrupt}: not a readable HDF5 file (corrupt or truncated)"),
        (scene_file, truncated, f"{truncated}: not a readable HDF5 file (corrupt or truncated)"),
        (scene_file, foreign, f"{foreign}: format: not a pardem checkpoint (no attribute "
                              "format = 'pardem-checkpoint')"),
        (other_scene, good, f"{good}: shapes: the checkpoint's shapes ['grain', 'peanut'] are "
                            "not the scene's ['grain', 'bean']"),
    ]
    for scene, restart, line in cases:
        # -q: without the scene's time-step warning the error is all of stderr
        result = _pardem("-q", "run", str(scene), "--restart", str(restart), "--out",
                         str(tmp_path / "o.h5"))
        assert (result.returncode, result.stderr.strip()) == (2, line)
        assert not (tmp_path / "o.h5").exists()


def test_shape_volumes_match_within_roundoff_not_bit_for_bit(tmp_path):
    """A checkpoint whose stored volumes differ from the scene's in the last bits (another
    machine's lgamma, an earlier summation order) restarts; a different shape does not."""
    from pardem.errors import InputError

    scene = parse_scene(BED)
    path = tmp_path / "bed.restart.h5"
    write_checkpoint(path, Simulation(scene))
    with h5py.File(path, "r+") as file:
        volume = file.attrs["shape_volume"]
        file.attrs["shape_volume"] = np.nextafter(volume, np.inf)
    Simulation.from_checkpoint(scene, read_checkpoint(path))
    with h5py.File(path, "r+") as file:
        file.attrs["shape_volume"] = volume * (1.0 + 1e-6)
    with pytest.raises(InputError, match="the checkpoint's shapes differ from the scene's"):
        Simulation.from_checkpoint(scene, read_checkpoint(path))


def test_a_restart_refuses_shapes_of_other_geometry_and_other_densities(tmp_path):
    """The same shape names and volumes, but an element posed otherwise (semi-axes
    swapped: the volume stays) or the material's density changed: the checkpoint's bodies
    would not fit the scene's shapes or masses, so the restart is bad input naming the
    key. A changed stiffness restarts (the contact laws' parameters may change)."""
    from pardem.errors import InputError
    from pardem.scene import (TABLE1_DENSITY, TABLE1_POISSON_RATIO,
                              TABLE1_YOUNGS_MODULUS)

    path = tmp_path / "bed.restart.h5"
    write_checkpoint(path, Simulation(parse_scene(BED)))
    checkpoint = read_checkpoint(path)
    swapped = BED.replace("semi_axes = [1.0, 1.0, 1.5]", "semi_axes = [1.0, 1.5, 1.0]")
    with pytest.raises(InputError) as caught:
        Simulation.from_checkpoint(parse_scene(swapped), checkpoint)
    assert caught.value.key == "shapes.grain"
    assert "other elements than the scene's" in caught.value.message

    def material(density, youngs_modulus=TABLE1_YOUNGS_MODULUS):
        return BED + (f"[materials.default]\ndensity = {density!r}\n"
                      f"youngs_modulus = {youngs_modulus!r}\n"
                      f"poisson_ratio = {TABLE1_POISSON_RATIO!r}\n")

    with pytest.raises(InputError) as caught:
        Simulation.from_checkpoint(parse_scene(material(TABLE1_DENSITY * 1.04)), checkpoint)
    assert caught.value.key == "materials.default.density"
    Simulation.from_checkpoint(parse_scene(material(TABLE1_DENSITY, 2.0 * TABLE1_YOUNGS_MODULUS)),
                               checkpoint)


def test_a_version_1_checkpoint_restarts_without_warm_start_rates(tmp_path):
    """Checkpoints before the warm-start rates (format version 1) had 8 history float
    columns: they still restart, the rate columns zero and every warm start without a
    rate (the first step solves from the stored points, as version 1 did)."""
    scene = parse_scene(BED)
    sim = Simulation(scene)
    sim.step(FIRST_LEG)
    path = tmp_path / "bed.restart.h5"
    write_checkpoint(path, sim)
    with h5py.File(path, "r+") as file:
        file.attrs["format_version"] = np.int64(1)
        for group in ("pair_history", "wall_history"):
            floats = file[f"{group}/floats"][...]
            del file[f"{group}/floats"]
            file[f"{group}/floats"] = floats[:, :8]
            ints = file[f"{group}/ints"][...]
            ints[:, 1] = np.minimum(ints[:, 1], 1)  # version 1: 0 or 1 (a converged point)
            del file[f"{group}/ints"]
            file[f"{group}/ints"] = ints
    old = read_checkpoint(path)
    current = sim.pair_history
    np.testing.assert_array_equal(old.pair_history.keys, current.keys)
    np.testing.assert_array_equal(old.pair_history.floats[:, :8], current.floats[:, :8])
    assert np.all(old.pair_history.floats[:, 8:] == 0.0)
    assert np.any(current.floats[:, 8:] != 0.0)  # the current format keeps the rates
    restarted = Simulation.from_checkpoint(scene, old)
    restarted.step(SECOND_LEG)
    sim.step(SECOND_LEG)
    assert restarted.contact_count() == sim.contact_count()
    # the same trajectory to the Newton tolerance (warm starts differ, solutions do not)
    mine, reference = _by_id(restarted), _by_id(sim)
    np.testing.assert_allclose(mine["position"], reference["position"], rtol=0, atol=1e-9 * 0.005)


def test_a_restart_whose_walls_cut_the_checkpoints_bodies_is_bad_input(tmp_path):
    """The walls are the scene's at a restart and may move; one moved into the bodies
    beyond the blow-up limit is refused naming the wall's key, the body and the
    checkpoint (exit 2), not left to blow up at the first step. A wall moved less far
    than that restarts, bit for bit as from the same checkpoint with the walls where
    they were where no body touches the moved one."""
    from pardem.errors import InputError

    path = tmp_path / "bed.restart.h5"
    sim = Simulation(parse_scene(BED))
    write_checkpoint(path, sim)
    checkpoint = read_checkpoint(path)
    x = checkpoint.bodies["position"][:, 0]
    lo_x = float(x.min())
    # the insert regions move too: a scene keeps them inside its walls
    regions_moved = BED.replace("region = [[0.0, 0.0, 0.0]", f"region = [[{lo_x!r}, 0.0, 0.0]")
    inside = regions_moved.replace("box = [[0.0, 0.0, 0.0]", f"box = [[{lo_x!r}, 0.0, 0.0]")
    with pytest.raises(InputError) as caught:
        Simulation.from_checkpoint(parse_scene(inside), checkpoint)
    assert caught.value.key == "container.box"
    body = int(checkpoint.bodies["id"][np.argmin(x)])
    assert f"cuts body {body} of the checkpoint {path}" in caught.value.message
    # a scene's own [[walls]] are named by their index
    planes = [([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), ([0.03, 0.0, 0.0], [-1.0, 0.0, 0.0]),
              ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]), ([0.0, 0.015, 0.0], [0.0, -1.0, 0.0]),
              ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])]

    def walled(x_of_first: float, regions_from: float) -> str:
        text = BED.split("[container]")[0].replace(
            "region = [[0.0, 0.0, 0.0]", f"region = [[{regions_from!r}, 0.0, 0.0]")
        for k, (point, normal) in enumerate(planes):
            point = [x_of_first, 0.0, 0.0] if k == 0 else point
            text += f"[[walls]]\npoint = {point}\nnormal = {normal}\n"
        return text

    walls_path = tmp_path / "walls.restart.h5"
    write_checkpoint(walls_path, Simulation(parse_scene(walled(0.0, 0.0))))
    with pytest.raises(InputError) as caught:
        Simulation.from_checkpoint(parse_scene(walled(lo_x, lo_x)), read_checkpoint(walls_path))
    assert caught.value.key == "walls[0]"
    # moved up to every body's bounding sphere, the wall cuts none: the restart goes on
    reach = x - sim.table.shape_bound_radius[checkpoint.bodies["shape"]]
    clear = float(reach.min()) - 1e-6
    assert clear > 0.0  # the wall did move
    Simulation.from_checkpoint(parse_scene(BED.replace("[[0.0, 0.0, 0.0]",
                                                       f"[[{clear!r}, 0.0, 0.0]")), checkpoint)
