"""This rank's place in the slab decomposition, as the step loop sees it.

`Domain` hides whether the run has one rank or many: with one rank every method is a
cheap no-op (no mpi4py, no ghost code on the step path: a scene pays only for what it
uses); with K ranks it owns the `SlabDecomposition`, the ghost plan and the reductions
the step loop needs, built on `parallel.exchange` and `parallel.balance`.

Per-body arrays travel as a dict name -> array (bodies.Bodies.arrays()). Ghost rows are
refreshed every step between rebuilds with the arrays the force kernels read:
position, quaternion and the predicted end-of-step velocities, so both ranks of a pair
across a slab boundary evaluate it from bit-identical inputs.
"""
from __future__ import annotations

import numpy as np

from pardem.contact.history import ContactHistory
from pardem.errors import InputError, RunError
from pardem.parallel.native import NO_NATIVE, native_exchange
from pardem.parallel.slabs import OutsideDomainError, SlabDecomposition

GHOST_REFRESH = ("position", "quaternion", "predicted_velocity",
                 "predicted_angular_velocity")
# A scene whose elements are all spheres on their bodies' centres reads no orientation
# off a ghost (the sphere sweep poses nothing): its refresh leaves the quaternion out,
# 9 float64 a ghost instead of 13 (benchmarks/README.md, "A sphere bed's refresh").
ORIENTATION = ("quaternion",)


