"""Unit-quaternion helpers for the rigid-body integrator.

Quaternions are (w, x, y, z), scalar first, and rotate a frame into the world:
a vector v given in the frame is R(q) v in the world. Results are written into
caller-owned arrays so that per-body loops allocate nothing; every function tolerates
``out`` being the same array as an input.
"""
import numpy as np

from pardem.jit import kernel


@kernel(inline="always")
def quat_multiply(a, b, out):
    """Hamilton product out = a (x) b: rotating by b first, then by a."""
    w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    out[0] = w
    out[1] = x
    out[2] = y
    out[3] = z


@kernel(inline="always")
def quat_multiply_conjugate(a, b, out):
    """out = a (x) conj(b), e.g. the own-frame quaternion from the principal one."""
    w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    x = -a[0] * b[1] + a[1] * b[0] - a[2] * b[3] + a[3] * b[2]
    y = -a[0] * b[2] + a[1] * b[3] + a[2] * b[0] - a[3] * b[1]
    z = -a[0] * b[3] - a[1] * b[2] + a[2] * b[1] + a[3] * b[0]
    out[0] = w
    out[1] = x
    out[2] = y
    out[3] = z


@kernel(inline="always")
def quat_normalize(q):
    """Scale q to unit length in place (removes round-off drift)."""
    inv_norm = 1.0 / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q[0] *= inv_norm
    q[1] *= inv_norm
    q[2] *= inv_norm
    q[3] *= inv_norm


# Beyond this |q|^2 - 1, quat_renormalize divides by the norm.
RENORMALIZE_TOLERANCE = 1e-8


@kernel(inline="always")
def quat_renormalize(q):
    """quat_normalize for a q that is a unit quaternion to round-off (as after exact
    turns): one Newton step for 1 / |q|, q *= (3 - |q|^2) / 2, leaves | |q|^2 - 1 | at
    O((|q|^2 - 1)^2), i.e. at round-off, with no root or division."""
    norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    if abs(norm2 - 1.0) > RENORMALIZE_TOLERANCE:
        quat_normalize(q)
        return
    scale = 0.5 * (3.0 - norm2)
    q[0] *= scale
    q[1] *= scale
    q[2] *= scale
    q[3] *= scale


@kernel(inline="always")
def quat_rotate_xyz(q, vx, vy, vz):
    """R(q) (vx, vy, vz) as a tuple; v' = v + 2 w (u x v) + 2 u x (u x v), u = q_vec."""
    w, ux, uy, uz = q[0], q[1], q[2], q[3]
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (vx + w * tx + (uy * tz - uz * ty),
            vy + w * ty + (uz * tx - ux * tz),
            vz + w * tz + (ux * ty - uy * tx))


@kernel(inline="always")
def quat_rotate_inverse_xyz(q, vx, vy, vz):
    """R(q)^T (vx, vy, vz) as a tuple: a world vector expressed in the rotated frame."""
    w, ux, uy, uz = q[0], -q[1], -q[2], -q[3]
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (vx + w * tx + (uy * tz - uz * ty),
            vy + w * ty + (uz * tx - ux * tz),
            vz + w * tz + (ux * ty - uy * tx))


@kernel
def quat_rotate(q, v, out):
    """out = R(q) v."""
    out[0], out[1], out[2] = quat_rotate_xyz(q, v[0], v[1], v[2])


@kernel
def quat_rotate_inverse(q, v, out):
    """out = R(q)^T v."""
    out[0], out[1], out[2] = quat_rotate_inverse_xyz(q, v[0], v[1], v[2])


# Below this angle [rad] cos_sin takes the Taylor polynomials: a step turns a grain by
# |omega| dt, about 1e-4 rad in a pour, so the library calls are the rare case.
SMALL_ANGLE = 2.0 ** -5


@kernel(inline="always")
def _cos_sinc_polynomials(a2):
    """cos(x) and sin(x) / x from a2 = x^2, |x| <= SMALL_ANGLE: the Taylor polynomials
    to degree 8 in x (cos_sin's error bounds)."""
    cosine = 1.0 - 0.5 * a2 * (1.0 - a2 * (1.0 / 12.0) * (1.0 - a2 * (1.0 / 30.0) * (
        1.0 - a2 * (1.0 / 56.0))))
    sinc = 1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0) * (
        1.0 - a2 * (1.0 / 42.0) * (1.0 - a2 * (1.0 / 72.0))))
    return cosine, sinc


@kernel(inline="always")
def cos_sin(angle):
    """(cos(angle), sin(angle)). For |angle| <= SMALL_ANGLE the Taylor polynomials to
    degree 8 and 9, whose truncation errors (< angle^10 / 10! and, relative,
    angle^10 / 11!: below 3e-22) are far under a double's rounding, so they agree with
    np.cos / np.sin to an ulp (tests/dynamics/test_rotation.py) at a fraction of the cost
    of two library calls."""
    if abs(angle) > SMALL_ANGLE:
        return np.cos(angle), np.sin(angle)
    cosine, sinc = _cos_sinc_polynomials(angle * angle)
    return cosine, angle * sinc


@kernel(inline="always")
def cos_sinc_of_square(angle2):
    """(cos(x), sin(x) / x) from angle2 = x^2 >= 0: for x <= SMALL_ANGLE cos_sin's
    polynomials, sin's divided by x, so neither x nor the division is needed (a
    spherical top's turn then takes no root: the longest link of the integrator's chain
    of operations); beyond, the library's values."""
    if angle2 > SMALL_ANGLE * SMALL_ANGLE:
        angle = np.sqrt(angle2)
        return np.cos(angle), np.sin(angle) / angle
    return _cos_sinc_polynomials(angle2)


@kernel
def quat_turn_about_own_axis(q, axis, angle):
    """q <- q (x) (cos(angle/2), sin(angle/2) e_axis): turn the frame by angle about its
    own axis ``axis`` (0, 1 or 2), in place."""
    c, s = cos_sin(0.5 * angle)
    w, x, y, z = q[0], q[1], q[2], q[3]
    if axis == 0:
        q[0] = c * w - s * x
        q[1] = c * x + s * w
        q[2] = c * y + s * z
        q[3] = c * z - s * y
    elif axis == 1:
        q[0] = c * w - s * y
        q[1] = c * x - s * z
        q[2] = c * y + s * w
        q[3] = c * z + s * x
    else:
        q[0] = c * w - s * z
        q[1] = c * x + s * y
        q[2] = c * y - s * x
        q[3] = c * z + s * w
