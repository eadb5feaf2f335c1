"""Loop kernels of one force evaluation: every candidate element pair and element-wall
contact of a step, from the OBB pre-check through the midway-point solve (seed Eqs.
12-13) to the contact laws (Eqs. 14-18), accumulated into per-body forces and torques.

One fused pass per step keeps each pair's data in cache and avoids compacting index
arrays between phases. Pairs arrive sorted by their history key (id_i, e_i, id_j, e_j),
so every body receives its contributions in order of partner id: the sums are the
same, bit for bit, whatever rows or ranks the bodies live on.

Bodies are posed by their PRINCIPAL quaternion (dynamics.integrator); the element table
passed here is expressed in the principal frame (simulation.principal_element_table).

Specialisation: the sweeps take the scene's flags (friction, rolling) and skip the
terms a scene does not use. A scene of spheres runs `_sphere_pair_sweep`, which compiles
no Newton solver (stepping.select_advance). Two spheres centred on their bodies skip the
separation budget, the rotations, the box test and the Newton solve (closed form).

Each sweep finds its touching contacts and queues them; their laws run in batches
(forces.batch: one vectorised loop per BATCH contacts), and forces, torques and
histories are accumulated in the pairs' order, so the sums do not depend on the batch.

The sweeps are `pardem.jit.kernel` loops, without reference counting (which made every
array view an atomic operation), called by the step kernels (pardem.stepping), which
allocate their scratch arrays.
"""
import numpy as np

from pardem.contact.history import (AXIS, GAP, LAMBDA, LAMBDA_RATE, TOUCHING, WARM_FRESH,
                                    WARM_POINT, WARM_VALID, WARM_WITH_RATE)
from pardem.contact.narrow import (STATUS_CONVERGED, STATUS_RETRY_CONVERGED, WORK_ROWS,
                                   all_spheres, pose_element, solve_element_pair,
                                   sphere_contact, spheres_apart, to_own_frame)
from pardem.contact.warm_batch import (WARM_BATCH, WB_ITERATIONS, WB_LAM, WB_MIDWAY,
                                       WB_NEW_LAM, WB_NORMAL, WB_OK, WB_OVERLAP, WB_POINT,
                                       WB_X, batchable, queue_warm_pair, solve_warm_batch)
from pardem.contact.obb import NO_AXIS, direction_gap, origin_line_gap, rounded_separating_axis
from pardem.contact.walls import element_wall_contact, sphere_wall_contact
from pardem.forces.batch import (BATCH, Q_DELTA, Q_FN_ELASTIC, evaluate_queue,
                                 queue_contact, queued_result)
from pardem.jit import kernel
from pardem.shapes.kernels import support_point

# Per-sweep statistics, returned as float64[N_STATS].
STAT_CONTACTS = 0          # touching element pairs (or element-wall contacts)
STAT_FAILURES = 1          # solves that needed a fallback (not converged at tolerance)
STAT_ITERATIONS = 2        # Newton iterations summed over all solves
STAT_SOLVES = 3            # narrow-phase solves (pairs that passed the OBB test)
STAT_MAX_OVERLAP_RATIO = 4  # largest overlap / smaller equal-volume radius
STAT_WORST_I = 5           # row of body i of that pair (-1 none)
STAT_WORST_J = 6           # row of body j (or wall index for walls)
STAT_ELASTIC_ENERGY = 7    # sum of the Hertz potentials 8/15 E* sqrt(R*) delta^(5/2)
STAT_FAILED_I = 8          # rows of the first pair whose solve failed (-1 none)
STAT_FAILED_J = 9
# The closing-speed bound uses the step's end velocities; this factor covers their change
# within the step, so a skipped pair can never have started to touch.
GAP_SAFETY = 1.5
STAT_SKIPPED = 10          # pairs skipped on their separation budget
STAT_BATCHED = 11          # solves finished in a warm batch (contact.warm_batch)
N_STATS = 12


@kernel(inline="always")
def _closing_speed_bound(velocity, angular_velocity, bi, bj, reach_i, reach_j):
    """The fastest two elements can approach: |v_i - v_j| + |w_i| reach_i + |w_j| reach_j
    (reach: the element's farthest surface point from its body's centre of mass)."""
    dv = 0.0
    wi = 0.0
    wj = 0.0
    for d in range(3):
        diff = velocity[bi, d] - velocity[bj, d]
        dv += diff * diff
        wi += angular_velocity[bi, d] * angular_velocity[bi, d]
        wj += angular_velocity[bj, d] * angular_velocity[bj, d]
    return np.sqrt(dv) + np.sqrt(wi) * reach_i + np.sqrt(wj) * reach_j


