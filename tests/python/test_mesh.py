"""The Python package against the CLI and the Rust library: identical arrays, zero copies,
point location against brute force, writers, tree and gen_board."""

import ctypes
import gc
import subprocess

import meshio
import numpy as np
import pytest

import mortonmesh as mm

from conftest import ROOT


def canonical_triangles(tri, reg):
    """Triangles rotated to start at their smallest vertex (orientation kept), sorted."""
    tri = np.asarray(tri, dtype=np.int64)
    k = np.argmin(tri, axis=1)
    rolled = np.stack([np.roll(t, -s) for t, s in zip(tri, k)]) if len(tri) else tri
    rows = np.column_stack([rolled, np.asarray(reg, dtype=np.int64)])
    return rows[np.lexsort(rows.T[::-1])]


def canonical_edges(edges, tags):
    e = np.sort(np.asarray(edges, dtype=np.int64), axis=1)
    rows = np.column_stack([e, np.asarray(tags, dtype=np.int64)])
    return rows[np.lexsort(rows.T[::-1])]


def test_arrays_shapes_dtypes(sample):
    m = mm.mesh(sample)
    V, T, B = len(m.vertices), len(m.triangles), len(m.boundary_tags)
    assert m.vertices.shape == (V, 2) and m.vertices.dtype == np.uint32
    assert m.triangles.shape == (T, 3) and m.triangles.dtype == np.uint32
    assert m.regions.shape == (T,) and m.regions.dtype == np.uint32
    assert m.boundary_edges.shape == (B, 2) and m.boundary_tags.shape == (B,)
    assert m.size == 512
    assert m.triangles.max() < V
    # Counter-clockwise: positive signed area.
    p = m.vertices.astype(np.int64)[m.triangles]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    assert (area2 > 0).all()
    m.validate()


def test_identical_to_the_cli_msh(sample, cli, tmp):
    out = tmp / "cli.msh"
    subprocess.run([str(cli), "mesh", str(sample), "-o", str(out), "-q"], check=True)
    r = meshio.read(out)
    m = mm.mesh(sample)
    assert np.array_equal(r.points[:, :2].astype(np.int64), m.vertices.astype(np.int64))
    phys = r.cell_data_dict["gmsh:physical"]
    tri = np.concatenate([c.data for c in r.cells if c.type == "triangle"])
    reg = phys["triangle"].astype(np.int64) - 1  # physical tag = region + 1
    assert np.array_equal(canonical_triangles(tri, reg), canonical_triangles(m.triangles, m.regions))
    lines = np.concatenate([c.data for c in r.cells if c.type == "line"])
    tags = phys["line"].astype(np.int64) - 1  # physical tag = boundary tag + 1
    assert np.array_equal(
        canonical_edges(lines, tags), canonical_edges(m.boundary_edges, m.boundary_tags)
    )
    names = {name: (int(v[1]), int(v[0])) for name, v in r.field_data.items()}
    for dim, tag, name in m.physical_names():
        assert names[name] == (dim, tag)


def _c_mesh(lib, path):
    """The Rust mesh through the C ABI (libmortonmesh.so), as numpy copies."""
    c = ctypes.CDLL(str(lib))
    c.mm_mesh_file.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p), ctypes.c_char_p, ctypes.c_size_t]
    for f in ["vertex_count", "triangle_count", "boundary_edge_count"]:
        getattr(c, "mm_mesh_" + f).restype = ctypes.c_size_t
        getattr(c, "mm_mesh_" + f).argtypes = [ctypes.c_void_p]
    for f in ["vertices", "triangles", "regions", "boundary_edges", "boundary_tags"]:
        getattr(c, "mm_mesh_" + f).restype = ctypes.POINTER(ctypes.c_uint32)
        getattr(c, "mm_mesh_" + f).argtypes = [ctypes.c_void_p]
    c.mm_mesh_free.argtypes = [ctypes.c_void_p]
    m = ctypes.c_void_p()
    err = ctypes.create_string_buffer(512)
    assert c.mm_mesh_file(str(path).encode(), None, ctypes.byref(m), err, 512) == 0, err.value
    V, T, B = c.mm_mesh_vertex_count(m), c.mm_mesh_triangle_count(m), c.mm_mesh_boundary_edge_count(m)
    arr = lambda f, n: np.ctypeslib.as_array(getattr(c, "mm_mesh_" + f)(m), shape=(n,)).copy()
    out = dict(
        vertices=arr("vertices", 2 * V).reshape(V, 2),
        triangles=arr("triangles", 3 * T).reshape(T, 3),
        regions=arr("regions", T),
        boundary_edges=arr("boundary_edges", 2 * B).reshape(B, 2),
        boundary_tags=arr("boundary_tags", B),
    )
    c.mm_mesh_free(m)
    return out


