"""Blow-up detection: a failing run stops with a RunError naming the step, the cause and
the particles (exit 1 through the CLI), on every rank at once."""
import numpy as np
import pytest

from pardem.errors import InputError, RunError
from pardem.scene import parse_scene
from pardem.simulation import Simulation

HEAD_ON = """
[simulation]
dt = {dt}
steps = 1
gravity = [0.0, 0.0, {g}]
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [0.0, 0.0, 0.0]
velocity = [{v}, 0.0, 0.0]
[[particles]]
shape = "ball"
position = [0.0056, 0.0, 0.0]
velocity = [-{v}, 0.0, 0.0]
"""


def test_overlap_beyond_the_limit_stops_the_run_naming_both_particles():
    sim = Simulation(parse_scene(HEAD_ON.format(dt=2e-4, g=0.0, v=5.0)))
    with pytest.raises(RunError, match=r"blow-up at step \d+ .*overlap of particles 0 and 1"):
        sim.step(20)


def test_explicit_particles_that_start_overlapping_are_bad_input():
    """An overlap beyond the limit at the set-up is the scene's positions, not the time
    step: exit 2 (InputError) naming the later particle's position and what it
    overlaps, a particle or a wall; an overlap within the limit is accepted."""
    deep = HEAD_ON.format(dt=1e-6, g=0.0, v=0.0).replace("0.0056", "0.003")
    with pytest.raises(InputError) as caught:
        Simulation(parse_scene(deep))
    assert caught.value.key == "particles[1].position"
    assert caught.value.message.startswith("overlaps particle 0 by 0.80 x the smaller")
    on_floor = HEAD_ON.format(dt=1e-6, g=0.0, v=0.0).replace("0.0056", "0.02") + (
        "[container]\nbox = [[-0.01, -0.01, -0.0015], [0.03, 0.01, 0.01]]\n")
    with pytest.raises(InputError) as caught:
        Simulation(parse_scene(on_floor))
    assert caught.value.key == "particles[0].position"
    assert caught.value.message.startswith(
        "overlaps the wall through [-0.01, -0.01, -0.0015] with normal [0.0, 0.0, 1.0] by 0.40 x")
    shallow = HEAD_ON.format(dt=1e-6, g=0.0, v=0.0).replace("0.0056", "0.0045")
    Simulation(parse_scene(shallow))  # 0.2 x: pushed apart by the run, not refused


def test_non_finite_state_stops_the_run_naming_the_particle():
    sim = Simulation(parse_scene(HEAD_ON.format(dt=1e-6, g=0.0, v=0.1)))
    sim.bodies.velocity[1, 2] = np.nan
    with pytest.raises(RunError, match=r"non-finite position or velocity of particle id\(s\) \[1\]"):
        sim.check_health()


def test_a_rebuild_with_a_non_finite_centre_stops_the_run_naming_the_particle():
    """One rank: a body gone NaN does not ask for a rebuild itself, but another body can
    before the next health check; the cell list must not see it."""
    sim = Simulation(parse_scene(HEAD_ON.format(dt=1e-6, g=0.0, v=0.1)))
    sim.bodies.position[0, 1] = np.nan
    with pytest.raises(RunError, match=r"non-finite position of particle id\(s\) \[0\]"):
        sim._rebuild()


def test_energy_gained_without_input_stops_the_run():
    sim = Simulation(parse_scene(HEAD_ON.format(dt=1e-6, g=-9.81, v=0.1)))
    sim.check_health()  # reference energy
    sim.bodies.velocity[0, 0] *= 2.0  # energy appears from nowhere
    with pytest.raises(RunError, match="mechanical energy rose by"):
        sim.check_health()


def test_a_healthy_impact_passes_the_checks():
    sim = Simulation(parse_scene(HEAD_ON.format(dt=1e-6, g=0.0, v=0.1)))
    sim.step(2000)  # through the impact, checked every 100 steps
    assert sim.stats.total_solver_failures == 0


@pytest.mark.mpi(min_size=2)
def test_blow_up_on_one_rank_stops_every_rank():
    from mpi4py import MPI

    text = HEAD_ON.format(dt=2e-4, g=0.0, v=5.0).replace(
        "steps = 1", 'steps = 1\ndecomposition_axis = "x"')
    text += "\n[container]\nbox = [[-0.05, -0.01, -0.01], [0.06, 0.01, 0.01]]\n"
    sim = Simulation(parse_scene(text), comm=MPI.COMM_WORLD)
    with pytest.raises(RunError, match="overlap of particles 0 and 1"):
        sim.step(40)


