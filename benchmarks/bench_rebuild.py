"""What one neighbour-list rebuild costs, split into its parts, on 1 or K ranks.

    .venv/bin/python benchmarks/bench_rebuild.py SCENE.toml [--at 11000] [--repeat 200]
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_rebuild.py SCENE.toml ...

The scene is stepped to --at (the sphere pour's impact phase by default, where a rebuild
comes every ~20 steps), then the rebuild is made --repeat times at that frozen state:
on K ranks the migration (no body changes rank: most rebuilds), the ghost plan and the
full ghost exchange, then the neighbour lists, as Simulation._rebuild makes them. Prints
the median over five rounds of each part's time per rebuild (microseconds), per rank.
--migrate SHIFT moves the slab boundaries by +SHIFT and -SHIFT (metres) at alternate
rebuilds, so the bodies within SHIFT of a boundary change rank at every rebuild (the
rebuilds of a flowing bed: a drum, a hopper); the migration's own parts are timed too.
To compare two source trees, run it with PYTHONPATH=TREE/src for each, one after the
other (benchmarks/README.md, "The rebuild on K ranks").
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

import pardem.parallel.exchange as exchange
import pardem.simulation as simulation
from pardem.parallel.slabs import SlabDecomposition
from pardem.scene import load_scene
from pardem.simulation import Simulation

PARTS = ((exchange, "migrate"), (exchange, "_history_routes"), (exchange, "_kept_history"),
         (exchange.ContactHistory, "unpack"), (exchange, "_alltoallv_sections"),
         (exchange, "ghost_plan"), (exchange, "exchange_ghosts"),
         (simulation, "find_body_pairs"), (simulation, "expand_element_pairs"),
         (simulation, "element_pair_keys"), (simulation.Simulation, "_wall_candidates"))
ROUNDS = 5


def timed(owner, name: str, seconds: dict) -> None:
    """Wrap owner.name so that its calls add their duration to seconds[name]."""
    function = getattr(owner, name)

    def wrapper(*args, **kwargs):
        started = time.perf_counter()
        result = function(*args, **kwargs)
        seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - started
        return result

    setattr(owner, name, wrapper)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scene")
    parser.add_argument("--at", type=int, default=11000)
    parser.add_argument("--repeat", type=int, default=200)
    parser.add_argument("--migrate", type=float, default=0.0, metavar="SHIFT")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    sim = Simulation(load_scene(args.scene), comm=comm)
    sim.step(args.at)
    seconds: dict[str, float] = {}
    for owner, name in PARTS:
        timed(owner, name, seconds)
    bounds = sim.domain.decomposition.bounds.copy()
    shifted = []
    for sign in (1.0, -1.0):
        moved = bounds.copy()
        moved[1:-1] += sign * args.migrate
        shifted.append(SlabDecomposition(sim.domain.axis, moved))
    rounds = []
    for _ in range(ROUNDS):
        seconds.clear()
        comm.Barrier()
        started = time.perf_counter()
        for repeat in range(args.repeat):
            if args.migrate:
                sim.domain.decomposition = shifted[repeat % 2]
            sim._rebuild()
        seconds["rebuild"] = time.perf_counter() - started
        rounds.append({name: value / args.repeat * 1e6 for name, value in seconds.items()})
    median = {name: float(np.median([r.get(name, 0.0) for r in rounds])) for name in rounds[0]}
    rows = comm.gather((sim.bodies.n_owned, len(sim.bodies) - sim.bodies.n_owned, median))
    if comm.rank == 0:
        migrating = f", boundaries moved by {args.migrate:g} m each" if args.migrate else ""
        print(f"{args.scene} at step {args.at}: {comm.size} rank(s), median of {ROUNDS} x "
              f"{args.repeat} rebuilds{migrating}, us per rebuild")
        names = ["rebuild"] + [name for _, name in PARTS if name in median]
        print(f"{'rank':>4} {'owned':>6} {'ghosts':>6} " + " ".join(f"{n:>20}" for n in names))
        for rank, (owned, ghosts, values) in enumerate(rows):
            print(f"{rank:>4} {owned:>6} {ghosts:>6} "
                  + " ".join(f"{values[n]:>20.1f}" for n in names))


if __name__ == "__main__":
    main()
