"""``pardem run SCENE.toml [--out F] [--restart F]`` and ``pardem`` with no command."""
from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

from pardem.cli.console import Console
from pardem.errors import InputError
from pardem.io.paths import partial_path_for, refuse_unwritable_output
from pardem.scene import Scene, load_scene

DEFAULT_SCENE = "default.toml"


def run_command(args: argparse.Namespace, console: Console) -> int:
    from pardem.stop_signals import StopRequests

    # caught from here on: a signal during the set-up (compiling, inserting) stops the
    # run at its first look at the signals, with a checkpoint, instead of killing it
    with StopRequests() as stops:
        if args.command is None:
            with resources.as_file(resources.files("pardem") / "data" / DEFAULT_SCENE) as path:
                scene = load_scene(path)
            out, restart = None, None
            console.info(f"pardem: running the embedded default scene {path}")
        else:
            scene = load_scene(args.scene)
            out, restart = args.out, args.restart
        return run_scene(scene, out, restart, console, stops)


def run_scene(scene: Scene, out: str | None, restart: str | None, console: Console,
              stops) -> int:
    """Validate the run's files and time step, then hand the scene to the simulator.
    stops: the installed pardem.stop_signals.StopRequests."""
    from pardem.dynamics.timestep import choose_time_step

    if restart is not None and not Path(restart).is_file():
        raise InputError(restart, "", "file not found")
    out = out or scene.simulation.output
    refuse_unwritable_output(out)
    if restart is not None:
        # a restart writes only the frames after its checkpoint: replacing this file
        # (most often the run before the checkpoint, or the checkpoint; FILE.partial:
        # the frames of the run a signal stopped) would lose data
        for existing in (Path(out), partial_path_for(out)):
            if existing.exists():
                raise InputError(str(existing), "", "exists; a restart writes only the "
                                 "frames after the checkpoint and would replace it: name "
                                 "a new file with --out")
    choice = choose_time_step(scene)
    for warning in (choice.warning, choice.impact_warning):
        if warning:
            console.warn(warning)
    console.detail(f"time step {choice.dt:.4g} s ({choice.reason})")
    from pardem.simulation import run

    run(scene, out, restart, console, stops=stops)
    return 0
