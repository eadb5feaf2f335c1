"""``pardem check SCENE.toml``: validate a scene and print what a run would use.

Per shape: kind, volume, mass, centroid, mass-weighted principal moments, bounding and
equal-volume radii (and a multi-superquadric's volume error bound).  Per scene: the
particle count, the Rayleigh step, the step in use and why, and a memory estimate:

    memory = bodies x BYTES_PER_BODY + elements x CONTACTS_PER_ELEMENT x BYTES_PER_CONTACT

BYTES_PER_BODY counts the per-body arrays of a run (pardem.bodies.Bodies): id, shape and
material (int64); position, velocity, angular momentum, angular velocity, force, torque,
the predicted velocities and the position at the last build (3 x float64 each); the
quaternion (4), mass and 1 / mass (1 each), 1 / principal moments (3) and the rotation
matrix of the step (9).  BYTES_PER_CONTACT counts one candidate element pair: its row of
the pair list (4 x int64) and of the contact history (pardem.contact.history: a 2 x int64
key, N_FLOAT float64 and N_INT int64 columns).  tests/cli/test_check.py checks both
against a simulation's arrays.  CONTACTS_PER_ELEMENT is half the ~12 neighbours of an
element in a dense packing (each pair is stored once).  Ghost copies add to this on each
rank in proportion to the slab surface.
"""
from __future__ import annotations

import argparse
import math

from pardem.cli.console import Console
from pardem.contact.history import N_FLOAT, N_INT
from pardem.errors import InputError
from pardem.io.paths import refuse_unwritable_output
from pardem.scene import Scene, ShapeSpec, load_scene

BYTES_PER_BODY = 3 * 8 + 9 * 3 * 8 + 4 * 8 + 2 * 8 + 3 * 8 + 9 * 8  # 384
BYTES_PER_CONTACT = 4 * 8 + 2 * 8 + (N_FLOAT + N_INT) * 8  # 168
CONTACTS_PER_ELEMENT = 6
# One frame row of the output file (interface.md): id, shape, position, orientation,
# velocity, angular velocity, rank.
BYTES_PER_FRAME_ROW = 8 + 4 + 3 * 8 + 4 * 8 + 3 * 8 + 3 * 8 + 4  # 120


def check_command(args: argparse.Namespace, console: Console) -> int:
    from pardem.dynamics.timestep import choose_time_step

    scene = load_scene(args.scene)
    choice = choose_time_step(scene)
    console.info(f"scene {scene.file}")
    for spec in scene.shapes.values():
        _print_shape(spec, scene, console)
    explicit = len(scene.particles)
    console.info(f"particles          {scene.particle_count} ({explicit} explicit, "
                 f"{scene.particle_count - explicit} inserted)")
    _check_initial_overlaps(scene)
    if scene.particle_count == 0:  # a library of shapes checks, but does not run
        console.warn(f"{scene.file}: particles: warning: none given, so `pardem run` refuses "
                     f"this scene (give [[particles]] or [[insert]])")
    if math.isfinite(choice.rayleigh_dt):
        console.info(f"Rayleigh step      {choice.rayleigh_dt:.4g} s")
    console.info(f"time step          {choice.dt:.4g} s ({choice.reason})")
    if math.isfinite(choice.contact_time):
        console.info(f"contact time       {choice.contact_time:.4g} s at {choice.impact_speed:.3g} m/s impact")
    steps = scene.simulation.step_count(choice.dt)
    console.info(f"steps              {steps}")
    _check_ranks(scene, console)
    for warning in (choice.warning, choice.impact_warning):
        if warning:
            console.warn(warning)
    memory, contacts = memory_estimate(scene)
    console.info(f"memory estimate    {_bytes(memory)} ({scene.particle_count} bodies x {BYTES_PER_BODY} B "
                 f"+ {contacts} contacts x {BYTES_PER_CONTACT} B)")
    out = args.out or scene.simulation.output
    refuse_unwritable_output(out)
    frames = scene.simulation.frame_count(steps, choice.dt)
    console.info(f"output estimate    {_bytes(frames * scene.particle_count * BYTES_PER_FRAME_ROW)} "
                 f"({frames} frames to {out})")
    if args.compile:
        compile_kernels(scene, console)
    console.info("ok")
    return 0


