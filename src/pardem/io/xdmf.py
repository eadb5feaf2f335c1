"""The XDMF 3 sidecar ``FILE.xdmf`` that lets ParaView (and meshio) open the frames of FILE.h5.

One Temporal collection of Polyvertex grids, one per frame: Geometry is the frame's
``position``; every other per-row dataset of the frame (id, shape, orientation, velocity,
angular_velocity, rank, the glyph parameters shape_semi_axes, shape_blockiness,
shape_equal_volume_radius, and any extra column) is a node Attribute of the same name.
The heavy data stays in FILE.h5; the sidecar only points at it, relative to its own
folder, so the two move together.  Written serially (rank 0) from the file's metadata.
"""
from __future__ import annotations

import os
from pathlib import Path
from xml.etree import ElementTree

import h5py
import numpy as np

from pardem.io.frames import polyvertex_dataset_name

# numpy dtype kind -> XDMF DataType (the precision is the item size).
_XDMF_TYPES = {"f": "Float", "i": "Int", "u": "UInt"}
_GEOMETRY = "position"


def write_xdmf(h5_path: str | Path, xdmf_path: str | Path, data_file_name: str | None = None) -> None:
    """Describe every frame of ``h5_path`` in ``xdmf_path`` (replaced atomically).

    ``data_file_name`` is the name the sidecar gives the data file, relative to the
    sidecar's folder (default: ``h5_path``'s own name); the frame writer passes the final
    name while the data file is still ``FILE.h5.partial``.
    """
    h5_path, xdmf_path = Path(h5_path), Path(xdmf_path)
    data_file_name = data_file_name or h5_path.name
    root = ElementTree.Element("Xdmf", Version="3.0")
    domain = ElementTree.SubElement(root, "Domain")
    collection = ElementTree.SubElement(domain, "Grid", Name="frames", GridType="Collection",
                                        CollectionType="Temporal")
    with h5py.File(h5_path, "r") as file:
        for step_name in sorted(file["frames"]):
            _add_frame(collection, file, file["frames"][step_name], data_file_name)
    ElementTree.indent(root)
    temporary = xdmf_path.with_name(xdmf_path.name + ".tmp")
    with open(temporary, "wb") as out:
        out.write(b'<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n')
        ElementTree.ElementTree(root).write(out, encoding="utf-8", xml_declaration=False)
        out.write(b"\n")
    os.replace(temporary, xdmf_path)


def _add_frame(collection: ElementTree.Element, file: h5py.File, frame: h5py.Group, data_file: str) -> None:
    count = frame[_GEOMETRY].shape[0]
    grid = ElementTree.SubElement(collection, "Grid", Name=f"step {int(frame.attrs['step'])}",
                                  GridType="Uniform")
    ElementTree.SubElement(grid, "Time", Value=repr(float(frame.attrs["time"])))
    topology = ElementTree.SubElement(grid, "Topology", TopologyType="Polyvertex",
                                      NumberOfElements=str(count), NodesPerElement="1")
    _data_item(topology, file[polyvertex_dataset_name(count)], data_file)
    geometry = ElementTree.SubElement(grid, "Geometry", GeometryType="XYZ")
    _data_item(geometry, frame[_GEOMETRY], data_file)
    for name, dataset in frame.items():
        if name == _GEOMETRY or not isinstance(dataset, h5py.Dataset):
            continue
        components = int(np.prod(dataset.shape[1:], dtype=np.int64))
        kind = "Scalar" if components == 1 else "Vector" if components == 3 else "Matrix"
        attribute = ElementTree.SubElement(grid, "Attribute", Name=name, AttributeType=kind, Center="Node")
        _data_item(attribute, dataset, data_file)


def _data_item(parent: ElementTree.Element, dataset: h5py.Dataset, data_file: str) -> None:
    dtype = dataset.dtype
    if dtype.kind not in _XDMF_TYPES:
        raise ValueError(f"{dataset.name}: dtype {dtype} has no XDMF number type")
    item = ElementTree.SubElement(parent, "DataItem", Dimensions=" ".join(str(d) for d in dataset.shape),
                                  DataType=_XDMF_TYPES[dtype.kind], Precision=str(dtype.itemsize), Format="HDF")
    item.text = f"{data_file}:{dataset.name}"
