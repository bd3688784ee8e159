"""What the bindings cost beyond the Rust call: a ~1e6-leaf generated board meshed by the CLI's
`bench` (Rust: parse, validate, then build + balance + mesh = what `Mesher::mesh` does), by the
Python entry points, and by the C ABI (through ctypes), all with the same thread count, in one
sitting. A benchmark, not a test (pytest does not collect it; the project has no timed tests):

    python tests/python/bench_vs_cli.py [--threads 2] [--repeat 5]

It prints a Markdown table (the numbers in docs/BENCHMARKS.md come from it). Needs
target/release/mortonmesh and target/release/libmortonmesh.so (cargo build --release) and the
package installed (pip install .).
"""

import argparse
import ctypes
import json
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import mortonmesh as mm

ROOT = pathlib.Path(__file__).resolve().parents[2]


def median_time(f, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def c_mesh_file(lib_path, threads):
    c = ctypes.CDLL(str(lib_path))

    class Options(ctypes.Structure):
        _fields_ = [("balance", ctypes.c_int), ("threads", ctypes.c_uint)]

    c.mm_mesh_file.argtypes = [ctypes.c_char_p, ctypes.POINTER(Options), ctypes.POINTER(ctypes.c_void_p), ctypes.c_char_p, ctypes.c_size_t]
    c.mm_mesh_free.argtypes = [ctypes.c_void_p]
    opts = Options(0, threads)

    def run(path):
        m = ctypes.c_void_p()
        err = ctypes.create_string_buffer(256)
        rc = c.mm_mesh_file(str(path).encode(), ctypes.byref(opts), ctypes.byref(m), err, 256)
        assert rc == 0, err.value
        c.mm_mesh_free(m)

    return run


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--size-log2", type=int, default=12)
    ap.add_argument("--components", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    cli = ROOT / "target" / "release" / "mortonmesh"
    lib = ROOT / "target" / "release" / "libmortonmesh.so"

    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "board.geojson"
        text = mm.gen_board(a.size_log2, a.components, a.seed)
        path.write_text(text)
        data = text.encode()
        out = subprocess.run(
            [str(cli), "bench", str(path), "--threads", str(a.threads), "--repeat", str(a.repeat), "--json"],
            check=True, capture_output=True, text=True,
        )
        b = json.loads(out.stdout)

        doc = json.loads(text)
        features = [
            {
                "name": f["properties"].get("name", ""),
                "material": f["properties"].get("material"),
                "polygons": [[np.asarray(r[:-1], dtype=np.int64) for r in p] for p in
                             (f["geometry"]["coordinates"] if f["geometry"]["type"] == "MultiPolygon" else [f["geometry"]["coordinates"]])],
            }
            for f in doc["features"]
        ]
        c_file = c_mesh_file(lib, a.threads)
        entries = [
            ("Python `mm.mesh(path)`", lambda: mm.mesh(path, threads=a.threads)),
            ("Python `mm.mesh_geojson(bytes)`", lambda: mm.mesh_geojson(data, threads=a.threads)),
            ("Python `mm.mesh_geojson(str)`", lambda: mm.mesh_geojson(text, threads=a.threads)),
            ("Python `mm.mesh_polygons(size, features)` (rings as numpy arrays)",
             lambda: mm.mesh_polygons(doc["size"], features, threads=a.threads)),
            ("C ABI `mm_mesh_file` (via ctypes)", lambda: c_file(path)),
        ]
        m = mm.mesh(path, threads=a.threads)
        leaves, tris = len(m.leaf_offsets) - 1, len(m.triangles)
        # Interleaved rounds, so that the load of a shared machine spreads over all entries.
        times = {name: [] for name, _ in entries}
        for _ in range(a.repeat):
            for name, f in entries:
                t = time.perf_counter()
                r = f()
                times[name].append(time.perf_counter() - t)
                del r
        out2 = subprocess.run(
            [str(cli), "bench", str(path), "--threads", str(a.threads), "--repeat", str(a.repeat), "--json"],
            check=True, capture_output=True, text=True,
        )
        b2 = json.loads(out2.stdout)
        # The CLI's medians before and after the Python rounds; the lower total counts.
        s = min(b["seconds"], b2["seconds"], key=lambda x: x["total"])
        rust_mesh = s["build"] + s["balance"] + s["mesh"]
        rows = [
            ("CLI `bench`: parse + validate + build + balance + mesh (Rust)", s["total"]),
            ("  of which build + balance + mesh (= `Mesher::mesh`)", rust_mesh),
            ("  of which parse + validate", s["parse"] + s["validate"]),
        ] + [(name, statistics.median(ts)) for name, ts in times.items()]
        arrays = median_time(lambda: [m.vertices, m.triangles, m.regions, m.boundary_edges, m.boundary_tags], 101)
        pts = np.random.default_rng(1).uniform(0, m.size, size=(1_000_000, 2))
        loc = median_time(lambda: m.locate(pts), a.repeat)
        load = os.getloadavg()[0]

    print(f"board: gen_board({a.size_log2}, {a.components}, {a.seed}), {leaves} leaves with triangles "
          f"({b['leaves']} balanced leaves), {tris} triangles, {len(data) / 1e6:.1f} MB of GeoJSON; "
          f"{a.threads} threads, median of {a.repeat} interleaved rounds; load average {load:.1f}\n")
    print("| entry point | seconds | vs CLI total |")
    print("|---|---:|---:|")
    for name, t in rows:
        print(f"| {name} | {t:.3f} | {t / s['total'] * 100:.0f} % |")
    print(f"\nall five mesh arrays from Python (views): {arrays * 1e6:.1f} µs; "
          f"`m.locate` of 1e6 random points: {loc:.3f} s ({loc / 1e6 * 1e9:.0f} ns per point over {a.threads} threads)")


if __name__ == "__main__":
    main()