@kernel(inline="always")
def reset_stats(stats):
    """Counters before a sweep: zeros, no worst or failed pair (-1)."""
    for k in range(N_STATS):
        stats[k] = 0.0
    stats[STAT_WORST_I] = stats[STAT_WORST_J] = -1.0
    stats[STAT_FAILED_I] = stats[STAT_FAILED_J] = -1.0


def new_stats() -> np.ndarray:
    stats = np.empty(N_STATS)
    reset_stats(stats)
    return stats


@kernel(inline="always")
def _clear_tangential(history_floats, k):
    history_floats[k, 0] = 0.0
    history_floats[k, 1] = 0.0
    history_floats[k, 2] = 0.0


@kernel(inline="always")
def _set_apart(history_floats, history_ints, k, gap):
    """Pair k found apart by at least gap: not touching, no tangential spring, gap as its
    separation budget."""
    history_ints[k, TOUCHING] = 0
    _clear_tangential(history_floats, k)
    history_floats[k, GAP] = gap


@kernel(inline="always")
def _still_apart(history_floats, k, velocity, angular_velocity, bi, bj, reach_i, reach_j,
                 dt):
    """Spend pair k's separation budget (history GAP, a proven lower bound of its gap)
    on this step's fastest possible approach; True while some is left, i.e. the pair is
    still provably apart. An exhausted budget is reset to 0."""
    if history_floats[k, GAP] <= 0.0:
        return False
    history_floats[k, GAP] -= GAP_SAFETY * dt * _closing_speed_bound(
        velocity, angular_velocity, bi, bj, reach_i, reach_j)
    if history_floats[k, GAP] > 0.0:
        return True
    history_floats[k, GAP] = 0.0
    return False


@kernel(inline="always")
def _forget_rate(history_ints, k):
    """Pair k was not solved this step: its stored point is no longer the last step's."""
    if history_ints[k, WARM_VALID] > WARM_POINT:
        history_ints[k, WARM_VALID] = WARM_POINT


@kernel(inline="always")
def _warm_start(history_floats, history_ints, k, position_i, body_rot_i, midway,
                extrapolate):
    """Pair k's warm start: the stored midway point (body i's frame) to world in midway,
    and the multiplier returned; both moved on by the last step's change when it is
    known (WARM_WITH_RATE) and extrapolate is set. The linear extrapolation leaves a
    start error of second order in the step, so a contact in steady motion converges in
    one Newton step (benchmarks/README.md, "Extrapolated warm start"). No warm start:
    midway untouched. Columns 3-5 / 8-10 are history.MIDWAY / MIDWAY_RATE."""
    valid = history_ints[k, WARM_VALID]
    if valid == 0:
        return history_floats[k, LAMBDA]
    rate = 1.0 if extrapolate and valid == WARM_WITH_RATE else 0.0
    x = history_floats[k, 3] + rate * history_floats[k, 8]
    y = history_floats[k, 4] + rate * history_floats[k, 9]
    z = history_floats[k, 5] + rate * history_floats[k, 10]
    for d in range(3):
        midway[d] = position_i[d] + body_rot_i[d, 0] * x + body_rot_i[d, 1] * y + body_rot_i[d, 2] * z
    return history_floats[k, LAMBDA] + rate * history_floats[k, LAMBDA_RATE]


@kernel(inline="always")
def _store_warm_start(history_floats, history_ints, k, position_i, body_rot_i, midway, lam,
                      warm_converged):
    """Store pair k's converged midway point (world, to body i's frame) and multiplier;
    after a warm solve from the last step's point that converged without a retry
    (warm_converged), also their change since then, for the next step's extrapolation
    (_warm_start)."""
    x, y, z = to_own_frame(position_i, body_rot_i, midway)
    with_rate = warm_converged and history_ints[k, WARM_VALID] >= WARM_FRESH
    if with_rate:
        history_floats[k, 8] = x - history_floats[k, 3]
        history_floats[k, 9] = y - history_floats[k, 4]
        history_floats[k, 10] = z - history_floats[k, 5]
        history_floats[k, LAMBDA_RATE] = lam - history_floats[k, LAMBDA]
    history_floats[k, 3] = x
    history_floats[k, 4] = y
    history_floats[k, 5] = z
    history_floats[k, LAMBDA] = lam
    history_ints[k, WARM_VALID] = WARM_WITH_RATE if with_rate else WARM_FRESH


