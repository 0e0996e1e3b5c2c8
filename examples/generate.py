#!/usr/bin/env python3
"""Generates the example part geometry and the bad-input test files, deterministically.

Run from the repository root:  python3 examples/generate.py
Writes (and overwrites):
  examples/bracket/bracket.stl                 machined L-bracket, binary STL, mm
  examples/assembly/assembly.urdf              3-link assembly (plate, block, key), fixed joints
  examples/assembly/clampwise_examples/meshes/base_plate.stl   ASCII STL, mm (scale 0.001)
  examples/assembly/clampwise_examples/meshes/block.stl        binary STL, mm (scale 0.001)
  examples/profile/profile.dxf                 planar outline with a notch, LWPOLYLINE, mm
  examples/profile/profile.json                the same outline as clampwise.polygon/1
  tests/data/bad/*                             broken inputs for the bad-input suite
Only the Python standard library is used; the output bytes depend on nothing but this file.
"""

import math
import os
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def path(*parts):
    p = os.path.join(ROOT, *parts)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    return p


# ---------------------------------------------------------------- meshes

def grid_solid(xs, ys, zs, filled):
    """Boundary of a union of cells of a rectilinear grid: a watertight, outward-oriented
    triangle mesh (every exposed cell face becomes two triangles; vertices are grid nodes,
    so neighbouring faces share their corners exactly)."""
    grid = (xs, ys, zs)
    n = (len(xs) - 1, len(ys) - 1, len(zs) - 1)

    def center(i, j, k):
        return ((xs[i] + xs[i + 1]) / 2, (ys[j] + ys[j + 1]) / 2, (zs[k] + zs[k + 1]) / 2)

    def full(c):
        if any(c[a] < 0 or c[a] >= n[a] for a in range(3)):
            return False
        return filled(*center(*c))

    tris = []
    for i in range(n[0]):
        for j in range(n[1]):
            for k in range(n[2]):
                c = (i, j, k)
                if not full(c):
                    continue
                for a in range(3):
                    for s in (-1, 1):
                        nb = list(c)
                        nb[a] += s
                        if full(tuple(nb)):
                            continue
                        u, v = (a + 1) % 3, (a + 2) % 3
                        pa = grid[a][c[a] + (1 if s > 0 else 0)]
                        u0, u1 = grid[u][c[u]], grid[u][c[u] + 1]
                        v0, v1 = grid[v][c[v]], grid[v][c[v] + 1]
                        quad = []
                        for (pu, pv) in ((u0, v0), (u1, v0), (u1, v1), (u0, v1)):
                            p = [0.0, 0.0, 0.0]
                            p[a], p[u], p[v] = pa, pu, pv
                            quad.append(tuple(p))
                        if s < 0:
                            quad.reverse()
                        tris.append((quad[0], quad[1], quad[2]))
                        tris.append((quad[0], quad[2], quad[3]))
    return tris


def box(lo, hi):
    return grid_solid([lo[0], hi[0]], [lo[1], hi[1]], [lo[2], hi[2]], lambda x, y, z: True)


def normal(t):
    a, b, c = t
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    l = math.sqrt(sum(x * x for x in n)) or 1.0
    return [x / l for x in n]


def write_binary_stl(p, tris, header=b"clampwise example"):
    with open(p, "wb") as f:
        f.write(header.ljust(80, b" ")[:80])
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for v in t:
                f.write(struct.pack("<3f", *v))
            f.write(b"\0\0")


def fmt(x):
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    return repr(float(x))


def write_ascii_stl(p, tris, name="part"):
    lines = ["solid " + name]
    for t in tris:
        lines.append("  facet normal %s %s %s" % tuple(fmt(x) for x in normal(t)))
        lines.append("    outer loop")
        for v in t:
            lines.append("      vertex %s %s %s" % tuple(fmt(x) for x in v))
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid " + name)
    with open(p, "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")


# ---------------------------------------------------------------- examples

def bracket():
    """An L-bracket, mm: base 80 x 50 x 10 with a 25 x 20 x 4 pocket and a 4 mm step at the
    far end; an upright wall 12 mm thick, 60 mm tall, with a 14 x 14 window."""
    xs = [0, 12, 30, 55, 65, 80]
    ys = [0, 15, 18, 32, 35, 50]
    zs = [0, 6, 10, 30, 44, 60]

    def filled(x, y, z):
        in_base = z < 10 and not (30 < x < 55 and 15 < y < 35 and z > 6) and not (x > 65 and z > 6)
        in_wall = x < 12 and not (18 < y < 32 and 30 < z < 44)
        return in_base or in_wall

    tris = grid_solid(xs, ys, zs, filled)
    write_binary_stl(path("examples", "bracket", "bracket.stl"), tris, b"clampwise example bracket, mm")
    return tris


