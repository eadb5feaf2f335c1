"""The output file (docs/interface.md, "Output file"): frames written collectively by all ranks.

``FrameWriter`` creates ``PATH.partial`` through h5py's mpio driver, writes the run's
metadata and the shape table once, then one group ``/frames/<step, 9 digits>`` per call
of ``write_frame``.  Each rank passes only the rows it owns; a rank's rows go to the
offset given by the counts of the ranks before it, so the layout does not depend on the
number of ranks.  ``close()`` writes the XDMF sidecar and renames the file to ``PATH``:
a file under its final name is always a complete run.

Beyond interface.md each frame also holds, per row, the glyph parameters ParaView needs
(its XDMF reader cannot index a per-shape table by the shape column):

    shape_semi_axes            (N,3)  float64  semi-axes of the shape's first element;
                                               (r+ + r-) / 2 per axis for a poly-superquadric
    shape_blockiness           (N,2)  float64  n1, n2 of the shape's first element
    shape_equal_volume_radius  (N,)   float64  [m]

and ``/xdmf/polyvertex_<N>`` (N,) int32 = 0..N-1, the Polyvertex connectivity that XDMF
readers need, written once per distinct particle count.

/shapes/<name> holds attrs kind, material, density [kg/m^3], volume [m^3], mass [kg],
bounding_radius and equal_volume_radius [m] (and volume_error for a multi-superquadric),
and datasets centroid (3,), inertia (3,3) and principal_moments (3,) [kg m^2, about the
centroid, own frame], principal_quaternion (4,), the kind's own parameters (semi_axes or
semi_axes_plus / semi_axes_minus, blockiness), and for every kind one row per element:
element_params (E,8) (docs/internals.md order), element_offset (E,3) (body frame, as in
the scene) and element_orientation (E,4).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

import pardem
from pardem.io.collective import may_close_after, write_rows_collective
from pardem.io.paths import partial_path_for, xdmf_path_for
from pardem.scene import Scene, ShapeSpec
from pardem.shapes import PolySuperquadric, Superquadric
from pardem.shapes.table import ShapeTable

# name -> (dtype, trailing shape) of the per-row datasets of interface.md.
FRAME_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    "id": (np.dtype(np.int64), ()),
    "shape": (np.dtype(np.int32), ()),
    "position": (np.dtype(np.float64), (3,)),
    "orientation": (np.dtype(np.float64), (4,)),
    "velocity": (np.dtype(np.float64), (3,)),
    "angular_velocity": (np.dtype(np.float64), (3,)),
    "rank": (np.dtype(np.int32), ()),
}
GLYPH_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    "shape_semi_axes": (np.dtype(np.float64), (3,)),
    "shape_blockiness": (np.dtype(np.float64), (2,)),
    "shape_equal_volume_radius": (np.dtype(np.float64), ()),
}
POLYVERTEX_GROUP = "xdmf"


def frame_group_name(step: int) -> str:
    return f"frames/{step:09d}"


def polyvertex_dataset_name(count: int) -> str:
    return f"{POLYVERTEX_GROUP}/polyvertex_{count}"


class FrameWriter:
    """Collective writer of the output file; every rank of ``comm`` makes every call."""

    def __init__(self, path: str | Path, comm, scene: Scene, shape_table: ShapeTable, dt: float,
                 ranks: int | None = None) -> None:
        if shape_table.n_shapes != len(scene.shapes):
            raise ValueError(f"the shape table has {shape_table.n_shapes} shapes, the scene {len(scene.shapes)}")
        self.path = Path(path)
        self.partial_path = partial_path_for(path)
        self.comm = comm
        self._n_shapes = shape_table.n_shapes
        self._glyph_table = _glyph_table(shape_table)
        self._polyvertex_counts: set[int] = set()
        self._file = h5py.File(self.partial_path, "w", driver="mpio", comm=comm)
        self._closed = False
        root = self._file.attrs
        root["pardem_version"] = pardem.__version__
        root["scene"] = scene.text
        root["ranks"] = np.int64(comm.size if ranks is None else ranks)
        root["dt"] = np.float64(dt)
        self._write_shapes(scene, shape_table)
        self._file.create_group("frames")
        self._file.create_group(POLYVERTEX_GROUP)
        self._file.flush()

    # ------------------------------------------------------------------ metadata

    def _write_shapes(self, scene: Scene, table: ShapeTable) -> None:
        shapes = self._file.create_group("shapes")
        names = list(scene.shapes)
        # Fixed-length bytes: parallel HDF5 cannot write variable-length strings.
        width = max(len(name.encode()) for name in names)
        self._write_whole(shapes, "names", np.array([n.encode() for n in names], dtype=f"S{width}"))
        for spec in scene.shapes.values():
            self._write_shape(shapes.create_group(spec.name), spec, scene.materials[spec.material].density,
                              table)

    def _write_shape(self, group: h5py.Group, spec: ShapeSpec, density: float, table: ShapeTable) -> None:
        shape = spec.shape
        s = spec.index
        rows = slice(table.shape_elem_start[s], table.shape_elem_start[s + 1])
        group.attrs["kind"] = spec.kind
        group.attrs["material"] = spec.material
        group.attrs["density"] = np.float64(density)
        group.attrs["volume"] = np.float64(table.shape_volume[s])
        group.attrs["mass"] = np.float64(density * table.shape_volume[s])
        group.attrs["bounding_radius"] = np.float64(table.shape_bound_radius[s])
        group.attrs["equal_volume_radius"] = np.float64(table.shape_equal_radius[s])
        if spec.kind == "multi-superquadric":
            group.attrs["volume_error"] = np.float64(shape.volume_error)
        if isinstance(shape, Superquadric):
            self._write_whole(group, "semi_axes", np.array([shape.a, shape.b, shape.c]))
        elif isinstance(shape, PolySuperquadric):
            self._write_whole(group, "semi_axes_plus", np.array(shape.plus))
            self._write_whole(group, "semi_axes_minus", np.array(shape.minus))
        if isinstance(shape, (Superquadric, PolySuperquadric)):
            self._write_whole(group, "blockiness", np.array([shape.n1, shape.n2]))
        self._write_whole(group, "centroid", np.array(table.shape_centroid[s]))
        self._write_whole(group, "inertia", density * np.asarray(shape.inertia, dtype=np.float64))
        self._write_whole(group, "principal_moments", density * np.array(table.shape_principal_moments[s]))
        self._write_whole(group, "principal_quaternion", np.array(table.shape_principal_quat[s]))
        self._write_whole(group, "element_params", np.array(table.elem_params[rows]))
        self._write_whole(group, "element_offset", np.array([e.offset for e in shape.elements], dtype=np.float64))
        self._write_whole(group, "element_orientation", np.array(table.elem_quat[rows]))

    def _write_whole(self, group: h5py.Group, name: str, array: np.ndarray) -> None:
        """A small dataset every rank knows in full: rank 0 writes it, collectively."""
        array = np.ascontiguousarray(array)
        dataset = group.create_dataset(name, array.shape, dtype=array.dtype, fill_time="never")
        write_rows_collective(dataset, 0, array if self.comm.rank == 0 else array[:0])

    # ------------------------------------------------------------------ frames

    def write_frame(self, step: int, time: float, ids: np.ndarray, shape: np.ndarray, position: np.ndarray,
                    orientation: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray,
                    slab_bounds: np.ndarray, imbalance: float, solver_failures: int,
                    extra: Mapping[str, np.ndarray] | None = None) -> None:
        """Write this rank's own rows of frame ``step``; collective over ``comm``.

        Arrays must already have interface.md's dtypes (a conversion would hide a bug in
        the caller and cost a copy).  ``extra`` maps further dataset names to per-row
        arrays of any numeric dtype, the same names and dtypes on every rank.  Any
        problem on any rank raises the same ValueError on every rank, before any
        collective file operation, so a bad call never leaves a rank waiting.
        """
        if self._closed:
            raise ValueError(f"{self.partial_path}: write_frame after close")
        columns = {"id": ids, "shape": shape, "position": position, "orientation": orientation,
                   "velocity": velocity, "angular_velocity": angular_velocity}
        extra = dict(extra or {})
        count, problem = self._check_rows(columns, extra)
        header = (int(step), float(time), tuple(float(b) for b in np.asarray(slab_bounds, dtype=np.float64)),
                  float(imbalance), int(solver_failures),
                  tuple((name, np.asarray(a).dtype.str, np.asarray(a).shape[1:]) for name, a in sorted(extra.items())))
        # One exchange gives every rank the counts (offsets = exclusive scan) and lets all
        # ranks agree on whether to go on: the file calls below are collective.
        gathered = self.comm.allgather((count, problem, header))
        problems = [f"rank {r}: {p}" for r, (_, p, _) in enumerate(gathered) if p]
        if any(h != gathered[0][2] for _, _, h in gathered):
            problems.append("step, time, slab_bounds, imbalance, solver_failures or extra names differ between ranks")
        name = frame_group_name(header[0])
        if name in self._file:
            problems.append(f"frame {header[0]} already written")
        if problems:
            raise ValueError(f"{self.partial_path}: write_frame: " + "; ".join(problems))
        counts = [c for c, _, _ in gathered]
        start, total = sum(counts[: self.comm.rank]), sum(counts)

        group = self._file.create_group(name)
        group.attrs["step"] = np.int64(header[0])
        group.attrs["time"] = np.float64(header[1])
        group.attrs["slab_bounds"] = np.array(header[2], dtype=np.float64)
        group.attrs["imbalance"] = np.float64(header[3])
        group.attrs["solver_failures"] = np.int64(header[4])
        columns["rank"] = np.full(count, self.comm.rank, dtype=np.int32)
        glyph_rows = self._glyph_table[columns["shape"]]
        columns["shape_semi_axes"] = np.ascontiguousarray(glyph_rows[:, 0:3])
        columns["shape_blockiness"] = np.ascontiguousarray(glyph_rows[:, 3:5])
        columns["shape_equal_volume_radius"] = np.ascontiguousarray(glyph_rows[:, 5])
        columns.update(extra)
        for column, rows in columns.items():
            rows = np.asarray(rows)
            dataset = group.create_dataset(column, (total,) + rows.shape[1:], dtype=rows.dtype, fill_time="never")
            if total:  # every rank agrees on total: no rank skips a collective write alone
                write_rows_collective(dataset, start, rows)
        if total not in self._polyvertex_counts:
            self._polyvertex_counts.add(total)
            dataset = self._file.create_dataset(polyvertex_dataset_name(total), (total,), dtype=np.int32,
                                                fill_time="never")
            if total:
                write_rows_collective(dataset, start, np.arange(start, start + count, dtype=np.int32))
        # A killed run keeps every frame flushed so far (in the .partial file).
        self._file.flush()

    def _check_rows(self, columns: dict[str, Any], extra: dict[str, Any]) -> tuple[int, str]:
        """(this rank's row count, '' or what is wrong with its arguments)."""
        ids = columns["id"]
        count = np.shape(ids)[0] if np.ndim(ids) >= 1 else 0
        for name, rows in columns.items():
            dtype, trailing = FRAME_COLUMNS[name]
            if not isinstance(rows, np.ndarray) or rows.dtype != dtype:
                got = rows.dtype if isinstance(rows, np.ndarray) else type(rows).__name__
                return count, f"{name} is {got}, must be {dtype}"
            if rows.shape != (count,) + trailing:
                return count, f"{name} has shape {rows.shape}, must be {(count,) + trailing}"
        reserved = set(FRAME_COLUMNS) | set(GLYPH_COLUMNS)
        for name, rows in extra.items():
            if name in reserved or "/" in name or not name:
                return count, f"extra name '{name}' is reserved or not a plain name"
            if not isinstance(rows, np.ndarray) or rows.dtype.kind not in "iuf" or rows.ndim < 1 \
                    or rows.shape[0] != count:
                return count, f"extra '{name}' must be a numeric array with {count} rows"
        shapes = columns["shape"]
        if count and (shapes.min() < 0 or shapes.max() >= self._n_shapes):
            return count, f"shape index outside 0..{self._n_shapes - 1}"
        return count, ""

    # ------------------------------------------------------------------ closing

    def close(self) -> None:
        """Close the file, write FILE.xdmf and rename PATH.partial to PATH (collective)."""
        if self._closed:
            return
        self._closed = True
        self._file.close()
        problem = ""
        if self.comm.rank == 0:
            from pardem.io.xdmf import write_xdmf

            try:
                write_xdmf(self.partial_path, xdmf_path_for(self.path), data_file_name=self.path.name)
                os.replace(self.partial_path, self.path)
            except Exception as exc:  # any failure here must reach every rank, not hang them
                problem = f"{self.partial_path}: cannot finish the output file: {exc}"
        # Rank 0 alone touched the files; the others learn the outcome instead of waiting.
        problem = self.comm.bcast(problem, root=0)
        if problem:
            raise OSError(problem)

    def abandon(self) -> None:
        """Close the file without completing it: PATH.partial stays, named as incomplete."""
        if not self._closed:
            self._closed = True
            self._file.close()

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        if exc_type is None:
            self.close()
        elif may_close_after(exc, self.comm):  # else left open (still .partial)
            self.abandon()


def _glyph_table(table: ShapeTable) -> np.ndarray:
    """(S, 6) per shape: mean semi-axes (3), n1, n2 of its first element, equal-volume radius."""
    first = table.elem_params[table.shape_elem_start[:-1]]
    semi_axes = 0.5 * (first[:, 0:6:2] + first[:, 1:6:2])
    return np.column_stack([semi_axes, first[:, 6:8], table.shape_equal_radius]).astype(np.float64)