@kernel(inline="always")
def _queue_pair(queue, queued, n, k, bi, ei, bj, ej, overlap, normal, point, position,
                velocity, angular_velocity, body_mass, body_material, elem_equal_radius,
                pair_e_star, pair_interaction, history_floats):
    """Queue touching element pair k (row k of the history) as column n for the batched
    laws (forces.batch): E* of its materials, R* of its elements, m* of its bodies, its
    materials' interaction parameters."""
    r_i = elem_equal_radius[ei]
    r_j = elem_equal_radius[ej]
    queued[n] = k
    queue_contact(queue, n, overlap, normal, point, position[bi], velocity[bi],
                  angular_velocity[bi], position[bj], velocity[bj], angular_velocity[bj],
                  pair_e_star[body_material[bi], body_material[bj]], r_i * r_j / (r_i + r_j),
                  body_mass[bi] * body_mass[bj] / (body_mass[bi] + body_mass[bj]),
                  pair_interaction[body_material[bi], body_material[bj]], history_floats[k])


@kernel(inline="always")
def _rolling_inv_moment(inv_mass, inv_inertia, b, with_rolling):
    """Body b's largest inverse principal moment, an upper bound of its inverse moment
    about any axis, for the cap of the rolling torque (forces.rolling.rolling_torque);
    0 for a frozen body (inv_mass = 0: it does not turn) and without the rolling law."""
    if not with_rolling or inv_mass[b] == 0.0:
        return 0.0
    return max(inv_inertia[b, 0], max(inv_inertia[b, 1], inv_inertia[b, 2]))


@kernel
def _flush_pairs(queue, queued, n, pairs, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, n_owned,
                 with_tangential, with_rolling):
    """The laws of the n queued element pairs (forces.batch.evaluate_queue), then their
    forces, torques (forces.pair's conventions: F_i = -F_j), new histories and counters,
    accumulated in queue order (the pairs' order): the sums are those of one contact
    at a time (forces.pair._pair_force), bit for bit. `once` weighs a pair in the counters
    (_pair_sweep)."""
    evaluate_queue(queue, n, dt, clip_attraction, with_tangential)
    for c in range(n):
        k = queued[c]
        bi, ei, bj, ej = pairs[k, 0], pairs[k, 1], pairs[k, 2], pairs[k, 3]
        fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz = queued_result(
            queue, c, history_floats[k], angular_velocity[bj, 0] - angular_velocity[bi, 0],
            angular_velocity[bj, 1] - angular_velocity[bi, 1],
            angular_velocity[bj, 2] - angular_velocity[bi, 2],
            _rolling_inv_moment(inv_mass, inv_inertia, bi, with_rolling)
            + _rolling_inv_moment(inv_mass, inv_inertia, bj, with_rolling), dt,
            with_tangential, with_rolling)
        force[bi, 0] += -fx
        force[bi, 1] += -fy
        force[bi, 2] += -fz
        force[bj, 0] -= -fx
        force[bj, 1] -= -fy
        force[bj, 2] -= -fz
        torque[bi, 0] += tix
        torque[bi, 1] += tiy
        torque[bi, 2] += tiz
        torque[bj, 0] += tjx
        torque[bj, 1] += tjy
        torque[bj, 2] += tjz
        once = 1.0 if bi < n_owned else 0.0
        overlap = queue[Q_DELTA * BATCH + c]
        stats[STAT_CONTACTS] += once
        smaller = min(elem_equal_radius[ei], elem_equal_radius[ej])
        if overlap > stats[STAT_MAX_OVERLAP_RATIO] * smaller:  # divide only for a new worst
            stats[STAT_MAX_OVERLAP_RATIO] = overlap / smaller
            stats[STAT_WORST_I] = bi
            stats[STAT_WORST_J] = bj
        stats[STAT_ELASTIC_ENERGY] += once * 0.4 * queue[Q_FN_ELASTIC * BATCH + c] * overlap


@kernel(inline="always")
def _centred_spheres_apart(position, elem_params, history_floats, history_ints, k, bi, ei,
                           bj, ej):
    """True when pair k, two spheres at their bodies' centres, is certainly apart by its
    squared distance (contact.narrow.spheres_apart: no root); a pair that touched is
    then marked apart, its tangential spring cleared."""
    if not spheres_apart(position[bi], elem_params[ei, 0], position[bj],
                         elem_params[ej, 0]):
        return False
    if history_ints[k, TOUCHING] != 0:
        history_ints[k, TOUCHING] = 0
        _clear_tangential(history_floats, k)
    return True


@kernel(inline="always")
def _one_more_queued(queue, queued, n_queued, pairs, angular_velocity, inv_mass, inv_inertia,
                     elem_equal_radius,
                     history_floats, dt, clip_attraction, force, torque, stats, n_owned,
                     with_tangential, with_rolling):
    """The queue's count after one more pair was queued: a full queue is flushed
    (_flush_pairs) and starts again at 0."""
    if n_queued + 1 < BATCH:
        return n_queued + 1
    _flush_pairs(queue, queued, n_queued + 1, pairs, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, n_owned,
                 with_tangential, with_rolling)
    return 0


