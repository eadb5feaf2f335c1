"""The fused contact sweep's separation budget (forces.sweep): an exact skip."""
import numpy as np
import pytest

from pardem.scene import parse_scene
from pardem.shapes.kernels import shape_function
from pardem.shapes.quaternion import quaternion_to_matrix
from pardem.simulation import Simulation


SETTLING = """
[simulation]
dt = 1e-5
steps = 1
gravity = [0.0, 0.0, -9.81]
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]
equal_volume_diameter = 0.005
[[insert]]
shape = "grain"
count = 60
region = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.04]]
seed = 3
[container]
box = [[0.0, 0.0, 0.0], [0.02, 0.02, 0.05]]
"""


def test_skipping_separated_pairs_does_not_change_the_trajectory():
    runs = []
    for budget in (True, False):
        sim = Simulation(parse_scene(SETTLING))
        sim.separation_budget = budget
        sim.step(4000)
        runs.append((sim.bodies.position.copy(), sim.stats.contacts, sim.stats.wall_contacts))
    (with_skip, contacts, walls), (without, contacts_ref, walls_ref) = runs
    assert contacts_ref > 10 and walls_ref >= 5  # the bed is in contact, not free fall
    assert (contacts, walls) == (contacts_ref, walls_ref)
    # only the warm starts of skipped pairs differ, by round-off; later the bed's chaos
    # amplifies such differences (1e-17 m at 2,500 steps, 3e-15 m at 4,000, 5e-10 m at
    # 5,700), as it would any round-off, so compare before that
    assert np.max(np.abs(with_skip - without)) < 1e-9 * 0.005


def test_skipping_the_box_test_for_touching_pairs_gives_the_same_forces():
    """The box test only screens pairs that are apart: running every pair through it
    (as if none had touched last step) must give the same forces."""
    sim = Simulation(parse_scene(SETTLING))
    sim.step(4000)
    assert sim.stats.contacts > 10
    from pardem.contact.history import TOUCHING
    floats = sim.pair_history.floats.copy()
    ints = sim.pair_history.ints.copy()
    wall_floats = sim.wall_history.floats.copy()  # the wall springs advance too
    sim._compute_forces()
    skipped = (sim.bodies.force.copy(), sim.bodies.torque.copy(), sim.stats.contacts)
    sim.pair_history.floats[:] = floats
    sim.pair_history.ints[:] = ints
    sim.wall_history.floats[:] = wall_floats
    touching = sim.pair_history.ints[:, TOUCHING] == 1
    assert touching.sum() > 10
    sim.pair_history.ints[:, TOUCHING] = 0
    sim._compute_forces()
    assert sim.stats.contacts == skipped[2]
    np.testing.assert_allclose(sim.bodies.force, skipped[0], rtol=0, atol=1e-12 * np.abs(skipped[0]).max())
    np.testing.assert_allclose(sim.bodies.torque, skipped[1], rtol=0, atol=1e-12 * np.abs(skipped[1]).max())


CLUMPS = SETTLING.replace('''[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]''', '''[shapes.grain]
kind = "multi-superquadric"
elements = [
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-0.7, 0.0, 0.0] },
  { semi_axes = [0.8, 0.8, 0.8], blockiness = [2.0, 2.0], offset = [0.7, 0.0, 0.0] },
]''').replace("count = 60", "count = 30")


def test_a_sphere_scene_takes_the_closed_form_kernels_with_the_general_kernels_results(monkeypatch):
    """Two-sphere clumps: every element a sphere, none at its body's centre. The scene
    runs advance_spheres and place_sphere_candidates (no Newton solver compiled); they
    insert the same bodies and give the same forces, bit for bit, as the general kernels,
    which reach the same closed form through the solver's sphere branch."""
    import pardem.insertion
    from pardem.contact.history import TANGENTIAL
    from pardem.stepping import advance_general, advance_spheres, select_advance

    sim = Simulation(parse_scene(CLUMPS))
    assert select_advance(sim.elements.elem_params) is advance_spheres
    assert select_advance(Simulation(parse_scene(SETTLING)).elements.elem_params) is advance_general
    assert not sim.elements.elem_centred_sphere.any()
    with monkeypatch.context() as patch:
        patch.setattr(pardem.insertion, "all_spheres", lambda params: False)
        general = Simulation(parse_scene(CLUMPS))
    np.testing.assert_array_equal(general.bodies.position, sim.bodies.position)
    np.testing.assert_array_equal(general.bodies.quaternion, sim.bodies.quaternion)
    general._advance = advance_general
    for _ in range(12):
        sim.step(1000)
        general.step(1000)
        np.testing.assert_array_equal(sim.bodies.position, general.bodies.position)
    assert sim.stats.contacts > 8 and sim.stats.contacts == general.stats.contacts
    np.testing.assert_array_equal(sim.bodies.force, general.bodies.force)
    np.testing.assert_array_equal(sim.pair_history.floats[:, TANGENTIAL],
                                  general.pair_history.floats[:, TANGENTIAL])


def _settled(steps=4000):
    sim = Simulation(parse_scene(SETTLING))
    sim.step(steps)
    return sim


