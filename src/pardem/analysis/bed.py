"""Analysis of one frame of a bed in a box container (``pardem analyze``); without a
container only the coordination and the kinetic energy, which need no box.

Definitions (stated again in the command's output):

* d_eq: the mean equal-volume diameter of the bodies.
* Bed height h (global fraction): pardem.analysis.packing.bed_height, the highest body
  top above the floor, a body's top being its centre of mass plus its equal-volume
  radius; the global fraction is total body volume / (floor area x h), the number
  ``pardem run`` prints at its end.
* Free surface z_s: the floor is divided into square-ish columns of side >= 2 d_eq; a
  column's top is its highest body top (the floor when it holds no body centre); z_s is
  the median of the column tops, so a few loose grains do not lift it.
* Bulk region: the box [x_lo + m, x_hi - m] x [y_lo + m, y_hi - m] x [z_floor + m,
  z_s - m], m = margin x d_eq (margin 2 by default), away from the walls, the floor
  and the free surface.  Its packing fraction is the body volume inside it
  (pardem.analysis.volume: whole bodies exactly, cut bodies integrated) over its volume,
  with the integration's error bound.
* Coordination: particle-particle contacts of the frame, recomputed with the
  simulation's own kernels (broad phase with zero skin, then the narrow phase, cold,
  with the scene's Newton settings); two bodies touch when any element pair overlaps.
  Mean coordination = 2 contacts / bodies (rattlers included); the bulk value averages
  over the bodies whose centre lies in the bulk region.  Wall contacts are not counted.
* Rest criterion: the kinetic energy per body, translational + rotational
  (1/2 m v^2 + 1/2 w . R I R^T w), also given relative to m g d_eq of the mean body.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pardem.analysis.packing import bed_height, global_packing_fraction
from pardem.analysis.volume import DEFAULT_RESOLUTION, Box, RegionVolume, volume_in_region
from pardem.contact.broad import expand_element_pairs, find_body_pairs
from pardem.contact.narrow import DEFAULT_DISTANCE_MIN_BLOCKINESS, DEFAULT_MORPH_STEPS, narrow_phase_sweep
from pardem.errors import InputError
from pardem.io.reader import OutputFile, open_output
from pardem.scene import parse_scene
from pardem.shapes import ShapeTable
from pardem.shapes.quaternion import normalise_quaternion, quaternion_to_matrix

DEFAULT_MARGIN_DIAMETERS = 2.0
SURFACE_COLUMN_DIAMETERS = 2.0  # least column side of the free-surface grid, in d_eq


@dataclass(frozen=True)
class Bed:
    """One frame of a bed: bodies (rows), their shapes, and the container box (None: the
    scene has none)."""

    shapes: tuple  # shape objects by shape index
    mass: np.ndarray  # (S,) kg
    inertia: np.ndarray  # (S, 3, 3) kg m^2, own frame, about the centroid
    shape_index: np.ndarray  # (N,) int
    position: np.ndarray  # (N, 3) centre of mass
    orientation: np.ndarray  # (N, 4) (w, x, y, z), own frame -> world
    velocity: np.ndarray  # (N, 3)
    angular_velocity: np.ndarray  # (N, 3) world frame
    container: Box
    gravity: float  # |g| [m/s^2]
    newton_tolerance: float
    newton_max_iterations: int

    @property
    def count(self) -> int:
        return len(self.shape_index)

    def body_volume(self) -> np.ndarray:
        return np.array([self.shapes[s].volume for s in self.shape_index], dtype=np.float64)

    def equal_radius(self) -> np.ndarray:
        return np.array([self.shapes[s].equal_volume_radius for s in self.shape_index], dtype=np.float64)

    @property
    def floor_area(self) -> float:
        extent = self.container.hi - self.container.lo
        return float(extent[0] * extent[1])


def bed_from_output(output: OutputFile, step: int) -> Bed:
    """The frame ``step`` of an open output file, with the shapes and box of its scene."""
    scene = parse_scene(output.attrs["scene"], file=f"{output.file_name}:/@scene")
    if list(scene.shapes) != output.shape_names:
        raise InputError(output.file_name, "/shapes/names",
                         f"{output.shape_names} differ from the stored scene's shapes {list(scene.shapes)}")
    rows = output.frame(step)
    properties = [output.shapes[name] for name in output.shape_names]
    for name, shape in zip(output.shape_names, properties):
        if "mass" not in shape or "inertia" not in shape:
            raise InputError(output.file_name, f"/shapes/{name}", "needs mass and inertia")
    return Bed(
        shapes=tuple(spec.shape for spec in scene.shapes.values()),
        mass=np.array([float(p["mass"]) for p in properties]),
        inertia=np.array([np.asarray(p["inertia"], dtype=np.float64) for p in properties]),
        shape_index=rows["shape"].astype(np.int64),
        position=rows["position"],
        orientation=rows["orientation"],
        velocity=rows["velocity"],
        angular_velocity=rows["angular_velocity"],
        container=Box(scene.container.lo, scene.container.hi) if scene.container else None,
        gravity=float(np.linalg.norm(scene.simulation.gravity)),
        newton_tolerance=scene.contact.newton_tolerance,
        newton_max_iterations=scene.contact.newton_max_iterations,
    )


# ----------------------------------------------------------------------------- heights


def free_surface_height(bed: Bed) -> tuple[float, tuple[int, int]]:
    """(z_s, (columns in x, columns in y)): the median column top (module docstring)."""
    floor = bed.container.lo[2]
    if bed.count == 0:
        return float(floor), (1, 1)
    diameter = 2.0 * float(np.mean(bed.equal_radius()))
    extent = (bed.container.hi - bed.container.lo)[:2]
    columns = np.maximum(1, np.floor(extent / (SURFACE_COLUMN_DIAMETERS * diameter)).astype(np.int64))
    cell = np.clip(((bed.position[:, :2] - bed.container.lo[:2]) / extent * columns).astype(np.int64),
                   0, columns - 1)
    tops = np.full(int(columns[0] * columns[1]), floor)
    np.maximum.at(tops, cell[:, 0] * columns[1] + cell[:, 1], bed.position[:, 2] + bed.equal_radius())
    return float(np.median(tops)), (int(columns[0]), int(columns[1]))


def bulk_region(bed: Bed, surface: float, margin_diameters: float = DEFAULT_MARGIN_DIAMETERS) -> Box | None:
    """The bulk box (module docstring), or None when the margins leave nothing."""
    margin = margin_diameters * 2.0 * float(np.mean(bed.equal_radius())) if bed.count else 0.0
    lo = bed.container.lo + margin
    hi = np.array([bed.container.hi[0] - margin, bed.container.hi[1] - margin, surface - margin])
    return Box(lo, hi) if np.all(hi > lo) else None


# ----------------------------------------------------------------------------- contacts


def contact_pairs(bed: Bed) -> np.ndarray:
    """(C, 2) rows of the body pairs in contact (any element pair with overlap > 0)."""
    if bed.count < 2:
        return np.empty((0, 2), dtype=np.int64)
    table = ShapeTable.from_shapes(bed.shapes)
    position = np.ascontiguousarray(bed.position, dtype=np.float64)
    quaternion = np.ascontiguousarray([normalise_quaternion(q) for q in bed.orientation])
    body_shape = np.ascontiguousarray(bed.shape_index, dtype=np.int64)
    body_pairs = find_body_pairs(position, table.shape_bound_radius[body_shape], np.arange(bed.count),
                                 bed.count, 0.0)
    elements = expand_element_pairs(body_pairs, position, quaternion, body_shape, table.shape_elem_start,
                                    table.elem_offset, table.elem_bound_radius, 0.0, prune=True)
    count = len(elements)
    if count == 0:
        return np.empty((0, 2), dtype=np.int64)
    overlap, normal, point = np.zeros(count), np.zeros((count, 3)), np.zeros((count, 3))
    status, iterations = np.zeros(count, dtype=np.int64), np.zeros(count, dtype=np.int64)
    narrow_phase_sweep(
        np.ascontiguousarray(elements[:, 0]), np.ascontiguousarray(elements[:, 2]),
        np.ascontiguousarray(elements[:, 1]), np.ascontiguousarray(elements[:, 3]),
        position, quaternion, table.elem_params, table.elem_offset, table.elem_quat, table.elem_equal_radius,
        np.zeros((count, 3)), np.zeros(count), np.zeros(count, dtype=np.int64),
        overlap, normal, point, status, iterations,
        float(bed.newton_tolerance), int(bed.newton_max_iterations), DEFAULT_MORPH_STEPS,
        float(DEFAULT_DISTANCE_MIN_BLOCKINESS),
    )
    touching = elements[overlap > 0.0][:, [0, 2]]
    return np.unique(touching, axis=0) if len(touching) else np.empty((0, 2), dtype=np.int64)


def contacts_per_body(bed: Bed, pairs: np.ndarray) -> np.ndarray:
    """(N,) number of bodies each body touches."""
    return np.bincount(pairs.ravel(), minlength=bed.count)


# ----------------------------------------------------------------------------- energy


def kinetic_energies(bed: Bed) -> tuple[np.ndarray, np.ndarray]:
    """(translational, rotational) kinetic energy of each body [J]."""
    mass = bed.mass[bed.shape_index]
    translational = 0.5 * mass * np.einsum("ij,ij->i", bed.velocity, bed.velocity)
    rotation = np.array([quaternion_to_matrix(normalise_quaternion(q)) for q in bed.orientation]).reshape(-1, 3, 3)
    # w . R I R^T w = (R^T w) . I (R^T w)
    body_omega = np.einsum("kji,kj->ki", rotation, bed.angular_velocity)
    rotational = 0.5 * np.einsum("ki,kij,kj->k", body_omega, bed.inertia[bed.shape_index], body_omega)
    return translational, rotational


def kinetic_scale(bed: Bed) -> float:
    """m g d_eq of the mean body [J]: the unit of the rest criterion (analysis.rest)."""
    return float(np.mean(bed.mass[bed.shape_index])) * bed.gravity * 2.0 * float(np.mean(bed.equal_radius()))


def relative_kinetic_history(path) -> tuple[np.ndarray, np.ndarray]:
    """(times, kinetic energy per body / m g d_eq) of every frame of an output file."""
    times, relative = [], []
    with open_output(path) as out:
        for step in out.frames:
            bed = bed_from_output(out, step)
            translational, rotational = kinetic_energies(bed)
            times.append(float(out.frame_attrs(step)["time"]))
            relative.append(float(np.mean(translational + rotational)) / kinetic_scale(bed))
    return np.array(times), np.array(relative)


# ----------------------------------------------------------------------------- summary


@dataclass(frozen=True)
class BedAnalysis:
    count: int
    equal_diameter: float  # d_eq, mean [m]
    bed_height: float  # h above the floor [m]; nan without a container, as the next two
    global_fraction: float
    surface: float  # z_s [m]
    surface_columns: tuple[int, int]
    margin: float  # m [m]
    region: Box | None
    region_volume: RegionVolume | None
    bulk_fraction: float  # nan without a region
    bulk_fraction_error: float
    contacts: int
    coordination: float  # 2 C / N
    bulk_bodies: int  # bodies centred in the region
    bulk_coordination: float  # nan without such bodies
    kinetic_translational: float  # per body [J]
    kinetic_rotational: float  # per body [J]
    kinetic_scale: float  # m g d_eq of the mean body [J]; 0 without gravity

    @property
    def kinetic_per_body(self) -> float:
        return self.kinetic_translational + self.kinetic_rotational


def analyze_bed(bed: Bed, margin_diameters: float = DEFAULT_MARGIN_DIAMETERS,
                resolution: int = DEFAULT_RESOLUTION) -> BedAnalysis:
    """Every number of ``pardem analyze`` for one frame (definitions: module docstring)."""
    if bed.count == 0:
        raise ValueError("the frame holds no bodies")
    radius = bed.equal_radius()
    diameter = 2.0 * float(np.mean(radius))
    pairs = contact_pairs(bed)
    per_body = contacts_per_body(bed, pairs)
    height = global_fraction = surface = math.nan
    columns, region, inside = (0, 0), None, None
    if bed.container is not None:
        volume = bed.body_volume()
        floor = float(bed.container.lo[2])
        height = bed_height(bed.position[:, 2], radius, floor)
        global_fraction = global_packing_fraction(volume, bed.position[:, 2], radius, floor, bed.floor_area)
        surface, columns = free_surface_height(bed)
        region = bulk_region(bed, surface, margin_diameters)
        inside = volume_in_region(bed.shapes, bed.shape_index, bed.position, bed.orientation, region,
                                  resolution=resolution) if region is not None else None
    if region is not None:
        centred = np.all((bed.position >= region.lo) & (bed.position <= region.hi), axis=1)
    else:
        centred = np.zeros(bed.count, dtype=bool)
    translational, rotational = kinetic_energies(bed)
    return BedAnalysis(
        count=bed.count,
        equal_diameter=diameter,
        bed_height=height,
        global_fraction=global_fraction,
        surface=surface,
        surface_columns=columns,
        margin=margin_diameters * diameter,
        region=region,
        region_volume=inside,
        bulk_fraction=inside.volume / region.volume if inside is not None else math.nan,
        bulk_fraction_error=inside.error / region.volume if inside is not None else math.nan,
        contacts=len(pairs),
        coordination=2.0 * len(pairs) / bed.count,
        bulk_bodies=int(np.count_nonzero(centred)),
        bulk_coordination=float(per_body[centred].mean()) if np.any(centred) else math.nan,
        kinetic_translational=float(translational.mean()),
        kinetic_rotational=float(rotational.mean()),
        kinetic_scale=kinetic_scale(bed),
    )
