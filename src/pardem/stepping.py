"""Whole steps in one kernel call (design.md "One step").

    kick(dt/2); drift + rotate(dt); predict end-of-step velocities;
    [stop: the neighbour lists must be rebuilt]; forces (pairs, walls); kick(dt/2)

`advance_spheres` / `advance_general` run up to `max_steps` such steps and return early
when some owned body has moved more than skin/2 since the lists were built (before that
step's forces: the caller rebuilds, then resumes the step with START_FINISH) or after a
step whose deepest overlap exceeds the blow-up limit (the caller reports it). On one
rank `Simulation.step` runs the whole stretch between two rebuilds in one call: one
Numba dispatch instead of about ten a step, which in a dense sphere bed was a fifth of
the step (benchmarks/README.md, "Fused steps").

On K ranks (`ghosts` from Domain.bind_ghosts) each first half ends by packing the ghost
refresh message with its header (pardem.parallel.refresh: this rank's wish to rebuild,
its deepest overlap). Where the MPI allows it (pardem.parallel.native) the kernel makes
the step's one Alltoallv itself, unpacks and goes on, so a call runs the whole stretch
between two rebuilds as on one rank; it returns when some rank wants a rebuild (the
caller rebuilds and goes on with START_FINISH). Otherwise the call stops after the
packing; the caller makes the Alltoallv and goes on with START_UNPACK (the ghosts' new
state, then forces, the closing kick and the next first half) or rebuilds. One
collective a step either way.

The two variants are one inlined loop (`_advance`) with a constant that picks the pair
sweep (forces.sweep): Numba drops the other branch inside the inlined body, so the sphere
one never compiles a Newton solver. Both take the same arguments
(`Simulation._kernel_args`).
The arithmetic is the per-phase kernels' (dynamics.integrator, forces.sweep), so the
trajectory is the same bit for bit however the steps are grouped into calls.
"""
import numpy as np

from pardem.contact.broad import moved_beyond
from pardem.contact.narrow import WORK_ROWS, all_spheres
from pardem.contact.warm_batch import WARM_BATCH, WB_ROWS
from pardem.dynamics.integrator import first_half, kick
from pardem.forces.batch import BATCH, QUEUE_ROWS
from pardem.forces.sweep import (PAIR_SCRATCH_ROWS, SPHERE_SCRATCH_ROWS, STAT_FAILURES,
                                 STAT_MAX_OVERLAP_RATIO, WALL_SCRATCH_ROWS, _pair_sweep,
                                 _sphere_pair_sweep, _wall_sweep, reset_stats)
from pardem.jit import kernel
from pardem.parallel.native import NO_NATIVE, alltoallv_doubles
from pardem.parallel.refresh import pack_refresh, read_headers, unpack_refresh
from pardem.shapes.quaternion import quats_to_matrices

# Where a call starts (argument `start`).
START_NEW = 0      # a new step: kick, drift, ...
START_FINISH = 1   # the step in progress after its rebuild or ghost refresh: forces, kick
START_FORCES = 2   # forces at the present state only, no kick, no step (set-up)
START_UNPACK = 3   # K ranks: the step in progress after its refresh message arrived


@kernel(inline="always")
def _begin(bodies, settings):
    (n_owned, position, velocity, quaternion, angular_momentum, force, torque, inv_mass,
     inv_inertia, body_mass, body_material, predicted_velocity, predicted_angular_velocity,
     position_at_build, body_rot) = bodies
    (tolerance, max_iterations, morph_steps, distance_min_blockiness, with_tangential,
     with_rolling, clip_attraction, gravity, dt, half_skin, max_overlap_ratio,
     rotors) = settings
    first_half(n_owned, position, velocity, quaternion, angular_momentum, force, torque,
               inv_mass, inv_inertia, gravity, dt, predicted_velocity,
               predicted_angular_velocity, rotors)
    n = n_owned
    return moved_beyond(position[:n], position_at_build[:n], half_skin)


@kernel
def begin_step(bodies, settings):
    """The first half of a step on the owned rows (integrator.first_half: kick(dt/2),
    drift + rotate(dt), the end-of-step velocity prediction). True when some owned body
    moved more than half_skin since the lists were built. bodies, settings: as for the
    advance kernels."""
    return _begin(bodies, settings)


