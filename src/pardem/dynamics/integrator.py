"""Rigid-body time integration: velocity Verlet for translation, NO_SQUISH for rotation.

State per body (owned rows first, structure of arrays, float64):

    position          (N, 3)  centre of mass, world [m]
    velocity          (N, 3)  world [m/s]
    quaternion        (N, 4)  q_p: the body's PRINCIPAL frame -> world (not the shape's
                              own frame; see ``own_quaternion`` / ``principal_quaternion``)
    angular_momentum  (N, 3)  about the centre of mass, WORLD frame [kg m^2/s]
    inv_mass          (N,)    1/m; 0 freezes the body (no force, no gravity)
    inv_inertia       (N, 3)  1/I_k for the principal moments I_1, I_2, I_3 [1/(kg m^2)]

One step of size dt (LAMMPS's flow):

    kick(dt/2); drift_rotate(dt); <forces, torques at the new poses>; kick(dt/2)

Translation is velocity Verlet, exact for a constant force. Rotation is the symmetric
splitting of the free-rotor Hamiltonian T = sum_k L_k^2 / (2 I_k) (body-frame L) used by
NO_SQUISH (Miller, Eleftheriou, Pattnaik, Ndirango, Newns & Martyna 2002, J. Chem.
Phys. 116, 8649; Dullweber, Leimkuhler & McLachlan 1997): exact rotations about the
principal axes in the order 3 (dt/2), 2 (dt/2), 1 (dt), 2 (dt/2), 3 (dt/2). Each
sub-flow is an exact rotation, so the world angular momentum is conserved to round-off
and |q| = 1 to round-off; the energy error of the splitting is O(dt^2) and bounded
(symplectic); the step is time-reversible. Torques enter in the kicks only, as changes
of the world angular momentum. Spherical and symmetric tops (three or two equal
moments: spheres, cube-like and a = b superquadrics) take their exact free flow instead
(rotate_top: rotate_spherical_top, spin_symmetric_top): fewer turns, no splitting
error.
"""
import math

import numpy as np

from pardem.jit import kernel
from pardem.dynamics.rotation import (cos_sin, cos_sinc_of_square, quat_multiply,
                                      quat_multiply_conjugate, quat_renormalize,
                                      quat_rotate_inverse_xyz, quat_rotate_xyz,
                                      quat_turn_about_own_axis)


@kernel
def _turn_about_principal_axis(q, l0, l1, l2, inv_inertia, axis, dt):
    """Exact flow of H_k = L_k^2 / (2 I_k) for time dt: the body turns about its axis k at
    rate L_k / I_k (q updated in place) while its body-frame momentum turns the opposite
    way (returned), leaving the world momentum unchanged."""
    if axis == 0:
        angle = l0 * inv_inertia[0] * dt
        c, s = cos_sin(angle)
        l1, l2 = c * l1 + s * l2, -s * l1 + c * l2
    elif axis == 1:
        angle = l1 * inv_inertia[1] * dt
        c, s = cos_sin(angle)
        l2, l0 = c * l2 + s * l0, -s * l2 + c * l0
    else:
        angle = l2 * inv_inertia[2] * dt
        c, s = cos_sin(angle)
        l0, l1 = c * l0 + s * l1, -s * l0 + c * l1
    quat_turn_about_own_axis(q, axis, angle)
    return l0, l1, l2


@kernel  # a call: inlined, its five turns made first_half slow to compile
def rotate_free(q, angular_momentum, inv_inertia, dt):
    """Advance the principal quaternion q (in place) by one NO_SQUISH free-rotor step of
    length dt at fixed world angular momentum (splitting of Miller et al. 2002)."""
    l0, l1, l2 = quat_rotate_inverse_xyz(q, angular_momentum[0], angular_momentum[1],
                                         angular_momentum[2])
    # the palindrome of turns 2, 1, 0, 1, 2 as a loop: a literal axis per call would
    # compile the turn once per axis
    for turn in range(5):
        axis = abs(2 - turn)
        l0, l1, l2 = _turn_about_principal_axis(q, l0, l1, l2, inv_inertia, axis,
                                                dt if axis == 0 else 0.5 * dt)
    quat_renormalize(q)


# Moments equal to this relative tolerance count as a spherical top: the rotation
# error of that approximation is of the same relative size.
SPHERICAL_TOP_TOLERANCE = 1e-12


@kernel(inline="always")
def _is_spherical_top(inv_inertia):
    low = min(inv_inertia[0], min(inv_inertia[1], inv_inertia[2]))
    high = max(inv_inertia[0], max(inv_inertia[1], inv_inertia[2]))
    return high - low <= SPHERICAL_TOP_TOLERANCE * high


