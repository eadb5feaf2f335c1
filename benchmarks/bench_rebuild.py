"""What one neighbour-list rebuild costs, split into its parts, on 1 or K ranks.

    .venv/bin/python benchmarks/bench_rebuild.py SCENE.toml [--at 11000] [--repeat 200]
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_rebuild.py SCENE.toml ...

The scene is stepped to --at (the sphere pour's impact phase by default, where a rebuild
comes every ~20 steps), then the rebuild is made --repeat times at that frozen state:
on K ranks the migration (no body changes rank: most rebuilds), the ghost plan and the
full ghost exchange, then the neighbour lists, as Simulation._rebuild makes them. Prints
the median over five rounds of each part's time per rebuild (microseconds), per rank.
To compare two source trees, run it with PYTHONPATH=TREE/src for each, one after the
other (benchmarks/README.md, "The rebuild on K ranks").
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

import pardem.parallel.exchange as exchange
import pardem.simulation as simulation
from pardem.scene import load_scene
from pardem.simulation import Simulation

PARTS = ((exchange, "migrate"), (exchange, "ghost_plan"), (exchange, "exchange_ghosts"),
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
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    sim = Simulation(load_scene(args.scene), comm=comm)
    sim.step(args.at)
    seconds: dict[str, float] = {}
    for owner, name in PARTS:
        timed(owner, name, seconds)
    rounds = []
    for _ in range(ROUNDS):
        seconds.clear()
        comm.Barrier()
        started = time.perf_counter()
        for _ in range(args.repeat):
            sim._rebuild()
        seconds["rebuild"] = time.perf_counter() - started
        rounds.append({name: value / args.repeat * 1e6 for name, value in seconds.items()})
    median = {name: float(np.median([r.get(name, 0.0) for r in rounds])) for name in rounds[0]}
    rows = comm.gather((sim.bodies.n_owned, len(sim.bodies) - sim.bodies.n_owned, median))
    if comm.rank == 0:
        print(f"{args.scene} at step {args.at}: {comm.size} rank(s), median of {ROUNDS} x "
              f"{args.repeat} rebuilds, us per rebuild")
        names = ["rebuild"] + [name for _, name in PARTS if name in median]
        print(f"{'rank':>4} {'owned':>6} {'ghosts':>6} " + " ".join(f"{n:>20}" for n in names))
        for rank, (owned, ghosts, values) in enumerate(rows):
            print(f"{rank:>4} {owned:>6} {ghosts:>6} "
                  + " ".join(f"{values[n]:>20.1f}" for n in names))


if __name__ == "__main__":
    main()