@kernel(inline="always")
def _wall_forces(bodies, elements, walls, settings, scratch):
    """The wall sweep of a force evaluation (forces.sweep._wall_sweep) on fresh wall
    counters, after the pairs'."""
    (n_owned, position, velocity, quaternion, angular_momentum, force, torque, inv_mass,
     inv_inertia, body_mass, body_material, predicted_velocity, predicted_angular_velocity,
     position_at_build, body_rot) = bodies
    (elem_params, elem_offset, elem_rot, elem_equal_radius, elem_reach,
     elem_centred_sphere, solver_paths) = elements
    (wall_candidates, wall_history_floats, wall_history_ints, wall_point, wall_normal,
     wall_e_star, wall_interaction, wall_stats) = walls
    (tolerance, max_iterations, morph_steps, distance_min_blockiness, with_tangential,
     with_rolling, clip_attraction, gravity, dt, half_skin, max_overlap_ratio,
     rotors) = settings
    work, system, morph, pair_scratch, wall_scratch, queue, queued, warm_batch, warm_queued = scratch
    reset_stats(wall_stats)
    _wall_sweep(wall_candidates, position, body_rot, predicted_velocity,
                predicted_angular_velocity, inv_mass, inv_inertia, body_mass, body_material,
                elem_params,
                elem_offset, elem_rot, elem_equal_radius, elem_centred_sphere, wall_point,
                wall_normal, wall_e_star, wall_interaction, wall_history_floats,
                wall_history_ints, dt, clip_attraction, force, torque, wall_stats,
                with_tangential, with_rolling, wall_scratch, queue, queued)


@kernel
def wall_forces(bodies, elements, walls, settings, scratch):
    """The wall sweep alone, as a force evaluation runs it (_wall_forces): compile_ahead
    compiles it, with the batched laws it shares with the pair sweep, while a helper
    process compiles the solver. Arguments as for the advance kernels."""
    _wall_forces(bodies, elements, walls, settings, scratch)


@kernel(inline="always")
def _forces(bodies, elements, pair_list, walls, settings, scratch, spheres):
    """One force evaluation: zeroed forces and torques of every row (ghosts too: a
    ghost's are discarded), the bodies' rotation matrices (none when body_rot has no
    rows: a scene of centred spheres), fresh counters, the pair sweep (spheres, a
    constant: the closed-form one, which compiles no solver) and the wall sweep."""
    (n_owned, position, velocity, quaternion, angular_momentum, force, torque, inv_mass,
     inv_inertia, body_mass, body_material, predicted_velocity, predicted_angular_velocity,
     position_at_build, body_rot) = bodies
    (elem_params, elem_offset, elem_rot, elem_equal_radius, elem_reach,
     elem_centred_sphere, solver_paths) = elements
    (pairs, pair_history_floats, pair_history_ints, pair_e_star, pair_interaction, use_gap,
     pair_stats, extrapolate, batch_warm) = pair_list
    (tolerance, max_iterations, morph_steps, distance_min_blockiness, with_tangential,
     with_rolling, clip_attraction, gravity, dt, half_skin, max_overlap_ratio,
     rotors) = settings
    work, system, morph, pair_scratch, wall_scratch, queue, queued, warm_batch, warm_queued = scratch
    for b in range(force.shape[0]):
        for d in range(3):
            force[b, d] = 0.0
            torque[b, d] = 0.0
    if body_rot.shape[0]:
        quats_to_matrices(quaternion, body_rot)
    reset_stats(pair_stats)
    if spheres:
        _sphere_pair_sweep(pairs, position, body_rot, predicted_velocity,
                           predicted_angular_velocity, inv_mass, inv_inertia, body_mass,
                           body_material, elem_params,
                           elem_offset, elem_rot, elem_equal_radius, elem_reach,
                           elem_centred_sphere, use_gap, pair_e_star, pair_interaction,
                           pair_history_floats, pair_history_ints, dt, clip_attraction,
                           force, torque, pair_stats, n_owned, with_tangential,
                           with_rolling, pair_scratch, queue, queued)
    else:
        _pair_sweep(pairs, position, body_rot, predicted_velocity, predicted_angular_velocity,
                    inv_mass, inv_inertia, body_mass, body_material, elem_params, elem_offset,
                    elem_rot,
                    elem_equal_radius, elem_reach, elem_centred_sphere, solver_paths,
                    use_gap, pair_e_star, pair_interaction,
                    pair_history_floats, pair_history_ints, extrapolate, batch_warm, tolerance,
                    max_iterations,
                    morph_steps, distance_min_blockiness, dt, clip_attraction, force,
                    torque, pair_stats, n_owned, with_tangential, with_rolling, work,
                    system, morph, pair_scratch, queue, queued, warm_batch, warm_queued)
    _wall_forces(bodies, elements, walls, settings, scratch)
    return pair_stats[STAT_FAILURES]


@kernel(inline="always")
def _deepest_overlap(pair_list, walls):
    """The last force evaluation's deepest overlap ratio (pairs and walls)."""
    return max(pair_list[6][STAT_MAX_OVERLAP_RATIO], walls[7][STAT_MAX_OVERLAP_RATIO])


