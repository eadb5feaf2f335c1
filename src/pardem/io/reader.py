"""Reading an output file back (the layout of docs/interface.md and pardem.io.frames).

    with open_output("bed.h5") as out:
        out.attrs          # pardem_version, scene, ranks, dt
        out.shape_names    # in shape-index order
        out.frames         # step numbers, ascending
        rows = out.frame(out.frames[-1])   # name -> array, rows sorted by id

Every problem is an InputError ``FILE: KEY: problem`` whose key is the HDF5 path of the
object at fault, ``PATH@NAME`` for an attribute.  A ``FILE.h5.partial`` (a run that did
not finish) is read like a complete file; ``incomplete`` tells it apart.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pardem.errors import InputError
from pardem.io.checkpoint import FORMAT as CHECKPOINT_FORMAT
from pardem.io.frames import FRAME_COLUMNS, frame_group_name
from pardem.io.paths import PARTIAL_SUFFIX, partial_path_for

ROOT_ATTRIBUTES = ("pardem_version", "scene", "ranks", "dt")
FRAME_ATTRIBUTES = ("step", "time", "slab_bounds", "imbalance", "solver_failures")


def open_output(path: str | Path) -> OutputFile:
    """Open a pardem output file for reading; InputError when it is missing or not one."""
    return OutputFile(path)


class OutputFile:
    """An open output file; use as a context manager or call close()."""

    def __init__(self, path: str | Path) -> None:
        self.file_name = str(path)
        self.path = Path(path)
        self.incomplete = self.path.name.endswith(PARTIAL_SUFFIX)
        if not self.path.is_file():
            partial = partial_path_for(path)
            hint = f" (an unfinished run left {partial.name})" if partial.is_file() else ""
            problem = "is a directory, not an output file" if self.path.is_dir() else "file not found" + hint
            raise InputError(self.file_name, "", problem)
        if not h5py.is_hdf5(self.path):
            raise InputError(self.file_name, "", "not a pardem output file (not an HDF5 file)")
        try:
            self._file = h5py.File(self.path, "r")
        except OSError as exc:
            raise InputError(self.file_name, "", f"not a pardem output file (unreadable HDF5: {exc})") from None
        try:
            self._read_metadata()
        except (OSError, KeyError) as exc:  # HDF5 could not read an object: the file is damaged
            self._file.close()
            raise InputError(self.file_name, "", f"damaged output file ({exc})") from None
        except BaseException:
            self._file.close()
            raise

    def _read_metadata(self) -> None:
        if "pardem_version" not in self._file.attrs:
            raise InputError(self.file_name, "", "not a pardem output file (no pardem_version attribute)")
        if self._file.attrs.get("format") == CHECKPOINT_FORMAT:
            raise InputError(self.file_name, "", "a pardem checkpoint, not an output file: it restarts "
                             "a run (pardem run SCENE.toml --restart FILE); its frames are in the output "
                             "beside it")
        self.attrs: dict[str, Any] = {name: self._attribute(self._file, name) for name in ROOT_ATTRIBUTES}
        names = self._dataset("/shapes/names")
        if names.ndim != 1 or names.dtype.kind not in "SO":
            raise InputError(self.file_name, "/shapes/names", "must be a list of strings")
        self.shape_names: list[str] = [n.decode() if isinstance(n, bytes) else str(n) for n in names[...]]
        self.shapes: dict[str, dict[str, Any]] = {name: self._shape(name) for name in self.shape_names}
        frames = self._group("/frames")
        steps = []
        for name in frames:
            if not (name.isdigit() and len(name) == 9 and isinstance(frames[name], h5py.Group)):
                raise InputError(self.file_name, f"/frames/{name}", "not a frame (a 9-digit step group)")
            steps.append(int(name))
        self.frames: list[int] = sorted(steps)

    def _shape(self, name: str) -> dict[str, Any]:
        group = self._group(f"/shapes/{name}")
        properties: dict[str, Any] = {key: self._attribute(group, key) for key in group.attrs}
        for key in ("kind", "volume"):
            if key not in properties:
                raise InputError(self.file_name, f"{group.name}@{key}", "missing")
        for key, item in group.items():
            if isinstance(item, h5py.Dataset):
                properties[key] = item[...]
        return properties

    # ------------------------------------------------------------------ frames

    def frame_attrs(self, step: int) -> dict[str, Any]:
        """step, time, slab_bounds, imbalance, solver_failures of one frame."""
        group = self._frame_group(step)
        return {name: self._attribute(group, name) for name in FRAME_ATTRIBUTES}

    def particle_count(self, step: int) -> int:
        """Rows in one frame, without reading them."""
        return int(self._checked_column(self._frame_group(step), "id").shape[0])

    def frame(self, step: int) -> dict[str, np.ndarray]:
        """Every per-row dataset of one frame, rows sorted by id."""
        group = self._frame_group(step)
        ids = self._checked_column(group, "id")[...]
        columns = {name: self._checked_column(group, name) for name in FRAME_COLUMNS}
        for name, item in group.items():
            if name not in columns and isinstance(item, h5py.Dataset):
                if item.ndim < 1 or item.shape[0] != ids.shape[0]:
                    raise InputError(self.file_name, item.name, f"has {item.shape} rows, the frame {ids.shape[0]}")
                columns[name] = item
        order = np.argsort(ids, kind="stable")
        return {name: dataset[...][order] for name, dataset in columns.items()}

    def simulation_settings(self) -> dict[str, Any]:
        """The [simulation] table of the scene stored in the file (as written)."""
        try:
            document = tomllib.loads(self.attrs["scene"])
        except tomllib.TOMLDecodeError as exc:
            raise InputError(self.file_name, "/@scene", f"the stored scene is not valid TOML ({exc})") from None
        settings = document.get("simulation", {})
        return settings if isinstance(settings, dict) else {}

    def _frame_group(self, step: int) -> h5py.Group:
        name = "/" + frame_group_name(step)
        if name not in self._file:
            raise InputError(self.file_name, name, "no such frame")
        return self._file[name]

    def _checked_column(self, group: h5py.Group, name: str) -> h5py.Dataset:
        dtype, trailing = FRAME_COLUMNS[name]
        key = f"{group.name}/{name}"
        dataset = group.get(name)
        if not isinstance(dataset, h5py.Dataset):
            raise InputError(self.file_name, key, "missing")
        if dataset.dtype != dtype or dataset.shape[1:] != trailing or dataset.ndim != 1 + len(trailing):
            expected = "(" + ", ".join(["N", *map(str, trailing)]) + ")"
            raise InputError(self.file_name, key, f"is {dataset.dtype} {dataset.shape}, must be {dtype} {expected}")
        ids = group.get("id")
        if isinstance(ids, h5py.Dataset) and dataset.shape[0] != ids.shape[0]:
            raise InputError(self.file_name, key, f"has {dataset.shape[0]} rows, id has {ids.shape[0]}")
        return dataset

    # ------------------------------------------------------------------ helpers

    def _attribute(self, obj: h5py.HLObject, name: str) -> Any:
        if name not in obj.attrs:
            raise InputError(self.file_name, f"{obj.name}@{name}", "missing")
        value = obj.attrs[name]
        if isinstance(value, bytes):
            return value.decode()
        if isinstance(value, np.generic):
            return value.item()
        return value

    def _group(self, path: str) -> h5py.Group:
        item = self._file.get(path)
        if not isinstance(item, h5py.Group):
            raise InputError(self.file_name, path, "missing")
        return item

    def _dataset(self, path: str) -> h5py.Dataset:
        item = self._file.get(path)
        if not isinstance(item, h5py.Dataset):
            raise InputError(self.file_name, path, "missing")
        return item

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> OutputFile:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
