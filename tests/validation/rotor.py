"""A free asymmetric rotor (one ellipsoid, no contacts, no gravity) through the
Simulation, against Euler's equations and the quaternion ODE in the shape's own frame
solved by scipy (DOP853). Shared by tests/validation/test_rotor.py and
runs/validation/rotor_simulation.py."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from dem_scenes import DENSITY, make_sim

AXES = (3e-3, 2e-3, 1e-3)  # a > b > c: I_x < I_y < I_z, the own y axis is intermediate
Q0 = np.array([math.cos(0.4), math.sin(0.4) * 0.6, math.sin(0.4) * 0.0, math.sin(0.4) * 0.8])
OMEGA_OWN0 = np.array([1e-2, 20.0, 1e-2])  # rad/s, almost about the intermediate axis


def matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def own_inertia():
    """Analytic ellipsoid moments (independent of pardem.shapes): m/5 (b^2 + c^2), ..."""
    a, b, c = AXES
    m = DENSITY * 4.0 / 3.0 * math.pi * a * b * c
    return m / 5.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


def reference(times):
    inertia = own_inertia()

    def rhs(_, y):
        w, q = y[:3], y[3:]
        dw = np.cross(inertia * w, w) / inertia
        qw, qx, qy, qz = q
        wx, wy, wz = w  # dq/dt = 1/2 q (0, w_own)
        dq = 0.5 * np.array([-qx * wx - qy * wy - qz * wz, qw * wx + qy * wz - qz * wy,
                             qw * wy + qz * wx - qx * wz, qw * wz + qx * wy - qy * wx])
        return np.concatenate([dw, dq])

    sol = solve_ivp(rhs, [0, times[-1]], np.concatenate([OMEGA_OWN0, Q0]), t_eval=times,
                    method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[:3].T, sol.y[3:].T


def simulate(steps: int, dt: float, sample_every: int = 10):
    shape = {"kind": "superquadric", "semi_axes": list(AXES), "blockiness": [2.0, 2.0],
             "material": "grain"}
    omega_world = matrix(Q0) @ OMEGA_OWN0
    sim = make_sim(dt, shapes={"egg": shape},
                   particles=[{"shape": "egg", "position": [0.0, 0.0, 0.0],
                               "orientation": list(Q0), "angular_velocity": list(omega_world)}])
    times, omegas, quats, energies, momenta = [], [], [], [], []

    def sample():
        b = sim.bodies
        b.refresh_angular_velocity()
        q = sim.own_orientations()[0]
        times.append(sim.time)
        omegas.append(matrix(q).T @ b.angular_velocity[0])
        quats.append(q)
        energies.append(sim.mechanical_energy())
        momenta.append(b.angular_momentum[0].copy())

    sample()
    for _ in range(steps // sample_every):
        sim.step(sample_every)
        sample()
    return sim, np.array(times), np.array(omegas), np.array(quats), np.array(energies), \
        np.array(momenta)


def flip_times(t, signal):
    idx = np.nonzero((signal[:-1] > 0) & (signal[1:] <= 0))[0]
    return t[idx] + (t[idx + 1] - t[idx]) * signal[idx] / (signal[idx] - signal[idx + 1])


def compare(steps: int, dt: float, sample_every: int = 10) -> dict:
    sim, t, w, q, energy, momentum = simulate(steps, dt, sample_every)
    w_ref, q_ref = reference(t)
    inertia = own_inertia()
    l_own = inertia * w  # own-frame momentum from the reported state
    l_world = np.einsum("nij,nj->ni", np.array([matrix(x) for x in q]), l_own)
    flips, flips_ref = flip_times(t, w[:, 1]), flip_times(t, w_ref[:, 1])
    n = min(len(flips), len(flips_ref))
    align = np.abs(np.einsum("ij,ij->i", q, q_ref))  # |cos(angle / 2)| of the difference
    return {
        "energy_drift": float(np.abs(energy / energy[0] - 1).max()),
        "energy_vs_analytic": float(abs(energy[0] / (0.5 * inertia @ OMEGA_OWN0 ** 2) - 1)),
        "momentum_drift": float(np.abs(momentum - momentum[0]).max() / np.linalg.norm(momentum[0])),
        "momentum_from_own": float(np.abs(l_world - momentum).max() / np.linalg.norm(momentum[0])),
        "flips": len(flips), "flips_reference": len(flips_ref),
        "flip_time_error": float(np.abs(flips[:n] - flips_ref[:n]).max() / (t[-1])) if n else math.inf,
        "omega_error": float(np.abs(w - w_ref).max() / np.linalg.norm(OMEGA_OWN0)),
        "orientation_error": float(2.0 * np.arccos(np.clip(align.min(), -1, 1))),
    }
