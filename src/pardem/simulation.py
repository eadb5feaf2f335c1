"""The step loop that strings the parts together (design.md "One step").

    kick(dt/2); drift + rotate(dt); [rebuild neighbour lists when some body moved more
    than skin/2]; forces (pairs, walls); kick(dt/2); checks; output on schedule.

`Simulation` is the Python API used by the CLI, the validation runs and the tests;
`run(scene, out, restart)` is what `pardem run` calls.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from pardem.analysis.packing import bed_height, global_packing_fraction
from pardem.analysis.rest import RestMonitor
from pardem.bodies import Bodies, make_bodies
from pardem.compile_ahead import (SOLVER_JOB, STEP_JOB, Helper, argument_types,
                                  enabled as compile_ahead_enabled, is_cached,
                                  never_compiled)
from pardem.contact.broad import element_pair_keys, expand_element_pairs, find_body_pairs
from pardem.contact.history import ContactHistory, TOUCHING
from pardem.contact.initial import initial_overlap_error
from pardem.contact.narrow import (DEFAULT_DISTANCE_MIN_BLOCKINESS, DEFAULT_MORPH_STEPS,
                                   solve_element_pair_on, solver_entry_signature, solver_paths)
from pardem.contact.obb import NO_AXIS, rounded_separating_axis
from pardem.contact.walls import wall_candidates, wall_sweep
from pardem.contact.warm_batch import solve_warm_batch
from pardem.dynamics.integrator import owned_energies, predict_velocities, rotor_kinds
from pardem.dynamics.rotation import quat_multiply
from pardem.dynamics.timestep import choose_time_step, impact_speed_for_overlap
from pardem.errors import InputError, RunError, RunStopped
from pardem.forces.effective import effective_modulus, slip_ratio
from pardem.forces.normal import CLIP_NORMAL_FORCE, MAX_OVERLAP_FRACTION
from pardem.forces.sweep import (STAT_BATCHED, STAT_CONTACTS, STAT_ELASTIC_ENERGY,
                                 STAT_FAILURES, STAT_ITERATIONS, STAT_MAX_OVERLAP_RATIO,
                                 STAT_SOLVES, STAT_WORST_I, STAT_WORST_J, _flush_pairs,
                                 new_stats)
from pardem.insertion import InsertionFailed, insert_bodies
from pardem.parallel.domain import Domain
from pardem.parallel.slabs import SlabDecomposition, domain_extent, halo_width
from pardem.scene import Scene
from pardem.shapes.quaternion import quaternion_to_matrix
from pardem.shapes.table import ShapeTable, kernel_array
from pardem.stepping import (START_FINISH, START_FORCES, START_NEW, START_UNPACK,
                             advance_general, advance_spheres, begin_step, scratch_arrays,
                             select_advance, serial_ghosts, wall_forces)
from pardem.stop_signals import StopRequests, signal_name

if TYPE_CHECKING:
    from pardem.io.checkpoint import Checkpoint

COLD_START_NOTICE = ("pardem: compiling this kind of scene's kernels (a first run: "
                     "they are cached for the next)")

# Blow-up detection (documented in the README): a run stops with exit 1 when an overlap
# exceeds MAX_OVERLAP_FRACTION (forces.normal) x the smaller equal-volume radius,
ENERGY_GAIN_FRACTION = 0.05  # or mechanical energy rises by this x the peak kinetic energy
CHECK_EVERY = 100            # steps between the NaN and energy checks

NO_OVERLAP = (-1, -1, -1)  # _worst_overlap_ids when no overlap is beyond the limit

# K ranks: a body is a ghost of the slabs within its bounding radius + the largest one +
# the skin (what the pair test needs), times 1 + this, as the two tests round differently
GHOST_REACH_SLACK = 1e-9


def _overlap_between(ids: tuple[int, int, int]) -> str:
    """'particles i and j' or 'particle i and wall w' for Simulation._worst_overlap_ids
    (lower id, higher id or -1, wall or -1)."""
    first, second, wall = ids
    return f"particles {first} and {second}" if second >= 0 else f"particle {first} and wall {wall}"


def _helper_allowed(comm) -> bool:
    """A compile helper may run: one rank, and not switched off (compile_ahead.enabled)."""
    return (comm is None or comm.size == 1) and compile_ahead_enabled()


def early_helper(comm) -> Helper | None:
    """A compile helper started before the set-up, when neither step kernel was ever
    compiled into the cache (compile_ahead.never_compiled): its own start (~1.5 s of
    interpreter and imports) then overlaps the set-up instead of delaying the solver.
    None otherwise; Simulation._start_compile_ahead then starts one if it must."""
    if _helper_allowed(comm) and never_compiled(advance_general, advance_spheres):
        return Helper()
    return None


def _compile_pair_laws(bodies: tuple, elements: tuple, pair_list: tuple, settings: tuple,
                       scratch: tuple) -> None:
    """forces.sweep._flush_pairs called on an empty queue with the arguments the pair
    sweep passes it (the advance kernels' tuples, stepping): it is compiled here, for the
    step kernel's types, while the helper compiles the solver."""
    # the tuples' layout is stepping.advance_spheres'
    (n_owned, _, _, _, _, force, torque, inv_mass, inv_inertia, *_, predicted_angular_velocity,
     _, _) = bodies
    _, _, _, elem_equal_radius, _, _, _ = elements
    pairs, history_floats, _, _, _, _, pair_stats, _, _ = pair_list
    _, _, _, _, with_tangential, with_rolling, clip_attraction, _, dt, *_ = settings
    *_, queue, queued, _, _ = scratch
    _flush_pairs(queue, queued, np.int64(0), pairs, predicted_angular_velocity, inv_mass,
                 inv_inertia, elem_equal_radius, history_floats, dt, clip_attraction, force, torque,
                 pair_stats, n_owned, with_tangential, with_rolling)


@dataclass(frozen=True)
class PrincipalElementTable:
    """The ShapeTable's element poses re-expressed in each shape's principal frame, so
    contact kernels pose elements straight from the integrator's principal quaternion."""

    elem_params: np.ndarray
    elem_offset: np.ndarray
    elem_quat: np.ndarray  # (E, 4): element own frame -> body principal frame (insertion)
    elem_rot: np.ndarray  # (E, 3, 3): the same as a matrix (the contact sweeps)
    elem_equal_radius: np.ndarray
    shape_elem_start: np.ndarray
    shape_bound_radius: np.ndarray
    elem_reach: np.ndarray  # farthest surface point of the element from the body's centre
    elem_centred_sphere: np.ndarray  # (E,) int64: a sphere whose centre is the body's


    @classmethod
    def from_table(cls, table: ShapeTable) -> PrincipalElementTable:
        n_elem = table.n_elements
        shape_of_elem = np.repeat(np.arange(table.n_shapes), np.diff(table.shape_elem_start))
        offset = np.empty((n_elem, 3))
        quat = np.empty((n_elem, 4))
        rot = np.empty((n_elem, 3, 3))
        elem_quat = kernel_array(table.elem_quat)
        for e in range(n_elem):  # set-up only
            q_a = table.shape_principal_quat[shape_of_elem[e]]
            conj = q_a * np.array([1.0, -1.0, -1.0, -1.0])
            rotation = quaternion_to_matrix(q_a)
            offset[e] = rotation.T @ table.elem_offset[e]
            quat_multiply(conj, elem_quat[e], quat[e])
            rot[e] = quaternion_to_matrix(quat[e])
        # Writeable copies: Numba types a read-only array apart, and the narrow phase also
        # takes its own (writeable) morph shapes, so read-only parameters would compile
        # every solver kernel twice (benchmarks/README.md, "Start-up"). Insertion uses
        # these arrays too.
        return cls(kernel_array(table.elem_params), offset, quat, rot,
                   kernel_array(table.elem_equal_radius),
                   kernel_array(table.shape_elem_start),
                   kernel_array(table.shape_bound_radius),
                   np.linalg.norm(table.elem_offset, axis=1) + table.elem_bound_radius,
                   np.array([_is_centred_sphere(p, o) for p, o in
                             zip(table.elem_params, table.elem_offset)], dtype=np.int64))


def _is_centred_sphere(params: np.ndarray, offset: np.ndarray) -> bool:
    """A sphere element (n1 = n2 = 2, equal semi-axes) centred on its body's centroid."""
    return bool(params[6] == 2.0 and params[7] == 2.0 and np.all(params[:6] == params[0])
                and not np.any(offset))


class StepStatistics:
    """Counters of the latest force evaluation, read from the step kernel's stat arrays
    when asked (converting them after every call cost a few us a step on K ranks), and
    of the run so far."""

    def __init__(self, pair_stats: np.ndarray, wall_stats: np.ndarray):
        self._pair_stats = pair_stats
        self._wall_stats = wall_stats
        self.total_solver_failures = 0
        self.rebuilds = 0

    @property
    def contacts(self) -> int:
        return int(self._pair_stats[STAT_CONTACTS])

    @property
    def wall_contacts(self) -> int:
        return int(self._wall_stats[STAT_CONTACTS])

    @property
    def solves(self) -> int:
        return int(self._pair_stats[STAT_SOLVES])

    @property
    def iterations(self) -> int:
        return int(self._pair_stats[STAT_ITERATIONS])

    @property
    def batched_solves(self) -> int:
        """Solves finished by a warm batch (contact.warm_batch), of `solves`."""
        return int(self._pair_stats[STAT_BATCHED])

    @property
    def solver_failures(self) -> int:
        """Of this evaluation."""
        return int(self._pair_stats[STAT_FAILURES])

    @property
    def elastic_energy(self) -> float:
        return float(self._pair_stats[STAT_ELASTIC_ENERGY]
                     + self._wall_stats[STAT_ELASTIC_ENERGY])


class Simulation:
    """One rank's share of a scene: bodies, walls, neighbour lists, contact history."""

    def __init__(self, scene: Scene, dt: float | None = None, comm=None,
                 notify: Callable[[str], None] | None = None):
        """comm: an mpi4py communicator for a decomposed run (None or one rank: serial).
        notify(line) is told, once, when the scene's kernels are not compiled yet (the
        set-up then includes their compile)."""
        scene.require_particles()
        helper = early_helper(comm)
        try:
            self._set_up(scene, dt)
            helper = self._start_compile_ahead(comm, notify, helper)
            if helper:
                helper.wait(SOLVER_JOB)  # insertion's overlap test calls the solver
            everything = self._create_bodies()
            lo, hi = domain_extent(scene, self._axis, everything.position,
                                   self.table.shape_bound_radius[everything.shape])
            self.domain = Domain(comm, self._axis, lo, hi, self._halo, scene.file,
                                 self._ghost_reach, ghost_orientation=self._posed_bodies)
            owned = self.domain.keep_owned(everything.arrays())
            self.bodies = Bodies.from_arrays(owned, len(owned["id"]))
            self._predict()
            self._rebuild()
        except BaseException:
            if helper:
                helper.abandon()
            raise
        if helper:
            helper.close()  # the step kernel is cached
        self._compute_forces()
        # the energy check's reference: now, before any tangential spring holds energy
        # (taken at a later check, a loaded spring's release would read as energy gained)
        self._peak_kinetic, self._reference_energy = self._energies()

    @classmethod
    def from_checkpoint(cls, scene: Scene, checkpoint: Checkpoint, comm=None,
                        notify: Callable[[str], None] | None = None) -> Simulation:
        """The run a checkpoint (io.checkpoint.read_checkpoint) was taken of, on `comm`'s
        ranks (any number): equal slabs, or the stored ones when the rank count matches.
        Neighbour lists are rebuilt from the positions at the last build, so the pair
        list, and hence the continuation, is the uninterrupted run's bit for bit; the
        stored forces and predicted velocities spare a force evaluation. notify: as for
        the constructor."""
        sim = cls.__new__(cls)
        helper = early_helper(comm)
        try:
            sim._set_up(scene, checkpoint.dt)
            checkpoint.check_matches(sim.shape_names, sim.table.shape_volume,
                                     sim.material_names, len(sim.walls))
            checkpoint.check_bodies_fit(sim.shape_names, sim.table, scene.materials)
            helper = sim._start_compile_ahead(comm, notify, helper)
            sim._restore(scene, checkpoint, comm)
        except BaseException:
            if helper:
                helper.abandon()
            raise
        if helper:
            helper.close()
        return sim

    def _restore(self, scene: Scene, checkpoint: Checkpoint, comm) -> None:
        """from_checkpoint after the set-up and the match check: domain, bodies,
        histories, lists, counters."""
        stored = checkpoint.bodies
        bounds = checkpoint.slab_bounds
        same_axis = checkpoint.axis == self._axis
        lo, hi = (bounds[0], bounds[-1]) if same_axis else domain_extent(
            scene, self._axis, stored["position_at_build"],
            self.table.shape_bound_radius[stored["shape"]])
        self.domain = Domain(comm, self._axis, float(lo), float(hi), self._halo, scene.file,
                             self._ghost_reach, ghost_orientation=self._posed_bodies)
        if same_axis and self.domain.ranks == len(bounds) - 1:
            self.domain.decomposition = SlabDecomposition(self._axis, bounds)
        # Owners, ghosts and pairs as at the last build: from the positions then.
        # copies: the run must not write into the checkpoint (it may start another run)
        at_build = {name: np.array(values) for name, values in stored.items()}
        at_build["position"] = at_build["position_at_build"].copy()
        owned = self.domain.keep_owned(at_build)
        self.bodies = Bodies.from_arrays(owned, len(owned["id"]))
        self.pair_history = checkpoint.pair_history.involving(owned["id"], sides=2)
        self.wall_history = checkpoint.wall_history.involving(owned["id"], sides=1)
        self._rebuild()
        rows = np.searchsorted(stored["id"], self.bodies.id)  # stored rows are sorted by id
        self.bodies.position[:] = stored["position"][rows]
        self._refuse_walls_through_bodies(checkpoint.file)
        self.step_index = checkpoint.step
        self.time = checkpoint.time
        self.stats.total_solver_failures = (checkpoint.solver_failures
                                            if self.domain.rank == 0 else 0)
        self.stats.rebuilds = checkpoint.rebuilds
        self._peak_kinetic = checkpoint.peak_kinetic
        self._reference_energy = checkpoint.reference_energy

    def _refuse_walls_through_bodies(self, checkpoint_file: str) -> None:
        """Bad input (exit 2), not a blow-up at the first step: the scene's walls (which
        a restart takes from the scene, and may move) cut a body of the checkpoint deeper
        than the blow-up limit. The element-wall overlaps of the wall candidates, by
        geometry alone (contact.walls.wall_sweep: no contact history is touched, so a
        restart that passes goes on bit for bit). Collective."""
        b, e, candidates = self.bodies, self.elements, self.wall_candidates
        worst = (-math.inf, -1, -1)
        if len(candidates):
            overlap = np.empty(len(candidates))
            wall_sweep(np.ascontiguousarray(candidates[:, 0]),
                       np.ascontiguousarray(candidates[:, 1]),
                       np.ascontiguousarray(candidates[:, 2]), b.position, b.quaternion,
                       e.elem_params, e.elem_offset, e.elem_quat, self.wall_point,
                       self.wall_normal, overlap, np.empty((len(candidates), 3)),
                       np.empty((len(candidates), 3)))
            ratio = overlap / e.elem_equal_radius[candidates[:, 1]]
            k = int(np.argmax(ratio))
            worst = (float(ratio[k]), int(b.id[candidates[k, 0]]), int(candidates[k, 2]))
        if self.domain.parallel:
            worst = max(self.domain.comm.allgather(worst))
        deepest, body, wall = worst
        if not deepest > MAX_OVERLAP_FRACTION:
            return
        explicit = len(self.scene.walls)
        key = f"walls[{wall}]" if wall < explicit else "container.box"
        raise InputError(
            self.scene.file, key,
            f"the wall through {list(self.walls[wall].point)} with normal "
            f"{list(self.walls[wall].normal)} cuts body {body} of the checkpoint "
            f"{checkpoint_file} by {deepest:.2f} x its equal-volume radius (more than the "
            f"blow-up limit {MAX_OVERLAP_FRACTION}): a restart keeps the bodies where the "
            f"checkpoint has them; move the wall back, or start the run afresh")

    def _set_up(self, scene: Scene, dt: float | None) -> None:
        """Everything but the bodies and the domain: tables, materials, walls, counters."""
        self.scene = scene
        self.dt = float(dt if dt is not None else choose_time_step(scene).dt)
        self.shape_names = scene.shape_names
        self.table = ShapeTable.from_shapes([spec.shape for spec in scene.shapes.values()])
        self.elements = PrincipalElementTable.from_table(self.table)
        # a scene of spheres never compiles the Newton solvers (stepping, forces.sweep)
        self._advance = select_advance(self.elements.elem_params)
        # PLAIN_ONLY (None) for a table of plain elements: no general solver compiled
        self._solver_paths = solver_paths(self.elements.elem_params)
        # TOPS_ONLY (None) when every shape is a spherical or symmetric top: no NO_SQUISH
        self._rotors = rotor_kinds(1.0 / self.table.shape_principal_moments)
        self._scratch = scratch_arrays()
        # bodies whose elements are all centred spheres are never posed: no matrices
        self._posed_bodies = not self.elements.elem_centred_sphere.all()
        # On one rank the steps between two rebuilds run in one kernel call, whose time
        # counts as "forces"; True splits every step into its phases (K ranks always do).
        self.phase_timings = False
        self._set_up_materials()
        self._set_up_walls()
        self.step_index = 0
        self.time = 0.0
        self.skin = float(scene.contact.skin)
        self.tolerance = float(scene.contact.newton_tolerance)
        self.max_iterations = int(scene.contact.newton_max_iterations)
        self.morph_steps = int(DEFAULT_MORPH_STEPS)
        self.distance_min_blockiness = float(DEFAULT_DISTANCE_MIN_BLOCKINESS)
        self.gravity = np.asarray(scene.simulation.gravity, dtype=np.float64)
        # skip pairs proven apart (forces.sweep); exact up to the solver tolerance
        self.separation_budget = True
        # start each warm solve from the midway point moved on by its last step's change
        # (forces.sweep._warm_start): the same solution, in fewer Newton iterations
        self.extrapolate_warm_start = True
        # run the common warm solves several pairs per SIMD instruction
        # (contact.warm_batch): the scalar solve's results bit for bit, only faster
        self.batch_warm_solves = True
        self.pair_history = ContactHistory.empty()
        self.wall_history = ContactHistory.empty()
        self._pair_stats = new_stats()
        self._body_rot = np.empty((0, 3, 3))
        self._wall_stats = new_stats()
        self.stats = StepStatistics(self._pair_stats, self._wall_stats)
        self._peak_kinetic = 0.0
        self._reference_energy: float | None = None
        self._worst_overlap = 0.0
        self._worst_overlap_ids = NO_OVERLAP
        self._forces_at_balance = 0.0  # timings["forces"] at the last balance
        self.timings = {"neighbours": 0.0, "forces": 0.0, "integration": 0.0,
                        "communication": 0.0}
        self._axis = "xyz".index(scene.simulation.decomposition_axis)
        largest_bound = float(self.table.shape_bound_radius.max())
        self._halo = halo_width(largest_bound, self.skin)
        self._ghost_reach = (largest_bound + self.skin) * (1.0 + GHOST_REACH_SLACK)

    # ------------------------------------------------------------------ set-up

    def _start_compile_ahead(self, comm, notify, helper: Helper | None) -> Helper | None:
        """At a cold start (the step kernel not cached): on one rank a helper process
        that compiles the solver and the step kernel while this process compiles the rest
        on a two-body copy of the scene (pardem.compile_ahead), and on any rank count
        notify(COLD_START_NOTICE). `helper`: one started before the set-up
        (early_helper), or None. Returns None when the kernels are cached, on K ranks or
        with the helper switched off."""
        helper_allowed = _helper_allowed(comm)
        try:
            if helper_allowed and self._advance is advance_general:
                solver = solver_entry_signature(self._solver_paths, *self._scratch[:3])
                if not is_cached(solve_element_pair_on, solver):
                    helper = helper or Helper()
                    helper.send(SOLVER_JOB, solve_element_pair_on, solver)
            two_bodies = self._two_body_copy()
            args = two_bodies._kernel_args()
            step = argument_types((0, START_NEW) + args)
            if not is_cached(self._advance, step):
                if notify is not None:
                    notify(COLD_START_NOTICE)
                if helper_allowed:
                    helper = helper or Helper()
                    helper.send(STEP_JOB, self._advance, step)
            if helper is None:
                return None
            if not helper.jobs:  # started early, yet everything is cached
                helper.abandon()
                return None
            helper.end_of_jobs()
            # Kernels the helper's step kernel calls, compiled here before it gets to them
            # (it finds them cached): the wall sweep and its batched laws; behind a solver,
            # the batched warm solves, the first half, the pair laws' flush and the box
            # screen too (insertion calls that one as well).
            bodies, elements, _, walls, settings, scratch, _ = args
            if SOLVER_JOB in helper.jobs:
                solve_warm_batch(scratch[7], np.int64(0), settings[0], settings[1])
            wall_forces(bodies, elements, walls, settings, scratch)
            if SOLVER_JOB in helper.jobs:
                begin_step(bodies, settings)
                _compile_pair_laws(bodies, elements, args[2], settings, scratch)
                vector, rotation = np.zeros(3), np.eye(3)
                rounded_separating_axis(elements[0][0], rotation, elements[0][0], rotation,
                                        vector, np.int64(NO_AXIS), 0.0, vector)
            # and what only this process needs: the predictions, the neighbour lists
            two_bodies._predict()
            two_bodies._rebuild()
        except BaseException:
            if helper:
                helper.abandon()
            raise
        return helper

    def _two_body_copy(self) -> Simulation:
        """This simulation's tables and settings with two bodies of the first shape at one
        point and state of their own: the kernels run on it have the run's argument
        types (compile_ahead)."""
        twin = copy.copy(self)
        two = make_bodies(self.table, np.zeros(2, dtype=np.int64), np.ones(2),
                          np.zeros(2, dtype=np.int64), np.zeros((2, 3)),
                          np.tile([1.0, 0.0, 0.0, 0.0], (2, 1)), np.zeros((2, 3)),
                          np.zeros((2, 3)))
        twin.bodies = Bodies.from_arrays(two.arrays(), 2)
        twin.domain = Domain(None, self._axis, -self._halo, self._halo, self._halo,
                             self.scene.file, self._ghost_reach)
        twin.pairs = np.empty((0, 4), dtype=np.int64)
        twin.wall_candidates = np.empty((0, 3), dtype=np.int64)
        twin.pair_history = ContactHistory.empty()
        twin.wall_history = ContactHistory.empty()
        twin._pair_stats, twin._wall_stats = new_stats(), new_stats()
        twin.stats = StepStatistics(twin._pair_stats, twin._wall_stats)
        twin.timings = dict.fromkeys(self.timings, 0.0)
        twin._body_rot = np.empty((0, 3, 3))
        twin._scratch = scratch_arrays()
        return twin

    def _set_up_materials(self) -> None:
        scene = self.scene
        self.material_names = list(scene.materials)
        index = {name: k for k, name in enumerate(self.material_names)}
        self.material_index = index
        count = len(self.material_names)
        e_star = np.zeros((count, count))
        params = np.zeros((count, count, 5))
        self.with_tangential = False
        self.with_rolling = False
        for a, name_a in enumerate(self.material_names):
            for b, name_b in enumerate(self.material_names):
                ma, mb = scene.materials[name_a], scene.materials[name_b]
                if ma.rigid and mb.rigid:
                    continue  # two rigid materials (walls) never meet: 1/E* = 0
                e_star[a, b] = effective_modulus(ma.youngs_modulus, ma.poisson_ratio,
                                                 mb.youngs_modulus, mb.poisson_ratio)
                inter = scene.interaction(name_a, name_b)
                params[a, b] = [inter.damping_normal, inter.damping_tangential,
                                inter.friction, inter.rolling_friction,
                                slip_ratio(ma.youngs_modulus, ma.poisson_ratio,
                                           mb.youngs_modulus, mb.poisson_ratio)]
        used = {spec.material for spec in scene.shapes.values()}
        used |= {wall.material for wall in scene.all_walls()}
        for a in used:
            for b in used:
                inter = scene.interaction(a, b)
                self.with_tangential |= inter.friction > 0.0
                self.with_rolling |= inter.rolling_friction > 0.0
        self.pair_e_star = e_star
        self.pair_interaction = params

    def _set_up_walls(self) -> None:
        walls = self.scene.all_walls()
        self.walls = walls
        self.wall_point = np.array([w.point for w in walls], dtype=np.float64).reshape(-1, 3)
        self.wall_normal = np.array([w.normal for w in walls], dtype=np.float64).reshape(-1, 3)
        wall_material = [self.material_index[w.material] for w in walls]
        # tables indexed [wall, body material]
        count = len(self.material_names)
        self.wall_e_star = np.ascontiguousarray(
            self.pair_e_star[wall_material].reshape(len(walls), count))
        self.wall_interaction = np.ascontiguousarray(
            self.pair_interaction[wall_material].reshape(len(walls), count, 5))

    def _create_bodies(self) -> Bodies:
        scene = self.scene
        shape_index = {name: k for k, name in enumerate(self.shape_names)}
        n_explicit = len(scene.particles)
        shapes = [shape_index[p.shape] for p in scene.particles]
        positions = [p.position for p in scene.particles]
        own_quats = [p.orientation for p in scene.particles]
        velocities = [p.velocity for p in scene.particles]
        spins = [p.angular_velocity for p in scene.particles]
        fixed_principal = np.zeros((n_explicit, 4))
        principal_quat = kernel_array(self.table.shape_principal_quat)
        for row, p in enumerate(scene.particles):
            quat_multiply(np.asarray(p.orientation, dtype=np.float64),
                          principal_quat[shapes[row]], fixed_principal[row])
        requests = []
        for ins in scene.insertions:
            s = shape_index[ins.shape]
            lo, hi = ins.centre_region(float(self.table.shape_bound_radius[s]))
            requests.append((s, ins.count, np.asarray(lo), np.asarray(hi), ins.seed))
        try:
            ins_pos, ins_principal, ins_shape = insert_bodies(
                np.asarray(positions, dtype=np.float64).reshape(-1, 3), fixed_principal,
                np.asarray(shapes, dtype=np.int64), requests, self.elements)
        except InsertionFailed as exc:  # the scene asks for more than its region takes
            raise InputError(scene.file, f"insert[{exc.index}].count", str(exc)) from None
        # inserted orientations are drawn as principal quaternions; convert to own frame
        q_a = self.table.shape_principal_quat[ins_shape]
        ins_own = np.empty_like(ins_principal)
        for row in range(len(ins_shape)):  # set-up only
            conj = q_a[row] * np.array([1.0, -1.0, -1.0, -1.0])
            quat_multiply(ins_principal[row], conj, ins_own[row])
        ins_velocity = [scene.insertions[k].velocity for k, (_, count, _, _, _)
                        in enumerate(requests) for _ in range(count)]
        shape_all = np.concatenate([np.asarray(shapes, dtype=np.int64), ins_shape])
        material = np.array([self.material_index[self.scene.shapes[self.shape_names[s]].material]
                             for s in shape_all], dtype=np.int64)
        density = np.array([self.scene.materials[self.material_names[m]].density
                            for m in material], dtype=np.float64)
        return make_bodies(
            self.table, shape_all, density, material,
            np.concatenate([np.asarray(positions, dtype=np.float64).reshape(-1, 3), ins_pos]),
            np.concatenate([np.asarray(own_quats, dtype=np.float64).reshape(-1, 4), ins_own]),
            np.concatenate([np.asarray(velocities, dtype=np.float64).reshape(-1, 3),
                            np.asarray(ins_velocity, dtype=np.float64).reshape(-1, 3)]),
            np.concatenate([np.asarray(spins, dtype=np.float64).reshape(-1, 3),
                            np.zeros((len(ins_shape), 3))]))

    # ------------------------------------------------------------------ neighbour lists

    def _rebuild(self, refresh_arrived: bool = False) -> None:
        """Migrate and exchange ghosts (K ranks), then rebuild the neighbour lists.
        refresh_arrived: this step's ghost refresh message arrived and is not unpacked
        yet (the step kernels stop before unpacking when a rebuild is agreed); where
        the rebuild keeps the ghosts it is unpacked here, else the ghosts come whole."""
        started = time.perf_counter()
        if self.domain.parallel:
            moved = self.domain.redistribute(
                self.bodies.arrays(owned_only=True), self.pair_history, self.wall_history,
                lambda owned: self.table.shape_bound_radius[owned["shape"]])
            if moved is None:  # the same owners and ghosts: only their state is new
                if refresh_arrived:
                    self.domain.unpack_refresh()
            else:
                arrays, n_owned, self.pair_history, self.wall_history = moved
                self.bodies = Bodies.from_arrays(arrays, n_owned)
                self.domain.bind_ghosts(self.bodies.arrays())
        self.timings["communication"] += time.perf_counter() - started
        started = time.perf_counter()
        if not self.domain.parallel:
            self._refuse_non_finite()  # K ranks: the migration's count refuses them
        b = self.bodies
        bound = self.table.shape_bound_radius[b.shape]
        body_pairs = find_body_pairs(b.position, bound, b.id, b.n_owned, self.skin)
        pairs = expand_element_pairs(body_pairs, b.position, b.quaternion, b.shape,
                                     self.elements.shape_elem_start, self.elements.elem_offset,
                                     self.table.elem_bound_radius, self.skin)
        self.pairs = np.ascontiguousarray(pairs)
        keys = element_pair_keys(pairs, b.id, b.shape, self.elements.shape_elem_start)
        self.pair_history = self.pair_history.carry(keys)
        self.wall_candidates, wall_keys = self._wall_candidates(bound)
        self.wall_history = self.wall_history.carry(wall_keys)
        b.position_at_build[:] = b.position
        self.stats.rebuilds += 1
        self.timings["neighbours"] += time.perf_counter() - started

    @property
    def position_at_build(self) -> np.ndarray:
        """Owned bodies' positions at the latest neighbour-list build, (n_owned, 3)."""
        return self.bodies.position_at_build[:self.bodies.n_owned]

    def _wall_candidates(self, bound: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, element, wall) of every element of an owned body whose bounding sphere
        is within the skin of a wall, with history keys, sorted (walls.wall_candidates)."""
        b = self.bodies
        if not len(self.walls) or not b.n_owned:
            return np.empty((0, 3), dtype=np.int64), np.empty((0, 2), dtype=np.int64)
        n = b.n_owned
        return wall_candidates(b.position[:n], bound[:n], b.id[:n],
                               np.argsort(b.id[:n], kind="stable"), b.shape[:n],
                               self.elements.shape_elem_start, self.wall_point, self.wall_normal, float(self.skin))

    # ------------------------------------------------------------------ forces

    @property
    def native_exchange(self) -> bool:
        """K ranks: the step kernels make the ghost refresh's Alltoallv themselves
        (parallel.native, where the MPI allows): no return to Python a step. On by
        default; off runs one kernel call and one mpi4py Alltoallv a step."""
        return self.domain.use_native

    @native_exchange.setter
    def native_exchange(self, on: bool) -> None:
        self.domain.use_native = bool(on)
        if self.domain.parallel:
            self.domain.bind_ghosts(self.bodies.arrays())  # the kernels' ghosts tuple

    @property
    def balance_every_steps(self) -> int:
        """Steps between two load-balancing steps (the scene's balance_every), 0 on one
        rank or when the scene turns it off."""
        every = self.scene.simulation.balance_every
        if every <= 0 or not self.domain.parallel:
            return 0
        return int(round(every / self.dt))

    def _kernel_args(self) -> tuple[tuple, ...]:
        """The step kernels' argument tuples after `max_steps` and `start` (bodies,
        elements, pair_list, walls, settings, scratch, ghosts: stepping.advance_spheres):
        gathered at each call, so they follow a rebuild or a changed setting."""
        b = self.bodies
        e = self.elements
        rows = len(b) if self._posed_bodies else 0
        if self._body_rot.shape[0] != rows:
            self._body_rot = np.empty((rows, 3, 3))
        bodies = (int(b.n_owned), b.position, b.velocity, b.quaternion, b.angular_momentum,
                  b.force, b.torque, b.inv_mass, b.inv_inertia, b.mass, b.material,
                  b.predicted_velocity, b.predicted_angular_velocity, b.position_at_build,
                  self._body_rot)
        elements = (e.elem_params, e.elem_offset, e.elem_rot, e.elem_equal_radius,
                    e.elem_reach, e.elem_centred_sphere, self._solver_paths)
        pair_list = (self.pairs, self.pair_history.floats, self.pair_history.ints,
                     self.pair_e_star, self.pair_interaction, bool(self.separation_budget),
                     self._pair_stats, bool(self.extrapolate_warm_start),
                     bool(self.batch_warm_solves))
        walls = (self.wall_candidates, self.wall_history.floats, self.wall_history.ints,
                 self.wall_point, self.wall_normal, self.wall_e_star, self.wall_interaction,
                 self._wall_stats)
        settings = (self.tolerance, self.max_iterations, self.morph_steps,
                    self.distance_min_blockiness, self.with_tangential, self.with_rolling,
                    CLIP_NORMAL_FORCE, self.gravity, self.dt, 0.5 * self.skin,
                    MAX_OVERLAP_FRACTION, self._rotors)
        ghosts = self.domain.kernel_args if self.domain.parallel else serial_ghosts(bodies)
        return bodies, elements, pair_list, walls, settings, self._scratch, ghosts

    def _run_kernel(self, max_steps: int, start: int) -> tuple[int, bool, tuple | None]:
        """One call of the step kernel; books its time under "forces" (a native
        exchange's under "communication"), takes its counters and stops the run on a
        blow-up overlap (one rank; K ranks agree on it first). Returns (steps completed,
        rebuild pending: on K ranks this rank's wish, and after a native exchange that
        stopped the call (another rank wants a rebuild, their deepest overlap), else
        None)."""
        counters = self.domain.exchange_counters
        seconds_before, exchanges_before = counters
        started = time.perf_counter()
        done, rebuild, failures, exchanged, others_rebuild, others_overlap, code = \
            self._advance(max_steps, start, *self._kernel_args())
        exchange = counters[0] - seconds_before
        self.timings["forces"] += time.perf_counter() - started - exchange
        self.timings["communication"] += exchange
        if counters[1] != exchanges_before:
            self.domain.bytes_exchanged += (int(counters[1] - exchanges_before)
                                            * self.domain.plan.refresh_bytes_sent)
        self.stats.total_solver_failures += int(failures)
        self.step_index += done
        self.time = self.step_index * self.dt
        if code != 0:
            raise RunError(f"MPI_Alltoallv of the ghost refresh failed with MPI error code "
                           f"{code} at step {self.step_index} on rank {self.domain.rank}")
        # the set-up's evaluation (START_FORCES) is judged by _compute_forces instead
        self._check_overlaps(stop=start != START_FORCES)
        return done, rebuild, (bool(others_rebuild), float(others_overlap)) if exchanged else None

    def _compute_forces(self) -> None:
        """Forces and torques at the present state (set-up; no step, no kick); bodies
        that start overlapping beyond the blow-up limit are the scene's fault."""
        self._run_kernel(0, START_FORCES)
        self._refuse_initial_overlap()

    def _predict(self) -> None:
        """End-of-step velocities of the owned rows for the contact laws
        (dynamics.integrator.predict_velocities); ghosts receive the owners' values."""
        b = self.bodies
        n = b.n_owned
        predict_velocities(b.quaternion[:n], b.velocity[:n], b.angular_momentum[:n],
                           b.force[:n], b.torque[:n], b.inv_mass[:n], b.inv_inertia[:n],
                           self.gravity, 0.5 * self.dt, b.predicted_velocity[:n],
                           b.predicted_angular_velocity[:n])

    # ------------------------------------------------------------------ stepping

    def step(self, count: int = 1) -> None:
        """Advance `count` steps of dt (collective over the ranks)."""
        if self.phase_timings:
            self._step_in_phases_each(count)
        elif self.domain.parallel:
            self._step_ranks(count)
        else:
            self._step_stretches(count)

    def _step_stretches(self, count: int) -> None:
        """Every stretch between two rebuilds (or health checks) in one kernel call. On
        K ranks with a native exchange (parallel.native) the same: a call returns after
        an exchange that asks for a rebuild or reports a blow-up, on every rank after
        the same one, and the ranks agree on it here."""
        remaining = count
        start = START_NEW
        while remaining > 0:
            chunk = min(remaining, CHECK_EVERY - self.step_index % CHECK_EVERY)
            done, rebuild, exchange = self._run_kernel(chunk, start)
            remaining -= done
            start = START_NEW
            if exchange is not None:
                start = START_UNPACK  # the message arrived; unpacked unless rebuilding
                rebuild = self._agree(rebuild, *exchange)
            if rebuild:
                self._rebuild(refresh_arrived=exchange is not None)
                start = START_FINISH  # the step in progress goes on with its forces
            if done and self.step_index % CHECK_EVERY == 0:
                self.check_health()
        if self.domain.parallel:
            self._agree_on_overlap()

    def _step_ranks(self, count: int) -> None:
        """K ranks: one Alltoallv a step, made by the step kernel itself where the MPI
        allows (parallel.native: the one-rank loop), else by one kernel call and one
        Alltoallv a step."""
        if self.domain.native_in_use:
            self._step_stretches(count)
        else:
            self._step_ranks_python(count)

    def _step_ranks_python(self, count: int) -> None:
        """K ranks: one kernel call and one Alltoallv a step. A call ends after the
        next step's first half with its ghost refresh message packed (stepping); the
        exchange is also the agreement on rebuilding and on a blow-up overlap. The call
        that ends a step() or precedes a health check stops at the step's end."""
        remaining = count
        begun = False
        wish = False
        while remaining > 0:
            if not begun:
                wish = self._run_kernel(1, START_NEW)[1]  # the first half only
            started = time.perf_counter()
            rebuild = self._agree(wish, *self.domain.exchange_packed())
            self.timings["communication"] += time.perf_counter() - started
            start = START_UNPACK
            if rebuild:
                self._rebuild(refresh_arrived=True)
                start = START_FINISH
            at_end = remaining == 1 or (self.step_index + 1) % CHECK_EVERY == 0
            done, wish, _ = self._run_kernel(1 if at_end else 2, start)
            remaining -= done
            begun = not at_end
            if self.step_index % CHECK_EVERY == 0:
                self.check_health()
        self._agree_on_overlap()

    def _step_in_phases_each(self, count: int) -> None:
        """`count` per-phase steps; on K ranks the last one's overlap agreed on."""
        for _ in range(count):
            self._step_in_phases()
        if self.domain.parallel:
            self._agree_on_overlap()

    def _step_in_phases(self) -> None:
        """One step as separate kernel calls, each timed: the first half
        (stepping.begin_step), the rebuild or ghost refresh, then forces and the closing
        kick."""
        started = time.perf_counter()
        bodies, _, _, _, settings, _, _ = self._kernel_args()
        moved = bool(begin_step(bodies, settings))
        self.timings["integration"] += time.perf_counter() - started
        if self.domain.parallel:
            started = time.perf_counter()
            moved = self._agree(moved, *self.domain.refresh_ghosts(moved, self._worst_overlap))
            self.timings["communication"] += time.perf_counter() - started
        if moved:
            self._rebuild()
        self._run_kernel(1, START_FINISH)
        if self.step_index % CHECK_EVERY == 0:
            self.check_health()

    # ------------------------------------------------------------------ checks

    def mechanical_energy(self) -> float:
        """Kinetic + gravitational potential + elastic contact energy of all ranks [J]
        (collective; each contact counted once, by the owner of its lower-id body)."""
        return self._energies()[1]

    def _summed_state(self) -> np.ndarray:
        """All ranks' [rows with a non-finite position or velocity, kinetic energy,
        gravitational potential, the normal springs' elastic energy of the last
        evaluation] (dynamics.integrator.owned_energies; collective, one Allreduce)."""
        b = self.bodies
        local = np.empty(4)
        owned_energies(int(b.n_owned), b.position, b.velocity, b.quaternion,
                       b.angular_momentum, b.inv_inertia, b.mass, self.gravity, local)
        local[3] = self.stats.elastic_energy
        return self.domain.sum(local)

    def _energies(self) -> tuple[float, float]:
        """(kinetic, mechanical) energy of all ranks: kinetic + gravity + the normal
        springs' elastic energy of the last evaluation. The tangential springs' is left
        out: it is never negative, so the mechanical energy of a passive system never
        exceeds its value at a moment when they hold none (the energy check's reference,
        taken at the set-up, where every spring is fresh). Collective."""
        _, kinetic, potential, elastic = self._summed_state()
        return float(kinetic), float(kinetic + potential + elastic)

    def kinetic_energy(self) -> float:
        """Total kinetic energy of all ranks [J] (collective)."""
        return float(self._summed_state()[1])

    def _refuse_non_finite(self) -> None:
        """One rank, at a rebuild: a non-finite centre stops the run here, before the
        cell list (a body that went NaN triggers no rebuild itself, but another body
        may before the next health check)."""
        finite = np.isfinite(self.bodies.position).all(axis=1)
        if not finite.all():
            raise self._non_finite_error("position", self.bodies.id[~finite][:10].tolist())

    def _non_finite_error(self, what: str, ids: list[int]) -> RunError:
        return RunError(f"blow-up at step {self.step_index} (t = {self.time:.6g} s): "
                        f"non-finite {what} of particle id(s) {ids}")

    def check_health(self) -> None:
        """Stop the run (RunError, on every rank) on a non-finite state or on energy
        gained in a passive system. Collective. Refreshes the bodies' angular velocities
        (what the output and the tests read after step())."""
        b = self.bodies
        n = b.n_owned
        b.refresh_angular_velocity()
        not_finite, kinetic, potential, elastic = self._summed_state()
        if not_finite:
            finite = (np.isfinite(b.position[:n]).all(axis=1)
                      & np.isfinite(b.velocity[:n]).all(axis=1))
            raise self._non_finite_error(
                "position or velocity", self.domain.gather_ids(b.id[:n][~finite][:10])[:10])
        kinetic, energy = float(kinetic), float(kinetic + potential + elastic)
        self._peak_kinetic = max(self._peak_kinetic, kinetic)
        if self._reference_energy is None:  # a checkpoint from before the set-up's reference
            self._reference_energy = energy
            return
        gained = energy - self._reference_energy
        if self._peak_kinetic > 0.0 and gained > ENERGY_GAIN_FRACTION * self._peak_kinetic:
            speed2 = np.einsum("ij,ij->i", b.velocity[:n], b.velocity[:n])
            fastest = self.domain.gather_ids(b.id[:n][np.argsort(-speed2)[:5]])
            raise RunError(
                f"blow-up at step {self.step_index} (t = {self.time:.6g} s): mechanical energy "
                f"rose by {gained:.3g} J ({gained / self._peak_kinetic:.1%} of the peak kinetic "
                f"energy) in a system without energy input; among the fastest particle id(s) "
                f"{fastest}; reduce dt (now {self.dt:.3g} s)")

    def _check_overlaps(self, stop: bool = True) -> None:
        """Record the last evaluation's deepest overlap and what it is between; on one
        rank stop at once (when `stop`), on several the ranks agree on it in the next
        ghost refresh (`_agree`)."""
        pair_stats, wall_stats = self._pair_stats, self._wall_stats
        self._worst_overlap = max(pair_stats[STAT_MAX_OVERLAP_RATIO],
                                  wall_stats[STAT_MAX_OVERLAP_RATIO])
        self._worst_overlap_ids = NO_OVERLAP
        if self._worst_overlap > MAX_OVERLAP_FRACTION:
            if pair_stats[STAT_MAX_OVERLAP_RATIO] >= wall_stats[STAT_MAX_OVERLAP_RATIO]:
                i, j = int(pair_stats[STAT_WORST_I]), int(pair_stats[STAT_WORST_J])
                id_i, id_j = int(self.bodies.id[i]), int(self.bodies.id[j])
                self._worst_overlap_ids = (min(id_i, id_j), max(id_i, id_j), -1)
            else:
                i, w = int(wall_stats[STAT_WORST_I]), -2 - int(wall_stats[STAT_WORST_J])
                self._worst_overlap_ids = (int(self.bodies.id[i]), -1, w)
            if stop and not self.domain.parallel:
                self._raise_overlap(self._worst_overlap, _overlap_between(self._worst_overlap_ids),
                                    self._impact_speed_at_limit(self._worst_overlap_ids))

    def _refuse_initial_overlap(self) -> None:
        """Bad input (exit 2), not a blow-up: the set-up's force evaluation found two
        bodies, or a body and a wall, overlapping beyond the blow-up limit. Only explicit
        [[particles]] can (insertion keeps a gap and stays clear of the walls), so the
        line names the later one's position and what it overlaps. Collective."""
        worst = (self._worst_overlap, *self._worst_overlap_ids)
        if self.domain.parallel:
            worst = max(self.domain.comm.allgather(worst))
        deepest, first, second, wall = worst
        if not deepest > MAX_OVERLAP_FRACTION:
            return
        moved = second if second >= 0 else first
        other = (f"particle {first}" if second >= 0 else
                 f"the wall through {list(self.walls[wall].point)} with normal "
                 f"{list(self.walls[wall].normal)}")
        raise initial_overlap_error(self.scene, moved, other, deepest, MAX_OVERLAP_FRACTION)

    def _agree(self, wish: bool, others_rebuild: bool, others_overlap: float) -> bool:
        """After the ghost refresh, whose header carried every rank's wish to rebuild and
        deepest overlap: stop every rank together on a blow-up overlap anywhere; True
        when some rank must rebuild."""
        deepest = max(self._worst_overlap, others_overlap)
        if deepest > MAX_OVERLAP_FRACTION:
            ids = self._worst_overlap_ids
            reports = [report for report in self.domain.comm.allgather(
                (ids, self._impact_speed_at_limit(ids) if ids != NO_OVERLAP else 0.0))
                if report[0] != NO_OVERLAP]
            what = " / ".join(sorted({_overlap_between(ids) for ids, _ in reports}))
            self._raise_overlap(deepest, what, np.nanmin([speed for _, speed in reports] + [math.inf]))
        return bool(wish or others_rebuild)

    def _agree_on_overlap(self) -> None:
        """K ranks, at the end of step(): the last evaluation's deepest overlap, which
        the next step's refresh would have carried, agreed on now (one Allreduce a
        call), so a blow-up in a call's last step stops the run too."""
        deepest = float(self.domain.max(np.array([self._worst_overlap]))[0])
        self._agree(False, False, deepest)

    def _impact_speed_at_limit(self, ids: tuple[int, int, int]) -> float:
        """The head-on impact speed at which Hertz's law alone takes the pair `ids`
        (_worst_overlap_ids); NaN when a body of it is not on this rank any more."""
        first, second, wall = ids
        rows = [np.flatnonzero(self.bodies.id == body) for body in (first, second) if body >= 0]
        if any(row.size == 0 for row in rows):
            return math.nan
        names = [self.shape_names[int(self.bodies.shape[row[0]])] for row in rows]
        if wall >= 0:
            return impact_speed_for_overlap(self.scene, names[0], self.walls[wall].material,
                                            MAX_OVERLAP_FRACTION, on_wall=True)
        return impact_speed_for_overlap(self.scene, names[0], names[1], MAX_OVERLAP_FRACTION)

    def _raise_overlap(self, worst: float, what: str, impact_speed: float) -> None:
        # Too deep an overlap is too large a step for the contact, or an impact harder
        # than the material's stiffness takes at any step: say which speed tells them apart.
        faster = (f"Hertz's law reaches the limit in a head-on impact at {impact_speed:.3g} m/s: "
                  f"if they met faster" if math.isfinite(impact_speed) else "if they met too fast")
        raise RunError(
            f"blow-up at step {self.step_index} (t = {self.time:.6g} s): overlap of {what} is "
            f"{worst:.2f} x the smaller equal-volume radius (limit {MAX_OVERLAP_FRACTION}); "
            f"{faster}, the material is too soft for the impact (raise youngs_modulus or lower "
            f"the speeds), else reduce dt (now {self.dt:.3g} s)")

    def balance(self, by_time: bool = False) -> float:
        """Move the slab boundaries so each rank's cost is equal, then migrate.

        A body's cost is 1 + its candidate element pairs, a proxy for its share of the
        force kernel. by_time: scale each rank's costs to the force-kernel time it
        measured since the last balance (the rank totals measured, their spread along
        the axis the proxy's); ignored when some rank measured none. The measured time
        predicts the next window's time shares better than any count, but balancing on
        it was no better on this noisy machine (benchmarks/README.md, "Cost proxy"), so
        the counts, which are deterministic, are the default. Returns the imbalance
        (max / mean of the cost) before. Collective."""
        b = self.bodies
        n = b.n_owned
        pair_rows = np.concatenate([self.pairs[:, 0], self.pairs[:, 2]])
        cost = 1.0 + np.bincount(pair_rows[pair_rows < n], minlength=n)[:n].astype(np.float64)
        spent = self.timings["forces"] - self._forces_at_balance
        self._forces_at_balance = self.timings["forces"]
        if by_time and np.all(self.domain.costs_per_rank(spent) > 0.0) and n:
            cost *= spent / cost.sum()
        before = self.domain.costs_per_rank(float(cost.sum()))
        self.domain.rebalance(b.position[:n, self.domain.axis], cost)
        self._rebuild()
        return float(before.max() / before.mean()) if before.mean() > 0 else 1.0

    # ------------------------------------------------------------------ views

    def own_orientations(self) -> np.ndarray:
        return self.bodies.own_quaternions(self.table)

    def contact_count(self) -> int:
        """Touching element pairs and element-wall contacts of all ranks, each counted
        once (a pair by the owner of its lower-id body). Collective."""
        touching = self.pair_history.ints[:, TOUCHING] == 1
        local = np.count_nonzero(touching & (self.pairs[:, 0] < self.bodies.n_owned))
        local += int(self.wall_history.ints[:, TOUCHING].sum())
        return int(self.domain.sum(np.array([float(local)]))[0])


# ---------------------------------------------------------------------- pardem run


def run(scene: Scene, out: str, restart: str | None = None, console=None,
        stops: StopRequests | None = None) -> Simulation:
    """`pardem run`: simulate the scene to its end on every rank of COMM_WORLD, writing
    frames to `out` (collective HDF5: each rank writes its own bodies) and checkpoints
    to `<out>.restart.h5`; with `restart`, continue from that checkpoint, writing the
    frames after its time. `stops` (installed by the command line): on a signal it
    caught, write the checkpoint and raise RunStopped (pardem.stop_signals)."""
    from mpi4py import MPI

    from pardem.cli.progress import Progress
    from pardem.io.checkpoint import read_checkpoint, write_checkpoint
    from pardem.io.frames import FrameWriter
    from pardem.io.paths import checkpoint_path_for

    comm = MPI.COMM_WORLD
    say = console.info if console is not None else (lambda line: None)
    detail = console.detail if console is not None else (lambda line: None)
    started = time.perf_counter()
    if restart is not None:
        checkpoint = read_checkpoint(restart)
        sim = Simulation.from_checkpoint(scene, checkpoint, comm=comm, notify=say)
        held = len(checkpoint.bodies["id"])  # told once the checkpoint is known to fit
        if held != scene.particle_count and console is not None:
            console.warn(f"{restart}: bodies: warning: the checkpoint holds {held} bodies, the "
                         f"scene's particles and inserts {scene.particle_count}; the run goes on "
                         f"with the checkpoint's (a restart takes its bodies from there)")
        say(f"pardem: restarting from {restart} at step {sim.step_index} "
            f"(t = {sim.time:.6g} s)")
    else:
        sim = Simulation(scene, comm=comm, notify=say)
    steps = scene.simulation.step_count(sim.dt)
    first_step = sim.step_index
    if restart is not None and first_step >= steps:
        say(f"pardem: the checkpoint is at step {first_step}, the scene's end is step "
            f"{steps}: nothing is left to run (raise the scene's t_end or steps to go on); "
            f"no output written")
        return sim
    output_every = scene.simulation.steps_between_frames(sim.dt)
    balance_every = sim.balance_every_steps
    checkpoint_every = (max(1, int(round(scene.simulation.checkpoint_every / sim.dt)))
                        if scene.simulation.checkpoint_every > 0 else 0)
    checkpoint_path = checkpoint_path_for(out)
    n_bodies = int(sim.domain.sum(np.array([float(sim.bodies.n_owned)]))[0])
    say(f"pardem: {n_bodies} bodies, {len(sim.shape_names)} shape(s), "
        f"{len(sim.walls)} wall(s); dt = {sim.dt:.4g} s, {steps} steps, a frame every "
        f"{output_every} steps -> {out}; {comm.size} rank(s), slabs along "
        f"{scene.simulation.decomposition_axis}; set-up {time.perf_counter() - started:.1f} s")
    # a restart's rate and ETA count the steps run here, not those before the checkpoint
    progress = Progress(steps, start_step=first_step,
                        enabled=console is not None and console.verbosity > 0
                        and comm.rank == 0)
    cost_at_frame = sim.timings["forces"]
    imbalance = 1.0
    settings = scene.simulation
    rest = (RestMonitor(settings.stop_at_rest, settings.rest_hold)
            if settings.stop_at_rest > 0.0 else None)
    stopped_at_rest = False
    if rest is not None:
        rest_scale = _rest_energy_scale(sim, n_bodies) * n_bodies
        say(f"pardem: stops early once at rest: kinetic energy per body below "
            f"{rest.threshold:g} m g d_eq at every frame for {rest.hold:g} s")

    def write(writer: FrameWriter) -> None:
        b = sim.bodies
        n = b.n_owned
        b.refresh_angular_velocity()
        failures = int(sim.domain.sum(np.array([float(sim.stats.total_solver_failures)]))[0])
        writer.write_frame(
            sim.step_index, sim.time, b.id[:n].copy(), b.shape[:n].astype(np.int32),
            b.position[:n].copy(), sim.own_orientations()[:n], b.velocity[:n].copy(),
            b.angular_velocity[:n].copy(), sim.domain.slab_bounds.astype(np.float64),
            float(imbalance), failures)

    with FrameWriter(out, comm, scene, sim.table, sim.dt) as writer:
        if restart is None:  # a restart's frame at its start is in the earlier output
            write(writer)
        while sim.step_index < steps:
            # the next frame, balance, checkpoint or the end; and a look at the signals
            boundary = min(steps, (sim.step_index // output_every + 1) * output_every)
            for every in (balance_every, checkpoint_every):
                if every:
                    boundary = min(boundary, (sim.step_index // every + 1) * every)
            next_stop = boundary
            if stops is not None:
                poll = stops.poll_steps
                next_stop = min(boundary, (sim.step_index // poll + 1) * poll)
            stretch_started, stretch = time.perf_counter(), next_stop - sim.step_index
            sim.step(stretch)
            if stops is not None and (number := stops.agreed(
                    sim.domain, (time.perf_counter() - stretch_started) / stretch)):
                if sim.step_index % output_every == 0 or sim.step_index == steps:
                    write(writer)  # this step's frame: the restart writes only later ones
                write_checkpoint(checkpoint_path, sim)
                raise RunStopped(
                    f"pardem: stopped by {signal_name(number)} at step {sim.step_index} "
                    f"(t = {sim.time:.6g} s) with checkpoint {checkpoint_path}; go on with "
                    f"--restart {checkpoint_path} --out NEW.h5 (the frames so far: "
                    f"{writer.partial_path})", number)
            if sim.step_index < boundary:
                continue  # a stop only to look at the signals
            if balance_every and sim.step_index % balance_every == 0:
                before = sim.balance()
                detail(f"pardem: step {sim.step_index}: balanced slabs "
                    f"{np.array2string(sim.domain.slab_bounds, precision=4)}; imbalance "
                    f"before {before:.2f}")
            contacts = sim.contact_count()
            failures = int(sim.domain.sum(np.array([float(sim.stats.total_solver_failures)]))[0])
            progress.update(sim.step_index, sim.time, contacts, failures)
            if sim.step_index % output_every == 0 or sim.step_index == steps:
                costs = sim.domain.costs_per_rank(sim.timings["forces"] - cost_at_frame)
                cost_at_frame = sim.timings["forces"]
                imbalance = float(costs.max() / costs.mean()) if costs.mean() > 0 else 1.0
                write(writer)
                if rest is not None and rest.update(sim.time, sim.kinetic_energy() / rest_scale):
                    progress.total = sim.step_index  # the run ends here: 100 %
                    stopped_at_rest = True
                    break
            if checkpoint_every and sim.step_index % checkpoint_every == 0 \
                    and sim.step_index < steps:  # the last one follows the loop
                write_checkpoint(checkpoint_path, sim)
        if checkpoint_every:
            write_checkpoint(checkpoint_path, sim)
    contacts = sim.contact_count()
    failures = int(sim.domain.sum(np.array([float(sim.stats.total_solver_failures)]))[0])
    progress.finish(sim.step_index, sim.time, contacts, failures)
    if stopped_at_rest:
        say(f"pardem: at rest at t = {sim.time:.6g} s (kinetic energy per body "
            f"{rest.latest:.3g} m g d_eq, below {rest.threshold:g} since "
            f"t = {rest.below_since:.6g} s): stopped before t_end")
    wall = time.perf_counter() - started
    steps = sim.step_index - first_step  # the steps this run took (a restart, an early stop)
    kinetic = sim.kinetic_energy()
    if scene.container is not None:
        lo, hi = scene.container.lo, scene.container.hi
        b = sim.bodies
        n = b.n_owned
        z = np.concatenate(comm.allgather(b.position[:n, 2])) if comm.size > 1 else b.position[:n, 2]
        shapes = np.concatenate(comm.allgather(b.shape[:n])) if comm.size > 1 else b.shape[:n]
        radius = sim.table.shape_equal_radius[shapes]
        fraction = global_packing_fraction(sim.table.shape_volume[shapes], z, radius, lo[2],
                                           (hi[0] - lo[0]) * (hi[1] - lo[1]))
        say(f"pardem: global packing fraction {fraction:.4f} (particle volume / floor area x "
            f"bed height {bed_height(z, radius, lo[2]) * 1e3:.2f} mm; kinetic energy "
            f"{kinetic:.3g} J)")
    say(f"pardem: done in {wall:.1f} s ({steps / max(wall, 1e-9):,.0f} steps/s, "
        f"{steps * n_bodies / max(wall, 1e-9):,.0f} particle-steps/s); solver failures "
        f"{failures}; wrote {out}")
    return sim


def _rest_energy_scale(sim: Simulation, n_bodies: int) -> float:
    """m g d_eq of the mean body over all ranks [J] (collective): the rest criterion's
    unit, as analysis.bed.kinetic_scale takes it from an output frame."""
    b = sim.bodies
    n = b.n_owned
    mass, diameter = sim.domain.sum(np.array([
        float(np.sum(b.mass[:n])), float(np.sum(2.0 * sim.table.shape_equal_radius[b.shape[:n]]))]))
    count = max(n_bodies, 1)
    return mass / count * float(np.linalg.norm(sim.gravity)) * diameter / count
