"""Issue 4, item 6: an ellipsoid and cube-like superquadrics (n = 4, 6) dropped flat onto
a rigid floor with damping and friction come to rest without drift, at the height
c - delta_s, delta_s the static Hertz overlap of the support point:
m g = 4/3 E* sqrt(R_eq) delta_s^(3/2), E* = E / (1 - nu^2) (rigid floor), R_eq the
equal-volume radius (the code's R* for an element on a wall).

Tolerance: at rest the contact force balances m g exactly (v = 0: no damping force), so
the height is exact up to the residual motion; if all residual kinetic energy K were a
vertical oscillation its amplitude would be A = sqrt(2 K / m) / omega,
omega^2 = k / m, k = dF/ddelta = 2 E* sqrt(R_eq delta_s). We allow 1e-3 delta_s + A.

Each body starts tilted by SEED_TILT_DEG (1.7e-14 rad, about a hundred ulps): an exactly
flat drop of an exactly symmetric body (its centroid and products of inertia are exact
zeros) stays symmetric and lands trivially; the seed stands in for the roundoff of a real
scene. The blocky landings are chaotic in the seed (below)."""
import pytest

from resting import drop

SEED_TILT_DEG = 1e-12


@pytest.mark.parametrize("semi_axes, blockiness", [
    ((3e-3, 2.5e-3, 1.5e-3), (2.0, 2.0)),   # ellipsoid, shortest axis vertical
    ((2e-3, 2e-3, 2e-3), (4.0, 4.0)),       # cube-like
    pytest.param((2.5e-3, 2e-3, 1.5e-3), (6.0, 6.0), marks=pytest.mark.xfail(
        strict=True, reason="n = 6 flat face on one support point: while it lands the "
        "deepest point chatters across the face (the restoring torque ~ tilt^(1/(n-1)) is "
        "infinitely stiff at zero tilt), which drifts the box 4.8e-3 c and leaves it "
        "rocking (K/(m g c) = 3.1e-10 at 0.06 s; 3.7e-5 for a 1e-9 degree seed); a "
        "contact point on the spin axis has no torsional friction either (mu_r = 0)")),
])
def test_flat_drop_comes_to_rest(semi_axes, blockiness, rolling_friction=0.0):
    # 0.1 s: the n = 4 cube still rocks at 0.06 s (K/(m g c) = 1.7e-9, 1e-3 degrees) since
    # the tangential spring integrates to second order (forces.pair.spring_step), with
    # less numerical damping than the first-order one it replaced; at rest by 0.1 s
    r = drop(semi_axes, blockiness, drop_gap=3e-4, tilt_deg=SEED_TILT_DEG, t_end=0.1,
             rolling_friction=rolling_friction)
    c, delta = r["c"], r["delta"]
    assert r["kinetic_ratio"] < 1e-12                   # K / (m g c)
    assert abs((c - r["height"]) - delta) < 1e-3 * delta + r["amplitude"]
    assert r["drift"] < 1e-4 * c      # horizontal drift (n = 4: 2e-8 c; 1.5e-5 c at most
    # for seeds of 1e-12 - 1e-7 degrees, which all pass; a 1e-5 degree tilt leaves the
    # n = 4 cube rocking, K/(m g c) = 7.8e-7 at 0.06 s)
    assert r["tilt"] < 1e-4                               # degrees
    assert r["sim"].stats.wall_contacts == 1
    assert r["sim"].stats.total_solver_failures == 0


@pytest.mark.parametrize("tilt_deg", [1e-12, 1e-11, 1e-10, 1e-9])
def test_flat_n6_drop_comes_to_rest_with_rolling_resistance(tilt_deg):
    """The n = 6 box of the xfail above with the seed's rolling resistance (Eq. 18) at
    mu_r = 0.05, the packing beds' value: the resisting torque on the rocking and on the
    spin takes out the landing chatter (drift 4.9e-6 - 7.3e-6 c for these seeds,
    1.3e-5 c at 1e-5 degrees; K/(m g c) ~ 1e-27). Eq. 18 uncapped left the 1e-11 and
    1e-10 degree boxes spinning at +-1.3e-3 rad/s for good (K/(m g c) = 1.0e-10), since a
    torque of constant magnitude reverses any spin below mu_r R |F_n| dt / I within one
    step, and the 1e-9 degree one drifted 2.0e-4 c. The cap at half the torque that
    stops the spin within the step (forces.rolling) ends that limit cycle.
    Not for every face: an n = 10 box (the blockiest the scene allows) dropped with a
    1e-10, 1e-9 or 1e-7 degree tilt ends rocking on its single support point at
    5.2e-3 rad/s (K/(m g c) = 1.9e-9, the same for the three: the flat-face chatter of the
    xfail above); the uncapped torque, reversing every step, had damped that rocking
    for all six seeds tried."""
    r = drop((2.5e-3, 2e-3, 1.5e-3), (6.0, 6.0), drop_gap=3e-4, tilt_deg=tilt_deg,
             t_end=0.06, rolling_friction=0.05)
    assert r["kinetic_ratio"] < 1e-12
    assert r["drift"] < 1e-4 * r["c"]
    assert r["spin"] < 1e-12
    assert r["sim"].stats.total_solver_failures == 0
