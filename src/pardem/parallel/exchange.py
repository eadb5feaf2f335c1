"""Migration and ghost exchange between slabs (design.md "One step", "Ghosts").

Per-body data is a dict name -> array with leading dimension N (8-byte items: int64,
float64; any trailing shape); every rank passes the same names, dtypes and trailing
shapes. A body travels as one row of words holding all its arrays (pardem.parallel.rows),
so a migration (bodies and their history rows) or a full ghost exchange is one Alltoallv.
The per-step ghost refresh sends one packed float64 block through buffers allocated once
per plan.

Every rank makes every collective in the same order; an error found on one rank is
agreed on before anyone raises, so all ranks raise together.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import accumulate

import numpy as np
from mpi4py import MPI

from pardem.contact.broad import ELEMENT_BITS
from pardem.contact.history import ContactHistory
from pardem.jit import kernel
from pardem.parallel.refresh import (HEADER_OVERLAP, HEADER_REBUILD, REFRESH_HEADER,
                                     pack_refresh_call, unpack_refresh_call)
from pardem.parallel.rows import (WORD_BYTES, copy_rows, empty_arrays, gathered,
                                  row_layout, scatter_rows, scattered, word_views)
from pardem.parallel.slabs import OutsideDomainError, SlabDecomposition

# The pose and velocity state a ghost needs between rebuilds (bodies.py names).
REFRESH_NAMES = ("position", "quaternion", "velocity", "angular_momentum")


# ---------------------------------------------------------------- messages of rows

def _alltoallv_sections(comm: MPI.Comm, sections: list[np.ndarray], send_counts: np.ndarray,
                        recv_counts: np.ndarray) -> list[np.ndarray]:
    """One Alltoallv of several int64 row matrices (pardem.parallel.rows): sections[s]
    (rows grouped by destination, send_counts[:, s] rows to each rank) travel in one
    message a rank, section after section; returns the received matrices, rows grouped
    by source. Counts are in words: within MPI's int32 up to 16 GB a message."""
    # Python ints and lists throughout: K x S values, where each NumPy call costs more
    # than its arithmetic (they were 55 us of a 60 us call)
    widths = [section.shape[1] for section in sections]
    send_counts, recv_counts = np.asarray(send_counts).tolist(), np.asarray(recv_counts).tolist()
    pieces = []
    taken = [0] * len(sections)
    for counts in send_counts:
        for s, count in enumerate(counts):
            if count:
                pieces.append(sections[s][taken[s]:taken[s] + count].reshape(-1))
                taken[s] += count
    send = np.concatenate(pieces) if pieces else np.empty(0, dtype=np.int64)
    send_words = [sum(c * w for c, w in zip(counts, widths)) for counts in send_counts]
    recv_words = [sum(c * w for c, w in zip(counts, widths)) for counts in recv_counts]
    received = np.empty(sum(recv_words), dtype=np.int64)
    comm.Alltoallv([send, (send_words, list(accumulate(send_words[:-1], initial=0))),
                    MPI.INT64_T],
                   [received, (recv_words, list(accumulate(recv_words[:-1], initial=0))),
                    MPI.INT64_T])
    # each source's message holds its sections one after the other: one matrix a
    # section (views of the message where a single source sent that section)
    parts = [[] for _ in sections]
    at = 0
    for counts in recv_counts:
        for s, count in enumerate(counts):
            if count:
                size = count * widths[s]
                parts[s].append(received[at:at + size].reshape(count, widths[s]))
                at += size
    return [(part[0] if len(part) == 1 else np.concatenate(part)) if part
            else np.empty((0, width), dtype=np.int64) for part, width in zip(parts, widths)]


def _history_arrays(history: ContactHistory) -> dict[str, np.ndarray]:
    return {"keys": history.keys, "floats": history.floats, "ints": history.ints}


def _history_from(arrays: dict[str, np.ndarray]) -> ContactHistory:
    return ContactHistory(np.ascontiguousarray(arrays["keys"]),
                          np.ascontiguousarray(arrays["floats"]),
                          np.ascontiguousarray(arrays["ints"]))


