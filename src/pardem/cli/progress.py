"""The run's progress line on rank 0.

In a terminal one line is redrawn in place (carriage return) a few times a second; in a
batch log (stdout not a terminal, or any MPI launch) a plain line is printed every
BATCH_INTERVAL seconds of wall time, so a Slurm log stays short and greppable:

    [ 42.0%] t = 0.1260 s  step 35000/83300  2,950 steps/s  ETA 0:00:16  contacts 812  solver failures 0
"""
from __future__ import annotations

import sys
import time
from typing import TextIO

from pardem.cli.console import launched_under_mpi

TERMINAL_INTERVAL = 0.25  # seconds between redraws in a terminal
BATCH_INTERVAL = 30.0     # seconds between lines in a batch log (and under mpirun)


def format_duration(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "--:--:--"
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


class Progress:
    def __init__(self, total_steps: int, start_step: int = 0, enabled: bool = True,
                 stream: TextIO | None = None, interactive: bool | None = None):
        self.stream = stream or sys.stdout
        self.enabled = enabled
        if interactive is None:
            # mpirun hands each rank a pseudo-terminal even when the job's output goes to
            # a file, so under MPI a redrawn line cannot be told from a batch log
            interactive = self.stream.isatty() and not launched_under_mpi()
        self.interactive = interactive
        self.interval = TERMINAL_INTERVAL if self.interactive else BATCH_INTERVAL
        self.total = total_steps
        self.start_step = start_step
        self.started = time.monotonic()
        self.last_shown = self.started
        self._drawn = False

    def line(self, step: int, sim_time: float, contacts: int, failures: int) -> str:
        elapsed = time.monotonic() - self.started
        done = step - self.start_step
        rate = done / elapsed if elapsed > 0 else 0.0
        remaining = (self.total - step) / rate if rate > 0 else float("inf")
        percent = 100.0 * step / self.total if self.total else 100.0
        return (f"[{percent:5.1f}%] t = {sim_time:.4f} s  step {step}/{self.total}  "
                f"{rate:,.0f} steps/s  ETA {format_duration(remaining)}  "
                f"contacts {contacts}  solver failures {failures}")

    def update(self, step: int, sim_time: float, contacts: int, failures: int,
               force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last_shown < self.interval:
            return
        self.last_shown = now
        text = self.line(step, sim_time, contacts, failures)
        if self.interactive:
            self.stream.write("\r" + text + "\033[K")
            self._drawn = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def finish(self, step: int, sim_time: float, contacts: int, failures: int) -> None:
        self.update(step, sim_time, contacts, failures, force=True)
        if self.enabled and self.interactive and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
