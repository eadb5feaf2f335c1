"""Output cost (issue 6): collective HDF5 frames of a 20,000-particle bed.

    .venv/bin/python benchmarks/bench_output.py                      # 1 rank
    scripts/mpirun -n 2 .venv/bin/python benchmarks/bench_output.py  # 2 ranks

Inserts 20,000 superquadrics (the seed's grain) in a tall box, takes STEPS steps to time
one step, then writes FRAMES frames with the collective writer (median of the frames).
Prints the write bandwidth in MB/s, the bytes per particle per frame, and the share of
run time output takes at one frame per 0.01 s of simulated time (1,000 steps at
dt = 1e-5 s).
"""
import os
import statistics
import sys
import tempfile
import time

import numpy as np
from mpi4py import MPI

from pardem.io.frames import FrameWriter
from pardem.scene import parse_scene
from pardem.simulation import Simulation

FRAMES, STEPS, STEPS_PER_FRAME = 10, 20, 1000
SCENE = """
[simulation]
dt = 1e-5
steps = 1
decomposition_axis = "x"
[shapes.grain]
kind = "superquadric"
semi_axes = [1.0, 1.0, 1.5]
blockiness = [4.0, 4.0]
equal_volume_diameter = 0.005
[[insert]]
shape = "grain"
count = 20000
region = [[0.0, 0.0, 0.0], [0.15, 0.15, 0.25]]
seed = 5
[container]
box = [[0.0, 0.0, 0.0], [0.15, 0.15, 0.3]]
"""


def main() -> None:
    comm = MPI.COMM_WORLD
    scene = parse_scene(SCENE)
    sim = Simulation(scene, comm=comm)
    comm.Barrier()
    started = time.perf_counter()
    sim.step(STEPS)
    comm.Barrier()
    step_time = (time.perf_counter() - started) / STEPS
    b = sim.bodies
    n = b.n_owned
    folder = comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None)
    path = os.path.join(folder, "frames.h5")
    times = []
    with FrameWriter(path, comm, scene, sim.table, sim.dt) as writer:
        for frame in range(FRAMES):
            comm.Barrier()
            t0 = time.perf_counter()
            writer.write_frame(frame, frame * 0.01, b.id[:n].copy(), b.shape[:n].astype(np.int32),
                               b.position[:n].copy(), sim.own_orientations()[:n],
                               b.velocity[:n].copy(), b.angular_velocity[:n].copy(),
                               sim.domain.slab_bounds, 1.0, 0)
            comm.Barrier()
            times.append(time.perf_counter() - t0)
    if comm.rank == 0:
        size = os.path.getsize(path)
        per_frame = statistics.median(times)
        total = 20000
        frame_bytes = size / FRAMES
        print(f"ranks {comm.size}: {total} particles, step {step_time * 1e3:.1f} ms, "
              f"frame write {per_frame * 1e3:.1f} ms (median of {FRAMES}), "
              f"{frame_bytes / per_frame / 1e6:.0f} MB/s, {frame_bytes / total:.0f} bytes per "
              f"particle per frame (file), output share at one frame per {STEPS_PER_FRAME} "
              f"steps: {per_frame / (per_frame + STEPS_PER_FRAME * step_time):.3%}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
