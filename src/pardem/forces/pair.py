"""Force and torques of one contact between bodies i and j (seed Eqs. 14-18).

Conventions: the unit normal n points from i to j; the overlap delta > 0; the contact
point X is in world coordinates; r_i = X - x_i, r_j = X - x_j;
v_rel = (v_j + w_j x r_j) - (v_i + w_i x r_i) is the velocity of j relative to i at X;
v_n = v_rel . n (< 0 approaching); v_t = v_rel - v_n n; omega_rel = w_j - w_i.

    F_j = f_n n + F_t                 (normal.py, tangential.py; force on j)
    F_i = -F_j
    T_i = r_i x F_i - M_r,  T_j = r_j x F_j + M_r    (rolling.py, M_r acts on j)

so the pair exerts no net force and no net moment about any point. The rolling radius
is R* (R_i against a wall, as in the seed; symmetric in i and j otherwise, so the two
ranks that evaluate a boundary pair agree whatever their order).

Parameter vectors (float64, built once per pair of materials / elements):

    effective   = [E*, R*, m*]                     (EFF_* indices; effective.py)
    interaction = [C_n, C_t, mu_s, mu_r, s]        (INT_* indices; s = E*/(4 G*))

Specialisation: the four public kernels (one contact each, for tests and single-contact
use) differ only in which terms they evaluate and are made from one body,
``_pair_force``, inlined at the Numba IR level with literal True/False flags, so LLVM
removes the unused branches. ``_pair_force`` is three pure scalar functions:
``relative_velocity``, ``contact_law`` (Eqs. 14-17: the force on j and the new history)
and ``contact_torques`` (with Eq. 18). The contact sweeps (forces.sweep) call the same
three on batches of contacts (forces.batch), so their forces are the single-contact
kernels' bit for bit; a term the scene lacks (with_tangential, with_rolling) is not
evaluated (bench_specialise: 1 - 6 % for the rolling law).
"""
import numpy as np

from pardem.jit import kernel
from pardem.forces.effective import (effective_mass, effective_modulus,
                                     effective_radius, slip_ratio)
from pardem.forces.normal import normal_force
from pardem.forces.rolling import rolling_torque
from pardem.forces.tangential import (advanced_history, max_tangential_displacement,
                                      projected_history, tangential_force)

EFF_E_STAR, EFF_R_STAR, EFF_M_STAR = 0, 1, 2
INT_C_N, INT_C_T, INT_MU_S, INT_MU_R, INT_SLIP_RATIO = 0, 1, 2, 3, 4

# The single-contact kernels know no body inertia, so their rolling torque is Eq. 18
# uncapped (rolling.rolling_torque); the sweeps cap it with the bodies' moments.
NO_ROLLING_CAP = 0.0


def effective_parameters(e_i, nu_i, r_i, m_i, e_j, nu_j, r_j, m_j):
    """[E*, R*, m*] of a pair; a rigid wall j has e_j = r_j = m_j = inf."""
    return np.array([effective_modulus(e_i, nu_i, e_j, nu_j), effective_radius(r_i, r_j),
                     effective_mass(m_i, m_j)], dtype=np.float64)


def interaction_parameters(c_n, c_t, mu_s, mu_r, e_i, nu_i, e_j, nu_j):
    """[C_n, C_t, mu_s, mu_r, E*/(4 G*)] of a pair of materials."""
    return np.array([c_n, c_t, mu_s, mu_r, slip_ratio(e_i, nu_i, e_j, nu_j)],
                    dtype=np.float64)


