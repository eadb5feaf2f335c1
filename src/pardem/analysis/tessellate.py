"""Triangle meshes of particle surfaces, in the shape's own frame.

A superquadric or poly-superquadric element (seed Eqs. 1 and 3-11) is tessellated by
the signed-exponent parametrisation

    x = a  sgn(cos eta) |cos eta|^(2/n1) sgn(cos omega) |cos omega|^(2/n2)
    y = b  sgn(cos eta) |cos eta|^(2/n1) sgn(sin omega) |sin omega|^(2/n2)
    z = c  sgn(sin eta) |sin eta|^(2/n1),     eta in [-pi/2, pi/2], omega in [-pi, pi),

which satisfies F = 0 of Eq. 1 exactly; a poly-superquadric takes the semi-axis of the
octant the point falls in (r_x+ for x >= 0, r_x- otherwise, ...), so its vertices lie on
its surface as well.  The grid has ``rings`` latitude rings between the two poles and
``2 rings`` points around each; faces are wound counter-clockwise seen from outside.
A multi-superquadric's mesh is the union of its element meshes, each placed by the
element's offset and orientation (the overlapping inner parts are hidden in a picture).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_RINGS = 24


@dataclass(frozen=True)
class SurfaceMesh:
    """vertices (V, 3) float64 and faces (F, 3) int64 (vertex indices, outward winding)."""

    vertices: np.ndarray
    faces: np.ndarray

    def translated(self, shift) -> SurfaceMesh:
        return SurfaceMesh(self.vertices + np.asarray(shift, dtype=np.float64), self.faces)

    def enclosed_volume(self) -> float:
        """Volume enclosed by the mesh (divergence theorem; each closed part counts)."""
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _signed_power(value: np.ndarray, exponent: float) -> np.ndarray:
    return np.sign(value) * np.abs(value) ** exponent


def element_mesh(params, rings: int = DEFAULT_RINGS) -> SurfaceMesh:
    """Mesh of one element from its parameter row (r_x+, r_x-, r_y+, r_y-, r_z+, r_z-, n1, n2)."""
    if rings < 2:
        raise ValueError(f"a mesh needs at least 2 rings, got {rings}")
    params = np.asarray(params, dtype=np.float64)
    n1, n2 = params[6], params[7]
    around = 2 * rings
    eta = np.linspace(-0.5 * np.pi, 0.5 * np.pi, rings + 2)[1:-1]  # poles added separately
    omega = np.linspace(-np.pi, np.pi, around, endpoint=False)
    eta, omega = np.meshgrid(eta, omega, indexing="ij")
    cos_eta = _signed_power(np.cos(eta), 2.0 / n1)
    unit = np.stack([cos_eta * _signed_power(np.cos(omega), 2.0 / n2),
                     cos_eta * _signed_power(np.sin(omega), 2.0 / n2),
                     _signed_power(np.sin(eta), 2.0 / n1)], axis=-1).reshape(-1, 3)
    unit = np.vstack([unit, [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]])
    plus, minus = params[[0, 2, 4]], params[[1, 3, 5]]
    vertices = unit * np.where(unit >= 0.0, plus, minus)

    def vertex(ring, step):
        return ring * around + step % around

    south, north = rings * around, rings * around + 1
    steps = np.arange(around)
    faces = [np.column_stack([np.full(around, south), vertex(0, steps + 1), vertex(0, steps)]),
             np.column_stack([np.full(around, north), vertex(rings - 1, steps), vertex(rings - 1, steps + 1)])]
    for ring in range(rings - 1):
        lower, lower_next = vertex(ring, steps), vertex(ring, steps + 1)
        upper, upper_next = vertex(ring + 1, steps), vertex(ring + 1, steps + 1)
        faces.append(np.column_stack([lower, lower_next, upper_next]))
        faces.append(np.column_stack([lower, upper_next, upper]))
    return SurfaceMesh(vertices, np.vstack(faces).astype(np.int64))


def shape_mesh(shape, rings: int = DEFAULT_RINGS) -> SurfaceMesh:
    """Mesh of a Superquadric, PolySuperquadric or MultiSuperquadric in its own frame."""
    vertices, faces, count = [], [], 0
    for element in shape.elements:
        mesh = element_mesh(element.shape.params(), rings)
        vertices.append(np.asarray(element.offset) + mesh.vertices @ element.rotation.T)
        faces.append(mesh.faces + count)
        count += len(mesh.vertices)
    return SurfaceMesh(np.vstack(vertices), np.vstack(faces))
