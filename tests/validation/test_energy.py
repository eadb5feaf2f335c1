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