@kernel(inline="always")
def relative_velocity(point, x_i, v_i, w_i, x_j, v_j, w_j):
    """The lever arms r_i = X - x_i, r_j = X - x_j and v_rel, the velocity of j relative
    to i at X: (r_i, r_j, v_rel) as nine scalars."""
    rix, riy, riz = point[0] - x_i[0], point[1] - x_i[1], point[2] - x_i[2]
    rjx, rjy, rjz = point[0] - x_j[0], point[1] - x_j[1], point[2] - x_j[2]
    vx = (v_j[0] + w_j[1] * rjz - w_j[2] * rjy) - (v_i[0] + w_i[1] * riz - w_i[2] * riy)
    vy = (v_j[1] + w_j[2] * rjx - w_j[0] * rjz) - (v_i[1] + w_i[2] * rix - w_i[0] * riz)
    vz = (v_j[2] + w_j[0] * rjy - w_j[1] * rjx) - (v_i[2] + w_i[0] * riy - w_i[1] * rix)
    return rix, riy, riz, rjx, rjy, rjz, vx, vy, vz


@kernel(inline="always")
def spring_step(h_x, h_y, h_z, delta, v_n, dt):
    """How long this step's tangential v_rel drives the spring before the force is taken:
    dt / 2 on from the stored history (the spring half a step ahead), or at a contact's
    first step (no history) the part of the step the bodies have touched, delta / |v_n|
    of it (at most all).

    v_rel is the end-of-step prediction (the damping needs it), half a step ahead of the
    motion over the step: grown by it x dt the spring integrates first order in dt (an
    oblique impact's sticking rebound 3 - 4 % off at dt = "auto",
    benchmarks/bench_oblique.py). Stored half a step ahead, each step's velocity drives
    it dt / 2 before the force and dt / 2 after, which is the trapezoid of two
    consecutive predictions, the half-step velocity to O(dt^2): second order, as the
    positions are."""
    if h_x * h_x + h_y * h_y + h_z * h_z == 0.0:
        closing = abs(v_n) * dt
        return delta / closing * dt if delta < closing else dt
    return 0.5 * dt


@kernel(inline="always")
def contact_law(delta, nx, ny, nz, vx, vy, vz, h_x, h_y, h_z, e_star, r_star, m_star,
                c_n, c_t, mu_s, slip_ratio, dt, clip_attraction, with_tangential):
    """The force on j of one contact, Eqs. 14-17, from scalars only (so that a sweep can
    evaluate many contacts in one SIMD loop): overlap delta, unit normal n, v_rel,
    tangential history h (the spring half a step ahead: spring_step). Returns (f_n,
    F_n^e, F_x, F_y, F_z, h_x, h_y, h_z): the applied normal force and its elastic part,
    the total force on j and the new history (unchanged without the tangential law)."""
    v_n = vx * nx + vy * ny + vz * nz
    f_n, f_n_elastic = normal_force(delta, v_n, e_star, r_star, m_star, c_n,
                                    clip_attraction)
    fx, fy, fz = f_n * nx, f_n * ny, f_n * nz
    if with_tangential:
        vtx, vty, vtz = vx - v_n * nx, vy - v_n * ny, vz - v_n * nz
        delta_t_max = max_tangential_displacement(mu_s, slip_ratio, delta)
        h_x, h_y, h_z = projected_history(h_x, h_y, h_z, nx, ny, nz)
        driven = spring_step(h_x, h_y, h_z, delta, v_n, dt)
        h_x, h_y, h_z, length = advanced_history(h_x, h_y, h_z, vtx, vty, vtz, driven,
                                                 delta_t_max)
        ftx, fty, ftz = tangential_force(h_x, h_y, h_z, length, vtx, vty, vtz, f_n_elastic,
                                         f_n, m_star, mu_s, c_t, delta_t_max)
        fx += ftx
        fy += fty
        fz += ftz
        half = 0.5 * dt  # stored half a step ahead (uncapped: the next step caps it)
        h_x, h_y, h_z = h_x + vtx * half, h_y + vty * half, h_z + vtz * half
    return f_n, f_n_elastic, fx, fy, fz, h_x, h_y, h_z