@kernel(inline="always")
def rotate_spherical_top(q, angular_momentum, inv_moment, dt):
    """Exact free rotation of a body with three equal principal moments (a sphere, a
    cube-like superquadric): it turns at the constant omega = L / I about the fixed world
    axis L, so q <- exp(omega dt / 2) (x) q in one step instead of NO_SQUISH's five. The
    half angle x = |omega| dt / 2 enters only as x^2 (rotation.cos_sinc_of_square), so
    the turn takes no root and no division."""
    wx = angular_momentum[0] * inv_moment
    wy = angular_momentum[1] * inv_moment
    wz = angular_momentum[2] * inv_moment
    half_dt = 0.5 * dt
    c, sinc = cos_sinc_of_square((wx * wx + wy * wy + wz * wz) * (half_dt * half_dt))
    s = sinc * half_dt  # sin(x) / |omega|
    ax, ay, az = s * wx, s * wy, s * wz
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = c * w - ax * x - ay * y - az * z
    q[1] = c * x + ax * w + ay * z - az * y
    q[2] = c * y - ax * z + ay * w + az * x
    q[3] = c * z + ax * y - ay * x + az * w
    quat_renormalize(q)


@kernel(inline="always")
def _symmetry_axis(inv_inertia):
    """The principal axis k of a symmetric top (the other two moments equal, to
    SPHERICAL_TOP_TOLERANCE), -1 when there is none (call after _is_spherical_top)."""
    a, b, c = inv_inertia[0], inv_inertia[1], inv_inertia[2]
    if abs(b - c) <= SPHERICAL_TOP_TOLERANCE * max(b, c):
        return 0
    if abs(a - c) <= SPHERICAL_TOP_TOLERANCE * max(a, c):
        return 1
    if abs(a - b) <= SPHERICAL_TOP_TOLERANCE * max(a, b):
        return 2
    return -1


@kernel
def spin_symmetric_top(q, angular_momentum, inv_inertia, axis, dt):
    """The body-axis part of a symmetric top's exact free rotation (moment I_a about
    principal axis `axis`, I_p about the other two: a = b superquadrics, spheroids).
    Its body-frame angular velocity is L_body / I_p + Omega e_axis with
    Omega = L_axis (1 / I_a - 1 / I_p), and L_axis is conserved, so the flow is
    R(t) = exp(t [L / I_p]x) R(0) exp(t Omega [e_axis]x): this spin about the body axis
    (q updated in place), then rotate_spherical_top with I_p. Two turns instead of
    NO_SQUISH's five, with no splitting error. Returns 1 / I_p."""
    inv_perp = inv_inertia[(axis + 1) % 3]
    l0, l1, l2 = quat_rotate_inverse_xyz(q, angular_momentum[0], angular_momentum[1],
                                         angular_momentum[2])
    l_axis = l0 if axis == 0 else (l1 if axis == 1 else l2)
    quat_turn_about_own_axis(q, axis, l_axis * (inv_inertia[axis] - inv_perp) * dt)
    return inv_perp


# The `rotors` argument of first_half: every body a spherical or symmetric top
# (TOPS_ONLY, None: Numba prunes the NO_SQUISH branch, which is then never compiled) or
# any (ANY_ROTOR). A type, not a value, as contact.narrow.PLAIN_ONLY.
TOPS_ONLY = None
ANY_ROTOR = False


def is_top(inv_inertia: np.ndarray, tolerance: float = SPHERICAL_TOP_TOLERANCE) -> np.ndarray:
    """Rows (N, 3) of inverse principal moments with two equal to `tolerance` (relative):
    spherical or symmetric tops, by _symmetry_axis's test."""
    m = np.asarray(inv_inertia, dtype=np.float64).reshape(-1, 3)

    def equal(x, y):
        return np.abs(x - y) <= tolerance * np.maximum(x, y)

    return equal(m[:, 1], m[:, 2]) | equal(m[:, 0], m[:, 2]) | equal(m[:, 0], m[:, 1])


def rotor_kinds(shape_inv_inertia: np.ndarray):
    """TOPS_ONLY when every shape (rows of inverse principal moments at unit density) is
    a top, else ANY_ROTOR (for choosing the kernels). A tenth of the kernels' tolerance:
    a body's moments (times its density, rounded) then pass the kernels' own test."""
    tops = is_top(shape_inv_inertia, 0.1 * SPHERICAL_TOP_TOLERANCE)
    return TOPS_ONLY if bool(np.all(tops)) else ANY_ROTOR


