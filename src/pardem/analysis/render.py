"""Pictures of beds and single shapes with OVITO's software Tachyon renderer (no GPU, no display).

Every shape becomes one OVITO particle type whose user-defined shape is the shape's
surface mesh (pardem.analysis.tessellate), moved so that the centroid is the origin:
OVITO places a type's mesh origin at the particle's Position (our centre of mass) and
rotates it by the particle's Orientation, which OVITO stores as (x, y, z, w).  OVITO
scales a type's mesh by the type's radius, which is also what its zoom_all frames:
the mesh is stored divided by the shape's bounding radius, and that is the radius.
Tachyon's ray offsets are absolute, which leaves holes in millimetre-sized triangles:
the scene is drawn in units of the largest bounding radius (a picture has no scale).

OVITO starts through Vulkan; on a machine without a GPU it needs a software Vulkan
driver (Debian's mesa-vulkan-drivers, installed by scripts/setup).  When the module or
the driver is missing, rendering raises RendererUnavailable.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pardem.analysis.tessellate import DEFAULT_RINGS, shape_mesh

# Distinct, print-friendly colours per shape index (cycled).
PALETTE = ((0.85, 0.55, 0.25), (0.30, 0.55, 0.80), (0.45, 0.70, 0.35), (0.80, 0.35, 0.40),
           (0.60, 0.45, 0.75), (0.85, 0.75, 0.30))
BED_VIEW = (1.0, 0.6, -0.55)  # camera direction: from above one corner, like the seed's Fig. 7
BACKGROUND = (1.0, 1.0, 1.0)
CLOSER = 0.6  # camera distance after zoom_all, as a fraction of zoom_all's


class RendererUnavailable(RuntimeError):
    """The OVITO module, or the Vulkan driver it starts with, is missing here."""


def _require_ovito() -> None:
    try:
        import ovito  # noqa: F401
    except ImportError as exc:
        raise RendererUnavailable(f"the OVITO Python module is not installed ({exc})") from None


def render_bodies(shapes, shape_index: np.ndarray, position: np.ndarray, orientation: np.ndarray,
                  path: str | Path, size: tuple[int, int] = (1200, 900),
                  camera_direction=BED_VIEW, rings: int = DEFAULT_RINGS) -> Path:
    """Render bodies (shapes[shape_index[k]] at centre of mass position[k], orientation[k]
    (w, x, y, z)) to the PNG ``path`` of ``size`` (width, height) pixels; returns the path."""
    _require_ovito()
    from ovito.data import DataCollection, ParticleType, TriangleMesh
    from ovito.pipeline import Pipeline, StaticSource
    from ovito.vis import ParticlesVis, TachyonRenderer, Viewport

    shape_index = np.asarray(shape_index, dtype=np.int64)
    if len(shape_index) == 0:
        raise ValueError("there are no bodies to render")
    used = np.unique(shape_index)
    unit = max(float(shapes[index].bounding_radius) for index in used)
    data = DataCollection()
    particles = data.create_particles(count=len(shape_index))
    particles.create_property("Position", data=np.asarray(position, dtype=np.float64) / unit)
    orientation = np.asarray(orientation, dtype=np.float64)
    particles.create_property("Orientation", data=orientation[:, [1, 2, 3, 0]])
    types = particles.create_property("Particle Type", data=(shape_index + 1).astype(np.int32))
    for index in used:
        shape = shapes[index]
        mesh = shape_mesh(shape, rings).translated(-np.asarray(shape.centroid))
        radius = float(shape.bounding_radius) / unit
        triangles = TriangleMesh()
        triangles.set_vertices(mesh.vertices / (radius * unit))
        triangles.set_faces(mesh.faces)
        particle_type = ParticleType(id=int(index) + 1, name=f"shape {index}", color=PALETTE[index % len(PALETTE)],
                                     radius=radius, shape=ParticlesVis.Shape.Mesh)
        particle_type.mesh = triangles
        types.types.append(particle_type)
    pipeline = Pipeline(source=StaticSource(data=data))
    pipeline.add_to_scene()
    try:
        viewport = Viewport(type=Viewport.Type.Perspective, camera_dir=tuple(camera_direction))
        viewport.zoom_all(size=size)
        # zoom_all frames the bounding sphere of the scene with a wide border: come closer.
        scaled = np.asarray(position, dtype=np.float64) / unit
        centre = 0.5 * (scaled.min(axis=0) + scaled.max(axis=0))
        viewport.camera_pos = tuple(centre + CLOSER * (np.asarray(viewport.camera_pos) - centre))
        path = Path(path)
        try:
            viewport.render_image(size=size, filename=str(path), background=BACKGROUND, renderer=TachyonRenderer())
        except Exception as exc:  # OVITO reports a missing driver as a plain error
            if "vulkan" in str(exc).lower():
                raise RendererUnavailable(f"OVITO could not start its renderer: {exc}") from None
            raise
    finally:
        pipeline.remove_from_scene()
    return path


def render_shape(shape, path: str | Path, size: tuple[int, int] = (800, 800),
                 camera_direction=(1.0, 0.8, -0.6), rings: int = 48) -> Path:
    """One shape at the origin in its own orientation (pictures like the seed's Figs. 1-3 and 5)."""
    return render_bodies([shape], np.zeros(1, dtype=np.int64), np.zeros((1, 3)),
                         np.array([[1.0, 0.0, 0.0, 0.0]]), path, size, camera_direction, rings)
