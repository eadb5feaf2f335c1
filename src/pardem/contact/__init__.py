"""Contact detection: broad phase (broad.py, obb.py), narrow phase (narrow.py: midway-point
Newton of seed Eqs. 12-13), walls (walls.py) and the Python API (api.py)."""
from pardem.contact.api import Contact, ElementPairBatch, contacts

__all__ = ["Contact", "ElementPairBatch", "contacts"]
