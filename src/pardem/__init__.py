"""pardem: MPI-parallel DEM for superquadric, poly-superquadric and multi-superquadric grains.

Implements the particle models of Wang, Marmysh & Ji (2020), "Construction of irregular
particles with superquadric equation in DEM".
"""
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric

__version__ = "0.1.0"
__all__ = ["Superquadric", "PolySuperquadric", "MultiSuperquadric", "Element", "contacts",
           "Contact"]


def __getattr__(name: str):
    # The contact kernels load lazily so that `pardem check` stays quick to start.
    if name in ("contacts", "Contact"):
        from pardem.contact import api

        return getattr(api, name)
    raise AttributeError(f"module 'pardem' has no attribute {name!r}")
