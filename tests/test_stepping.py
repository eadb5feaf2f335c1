"""The fused step kernels (pardem.stepping): the same trajectory however the steps are
grouped into kernel calls, rebuilds inside a call included."""
import numpy as np
import pytest

from pardem.scene import parse_scene
from pardem.simulation import Simulation

BED = """
[simulation]
dt = 2e-5
steps = 1
gravity = [0.0, 0.0, -9.81]
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [{n}, {n}]
equal_volume_diameter = 0.005
[[insert]]
shape = "grain"
count = 40
region = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.04]]
seed = 5
[container]
box = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.05]]
"""


def _state(sim):
    b = sim.bodies
    return np.concatenate([b.position.ravel(), b.quaternion.ravel(), b.velocity.ravel(),
                           b.angular_momentum.ravel(), b.force.ravel(), b.torque.ravel(),
                           sim.pair_history.floats.ravel()])


@pytest.mark.parametrize("blockiness", [2.0, 4.0])  # the sphere and the general kernel
def test_fused_steps_follow_the_per_phase_steps_bit_for_bit(blockiness):
    scene = parse_scene(BED.format(n=blockiness))
    fused = Simulation(scene)
    phases = Simulation(scene)
    phases.phase_timings = True
    for count in (1, 7, 250, 1000, 1742):  # chunks across health checks and rebuilds
        fused.step(count)
        phases.step(count)
    assert fused.step_index == phases.step_index == 3000
    assert fused.stats.rebuilds == phases.stats.rebuilds > 10  # rebuilds inside calls
    assert fused.stats.contacts == phases.stats.contacts > 0
    assert fused.stats.total_solver_failures == phases.stats.total_solver_failures
    np.testing.assert_array_equal(_state(fused), _state(phases))
    assert fused.time == phases.time == pytest.approx(3000 * 2e-5)


def test_one_call_and_many_calls_give_the_same_run():
    scene = parse_scene(BED.format(n=2.0))
    whole = Simulation(scene)
    whole.step(2000)
    pieces = Simulation(scene)
    for _ in range(2000):
        pieces.step(1)
    np.testing.assert_array_equal(_state(whole), _state(pieces))


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("native", [True, False])
@pytest.mark.parametrize("blockiness", [2.0, 4.0])
def test_fused_steps_on_ranks_follow_the_per_phase_steps_bit_for_bit(blockiness, native):
    """K ranks: the kernel makes the step's one Alltoallv itself and runs on to the next
    rebuild (native, parallel.native), or one kernel call and one Alltoallv a step (the
    refresh header carries the rebuild wish and the deepest overlap), against separate
    calls and a separate refresh per phase."""
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    scene = parse_scene(BED.format(n=blockiness).replace(
        "steps = 1", 'steps = 1\ndecomposition_axis = "z"'))
    fused = Simulation(scene, comm=world)
    fused.native_exchange = native
    phases = Simulation(scene, comm=world)
    phases.phase_timings = True
    assert fused.domain.parallel
    assert fused.domain.native is not None  # Debian's Open MPI allows it
    assert (fused.domain.kernel_args[10][0] != 0) is native  # and the kernels get it
    ghosts = []
    for count in (1, 7, 250, 1000, 742):
        fused.step(count)
        phases.step(count)
        ghosts.append(world.allreduce(len(fused.bodies) - fused.bodies.n_owned))
    assert fused.step_index == phases.step_index == 2000
    assert min(ghosts) > 0
    assert fused.stats.rebuilds == phases.stats.rebuilds > 10
    # rebuilds that kept the ghosts (parallel.domain.redistribute) and ones that did not
    assert fused.domain.unchanged_rebuilds == phases.domain.unchanged_rebuilds
    assert 0 < fused.domain.unchanged_rebuilds < fused.stats.rebuilds
    assert world.allreduce(fused.stats.contacts) == world.allreduce(phases.stats.contacts) > 0
    assert fused.domain.bytes_exchanged == phases.domain.bytes_exchanged > 0
    assert bool(fused.domain.exchange_counters[1] > 0) is native
    np.testing.assert_array_equal(_state(fused), _state(phases))


# 40 spheres: the bed's grains made round
SPHERES = BED.format(n=2.0).replace("semi_axes = [1.0, 1.0, 1.5]", "semi_axes = [1.0, 1.0, 1.0]")


def test_a_scene_of_spheres_compiles_no_newton_solver(tmp_path):
    """With an empty Numba cache, building and stepping a scene of spheres caches its own
    kernels and nothing of the Newton solver, the surface-point iteration or the general
    pair sweep: it never compiles them (stepping.select_advance; benchmarks/README.md,
    "Start-up"). Each kernel it does compile, it compiles once."""
    import os
    import subprocess
    import sys

    from pardem.jit import cached_signatures

    scene = tmp_path / "spheres.toml"
    scene.write_text(SPHERES)
    cache = tmp_path / "numba"
    subprocess.run([sys.executable, "-m", "pardem", "-q", "check", "--compile", str(scene)],
                   env=dict(os.environ, NUMBA_CACHE_DIR=str(cache)), check=True,
                   capture_output=True, timeout=600)
    cached = {path.name for path in cache.rglob("*.nbi")}
    assert any("advance_spheres" in name for name in cached)
    assert any("place_sphere_candidates" in name for name in cached)
    for never in ("newton", "solve_element_pair", "surface_distance", "contact_from_midway",
                  "advance_general", "sweep._pair_sweep-"):
        assert not [name for name in cached if never in name], never
    # every kernel compiled once: no constant argument typed as a literal of its own
    # (the queue flushes, the rotor's turns and a read-only quaternion each compiled 2 - 4
    # times before)
    twice = {name: sigs for name, sigs in cached_signatures(cache).items() if len(sigs) > 1}
    assert not twice


def test_a_scene_of_plain_grains_compiles_no_general_solver(tmp_path):
    """With an empty Numba cache, a scene whose elements are all plain (r+ = r-, n1 = n2:
    the seed's grains) compiles the plain scalar solver only: not the general Newton
    iteration nor the general shape kernels (contact.narrow.PLAIN_ONLY, pruned at compile
    time), nor the asymmetric rotor, and each kernel once."""
    import os
    import subprocess
    import sys

    from pardem.jit import cached_signatures

    scene = tmp_path / "grains.toml"
    scene.write_text(BED.format(n=4.0))
    cache = tmp_path / "numba"
    subprocess.run([sys.executable, "-m", "pardem", "-q", "check", "--compile", str(scene)],
                   env=dict(os.environ, NUMBA_CACHE_DIR=str(cache)), check=True,
                   capture_output=True, timeout=600)
    cached = {path.name for path in cache.rglob("*.nbi")}
    for needed in ("advance_general", "place_candidates", "plain_midway_newton",
                   "surface_distance"):
        assert [name for name in cached if needed in name], needed
    # the grains are symmetric tops (a = b): no NO_SQUISH rotor either (integrator.TOPS_ONLY)
    for never in ("narrow.midway_point_newton", "shape_function_grad", "_nested_",
                  "rotate_free", "_turn_about_principal_axis"):
        assert not [name for name in cached if never in name], never
    twice = {name: sigs for name, sigs in cached_signatures(cache).items() if len(sigs) > 1}
    assert not twice