@kernel(inline="always")
def _take_solve(row, bi, ei, bj, ej, once, overlap, status, iterations, lam, warm, position,
                body_rot, elem_params, history_floats, history_ints, stats, rot_i, origin_i,
                rot_j, origin_j, midway, normal, own):
    """What a solve of pair row leaves (narrow.solve_element_pair's results): the counters,
    the warm start for the next step, and for a pair found apart its separation budget
    (from the poses in rot_i, origin_i, rot_j, origin_j). Returns True when the pair
    touches.

    Inlined into _finish_warm_batch only. _pair_sweep keeps its own copy of these lines:
    with this helper inlined there too, Numba's code for _pair_sweep skipped the warm
    start's store (its result differed from the same function run as Python; caught by
    test_a_sphere_scene_takes_the_closed_form_kernels_with_the_general_kernels_results)."""
    stats[STAT_SOLVES] += once
    stats[STAT_ITERATIONS] += once * iterations
    converged = status == STATUS_CONVERGED
    if converged or status == STATUS_RETRY_CONVERGED:
        _store_warm_start(history_floats, history_ints, row, position[bi], body_rot[bi],
                          midway, lam, warm & converged)
    else:
        stats[STAT_FAILURES] += once
        if stats[STAT_FAILED_I] < 0.0:
            stats[STAT_FAILED_I] = bi
            stats[STAT_FAILED_J] = bj
        history_ints[row, WARM_VALID] = 0
    touching = overlap > 0.0
    if not touching:
        _set_apart(history_floats, history_ints, row, max(0.0, direction_gap(
            elem_params[ei], origin_i, rot_i, elem_params[ej], origin_j, rot_j,
            normal[0], normal[1], normal[2], own)))
    return touching


@kernel
def _finish_warm_batch(warm_batch, warm_queued, n_warm, pairs, position, body_rot, velocity,
                       angular_velocity, inv_mass, inv_inertia, body_mass, body_material,
                       elem_params, elem_offset,
                       elem_rot, elem_equal_radius, solver_paths, pair_e_star,
                       pair_interaction, history_floats, history_ints, tolerance,
                       max_iterations, morph_steps, distance_min_blockiness, dt,
                       clip_attraction, force, torque, stats, n_owned, with_tangential,
                       with_rolling, work, system, morph, scratch, queue, queued, n_queued):
    """The n_warm queued warm solves (contact.warm_batch, several pairs per SIMD
    instruction), then each pair in queue order as _pair_sweep takes a solve: a lane
    the batch could not finish is solved again by narrow.solve_element_pair from the
    same start, so every result is the scalar solve's. Touching pairs go to the laws'
    queue; returns its new count."""
    rot_i = scratch[0:3]
    rot_j = scratch[3:6]
    origin_i = scratch[6]
    origin_j = scratch[7]
    midway = scratch[9]
    normal = scratch[10]
    point = scratch[11]
    own = scratch[12]
    solve_warm_batch(warm_batch, n_warm, tolerance, max_iterations)
    for c in range(n_warm):
        k = warm_queued[c]
        bi, ei, bj, ej = pairs[k, 0], pairs[k, 1], pairs[k, 2], pairs[k, 3]
        once = 1.0 if bi < n_owned else 0.0
        solved = warm_batch[WB_OK * WARM_BATCH + c] != 0.0
        # runtime values, not literals, for the inlined helpers (see _take_solve)
        warm = history_ints[k, WARM_VALID] != 0  # True: only warm pairs are batched
        overlap = warm_batch[WB_OVERLAP * WARM_BATCH + c]
        status = np.int64(STATUS_CONVERGED)
        iterations = np.int64(warm_batch[WB_ITERATIONS * WARM_BATCH + c])
        lam = warm_batch[WB_NEW_LAM * WARM_BATCH + c]
        for a in range(3):
            midway[a] = warm_batch[(WB_MIDWAY + a) * WARM_BATCH + c]
            normal[a] = warm_batch[(WB_NORMAL + a) * WARM_BATCH + c]
            point[a] = warm_batch[(WB_POINT + a) * WARM_BATCH + c]
        if not solved or overlap <= 0.0:
            # poses for the re-solve or for an apart pair's separation budget
            pose_element(body_rot[bi], position[bi], elem_rot[ei], elem_offset[ei], rot_i,
                         origin_i)
            pose_element(body_rot[bj], position[bj], elem_rot[ej], elem_offset[ej], rot_j,
                         origin_j)
        stats[STAT_BATCHED] += once if solved else 0.0
        if not solved:
            for a in range(3):
                midway[a] = warm_batch[(WB_X + a) * WARM_BATCH + c]
            overlap, status, iterations, lam = solve_element_pair(
                elem_params[ei], origin_i, rot_i, elem_equal_radius[ei],
                elem_params[ej], origin_j, rot_j, elem_equal_radius[ej],
                midway, warm_batch[WB_LAM * WARM_BATCH + c], warm, tolerance,
                max_iterations, morph_steps, distance_min_blockiness, normal, point, work,
                system, morph, solver_paths)
        touching = _take_solve(k, bi, ei, bj, ej, once, overlap, status, iterations, lam,
                               warm, position, body_rot, elem_params, history_floats,
                               history_ints, stats, rot_i, origin_i, rot_j, origin_j,
                               midway, normal, own)
        if not touching:
            continue
        history_ints[k, TOUCHING] = 1
        _queue_pair(queue, queued, n_queued, k, bi, ei, bj, ej, overlap, normal, point,
                    position, velocity, angular_velocity, body_mass, body_material,
                    elem_equal_radius, pair_e_star, pair_interaction, history_floats)
        n_queued = _one_more_queued(queue, queued, n_queued, pairs, angular_velocity, inv_mass,
                                    inv_inertia,
                                    elem_equal_radius, history_floats, dt, clip_attraction,
                                    force, torque, stats, n_owned, with_tangential,
                                    with_rolling)
    return n_queued


