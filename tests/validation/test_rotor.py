"""Issue 4, item 6: a free asymmetric rotor end to end through the Simulation (scene ->
principal quaternion + world L -> own_orientations / angular_velocity), against
Euler's equations in the own frame (scipy). 10^5 steps: runs/validation/rotor_simulation.py."""
from rotor import compare


def test_free_rotor_through_simulation():
    r = compare(20000, 2.5e-4, 20)  # omega dt = 5e-3, ~2 intermediate-axis flips
    assert r["energy_vs_analytic"] < 1e-12   # initial state read correctly
    assert r["energy_drift"] < 5e-6          # NO_SQUISH: bounded O((omega dt)^2)
    assert r["momentum_drift"] < 1e-14
    assert r["momentum_from_own"] < 1e-12    # reported orientation and spin agree with L
    assert r["flips"] >= 2 and r["flips"] == r["flips_reference"]
    assert r["flip_time_error"] < 1e-4       # flip times / run length
    assert r["omega_error"] < 1e-3
    assert r["orientation_error"] < 1e-3     # rad
