"""Rolling resistance (seed Eq. 18)."""
import numpy as np

from pardem.jit import kernel


@kernel(inline="always")
def rolling_torque(wx, wy, wz, mu_r, radius, normal_force_abs):
    """M_r = -mu_r R |F_n| omega_rel / |omega_rel| on the body whose rotation relative to
    the other is omega_rel = (wx, wy, wz) (seed Eq. 18, with the sign that opposes it);
    zero when omega_rel = 0. The whole relative rotation is resisted, twisting included,
    as in the seed. Returns (Mx, My, Mz)."""
    w = np.sqrt(wx * wx + wy * wy + wz * wz)
    if w == 0.0:
        return 0.0, 0.0, 0.0
    scale = -mu_r * radius * normal_force_abs / w
    return scale * wx, scale * wy, scale * wz