@kernel(inline="always")
def contact_torques(rix, riy, riz, rjx, rjy, rjz, fx, fy, fz, omega_x, omega_y, omega_z,
                    mu_r, r_star, f_n, inv_moment_sum, dt, with_rolling):
    """Torques about the centres of mass from the force F on j (F_i = -F), plus the
    rolling resistance (Eq. 18) when with_rolling; omega: w_j - w_i; inv_moment_sum
    caps the rolling torque at half of what stops omega within dt
    (rolling.rolling_torque; 0: no cap). Returns (T_i, T_j) as six scalars."""
    tix = -(riy * fz - riz * fy)
    tiy = -(riz * fx - rix * fz)
    tiz = -(rix * fy - riy * fx)
    tjx = rjy * fz - rjz * fy
    tjy = rjz * fx - rjx * fz
    tjz = rjx * fy - rjy * fx
    if with_rolling:
        mx, my, mz = rolling_torque(omega_x, omega_y, omega_z, mu_r, r_star, abs(f_n),
                                    inv_moment_sum, dt)
        tjx += mx
        tjy += my
        tjz += mz
        tix -= mx
        tiy -= my
        tiz -= mz
    return tix, tiy, tiz, tjx, tjy, tjz


@kernel(inline="always")
def _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                interaction, history, dt, clip_attraction, force_i, torque_i, torque_j,
                with_tangential, with_rolling):
    """Shared body of the pair kernels; returns (f_n, F_n^e): the applied normal force
    and its elastic part."""
    rix, riy, riz, rjx, rjy, rjz, vx, vy, vz = relative_velocity(point, x_i, v_i, w_i,
                                                                 x_j, v_j, w_j)
    f_n, f_n_elastic, fx, fy, fz, h_x, h_y, h_z = contact_law(
        delta, normal[0], normal[1], normal[2], vx, vy, vz, history[0], history[1],
        history[2], effective[EFF_E_STAR], effective[EFF_R_STAR], effective[EFF_M_STAR],
        interaction[INT_C_N], interaction[INT_C_T], interaction[INT_MU_S],
        interaction[INT_SLIP_RATIO], dt, clip_attraction, with_tangential)
    if with_tangential:
        history[0], history[1], history[2] = h_x, h_y, h_z
    force_i[0], force_i[1], force_i[2] = -fx, -fy, -fz
    (torque_i[0], torque_i[1], torque_i[2], torque_j[0], torque_j[1],
     torque_j[2]) = contact_torques(rix, riy, riz, rjx, rjy, rjz, fx, fy, fz,
                                    w_j[0] - w_i[0], w_j[1] - w_i[1], w_j[2] - w_i[2],
                                    interaction[INT_MU_R], effective[EFF_R_STAR], f_n,
                                    NO_ROLLING_CAP, dt, with_rolling)
    return f_n, f_n_elastic


@kernel
def pair_force_normal(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                      interaction, history, dt, clip_attraction, force_i, torque_i,
                      torque_j):
    """Normal force only (Eqs. 14-15); history untouched. Writes force_i, torque_i,
    torque_j (about the centres of mass) and returns f_n."""
    return _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                       interaction, history, dt, clip_attraction, force_i, torque_i,
                       torque_j, False, False)[0]


@kernel
def pair_force_friction(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                        interaction, history, dt, clip_attraction, force_i, torque_i,
                        torque_j):
    """Normal and tangential forces (Eqs. 14-17); history updated in place."""
    return _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                       interaction, history, dt, clip_attraction, force_i, torque_i,
                       torque_j, True, False)[0]


@kernel
def pair_force_rolling(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                       interaction, history, dt, clip_attraction, force_i, torque_i,
                       torque_j):
    """Normal force and rolling resistance, no friction (Eqs. 14, 15, 18)."""
    return _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                       interaction, history, dt, clip_attraction, force_i, torque_i,
                       torque_j, False, True)[0]


@kernel
def pair_force_full(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                    interaction, history, dt, clip_attraction, force_i, torque_i,
                    torque_j):
    """All terms (Eqs. 14-18); history updated in place."""
    return _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                       interaction, history, dt, clip_attraction, force_i, torque_i,
                       torque_j, True, True)[0]
