"""pardem.front_end: the same machine code, sooner. Each scene is compiled twice from an
empty Numba cache, `python -m pardem check --compile SCENE` in one process
(PARDEM_COMPILE_AHEAD=0), with the quicker front end and without it
(PARDEM_FAST_FRONT_END=0), alternating; then every cached kernel's object code and LLVM
bitcode are compared byte for byte (pardem.jit.cached_object_code).

    .venv/bin/python benchmarks/check_front_end.py [SCENE.toml ...] [--repeats 1]

Prints the wall time of each compile (median over repeats) and the kernels whose code
differs (none expected); exits 1 if any does.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

from pardem.jit import cached_object_code
from bench_startup import timed_check

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENES = ("src/pardem/data/default.toml", "runs/bench/pour_sphere.toml",
                  "runs/beds/egg.toml", "runs/beds/dumbbell.toml",
                  "runs/beds/cylinder-like.toml")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path,
                        default=[ROOT / s for s in DEFAULT_SCENES])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    print("| scene | kernels | code differs in | quicker front end | Numba's | ratio |")
    print("| --- | --- | --- | --- | --- | --- |")
    failed = False
    for scene in args.scenes:
        times = {True: [], False: []}
        differ: set[str] = set()
        kernels = 0
        for _ in range(args.repeats):
            code = {}
            for quick in (True, False):
                with tempfile.TemporaryDirectory() as cache:
                    times[quick].append(timed_check(
                        ROOT, scene.resolve(), cache, helper=False,
                        PARDEM_FAST_FRONT_END="1" if quick else "0"))
                    code[quick] = cached_object_code(cache)
            kernels = len(code[False])
            differ |= {name for name in code[True].keys() | code[False].keys()
                       if code[True].get(name) != code[False].get(name)}
        quick, plain = statistics.median(times[True]), statistics.median(times[False])
        failed |= bool(differ)
        print(f"| {scene.name} | {kernels} | {', '.join(sorted(differ)) or 'none'} | "
              f"{quick:.1f} s | {plain:.1f} s | {plain / quick:.2f} |", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
