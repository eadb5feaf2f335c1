"""A cold start's compile shared with a helper process (issue 8: the cold start).

Numba compiles a kernel the first time it is called, so a cold start (an empty cache)
compiles the scene's kernels one after the other, on one core: ~50 s for the default
scene, ~14 s of it the superquadric solver, which insertion's overlap test needs first
and the step kernel needs again (benchmarks/README.md, "Start-up"). On one rank, when the
scene's step kernel is not in the cache yet, `Simulation` starts a helper process
(`python -m pardem.compile_ahead`) that compiles into the same cache, in this order:

1. the solver entry (`contact.narrow.solve_element_pair_on`, by
   `solver_entry_signature`), for a scene that has a solver;
2. the step kernel (stepping.advance_general / advance_spheres), for the argument types
   of the run (taken from a two-body copy of the scene).

When no step kernel was ever compiled into the cache (`never_compiled`), the helper is
started before the scene's set-up, so that its own start overlaps the set-up.
Meanwhile this process runs, on the two-body copy, the kernels the step kernel calls that
the helper would otherwise compile itself: the wall sweep with the batched contact laws
and, behind a solver, the first half, the pair laws' flush and the box screen
(stepping.wall_forces, begin_step, forces.sweep._flush_pairs,
contact.obb.rounded_separating_axis); then the velocity predictions and the neighbour
lists. It waits until the solver is cached, inserts the bodies (compiling the
insertion around the cached solver) and waits for the step kernel before its first force
evaluation. Each kernel is compiled once, by one of the two processes, into the one
cache; a kernel is the same machine code whoever compiled it, so a run is the same bit
for bit with or without the helper (tests/test_compile_ahead.py). For the default scene
the helper's chain (the solver, then the step kernel that needs it) is the longer: it
ended at 29.6 s against this process's 23.9 s (benchmarks/README.md, "A quicker front
end").

The helper is an optimisation only: if it cannot start, fails or takes longer than
HELPER_TIMEOUT, this process compiles whatever is missing itself, as it always did.
`PARDEM_COMPILE_AHEAD=0` turns it off; it is off under an MPI launch of more than one
rank (each rank would start its own: twice the processes, no core to spare).
"""
from __future__ import annotations

import importlib
import os
import pickle
import select
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENABLE_VARIABLE = "PARDEM_COMPILE_AHEAD"
SOLVER_JOB = "solver"  # the job names Simulation waits for
STEP_JOB = "step"
HELPER_TIMEOUT = 900.0  # s: several times a cold compile of the largest scene here
_MPI_SIZE_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE")
_MPI_PREFIXES = ("OMPI_", "PMIX_", "PMI_")


def enabled() -> bool:
    """False when switched off (PARDEM_COMPILE_AHEAD=0) or under a multi-rank MPI launch."""
    if os.environ.get(ENABLE_VARIABLE, "1").strip() == "0":
        return False
    for name in _MPI_SIZE_VARIABLES:
        try:
            if int(os.environ.get(name, "1")) > 1:
                return False
        except ValueError:
            return False
    return True


def argument_types(args: tuple) -> tuple:
    """The Numba types a kernel call with these arguments is compiled for."""
    from numba import typeof

    return tuple(typeof(arg) for arg in args)