@kernel(inline="always")
def _end(bodies, pair_list, walls, settings):
    """After a force evaluation: the closing kick(dt/2); True when an overlap went beyond
    the blow-up limit (the caller stops the run)."""
    (n_owned, position, velocity, quaternion, angular_momentum, force, torque, inv_mass,
     inv_inertia, body_mass, body_material, predicted_velocity, predicted_angular_velocity,
     position_at_build, body_rot) = bodies
    (tolerance, max_iterations, morph_steps, distance_min_blockiness, with_tangential,
     with_rolling, clip_attraction, gravity, dt, half_skin, max_overlap_ratio,
     rotors) = settings
    n = n_owned
    kick(velocity[:n], angular_momentum[:n], force[:n], torque[:n], inv_mass[:n], gravity,
         0.5 * dt)
    return _deepest_overlap(pair_list, walls) > max_overlap_ratio


@kernel(inline="always")
def _pack(ghosts, rebuild, pair_list, walls):
    """The ghost refresh message of this rank (K ranks; nothing on one)."""
    (parallel, targets, send_rows, send_row_start, send_at, recv_row_start, recv_at, rank,
     send_buffer, recv_buffer, native, layout, exchange_counters) = ghosts
    if parallel:
        pack_refresh(targets, send_rows, send_row_start, send_at, rank,
                     1.0 if rebuild else 0.0, _deepest_overlap(pair_list, walls),
                     send_buffer)


@kernel(inline="always")
def _exchange(ghosts):
    """K ranks with a native exchange: the packed messages' Alltoallv, then what the
    others' headers say. Returns (MPI's error code, another rank wants a rebuild, their
    deepest overlap ratio)."""
    (parallel, targets, send_rows, send_row_start, send_at, recv_row_start, recv_at, rank,
     send_buffer, recv_buffer, native, layout, exchange_counters) = ghosts
    send_counts, send_displs, recv_counts, recv_displs = layout
    code = alltoallv_doubles(native, send_buffer, send_counts, send_displs, recv_buffer,
                             recv_counts, recv_displs, exchange_counters)
    rebuild, overlap = read_headers(recv_buffer, recv_at, rank)
    return code, rebuild, overlap


@kernel(inline="always")
def _unpack(ghosts, bodies):
    """The ghosts' new state from the refresh message that arrived (K ranks)."""
    (parallel, targets, send_rows, send_row_start, send_at, recv_row_start, recv_at, rank,
     send_buffer, recv_buffer, native, layout, exchange_counters) = ghosts
    unpack_refresh(recv_buffer, recv_row_start, recv_at, rank, bodies[0], targets)


@kernel(inline="always")
def _advance(max_steps, start, bodies, elements, pair_list, walls, settings, scratch,
             ghosts, spheres):
    done = 0
    failures = 0.0
    forces_due = start != START_NEW
    parallel = ghosts[0]
    native = ghosts[10][0] != 0
    max_overlap_ratio = settings[10]
    if start == START_UNPACK:
        _unpack(ghosts, bodies)
    while True:
        if not forces_due:
            if done == max_steps:
                break
            moved = _begin(bodies, settings)
            if parallel:
                _pack(ghosts, moved, pair_list, walls)
                if not native:
                    return done, moved, failures, False, False, 0.0, 0
                code, others_rebuild, others_overlap = _exchange(ghosts)
                if code != 0 or moved or others_rebuild or others_overlap > max_overlap_ratio:
                    return done, moved, failures, True, others_rebuild, others_overlap, code
                _unpack(ghosts, bodies)
            elif moved:
                return done, True, failures, False, False, 0.0, 0
        forces_due = False
        failures += _forces(bodies, elements, pair_list, walls, settings, scratch, spheres)
        if start == START_FORCES:
            return 0, False, failures, False, False, 0.0, 0
        done += 1
        if _end(bodies, pair_list, walls, settings):
            _pack(ghosts, False, pair_list, walls)  # the others learn of the blow-up
            # natively, in the exchange the others make next in this call; after the
            # call's last step they make none, and the caller's end-of-call agreement
            # (or the next call's first exchange) tells them
            if parallel and native and done < max_steps:
                code, others_rebuild, others_overlap = _exchange(ghosts)
                return done, False, failures, True, others_rebuild, others_overlap, code
            break
    return done, False, failures, False, False, 0.0, 0