def test_identical_to_the_rust_mesh(sample, libmm):
    want = _c_mesh(libmm, sample)
    m = mm.mesh(sample)
    for name, a in want.items():
        assert np.array_equal(getattr(m, name), a), name
    for balance in ["edge", "corner"]:
        text = sample.read_text()
        a, b = mm.mesh(sample, balance=balance, threads=1), mm.mesh_geojson(text, balance=balance)
        assert np.array_equal(a.triangles, b.triangles) and np.array_equal(a.vertices, b.vertices)


def test_arrays_are_views_not_copies(sample):
    m = mm.mesh(sample)
    for name in ["vertices", "triangles", "regions", "boundary_edges", "boundary_tags", "leaf_offsets"]:
        a, b = getattr(m, name), getattr(m, name)
        assert a.__array_interface__["data"][0] == b.__array_interface__["data"][0], name
        assert not a.flags.owndata and not a.flags.writeable and a.flags.c_contiguous
        assert a.base is m
        with pytest.raises(ValueError):
            a[0] = 1
    # A view keeps its mesh alive.
    v = mm.mesh(sample).vertices
    gc.collect()
    assert v.base is not None and int(v.max()) <= 512


def test_mesh_geojson_accepts_str_bytes_dict(sample):
    text = sample.read_text()
    import json

    ms = [mm.mesh_geojson(text), mm.mesh_geojson(text.encode()), mm.mesh_geojson(json.loads(text))]
    for m in ms[1:]:
        assert np.array_equal(m.triangles, ms[0].triangles)


def brute_locate(m, pts):
    """Lowest-indexed closed triangle holding each point (exact for these dyadic points)."""
    p = m.vertices.astype(np.float64)[m.triangles]  # (T, 3, 2)
    out = np.full(len(pts), -1, dtype=np.int64)
    for i, (x, y) in enumerate(pts):
        inside = np.ones(len(p), dtype=bool)
        for a, b in [(0, 1), (1, 2), (2, 0)]:
            cross = (p[:, b, 0] - p[:, a, 0]) * (y - p[:, a, 1]) - (p[:, b, 1] - p[:, a, 1]) * (x - p[:, a, 0])
            inside &= cross >= 0
        hit = np.flatnonzero(inside)
        if len(hit):
            out[i] = hit[0]
    return out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_locate_against_brute_force(seed):
    m = mm.mesh_geojson(mm.gen_board(8, 12, seed))
    rng = np.random.default_rng(seed)
    u = m.size
    pts = np.concatenate(
        [
            rng.integers(-8, 4 * u + 8, size=(300, 2)) / 4.0,  # quarter-unit grid, some outside
            m.vertices[:100].astype(np.float64),  # on vertices
            rng.uniform(0, u, size=(100, 2)),
        ]
    )
    got = m.locate(pts)
    assert got.dtype == np.int64 and got.shape == (len(pts),)
    assert np.array_equal(got, brute_locate(m, pts))
    # Lists, ints and non-contiguous arrays are accepted; NaN is outside.
    assert m.locate([[1, 1]])[0] == brute_locate(m, [(1.0, 1.0)])[0]
    assert np.array_equal(m.locate(np.asfortranarray(pts[:50])), got[:50])
    assert m.locate([[np.nan, 1.0]])[0] == -1
    with pytest.raises(ValueError):
        m.locate(np.zeros((3, 3)))


def test_locate_with_a_domain():
    doc = {
        "type": "FeatureCollection",
        "size": 32,
        "domain": {"type": "Polygon", "coordinates": [[[2, 2], [30, 2], [30, 20], [20, 30], [2, 30], [2, 2]]]},
        "features": [
            {"type": "Feature", "properties": {"name": "pad"},
             "geometry": {"type": "Polygon", "coordinates": [[[4, 4], [10, 4], [10, 8], [4, 8], [4, 4]]]}}
        ],
    }
    m = mm.mesh_geojson(doc)
    m.validate()
    pts = np.random.default_rng(5).integers(0, 4 * 32 + 1, size=(400, 2)) / 4.0
    assert np.array_equal(m.locate(pts), brute_locate(m, pts))
    assert m.locate([[1.0, 1.0], [29.0, 29.0]]).tolist() == [-1, -1]
    border = m.boundary_edges[m.boundary_tags == mm.BORDER_TAG]
    assert len(border) > 0 and m.vertices[border].min() >= 2


def test_write_formats(sample, tmp):
    m = mm.mesh(sample)
    for name, binary in [("a.msh", False), ("b.msh", True), ("c.vtu", False), ("d.svg", False)]:
        m.write(tmp / name, binary=binary)
        assert (tmp / name).stat().st_size > 0
    assert len(meshio.read(tmp / "b.msh").points) == len(m.vertices)
    with pytest.raises(ValueError):
        m.write(tmp / "x.txt")
    with pytest.raises(OSError):
        m.write(tmp / "no" / "such" / "dir.msh")


