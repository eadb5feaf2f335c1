"""Free asymmetric rotor (I = 1, 2, 3) with the NO_SQUISH integrator: energy and angular
momentum drift over 1e5 steps, and the intermediate-axis flip period against Euler's
equations solved by scipy (DOP853, rtol 1e-11). Prints the errors."""
import numpy as np
from scipy.integrate import solve_ivp

from pardem.dynamics.integrator import rotate_free, rotational_energy
from pardem.dynamics.rotation import quat_rotate_inverse

INERTIA = np.array([1.0, 2.0, 3.0])


def flip_times(t, signal):
    idx = np.nonzero((signal[:-1] > 0) & (signal[1:] <= 0))[0]
    return t[idx] + (t[idx + 1] - t[idx]) * signal[idx] / (signal[idx] - signal[idx + 1])


def euler(_, w):
    i1, i2, i3 = INERTIA
    return [(i2 - i3) / i1 * w[1] * w[2], (i3 - i1) / i2 * w[2] * w[0],
            (i1 - i2) / i3 * w[0] * w[1]]


def main():
    inv_i = 1.0 / INERTIA
    body = np.zeros(3)
    for omega0, dt in ((np.array([0.4, -0.7, 0.9]), 1e-3), (np.array([1e-2, 1.0, 1e-2]), 2e-3)):
        steps = 100_000
        q = np.array([1.0, 0.0, 0.0, 0.0])
        l_world = INERTIA * omega0
        energy0 = rotational_energy(q, l_world, inv_i)
        omega2 = np.empty(steps + 1)
        omega2[0] = omega0[1]
        energy_err = 0.0
        for s in range(steps):
            rotate_free(q, l_world, inv_i, dt)
            energy_err = max(energy_err, abs(rotational_energy(q, l_world, inv_i) / energy0 - 1))
            quat_rotate_inverse(q, l_world, body)
            omega2[s + 1] = body[1] * inv_i[1]
        quat_rotate_inverse(q, l_world, body)
        t = np.arange(steps + 1) * dt
        print(f"omega0 = {omega0}, dt = {dt}, {steps} steps")
        print(f"  max |E/E0 - 1|            = {energy_err:.3e}")
        print(f"  | |L_body| / |L0| - 1 |   = {abs(np.linalg.norm(body) / np.linalg.norm(l_world) - 1):.3e}")
        print(f"  | |q| - 1 |               = {abs(np.linalg.norm(q) - 1):.3e}")
        ref = solve_ivp(euler, [0, t[-1]], omega0, t_eval=t, rtol=1e-11, atol=1e-13,
                        method="DOP853")
        ours, theirs = flip_times(t, omega2), flip_times(ref.t, ref.y[1])
        if len(ours) >= 2 and len(theirs) >= 2:
            p, p_ref = np.diff(ours).mean(), np.diff(theirs).mean()
            print(f"  omega_2 sign-change period {p:.6f} s vs Euler {p_ref:.6f} s: rel. error {p / p_ref - 1:.3e}"
                  f" ({len(ours)} flips)")


if __name__ == "__main__":
    main()
