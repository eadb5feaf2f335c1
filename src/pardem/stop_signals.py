"""Stopping `pardem run` cleanly on a signal: a batch system's time limit, scancel, kill.

Slurm sends SIGTERM to every task of a job that is cancelled or reaches its time limit
(SIGKILL follows after the cluster's KillWait, 30 s by default), and `#SBATCH
--signal=USR1@120` asks for SIGUSR1 two minutes before the limit. Open MPI's mpirun
forwards SIGUSR1 and SIGUSR2 to every rank and waits; a SIGTERM it forwards too, but
kills the ranks a few seconds later, so under mpirun send SIGUSR1.

The handler only records the signal. The run loop asks every `poll_steps` steps
(`agreed`: one Allreduce on K ranks, so all ranks stop after the same step even when
only some got the signal): STOP_POLL_STEPS, or fewer when the slowest rank's steps
would take longer than STOP_POLL_SECONDS, so that a large bed too stops well within
Slurm's KillWait. It then writes a checkpoint and ends with exit 128 + the signal's
number, the frames so far left in FILE.h5.partial (named as incomplete);
`pardem run SCENE --restart FILE.restart.h5 --out OTHER.h5` goes on from there, bit for
bit as the run would have (tests/test_stop_signals.py).
"""
from __future__ import annotations

import signal
import threading

import numpy as np

STOP_SIGNALS = (signal.SIGTERM, signal.SIGUSR1, signal.SIGUSR2)
# Steps between two looks at the signals: one Allreduce on K ranks, ~1e-7 s a step in
# the seed's beds; at most STOP_POLL_SECONDS of the slowest rank's steps.
STOP_POLL_STEPS = 500
STOP_POLL_SECONDS = 5.0


class StopRequests:
    """The first of STOP_SIGNALS this process received (0: none), while installed."""

    def __init__(self) -> None:
        self.received = 0
        self.poll_steps = STOP_POLL_STEPS  # steps to the next look (agreed sets it)
        self._previous: dict[int, object] = {}

    def install(self) -> StopRequests:
        """Catch STOP_SIGNALS (from the main thread only: elsewhere Python refuses, and
        the signals keep their handlers)."""
        if threading.current_thread() is threading.main_thread():
            for number in STOP_SIGNALS:
                self._previous[number] = signal.signal(number, self._record)
        return self

    def restore(self) -> None:
        """Give the signals their handlers from before install()."""
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        self._previous.clear()

    def __enter__(self) -> StopRequests:
        return self.install()

    def __exit__(self, *exc) -> None:
        self.restore()

    def _record(self, number: int, frame) -> None:
        if not self.received:
            self.received = int(number)

    def agreed(self, domain, seconds_per_step: float = 0.0) -> int:
        """The largest signal number any rank received (collective over the domain's
        ranks; 0: none). seconds_per_step: this rank's wall time per step since the last
        look; the slowest rank's sets poll_steps, the same on every rank."""
        number, slowest = domain.max(np.array([float(self.received), float(seconds_per_step)]))
        self.poll_steps = (STOP_POLL_STEPS if not slowest > 0.0 else
                           int(max(1.0, min(STOP_POLL_STEPS, STOP_POLL_SECONDS / slowest))))
        return int(number)


def signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"
