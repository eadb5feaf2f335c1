"""Rigid-body integrator: free rotors against Euler's equations, exact translation,
time reversibility."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pardem.dynamics.integrator import (angular_velocities, angular_momenta, drift_rotate,
                                        kick, rotate_free, rotational_energy)
from pardem.dynamics.rotation import quat_rotate_inverse
from pardem.shapes.quaternion import quat_to_matrix

INERTIA = np.array([1.0, 2.0, 3.0])


def body_momentum(q, l_world):
    out = np.zeros(3)
    quat_rotate_inverse(q, l_world, out)
    return out


def spin(omega_body, steps, dt, inertia=INERTIA):
    """Free rotor from body-frame omega at q = 1; returns q history and body omega history."""
    q = np.array([1.0, 0.0, 0.0, 0.0])
    l_world = inertia * omega_body
    inv_i = 1.0 / inertia
    qs = np.empty((steps + 1, 4))
    qs[0] = q
    for s in range(steps):
        rotate_free(q, l_world, inv_i, dt)
        qs[s + 1] = q
    return qs, l_world


def test_free_asymmetric_rotor_conserves_energy_and_momentum():
    omega0 = np.array([0.4, -0.7, 0.9])
    dt, steps = 1e-3, 20000
    q = np.array([1.0, 0.0, 0.0, 0.0])
    pos, vel = np.zeros((1, 3)), np.zeros((1, 3))
    quat = q.reshape(1, 4).copy()
    omega_w = omega0.reshape(1, 3).copy()
    l_w = np.zeros((1, 3))
    inv_i = (1.0 / INERTIA).reshape(1, 3)
    angular_momenta(quat, omega_w, inv_i, l_w)
    assert np.allclose(l_w[0], INERTIA * omega0)
    energy0 = rotational_energy(quat[0], l_w[0], inv_i[0])
    l0 = l_w[0].copy()
    worst = 0.0
    for _ in range(steps):
        drift_rotate(pos, vel, quat, l_w, inv_i, np.ones(1), dt)
        worst = max(worst, abs(rotational_energy(quat[0], l_w[0], inv_i[0]) / energy0 - 1))
    assert worst < 1e-6
    assert np.allclose(l_w[0], l0, rtol=0, atol=1e-15)
    # the body frame sees the same |L| and the world angular velocity round-trips
    assert abs(np.linalg.norm(body_momentum(quat[0], l_w[0])) / np.linalg.norm(l0) - 1) < 1e-12
    assert abs(np.linalg.norm(quat[0]) - 1) < 1e-14
    angular_velocities(quat, l_w, inv_i, omega_w)
    back = np.zeros((1, 3))
    angular_momenta(quat, omega_w, inv_i, back)
    assert np.allclose(back, l_w, rtol=1e-13)


def crossing_period(t, signal):
    """Mean time between successive zero crossings of the same direction."""
    idx = np.nonzero((signal[:-1] > 0) & (signal[1:] <= 0))[0]
    times = t[idx] + (t[idx + 1] - t[idx]) * signal[idx] / (signal[idx] - signal[idx + 1])
    return np.diff(times).mean(), len(times)


def test_intermediate_axis_flip_period_matches_euler_equations():
    omega0 = np.array([1e-2, 1.0, 1e-2])
    dt, steps = 4e-3, 40000  # 160 s: about four flip periods
    qs, l_world = spin(omega0, steps, dt)
    t = np.arange(steps + 1) * dt
    omega2 = np.array([body_momentum(q, l_world)[1] for q in qs]) / INERTIA[1]
    period, flips = crossing_period(t, omega2)
    assert flips >= 4  # omega_2 really changes sign, again and again

    def euler(_, w):
        i1, i2, i3 = INERTIA
        return [(i2 - i3) / i1 * w[1] * w[2], (i3 - i1) / i2 * w[2] * w[0],
                (i1 - i2) / i3 * w[0] * w[1]]

    ref = solve_ivp(euler, [0, t[-1]], omega0, t_eval=t, rtol=1e-11, atol=1e-13, method="DOP853")
    ref_period, _ = crossing_period(ref.t, ref.y[1])
    assert abs(period / ref_period - 1) < 0.01
    assert np.all(np.abs(np.linalg.norm(qs, axis=1) - 1) < 1e-14)


def test_symmetric_top_precession_rate():
    inertia = np.array([1.0, 1.0, 2.5])
    omega0 = np.array([0.3, 0.0, 1.0])
    dt, steps = 1e-3, 10000
    qs, l_world = spin(omega0, steps, dt, inertia)
    t = np.arange(steps + 1) * dt
    l_hat = l_world / np.linalg.norm(l_world)
    # world: the symmetry axis circles L at |L| / I_1
    basis_u = np.cross(l_hat, [0.0, 1.0, 0.0])
    basis_u /= np.linalg.norm(basis_u)
    basis_v = np.cross(l_hat, basis_u)
    axis = np.empty((steps + 1, 3))
    rot = np.zeros((3, 3))
    for s, q in enumerate(qs):
        quat_to_matrix(q, rot)
        axis[s] = rot[:, 2]
    phase = np.unwrap(np.arctan2(axis @ basis_v, axis @ basis_u))
    rate = np.polyfit(t, phase, 1)[0]
    assert abs(abs(rate) / (np.linalg.norm(l_world) / inertia[0]) - 1) < 1e-6
    # body: omega_perp turns about axis 3 at (I_3 - I_1) / I_1 * omega_3 (Euler)
    body = np.array([body_momentum(q, l_world) for q in qs]) / inertia
    body_phase = np.unwrap(np.arctan2(body[:, 1], body[:, 0]))
    body_rate = np.polyfit(t, body_phase, 1)[0]
    assert abs(body_rate / ((inertia[2] - inertia[0]) / inertia[0] * omega0[2]) - 1) < 1e-6


def test_translation_under_gravity_is_exact():
    g = np.array([0.0, 0.0, -9.81])
    x0 = np.array([[0.0, 0.0, 1.0], [0.3, -0.2, 0.5]])
    v0 = np.array([[1.0, 0.0, 2.0], [0.0, -1.0, 0.0]])
    pos, vel = x0.copy(), v0.copy()
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    l_w, zero = np.zeros((2, 3)), np.zeros((2, 3))
    inv_m, inv_i = np.ones(2), np.ones((2, 3))
    dt, steps = 1e-3, 1000
    for _ in range(steps):
        kick(vel, l_w, zero, zero, inv_m, g, 0.5 * dt)
        drift_rotate(pos, vel, quat, l_w, inv_i, inv_m, dt)
        kick(vel, l_w, zero, zero, inv_m, g, 0.5 * dt)
    t = steps * dt
    assert np.allclose(pos, x0 + v0 * t + 0.5 * g * t**2, rtol=0, atol=1e-12)
    assert np.allclose(vel, v0 + g * t, rtol=0, atol=1e-12)


def test_kick_drift_is_time_reversible():
    """Spring force and a pendulum torque (both depend on the pose only): forward n steps,
    reverse the momenta, n steps more, and the initial state comes back."""
    rng = np.random.default_rng(2)
    n_bodies = 3
    pos, vel = rng.normal(size=(n_bodies, 3)), rng.normal(size=(n_bodies, 3))
    quat = rng.normal(size=(n_bodies, 4))
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    l_w = rng.normal(size=(n_bodies, 3))
    inv_m, inv_i = np.full(n_bodies, 0.5), 1.0 / np.array([[1.0, 2.0, 3.0]] * n_bodies)
    g = np.array([0.0, 0.0, -9.81])
    start = (pos.copy(), vel.copy(), quat.copy(), l_w.copy())
    rot = np.zeros((3, 3))

    def forces():
        torque = np.empty((n_bodies, 3))
        for b in range(n_bodies):
            quat_to_matrix(quat[b], rot)
            torque[b] = np.cross(rot[:, 2], [0.0, 0.0, -4.0])
        return -3.0 * pos, torque

    def run(steps, dt):
        force, torque = forces()
        for _ in range(steps):
            kick(vel, l_w, force, torque, inv_m, g, 0.5 * dt)
            drift_rotate(pos, vel, quat, l_w, inv_i, inv_m, dt)
            force, torque = forces()
            kick(vel, l_w, force, torque, inv_m, g, 0.5 * dt)

    run(2000, 1e-3)
    assert np.abs(pos - start[0]).max() > 0.1  # it really went somewhere
    vel *= -1.0
    l_w *= -1.0
    run(2000, 1e-3)
    assert np.allclose(pos, start[0], atol=1e-10)
    assert np.allclose(-vel, start[1], atol=1e-10)
    assert np.allclose(quat, start[2], atol=1e-10)
    assert np.allclose(-l_w, start[3], atol=1e-10)


def test_spherical_top_fast_path_is_the_exact_rotation_about_L():
    from scipy.spatial.transform import Rotation

    from pardem.dynamics.integrator import rotate_free, rotate_spherical_top

    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        momentum = rng.standard_normal(3)
        dt, inv_moment = 0.01, 2.5
        fast = q.copy()
        rotate_spherical_top(fast, momentum, inv_moment, dt)
        exact = Rotation.from_rotvec(momentum * inv_moment * dt) * Rotation.from_quat(
            [q[1], q[2], q[3], q[0]])
        np.testing.assert_allclose(Rotation.from_quat([fast[1], fast[2], fast[3], fast[0]])
                                   .as_matrix(), exact.as_matrix(), atol=1e-14)
        # NO_SQUISH agrees to its splitting error, O(dt^3)
        general = q.copy()
        rotate_free(general, momentum, np.full(3, inv_moment), dt)
        angle = np.linalg.norm(momentum) * inv_moment * dt
        assert min(np.abs(general - fast).max(), np.abs(general + fast).max()) < angle**3


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_symmetric_top_fast_path_is_the_exact_free_rotation(axis):
    """Against the closed form (scipy rotations) and against NO_SQUISH in 2,000 substeps
    (splitting error ~ 1e-12 here); the dispatch finds the axis."""
    from scipy.spatial.transform import Rotation

    from pardem.dynamics.integrator import _symmetry_axis, rotate_free, rotate_top

    rng = np.random.default_rng(11 + axis)
    inv_inertia = np.full(3, 2.0)
    inv_inertia[axis] = 3.5
    assert _symmetry_axis(inv_inertia) == axis
    assert _symmetry_axis(np.array([1.0, 2.0, 3.0])) == -1
    dt = 0.01
    for _ in range(10):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        momentum = rng.standard_normal(3)
        fast = q.copy()
        rotate_top(fast, momentum, inv_inertia, dt)
        start = Rotation.from_quat([q[1], q[2], q[3], q[0]])
        l_axis = start.inv().apply(momentum)[axis]
        spin = np.zeros(3)
        spin[axis] = l_axis * (inv_inertia[axis] - inv_inertia[(axis + 1) % 3]) * dt
        exact = (Rotation.from_rotvec(momentum * inv_inertia[(axis + 1) % 3] * dt) * start
                 * Rotation.from_rotvec(spin))
        fast_rotation = Rotation.from_quat([fast[1], fast[2], fast[3], fast[0]])
        np.testing.assert_allclose(fast_rotation.as_matrix(), exact.as_matrix(), atol=1e-14)
        assert abs(np.linalg.norm(fast) - 1.0) < 1e-15
        reference = q.copy()
        for _ in range(2000):
            rotate_free(reference, momentum, inv_inertia, dt / 2000)
        assert min(np.abs(reference - fast).max(), np.abs(reference + fast).max()) < 1e-11


def test_tops_only_rotation_is_the_general_dispatch_bit_for_bit():
    """rotate_top with TOPS_ONLY (no NO_SQUISH compiled) turns spherical and symmetric
    tops exactly as the general dispatch; rotor_kinds gives TOPS_ONLY only when every
    shape is a top, with a margin that the density's rounding cannot cross."""
    from pardem.dynamics.integrator import (ANY_ROTOR, SPHERICAL_TOP_TOLERANCE, TOPS_ONLY,
                                            rotate_top, rotor_kinds)

    rng = np.random.default_rng(5)
    tops = [np.full(3, 2.0), np.array([3.5, 2.0, 2.0]), np.array([2.0, 3.5, 2.0]),
            np.array([2.0, 2.0, 3.5])]
    for inv_inertia in tops:
        for _ in range(5):
            q = rng.standard_normal(4)
            q /= np.linalg.norm(q)
            momentum = rng.standard_normal(3)
            general, only = q.copy(), q.copy()
            rotate_top(general, momentum, inv_inertia, 0.01, ANY_ROTOR)
            rotate_top(only, momentum, inv_inertia, 0.01, TOPS_ONLY)
            np.testing.assert_array_equal(only, general)
    assert rotor_kinds(np.array(tops)) is TOPS_ONLY
    asymmetric = np.array([1.0, 2.0, 3.0])
    assert rotor_kinds(np.vstack([tops, asymmetric])) is ANY_ROTOR
    # equal to half the kernels' tolerance: a top for the kernels, but not safely so
    near = np.array([2.0, 2.0 * (1.0 + 0.5 * SPHERICAL_TOP_TOLERANCE), 3.0])
    assert rotor_kinds(near[None, :]) is ANY_ROTOR


