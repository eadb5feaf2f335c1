"""``pardem analyze FILE.h5 [--frame N]``: packing fractions, coordination, kinetic energy.

The definitions are pardem.analysis.bed's and are restated in the report.  A missing
or foreign file, or a frame index outside the file's frames, is bad input (exit 2).
"""
from __future__ import annotations

import argparse

from pardem.analysis.bed import BedAnalysis, analyze_bed, bed_from_output
from pardem.cli.console import Console
from pardem.errors import InputError
from pardem.io.reader import OutputFile, open_output


def frame_step(output: OutputFile, index: int) -> int:
    """The step of frame ``index`` (0-based; negative counts from the last)."""
    count = len(output.frames)
    if not -count <= index < count:
        available = f"0..{count - 1} (or -1 for the last)" if count else "none: the file has no frames"
        raise InputError(output.file_name, "--frame", f"no frame {index}; frames {available}")
    return output.frames[index]


def analyze_command(args: argparse.Namespace, console: Console) -> int:
    with open_output(args.file) as output:
        step = frame_step(output, args.frame)
        try:
            time = output.frame_attrs(step)["time"]
            bed = bed_from_output(output, step)
        except (OSError, KeyError) as exc:  # HDF5 could not read an object: the file is damaged
            raise InputError(args.file, "", f"damaged output file ({exc})") from None
        position = output.frames.index(step)
        total = len(output.frames)
    if bed.count == 0:
        raise InputError(args.file, f"/frames/{step:09d}", "the frame holds no particles")
    result = analyze_bed(bed)
    mm = 1e3
    lines = [
        f"file          {args.file}",
        f"frame         {position} of {total} (step {step}, t = {time:.6g} s), {result.count} particles, "
        f"d_eq {result.equal_diameter * mm:.4g} mm (mean equal-volume diameter)",
    ]
    if bed.container is None:
        lines.append("packing       none: the scene has no [container], and the bed height, the "
                     "packing fractions and the bulk region are measured in its box")
    else:
        lines += _packing_lines(result)
    relative = (f"{result.kinetic_per_body / result.kinetic_scale:.3g} m g d_eq; "
                if result.kinetic_scale > 0.0 else "")  # no gravity: no m g d_eq
    bulk = (f"; bulk {result.bulk_coordination:.3f} over {result.bulk_bodies} particles centred in the region"
            if result.bulk_bodies else "")
    lines += [
        f"coordination  {result.coordination:.3f} contacts per particle ({result.contacts} particle-particle "
        f"contacts){bulk}",
        f"kinetic       {result.kinetic_per_body:.4g} J per particle ({relative}translational "
        f"{result.kinetic_translational:.4g} J, rotational {result.kinetic_rotational:.4g} J)",
    ]
    for line in lines:
        console.info(line)
    return 0


def _packing_lines(result: BedAnalysis) -> list[str]:
    """The report's lines on the bed in its box: height, fractions, bulk region."""
    mm = 1e3
    lines = [
        f"bed height    h = {result.bed_height * mm:.4g} mm (highest body top above the floor; "
        "top = centre of mass + equal-volume radius)",
        f"global        packing fraction {result.global_fraction:.4f} (particle volume / floor area x h)",
        f"free surface  z = {result.surface * mm:.4g} mm (median over {result.surface_columns[0]} x "
        f"{result.surface_columns[1]} floor columns of the highest body top)",
    ]
    if result.region is None:
        return lines + [f"bulk          no bulk region: the bed is too small for a margin of "
                        f"{result.margin * mm:.4g} mm (2 d_eq) from the walls, the floor and the free surface"]
    lo, hi = result.region.lo * mm, result.region.hi * mm
    extent = " x ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(lo, hi))
    inside = result.region_volume
    return lines + [
        f"bulk region   {extent} mm (margin {result.margin * mm:.4g} mm = 2 d_eq from the walls, "
        "the floor and the free surface)",
        f"bulk          packing fraction {result.bulk_fraction:.4f} +- {result.bulk_fraction_error:.1g} "
        f"({inside.inside} bodies inside, {inside.cut} cut by the region's faces and integrated)",
    ]