@pytest.mark.mpi(min_size=2)
def test_a_starting_overlap_is_refused_on_every_rank():
    from mpi4py import MPI

    text = HEAD_ON.format(dt=1e-6, g=0.0, v=0.0).replace("0.0056", "0.003").replace(
        "steps = 1", 'steps = 1\ndecomposition_axis = "x"')
    text += "\n[container]\nbox = [[-0.05, -0.01, -0.01], [0.06, 0.01, 0.01]]\n"
    with pytest.raises(InputError, match="overlaps particle 0 by 0.80 x"):
        Simulation(parse_scene(text), comm=MPI.COMM_WORLD)


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("phases", [False, True])
def test_blow_up_in_the_last_step_of_a_call_stops_every_rank(phases):
    """The ranks agree on a step's overlap in the next step's ghost refresh; a blow-up in
    the last step of a step() call is agreed on at the end of the call."""
    from mpi4py import MPI

    text = HEAD_ON.format(dt=2e-4, g=0.0, v=5.0).replace(
        "steps = 1", 'steps = 1\ndecomposition_axis = "x"')
    text += "\n[container]\nbox = [[-0.05, -0.01, -0.01], [0.06, 0.01, 0.01]]\n"
    serial = Simulation(parse_scene(text), comm=MPI.COMM_SELF)
    with pytest.raises(RunError) as stopped:
        serial.step(40)
    last = serial.step_index  # the step whose overlap went beyond the limit
    assert f"blow-up at step {last} " in str(stopped.value)
    sim = Simulation(parse_scene(text), comm=MPI.COMM_WORLD)
    sim.phase_timings = phases
    sim.step(last - 1)
    with pytest.raises(RunError, match=f"blow-up at step {last} .*overlap of particles 0 and 1"):
        sim.step(1)


def _speed_in(message: str) -> float:
    return float(message.split("head-on impact at ")[1].split(" m/s")[0])


def test_the_message_tells_a_too_soft_material_from_a_too_large_step():
    """The speed the message names is where Hertz's undamped impact of these two balls
    (Table 1: E* = E / (2 (1 - nu^2)), R* = R / 2, m* = m / 2) reaches 0.3 R, from
    delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5): about 19.5 m/s. Met at 30 m/s with
    a fine step, the balls overlap that deep whatever the step (the speed named is
    below theirs); met at 10 m/s with a coarse step, it is the step (above theirs)."""
    radius, youngs, poisson, density = 0.0025, 1e8, 0.25, 2500.0
    m_star = density * 4.0 / 3.0 * np.pi * radius**3 / 2.0
    e_star = youngs / (2.0 * (1.0 - poisson**2))
    expected = np.sqrt(16.0 * e_star * np.sqrt(radius / 2.0) * (0.3 * radius) ** 2.5 / (15.0 * m_star))
    assert expected == pytest.approx(19.46, abs=0.01)
    for v, dt, faster in ((15.0, 1e-7, True), (5.0, 2e-4, False)):
        sim = Simulation(parse_scene(HEAD_ON.format(dt=dt, g=0.0, v=v)))
        with pytest.raises(RunError) as stopped:
            sim.step(20000)
        speed = _speed_in(str(stopped.value))
        assert speed == pytest.approx(expected, abs=0.05)  # printed to 3 digits
        assert (2.0 * v > speed) == faster


OBLIQUE = """
[simulation]
dt = 5e-7
steps = 1
gravity = [0.0, 0.0, 0.0]
[[interactions]]
materials = ["default", "default"]
restitution = 1.0
friction = 0.3
damping_tangential = 0.0
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[particles]]
shape = "ball"
position = [0.0, 0.0, 0.002501]
velocity = [0.4472, 0.0, -0.8944]
[[walls]]
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
"""


def test_a_tangential_spring_releasing_its_energy_is_not_energy_gained():
    """An elastic oblique impact (tan(theta) = 0.5, sticking then slipping) that starts
    at the set-up: the tangential spring stores energy and gives it back. The energy
    check's reference is the set-up's energy, when no spring holds any (taken at the
    first check, step 100, mid-impact, the release read as a 7 % gain and stopped the run)."""
    sim = Simulation(parse_scene(OBLIQUE))
    start = sim._reference_energy
    assert start == pytest.approx(0.5 * sim.bodies.mass[0] * (0.4472**2 + 0.8944**2), rel=1e-12)
    while not (sim.bodies.position[0, 2] > 0.002502 and sim.bodies.velocity[0, 2] > 0.0):
        sim.step(100)  # a health check every call
    kinetic = sim.bodies.kinetic_energy()
    assert kinetic < start  # friction took some; nothing was gained
    assert kinetic > 0.9 * start
