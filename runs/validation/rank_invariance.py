"""Rank-count invariance over 10^4 steps of a dense mixed bed (issue 5, item 2).

    ../../scripts/mpirun -n K ../../.venv/bin/python rank_invariance.py [--steps 10000] [--out state-K.npz]
    ../../.venv/bin/python rank_invariance.py --compare state-1.npz state-2.npz state-3.npz

The bed: 100 cube-like superquadrics, 100 poly-superquadrics and 100 two-sphere
multi-superquadrics (d_eq = 5 mm) thrown down into a 40 x 20 x 120 mm box, landing
in a dense bed that straddles every slab boundary (slabs along x). A run on K ranks
gathers the final state of every body by id on rank 0 and saves it; --compare prints, per
run against the first, whether the state is bit-identical and the largest position
difference in particle diameters, and exits 1 beyond the issue's bound (1e-9 d_eq).
`rank_invariance.sh` does the 1-, 2- and 3-rank runs and the comparison.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import _path  # noqa: F401  (tests/parallel's mixed_bed too)
from mixed_bed import mixed_bed

D_EQ = 0.005
BOUND = 1e-9  # largest position difference allowed, in particle diameters (issue 5)
FIELDS = ("position", "velocity", "quaternion", "angular_momentum")




def run(steps: int, out: str) -> None:
    from mpi4py import MPI

    from pardem.scene import parse_scene
    from pardem.simulation import Simulation

    comm = MPI.COMM_WORLD
    sim = Simulation(parse_scene(mixed_bed(100, (0.04, 0.02, 0.12), 0.1, steps)), comm=comm)
    ghosts = comm.allreduce(len(sim.bodies) - sim.bodies.n_owned)
    started = time.perf_counter()
    sim.step(steps)
    wall = time.perf_counter() - started
    contacts = sim.contact_count()
    b = sim.bodies
    n = b.n_owned
    mine = {"id": b.id[:n].copy(), **{f: getattr(b, f)[:n].copy() for f in FIELDS}}
    parts = comm.gather(mine, root=0)
    if comm.rank == 0:
        merged = {k: np.concatenate([p[k] for p in parts]) for k in mine}
        order = np.argsort(merged["id"])
        np.savez(out, ranks=comm.size, contacts=contacts, **{k: v[order] for k, v in merged.items()})
        print(f"{comm.size} rank(s): {len(order)} bodies, {contacts} contacts at the end, "
              f"{ghosts} ghosts at the start, {steps} steps in {wall:.1f} s -> {out}", flush=True)


def compare(files: list[str]) -> int:
    reference = np.load(files[0])
    worst = 0.0
    for name in files[1:]:
        other = np.load(name)
        if not np.array_equal(reference["id"], other["id"]):
            print(f"{name}: other bodies than {files[0]}")
            return 1
        identical = all(np.array_equal(reference[f], other[f]) for f in FIELDS)
        diff = float(np.abs(reference["position"] - other["position"]).max()) / D_EQ
        worst = max(worst, diff)
        print(f"{int(other['ranks'])} ranks vs {int(reference['ranks'])}: bit-identical "
              f"{identical}, largest position difference {diff:.3e} d_eq, contacts "
              f"{int(other['contacts'])} vs {int(reference['contacts'])}")
    return 0 if worst <= BOUND else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10000)
    parser.add_argument("--out", default="state.npz")
    parser.add_argument("--compare", nargs="+", metavar="NPZ")
    args = parser.parse_args()
    if args.compare:
        return compare(args.compare)
    run(args.steps, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
