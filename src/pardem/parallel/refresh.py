"""The per-step ghost refresh message (design.md "One step"): no MPI here, so the step
kernels (pardem.stepping) can pack and unpack it without a call of their own.

Each rank sends every other rank, in one Alltoallv, a message of float64:

    [rebuild wanted, deepest overlap ratio]       (REFRESH_HEADER values)
    one row per ghost it owns there: the refreshed arrays side by side

The header makes the same collective the step's agreement: whether some rank must
rebuild its neighbour lists, and the deepest overlap anywhere (a blow-up stops every
rank together), with no reduction of its own. Ranks that share no ghosts still send
each other the header.

`targets` is a tuple of 2-D float64 arrays of one Numba type, (rows, width) views of
the refreshed body arrays (exchange.refresh_views): owned rows first, then the ghosts,
grouped by source rank.
"""
from pardem.jit import kernel

REFRESH_HEADER = 2
HEADER_REBUILD = 0
HEADER_OVERLAP = 1


@kernel(inline="always")
def pack_refresh(targets, send_rows, send_row_start, send_at, rank, rebuild, overlap,
                 buffer):
    """Write every other rank's message into `buffer`: at send_at[d] the header, then
    the rows send_rows[send_row_start[d]:send_row_start[d + 1]] of `targets`."""
    for d in range(send_at.size):
        if d == rank:
            continue
        at = send_at[d]
        buffer[at + HEADER_REBUILD] = rebuild
        buffer[at + HEADER_OVERLAP] = overlap
        at += REFRESH_HEADER
        for k in range(send_row_start[d], send_row_start[d + 1]):
            row = send_rows[k]
            for target in targets:
                for c in range(target.shape[1]):
                    buffer[at] = target[row, c]
                    at += 1


@kernel(inline="always")
def unpack_refresh(buffer, recv_row_start, recv_at, rank, n_owned, targets):
    """The ghost rows n_owned + recv_row_start[s] ... of `targets` from source s's
    message at recv_at[s] (after its header), for every other rank s."""
    for s in range(recv_at.size):
        if s == rank:
            continue
        at = recv_at[s] + REFRESH_HEADER
        for g in range(recv_row_start[s], recv_row_start[s + 1]):
            row = n_owned + g
            for target in targets:
                for c in range(target.shape[1]):
                    target[row, c] = buffer[at]
                    at += 1


@kernel(inline="always")
def read_headers(buffer, recv_at, rank):
    """From the messages that arrived: (another rank wants a rebuild, the deepest
    overlap ratio the others reported)."""
    rebuild = 0.0
    overlap = 0.0
    for s in range(recv_at.size):
        if s != rank:
            rebuild = max(rebuild, buffer[recv_at[s] + HEADER_REBUILD])
            overlap = max(overlap, buffer[recv_at[s] + HEADER_OVERLAP])
    return rebuild > 0.0, overlap


@kernel
def pack_refresh_call(targets, send_rows, send_row_start, send_at, rank, rebuild, overlap,
                      buffer):
    """pack_refresh as a call of its own (per-phase steps, tests)."""
    pack_refresh(targets, send_rows, send_row_start, send_at, rank, rebuild, overlap, buffer)


@kernel
def unpack_refresh_call(buffer, recv_row_start, recv_at, rank, n_owned, targets):
    """unpack_refresh as a call of its own (per-phase steps, tests)."""
    unpack_refresh(buffer, recv_row_start, recv_at, rank, n_owned, targets)
