"""Migration and ghost exchange on 2+ ranks: nothing lost, nothing duplicated, bit-exact.

Every rank builds the same global set from one seed, takes a share of it, and checks
its result against what the global set says it must hold.
"""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact.broad import ELEMENT_BITS
from pardem.contact.history import N_FLOAT, N_INT, ContactHistory

AXIS = 2
LO, HI = 0.0, 1.0


def global_bodies(count: int, seed: int) -> dict[str, np.ndarray]:
    """Bodies with every bodies.py array plus other fields and shapes, ids not 0..N-1."""
    rng = np.random.default_rng(seed)
    quaternion = rng.normal(size=(count, 4))
    quaternion /= np.linalg.norm(quaternion, axis=1)[:, None]
    mass = rng.uniform(1.0, 2.0, count)
    return {
        "id": rng.permutation(4 * count)[:count].astype(np.int64),
        "shape": rng.integers(0, 3, count).astype(np.int64),
        "material": rng.integers(0, 2, count).astype(np.int64),
        "position": rng.uniform(LO, HI, (count, 3)),
        "velocity": rng.normal(size=(count, 3)),
        "quaternion": quaternion,
        "angular_momentum": rng.normal(size=(count, 3)),
        "mass": mass,
        "inv_mass": 1.0 / mass,
        "inv_inertia": rng.uniform(1.0, 5.0, (count, 3)),
        "bound_radius": rng.uniform(0.005, 0.03, count),
        "tag": rng.integers(-5, 5, (count, 2, 2)).astype(np.int64),
        "flag": (rng.random(count) < 0.5).astype(np.float64),
    }


def global_histories(bodies: dict[str, np.ndarray], pairs: int,
                     seed: int) -> tuple[ContactHistory, ContactHistory]:
    rng = np.random.default_rng(seed)
    ids = bodies["id"]
    picked = np.sort(np.stack([rng.choice(ids, 2, replace=False) for _ in range(pairs)]), axis=1)
    elements = rng.integers(0, 4, (pairs, 2))
    keys = np.unique((picked << ELEMENT_BITS) | elements, axis=0)
    pair = ContactHistory(keys, rng.normal(size=(len(keys), N_FLOAT)),
                          rng.integers(-1, 16, (len(keys), N_INT)))
    wall_keys = np.unique(np.stack([(rng.choice(ids, pairs) << ELEMENT_BITS)
                                    | rng.integers(0, 4, pairs),
                                    rng.integers(0, 6, pairs)], axis=1), axis=0)
    wall = ContactHistory(wall_keys, rng.normal(size=(len(wall_keys), N_FLOAT)),
                          rng.integers(-1, 16, (len(wall_keys), N_INT)))
    return pair, wall


