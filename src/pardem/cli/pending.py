"""Commands whose parser exists but whose implementation does not yet: analyze, render."""
from __future__ import annotations

import argparse

from pardem.cli.console import Console
from pardem.errors import RunError


def not_implemented(args: argparse.Namespace, console: Console) -> int:
    raise RunError(f"pardem {args.command}: not implemented yet")
