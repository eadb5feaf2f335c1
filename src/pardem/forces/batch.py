"""Contact laws in batches: the touching contacts a sweep finds are queued, BATCH at a
time, as columns of a structure-of-arrays queue; each batch's laws (seed Eqs. 14-17,
forces.pair.contact_law) then run in one loop that LLVM vectorises (four contacts per
AVX2 square root or division), and the sweep accumulates the forces in queue order.

Why: one contact's laws are a chain of about ten square roots and divisions, each
waiting on the one before (forces.tangential), and a contact's whole loop body is too
long for the processor to overlap two of them. Side by side, the same laws cost
8 ns a contact in the batched loop against 26 ns one at a time (benchmarks/README.md,
"Batched contact laws").

The queue holds each contact's inputs (overlap, normal, v_rel, tangential history,
[E*, R*, m*], [C_n, C_t, mu_s, s]), the lever arms the torques need, and after
`evaluate_queue` its outputs. The arithmetic is contact_law's, whatever the batch, so
forces are the same bit for bit as one contact at a time (forces.pair._pair_force).
"""
from pardem.forces.pair import (INT_C_N, INT_C_T, INT_MU_R, INT_MU_S, INT_SLIP_RATIO,
                                contact_law, contact_torques, relative_velocity)
from pardem.jit import kernel

# Contacts per batch: the queue's QUEUE_ROWS (29) rows of BATCH float64, 15 KB, stay in
# the 32 KB L1 data cache.
BATCH = 64

# Rows of the float queue (QUEUE_ROWS, BATCH): inputs, ...
Q_DELTA = 0
Q_NX, Q_NY, Q_NZ = 1, 2, 3
Q_VX, Q_VY, Q_VZ = 4, 5, 6               # v_rel at the contact point
Q_HX, Q_HY, Q_HZ = 7, 8, 9               # tangential history; evaluate_queue: the new one
Q_E_STAR, Q_R_STAR, Q_M_STAR = 10, 11, 12
Q_C_N, Q_C_T, Q_MU_S, Q_SLIP_RATIO, Q_MU_R = 13, 14, 15, 16, 17
Q_RIX, Q_RIY, Q_RIZ, Q_RJX, Q_RJY, Q_RJZ = 18, 19, 20, 21, 22, 23  # lever arms
# ... and outputs of evaluate_queue
Q_FN, Q_FN_ELASTIC = 24, 25              # applied normal force, its elastic part
Q_FX, Q_FY, Q_FZ = 26, 27, 28            # total force on j
QUEUE_ROWS = 29


@kernel(inline="always")
def queue_contact(queue, column, overlap, normal, point, x_i, v_i, w_i, x_j, v_j, w_j,
                  e_star, r_star, m_star, interaction, history):
    """Queue one touching contact as `column`: its inputs, as _pair_force takes them
    (its effective E*, R*, m*; interaction [C_n, C_t, mu_s, mu_r, s]; history its row)."""
    rix, riy, riz, rjx, rjy, rjz, vx, vy, vz = relative_velocity(point, x_i, v_i, w_i,
                                                                 x_j, v_j, w_j)
    queue[Q_DELTA * BATCH + column] = overlap
    queue[Q_NX * BATCH + column] = normal[0]
    queue[Q_NY * BATCH + column] = normal[1]
    queue[Q_NZ * BATCH + column] = normal[2]
    queue[Q_VX * BATCH + column] = vx
    queue[Q_VY * BATCH + column] = vy
    queue[Q_VZ * BATCH + column] = vz
    queue[Q_HX * BATCH + column] = history[0]
    queue[Q_HY * BATCH + column] = history[1]
    queue[Q_HZ * BATCH + column] = history[2]
    queue[Q_E_STAR * BATCH + column] = e_star
    queue[Q_R_STAR * BATCH + column] = r_star
    queue[Q_M_STAR * BATCH + column] = m_star
    queue[Q_C_N * BATCH + column] = interaction[INT_C_N]
    queue[Q_C_T * BATCH + column] = interaction[INT_C_T]
    queue[Q_MU_S * BATCH + column] = interaction[INT_MU_S]
    queue[Q_SLIP_RATIO * BATCH + column] = interaction[INT_SLIP_RATIO]
    queue[Q_MU_R * BATCH + column] = interaction[INT_MU_R]
    queue[Q_RIX * BATCH + column] = rix
    queue[Q_RIY * BATCH + column] = riy
    queue[Q_RIZ * BATCH + column] = riz
    queue[Q_RJX * BATCH + column] = rjx
    queue[Q_RJY * BATCH + column] = rjy
    queue[Q_RJZ * BATCH + column] = rjz