def rows_of(arrays: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    return {name: np.ascontiguousarray(array[rows]) for name, array in arrays.items()}


def rows_involving(history: ContactHistory, ids: np.ndarray, sides: int) -> ContactHistory:
    keep = np.isin(history.keys[:, 0] >> ELEMENT_BITS, ids)
    if sides == 2:
        keep |= np.isin(history.keys[:, 1] >> ELEMENT_BITS, ids)
    return ContactHistory(history.keys[keep], history.floats[keep], history.ints[keep])


def assert_same_history(actual: ContactHistory, expected: ContactHistory) -> None:
    np.testing.assert_array_equal(actual.keys, expected.keys)
    np.testing.assert_array_equal(actual.floats, expected.floats)
    np.testing.assert_array_equal(actual.ints, expected.ints)


def assert_same_rows(actual: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    assert actual.keys() == expected.keys()
    for name in expected:
        assert actual[name].dtype == expected[name].dtype, name
        np.testing.assert_array_equal(actual[name], expected[name], err_msg=name)


def by_id(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return rows_of(arrays, np.argsort(arrays["id"]))


def migrated_share(comm, bodies, pair, wall, dealt_to: np.ndarray):
    """Deal the global set (rank dealt_to[k] holds body k with the history rows that
    involve it), migrate, and return the result."""
    from pardem.parallel.exchange import migrate
    from pardem.parallel.slabs import SlabDecomposition

    mine = np.flatnonzero(dealt_to == comm.rank)
    local = rows_of(bodies, mine)
    decomposition = SlabDecomposition.equal(AXIS, LO, HI, comm.size)
    result = migrate(comm, decomposition, local,
                     rows_involving(pair, local["id"], 2), rows_involving(wall, local["id"], 1))
    return decomposition, result


def check_migration(comm, bodies, pair, wall, dealt_to) -> None:
    decomposition, result = migrated_share(comm, bodies, pair, wall, dealt_to)
    owner = decomposition.owner_of(bodies["position"][:, AXIS])
    expected = by_id(rows_of(bodies, np.flatnonzero(owner == comm.rank)))
    assert_same_rows(result.arrays, expected)
    owned = expected["id"]
    assert_same_history(result.pair_history, rows_involving(pair, owned, 2))
    assert_same_history(result.wall_history, rows_involving(wall, owned, 1))
    # Conservation across ranks: every body exactly once, every history row somewhere.
    everything = by_id({name: np.concatenate(comm.allgather(result.arrays[name]))
                        for name in bodies})
    assert_same_rows(everything, by_id(bodies))
    all_keys = np.unique(np.concatenate(comm.allgather(result.pair_history.keys)), axis=0)
    np.testing.assert_array_equal(all_keys, pair.keys)
    all_wall_keys = np.unique(np.concatenate(comm.allgather(result.wall_history.keys)), axis=0)
    np.testing.assert_array_equal(all_wall_keys, wall.keys)


@pytest.mark.mpi(min_size=2)
def test_migration_conserves_every_body_and_history_row_when_dealt_round_robin():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    bodies = global_bodies(600, seed=1)
    pair, wall = global_histories(bodies, 900, seed=2)
    check_migration(comm, bodies, pair, wall, np.arange(600) % comm.size)


@pytest.mark.mpi(min_size=2)
def test_migration_from_one_rank_holding_everything_and_into_one_slab():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    bodies = global_bodies(300, seed=3)
    pair, wall = global_histories(bodies, 400, seed=4)
    # All on the last rank at first: the others start empty.
    check_migration(comm, bodies, pair, wall, np.full(300, comm.size - 1))
    # All in the first slab: every other rank ends empty.
    bodies["position"][:, AXIS] *= 0.5 / comm.size
    check_migration(comm, bodies, pair, wall, np.arange(300) % comm.size)


@pytest.mark.mpi(min_size=2)
def test_migration_where_no_body_changes_rank_sends_nothing_and_sorts_by_id():
    from mpi4py import MPI

    from pardem.parallel.slabs import SlabDecomposition

    comm = MPI.COMM_WORLD
    bodies = global_bodies(500, seed=11)
    assert np.any(np.diff(bodies["id"]) < 0)  # rows not in id order
    pair, wall = global_histories(bodies, 700, seed=12)
    owner = SlabDecomposition.equal(AXIS, LO, HI, comm.size).owner_of(
        bodies["position"][:, AXIS])
    check_migration(comm, bodies, pair, wall, owner)
    _, result = migrated_share(comm, bodies, pair, wall, owner)
    assert result.bodies_sent == 0 and result.bytes_sent == 0


@pytest.mark.mpi(min_size=2)
def test_migration_with_no_bodies_anywhere():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    bodies = global_bodies(0, seed=5)
    empty = ContactHistory.empty()
    check_migration(comm, bodies, empty, empty, np.zeros(0, dtype=np.int64))


@pytest.mark.mpi(min_size=3)
def test_migration_across_several_slabs():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    bodies = global_bodies(400, seed=6)
    pair, wall = global_histories(bodies, 500, seed=7)
    # Rank 0 holds the bodies of the last slab, the last rank those of the first.
    slab = np.minimum((bodies["position"][:, AXIS] * comm.size).astype(np.int64), comm.size - 1)
    dealt_to = comm.size - 1 - slab
    assert np.any(np.abs(dealt_to - slab) >= 2)
    check_migration(comm, bodies, pair, wall, dealt_to)


@pytest.mark.mpi(min_size=2)
def test_a_body_in_no_slab_on_one_rank_raises_on_every_rank():
    from mpi4py import MPI

    from pardem.parallel.exchange import migrate
    from pardem.parallel.slabs import OutsideDomainError, SlabDecomposition

    comm = MPI.COMM_WORLD
    bodies = global_bodies(50, seed=8)
    bodies["position"][7, AXIS] = np.nan  # beyond a face is the end slab's: only NaN is lost
    mine = rows_of(bodies, np.flatnonzero(np.arange(50) % comm.size == comm.rank))
    with pytest.raises(OutsideDomainError) as caught:
        migrate(comm, SlabDecomposition.equal(AXIS, LO, HI, comm.size), mine,
                ContactHistory.empty())
    np.testing.assert_array_equal(caught.value.ids, [bodies["id"][7]])


def expected_ghost_ids(bodies, decomposition, rank: int, halo: float) -> np.ndarray:
    """Ids of the bodies of other ranks whose bounding sphere comes within halo of the
    slab of `rank`, by the distance from the centre to the slab."""
    x = bodies["position"][:, AXIS]
    lo, hi = decomposition.bounds[rank], decomposition.bounds[rank + 1]
    distance = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    owner = decomposition.owner_of(x)
    near = (distance - bodies["bound_radius"] <= halo) & (owner != rank)
    return np.sort(bodies["id"][near])


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("halo", [0.04, 0.45])
def test_ghosts_are_exactly_the_bodies_within_the_halo_whole_and_refresh_bit_exactly(halo):
    from mpi4py import MPI

    from pardem.parallel.exchange import REFRESH_NAMES, exchange_ghosts, ghost_plan, \
        refresh_ghosts, refresh_views

    comm = MPI.COMM_WORLD
    bodies = global_bodies(800, seed=9)
    pair, wall = global_histories(bodies, 100, seed=10)
    decomposition, result = migrated_share(comm, bodies, pair, wall, np.arange(800) % comm.size)
    owned = result.arrays
    n_owned = len(owned["id"])
    plan = ghost_plan(comm, decomposition, owned["position"], owned["bound_radius"], halo)
    with_ghosts = exchange_ghosts(plan, owned)

    assert plan.n_owned == n_owned
    ghost_ids = with_ghosts["id"][n_owned:]
    assert np.unique(ghost_ids).size == ghost_ids.size
    np.testing.assert_array_equal(np.sort(ghost_ids),
                                  expected_ghost_ids(bodies, decomposition, comm.rank, halo))
    assert_same_rows(rows_of(with_ghosts, np.arange(n_owned)), owned)
    # Each ghost is its owner's whole row, every array.
    where = {body_id: row for row, body_id in enumerate(bodies["id"])}
    ghost_rows = np.array([where[i] for i in ghost_ids], dtype=np.int64)
    assert_same_rows(rows_of(with_ghosts, np.arange(n_owned, n_owned + plan.n_ghost)),
                     rows_of(bodies, ghost_rows))

    send_buffer, recv_buffer = plan.send_buffer, plan.recv_buffer
    identities = {name: id(with_ghosts[name]) for name in with_ghosts}
    views = refresh_views(plan, with_ghosts)
    for step in range(2):
        # Every owner moves its bodies by a rule of the global id, the same everywhere.
        for name in REFRESH_NAMES:
            change = np.sin(bodies["id"][:, None] * (step + 1.0)) * 1e-3
            bodies[name] = bodies[name] + change
            owned_rows = np.array([where[i] for i in with_ghosts["id"][:n_owned]],
                                  dtype=np.int64)
            with_ghosts[name][:n_owned] = bodies[name][owned_rows]
        refresh_ghosts(plan, views)
        for name in with_ghosts:
            np.testing.assert_array_equal(with_ghosts[name][n_owned:],
                                          bodies[name][ghost_rows], err_msg=name)
    assert plan.send_buffer is send_buffer and plan.recv_buffer is recv_buffer
    assert {name: id(with_ghosts[name]) for name in with_ghosts} == identities
    assert plan.refresh_bytes_sent == (plan.send_rows.size * 13 + 2 * (comm.size - 1)) * 8


@pytest.mark.mpi(min_size=3)
def test_thin_slabs_take_ghosts_from_beyond_their_neighbours():
    from mpi4py import MPI

    from pardem.parallel.exchange import exchange_ghosts, ghost_plan

    comm = MPI.COMM_WORLD
    bodies = global_bodies(300, seed=11)
    decomposition, result = migrated_share(comm, bodies, ContactHistory.empty(),
                                           ContactHistory.empty(), np.arange(300) % comm.size)
    halo = 1.5 / comm.size                    # wider than one slab
    plan = ghost_plan(comm, decomposition, result.arrays["position"],
                      result.arrays["bound_radius"], halo)
    with_ghosts = exchange_ghosts(plan, result.arrays)
    np.testing.assert_array_equal(
        np.sort(with_ghosts["id"][plan.n_owned:]),
        expected_ghost_ids(bodies, decomposition, comm.rank, halo))
    if comm.rank == 0:
        assert plan.recv_counts[2] > 0       # from two slabs away


@pytest.mark.mpi(min_size=2)
def test_migrated_state_is_the_same_for_every_rank_count():
    """Run the same global set on 1, 2, ... world-size ranks (sub-communicators): the
    union of the owned rows, sorted by id, and of the history rows is bit-identical."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    bodies = global_bodies(500, seed=12)
    pair, wall = global_histories(bodies, 700, seed=13)
    gathered = []
    for ranks in range(1, comm.size + 1):
        sub = comm.Split(0 if comm.rank < ranks else MPI.UNDEFINED, comm.rank)
        if sub != MPI.COMM_NULL:
            _, result = migrated_share(sub, bodies, pair, wall, np.arange(500) % ranks)
            union = by_id({name: np.concatenate(sub.allgather(result.arrays[name]))
                           for name in bodies})
            keys = np.unique(np.concatenate(sub.allgather(result.pair_history.keys)), axis=0)
            gathered.append((union, keys))
            sub.Free()
        comm.Barrier()
    reference_union, reference_keys = gathered[0]
    for union, keys in gathered[1:]:
        assert_same_rows(union, reference_union)
        np.testing.assert_array_equal(keys, reference_keys)


def test_ghost_destinations_cover_every_slab_within_halo_plus_radius():
    from pardem.parallel.exchange import ghost_destinations
    from pardem.parallel.slabs import SlabDecomposition

    slabs = SlabDecomposition(0, np.array([0.0, 1.0, 1.2, 1.4, 3.0]))
    x = np.array([0.5, 0.95, 0.9, 2.0])
    radius = np.array([0.1, 0.0, 0.05, 0.5])
    rows, dest = ghost_destinations(slabs, 0, x, radius, 0.3)
    # row 0 reaches 0.9: none; row 1 reaches 1.25: slabs 1, 2; row 2 reaches 1.25: 1, 2;
    # row 3 (not in slab 0, as a check of the rule) reaches [1.2, 2.8]: 1, 2, 3, not 0.
    np.testing.assert_array_equal(rows, [1, 2, 3, 1, 2, 3, 3])
    np.testing.assert_array_equal(dest, [1, 1, 1, 2, 2, 2, 3])
    rows, dest = ghost_destinations(slabs, 0, np.empty(0), np.empty(0), 0.3)
    assert rows.size == dest.size == 0


def test_ghost_destinations_match_the_rule_body_by_body():
    """Random slabs, reaches and owned bodies (some on a bound, some beyond the domain in
    an end slab) against the rule written out for each (body, other slab): grouped by
    destination, rows ascending."""
    from pardem.parallel.exchange import ghost_destinations
    from pardem.parallel.slabs import SlabDecomposition

    rng = np.random.default_rng(3)
    for _ in range(300):
        bounds = np.unique(rng.uniform(0.0, 1.0, int(rng.integers(2, 8))))
        if bounds.size < 2:
            continue
        slabs = SlabDecomposition(0, bounds)
        rank = int(rng.integers(0, slabs.ranks))
        low = bounds[rank] - (0.2 if rank == 0 else 0.0)
        high = bounds[rank + 1] + (0.2 if rank == slabs.ranks - 1 else 0.0)
        x = rng.uniform(low, high, int(rng.integers(0, 30)))
        x[:x.size // 3] = bounds[rank]
        assert np.all(slabs.slab_index(x) == rank)
        radius = rng.uniform(0.0, 0.2, x.size)
        reach = float(rng.uniform(0.0, 0.1))
        expected_rows, expected_dest = [], []
        for slab in range(slabs.ranks):
            for row in range(x.size):
                extent = reach + radius[row]
                if slab != rank and bounds[slab] - extent <= x[row] <= bounds[slab + 1] + extent:
                    expected_rows.append(row)
                    expected_dest.append(slab)
        rows, dest = ghost_destinations(slabs, rank, x, radius, reach)
        np.testing.assert_array_equal(rows, expected_rows)
        np.testing.assert_array_equal(dest, expected_dest)


def test_ghost_destinations_of_non_finite_centres_are_numpys():
    """A NaN or infinite centre (refused by the same rebuild's count_changes) gets the
    slabs NumPy's searchsorted gives it (NaN after everything), and nothing breaks."""
    from pardem.parallel.exchange import ghost_destinations
    from pardem.parallel.slabs import SlabDecomposition

    slabs = SlabDecomposition(0, np.array([0.0, 1.0, 2.0, 3.0]))
    x = np.array([np.nan, np.inf, -np.inf, 0.5])
    radius = np.full(4, 0.1)
    first = np.minimum(np.searchsorted(slabs.bounds[1:], x - 0.2, side="left"), 2)
    last = np.searchsorted(slabs.bounds[:-1], x + 0.2, side="right") - 1
    for rank in range(3):
        expected = [(row, slab) for slab in range(3) for row in range(4)
                    if slab != rank and first[row] <= slab <= last[row]]
        rows, dest = ghost_destinations(slabs, rank, x, radius, 0.1)
        assert list(zip(rows.tolist(), dest.tolist())) == expected