ASSEMBLY_URDF = """<?xml version="1.0"?>
<!-- A three-part assembly for clampwise (generated by examples/generate.py).
     base_plate: 120 x 80 x 15 mm plate with a 30 x 50 x 5 mm pocket in its top, mesh by a
                 relative path (ASCII STL in mm, scaled).
     block:      50 x 30 x 25 mm block seated in the pocket, turned 90 degrees about z, with
                 a 16 x 16 x 8 mm keyseat in its top; mesh by a package:// URI (the package
                 folder clampwise_examples/ sits beside this file).
     key:        a 16 x 16 x 20 mm square key (a box primitive) standing in the keyseat.
     The parts locate each other: the block's bottom and sides touch the pocket's floor
     (z = 10 mm) and walls, the key's bottom and sides the keyseat's floor (z = 27 mm) and
     walls; the fixture locates the plate and clamps the key, which holds the stack. -->
<robot name="clampwise_example_assembly">
  <link name="base_plate">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="clampwise_examples/meshes/base_plate.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <link name="block">
    <inertial>
      <!-- aluminium, 2700 kg/m^3: %(volume).4f cm^3 (block less its keyseat) -->
      <origin xyz="%(cx).6f 0 %(cz).6f" rpy="0 0 0"/>
      <mass value="%(mass).6f"/>
      <inertia ixx="%(ixx).4e" ixy="0" ixz="%(ixz).4e" iyy="%(iyy).4e" iyz="0" izz="%(izz).4e"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://clampwise_examples/meshes/block.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <link name="key">
    <collision>
      <origin xyz="0 0 0.010" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.020"/>
      </geometry>
    </collision>
  </link>
  <joint name="plate_to_block" type="fixed">
    <parent link="base_plate"/>
    <child link="block"/>
    <origin xyz="0.060 0.040 0.010" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="block_to_key" type="fixed">
    <parent link="block"/>
    <child link="key"/>
    <origin xyz="0.010 0 0.017" rpy="0 0 0"/>
  </joint>
</robot>
"""

# Block (block frame, mm): 50 x 30 x 25 centred on the origin in x, y; the keyseat
# 16 x 16 x 8 at x in [2, 18], y in [-8, 8], z in [17, 25].
BLOCK = ((-25, -15, 0), (25, 15, 25))
KEYSEAT = ((2, -8, 17), (18, 8, 25))


def box_inertia(lo, hi, rho):
    """Mass, centre and inertia tensor about the origin (kg, m, kg m^2) of a box in mm."""
    a = [(h - l) * 1e-3 for l, h in zip(lo, hi)]
    c = [0.5 * (l + h) * 1e-3 for l, h in zip(lo, hi)]
    m = rho * a[0] * a[1] * a[2]
    own = [m * (a[1] ** 2 + a[2] ** 2) / 12, m * (a[0] ** 2 + a[2] ** 2) / 12,
           m * (a[0] ** 2 + a[1] ** 2) / 12]
    i = [[0.0] * 3 for _ in range(3)]
    for r in range(3):
        for s in range(3):
            i[r][s] = (own[r] if r == s else 0.0) + m * ((sum(x * x for x in c) if r == s else 0.0)
                                                         - c[r] * c[s])
    return m, c, i


def block_inertial():
    rho = 2700.0
    m1, c1, i1 = box_inertia(*BLOCK, rho)
    m2, c2, i2 = box_inertia(*KEYSEAT, rho)
    m = m1 - m2
    c = [(m1 * a - m2 * b) / m for a, b in zip(c1, c2)]
    io = [[i1[r][s] - i2[r][s] for s in range(3)] for r in range(3)]
    # about the centre of mass (parallel axis theorem)
    ic = [[io[r][s] - m * ((sum(x * x for x in c) if r == s else 0.0) - c[r] * c[s])
           for s in range(3)] for r in range(3)]
    return {"volume": m / rho * 1e6, "mass": m, "cx": c[0], "cz": c[2], "ixx": ic[0][0],
            "iyy": ic[1][1], "izz": ic[2][2], "ixz": ic[0][2]}