@kernel(inline="always")
def _evaluate(queue, n, dt, clip_attraction, with_tangential):
    for c in range(n):
        f_n, f_n_elastic, fx, fy, fz, h_x, h_y, h_z = contact_law(
            queue[Q_DELTA * BATCH + c],
            queue[Q_NX * BATCH + c], queue[Q_NY * BATCH + c], queue[Q_NZ * BATCH + c],
            queue[Q_VX * BATCH + c], queue[Q_VY * BATCH + c], queue[Q_VZ * BATCH + c],
            queue[Q_HX * BATCH + c], queue[Q_HY * BATCH + c], queue[Q_HZ * BATCH + c],
            queue[Q_E_STAR * BATCH + c], queue[Q_R_STAR * BATCH + c],
            queue[Q_M_STAR * BATCH + c], queue[Q_C_N * BATCH + c], queue[Q_C_T * BATCH + c],
            queue[Q_MU_S * BATCH + c], queue[Q_SLIP_RATIO * BATCH + c], dt,
            clip_attraction, with_tangential)
        queue[Q_FN * BATCH + c] = f_n
        queue[Q_FN_ELASTIC * BATCH + c] = f_n_elastic
        queue[Q_FX * BATCH + c] = fx
        queue[Q_FY * BATCH + c] = fy
        queue[Q_FZ * BATCH + c] = fz
        queue[Q_HX * BATCH + c] = h_x
        queue[Q_HY * BATCH + c] = h_y
        queue[Q_HZ * BATCH + c] = h_z


@kernel
def evaluate_queue(queue, n, dt, clip_attraction, with_tangential):
    """The laws of the first n queued contacts (contact_law), outputs into their
    columns. One loop per flag value, each with the flag a constant, so that the loop
    body has no branch on it and vectorises."""
    if with_tangential:
        _evaluate(queue, n, dt, clip_attraction, True)
    else:
        _evaluate(queue, n, dt, clip_attraction, False)


@kernel(inline="always")
def queued_result(queue, c, history, omega_x, omega_y, omega_z, inv_moment_sum, dt,
                  with_tangential, with_rolling):
    """Queued contact c after evaluate_queue: its new tangential history written back
    into `history` (its row; only with the tangential law) and (F, T_i, T_j) as nine
    scalars: the force on j and the torques about the two centres of mass
    (forces.pair.contact_torques; omega = w_j - w_i and inv_moment_sum, the bound of the
    pair's inverse moment that caps it, for the rolling law)."""
    fx, fy, fz = queue[Q_FX * BATCH + c], queue[Q_FY * BATCH + c], queue[Q_FZ * BATCH + c]
    if with_tangential:
        history[0] = queue[Q_HX * BATCH + c]
        history[1] = queue[Q_HY * BATCH + c]
        history[2] = queue[Q_HZ * BATCH + c]
    tix, tiy, tiz, tjx, tjy, tjz = contact_torques(
        queue[Q_RIX * BATCH + c], queue[Q_RIY * BATCH + c], queue[Q_RIZ * BATCH + c],
        queue[Q_RJX * BATCH + c], queue[Q_RJY * BATCH + c], queue[Q_RJZ * BATCH + c],
        fx, fy, fz, omega_x, omega_y, omega_z, queue[Q_MU_R * BATCH + c],
        queue[Q_R_STAR * BATCH + c], queue[Q_FN * BATCH + c], inv_moment_sum, dt,
        with_rolling)
    return fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz
