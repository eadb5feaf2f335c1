"""Checkpoints: everything a restart needs, on any number of ranks (docs/internals.md
"Checkpoint").

``write_checkpoint`` writes every rank's owned bodies (all of ``bodies.STATE_ARRAYS``,
the positions at the last neighbour-list build included), the contact history rows and
the run's counters to ``PATH.tmp`` (collective over the simulation's communicator), then
rank 0 fsyncs it and renames it onto ``PATH``: the previous checkpoint stays whole until
the new one is complete. ``read_checkpoint`` reads one back on every rank, whole, with
bodies sorted by id and pair-history rows de-duplicated (a pair across a slab boundary is
held, identically, by both ranks); any file that is not a complete pardem checkpoint is
bad input (InputError, exit 2).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import h5py
import numpy as np

import pardem
from pardem.bodies import STATE_ARRAYS
from pardem.contact.history import N_FLOAT, N_INT, ContactHistory
from pardem.errors import InputError, RunError
from pardem.io.collective import collective_file, write_rows_collective

if TYPE_CHECKING:
    from pardem.scene import Material
    from pardem.shapes.table import ShapeTable
    from pardem.simulation import Simulation

FORMAT = "pardem-checkpoint"
FORMAT_VERSION = 2
# Version 1 (before the warm-start rates) had history floats of 8 columns; its rows are
# read with the rate columns zero, i.e. no extrapolation at the first step.
READABLE_VERSIONS = (1, 2)
_V1_HISTORY_FLOATS = 8
TMP_SUFFIX = ".tmp"
# A restarting scene's shape volumes must match the checkpoint's to this relative error
VOLUME_MATCH_TOLERANCE = 1e-9
HISTORY_GROUPS = ("pair_history", "wall_history")
_INTEGER_BODY_ARRAYS = ("id", "shape", "material")
_BODY_TRAILING = {"id": (), "shape": (), "material": (), "mass": (), "inv_mass": (),
                  "quaternion": (4,)}  # every other body array is (N, 3)
# name -> (dtype, trailing shape) of the /bodies datasets
BODY_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    name: (np.dtype(np.int64 if name in _INTEGER_BODY_ARRAYS else np.float64),
           _BODY_TRAILING.get(name, (3,)))
    for name in STATE_ARRAYS}
HISTORY_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    "keys": (np.dtype(np.int64), (2,)),
    "floats": (np.dtype(np.float64), (N_FLOAT,)),
    "ints": (np.dtype(np.int64), (N_INT,)),
}


@dataclass
class Checkpoint:
    """A checkpoint read back whole: plain numpy arrays and numbers."""

    file: str                      # for messages
    bodies: dict[str, np.ndarray]  # STATE_ARRAYS, all bodies, rows sorted by id
    pair_history: ContactHistory   # unique keys, sorted
    wall_history: ContactHistory
    slab_bounds: np.ndarray        # (K+1,) at the last build
    axis: int                      # the slabs' normal: 0, 1, 2 for x, y, z
    ranks: int
    step: int
    time: float
    dt: float
    solver_failures: int           # all ranks, so far
    rebuilds: int
    peak_kinetic: float
    reference_energy: float | None
    scene_text: str
    pardem_version: str
    shape_names: list[str]
    shape_volume: np.ndarray       # (S,) unit-density volumes, to recognise the shapes
    material_names: list[str]
    wall_count: int

    def check_matches(self, shape_names: list[str], shape_volume: np.ndarray,
                      material_names: list[str], wall_count: int) -> None:
        """InputError unless the restarting scene has the checkpoint's shapes, materials
        and walls (body and history rows index them)."""
        if list(shape_names) != self.shape_names:
            raise InputError(self.file, "shapes", f"the checkpoint's shapes {self.shape_names} "
                             f"are not the scene's {list(shape_names)}")
        # Within roundoff, not bit for bit: the volumes come out of lgamma and exp, whose
        # last bits may differ on another machine or after a change of summation order.
        if not np.allclose(np.asarray(shape_volume), self.shape_volume,
                           rtol=VOLUME_MATCH_TOLERANCE, atol=0.0):
            raise InputError(self.file, "shapes", "the checkpoint's shapes differ from the "
                             "scene's (different volumes)")
        if list(material_names) != self.material_names:
            raise InputError(self.file, "materials", f"the checkpoint's materials "
                             f"{self.material_names} are not the scene's {list(material_names)}")
        if wall_count != self.wall_count:
            raise InputError(self.file, "walls", f"the checkpoint has {self.wall_count} walls, "
                             f"the scene {wall_count}")

    def check_bodies_fit(self, shape_names: list[str], table: ShapeTable,
                         materials: Mapping[str, Material]) -> None:
        """InputError unless the restarting scene's shapes have the elements (sizes,
        blockiness, offsets, orientations) and its materials the densities of the
        checkpoint's own scene: the bodies' poses, masses and moments come from the
        checkpoint and fit only those (a shape whose element moved but kept its volume
        passes check_matches). The contact laws' parameters and the walls' places may
        change. A scene text this pardem no longer reads leaves check_matches alone."""
        from pardem.scene import parse_scene
        from pardem.shapes.table import ShapeTable

        try:
            before = parse_scene(self.scene_text, self.file)
        except InputError:
            return
        then_table = ShapeTable.from_shapes([spec.shape for spec in before.shapes.values()])
        now, then = (np.split(_element_geometry(t), t.shape_elem_start[1:-1])
                     for t in (table, then_table))
        for name, elements, elements_then in zip(shape_names, now, then):
            if elements.shape != elements_then.shape or not np.allclose(
                    elements, elements_then, rtol=1e-12, atol=1e-15):
                raise InputError(self.file, f"shapes.{name}", "the checkpoint's shape has "
                                 "other elements than the scene's (the bodies are posed "
                                 "for the checkpoint's)")
        for name, material in materials.items():
            material_then = before.materials.get(name)
            if material_then is not None and material_then.density != material.density:
                raise InputError(self.file, f"materials.{name}.density",
                                 f"{material.density:g} in the scene, "
                                 f"{material_then.density:g} in the checkpoint, whose "
                                 f"bodies keep their masses")


def _element_geometry(table: ShapeTable) -> np.ndarray:
    """(E, 15): each element's parameters, offset and orientation, rows by shape."""
    return np.column_stack([table.elem_params, table.elem_offset, table.elem_quat])


# ---------------------------------------------------------------------- writing


def write_checkpoint(path: str | Path, sim: Simulation) -> None:
    """Write `sim` to `path` (collective over sim.domain.comm; serial without one)."""
    path = Path(path)
    tmp = Path(str(path) + TMP_SUFFIX)
    comm = sim.domain.comm
    b = sim.bodies
    n = b.n_owned
    blocks = {"bodies": {name: getattr(b, name)[:n] for name in STATE_ARRAYS}}
    for group, history in zip(HISTORY_GROUPS, (sim.pair_history, sim.wall_history)):
        blocks[group] = {"keys": history.keys, "floats": history.floats, "ints": history.ints}
    local = np.array([n, len(sim.pair_history), len(sim.wall_history)], dtype=np.int64)
    counts = np.array(comm.allgather(local)) if comm is not None else local[None]
    rank = 0 if comm is None else comm.rank
    starts = counts[:rank].sum(axis=0)
    totals = counts.sum(axis=0)
    failures = int(sim.domain.sum(np.array([float(sim.stats.total_solver_failures)]))[0])
    with collective_file(tmp, comm) as file:
        attrs = file.attrs
        attrs["format"] = FORMAT
        attrs["format_version"] = np.int64(FORMAT_VERSION)
        attrs["pardem_version"] = pardem.__version__
        attrs["scene"] = sim.scene.text
        attrs["ranks"] = np.int64(sim.domain.ranks)
        attrs["step"] = np.int64(sim.step_index)
        attrs["time"] = np.float64(sim.time)
        attrs["dt"] = np.float64(sim.dt)
        attrs["slab_bounds"] = np.asarray(sim.domain.slab_bounds, dtype=np.float64)
        attrs["axis"] = np.int64(sim.domain.axis)
        attrs["solver_failures"] = np.int64(failures)
        attrs["rebuilds"] = np.int64(sim.stats.rebuilds)
        attrs["peak_kinetic"] = np.float64(sim._peak_kinetic)
        # NaN: no reference energy yet (the first health check sets it)
        attrs["reference_energy"] = np.float64(
            np.nan if sim._reference_energy is None else sim._reference_energy)
        attrs["shape_names"] = np.array([name.encode() for name in sim.shape_names])
        attrs["shape_volume"] = np.asarray(sim.table.shape_volume, dtype=np.float64)
        attrs["material_names"] = np.array([name.encode() for name in sim.material_names])
        attrs["wall_count"] = np.int64(len(sim.walls))
        for column, group in enumerate(blocks):
            columns = BODY_COLUMNS if group == "bodies" else HISTORY_COLUMNS
            for name, rows in blocks[group].items():
                dtype, trailing = columns[name]
                dataset = file.create_dataset(f"{group}/{name}", (int(totals[column]),) + trailing,
                                              dtype=dtype, fill_time="never")
                rows = np.ascontiguousarray(rows, dtype=dtype)
                if comm is None:
                    dataset[...] = rows
                elif totals[column]:  # all ranks agree on the total: none skips alone
                    write_rows_collective(dataset, int(starts[column]), rows)
    problem = ""
    if rank == 0:
        try:
            _publish(tmp, path)
        except OSError as exc:  # must reach every rank, not leave them waiting
            problem = f"{path}: cannot write the checkpoint: {exc}"
    if comm is not None:
        problem = comm.bcast(problem, root=0)
    if problem:
        raise RunError(problem)