def test_an_extrapolated_warm_start_converges_to_the_same_contacts():
    """From one state and history, a force evaluation whose warm starts are moved on by
    their last step's change gives the forces of one that starts at the stored points
    (converged there), to the Newton tolerance."""
    from pardem.contact.history import WARM_VALID, WARM_WITH_RATE
    sim = _settled()
    floats = sim.pair_history.floats.copy()
    ints = sim.pair_history.ints.copy()
    wall_floats = sim.wall_history.floats.copy()
    with_rate = ints[:, WARM_VALID] == WARM_WITH_RATE
    assert with_rate.sum() > 10 and np.any(floats[with_rate, 8:11] != 0.0)
    results = []
    for extrapolate in (False, True):
        sim.pair_history.floats[:] = floats
        sim.pair_history.ints[:] = ints
        sim.wall_history.floats[:] = wall_floats
        sim.extrapolate_warm_start = extrapolate
        sim._compute_forces()
        results.append((sim.bodies.force.copy(), sim.bodies.torque.copy(), sim.stats.contacts,
                        sim.stats.iterations))
    (force, torque, contacts, iterations), (force_x, torque_x, contacts_x, iterations_x) = results
    # the stored points are converged (but for a few predicted exits), the moved ones not
    assert iterations < iterations_x
    assert contacts_x == contacts > 10
    # both converged to the default tolerance (1e-10, scaled residual): here the forces
    # agree to ~1e-10 of the largest; the bound leaves a factor 1000
    np.testing.assert_allclose(force_x, force, rtol=0, atol=1e-7 * np.abs(force).max())
    np.testing.assert_allclose(torque_x, torque, rtol=0, atol=1e-7 * np.abs(torque).max())


def test_the_warm_start_rate_is_the_last_steps_change_and_saves_iterations():
    """After a step, a pair marked WARM_WITH_RATE holds midway(now) - midway(before) and
    the same for lambda, and its previous row was that step's start (WARM_FRESH or
    WARM_WITH_RATE); pairs not solved lose the mark. In a bed in motion the extrapolated
    starts take fewer Newton iterations than the stored points."""
    from pardem.contact.history import LAMBDA, WARM_FRESH, WARM_POINT, WARM_VALID, WARM_WITH_RATE
    sim = _settled(2500)
    checked = 0
    for _ in range(30):
        before_floats = sim.pair_history.floats.copy()
        before_ints = sim.pair_history.ints.copy()
        rebuilds = sim.stats.rebuilds
        sim.step(1)
        if sim.stats.rebuilds != rebuilds:
            continue  # rows moved to new indices
        valid = sim.pair_history.ints[:, WARM_VALID]
        rated = valid == WARM_WITH_RATE
        assert np.all(before_ints[rated, WARM_VALID] >= WARM_FRESH)
        now = sim.pair_history.floats
        np.testing.assert_array_equal(now[rated, 8:11], now[rated, 3:6] - before_floats[rated, 3:6])
        np.testing.assert_array_equal(now[rated, 11], now[rated, LAMBDA] - before_floats[rated, LAMBDA])
        checked += rated.sum()
    assert checked > 100
    # a pair skipped on its separation budget keeps its point but not the mark
    from pardem.contact.history import GAP
    rows = np.flatnonzero(sim.pair_history.ints[:, WARM_VALID] == WARM_WITH_RATE)[:5]
    sim.pair_history.floats[rows, GAP] = 1.0  # a metre of budget: certainly skipped
    sim._compute_forces()
    assert np.all(sim.pair_history.ints[rows, WARM_VALID] == WARM_POINT)
    iterations = {}
    for extrapolate in (False, True):
        run = _settled(2500)
        run.extrapolate_warm_start = extrapolate
        total = 0
        for _ in range(200):
            run.step(1)
            total += run.stats.iterations
        iterations[extrapolate] = total
    assert iterations[True] < 0.8 * iterations[False]


@pytest.mark.parametrize("blockiness", [4.0, 2.0])
def test_batched_warm_solves_leave_the_run_unchanged_bit_for_bit(blockiness):
    """The warm solves finished in SIMD batches (contact.warm_batch) are the scalar
    solves' results, and the batches keep the laws' order: a settling bed with and
    without them is the same run, bodies and contact histories, bit for bit, and the
    batches take part (in a settled bed they take most solves: benchmarks/README.md)."""
    scene = SETTLING.replace("blockiness = [4.0, 4.0]",
                             f"blockiness = [{blockiness}, {blockiness}]")
    if blockiness == 2.0:  # spheroids pack worse at insertion
        scene = scene.replace("count = 60", "count = 50")
    runs = []
    for batched in (True, False):
        sim = Simulation(parse_scene(scene))
        sim.batch_warm_solves = batched
        batched_solves = solves = 0
        for _ in range(40):
            sim.step(100)
            batched_solves += sim.stats.batched_solves
            solves += sim.stats.solves
        runs.append((sim, batched_solves, solves))
    (on, on_batched, on_solves), (off, off_batched, off_solves) = runs
    assert off_batched == 0 and on_solves == off_solves
    assert on.stats.contacts > 5  # a bed in contact, not a free fall
    assert on_batched >= 20
    for name in ("position", "velocity", "quaternion", "angular_momentum"):
        np.testing.assert_array_equal(getattr(on.bodies, name), getattr(off.bodies, name))
    np.testing.assert_array_equal(on.pair_history.floats, off.pair_history.floats)
    np.testing.assert_array_equal(on.pair_history.ints, off.pair_history.ints)
