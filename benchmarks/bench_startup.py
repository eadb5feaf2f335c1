"""Start-up: the time to a scene's first step with an empty Numba cache and with a warm one.

    .venv/bin/python benchmarks/bench_startup.py [SCENE.toml ...] [--repeats 3] [--tree DIR ...]

For each scene and source tree (default: this checkout; --tree adds other checkouts of
pardem, e.g. a `git worktree` of an older commit, timed in the same run) it runs
`python -m pardem check --compile SCENE` (build the scene on one rank and take one step,
so every kernel the run needs is compiled) in a fresh process, first with an empty
NUMBA_CACHE_DIR (cold: compile included), then again on the filled cache (warm), and
prints the median wall time of each over the repeats, and the kernels the cold start
compiled more than once (pardem.jit.cached_signatures: each extra signature is a whole
extra compile). Each cold start is timed twice: with the helper process that compiles
the solver and the step kernel beside the main one (pardem.compile_ahead, the default)
and without it (PARDEM_COMPILE_AHEAD=0: one process compiles everything, as before it).
The default scenes are pardem's embedded default (superquadrics) and the sphere pour of
runs/bench.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pardem.jit import cached_signatures

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENES = (ROOT / "src/pardem/data/default.toml", ROOT / "runs/bench/pour_sphere.toml")


def timed_check(tree: Path, scene: Path, cache: str, helper: bool = True,
                **variables: str) -> float:
    """Wall time of `pardem check --compile scene` on `cache`; variables: more of the
    environment (e.g. PARDEM_FAST_FRONT_END="0")."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(tree / "src"),
               PARDEM_COMPILE_AHEAD="1" if helper else "0", **variables)
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "pardem", "check", "--compile", str(scene)],
                   env=env, check=True, stdout=subprocess.DEVNULL, cwd=tree)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path, default=list(DEFAULT_SCENES))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tree", action="append", type=Path, default=[],
                        help="another pardem checkout to time in the same run")
    args = parser.parse_args()
    trees = [ROOT] + [t.resolve() for t in args.tree]
    print("| scene | tree | cold (compile included), median | cold without the helper | "
          "warm, median | compiled twice |")
    print("| --- | --- | --- | --- | --- | --- |")
    for scene in args.scenes:
        for tree in trees:
            cold, alone, warm, twice = [], [], [], []
            for _ in range(args.repeats):
                with tempfile.TemporaryDirectory() as cache:
                    cold.append(timed_check(tree, scene.resolve(), cache))
                    warm.append(timed_check(tree, scene.resolve(), cache))
                    twice += [f"{name.split('-')[0]} x{len(sigs)}"
                              for name, sigs in cached_signatures(cache).items() if len(sigs) > 1]
                with tempfile.TemporaryDirectory() as cache:
                    alone.append(timed_check(tree, scene.resolve(), cache, helper=False))
                    twice += [f"{name.split('-')[0]} x{len(sigs)} (no helper)"
                              for name, sigs in cached_signatures(cache).items() if len(sigs) > 1]
            print(f"| {scene.name} | {tree} | {statistics.median(cold):.1f} s | "
                  f"{statistics.median(alone):.1f} s | {statistics.median(warm):.2f} s | "
                  f"{', '.join(sorted(set(twice))) or 'none'} |", flush=True)


if __name__ == "__main__":
    main()
