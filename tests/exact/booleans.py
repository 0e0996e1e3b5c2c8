"""Exact-boolean re-check of a clampwise layout's USD scene (an external checker, like
usd-core): with Pixar's usd-core reading `layout.usda` and the PyPI package `manifold3d`
(4.x) doing the booleans, the intersection volume of every fixture element's solid with
every part and every machining keep-out. Prints one line per pair and a summary
`pairs N worst V mm3`; exits 1 when some intersection exceeds the tolerance.

Usage: python3 booleans.py LAYOUT.usda TOLERANCE_MM3
Units: the stage is in metres; volumes are reported in mm^3 (the solids are scaled to mm
before the booleans so that the checker's precision is relative to part sizes).
"""
import sys

import numpy as np
import manifold3d as mf
from pxr import Usd, UsdGeom

SEGMENTS = 96  # cylinder facets; inscribed polygons only shrink an element's solid


def world_matrix(cache, prim):
    """4x4 row-major USD matrix (row vectors) -> 3x4 column-vector affine, in mm."""
    m = cache.GetLocalToWorldTransform(prim)
    a = np.array([[m[r][c] for c in range(4)] for r in range(4)])
    t = a.T  # column vectors
    t[:3, 3] *= 1000.0
    return t[:3, :]


def mesh_solid(cache, prim):
    mesh = UsdGeom.Mesh(prim)
    pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float64)
    counts = list(mesh.GetFaceVertexCountsAttr().Get())
    idx = list(mesh.GetFaceVertexIndicesAttr().Get())
    assert all(c == 3 for c in counts), f"{prim.GetPath()}: not all triangles"
    m = world_matrix(cache, prim)
    # points in metres through the linear part, then to mm; the translation is in mm
    world = (pts @ m[:, :3].T) * 1000.0 + m[:, 3]
    tris = np.array(idx, dtype=np.uint32).reshape(-1, 3)
    g = mf.Mesh64(vert_properties=world, tri_verts=tris)
    g.merge()
    s = mf.Manifold(g)
    assert s.status() == mf.Error.NoError, f"{prim.GetPath()}: {s.status()}"
    return s


def primitive_solid(cache, prim):
    m = world_matrix(cache, prim)
    lin, t = m[:, :3], m[:, 3]
    if prim.IsA(UsdGeom.Cube):
        size = UsdGeom.Cube(prim).GetSizeAttr().Get() * 1000.0
        s = mf.Manifold.cube([size, size, size], True)
    elif prim.IsA(UsdGeom.Cylinder):
        c = UsdGeom.Cylinder(prim)
        r = c.GetRadiusAttr().Get() * 1000.0
        h = c.GetHeightAttr().Get() * 1000.0
        axis = c.GetAxisAttr().Get()
        s = mf.Manifold.cylinder(h, r, r, SEGMENTS, True)
        if axis == "X":
            s = s.rotate([0, 90, 0])
        elif axis == "Y":
            s = s.rotate([90, 0, 0])
    else:
        raise SystemExit(f"{prim.GetPath()}: unknown solid type {prim.GetTypeName()}")
    # the solid is built in mm; the transform's linear part (a rotation for elements,
    # axes times half extents for a keep-out's cube of size 2) applies as it is
    return s.transform(np.hstack([lin, t.reshape(3, 1)]))


def main():
    path, tol = sys.argv[1], float(sys.argv[2])
    stage = Usd.Stage.Open(path)
    assert stage, "stage did not open"
    cache = UsdGeom.XformCache()
    parts, elements, keepouts = [], [], []
    for prim in stage.Traverse():
        p = str(prim.GetPath())
        if p.startswith("/World/Parts/") and prim.IsA(UsdGeom.Mesh):
            parts.append((p, mesh_solid(cache, prim)))
        elif p.startswith("/World/Elements/") and prim.IsA(UsdGeom.Gprim):
            elements.append((p, primitive_solid(cache, prim)))
        elif p.startswith("/World/KeepOuts/") and prim.IsA(UsdGeom.Gprim):
            keepouts.append((p, primitive_solid(cache, prim)))
    assert parts, "no part meshes"
    assert elements, "no element solids"
    worst, pairs, bad = 0.0, 0, []
    for ep, es in elements:
        for op, os_ in parts + keepouts:
            v = (es ^ os_).volume()
            pairs += 1
            worst = max(worst, v)
            print(f"{ep} & {op}: {v:.6g} mm3")
            if v > tol:
                bad.append((ep, op, v))
    print(f"parts {len(parts)} elements {len(elements)} keepouts {len(keepouts)} "
          f"pairs {pairs} worst {worst:.6g} mm3")
    for ep, op, v in bad:
        print(f"OVERLAP: {ep} and {op}: {v:.6g} mm3 > {tol} mm3")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