def _publish(tmp: Path, path: Path) -> None:
    """Make the complete `tmp` durable, then atomically put it in place of `path`."""
    descriptor = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)
    os.replace(tmp, path)
    folder = os.open(path.parent if str(path.parent) else ".", os.O_RDONLY)
    try:
        os.fsync(folder)  # the rename itself survives a crash
    finally:
        os.close(folder)


# ---------------------------------------------------------------------- reading


def read_checkpoint(path: str | Path, file_for_messages: str | None = None) -> Checkpoint:
    """The checkpoint at `path`, whole (every rank reads it). InputError, one line, for a
    missing, corrupt, truncated or foreign file."""
    name = str(file_for_messages if file_for_messages is not None else path)
    if not Path(path).is_file():
        raise InputError(name, "", "file not found")
    try:
        file = h5py.File(path, "r")
    except OSError:
        raise InputError(name, "", "not a readable HDF5 file (corrupt or truncated)") from None
    try:
        with file:
            return _read(file, name)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        # h5py reports a damaged dataset or attribute only when it is read
        raise InputError(name, "", f"corrupt or truncated checkpoint ({exc})") from None


def _read(file: h5py.File, name: str) -> Checkpoint:
    attrs = file.attrs
    if attrs.get("format") != FORMAT:
        raise InputError(name, "format", f"not a pardem checkpoint (no attribute "
                         f"format = '{FORMAT}')")
    version = int(attrs["format_version"])
    if version not in READABLE_VERSIONS:
        raise InputError(name, "format_version", f"version {version} is not one this pardem "
                         f"reads ({', '.join(map(str, READABLE_VERSIONS))})")
    bodies = {column: _rows(file, name, f"bodies/{column}", *BODY_COLUMNS[column])
              for column in STATE_ARRAYS}
    count = len(bodies["id"])
    for column, rows in bodies.items():
        if len(rows) != count:
            raise InputError(name, f"bodies/{column}", f"{len(rows)} rows, bodies/id has {count}")
    order = np.argsort(bodies["id"], kind="stable")
    bodies = {column: np.ascontiguousarray(rows[order]) for column, rows in bodies.items()}
    if count and np.any(np.diff(bodies["id"]) == 0):
        raise InputError(name, "bodies/id", "a body id occurs twice")
    histories = []
    for group in HISTORY_GROUPS:
        columns = {column: _rows(file, name, f"{group}/{column}",
                                 *_history_column(column, version))
                   for column in HISTORY_COLUMNS}
        if version == 1:
            floats = np.zeros((len(columns["floats"]), N_FLOAT))
            floats[:, :_V1_HISTORY_FLOATS] = columns["floats"]
            columns["floats"] = floats
        if len({len(rows) for rows in columns.values()}) != 1:
            raise InputError(name, group, "keys, floats and ints have different row counts")
        # unpack sorts by key and keeps one row per key
        histories.append(ContactHistory.empty().unpack(ContactHistory(**columns)))
    bounds = np.asarray(attrs["slab_bounds"], dtype=np.float64).reshape(-1)
    if bounds.size < 2 or not np.all(np.diff(bounds) > 0.0):
        raise InputError(name, "slab_bounds", "not an increasing list of at least two values")
    reference = float(attrs["reference_energy"])
    return Checkpoint(
        file=name, bodies=bodies, pair_history=histories[0], wall_history=histories[1],
        slab_bounds=bounds, axis=int(attrs["axis"]), ranks=int(attrs["ranks"]),
        step=int(attrs["step"]),
        time=float(attrs["time"]), dt=float(attrs["dt"]),
        solver_failures=int(attrs["solver_failures"]), rebuilds=int(attrs["rebuilds"]),
        peak_kinetic=float(attrs["peak_kinetic"]),
        reference_energy=None if np.isnan(reference) else reference,
        scene_text=str(attrs["scene"]), pardem_version=str(attrs["pardem_version"]),
        shape_names=[s.decode() for s in attrs["shape_names"]],
        shape_volume=np.asarray(attrs["shape_volume"], dtype=np.float64),
        material_names=[s.decode() for s in attrs["material_names"]],
        wall_count=int(attrs["wall_count"]))


def _history_column(column: str, version: int) -> tuple[np.dtype, tuple[int, ...]]:
    """(dtype, row shape) of a history dataset in a checkpoint of this format version."""
    if column == "floats" and version == 1:
        return np.dtype(np.float64), (_V1_HISTORY_FLOATS,)
    return HISTORY_COLUMNS[column]


def _rows(file: h5py.File, name: str, key: str, dtype: np.dtype,
          trailing: tuple[int, ...]) -> np.ndarray:
    if key not in file or not isinstance(file[key], h5py.Dataset):
        raise InputError(name, key, "missing")
    dataset = file[key]
    if dataset.dtype != dtype or dataset.shape[1:] != trailing:
        raise InputError(name, key, f"has dtype {dataset.dtype} and row shape "
                         f"{dataset.shape[1:]}, must be {dtype} and {trailing}")
    return np.ascontiguousarray(dataset[...])