PAIR_SCRATCH_ROWS = 13


@kernel
def _pair_sweep(pairs, position, body_rot, velocity, angular_velocity, inv_mass, inv_inertia,
                body_mass,
                body_material, elem_params, elem_offset, elem_rot, elem_equal_radius,
                elem_reach, elem_centred_sphere, solver_paths, use_gap, pair_e_star,
                pair_interaction, history_floats, history_ints, extrapolate, batch_warm,
                tolerance, max_iterations, morph_steps, distance_min_blockiness, dt,
                clip_attraction, force, torque, stats, n_owned, with_tangential,
                with_rolling, work, system, morph, scratch, queue, queued, warm_batch,
                warm_queued):
    """Every candidate element pair of a step (OBB test, midway-point solve, contact laws),
    accumulated into force and torque; with_tangential / with_rolling switch Eqs. 16-17 and
    18 (a scene without a term never evaluates it); inv_mass, inv_inertia (every row)
    bound the rolling torque's cap (_rolling_inv_moment). Rows below n_owned are this rank's
    bodies: a pair is counted in the stats only where its first (lower-id) body is owned,
    so a pair across a slab boundary, evaluated on both ranks, is counted once.
    extrapolate: warm starts moved on by their last step's change (_warm_start).
    solver_paths: contact.narrow.PLAIN_ONLY or SOME_GENERAL (solver_paths of the element
    table; with PLAIN_ONLY the general solver is not compiled). work,
    system, morph: the narrow-phase workspaces, scratch (PAIR_SCRATCH_ROWS, 3): one pair's
    poses and vectors. With batch_warm, the warm solves of contact.warm_batch's pairs
    wait in warm_batch (their rows in warm_queued) and are finished WARM_BATCH at a
    time, and before any other pair can reach the laws' queue, which so stays in the
    pairs' order (_finish_warm_batch)."""
    rot_i = scratch[0:3]
    rot_j = scratch[3:6]
    origin_i = scratch[6]
    origin_j = scratch[7]
    origin_gap = scratch[8]
    midway = scratch[9]
    normal = scratch[10]
    point = scratch[11]
    own = scratch[12]
    n_queued = np.int64(0)  # not the literal 0: a callee typed on it compiles twice
    n_warm = np.int64(0)
    for k in range(pairs.shape[0]):
        bi, ei, bj, ej = pairs[k, 0], pairs[k, 1], pairs[k, 2], pairs[k, 3]
        once = 1.0 if bi < n_owned else 0.0  # weight of this pair in the counters
        centred = elem_centred_sphere[ei] and elem_centred_sphere[ej]
        if centred:
            # two spheres at their bodies' centres: the exact contact in closed form, no
            # rotation, box test or Newton solve, and cheaper than the separation budget
            if _centred_spheres_apart(position, elem_params, history_floats, history_ints,
                                      k, bi, ei, bj, ej):
                continue
        elif use_gap and _still_apart(history_floats, k, velocity, angular_velocity, bi,
                                      bj, elem_reach[ei], elem_reach[ej], dt):
            stats[STAT_SKIPPED] += once  # no geometry this step: an exact skip, not a guess
            _forget_rate(history_ints, k)
            continue
        warm = history_ints[k, WARM_VALID] != 0
        batched = (not centred and batch_warm and warm
                   and batchable(elem_params[ei], elem_params[ej], distance_min_blockiness))
        if n_warm == WARM_BATCH or (n_warm > 0 and not batched):
            # the batch first when it is full, or when this pair may reach the laws'
            # queue on its own (and needs the scratch rows the batch's re-solves use)
            n_queued = _finish_warm_batch(
                warm_batch, warm_queued, n_warm, pairs, position, body_rot, velocity,
                angular_velocity, inv_mass, inv_inertia, body_mass, body_material, elem_params,
                elem_offset,
                elem_rot, elem_equal_radius, solver_paths, pair_e_star, pair_interaction,
                history_floats, history_ints, tolerance, max_iterations, morph_steps,
                distance_min_blockiness, dt, clip_attraction, force, torque, stats,
                n_owned, with_tangential, with_rolling, work, system, morph, scratch,
                queue, queued, n_queued)
            n_warm = 0
        if centred:
            overlap = sphere_contact(position[bi], elem_params[ei, 0], position[bj],
                                     elem_params[ej, 0], normal, point)
            if overlap <= 0.0:
                _set_apart(history_floats, history_ints, k, -overlap)
                continue
        else:
            body_rot_i = body_rot[bi]
            pose_element(body_rot_i, position[bi], elem_rot[ei], elem_offset[ei], rot_i,
                         origin_i)
            pose_element(body_rot[bj], position[bj], elem_rot[ej], elem_offset[ej], rot_j,
                         origin_j)
            # the screens only catch pairs apart: one that touched last step goes
            # straight to the solve (which finds it apart if it has separated)
            if history_ints[k, TOUCHING] == 0:
                for d in range(3):
                    origin_gap[d] = origin_j[d] - origin_i[d]
                axis, axis_bound = rounded_separating_axis(
                    elem_params[ei], rot_i, elem_params[ej], rot_j, origin_gap,
                    history_ints[k, AXIS], 0.0, own)
                history_ints[k, AXIS] = axis
                # the true shapes along the origin line: the second screen and, with the
                # axis's gap, a proven gap (the separation budget)
                gap = origin_line_gap(elem_params[ei], origin_i, rot_i, elem_params[ej],
                                      origin_j, rot_j, own)
                if axis != NO_AXIS or gap > 0.0:
                    _clear_tangential(history_floats, k)
                    history_floats[k, GAP] = max(0.0, gap, axis_bound)
                    _forget_rate(history_ints, k)
                    continue
            lam_start = _warm_start(history_floats, history_ints, k, position[bi],
                                    body_rot_i, midway, extrapolate)
            if batched:
                warm_queued[n_warm] = k
                queue_warm_pair(warm_batch, n_warm, origin_i, rot_i, origin_j, rot_j,
                                midway, lam_start, elem_params[ei], elem_params[ej],
                                min(elem_equal_radius[ei], elem_equal_radius[ej]))
                n_warm += 1
                continue
            overlap, status, iterations, lam = solve_element_pair(
                elem_params[ei], origin_i, rot_i, elem_equal_radius[ei],
                elem_params[ej], origin_j, rot_j, elem_equal_radius[ej],
                midway, lam_start, warm, tolerance, max_iterations, morph_steps,
                distance_min_blockiness, normal, point, work, system, morph, solver_paths)
            stats[STAT_SOLVES] += once
            stats[STAT_ITERATIONS] += once * iterations
            if status != STATUS_CONVERGED and status != STATUS_RETRY_CONVERGED:
                stats[STAT_FAILURES] += once
                if stats[STAT_FAILED_I] < 0.0:
                    stats[STAT_FAILED_I] = bi
                    stats[STAT_FAILED_J] = bj
                history_ints[k, WARM_VALID] = 0
            else:
                _store_warm_start(history_floats, history_ints, k, position[bi], body_rot_i,
                                  midway, lam, warm and status == STATUS_CONVERGED)
            if overlap <= 0.0:
                _set_apart(history_floats, history_ints, k, max(0.0, direction_gap(
                    elem_params[ei], origin_i, rot_i, elem_params[ej], origin_j, rot_j,
                    normal[0], normal[1], normal[2], own)))
                continue
        history_ints[k, TOUCHING] = 1
        _queue_pair(queue, queued, n_queued, k, bi, ei, bj, ej, overlap, normal, point,
                    position, velocity, angular_velocity, body_mass, body_material,
                    elem_equal_radius, pair_e_star, pair_interaction, history_floats)
        n_queued = _one_more_queued(queue, queued, n_queued, pairs, angular_velocity, inv_mass,
                                    inv_inertia,
                                    elem_equal_radius, history_floats, dt, clip_attraction,
                                    force, torque, stats, n_owned, with_tangential,
                                    with_rolling)
    if n_warm > 0:
        n_queued = _finish_warm_batch(
            warm_batch, warm_queued, n_warm, pairs, position, body_rot, velocity,
            angular_velocity, inv_mass, inv_inertia, body_mass, body_material, elem_params,
            elem_offset, elem_rot,
            elem_equal_radius, solver_paths, pair_e_star, pair_interaction, history_floats,
            history_ints, tolerance, max_iterations, morph_steps, distance_min_blockiness,
            dt, clip_attraction, force, torque, stats, n_owned, with_tangential,
            with_rolling, work, system, morph, scratch, queue, queued, n_queued)
    _flush_pairs(queue, queued, n_queued, pairs, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, n_owned,
                 with_tangential, with_rolling)


