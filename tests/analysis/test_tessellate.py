"""Surface meshes: vertices on the surface, outward winding, enclosed volume converging."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.analysis.tessellate import element_mesh, shape_mesh
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric
from pardem.shapes.superquadric import shape_function_values

SHAPES = [
    Superquadric(1.0, 1.0, 1.0, 2.0, 2.0),
    Superquadric(1.0, 0.7, 0.5, 8.0, 4.0),
    Superquadric(0.5, 0.5, 1.0, 10.0, 10.0),
    PolySuperquadric(plus=(3.0, 2.5, 2.5), minus=(2.0, 2.5, 1.8), n1=3.0, n2=3.0),
]


@pytest.mark.parametrize("shape", SHAPES)
def test_vertices_lie_on_the_surface(shape):
    mesh = shape_mesh(shape, rings=20)
    assert np.abs(shape_function_values(shape.params(), mesh.vertices)).max() < 1e-12


@pytest.mark.parametrize("shape", SHAPES)
def test_enclosed_volume_converges_to_the_closed_form_from_below(shape):
    errors = [1.0 - shape_mesh(shape, rings).enclosed_volume() / shape.volume for rings in (16, 32, 64)]
    # Inscribed faces of a convex body: below the volume (positive winding), second order.
    assert all(0.0 < e for e in errors)
    assert errors[2] < 2e-3
    assert errors[1] / errors[2] > 3.0


def test_mesh_is_closed_every_edge_shared_by_two_faces_in_opposite_directions():
    faces = element_mesh(SHAPES[1].params(), rings=12).faces
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    directed = {tuple(e) for e in edges}
    assert len(directed) == len(edges)  # no directed edge twice
    assert all((b, a) in directed for a, b in directed)


def test_multi_superquadric_mesh_is_the_union_of_placed_element_meshes():
    sphere = Superquadric(1.0, 1.0, 1.0, 2.0, 2.0)
    block = Superquadric(0.5, 0.5, 1.5, 6.0, 6.0)
    rotate_x = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # 90 degrees about x
    shape = MultiSuperquadric([Element(sphere, offset=(-3.0, 0.0, 0.0)),
                               Element(block, offset=(3.0, 0.0, 0.0), orientation=rotate_x)])
    mesh = shape_mesh(shape, rings=16)
    assert len(mesh.vertices) == 2 * len(element_mesh(sphere.params(), 16).vertices)
    assert np.all(np.abs(shape_function_values(sphere.params(), mesh.vertices[mesh.vertices[:, 0] < 0]
                                               - (-3.0, 0.0, 0.0))) < 1e-12)
    block_part = mesh.vertices[mesh.vertices[:, 0] > 0]
    # The block's long own z axis now lies along -y of the body frame.
    assert np.ptp(block_part[:, 1]) == pytest.approx(3.0)
    assert 0.99 < np.ptp(block_part[:, 2]) <= 1.0 and 0.99 < np.ptp(block_part[:, 0]) <= 1.0
    separate = sum(shape_mesh(s, 16).enclosed_volume() for s in (sphere, block))
    assert mesh.enclosed_volume() == pytest.approx(separate)