# ---------------------------------------------------------------- migration

@dataclass
class Migration:
    """The owned state after a migration, rows sorted by global id."""

    arrays: dict[str, np.ndarray]
    pair_history: ContactHistory
    wall_history: ContactHistory
    bodies_sent: int      # bodies that left this rank
    bytes_sent: int       # bytes of bodies and history rows this rank sent


def _destinations(body_ids: np.ndarray, moving_ids_sorted: np.ndarray,
                  moving_dest_sorted: np.ndarray) -> np.ndarray:
    """New owner of each body id if it is moving, else -1."""
    if moving_ids_sorted.size == 0:
        return np.full(body_ids.shape, -1, dtype=np.int64)
    where = np.minimum(np.searchsorted(moving_ids_sorted, body_ids), moving_ids_sorted.size - 1)
    return np.where(moving_ids_sorted[where] == body_ids, moving_dest_sorted[where], -1)


def _history_routes(history: ContactHistory, body_sides: int, moving_ids_sorted: np.ndarray,
                    moving_dest_sorted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, destination) of every history row that involves a moving body, grouped
    by destination. A row goes to the new owner of each moving body in it: both ranks
    of a pair across a boundary evaluate it, so both need its history."""
    rows, dests = [], []
    first_dest = _destinations(history.keys[:, 0] >> ELEMENT_BITS, moving_ids_sorted,
                               moving_dest_sorted)
    rows.append(np.flatnonzero(first_dest >= 0))
    dests.append(first_dest[rows[0]])
    if body_sides == 2:
        second_dest = _destinations(history.keys[:, 1] >> ELEMENT_BITS, moving_ids_sorted,
                                    moving_dest_sorted)
        extra = np.flatnonzero((second_dest >= 0) & (second_dest != first_dest))
        rows.append(extra)
        dests.append(second_dest[extra])
    all_rows = np.concatenate(rows)
    all_dests = np.concatenate(dests)
    order = np.argsort(all_dests, kind="stable")
    return all_rows[order], all_dests[order]


def _kept_history(history: ContactHistory, body_sides: int,
                  owned_ids_sorted: np.ndarray) -> ContactHistory:
    """Rows that still involve a body this rank owns after the migration."""
    return history.involving(owned_ids_sorted, body_sides)


def count_changes(comm: MPI.Comm, decomposition: SlabDecomposition, ids: np.ndarray,
                  owner: np.ndarray, ghosts_changed: bool = True) -> tuple[int, int]:
    """Collective: (the number of bodies that change rank, the number of ranks whose
    ghost sends changed: `ghosts_changed` summed), over all ranks, in one Allreduce;
    every rank raises OutsideDomainError naming all lost bodies (a non-finite centre:
    in no slab)."""
    outside = owner < 0
    local = np.array([np.count_nonzero(outside), np.count_nonzero(owner != comm.rank),
                      int(bool(ghosts_changed))], dtype=np.int64)
    total = np.zeros(3, dtype=np.int64)
    comm.Allreduce(local, total)
    if total[0] == 0:
        return int(total[1]), int(total[2])
    # Error path only: a pickled gather of the few lost ids is fine here.
    lost = np.sort(np.concatenate(comm.allgather(ids[outside])).astype(np.int64))
    raise OutsideDomainError(lost, decomposition.axis, decomposition.lo, decomposition.hi)


def migrate(comm: MPI.Comm, decomposition: SlabDecomposition,
            arrays: dict[str, np.ndarray], pair_history: ContactHistory,
            wall_history: ContactHistory | None = None,
            leaving: int | None = None) -> Migration:
    """Send every owned body whose centre left this rank's slab to its new owner.

    arrays must hold "id" (int64) and "position" (N, 3) and only owned rows. A body
    carries all its arrays; pair-history rows go to the new owner of each moving body in
    them (keys [id_i << 20 | e_i, id_j << 20 | e_j]), wall-history rows (keys
    [id << 20 | e, wall]) with their body. Afterwards a rank keeps the history rows
    that involve one of its owned bodies. Raises OutsideDomainError on every rank when
    a centre is in no slab (non-finite) on any rank (the caller: RunError, exit 1).
    `leaving`: the count_changes the caller already made (its first value), else made
    here.
    """
    if wall_history is None:
        wall_history = ContactHistory.empty()
    ranks, me = comm.size, comm.rank
    if decomposition.ranks != ranks:
        raise ValueError(f"{decomposition.ranks} slabs for {ranks} ranks")
    ids = np.asarray(arrays["id"], dtype=np.int64)
    owner = decomposition.slab_index(arrays["position"][:, decomposition.axis])
    if leaving is None:
        leaving = count_changes(comm, decomposition, ids, owner)[0]
    if leaving == 0:
        # No body changes rank anywhere (most rebuilds): no messages, and every history
        # row still involves an owned body (the pair list has no ghost-ghost pairs).
        if np.any(ids[1:] < ids[:-1]):
            order = np.argsort(ids, kind="stable")
            arrays = {name: np.ascontiguousarray(array[order]) for name, array in arrays.items()}
        return Migration(arrays, pair_history, wall_history, 0, 0)

    moving = np.flatnonzero(owner != me)
    moving = moving[np.argsort(owner[moving], kind="stable")]
    staying = np.flatnonzero(owner == me)
    by_id = np.argsort(ids[moving])
    moving_ids_sorted = ids[moving][by_id]
    moving_dest_sorted = owner[moving][by_id]

    pair_rows, pair_dest = _history_routes(pair_history, 2, moving_ids_sorted,
                                           moving_dest_sorted)
    wall_rows, wall_dest = _history_routes(wall_history, 1, moving_ids_sorted,
                                           moving_dest_sorted)
    body_layout = row_layout(arrays)
    history_layout = row_layout(_history_arrays(pair_history))

    send_counts = np.zeros((ranks, 4), dtype=np.int64)
    send_counts[:, 0] = np.bincount(owner[moving], minlength=ranks)
    send_counts[:, 1] = np.bincount(pair_dest, minlength=ranks)
    send_counts[:, 2] = np.bincount(wall_dest, minlength=ranks)
    send_counts[:, 3] = body_layout.words
    recv_counts = np.zeros_like(send_counts)
    comm.Alltoall(send_counts, recv_counts)
    # Every rank sees every rank's row size, so all agree on a mismatch.
    if np.any(recv_counts[:, 3] != recv_counts[0, 3]):
        raise ValueError("ranks pass per-body arrays of different names, dtypes or shapes: "
                         f"row sizes {recv_counts[:, 3].tolist()} words")

    sources = word_views(arrays, body_layout)
    received, pair_arrived, wall_arrived = _alltoallv_sections(
        comm, [gathered(sources, moving, body_layout),
               gathered(word_views(_history_arrays(pair_history), history_layout),
                        pair_rows, history_layout),
               gathered(word_views(_history_arrays(wall_history), history_layout),
                        wall_rows, history_layout)],
        send_counts[:, :3], recv_counts[:, :3])
    received_ids = received[:, body_layout.column("id")]  # an int64 field of one word
    merged_ids = np.concatenate([ids[staying], received_ids])
    order = np.argsort(merged_ids, kind="stable")
    # where each staying and each received row goes: two row writes, not a join and a
    # gather (the join's copies were a tenth of a migrating rebuild)
    place = np.empty_like(order)
    place[order] = np.arange(order.size)
    new_arrays, targets = empty_arrays(body_layout, order.size)
    copy_rows(sources, staying, targets, place[:staying.size])
    scatter_rows(received, targets, place[staying.size:])
    owned_ids_sorted = merged_ids[order]

    histories = []
    for history, rows, sides in ((pair_history, pair_arrived, 2), (wall_history, wall_arrived, 1)):
        arrived = _history_from(scattered(rows, history_layout))
        histories.append(_kept_history(history, sides, owned_ids_sorted).unpack(arrived))

    bytes_sent = WORD_BYTES * (moving.size * body_layout.words
                               + (pair_rows.size + wall_rows.size) * history_layout.words)
    return Migration(new_arrays, histories[0], histories[1], int(moving.size), int(bytes_sent))


# ---------------------------------------------------------------- ghosts

@dataclass
class GhostPlan:
    """Which owned rows go to which rank as ghosts; reused until the next rebuild.

    Ghost rows follow the owned rows, grouped by source rank and, within a source, in
    its owned-row order (by id after a migration). The refresh message layout is
    pardem.parallel.refresh's: offsets in float64 of each rank's message (header
    first), row ranges by rank.
    """

    comm: MPI.Comm
    n_owned: int
    send_rows: np.ndarray      # (S,) owned rows, grouped by destination rank
    send_counts: np.ndarray    # (K,) rows to each rank
    recv_counts: np.ndarray    # (K,) ghost rows from each rank
    refresh_names: tuple[str, ...] = ()
    refresh_widths: tuple[int, ...] = ()
    full_row_bytes: int = 0
    # made with the buffers by exchange_ghosts
    send_row_start: np.ndarray = field(default_factory=lambda: np.zeros(1, dtype=np.int64))
    recv_row_start: np.ndarray = field(default_factory=lambda: np.zeros(1, dtype=np.int64))
    send_at: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    recv_at: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    send_buffer: np.ndarray = field(default_factory=lambda: np.empty(0))
    recv_buffer: np.ndarray = field(default_factory=lambda: np.empty(0))
    # the message's int32 (send counts, send displacements, receive counts, receive
    # displacements), for a kernel that makes the Alltoallv itself (parallel.native),
    # and the same as mpi4py's buffer specs (refresh_ghosts, the Python exchange)
    refresh_layout: tuple = ()
    refresh_messages: tuple = ()
    header_at: tuple[int, ...] = ()  # where the other ranks' headers are in recv_buffer

    def sends(self, rows: np.ndarray, dest: np.ndarray) -> bool:
        """True when ghost_destinations' (rows, dest) are this plan's sends: the same
        rows to the same ranks, in the same order."""
        return (np.array_equal(rows, self.send_rows)
                and np.array_equal(np.bincount(dest, minlength=self.send_counts.size),
                                   self.send_counts))

    @property
    def n_ghost(self) -> int:
        return int(self.recv_counts.sum())

    @property
    def refresh_bytes_sent(self) -> int:
        return int(self.send_buffer.nbytes)

    @property
    def full_bytes_sent(self) -> int:
        return int(self.send_rows.size * self.full_row_bytes)

    def received_headers(self) -> tuple[bool, float]:
        """From the last refresh: whether another rank wants a rebuild, and the deepest
        overlap ratio it reported (a loop over the few headers: NumPy's fancy indexing
        cost 5 us a step)."""
        buffer = self.recv_buffer
        rebuild = 0.0
        overlap = 0.0
        for at in self.header_at:
            rebuild = max(rebuild, buffer[at + HEADER_REBUILD])
            overlap = max(overlap, buffer[at + HEADER_OVERLAP])
        return bool(rebuild > 0.0), float(overlap)


@kernel(inline="always")
def _searchsorted(values, value, right):
    """np.searchsorted(values, value, side="right" if right else "left") for ascending
    values, NaN after everything as NumPy has it."""
    lo = 0
    hi = values.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if (not (values[mid] > value)) if right else (not (values[mid] >= value)):
            lo = mid + 1
        else:
            hi = mid
    return lo


@kernel
def _slabs_reached(coordinate, extent, bounds, rank, first, last, counts):
    """Each body's first and last slab within its extent (first[i], last[i]) and the
    number of bodies reaching each slab but `rank` (counts)."""
    ranks = bounds.shape[0] - 1
    for i in range(coordinate.shape[0]):
        x = coordinate[i]
        first[i] = min(_searchsorted(bounds[1:], x - extent[i], False), ranks - 1)
        last[i] = _searchsorted(bounds[:-1], x + extent[i], True) - 1
        for slab in range(first[i], last[i] + 1):
            if slab != rank:
                counts[slab] += 1


@kernel
def _fill_destinations(first, last, rank, starts, rows, dests):
    """rows and dests grouped by slab (starts: where each slab's begin), rows ascending."""
    for i in range(first.shape[0]):
        for slab in range(first[i], last[i] + 1):
            if slab != rank:
                rows[starts[slab]] = i
                dests[starts[slab]] = slab
                starts[slab] += 1


def ghost_destinations(decomposition: SlabDecomposition, rank: int, coordinate: np.ndarray,
                       bound_radius: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """(rows, destination rank) of every body of `rank` whose bounding sphere comes
    within `reach` of another slab: bounds[s] - reach - r <= x <= bounds[s+1] + reach + r.
    The slabs that qualify are contiguous, so each body has a range [first, last].
    Grouped by destination, rows ascending within each. Two passes over the bodies in
    Numba (NumPy's masks a slab cost a twelfth of a rebuild)."""
    x = np.ascontiguousarray(coordinate, dtype=np.float64)
    extent = reach + np.ascontiguousarray(bound_radius, dtype=np.float64)
    first = np.empty(x.size, dtype=np.int64)
    last = np.empty(x.size, dtype=np.int64)
    counts = np.zeros(decomposition.ranks, dtype=np.int64)
    bounds = np.ascontiguousarray(decomposition.bounds, dtype=np.float64)
    _slabs_reached(x, extent, bounds, np.int64(rank), first, last, counts)
    total = int(counts.sum())
    rows = np.empty(total, dtype=np.int64)
    dests = np.empty(total, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    _fill_destinations(first, last, np.int64(rank), starts, rows, dests)
    return rows, dests


def ghost_plan(comm: MPI.Comm, decomposition: SlabDecomposition, position: np.ndarray,
               bound_radius: np.ndarray, reach: float,
               destinations: tuple[np.ndarray, np.ndarray] | None = None) -> GhostPlan:
    """Plan the ghost layer from the owned bodies' positions (N, 3) and bounding radii:
    each body goes to the slabs within its bounding radius + `reach` (ghost_destinations,
    or `destinations`, what it returned for these bodies)."""
    if decomposition.ranks != comm.size:
        raise ValueError(f"{decomposition.ranks} slabs for {comm.size} ranks")
    if destinations is None:
        destinations = ghost_destinations(decomposition, comm.rank,
                                          position[:, decomposition.axis], bound_radius,
                                          reach)
    rows, dest = destinations
    send_counts = np.bincount(dest, minlength=comm.size).astype(np.int64)
    recv_counts = np.zeros_like(send_counts)
    comm.Alltoall(send_counts, recv_counts)
    return GhostPlan(comm, int(position.shape[0]), rows, send_counts, recv_counts)


def exchange_ghosts(plan: GhostPlan, arrays: dict[str, np.ndarray],
                    refresh_names: tuple[str, ...] = REFRESH_NAMES,
                    unrefreshed: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Owned arrays (n_owned rows) -> the same arrays with the ghosts' full rows after
    the owned rows; also sizes the plan's refresh buffers for `refresh_names` (float64),
    those of them in `unrefreshed` at no width: they keep this exchange's values."""
    layout = row_layout(arrays)
    sources = word_views(arrays, layout)
    received, = _alltoallv_sections(plan.comm, [gathered(sources, plan.send_rows, layout)],
                                    plan.send_counts[:, None], plan.recv_counts[:, None])
    n_owned, n_ghost = plan.n_owned, received.shape[0]
    with_ghosts, targets = empty_arrays(layout, n_owned + n_ghost)
    owned_rows = np.arange(n_owned, dtype=np.int64)
    copy_rows(sources, owned_rows, targets, owned_rows)
    scatter_rows(received, targets, np.arange(n_owned, n_owned + n_ghost, dtype=np.int64))
    widths = []
    for name in refresh_names:
        if with_ghosts[name].dtype != np.float64:
            raise ValueError(f"refreshed array {name!r} must be float64")
        widths.append(0 if name in unrefreshed else math.prod(with_ghosts[name].shape[1:]))
    plan.refresh_names = tuple(refresh_names)
    plan.refresh_widths = tuple(widths)
    # The layout in Python ints: K values each, where NumPy's calls cost more than the
    # arithmetic (a quarter of a rebuild's ghost exchange).
    rank, row_width = plan.comm.rank, sum(widths)
    send_counts, recv_counts = plan.send_counts.tolist(), plan.recv_counts.tolist()
    send_length = [0 if d == rank else REFRESH_HEADER + n * row_width
                   for d, n in enumerate(send_counts)]
    recv_length = [0 if s == rank else REFRESH_HEADER + n * row_width
                   for s, n in enumerate(recv_counts)]
    send_at = list(accumulate(send_length, initial=0))
    recv_at = list(accumulate(recv_length, initial=0))
    plan.send_row_start = np.array(list(accumulate(send_counts, initial=0)), dtype=np.int64)
    plan.recv_row_start = np.array(list(accumulate(recv_counts, initial=0)), dtype=np.int64)
    plan.send_at = np.array(send_at[:-1], dtype=np.int64)
    plan.recv_at = np.array(recv_at[:-1], dtype=np.int64)
    plan.header_at = tuple(at for s, at in enumerate(recv_at[:-1]) if s != rank)
    plan.send_buffer = np.zeros(send_at[-1])
    plan.recv_buffer = np.zeros(recv_at[-1])
    # int32, as MPI counts them (NumPy raises OverflowError beyond 2**31 - 1 doubles)
    plan.refresh_layout = tuple(np.array(values, dtype=np.int32) for values in
                                (send_length, send_at[:-1], recv_length, recv_at[:-1]))
    layout_send_counts, send_displs, layout_recv_counts, recv_displs = plan.refresh_layout
    plan.refresh_messages = (
        [plan.send_buffer, (layout_send_counts, send_displs), MPI.DOUBLE],
        [plan.recv_buffer, (layout_recv_counts, recv_displs), MPI.DOUBLE])
    plan.full_row_bytes = WORD_BYTES * layout.words
    return with_ghosts


def refresh_views(plan: GhostPlan, arrays: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """The arrays of plan.refresh_names (owned rows, then ghosts) as (rows, width) views of
    the same memory, all one Numba type: what refresh_ghosts writes into. Made once per
    plan (building them is as dear as the packing). An array the plan does not refresh
    (no width) is an empty (rows, 0) stand-in, so the tuple keeps its type."""
    n_total = plan.n_owned + plan.n_ghost
    views = []
    for name, width in zip(plan.refresh_names, plan.refresh_widths):
        if width == 0:
            views.append(np.empty((n_total, 0)))
            continue
        view = arrays[name].view()
        view.shape = (n_total, width)  # raises rather than write into a copy
        views.append(view)
    return tuple(views)


def refresh_ghosts(plan: GhostPlan, views: tuple[np.ndarray, ...], rebuild: bool = False,
                   overlap: float = 0.0) -> tuple[bool, float]:
    """Overwrite the ghost rows of `views` (refresh_views) in place with the owners'
    current values, and tell the other ranks `rebuild` and `overlap` (the refresh
    header): one Alltoallv of the float64 messages pardem.parallel.refresh lays out, in
    the buffers exchange_ghosts made for the plan. Returns what the others told
    (GhostPlan.received_headers). The step kernels do the packing themselves
    (pardem.stepping); this is the per-phase path's."""
    rank = plan.comm.rank
    pack_refresh_call(views, plan.send_rows, plan.send_row_start, plan.send_at, rank,
                      1.0 if rebuild else 0.0, float(overlap), plan.send_buffer)
    plan.comm.Alltoallv(*plan.refresh_messages)
    unpack_refresh_call(plan.recv_buffer, plan.recv_row_start, plan.recv_at, rank,
                        plan.n_owned, views)
    return plan.received_headers()
