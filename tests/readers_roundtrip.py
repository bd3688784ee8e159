"""Reads mortonmesh's MSH (ASCII, binary) and VTU (raw, ASCII) files back with meshio and gmsh.

Usage: python3 readers_roundtrip.py DIR
DIR holds mesh.msh, mesh_bin.msh, mesh.vtu, mesh_ascii.vtu and expected.txt, whose lines are
    nodes N
    triangles T
    lines L
    region R COUNT          (one per region: triangles with that material)
    name DIM TAG NAME       (one per physical group)
Exits non-zero with a message on the first mismatch.
"""
import collections
import os
import sys

import gmsh
import meshio


def fail(msg):
    print("readers_roundtrip: FAIL:", msg)
    sys.exit(1)


def expect(cond, msg):
    if not cond:
        fail(msg)


d = sys.argv[1]
want = {"region": {}, "name": {}}
for line in open(os.path.join(d, "expected.txt")):
    parts = line.split()
    if parts[0] == "region":
        want["region"][int(parts[1])] = int(parts[2])
    elif parts[0] == "name":
        want["name"][(int(parts[1]), int(parts[2]))] = " ".join(parts[3:])
    else:
        want[parts[0]] = int(parts[1])

# MSH through meshio: counts, physical tags per triangle, names.
for f in ["mesh.msh", "mesh_bin.msh"]:
    m = meshio.read(os.path.join(d, f))
    expect(len(m.points) == want["nodes"], f"{f}: {len(m.points)} nodes, want {want['nodes']}")
    tris = sum(len(c.data) for c in m.cells if c.type == "triangle")
    lines = sum(len(c.data) for c in m.cells if c.type == "line")
    expect(tris == want["triangles"], f"{f}: {tris} triangles, want {want['triangles']}")
    expect(lines == want["lines"], f"{f}: {lines} lines, want {want['lines']}")
    phys = m.cell_data_dict["gmsh:physical"]
    counts = collections.Counter(int(t) for t in phys["triangle"])
    # Physical tag of a region is region + 1.
    got = {tag - 1: n for tag, n in counts.items()}
    expect(got == want["region"], f"{f}: triangles per region {got}, want {want['region']}")
    for (dim, tag), name in want["name"].items():
        fd = m.field_data.get(name)
        expect(fd is not None and int(fd[0]) == tag and int(fd[1]) == dim,
               f"{f}: physical name {name!r} is {fd}, want tag {tag} dim {dim}")

# MSH through gmsh itself.
gmsh.initialize(["-noenv"])
gmsh.option.setNumber("General.Terminal", 0)
for f in ["mesh.msh", "mesh_bin.msh"]:
    gmsh.clear()
    gmsh.open(os.path.join(d, f))
    tags, _, _ = gmsh.model.mesh.getNodes()
    expect(len(tags) == want["nodes"], f"gmsh {f}: {len(tags)} nodes")
    etags, _ = gmsh.model.mesh.getElementsByType(2)
    expect(len(etags) == want["triangles"], f"gmsh {f}: {len(etags)} triangles")
    names = {(dim, tag): gmsh.model.getPhysicalName(dim, tag) for dim, tag in gmsh.model.getPhysicalGroups()}
    expect(names == want["name"], f"gmsh {f}: physical names {names}, want {want['name']}")
gmsh.finalize()

# VTU through meshio: counts and the region array.
for f in ["mesh.vtu", "mesh_ascii.vtu"]:
    m = meshio.read(os.path.join(d, f))
    expect(len(m.points) == want["nodes"], f"{f}: {len(m.points)} points")
    tris = sum(len(c.data) for c in m.cells if c.type == "triangle")
    expect(tris == want["triangles"], f"{f}: {tris} triangles")
    reg = collections.Counter(int(r) for r in m.cell_data["region"][0])
    expect(dict(reg) == want["region"], f"{f}: regions {dict(reg)}, want {want['region']}")

print("readers_roundtrip: OK", want["nodes"], "nodes", want["triangles"], "triangles")
