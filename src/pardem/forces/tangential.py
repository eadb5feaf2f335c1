"""Tangential contact law: Mindlin-type friction spring with Coulomb cap (seed Eqs. 16-17).

The pair's history delta_t (float64[3], world frame) is the accumulated tangential
displacement of j relative to i, delta_t += v_t dt, stored half a step ahead
(pair.spring_step: each step's tangential v_rel drives it dt/2 before the force and
dt/2 after, second order in dt). Each step it is first turned into the current tangent
plane (projected, then
rescaled to its previous length) and, after the increment, capped at
delta_t,max = mu_s * s * delta_n with s = E* / (4 G*) ((2 - nu) / [2 (1 - nu)] for
equal materials; the seed's delta_n in a denominator is a typesetting error). Capping
the stored length (not only the min() in the force) is what makes the contact slide:
after a reversal the spring unloads from the sliding limit instead of from an
unbounded length.

With z = |delta_t| / delta_t,max and t = delta_t / |delta_t| the force on j is

    F_t = -mu_s |F_n^e| (1 - (1 - z)^(3/2)) t - C_t sqrt(6 mu_s m* |F_n^e| sqrt(1 - z)
          / delta_t,max) v_t

and the total is capped at Coulomb's |F_t| <= mu_s |f_n| with f_n the applied normal
force. The force on i is -F_t.
"""
import numpy as np

from pardem.jit import kernel


@kernel(inline="always")
def max_tangential_displacement(mu_s, slip_ratio, delta_n):
    """delta_t,max = mu_s s delta_n, s = E* / (4 G*) (effective.slip_ratio)."""
    return mu_s * slip_ratio * delta_n


# Below this (h . n)^2 / |h|^2 (the normal turned by less than 0.01 rad since the spring
# was stored: every step of a contact but its first few) projected_history rescales by a
# series; its truncation error, 35/128 a^4, is below 3e-17.
SMALL_TILT = 1e-4


@kernel(inline="always")
def projected_history(h_x, h_y, h_z, n_x, n_y, n_z):
    """delta_t turned into the plane normal to the (unit) current normal n, keeping its
    length; a history parallel to the normal has no tangent direction and becomes zero.

    The rescale |h| / |h_t| = (1 - a)^(-1/2), a = (h . n)^2 / |h|^2, is the series
    1 + a/2 + 3a^2/8 + 5a^3/16 for a < SMALL_TILT: 1 / |h|^2 depends on the stored spring
    only, so no division or root waits on this step's normal (the law is latency-bound,
    tangential_force). Scalars in and out, so that the contact sweeps can evaluate many
    contacts in one SIMD loop (forces.sweep)."""
    length2 = h_x * h_x + h_y * h_y + h_z * h_z
    inverse_length2 = 1.0 / length2 if length2 > 0.0 else 0.0
    along = h_x * n_x + h_y * n_y + h_z * n_z
    t_x = h_x - along * n_x
    t_y = h_y - along * n_y
    t_z = h_z - along * n_z
    tilt = along * along * inverse_length2
    if tilt < SMALL_TILT:
        scale = 1.0 + tilt * (0.5 + tilt * (0.375 + tilt * 0.3125))
    else:
        projected2 = t_x * t_x + t_y * t_y + t_z * t_z
        scale = np.sqrt(length2 / projected2) if projected2 > 0.0 else 0.0
    return t_x * scale, t_y * scale, t_z * scale


@kernel(inline="always")
def advanced_history(h_x, h_y, h_z, vt_x, vt_y, vt_z, dt, delta_t_max):
    """delta_t + v_t dt (seed, below Eq. 17), capped at |delta_t| <= delta_t,max; returns
    (x, y, z, |delta_t|)."""
    h_x += vt_x * dt
    h_y += vt_y * dt
    h_z += vt_z * dt
    length = np.sqrt(h_x * h_x + h_y * h_y + h_z * h_z)
    if length > delta_t_max:
        scale = delta_t_max / length
        h_x *= scale
        h_y *= scale
        h_z *= scale
        length = delta_t_max
    return h_x, h_y, h_z, length


@kernel(inline="always")
def tangential_force(h_x, h_y, h_z, history_length, vt_x, vt_y, vt_z, elastic_normal,
                     total_normal, m_star, mu_s, c_t, delta_t_max):
    """Tangential force on j (Eqs. 16-17 as in the module docstring) as (fx, fy, fz);
    (h_x, h_y, h_z): delta_t, of length history_length.

    Written for latency: one contact's law is a chain of divisions and square roots
    that cannot overlap (benchmarks/README.md, "Fused steps"), so the reciprocals come
    first, off the chain, and the Coulomb cap compares squares. The sweeps evaluate it
    on batches of contacts in one vectorised loop (forces.batch)."""
    if delta_t_max <= 0.0:
        return 0.0, 0.0, 0.0
    inverse_max = 1.0 / delta_t_max
    inverse_length = 1.0 / history_length if history_length > 0.0 else 0.0
    # 1 - z, exactly 0 for a capped (sliding) spring: length * (1 / max) may round below 1
    remaining = (max(1.0 - history_length * inverse_max, 0.0)
                 if history_length < delta_t_max else 0.0)
    root = np.sqrt(remaining)
    scale = -mu_s * elastic_normal * (1.0 - remaining * root) * inverse_length
    damping = c_t * np.sqrt(6.0 * mu_s * m_star * elastic_normal * root * inverse_max)
    fx = scale * h_x - damping * vt_x
    fy = scale * h_y - damping * vt_y
    fz = scale * h_z - damping * vt_z
    magnitude2 = fx * fx + fy * fy + fz * fz
    limit = mu_s * abs(total_normal)
    cap = limit / np.sqrt(magnitude2) if magnitude2 > limit * limit else 1.0
    return fx * cap, fy * cap, fz * cap