SPHERE_SCRATCH_ROWS = 7


@kernel
def _sphere_pair_sweep(pairs, position, body_rot, velocity, angular_velocity, inv_mass,
                       inv_inertia, body_mass,
                       body_material, elem_params, elem_offset, elem_rot, elem_equal_radius,
                       elem_reach, elem_centred_sphere, use_gap, pair_e_star,
                       pair_interaction, history_floats, history_ints, dt, clip_attraction,
                       force, torque, stats, n_owned, with_tangential, with_rolling, scratch,
                       queue, queued):
    """_pair_sweep for a scene whose elements are all spheres (clumps of spheres
    included): its budget skip and contact laws, with the closed-form sphere contact in
    place of the screens and the solve, so no Newton solver, box test or support
    function is compiled. The touching pairs' laws run in batches (forces.batch: queue,
    queued), the same forces bit for bit. A sphere off its body's centre is posed as
    _pair_sweep poses it (pose_element): the same forces, bit for bit
    (tests/forces/test_sweep.py); an apart pair's budget is its exact gap."""
    rot_i = scratch[0:3]
    origin_i = scratch[3]
    origin_j = scratch[4]
    normal = scratch[5]
    point = scratch[6]
    n_queued = np.int64(0)  # not the literal 0: a callee typed on it compiles twice
    for k in range(pairs.shape[0]):
        bi, ei, bj, ej = pairs[k, 0], pairs[k, 1], pairs[k, 2], pairs[k, 3]
        once = 1.0 if bi < n_owned else 0.0  # weight of this pair in the counters
        if elem_centred_sphere[ei] and elem_centred_sphere[ej]:
            if _centred_spheres_apart(position, elem_params, history_floats, history_ints,
                                      k, bi, ei, bj, ej):
                continue
            overlap = sphere_contact(position[bi], elem_params[ei, 0], position[bj],
                                     elem_params[ej, 0], normal, point)
        elif use_gap and _still_apart(history_floats, k, velocity, angular_velocity, bi,
                                      bj, elem_reach[ei], elem_reach[ej], dt):
            stats[STAT_SKIPPED] += once  # no geometry this step: an exact skip, not a guess
            continue
        else:
            pose_element(body_rot[bi], position[bi], elem_rot[ei], elem_offset[ei], rot_i,
                         origin_i)
            pose_element(body_rot[bj], position[bj], elem_rot[ej], elem_offset[ej], rot_i,
                         origin_j)
            overlap = sphere_contact(origin_i, elem_params[ei, 0], origin_j,
                                     elem_params[ej, 0], normal, point)
            stats[STAT_SOLVES] += once  # the closed form in place of a solve
        if overlap <= 0.0:
            _set_apart(history_floats, history_ints, k, -overlap)
            continue
        history_ints[k, TOUCHING] = 1
        _queue_pair(queue, queued, n_queued, k, bi, ei, bj, ej, overlap, normal, point,
                    position, velocity, angular_velocity, body_mass, body_material,
                    elem_equal_radius, pair_e_star, pair_interaction, history_floats)
        n_queued = _one_more_queued(queue, queued, n_queued, pairs, angular_velocity, inv_mass,
                                    inv_inertia,
                                    elem_equal_radius, history_floats, dt, clip_attraction,
                                    force, torque, stats, n_owned, with_tangential,
                                    with_rolling)
    _flush_pairs(queue, queued, n_queued, pairs, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, n_owned,
                 with_tangential, with_rolling)