@kernel
def advance_spheres(max_steps, start, bodies, elements, pair_list, walls, settings, scratch,
                    ghosts):
    """Up to max_steps steps of a scene whose elements are all spheres (forces.sweep's
    _sphere_pair_sweep: the solver settings and workspaces are unused). Returns (steps
    completed, rebuild pending, solver failures summed over the steps, exchanged,
    others_rebuild, others_overlap, mpi_code); the last four are the native exchange's
    (K ranks, below). The arguments are tuples (Simulation._kernel_args):

        bodies    (n_owned, position, velocity, quaternion, angular_momentum, force,
                   torque, inv_mass, inv_inertia, mass, material, predicted_velocity,
                   predicted_angular_velocity, position_at_build, body_rot)
        elements  (params, offset, rot, equal_radius, reach, centred_sphere) of the
                   principal element table, and its solver paths (contact.narrow.
                   solver_paths: None when every element is plain, so the general
                   solver is not compiled)
        pair_list (pairs, history floats, history ints, e_star, interaction, use_gap,
                   stats, extrapolate, batch_warm)
        walls     (candidates, history floats, history ints, point, normal, e_star,
                   interaction, stats)
        settings  (tolerance, max_iterations, morph_steps, distance_min_blockiness,
                   with_tangential, with_rolling, clip_attraction, gravity, dt,
                   half_skin, max_overlap_ratio, rotors: dynamics.integrator.rotor_kinds
                   of the bodies, None when all are tops: no NO_SQUISH rotor compiled)
        scratch   scratch_arrays()
        ghosts    (parallel, targets, send_rows, send_row_start, send_at,
                   recv_row_start, recv_at, rank, send_buffer, recv_buffer, native,
                   layout, exchange_counters): Domain.bind_ghosts on K ranks,
                   serial_ghosts() on one; native: parallel.native.NativeExchange as a
                   tuple (zeros: none), layout: the refresh message's int32 counts and
                   displacements (GhostPlan.refresh_layout), exchange_counters: (2,)
                   float64 the native exchange adds its seconds and its count to

    On K ranks without a native exchange a call returns after the first half that
    follows its last complete step (done < max_steps), with the refresh message packed;
    `rebuild pending` is then this rank's own wish. With one, the call makes the
    Alltoallv itself and goes on, and returns early (`exchanged`) only after an exchange
    that asks for a rebuild (this rank's wish: `rebuild pending`, another's:
    `others_rebuild`), reports an overlap beyond the blow-up limit (`others_overlap`, or
    this rank's own blow-up) or failed (`mpi_code`, MPI's error code); every rank sees
    the same headers, so all return after the same exchange.
    """
    return _advance(max_steps, start, bodies, elements, pair_list, walls, settings, scratch,
                    ghosts, True)


@kernel
def advance_general(max_steps, start, bodies, elements, pair_list, walls, settings, scratch,
                    ghosts):
    """advance_spheres for any scene (forces.sweep's _pair_sweep: box test, midway-point
    solve)."""
    return _advance(max_steps, start, bodies, elements, pair_list, walls, settings, scratch,
                    ghosts, False)


def scratch_arrays() -> tuple[np.ndarray, ...]:
    """The step kernels' scratch arrays: the narrow-phase workspaces (work, system,
    morph), one pair's and one wall contact's poses and vectors, the batched laws'
    queue (forces.batch) and the batched warm solves' (contact.warm_batch). Allocated by the caller, once: a kernel runs without reference
    counting and cannot allocate, and an allocating wrapper around it would be one more
    level of linked code to optimise at every cold start (benchmarks/README.md,
    "Start-up")."""
    return (np.zeros((WORK_ROWS, 3)), np.zeros((4, 5)), np.zeros((2, 8)),
            np.zeros((max(PAIR_SCRATCH_ROWS, SPHERE_SCRATCH_ROWS), 3)),
            np.zeros((WALL_SCRATCH_ROWS, 3)), np.zeros(QUEUE_ROWS * BATCH),
            np.zeros(BATCH, dtype=np.int64), np.zeros(WB_ROWS * WARM_BATCH),
            np.zeros(WARM_BATCH, dtype=np.int64))


def serial_ghosts(bodies: tuple) -> tuple:
    """The step kernels' `ghosts` on one rank: no refresh message (the arrays are only
    there to give the tuple the type of Domain.bind_ghosts')."""
    position, quaternion, predicted_velocity, predicted_angular_velocity = (
        bodies[1], bodies[3], bodies[11], bodies[12])
    no_rows = np.zeros(1, dtype=np.int64)
    no_layout = np.zeros(1, dtype=np.int32)
    return (False, (position, quaternion, predicted_velocity, predicted_angular_velocity),
            no_rows[:0], no_rows, no_rows[:0], no_rows, no_rows[:0], 0, np.empty(0),
            np.empty(0), tuple(NO_NATIVE), (no_layout,) * 4, np.zeros(2))


def select_advance(elem_params: np.ndarray):
    """The step kernel for a scene's element table: advance_spheres when every element is
    a sphere, else advance_general (which compiles the Newton solvers)."""
    return advance_spheres if all_spheres(elem_params) else advance_general
