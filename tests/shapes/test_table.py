"""ShapeTable layout (docs/internals.md) against the shapes it flattens."""
import math

import numpy as np
import pytest

from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, ShapeTable, Superquadric
from pardem.shapes.quaternion import quaternion_to_matrix

SPHERE = Superquadric(0.002, 0.002, 0.002, 2, 2)
POLY = PolySuperquadric(plus=(0.003, 0.0025, 0.0025), minus=(0.002, 0.0025, 0.0018), n1=3, n2=3)
ELLIPSOID = Superquadric(0.003, 0.0015, 0.001, 4, 2)
PEANUT = MultiSuperquadric(
    [
        Element(SPHERE, offset=(-0.0015, 0, 0)),
        Element(ELLIPSOID, offset=(0.002, 0.0005, 0), orientation=(math.cos(0.3), 0, 0, math.sin(0.3))),
        Element(POLY, offset=(0, 0, 0.003)),
    ]
)
SHAPES = [SPHERE, PEANUT, POLY]


@pytest.fixture(scope="module")
def table():
    return ShapeTable.from_shapes(SHAPES)


def test_dtypes_shapes_and_layout(table):
    assert table.n_shapes == 3 and table.n_elements == 5
    np.testing.assert_array_equal(table.shape_elem_start, [0, 1, 4, 5])
    assert table.shape_elem_start.dtype == np.int64
    expected = {"elem_params": (5, 8), "elem_offset": (5, 3), "elem_quat": (5, 4), "elem_equal_radius": (5,),
                "elem_bound_radius": (5,), "shape_volume": (3,),
                "shape_centroid": (3, 3), "shape_principal_moments": (3, 3), "shape_principal_quat": (3, 4),
                "shape_bound_radius": (3,), "shape_equal_radius": (3,)}
    for name, shape in expected.items():
        array = getattr(table, name)
        assert array.shape == shape and array.dtype == np.float64, name
        assert array.flags.c_contiguous and not array.flags.writeable, name


def test_element_rows_match_the_shapes(table):
    rows = [(SPHERE, e) for e in SPHERE.elements] + [(PEANUT, e) for e in PEANUT.elements] + [(POLY, e) for e in POLY.elements]
    for row, (shape, element) in enumerate(rows):
        np.testing.assert_array_equal(table.elem_params[row], element.shape.params())
        np.testing.assert_allclose(table.elem_offset[row], np.asarray(element.offset) - shape.centroid, atol=1e-18)
        np.testing.assert_allclose(table.elem_quat[row], element.orientation)
        # The element's own volume-equivalent radius, not the body's.
        radius = (3 * element.shape.volume / (4 * math.pi)) ** (1 / 3)
        assert table.elem_equal_radius[row] == pytest.approx(radius, rel=1e-14)
        lo, hi = element.shape.box_lo, element.shape.box_hi
        # Bounding radius about the element origin reaches the farthest box-axis tip at least.
        assert np.max(np.abs(np.concatenate([lo, hi]))) <= table.elem_bound_radius[row] <= np.linalg.norm(np.maximum(-lo, hi))
    assert table.elem_equal_radius[0] == pytest.approx(0.002, rel=1e-14)


def test_shape_rows_match_the_shapes(table):
    for s, shape in enumerate(SHAPES):
        assert table.shape_volume[s] == shape.volume
        np.testing.assert_array_equal(table.shape_centroid[s], shape.centroid)
        np.testing.assert_array_equal(table.shape_principal_moments[s], shape.principal_moments)
        assert table.shape_bound_radius[s] == shape.bounding_radius
        assert table.shape_equal_radius[s] == pytest.approx((3 * shape.volume / (4 * math.pi)) ** (1 / 3), rel=1e-14)
        # The principal quaternion diagonalises the inertia.
        axes = quaternion_to_matrix(table.shape_principal_quat[s])
        np.testing.assert_allclose(axes.T @ shape.inertia @ axes, np.diag(table.shape_principal_moments[s]),
                                   atol=1e-9 * np.trace(shape.inertia))


def test_element_placement_reproduces_body_points(table):
    """A body point built from the table rows equals Element placement minus the centroid."""
    own_point = np.array([0.0005, -0.0002, 0.0003])
    for row, element in zip(range(1, 4), PEANUT.elements):
        from_table = table.elem_offset[row] + quaternion_to_matrix(table.elem_quat[row]) @ own_point
        from_element = np.asarray(element.offset) + element.rotation @ own_point - PEANUT.centroid
        np.testing.assert_allclose(from_table, from_element, atol=1e-18)


def test_empty_list_raises():
    with pytest.raises(ValueError, match="at least one shape"):
        ShapeTable.from_shapes([])