def test_tree_equals_the_cli(sample, cli, tmp):
    for balance in ["edge", "corner", "none"]:
        out = tmp / f"{balance}.txt"
        subprocess.run([str(cli), "tree", str(sample), "--balance", balance, "-o", str(out)], check=True, capture_output=True)
        want = np.loadtxt(out, dtype=np.uint32).reshape(-1, 3)
        got = mm.tree(sample, balance=balance)
        assert got.dtype == np.uint32 and np.array_equal(got, want), balance


def test_gen_board_equals_the_cli(cli, tmp):
    out = tmp / "g.geojson"
    subprocess.run([str(cli), "gen-board", "--size-log2", "10", "--components", "30", "--seed", "4", "-o", str(out)], check=True, capture_output=True)
    assert mm.gen_board(10, 30, 4) == out.read_text()
    with pytest.raises(ValueError):
        mm.gen_board(40, 1, 1)


def test_options():
    text = mm.gen_board(7, 5, 1)
    with pytest.raises(ValueError):
        mm.mesh_geojson(text, balance="diagonal")
    with pytest.raises(ValueError):
        mm.mesh_geojson(text, threads=0)
    assert np.array_equal(mm.mesh_geojson(text, threads=1).triangles, mm.mesh_geojson(text, threads=2).triangles)


def test_a_million_leaf_board_meshes():
    # About 1e6 balanced leaves (not timed here: see tests/python/bench_vs_cli.py).
    m = mm.mesh_geojson(mm.gen_board(12, 300, 1).encode())
    assert len(m.leaf_offsets) - 1 > 900_000
    assert len(m.triangles) > 2_500_000


def test_the_gil_is_released_while_meshing():
    # The main thread counts (waking every millisecond) while a worker meshes; the worker reads
    # the count just before and just after each call. With forced GIL switches pushed out to
    # 30 s, a call that held the GIL would leave the count unchanged (checked with sorted(),
    # which holds it: deltas [0, 0, 0]); a released GIL lets it move. A count, not a time.
    import sys
    import threading

    data = mm.gen_board(12, 300, 1).encode()  # ~1e6 leaves
    count, deltas, done = [0], [], threading.Event()

    def work():
        for _ in range(3):
            before = count[0]
            mm.mesh_geojson(data, threads=1)
            deltas.append(count[0] - before)
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(30.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        while not done.wait(0.001):
            count[0] += 1
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert min(deltas) > 0, deltas


KICAD = ROOT / "tests" / "data" / "kicad" / "v10_voltage_divider.kicad_pcb"


def test_mesh_kicad_equals_the_cli(cli, tmp):
    """A KiCad board's two layers, each meshed on the outline, as the command line writes them."""
    meshes, summary = mm.mesh_kicad(KICAD, layers=["F.Cu", "B.Cu"], grid="50um")
    assert list(meshes) == ["F.Cu", "B.Cu"]
    out = tmp / "board.msh"
    done = subprocess.run(
        [str(cli), "mesh", str(KICAD), "--layer", "F.Cu", "--layer", "B.Cu", "--grid", "50um", "-o", str(out)],
        check=True, capture_output=True, text=True,
    )
    assert summary.strip() and summary.strip() in done.stderr
    for layer, m in meshes.items():
        m.validate()
        r = meshio.read(tmp / f"board-{layer}.msh")
        assert np.array_equal(r.points[:, :2].astype(np.int64), m.vertices.astype(np.int64)), layer
        tri = np.concatenate([c.data for c in r.cells if c.type == "triangle"])
        reg = r.cell_data_dict["gmsh:physical"]["triangle"].astype(np.int64) - 1
        assert np.array_equal(canonical_triangles(tri, reg), canonical_triangles(m.triangles, m.regions))
        # The board's edge is tagged: a boundary condition can be put on it.
        assert (m.boundary_tags == mm.BORDER_TAG).sum() > 0
    # One net only, and a layer given as a string.
    only, summary = mm.mesh_kicad(KICAD, layers="F.Cu", grid="50um", nets=["GND"])
    assert list(only) == ["F.Cu"] and "left out by --net" in summary
    assert len(only["F.Cu"].feature_names) < len(meshes["F.Cu"].feature_names)


@pytest.mark.parametrize(
    "kwargs, kind",
    [
        (dict(layers=["In7.Cu"]), "UnknownLayer"),
        (dict(grid="25 furlongs"), "BadGrid"),
    ],
)
def test_mesh_kicad_errors(kwargs, kind):
    with pytest.raises(mm.InputError) as e:
        mm.mesh_kicad(KICAD, **kwargs)
    assert e.value.kind == kind, str(e.value)


def test_mesh_kicad_layers_once():
    with pytest.raises(ValueError):
        mm.mesh_kicad(KICAD, layers=["F.Cu", "F.Cu"])


def test_mesh_kicad_not_a_board(sample):
    with pytest.raises(mm.InputError) as e:
        mm.mesh_kicad(sample)
    assert e.value.kind == "NotKicad", str(e.value)
    with pytest.raises(OSError):
        mm.mesh_kicad(ROOT / "no-such-board.kicad_pcb")