def assembly():
    plate = grid_solid([0, 45, 75, 120], [0, 15, 65, 80], [0, 10, 15],
                       lambda x, y, z: not (45 < x < 75 and 15 < y < 65 and z > 10))
    write_ascii_stl(path("examples", "assembly", "clampwise_examples", "meshes", "base_plate.stl"),
                    plate, "base_plate")
    (bx0, by0, bz0), (bx1, by1, bz1) = BLOCK
    (kx0, ky0, kz0), (kx1, ky1, kz1) = KEYSEAT
    block = grid_solid([bx0, kx0, kx1, bx1], [by0, ky0, ky1, by1], [bz0, kz0, bz1],
                       lambda x, y, z: not (kx0 < x < kx1 and ky0 < y < ky1 and z > kz0))
    write_binary_stl(path("examples", "assembly", "clampwise_examples", "meshes", "block.stl"),
                     block, b"clampwise example block, mm")
    with open(path("examples", "assembly", "assembly.urdf"), "w", newline="\n") as f:
        f.write(ASSEMBLY_URDF % block_inertial())


PROFILE = [(0, 0), (110, 0), (110, 18), (40, 18), (40, 45), (52, 45), (52, 70), (0, 70),
           (0, 40), (10, 35), (0, 30)]


def dxf(polylines, insunits=4):
    """A minimal ASCII DXF (R2000 header variables, ENTITIES with closed LWPOLYLINEs)."""
    out = ["0", "SECTION", "2", "HEADER",
           "9", "$ACADVER", "1", "AC1015",
           "9", "$INSUNITS", "70", str(insunits),
           "0", "ENDSEC",
           "0", "SECTION", "2", "ENTITIES"]
    for pts in polylines:
        out += ["0", "LWPOLYLINE", "8", "0", "100", "AcDbEntity", "100", "AcDbPolyline",
                "90", str(len(pts)), "70", "1"]
        for (x, y) in pts:
            out += ["10", "%.6f" % x, "20", "%.6f" % y]
    out += ["0", "ENDSEC", "0", "EOF"]
    return "\n".join(out) + "\n"


def polygon_json(pts, units="mm"):
    vs = ",\n    ".join("[%s, %s]" % (repr(float(x)), repr(float(y))) for (x, y) in pts)
    return '{\n  "format": "clampwise.polygon/1",\n  "units": "%s",\n  "vertices": [\n    %s\n  ]\n}\n' % (units, vs)


def profile():
    with open(path("examples", "profile", "profile.dxf"), "w", newline="\n") as f:
        f.write(dxf([PROFILE]))
    with open(path("examples", "profile", "profile.json"), "w", newline="\n") as f:
        f.write(polygon_json(PROFILE))


# ---------------------------------------------------------------- bad inputs

def bad():
    d = ("tests", "data", "bad")
    cube = box((0, 0, 0), (10, 10, 10))
    with open(path(*d, "malformed.urdf"), "w", newline="\n") as f:
        f.write('<?xml version="1.0"?>\n<robot name="broken">\n  <link name="a">\n'
                '    <visual>\n      <geometry><box size="1 1 1"/></geometry>\n'
                '  </link>\n</robot>\n')
    with open(path(*d, "missing_mesh.urdf"), "w", newline="\n") as f:
        f.write('<?xml version="1.0"?>\n<robot name="missing">\n  <link name="arm">\n'
                '    <collision>\n      <geometry><mesh filename="meshes/does_not_exist.stl"/></geometry>\n'
                '    </collision>\n  </link>\n</robot>\n')
    with open(path(*d, "bad_package.urdf"), "w", newline="\n") as f:
        f.write('<?xml version="1.0"?>\n<robot name="unresolved">\n  <link name="gripper">\n'
                '    <collision>\n      <geometry><mesh filename="package://no_such_package_xyz/meshes/a.stl"/></geometry>\n'
                '    </collision>\n  </link>\n</robot>\n')
    t = [list(map(list, tri)) for tri in cube]
    t[3][1][2] = float("nan")
    write_binary_stl(path(*d, "nan_binary.stl"), [tuple(map(tuple, x)) for x in t], b"binary cube with a NaN")
    write_ascii_stl(path(*d, "nan_ascii.stl"), [tuple(map(tuple, x)) for x in t], "nan_cube")
    write_binary_stl(path(*d, "open.stl"), cube[:-2], b"cube with a missing face")
    bowtie = [(0, 0), (20, 20), (20, 0), (0, 20)]
    with open(path(*d, "bowtie.json"), "w", newline="\n") as f:
        f.write(polygon_json(bowtie))
    with open(path(*d, "bowtie.dxf"), "w", newline="\n") as f:
        f.write(dxf([bowtie]))


if __name__ == "__main__":
    n = len(bracket())
    assembly()
    profile()
    bad()
    print("bracket.stl: %d triangles; assembly, profile and tests/data/bad written" % n)
