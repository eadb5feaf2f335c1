"""The ``pardem`` command line: parse, dispatch, and map failures to exit codes.

Exit status (docs/interface.md): 0 success; 2 bad input (one line naming the file, the
key path and the problem); 1 a failed run; 130 interrupted.  With no command, pardem
runs the embedded default scene (pardem/data/default.toml).
"""
from __future__ import annotations

import argparse
import sys
import traceback
from typing import NoReturn, Sequence

from pardem import __version__
from pardem.cli.console import NORMAL, QUIET, VERBOSE, Console, mpi_rank
from pardem.errors import InputError, RunError, RunStopped


class _OneLineParser(argparse.ArgumentParser):
    """A usage error is bad input: one line, exit 2 (argparse's default is two lines)."""

    def error(self, message: str) -> NoReturn:
        line = f"{self.prog}: {message} (see {self.prog} --help)"
        from pardem.parallel.abort import abort_all_ranks

        abort_all_ranks(line, 2)  # under MPI: printed once, every rank ended (no banner)
        sys.stderr.write(line + "\n")
        raise SystemExit(2)


def _verbosity_flags(parser: argparse.ArgumentParser, default) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=QUIET, default=default,
                       help="print errors only")
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=VERBOSE, default=default,
                       help="print more detail")


def _image_size(text: str) -> tuple[int, int]:
    """'WxH' -> (W, H), each 16..8192 pixels."""
    width, _, height = text.lower().partition("x")
    try:
        size = (int(width), int(height))
    except ValueError:
        size = (0, 0)
    if not all(16 <= v <= 8192 for v in size):
        raise argparse.ArgumentTypeError(f"--size must be WxH with 16..8192 pixels each, got '{text}'")
    return size


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="pardem",
        description="MPI-parallel DEM for superquadric, poly-superquadric and multi-superquadric particles. "
        "Without a command, runs the embedded default scene.",
    )
    parser.add_argument("--version", action="version", version=f"pardem {__version__}")
    _verbosity_flags(parser, NORMAL)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)

    def command(name: str, help_text: str) -> argparse.ArgumentParser:
        sub = commands.add_parser(name, help=help_text, description=help_text)
        # Also accepted after the command; SUPPRESS keeps a flag given before it.
        _verbosity_flags(sub, argparse.SUPPRESS)
        return sub

    run = command("run", "validate a scene and run it")
    run.add_argument("scene", metavar="SCENE.toml")
    run.add_argument("--out", metavar="FILE.h5", help="output file (default: simulation.output of the scene)")
    run.add_argument("--restart", metavar="CHECKPOINT.h5", help="continue from this checkpoint")

    check = command("check", "validate a scene; print masses, time steps and a memory estimate")
    check.add_argument("scene", metavar="SCENE.toml")
    check.add_argument("--out", metavar="FILE.h5", help="the output file the run will write (default: simulation.output of the scene)")
    check.add_argument("--compile", action="store_true",
                       help="also compile the scene's kernels into the cache (before mpirun)")

    info = command("info", "frames, particles, shapes and run metadata of an output file")
    info.add_argument("file", metavar="FILE.h5")

    analyze = command("analyze", "packing fraction, coordination number and energy of a frame")
    analyze.add_argument("file", metavar="FILE.h5")
    analyze.add_argument("--frame", type=int, default=-1, metavar="N", help="frame index (default: the last)")

    render = command("render", "draw a frame to an image")
    render.add_argument("file", metavar="FILE.h5")
    render.add_argument("--frame", type=int, default=-1, metavar="N", help="frame index (default: the last)")
    render.add_argument("-o", "--output", required=True, metavar="IMAGE.png")
    render.add_argument("--size", type=_image_size, default=(1200, 900), metavar="WxH",
                        help="image size in pixels (default: 1200x900)")
    return parser


def _dispatch(args: argparse.Namespace, console: Console) -> int:
    # Imported per command so that `pardem check` loads no more than it needs.
    if args.command == "check":
        from pardem.cli.check import check_command

        return check_command(args, console)
    if args.command == "info":
        from pardem.cli.info import info_command

        return info_command(args, console)
    if args.command == "analyze":
        from pardem.cli.analyze import analyze_command

        return analyze_command(args, console)
    if args.command == "render":
        from pardem.cli.render import render_command

        return render_command(args, console)
    from pardem.cli.run import run_command

    return run_command(args, console)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0)
    console = Console(verbosity=args.verbosity, is_root=mpi_rank() == 0)
    try:
        return _dispatch(args, console)
    except InputError as exc:
        return _fail(console, str(exc), InputError.exit_code)
    except RunError as exc:
        return _fail(console, exc.message, RunError.exit_code)
    except RunStopped as exc:  # every rank stops after the same step, files closed
        return _fail(console, exc.message, exc.exit_code)
    except KeyboardInterrupt:
        return _fail(console, "pardem: interrupted", 130)
    except Exception:  # a bug: keep the traceback, but never leave other ranks waiting
        from pardem.parallel.abort import abort_all_ranks

        abort_all_ranks(traceback.format_exc(), 1)
        raise


def _fail(console: Console, message: str, exit_code: int) -> int:
    """Report a failure or a stop; under MPI end every rank (the others may be waiting;
    and an abort, unlike a non-zero exit, gets no mpirun banner)."""
    from pardem.parallel.abort import abort_all_ranks

    abort_all_ranks(message, exit_code)  # returns only outside an MPI launch
    console.error(message)
    return exit_code