@kernel(inline="always")
def rotate_top(q, angular_momentum, inv_inertia, dt, rotors=ANY_ROTOR):
    """One body's free rotation by dt: exact for spherical and symmetric tops, NO_SQUISH
    otherwise (never compiled with rotors = TOPS_ONLY, for a table without
    asymmetric bodies)."""
    if _is_spherical_top(inv_inertia):
        inv_moment = inv_inertia[0]
    else:
        axis = _symmetry_axis(inv_inertia)
        # pruned for TOPS_ONLY, where axis >= 0 for every body (rotor_kinds of their moments)
        if rotors is not None:
            if axis < 0:
                rotate_free(q, angular_momentum, inv_inertia, dt)
                return
        inv_moment = spin_symmetric_top(q, angular_momentum, inv_inertia, axis, dt)
    rotate_spherical_top(q, angular_momentum, inv_moment, dt)


@kernel(inline="always")
def _kick_row(velocity, angular_momentum, force, torque, inv_mass, gravity, dt_kick, b):
    if inv_mass[b] != 0.0:  # frozen bodies: neither forces nor gravity move them
        for k in range(3):
            velocity[b, k] += (force[b, k] * inv_mass[b] + gravity[k]) * dt_kick
            angular_momentum[b, k] += torque[b, k] * dt_kick


@kernel(inline="always")
def _drift_row(position, velocity, quaternion, angular_momentum, inv_inertia, inv_mass, dt,
               b, rotors):
    if inv_mass[b] != 0.0:  # frozen bodies stay put
        for k in range(3):
            position[b, k] += velocity[b, k] * dt
        rotate_top(quaternion[b], angular_momentum[b], inv_inertia[b], dt, rotors)


@kernel
def kick(velocity, angular_momentum, force, torque, inv_mass, gravity, dt_kick):
    """Half-step kick over all rows: v += (F/m + g) dt_kick, L += torque dt_kick.

    Bodies with inv_mass == 0 are frozen: neither forces nor gravity move them."""
    for b in range(velocity.shape[0]):
        _kick_row(velocity, angular_momentum, force, torque, inv_mass, gravity, dt_kick, b)


@kernel
def drift_rotate(position, velocity, quaternion, angular_momentum, inv_inertia, inv_mass,
                 dt):
    """Full-step drift x += v dt and free rotation of q_p over all rows (frozen bodies,
    inv_mass == 0, stay put)."""
    for b in range(position.shape[0]):
        _drift_row(position, velocity, quaternion, angular_momentum, inv_inertia, inv_mass,
                   dt, b, ANY_ROTOR)


@kernel(inline="always")
def angular_velocity_from_momentum(q, angular_momentum, inv_inertia, out):
    """World angular velocity omega = R diag(1/I) R^T L of one body (out may be
    angular_momentum)."""
    l0, l1, l2 = quat_rotate_inverse_xyz(q, angular_momentum[0], angular_momentum[1],
                                         angular_momentum[2])
    out[0], out[1], out[2] = quat_rotate_xyz(q, l0 * inv_inertia[0], l1 * inv_inertia[1],
                                             l2 * inv_inertia[2])


@kernel
def momentum_from_angular_velocity(q, angular_velocity, inv_inertia, out):
    """World angular momentum L = R diag(I) R^T omega of one body."""
    w0, w1, w2 = quat_rotate_inverse_xyz(q, angular_velocity[0], angular_velocity[1],
                                         angular_velocity[2])
    out[0], out[1], out[2] = quat_rotate_xyz(q, w0 / inv_inertia[0], w1 / inv_inertia[1],
                                             w2 / inv_inertia[2])


@kernel
def angular_velocities(quaternion, angular_momentum, inv_inertia, out):
    """World angular velocities of all rows (for contact forces and output)."""
    for b in range(quaternion.shape[0]):
        angular_velocity_from_momentum(quaternion[b], angular_momentum[b], inv_inertia[b],
                                       out[b])


@kernel
def angular_momenta(quaternion, angular_velocity, inv_inertia, out):
    """World angular momenta of all rows from world angular velocities (scene input)."""
    for b in range(quaternion.shape[0]):
        momentum_from_angular_velocity(quaternion[b], angular_velocity[b], inv_inertia[b],
                                       out[b])


@kernel
def rotational_energy(q, angular_momentum, inv_inertia):
    """T = sum_k L_k^2 / (2 I_k) with L in the principal frame."""
    l0, l1, l2 = quat_rotate_inverse_xyz(q, angular_momentum[0], angular_momentum[1],
                                         angular_momentum[2])
    return 0.5 * (l0 * l0 * inv_inertia[0] + l1 * l1 * inv_inertia[1]
                  + l2 * l2 * inv_inertia[2])


