"""Rolling resistance (seed Eq. 18)."""
import numpy as np

from pardem.jit import kernel

# The cap is 1 / STOP_FRACTION_INVERSE of the torque that stops omega_rel within a step
# (rolling_torque: why a half).
STOP_FRACTION_INVERSE = 2.0


@kernel(inline="always")
def rolling_torque(wx, wy, wz, mu_r, radius, normal_force_abs, inv_moment_sum, dt):
    """M_r = -mu_r R |F_n| omega_rel / |omega_rel| on the body whose rotation relative to
    the other is omega_rel = (wx, wy, wz) (seed Eq. 18, with the sign that opposes it);
    zero when omega_rel = 0. The whole relative rotation is resisted, twisting included,
    as in the seed. Returns (Mx, My, Mz).

    Eq. 18 is a Coulomb-type torque: it stops a relative rotation and then holds it at
    zero. Applied for a whole step of dt it would instead reverse any rotation slower
    than mu_r R |F_n| k dt, k the pair's inverse moment about omega_rel, and the pair
    would spin back and forth at that rate for good (a limit cycle of the discrete
    model, not of Eq. 18). So the magnitude is capped at |omega_rel| / (2 k dt), half the
    torque that brings omega_rel to zero within the step. inv_moment_sum is an upper
    bound of k (forces.sweep: the sum of the two bodies' largest inverse principal
    moments, a frozen body or a wall adding 0), so the cap never overshoots.

    Why half: omega_rel is the end-of-step prediction (integrator.predict_velocities),
    which extrapolates with the previous step's torque. With the whole stopping torque,
    one body on one contact obeys the linear map [w', tau'] = [[1 - c, -c/2], [-c, -c/2]]
    [w, tau] with c = 1 (w the half-step spin, tau the change a torque makes in one
    step). Its eigenvalues are 0.5 and -1, so a period-2 cycle never decays. A rolling
    sphere on a floor crept at 2e-5 of its start speed that way. With c = 1/2 they are
    0.64 and -0.39, and it stops (tests/validation/test_rolling_sphere.py). Below the
    threshold the spin then falls at least geometrically, by 0.64 a step.
    inv_moment_sum = 0: no cap (the single-contact kernels, which know no inertia)."""
    w = np.sqrt(wx * wx + wy * wy + wz * wz)
    if w == 0.0:
        return 0.0, 0.0, 0.0
    magnitude = mu_r * radius * normal_force_abs
    if inv_moment_sum > 0.0:
        magnitude = min(magnitude, w / (STOP_FRACTION_INVERSE * inv_moment_sum * dt))
    scale = -magnitude / w
    return scale * wx, scale * wy, scale * wz
