"""``pardem info FILE.h5``: frames, particles, shapes and run metadata of an output file.

A missing, foreign or damaged file is bad input (exit 2, one line); a ``.partial`` file
left by a run that did not finish is summarised like a complete one, with a note.
"""
from __future__ import annotations

import argparse

from pardem.cli.console import Console
from pardem.errors import InputError
from pardem.io.reader import OutputFile, open_output


def info_command(args: argparse.Namespace, console: Console) -> int:
    with open_output(args.file) as output:
        try:
            lines = summary_lines(output)
        except (OSError, KeyError) as exc:  # HDF5 could not read an object: the file is damaged
            raise InputError(args.file, "", f"damaged output file ({exc})") from None
    for line in lines:
        console.info(line)
    return 0


def summary_lines(output: OutputFile) -> list[str]:
    """The report of ``pardem info``, one string per line."""
    attrs = output.attrs
    lines = [f"file        {output.file_name}" + ("  (incomplete run: the run did not finish)"
                                                   if output.incomplete else "")]
    lines.append(f"pardem      {attrs['pardem_version']}, {attrs['ranks']} rank{'s' if attrs['ranks'] != 1 else ''}, "
                 f"dt {attrs['dt']:.6g} s")
    settings = output.simulation_settings()
    if settings:
        lines.append("simulation  " + ", ".join(f"{key} = {_toml_value(value)}" for key, value in settings.items()))
    steps = output.frames
    if steps:
        first, last = output.frame_attrs(steps[0]), output.frame_attrs(steps[-1])
        lines.append(f"frames      {len(steps)} (step {first['step']} at t = {first['time']:.6g} s "
                     f"to step {last['step']} at t = {last['time']:.6g} s)")
        counts = [output.particle_count(step) for step in steps]
        spread = f" (first frame {counts[0]})" if counts[0] != counts[-1] else ""
        lines.append(f"particles   {counts[-1]} in the last frame{spread}")
        lines.append(f"last frame  solver failures {last['solver_failures']}, imbalance {last['imbalance']:.3g}")
    else:
        lines.append("frames      0")
    lines.append(f"shapes      {len(output.shape_names)}")
    for index, name in enumerate(output.shape_names):
        shape = output.shapes[name]
        mass = f", mass {shape['mass']:.6g} kg" if "mass" in shape else ""
        lines.append(f"  {index} {name}: {shape['kind']}, volume {shape['volume']:.6g} m^3{mass}")
    return lines


def _toml_value(value) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)
