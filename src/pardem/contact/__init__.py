"""Contact detection: broad phase (broad.py, obb.py), narrow phase (narrow.py: midway-point
Newton of seed Eqs. 12-13), walls (walls.py), defaults (defaults.py) and the Python API
(api.py)."""

__all__ = ["Contact", "ElementPairBatch", "contacts"]


def __getattr__(name: str):
    # Loaded on first use so that reading the plain defaults imports no Numba kernels.
    if name in __all__:
        from pardem.contact import api

        return getattr(api, name)
    raise AttributeError(f"module 'pardem.contact' has no attribute {name!r}")
