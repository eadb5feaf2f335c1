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
removes the unused branches. The contact sweeps (forces.sweep) inline ``_pair_force``
with the scene's with_tangential / with_rolling flags as runtime booleans: a term the
scene lacks costs one branch per contact (bench_specialise: 1 - 6 % for the rolling law).
"""
import numpy as np

from pardem.jit import kernel
from pardem.forces.effective import (effective_mass, effective_modulus,
                                     effective_radius, slip_ratio)
from pardem.forces.normal import normal_force
from pardem.forces.rolling import rolling_torque
from pardem.forces.tangential import (advance_history, max_tangential_displacement,
                                      project_history, tangential_force)

EFF_E_STAR, EFF_R_STAR, EFF_M_STAR = 0, 1, 2
INT_C_N, INT_C_T, INT_MU_S, INT_MU_R, INT_SLIP_RATIO = 0, 1, 2, 3, 4


def effective_parameters(e_i, nu_i, r_i, m_i, e_j, nu_j, r_j, m_j):
    """[E*, R*, m*] of a pair; a rigid wall j has e_j = r_j = m_j = inf."""
    return np.array([effective_modulus(e_i, nu_i, e_j, nu_j), effective_radius(r_i, r_j),
                     effective_mass(m_i, m_j)], dtype=np.float64)


def interaction_parameters(c_n, c_t, mu_s, mu_r, e_i, nu_i, e_j, nu_j):
    """[C_n, C_t, mu_s, mu_r, E*/(4 G*)] of a pair of materials."""
    return np.array([c_n, c_t, mu_s, mu_r, slip_ratio(e_i, nu_i, e_j, nu_j)],
                    dtype=np.float64)


@kernel(inline="always")
def _pair_force(delta, normal, point, x_i, v_i, w_i, x_j, v_j, w_j, effective,
                interaction, history, dt, clip_attraction, force_i, torque_i, torque_j,
                with_tangential, with_rolling):
    """Shared body of the pair kernels; returns (f_n, F_n^e): the applied normal force
    and its elastic part."""
    nx, ny, nz = normal[0], normal[1], normal[2]
    rix, riy, riz = point[0] - x_i[0], point[1] - x_i[1], point[2] - x_i[2]
    rjx, rjy, rjz = point[0] - x_j[0], point[1] - x_j[1], point[2] - x_j[2]
    vx = (v_j[0] + w_j[1] * rjz - w_j[2] * rjy) - (v_i[0] + w_i[1] * riz - w_i[2] * riy)
    vy = (v_j[1] + w_j[2] * rjx - w_j[0] * rjz) - (v_i[1] + w_i[2] * rix - w_i[0] * riz)
    vz = (v_j[2] + w_j[0] * rjy - w_j[1] * rjx) - (v_i[2] + w_i[0] * riy - w_i[1] * rix)
    v_n = vx * nx + vy * ny + vz * nz
    m_star = effective[EFF_M_STAR]
    f_n, f_n_elastic = normal_force(delta, v_n, effective[EFF_E_STAR],
                                    effective[EFF_R_STAR], m_star, interaction[INT_C_N],
                                    clip_attraction)
    fx, fy, fz = f_n * nx, f_n * ny, f_n * nz  # force on j
    if with_tangential:
        vtx, vty, vtz = vx - v_n * nx, vy - v_n * ny, vz - v_n * nz
        mu_s = interaction[INT_MU_S]
        delta_t_max = max_tangential_displacement(mu_s, interaction[INT_SLIP_RATIO], delta)
        project_history(history, normal)
        length = advance_history(history, vtx, vty, vtz, dt, delta_t_max)
        ftx, fty, ftz = tangential_force(history, length, vtx, vty, vtz, f_n_elastic, f_n,
                                         m_star, mu_s, interaction[INT_C_T], delta_t_max)
        fx += ftx
        fy += fty
        fz += ftz
    force_i[0], force_i[1], force_i[2] = -fx, -fy, -fz
    # torque about each centre of mass: r x F with F_i = -F_j
    torque_i[0] = -(riy * fz - riz * fy)
    torque_i[1] = -(riz * fx - rix * fz)
    torque_i[2] = -(rix * fy - riy * fx)
    torque_j[0] = rjy * fz - rjz * fy
    torque_j[1] = rjz * fx - rjx * fz
    torque_j[2] = rjx * fy - rjy * fx
    if with_rolling:
        mx, my, mz = rolling_torque(w_j[0] - w_i[0], w_j[1] - w_i[1], w_j[2] - w_i[2],
                                    interaction[INT_MU_R], effective[EFF_R_STAR], abs(f_n))
        torque_j[0] += mx
        torque_j[1] += my
        torque_j[2] += mz
        torque_i[0] -= mx
        torque_i[1] -= my
        torque_i[2] -= mz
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
