"""The files a run writes beside its output FILE.h5 (interface.md), and the check that
it can write them, made before the run starts rather than when the first frame or the
end of the run reaches them. No HDF5 here: `pardem check` uses it too."""
from __future__ import annotations

import os
from pathlib import Path

from pardem.errors import InputError

PARTIAL_SUFFIX = ".partial"  # the output while the run writes it; renamed at the end


def partial_path_for(path: str | Path) -> Path:
    return Path(str(path) + PARTIAL_SUFFIX)


def xdmf_path_for(path: str | Path) -> Path:
    """FILE.xdmf beside FILE.h5 (or FILE.xdmf appended when the name has no .h5)."""
    path = Path(path)
    return path.with_suffix(".xdmf") if path.suffix == ".h5" else Path(str(path) + ".xdmf")


def checkpoint_path_for(out: str | Path) -> Path:
    """FILE.restart.h5 beside the output FILE.h5 (interface.md)."""
    out = Path(out)
    return out.with_suffix(".restart.h5") if out.suffix == ".h5" else Path(str(out) + ".restart.h5")


def refuse_unwritable(path: str | Path, key: str = "", beside: tuple[Path, ...] = ()) -> None:
    """Bad input (exit 2) naming `path` (and `key`, the option that gave it): its folder
    is missing or not writable, or it or one of the files `beside` it is a folder."""
    path = Path(path)
    folder = path.parent
    if not folder.is_dir():
        raise InputError(str(path), key, f"cannot write: folder '{folder}' does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(str(path), key, f"cannot write: no permission to create files in '{folder}'")
    for target in (path, *beside):
        if target.is_dir():
            raise InputError(str(path), key, f"cannot write: '{target}' is a folder; name a file")


def refuse_unwritable_output(out: str | Path) -> None:
    """refuse_unwritable for a run's output and the files it writes beside it."""
    refuse_unwritable(out, beside=(partial_path_for(out), checkpoint_path_for(out), xdmf_path_for(out)))