@kernel
def owned_energies(n_owned, position, velocity, quaternion, angular_momentum, inv_inertia,
                   mass, gravity, out):
    """Over rows 0..n_owned-1, in one pass: out[0] the number of rows whose position or
    velocity is not finite, out[1] the kinetic energy sum(m v^2 / 2 + rotational_energy)
    and out[2] the gravitational potential -sum(m g . x) [J]. The health check's
    (Simulation.check_health, every CHECK_EVERY steps): its dozen NumPy calls over the
    bodies cost about 0.1 ms on one rank and on two alike."""
    not_finite = 0.0
    kinetic = 0.0
    potential = 0.0
    for b in range(n_owned):
        finite = True
        speed2 = 0.0
        height = 0.0
        for d in range(3):
            if not (math.isfinite(position[b, d]) and math.isfinite(velocity[b, d])):
                finite = False
            speed2 += velocity[b, d] * velocity[b, d]
            height += position[b, d] * gravity[d]
        if not finite:
            not_finite += 1.0
        kinetic += 0.5 * mass[b] * speed2 + rotational_energy(quaternion[b],
                                                              angular_momentum[b],
                                                              inv_inertia[b])
        potential -= mass[b] * height
    out[0] = not_finite
    out[1] = kinetic
    out[2] = potential


@kernel
def own_quaternion(principal_quat, shape_principal_quat, out):
    """Own-frame orientation q = q_p (x) conj(q_a) from the principal one, where q_a
    (ShapeTable.shape_principal_quat) maps the principal axes into the own frame."""
    quat_multiply_conjugate(principal_quat, shape_principal_quat, out)


@kernel
def principal_quaternion(own_quat, shape_principal_quat, out):
    """Principal-frame orientation q_p = q (x) q_a from the own-frame one."""
    quat_multiply(own_quat, shape_principal_quat, out)


@kernel(inline="always")
def _predict_row(quaternion, velocity, angular_momentum, force, torque, inv_mass,
                 inv_inertia, gravity, dt_half, velocity_out, angular_velocity_out, b):
    scale = dt_half if inv_mass[b] != 0.0 else 0.0
    for k in range(3):
        velocity_out[b, k] = velocity[b, k] + scale * (force[b, k] * inv_mass[b] + gravity[k])
        # the predicted momentum, turned in place into the angular velocity below
        angular_velocity_out[b, k] = angular_momentum[b, k] + scale * torque[b, k]
    if _is_spherical_top(inv_inertia[b]):  # omega = L / I: no frame to turn into
        for k in range(3):
            angular_velocity_out[b, k] *= inv_inertia[b, 0]
    else:
        angular_velocity_from_momentum(quaternion[b], angular_velocity_out[b],
                                       inv_inertia[b], angular_velocity_out[b])


@kernel
def predict_velocities(quaternion, velocity, angular_momentum, force, torque, inv_mass,
                       inv_inertia, gravity, dt_half, velocity_out, angular_velocity_out):
    """End-of-step velocities v(t+dt) ~ v(t+dt/2) + dt/2 a(t) and the matching world
    angular velocities, from the forces of the previous evaluation.

    The contact laws are evaluated at x(t+dt), where velocity Verlet only knows the
    half-step velocity; a velocity-dependent force (Hertz damping, Eqs. 15 and 17) fed
    with it is first-order accurate in dt. The prediction makes it second order
    (restitution error at t_c/50, e = 0.1: see benchmarks/bench_timestep.py)."""
    for b in range(velocity.shape[0]):
        _predict_row(quaternion, velocity, angular_momentum, force, torque, inv_mass,
                     inv_inertia, gravity, dt_half, velocity_out, angular_velocity_out, b)


@kernel
def first_half(n, position, velocity, quaternion, angular_momentum, force, torque,
               inv_mass, inv_inertia, gravity, dt, velocity_out, angular_velocity_out,
               rotors):
    """kick(dt/2), drift_rotate(dt) and predict_velocities(dt/2) of rows 0 .. n-1 in one
    pass, each row's data touched once: the same arithmetic as the three loops. rotors:
    rotor_kinds of the bodies' moments (TOPS_ONLY compiles no NO_SQUISH rotor)."""
    for b in range(n):
        _kick_row(velocity, angular_momentum, force, torque, inv_mass, gravity, 0.5 * dt, b)
        _drift_row(position, velocity, quaternion, angular_momentum, inv_inertia, inv_mass,
                   dt, b, rotors)
        _predict_row(quaternion, velocity, angular_momentum, force, torque, inv_mass,
                     inv_inertia, gravity, 0.5 * dt, velocity_out, angular_velocity_out, b)