WALL_SCRATCH_ROWS = 8


@kernel
def _flush_walls(queue, queued, n, candidates, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, with_tangential,
                 with_rolling):
    """_flush_pairs for n queued element-wall contacts (candidate rows): the body takes
    F_i = -F and T_i, the wall nothing."""
    evaluate_queue(queue, n, dt, clip_attraction, with_tangential)
    for c in range(n):
        k = queued[c]
        b, e, w = candidates[k, 0], candidates[k, 1], candidates[k, 2]
        # the wall's angular velocity is zero: omega = 0 - w_b, as _pair_force takes it
        fx, fy, fz, tix, tiy, tiz, _, _, _ = queued_result(
            queue, c, history_floats[k], 0.0 - angular_velocity[b, 0],
            0.0 - angular_velocity[b, 1], 0.0 - angular_velocity[b, 2],
            _rolling_inv_moment(inv_mass, inv_inertia, b, with_rolling), dt,
            with_tangential, with_rolling)
        force[b, 0] += -fx
        force[b, 1] += -fy
        force[b, 2] += -fz
        torque[b, 0] += tix
        torque[b, 1] += tiy
        torque[b, 2] += tiz
        overlap = queue[Q_DELTA * BATCH + c]
        stats[STAT_CONTACTS] += 1.0
        ratio = overlap / elem_equal_radius[e]
        if ratio > stats[STAT_MAX_OVERLAP_RATIO]:
            stats[STAT_MAX_OVERLAP_RATIO] = ratio
            stats[STAT_WORST_I] = b
            stats[STAT_WORST_J] = -2.0 - w  # -2 - wall index: tells walls from bodies
        # 8/15 E* sqrt(R*) delta^(5/2)
        stats[STAT_ELASTIC_ENERGY] += 0.4 * queue[Q_FN_ELASTIC * BATCH + c] * overlap