def is_cached(dispatcher, signature: tuple) -> bool:
    """True when `dispatcher` is compiled here for `signature` or its Numba cache holds
    that compile. A Numba whose internals differ (or NUMBA_DISABLE_JIT) reads True: no
    helper is started."""
    try:
        if tuple(signature) in dispatcher.overloads:
            return True
        cache = dispatcher._cache
        key = cache._index_key(tuple(signature), dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 - any surprise means: do not start a helper
        return True


def never_compiled(*dispatchers) -> bool:
    """True when none of these kernels has an index file in its Numba cache: nothing was
    ever compiled for them there (a first run, or a new version of the source). Cheap
    enough to ask before the scene's set-up, so that a helper can start while the set-up
    runs. A Numba whose internals differ reads False."""
    try:
        return not any(os.path.exists(d._cache._cache_file._index_path) for d in dispatchers)
    except Exception:  # noqa: BLE001 - any surprise means: do not start a helper early
        return False


class Helper:
    """A helper process compiling jobs (name, kernel, signature) in the order sent.

    Every failure (no process, a crash, the timeout) only stops the waiting: this process
    then compiles what is missing itself. close() reports a helper that failed in one line
    on stderr."""

    def __init__(self) -> None:
        package_root = str(Path(__file__).resolve().parents[1])
        # not a rank of the launch: no MPI variables (it never imports mpi4py either)
        env = {k: v for k, v in os.environ.items() if not k.startswith(_MPI_PREFIXES)}
        env["PYTHONPATH"] = os.pathsep.join(
            [package_root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        self._log = tempfile.TemporaryFile()
        self._sent: list[str] = []
        self._done: set[str] = set()
        self._buffer = b""
        self._deadline = time.monotonic() + HELPER_TIMEOUT
        self._stopped = False  # ended early, crashed, timed out or never started
        self._process = None
        try:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "pardem.compile_ahead"], env=env,
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log)
        except OSError as exc:
            self._stopped = True
            self._report(f"not started: {exc}")

    @property
    def jobs(self) -> tuple[str, ...]:
        """The names of the jobs sent."""
        return tuple(self._sent)

    def send(self, name: str, dispatcher, signature: tuple) -> None:
        """Queue one compile: `dispatcher` (a cached kernel) for the argument types."""
        self._sent.append(name)
        self._write((name, dispatcher.py_func.__module__, dispatcher.py_func.__qualname__,
                     tuple(signature)))

    def end_of_jobs(self) -> None:
        self._write(None)
        if self._process is not None:
            try:
                self._process.stdin.close()
            except OSError:
                pass

    def wait(self, name: str) -> None:
        """Until the helper has cached `name` (or stopped: this process then compiles it)."""
        while name in self._sent and name not in self._done and not self._stopped:
            self._read_line()

    def close(self) -> None:
        """Wait for every job sent, then for the process to end."""
        for name in self._sent:
            self.wait(name)
        if self._process is not None:
            try:
                self._process.wait(timeout=max(1.0, self._deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            if self._process.returncode != 0:
                self._report(f"exit status {self._process.returncode}")
        self._log.close()

    def abandon(self) -> None:
        """Stop the helper without waiting (this process failed)."""
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        self._log.close()

    def _write(self, job) -> None:
        if self._stopped:
            return
        try:
            pickle.dump(job, self._process.stdin)
            self._process.stdin.flush()
        except (OSError, ValueError):
            self._stopped = True

    def _read_line(self) -> None:
        """The next job name the helper printed; at its end or the timeout, stopped."""
        while b"\n" not in self._buffer:
            left = self._deadline - time.monotonic()
            try:  # select on a pipe is POSIX: elsewhere the helper reads as stopped
                ready = left > 0 and select.select([self._process.stdout], [], [], left)[0]
                chunk = os.read(self._process.stdout.fileno(), 4096) if ready else b""
            except (OSError, ValueError):
                ready, chunk = False, b""  # and the helper is stopped below
            if not chunk:
                self._stopped = True
                if not ready:
                    self._process.kill()
                return
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        self._done.add(line.decode().strip())

    def _report(self, what: str) -> None:
        self._log.seek(0)
        lines = self._log.read().decode(errors="replace").strip().splitlines()
        last = f": {lines[-1]}" if lines else ""
        sys.stderr.write(f"pardem: the compile helper stopped ({what}{last}); the rest "
                         "is compiled in this process\n")


def _serve() -> None:
    """The helper: compile each job read from stdin, then print its name."""
    # the jobs' kernels live here: imported while a helper started early waits for them
    importlib.import_module("pardem.stepping")
    source = sys.stdin.buffer
    while True:
        job = pickle.load(source)
        if job is None:
            return
        name, module, qualname, signature = job
        target = importlib.import_module(module)
        for part in qualname.split("."):
            target = getattr(target, part)
        target.compile(signature)
        sys.stdout.write(name + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    _serve()