def test_owned_energies_against_the_textbook_sums():
    """owned_energies (the health check's one pass) against 1/2 m v^2 + 1/2 omega . L and
    -m g . x computed with NumPy from world angular velocities, over the owned rows
    only, and its count of rows with a non-finite position or velocity."""
    from pardem.dynamics.integrator import owned_energies

    rng = np.random.default_rng(7)
    n, n_owned = 40, 31
    position = rng.normal(size=(n, 3))
    velocity = rng.normal(size=(n, 3))
    quaternion = rng.normal(size=(n, 4))
    quaternion /= np.linalg.norm(quaternion, axis=1)[:, None]
    inv_inertia = rng.uniform(0.5, 2.0, size=(n, 3))
    angular_momentum = rng.normal(size=(n, 3))
    mass = rng.uniform(0.1, 3.0, size=n)
    gravity = np.array([0.3, -1.0, -9.81])
    omega = np.empty((n, 3))
    angular_velocities(quaternion, angular_momentum, inv_inertia, omega)
    owned = slice(0, n_owned)
    kinetic = 0.5 * np.sum(mass[owned] * np.sum(velocity[owned] ** 2, axis=1)) + 0.5 * np.sum(
        omega[owned] * angular_momentum[owned])
    potential = -np.sum(mass[owned] * (position[owned] @ gravity))
    out = np.empty(3)
    owned_energies(n_owned, position, velocity, quaternion, angular_momentum, inv_inertia,
                   mass, gravity, out)
    assert out[0] == 0.0
    assert out[1] == pytest.approx(kinetic, rel=1e-13)
    assert out[2] == pytest.approx(potential, rel=1e-13)
    position[3, 1] = np.nan
    velocity[5, 0] = np.inf
    velocity[n_owned + 2, 0] = np.nan  # a ghost row: not counted
    owned_energies(n_owned, position, velocity, quaternion, angular_momentum, inv_inertia,
                   mass, gravity, out)
    assert out[0] == 2.0