class Domain:
    """The slab layout of a run on `comm` (None or one rank: the serial case)."""

    def __init__(self, comm, axis: int, lo: float, hi: float, halo: float, file: str,
                 ghost_reach: float, ghost_orientation: bool = True):
        """halo: the narrowest slab (the largest bounding diameter + the skin), so that
        ghosts only come from the adjacent slabs. ghost_reach: a body is a ghost of
        every slab within its own bounding radius plus this; the largest bounding
        radius + the skin is enough, since a pair is listed when its bounding spheres
        come within the skin, and only at a rebuild, when ghosts are planned.
        ghost_orientation: the step refreshes the ghosts' quaternions (False: a scene of
        centred spheres, whose ghosts keep the orientation of their last full exchange,
        which nothing reads)."""
        self.comm = comm if comm is not None and comm.size > 1 else None
        self.ranks = 1 if self.comm is None else self.comm.size
        self.rank = 0 if self.comm is None else self.comm.rank
        self.axis = axis
        self.halo = halo
        self.ghost_reach = ghost_reach
        self.unrefreshed = () if ghost_orientation else ORIENTATION
        self.decomposition = SlabDecomposition.equal(axis, lo, hi, self.ranks)
        try:
            self.decomposition.check_width(halo)
        except ValueError as exc:
            raise InputError(file, "simulation.decomposition_axis", str(exc)) from None
        self.plan = None
        self.kernel_args: tuple = ()  # the step kernels' `ghosts` (bind_ghosts)
        self.bytes_exchanged = 0
        # the step kernels make the refresh's Alltoallv themselves (parallel.native)
        # where this MPI allows it and use_native is on (Simulation.native_exchange)
        self.native = native_exchange(self.comm) if self.comm is not None else None
        self.use_native = True
        self.exchange_counters = np.zeros(2)  # that Alltoallv's seconds and count
        self.unchanged_rebuilds = 0  # rebuilds that kept the ghosts (redistribute)

    @property
    def native_in_use(self) -> bool:
        """The step kernels make the ghost refresh's Alltoallv themselves."""
        return self.native is not None and self.use_native

    @property
    def parallel(self) -> bool:
        return self.comm is not None

    @property
    def slab_bounds(self) -> np.ndarray:
        return self.decomposition.bounds

    # ------------------------------------------------------------------ reductions

    def any(self, flag: bool) -> bool:
        if self.comm is None:
            return bool(flag)
        from mpi4py import MPI

        return bool(self.comm.allreduce(bool(flag), op=MPI.LOR))

    def sum(self, values: np.ndarray) -> np.ndarray:
        values = np.ascontiguousarray(values, dtype=np.float64)
        if self.comm is None:
            return values
        total = np.empty_like(values)
        self.comm.Allreduce(values, total)
        return total

    def max(self, values: np.ndarray) -> np.ndarray:
        values = np.ascontiguousarray(values, dtype=np.float64)
        if self.comm is None:
            return values
        from mpi4py import MPI

        out = np.empty_like(values)
        self.comm.Allreduce(values, out, op=MPI.MAX)
        return out

    def gather_ids(self, ids: np.ndarray) -> list[int]:
        ids = [int(i) for i in ids]
        if self.comm is None:
            return sorted(ids)
        return sorted(i for part in self.comm.allgather(ids) for i in part)

    # ------------------------------------------------------------------ bodies

    def keep_owned(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """From the full, identical body set every rank built: this rank's bodies."""
        if self.comm is None:
            return arrays
        try:
            owner = self.decomposition.owner_of(arrays["position"][:, self.axis], arrays["id"])
        except OutsideDomainError as exc:
            raise RunError(f"{exc}") from None
        mine = owner == self.rank
        return {name: np.ascontiguousarray(array[mine]) for name, array in arrays.items()}

    def redistribute(self, arrays: dict[str, np.ndarray], pair_history: ContactHistory,
                     wall_history: ContactHistory, bound_radius_of) -> tuple | None:
        """At a rebuild: migrate bodies that left their slab (with their history), then
        exchange whole ghost bodies. Returns (arrays with ghosts, n_owned, histories),
        or None when no body changes rank and every rank sends the same ghosts as
        before (the same rows, most rebuilds of a pour): the body arrays, the ghost
        plan and its buffers stay, and the ghosts need only their refreshed state
        (unpack_refresh). Collective; one Allreduce decides it for all ranks."""
        if self.comm is None:
            return arrays, len(arrays["id"]), pair_history, wall_history
        from pardem.parallel.exchange import (count_changes, exchange_ghosts,
                                              ghost_destinations, ghost_plan, migrate)

        ids = arrays["id"]
        coordinate = arrays["position"][:, self.axis]
        radius = bound_radius_of(arrays)
        destinations = ghost_destinations(self.decomposition, self.rank, coordinate, radius,
                                          self.ghost_reach)
        # rows are compared as rows: only where the owned rows are still in id order
        # (a migration sorts them) do the same rows hold the same bodies
        same = (self.plan is not None and self.plan.n_owned == ids.size
                and not np.any(ids[1:] < ids[:-1]) and self.plan.sends(*destinations))
        try:
            leaving, changed = count_changes(
                self.comm, self.decomposition, ids,
                self.decomposition.slab_index(coordinate), not same)
            if leaving == 0 and changed == 0:
                self.unchanged_rebuilds += 1
                return None
            moved = migrate(self.comm, self.decomposition, arrays, pair_history,
                            wall_history, leaving=leaving)
        except OutsideDomainError as exc:
            raise RunError(f"lost bodies: {exc}") from None
        owned = moved.arrays
        self.plan = ghost_plan(self.comm, self.decomposition, owned["position"],
                               bound_radius_of(owned), self.ghost_reach,
                               destinations if moved.arrays is arrays else None)
        with_ghosts = exchange_ghosts(self.plan, owned, GHOST_REFRESH, self.unrefreshed)
        self.bytes_exchanged += moved.bytes_sent + self.plan.full_bytes_sent
        return with_ghosts, len(owned["id"]), moved.pair_history, moved.wall_history

    def unpack_refresh(self) -> None:
        """The ghosts' state from the refresh message that arrived last (after a
        redistribute that kept the ghosts, where the step had not unpacked it yet)."""
        from pardem.parallel.refresh import unpack_refresh_call

        plan = self.plan
        unpack_refresh_call(plan.recv_buffer, plan.recv_row_start, plan.recv_at, self.rank,
                            plan.n_owned, self.kernel_args[1])

    def bind_ghosts(self, arrays: dict[str, np.ndarray]) -> None:
        """After redistribute: the body arrays (owned rows, then ghosts) that the ghost
        refresh writes the owners' state into, and what lets the step kernels make the
        refresh's Alltoallv themselves where this MPI allows it (parallel.native)."""
        if self.comm is None:
            return
        from pardem.parallel.exchange import refresh_views

        plan = self.plan
        self.kernel_args = (True, refresh_views(plan, arrays), plan.send_rows,
                            plan.send_row_start, plan.send_at, plan.recv_row_start,
                            plan.recv_at, self.rank, plan.send_buffer, plan.recv_buffer,
                            tuple(self.native if self.native_in_use else NO_NATIVE),
                            plan.refresh_layout, self.exchange_counters)

    def refresh_ghosts(self, rebuild: bool = False, overlap: float = 0.0) -> tuple[bool, float]:
        """The ghosts' pose and predicted velocities from their owners (the arrays of
        bind_ghosts), with this rank's wish to rebuild and deepest overlap ratio for the
        others. Returns (another rank wants a rebuild, their deepest overlap ratio)."""
        from pardem.parallel.exchange import refresh_ghosts

        self.bytes_exchanged += self.plan.refresh_bytes_sent
        return refresh_ghosts(self.plan, self.kernel_args[1], rebuild, overlap)

    def exchange_packed(self) -> tuple[bool, float]:
        """refresh_ghosts for messages a step kernel has packed (kernel_args), which the
        next step kernel call unpacks."""
        plan = self.plan
        plan.comm.Alltoallv(*plan.refresh_messages)
        self.bytes_exchanged += plan.refresh_bytes_sent
        return plan.received_headers()

    def rebalance(self, coordinate: np.ndarray, cost: np.ndarray) -> None:
        """Move the slab boundaries to the cost quantiles (LAMMPS `balance shift`)."""
        if self.comm is None:
            return
        from pardem.parallel.balance import balance

        self.decomposition = balance(self.comm, self.decomposition, coordinate, cost,
                                     self.halo)

    def costs_per_rank(self, cost: float) -> np.ndarray:
        if self.comm is None:
            return np.array([cost])
        return np.array(self.comm.allgather(float(cost)))