def compile_kernels(scene: Scene, console: Console) -> None:
    """Build the scene on one rank and take one step, so every Numba kernel the run
    needs is compiled into the on-disk cache (run it once before `mpirun`, so the ranks
    do not all compile at the same time)."""
    import time

    from pardem.simulation import Simulation

    started = time.perf_counter()
    Simulation(scene, notify=console.info).step(1)
    console.info(f"kernels compiled and cached in {time.perf_counter() - started:.1f} s")


def _check_initial_overlaps(scene: Scene) -> None:
    """Refuse explicit particles that overlap each other beyond the blow-up limit, as
    a run's set-up does (walls: the scene's own check)."""
    if len(scene.particles) < 2:  # nothing to test: leave the contact kernels unimported
        return
    from pardem.contact.initial import deepest_initial_overlap, initial_overlap_error
    from pardem.forces.normal import MAX_OVERLAP_FRACTION

    ratio, first, second = deepest_initial_overlap(scene, MAX_OVERLAP_FRACTION)
    if second >= 0:
        raise initial_overlap_error(scene, second, f"particle {first}", ratio, MAX_OVERLAP_FRACTION)


def _check_ranks(scene: Scene, console: Console) -> None:
    """Print how many ranks the scene takes; under mpirun, refuse it as a run would
    (Domain) when the slabs of this rank count are narrower than the halo."""
    from pardem.parallel.abort import world_size
    from pardem.parallel.slabs import SlabDecomposition, halo_width, scene_extent

    axis = "xyz".index(scene.simulation.decomposition_axis)
    lo, hi = scene_extent(scene, axis)
    halo = halo_width(max(s.shape.bounding_radius for s in scene.shapes.values()), scene.contact.skin)
    slabs = SlabDecomposition.equal(axis, lo, hi, world_size())
    console.info(f"ranks              at most {slabs.max_ranks(halo)} (slabs along "
                 f"{scene.simulation.decomposition_axis} at least {halo:.4g} m wide)")
    try:
        slabs.check_width(halo)
    except ValueError as exc:
        raise InputError(scene.file, "simulation.decomposition_axis", str(exc)) from None


def memory_estimate(scene: Scene) -> tuple[int, int]:
    """(bytes of body state and contact history, expected element contacts)."""
    elements = sum(n * len(scene.shapes[name].shape.elements)
                   for name, n in scene.bodies_per_shape().items())
    contacts = CONTACTS_PER_ELEMENT * elements
    return scene.particle_count * BYTES_PER_BODY + contacts * BYTES_PER_CONTACT, contacts


def _print_shape(spec: ShapeSpec, scene: Scene, console: Console) -> None:
    shape = spec.shape
    density = scene.materials[spec.material].density
    console.info(f"shape '{spec.name}' ({spec.kind}, material '{spec.material}', "
                 f"{len(shape.elements)} element{'s' if len(shape.elements) > 1 else ''})")
    console.info(f"  volume             {shape.volume:.6g} m^3")
    if spec.kind == "multi-superquadric":
        console.info(f"  volume error       {shape.volume_error:.3g} m^3 (bound)")
    console.info(f"  mass               {density * shape.volume:.6g} kg")
    console.info(f"  centroid           {_vector(shape.centroid)} m (own frame)")
    console.info(f"  principal moments  {_vector(density * shape.principal_moments)} kg m^2")
    console.info(f"  bounding radius    {shape.bounding_radius:.6g} m")
    console.info(f"  equal-vol. radius  {shape.equal_volume_radius:.6g} m")
    for i, element in enumerate(shape.elements):
        params = ", ".join(f"{v:.4g}" for v in element.shape.params())
        console.detail(f"  element {i}: params [{params}] offset {_vector(element.offset)} "
                       f"orientation {_vector(element.orientation)}")


def _vector(values) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in values) + "]"


def _bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError("unreachable")
