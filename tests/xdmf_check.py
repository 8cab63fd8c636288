"""Checks XDMF sidecars against their HDF5 files (used by the GoogleTests).

usage: /usr/bin/python3 xdmf_check.py FILE.xdmf [FILE.xdmf ...]

For every <DataItem Format="HDF"> it checks that the referenced file name is
relative, that the file and dataset exist, and that the dataset's shape and
element type are the ones the XDMF states; for every grid, that attributes
have the topology's shape (node-centred) and geometries match the topology.
Prints one line per file ("ok <file>: <n> datasets, <g> grids") and exits 1
with the first problem otherwise.
"""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

KINDS = {"Float": "f", "Int": "i", "UInt": "u", "UChar": "u", "Char": "i"}


def dims_of(item):
    return tuple(int(d) for d in item.get("Dimensions").split())


def check_item(item, base, files):
    """Returns the shape the item states, after checking an HDF item."""
    shape = dims_of(item)
    if item.get("ItemType") == "Function":
        children = item.findall("DataItem")
        if not children:
            raise ValueError("function item without arguments")
        for c in children:
            if check_item(c, base, files) != shape[:-1]:
                raise ValueError("JOIN argument shape differs from %s" % (shape,))
        if shape[-1] != len(children):
            raise ValueError("JOIN of %d items has last dimension %d" % (len(children), shape[-1]))
        return shape
    if item.get("ItemType") == "HyperSlab":
        children = item.findall("DataItem")
        if len(children) != 2 or children[0].get("Format") != "XML":
            raise ValueError("hyperslab needs a selection (XML) and a data item")
        sel = [int(v) for v in children[0].text.split()]
        whole = check_item(children[1], base, files)
        rank = len(whole)
        if dims_of(children[0]) != (3, rank) or len(sel) != 3 * rank:
            raise ValueError("hyperslab selection is not 3 x %d" % rank)
        start, stride, count = sel[:rank], sel[rank:2 * rank], sel[2 * rank:]
        for d in range(rank):
            if start[d] < 0 or stride[d] < 1 or start[d] + (count[d] - 1) * stride[d] >= whole[d]:
                raise ValueError("hyperslab %s leaves the dataset's shape %s" % (sel, whole))
        if tuple(count) != shape:
            raise ValueError("hyperslab selects %s, the XDMF says %s" % (count, shape))
        return shape
    if item.get("Format") != "HDF":
        raise ValueError("data item not in HDF5: %s" % ET.tostring(item)[:80])
    name, path = item.text.strip().split(":", 1)
    if os.path.isabs(name) or "/" in name:
        raise ValueError("file reference '%s' is not a plain relative file name" % name)
    full = os.path.join(base, name)
    if full not in files:
        if not os.path.exists(full):
            raise ValueError("referenced file '%s' does not exist" % full)
        files[full] = h5py.File(full, "r")
    f = files[full]
    if path not in f:
        raise ValueError("%s has no dataset %s" % (name, path))
    ds = f[path]
    if ds.shape != shape:
        raise ValueError("%s:%s has shape %s, the XDMF says %s" % (name, path, ds.shape, shape))
    kind = KINDS.get(item.get("NumberType", "Float"))
    if ds.dtype.kind != kind or ds.dtype.itemsize != int(item.get("Precision", "4")):
        raise ValueError("%s:%s is %s, the XDMF says %s %s" % (name, path, ds.dtype,
                                                               item.get("NumberType"), item.get("Precision")))
    check_item.count += 1
    return shape


def check_grid(grid, base, files):
    top = grid.find("Topology")
    geo = grid.find("Geometry")
    kind = top.get("TopologyType")
    items = geo.findall("DataItem")
    if kind == "2DRectMesh":
        ny, nx = dims_of(top)
        node_shape = (ny, nx)
        if geo.get("GeometryType") != "VXVY" or len(items) != 2:
            raise ValueError("2DRectMesh needs a VXVY geometry of two items")
        if check_item(items[0], base, files) != (nx,) or check_item(items[1], base, files) != (ny,):
            raise ValueError("VXVY items do not match the topology %s" % (node_shape,))
    elif kind == "Polyvertex":
        n = int(top.get("NumberOfElements"))
        node_shape = (n,)
        if check_item(items[0], base, files) != (n, 3):
            raise ValueError("Polyvertex geometry is not [%d, 3]" % n)
    elif kind == "Quadrilateral":
        n = int(top.get("NumberOfElements"))
        conn = check_item(top.find("DataItem"), base, files)
        pts = check_item(items[0], base, files)
        if conn != (n, 4) or len(pts) != 2 or pts[1] != 3:
            raise ValueError("Quadrilateral topology %s / geometry %s" % (conn, pts))
        node_shape = (pts[0],)
    elif kind == "Polyline":
        n = int(top.get("NumberOfElements"))
        per = int(top.get("NodesPerElement"))
        conn = check_item(top.find("DataItem"), base, files)
        pts = check_item(items[0], base, files)
        if conn != (n, per) or len(pts) != 2 or pts[1] != 3:
            raise ValueError("Polyline topology %s / geometry %s" % (conn, pts))
        node_shape = (pts[0],)
    else:
        raise ValueError("unexpected topology %s" % kind)
    for a in grid.findall("Attribute"):
        shape = check_item(a.find("DataItem"), base, files)
        lead = shape[:len(node_shape)]
        if a.get("Center", "Node") == "Node" and lead != node_shape:
            raise ValueError("attribute %s has shape %s, the grid %s" % (a.get("Name"), shape, node_shape))
        if a.get("Center") == "Cell" and kind in ("Quadrilateral", "Polyline") and shape[0] != n:
            raise ValueError("cell attribute %s has %d cells, the grid %d" % (a.get("Name"), shape[0], n))


def check(path):
    base = os.path.dirname(os.path.abspath(path))
    root = ET.parse(path).getroot()
    files = {}
    check_item.count = 0
    grids = [g for g in root.iter("Grid") if g.get("GridType", "Uniform") == "Uniform"]
    if not grids:
        raise ValueError("no grid")
    for g in grids:
        check_grid(g, base, files)
    for f in files.values():
        f.close()
    return check_item.count, len(grids)


def main():
    for path in sys.argv[1:]:
        try:
            n, g = check(path)
        except Exception as e:  # one line, then fail
            print("FAIL %s: %s" % (path, e))
            return 1
        print("ok %s: %d datasets, %d grids" % (path, n, g))
    return 0


if __name__ == "__main__":
    sys.exit(main())
