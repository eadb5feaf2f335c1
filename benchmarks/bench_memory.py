"""Peak memory per particle (issue 8): the process's peak resident set after set-up and
STEPS steps of a scene, minus that of the same interpreter with pardem's kernels loaded
and no bodies, divided by the body count.

    .venv/bin/python benchmarks/bench_memory.py SCENE.toml [--steps 2000]

Each measurement runs in a fresh process (peak RSS only grows).
"""
import argparse
import subprocess
import sys

PROBE = """
import resource, sys
from pardem.scene import load_scene
from pardem.simulation import Simulation
scene = load_scene(sys.argv[1])
steps = int(sys.argv[2])
if steps >= 0:
    sim = Simulation(scene)
    sim.step(steps)
    print(len(sim.bodies), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
else:
    import pardem.forces.sweep, pardem.dynamics.integrator, pardem.contact.broad  # noqa: F401
    print(0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def peak(scene: str, steps: int) -> tuple[int, int]:
    out = subprocess.run([sys.executable, "-c", PROBE, scene, str(steps)], capture_output=True,
                         text=True, check=True).stdout.split()
    return int(out[0]), int(out[1]) * 1024  # ru_maxrss is in KiB on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    _, base = peak(args.scene, -1)
    n, total = peak(args.scene, args.steps)
    print(f"{args.scene}: {n} bodies after {args.steps} steps; peak RSS {total / 2**20:.1f} MiB, "
          f"baseline (interpreter + kernels) {base / 2**20:.1f} MiB, "
          f"{(total - base) / max(n, 1):.0f} bytes per particle")


if __name__ == "__main__":
    main()
