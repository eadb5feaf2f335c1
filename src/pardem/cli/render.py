"""``pardem render FILE.h5 [--frame N] -o IMAGE.png [--size WxH]``: a picture of one frame.

Rendered by OVITO's software Tachyon renderer (pardem.analysis.render); a renderer that
cannot start here is a failed run (exit 1) with the reason.
"""
from __future__ import annotations

import argparse

from pardem.analysis.render import RendererUnavailable, render_bodies
from pardem.cli.analyze import frame_step
from pardem.cli.console import Console
from pardem.errors import InputError, RunError
from pardem.io.paths import refuse_unwritable
from pardem.io.reader import open_output
from pardem.scene import parse_scene


def render_command(args: argparse.Namespace, console: Console) -> int:
    if not args.output.lower().endswith(".png"):
        raise InputError(args.output, "-o", "the image must be a .png file")
    refuse_unwritable(args.output, "-o")  # before the frame is read and drawn
    with open_output(args.file) as output:
        step = frame_step(output, args.frame)
        try:
            rows = output.frame(step)
        except (OSError, KeyError) as exc:
            raise InputError(args.file, "", f"damaged output file ({exc})") from None
        scene = parse_scene(output.attrs["scene"], file=f"{args.file}:/@scene")
    if len(rows["id"]) == 0:
        raise InputError(args.file, f"/frames/{step:09d}", "the frame holds no particles")
    shapes = [spec.shape for spec in scene.shapes.values()]
    try:
        path = render_bodies(shapes, rows["shape"], rows["position"], rows["orientation"], args.output,
                             size=args.size)
    except RendererUnavailable as exc:
        raise RunError(f"pardem render: {exc}") from None
    console.info(f"pardem: wrote {path} ({args.size[0]} x {args.size[1]}, step {step}, {len(rows['id'])} particles)")
    return 0