@kernel
def _wall_sweep(candidates, position, body_rot, velocity, angular_velocity, inv_mass,
                inv_inertia, body_mass,
                body_material, elem_params, elem_offset, elem_rot, elem_equal_radius,
                elem_centred_sphere, wall_point, wall_normal, wall_e_star, wall_interaction,
                history_floats, history_ints, dt, clip_attraction, force, torque, stats,
                with_tangential, with_rolling, scratch, queue, queued):
    """Every element-wall candidate of a step (candidates: rows (body row, element,
    wall)), contact laws (in batches, forces.batch) accumulated into force and torque; a
    rigid, immovable flat wall (R* = R_i, m* = m_i, physics.md). with_tangential /
    with_rolling as in _pair_sweep."""
    rot = scratch[0:3]
    origin = scratch[3]
    own_buf = scratch[4]
    normal = scratch[5]
    point = scratch[6]
    still = scratch[7]  # the wall's (zero) velocity and angular velocity
    n_queued = np.int64(0)  # not the literal 0: a callee typed on it compiles twice
    for k in range(candidates.shape[0]):
        b, e, w = candidates[k, 0], candidates[k, 1], candidates[k, 2]
        if elem_centred_sphere[e]:
            # a sphere at its body's centre: the deepest point is c - r m, no rotation
            overlap = sphere_wall_contact(position[b], elem_params[e, 0], wall_point[w],
                                          wall_normal[w], normal, point)
        else:
            pose_element(body_rot[b], position[b], elem_rot[e], elem_offset[e], rot, origin)
            overlap = element_wall_contact(elem_params[e], origin, rot, wall_point[w],
                                           wall_normal[w], own_buf, normal, point)
        if overlap <= 0.0:
            history_ints[k, TOUCHING] = 0
            _clear_tangential(history_floats, k)
            continue
        history_ints[k, TOUCHING] = 1
        # A rigid, immovable flat wall: R* = R_i, m* = m_i (physics.md).
        queued[n_queued] = k
        queue_contact(queue, n_queued, overlap, normal, point, position[b], velocity[b],
                      angular_velocity[b], point, still, still,
                      wall_e_star[w, body_material[b]], elem_equal_radius[e], body_mass[b],
                      wall_interaction[w, body_material[b]], history_floats[k])
        n_queued += 1
        if n_queued == BATCH:
            _flush_walls(queue, queued, n_queued, candidates, angular_velocity, inv_mass,
                         inv_inertia,
                         elem_equal_radius, history_floats, dt, clip_attraction, force,
                         torque, stats, with_tangential, with_rolling)
            n_queued = 0
    _flush_walls(queue, queued, n_queued, candidates, angular_velocity, inv_mass, inv_inertia,
                 elem_equal_radius,
                 history_floats, dt, clip_attraction, force, torque, stats, with_tangential,
                 with_rolling)
