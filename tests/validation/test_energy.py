"""Issue 4, item 6: a closed elastic system keeps its mechanical energy (kinetic +
elastic; no gravity) within 1e-3 over ~200 collisions at dt = t_c/50 and never gains
more than that. The 10^4-collision version is runs/validation/energy_box.py."""
import numpy as np
import pytest

from energy_box import box_gas, run_gas


@pytest.mark.parametrize("rigid_walls", [True, False])
def test_elastic_gas_conserves_energy(rigid_walls):
    sim = box_gas(rigid_walls=rigid_walls)
    spin0 = sim.bodies.angular_momentum.copy()
    count, steps, worst, gain = run_gas(sim, 200)
    assert count >= 200
    assert worst < 1e-3 and gain < 1e-3
    assert sim.stats.total_solver_failures == 0
    # frictionless spheres: contact forces pass through the centres, spins never change
    assert np.abs(sim.bodies.angular_momentum - spin0).max() <= 1e-12 * np.abs(spin0).max()


def test_energy_error_shrinks_with_dt():
    """Velocity Verlet: the energy excursion during contacts is O(dt^2)."""
    coarse = run_gas(box_gas(steps_per_contact=25), 60)[2]
    fine = run_gas(box_gas(steps_per_contact=50), 60)[2]
    assert fine < 0.5 * coarse


NON_SPHERICAL = """
[simulation]
dt = "auto"
steps = 1
gravity = [0.0, 0.0, 0.0]
[[interactions]]
materials = ["default", "default"]
restitution = 1.0
friction = 0.0
[shapes.A]
{a}
[shapes.B]
{b}
[[particles]]
shape = "A"
position = [0.0, 0.0, 0.0]
velocity = [{v_i}, 0.05, 0.0]
orientation = [0.9, 0.2, 0.3, 0.1]
angular_velocity = [20.0, -10.0, 35.0]
[[particles]]
shape = "B"
position = [0.008, 0.0012, 0.0009]
velocity = [{v_j}, 0.0, 0.03]
orientation = [0.5, -0.3, 0.7, 0.2]
angular_velocity = [-15.0, 25.0, 5.0]
"""
ELLIPSOID = 'kind = "superquadric"\nsemi_axes = [0.003, 0.002, 0.0015]\nblockiness = [2.0, 2.0]'
DUMBBELL = ('kind = "multi-superquadric"\nelements = [\n'
            '  { semi_axes = [0.0015, 0.0015, 0.0015], blockiness = [2.0, 2.0], offset = [-0.002, 0, 0] },\n'
            '  { semi_axes = [0.0015, 0.0015, 0.0015], blockiness = [2.0, 2.0], offset = [0.002, 0, 0] },\n]')


def _oblique_collision(a: str, b: str, speed: float) -> tuple[float, float, float]:
    """One elastic, frictionless, off-centre collision of two spinning bodies in free
    space: (relative change of the kinetic energy, of the momentum, of the angular
    momentum about the origin) from before to after (0.03 s, apart again)."""
    from pardem.scene import parse_scene
    from pardem.simulation import Simulation

    sim = Simulation(parse_scene(NON_SPHERICAL.format(a=a, b=b, v_i=0.5 * speed, v_j=-0.4 * speed)))

    def invariants():
        bodies = sim.bodies
        bodies.refresh_angular_velocity()
        m, v = bodies.mass[:, None], bodies.velocity
        energy = 0.5 * np.sum(m * v * v) + 0.5 * np.sum(bodies.angular_velocity * bodies.angular_momentum)
        momentum = np.sum(m * v, axis=0)
        spin = np.sum(bodies.angular_momentum + np.cross(bodies.position, m * v), axis=0)
        return energy, momentum, spin

    before = invariants()
    sim.step(int(round(0.03 / speed / sim.dt)))
    assert sim.contact_count() == 0 and sim.stats.total_solver_failures == 0
    after = invariants()
    return ((after[0] - before[0]) / before[0],
            float(np.linalg.norm(after[1] - before[1]) / np.linalg.norm(before[1])),
            float(np.linalg.norm(after[2] - before[2]) / np.linalg.norm(before[2])))


def test_a_non_spherical_elastic_collision_keeps_its_energy_to_the_midway_points_order():
    """The midway-point contact (seed Eqs. 12-13) measures the overlap along the normal
    of the level sets through the midway point, not the common normal of the two
    surfaces, so its Hertz force is not the exact gradient of a potential: an elastic
    collision of two ellipsoids changes the kinetic energy, less the shallower the
    contact (-7.2e-3 at 0.9 m/s, -1.1e-3 at a quarter of that speed, where the deepest
    overlap is a third: README "Known limits").
    Sphere elements (a dumbbell) have exact normals and keep it to the time step's
    error (4e-5). Momentum and angular momentum hold to roundoff either way."""
    loss, momentum, spin = _oblique_collision(ELLIPSOID, ELLIPSOID, 1.0)
    slow_loss = _oblique_collision(ELLIPSOID, ELLIPSOID, 0.25)[0]
    assert abs(loss) < 1e-2 and abs(slow_loss) < 4e-3 and abs(slow_loss) < 0.5 * abs(loss)
    assert momentum < 1e-13 and spin < 1e-11
    loss, momentum, spin = _oblique_collision(DUMBBELL, DUMBBELL, 1.0)
    assert abs(loss) < 1e-4 and momentum < 1e-13 and spin < 1e-11
