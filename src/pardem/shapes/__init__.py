"""Particle shapes: superquadric, poly-superquadric and multi-superquadric (seed Eqs. 1-11).

The Numba shape-function kernels live in `pardem.shapes.kernels` and are imported on
their own; this package's import does not need them.
"""
from pardem.shapes.multi import Element, MultiSuperquadric
from pardem.shapes.superquadric import MAX_BLOCKINESS, MIN_BLOCKINESS, PolySuperquadric, Superquadric
from pardem.shapes.table import ShapeTable

__all__ = [
    "MAX_BLOCKINESS",
    "MIN_BLOCKINESS",
    "Element",
    "MultiSuperquadric",
    "PolySuperquadric",
    "ShapeTable",
    "Superquadric",
]
