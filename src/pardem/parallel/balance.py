"""Load balance by moving slab boundaries, LAMMPS `balance shift` style.

Each body carries a cost (its contact count + 1, or its rank's measured force time
spread over its bodies). The costs are summed into one fine histogram along the slab
axis on every rank (one Allreduce), and the K-1 inner boundaries go to the cost
quantiles, then are pushed apart so every slab stays at least one halo wide.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pardem.parallel.slabs import SlabDecomposition

if TYPE_CHECKING:  # the pure functions here run without MPI
    from mpi4py import MPI

DEFAULT_BINS = 4096


def imbalance(costs_per_rank: np.ndarray) -> float:
    """max / mean of the ranks' costs (1.0 is perfect; 1.0 when nothing costs)."""
    costs = np.asarray(costs_per_rank, dtype=np.float64)
    mean = costs.mean()
    return float(costs.max() / mean) if mean > 0.0 else 1.0


def cost_histogram(decomposition: SlabDecomposition, coordinate: np.ndarray,
                   cost: np.ndarray, bins: int) -> np.ndarray:
    """This rank's cost in `bins` equal bins over [lo, hi] (coordinates outside are
    clipped into the end bins; migration reports them)."""
    lo, hi = decomposition.lo, decomposition.hi
    x = np.asarray(coordinate, dtype=np.float64)
    index = np.clip(np.floor((x - lo) / (hi - lo) * bins), 0, bins - 1).astype(np.int64)
    return np.bincount(index, weights=np.asarray(cost, dtype=np.float64), minlength=bins)


def quantile_bounds(histogram: np.ndarray, lo: float, hi: float, ranks: int,
                    halo: float) -> np.ndarray:
    """Bounds (K+1,) putting 1/K of the histogram's cost in each slab, cost spread
    uniformly inside a bin; each slab at least `halo` wide (needs hi - lo >= K halo)."""
    if ranks > 1 and (hi - lo) < ranks * halo:
        raise ValueError(f"{ranks} slabs of at least {halo:g} do not fit in [{lo:g}, {hi:g}]")
    bins = histogram.size
    edges = np.linspace(lo, hi, bins + 1)
    cumulative = np.concatenate([[0.0], np.cumsum(histogram)])
    total = cumulative[-1]
    if not total > 0.0:
        return np.linspace(lo, hi, ranks + 1)
    targets = total * np.arange(1, ranks) / ranks
    # First edge whose cumulative cost reaches the target; the bin before it holds it.
    upper = np.clip(np.searchsorted(cumulative, targets, side="left"), 1, bins)
    bin_index = upper - 1
    # cumulative[bin_index] < target <= cumulative[upper], so the bin's cost is > 0
    fraction = (targets - cumulative[bin_index]) / histogram[bin_index]
    inner = edges[bin_index] + np.clip(fraction, 0.0, 1.0) * (edges[1] - edges[0])
    # Leave room for the slabs on either side, then push each boundary at least one
    # halo past the previous one (a running max of inner_k - k halo); after the clip
    # the push never passes the room left on the right.
    k = np.arange(1, ranks)
    inner = np.clip(inner, lo + k * halo, hi - (ranks - k) * halo)
    inner = np.maximum.accumulate(inner - k * halo) + k * halo
    return np.concatenate([[lo], inner, [hi]])


def rank_costs(comm: MPI.Comm, decomposition: SlabDecomposition, coordinate: np.ndarray,
               cost: np.ndarray) -> np.ndarray:
    """Total cost each slab would hold under `decomposition` (one Allreduce), for the
    imbalance before and after a balance."""
    slab = np.clip(decomposition.slab_index(coordinate), 0, decomposition.ranks - 1)
    local = np.bincount(slab, weights=np.asarray(cost, dtype=np.float64),
                        minlength=decomposition.ranks)
    total = np.zeros_like(local)
    comm.Allreduce(local, total)
    return total


def balance(comm: MPI.Comm, decomposition: SlabDecomposition, coordinate: np.ndarray,
            cost: np.ndarray, halo: float, bins: int = DEFAULT_BINS) -> SlabDecomposition:
    """New boundaries from the owned bodies' coordinates along the axis and costs.

    Collective. A negative or non-finite cost on any rank raises ValueError on all.
    """
    cost = np.asarray(cost, dtype=np.float64)
    local = np.zeros(bins + 1)
    valid = np.isfinite(cost) & (cost >= 0.0)
    local[:bins] = cost_histogram(decomposition, coordinate[valid], cost[valid], bins)
    local[bins] = np.count_nonzero(~valid)  # agreed on in the same Allreduce
    total = np.zeros_like(local)
    comm.Allreduce(local, total)
    if total[bins] > 0:
        raise ValueError(f"{int(total[bins])} bodies have a negative or non-finite cost")
    bounds = quantile_bounds(total[:bins], decomposition.lo, decomposition.hi,
                             decomposition.ranks, halo)
    return SlabDecomposition(decomposition.axis, bounds)
