"""pardem: MPI-parallel DEM for superquadric, poly-superquadric and multi-superquadric grains.

Implements the particle models of Wang, Marmysh & Ji (2020), "Construction of irregular
particles with superquadric equation in DEM".
"""
__version__ = "0.1.0"
