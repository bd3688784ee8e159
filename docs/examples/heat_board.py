"""Steady heat conduction on a real board, with scikit-fem, straight from mortonmesh's arrays.

The board is a thin sheet: 1.6 mm of FR4 (k = 0.3 W/m·K) everywhere, plus 35 µm of copper
(k = 400 W/m·K) where the layout has copper (region >= 1). In-plane, each triangle conducts
with the sheet conductance k·thickness summed over its layers (W/K). Both faces lose heat by
convection (h = 10 W/m²·K to 25 °C air); the board's border (the boundary edges with the border
tag: the board outline when the layout has one, else the square) is clamped to 25 °C, as by a
metal frame. One feature (a pad or net, `--source`) dissipates `--power` watts, spread evenly
over its copper. Writes a temperature picture (PNG) and prints the hot spot.

    python docs/examples/heat_board.py [board.geojson] [--grid-um 100] [--source NAME]
                                       [--power 0.5] [--png docs/heat-board.png]
"""

import argparse
import json
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.path import Path  # noqa: E402
from skfem import Basis, BilinearForm, ElementTriP0, ElementTriP1, LinearForm, MeshTri, asm, condense, solve  # noqa: E402
from skfem.helpers import dot, grad  # noqa: E402

import mortonmesh as mm  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
K_CU, T_CU = 400.0, 35e-6  # W/m·K, m
K_FR4, T_FR4 = 0.3, 1.6e-3
H_AIR, T_AIR = 10.0, 25.0  # W/m²·K per face, °C


def feature_triangles(layout, name, centroids):
    """Triangles whose centroid lies in the named feature's polygons (holes excluded)."""
    feats = [f for f in layout["features"] if f.get("properties", {}).get("name") == name]
    if not feats:
        names = sorted(f.get("properties", {}).get("name", "") for f in layout["features"])
        raise SystemExit(f"no feature named {name!r}; features: {', '.join(names)}")
    g = feats[0]["geometry"]
    polygons = g["coordinates"] if g["type"] == "MultiPolygon" else [g["coordinates"]]
    inside = np.zeros(len(centroids), dtype=bool)
    for rings in polygons:
        here = Path(np.asarray(rings[0], float)).contains_points(centroids)
        for hole in rings[1:]:
            here &= ~Path(np.asarray(hole, float)).contains_points(centroids)
        inside |= here
    return inside


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("board", nargs="?", default=str(HERE / "aioc_k1_fcu_100um.geojson"))
    ap.add_argument("--grid-um", type=float, default=100.0, help="grid unit in µm (the sample: 100)")
    ap.add_argument("--source", default="/VBUS", help="the feature that dissipates --power")
    ap.add_argument("--power", type=float, default=0.5, help="watts")
    ap.add_argument("--png", default=str(HERE.parent / "heat-board.png"))
    args = ap.parse_args()

    t0 = time.perf_counter()
    m = mm.mesh(args.board)
    t_mesh = time.perf_counter() - t0
    unit = args.grid_um * 1e-6  # metres per grid unit
    xy = m.vertices.astype(np.float64) * unit  # (V, 2); the mesh arrays are views, this is the one copy
    mesh = MeshTri(np.ascontiguousarray(xy.T), np.ascontiguousarray(m.triangles.T, dtype=np.int64))
    basis = Basis(mesh, ElementTriP1())
    basis0 = basis.with_element(ElementTriP0())

    copper = m.regions >= 1
    kt = K_FR4 * T_FR4 + copper * K_CU * T_CU  # W/K per triangle
    layout = json.loads(pathlib.Path(args.board).read_text())
    centroids = m.vertices[m.triangles].mean(axis=1)
    src = feature_triangles(layout, args.source, centroids) & copper
    p = mesh.p[:, mesh.t]
    area = 0.5 * np.abs((p[0, 1] - p[0, 0]) * (p[1, 2] - p[1, 0]) - (p[0, 2] - p[0, 0]) * (p[1, 1] - p[1, 0]))
    q = np.where(src, args.power / area[src].sum(), 0.0)  # W/m²

    @BilinearForm
    def conduction(u, v, w):
        return w.kt * dot(grad(u), grad(v)) + 2 * H_AIR * u * v

    @LinearForm
    def source(v, w):
        return w.q * v

    K = asm(conduction, basis, kt=basis0.interpolate(kt))
    f = asm(source, basis, q=basis0.interpolate(q))
    border = np.unique(m.boundary_edges[m.boundary_tags == mm.BORDER_TAG])
    theta = solve(*condense(K, f, D=border))  # temperature rise over the air
    T = T_AIR + theta
    t_total = time.perf_counter() - t0

    hot = int(np.argmax(T))
    hx, hy = m.vertices[hot]
    tri = int(m.locate([[hx, hy]])[0])
    print(
        f"{pathlib.Path(args.board).name}: {len(m.vertices)} vertices, {len(m.triangles)} triangles "
        f"(mesh {t_mesh * 1e3:.0f} ms, total {t_total:.2f} s); {args.power} W in {args.source!r}"
    )
    print(
        f"hot spot: {T[hot]:.2f} °C at ({hx * unit * 1e3:.1f} mm, {hy * unit * 1e3:.1f} mm), "
        f"triangle {tri}, region {int(m.regions[tri])}; border held at {T_AIR} °C; "
        f"mean {T.mean():.2f} °C"
    )

    span = m.vertices.max(axis=0).astype(float) - m.vertices.min(axis=0)
    fig, ax = plt.subplots(figsize=(min(10.0, 2.2 + 5.0 * span[0] / max(span[1], 1.0)), 6.2), dpi=100)
    mm_xy = xy * 1e3
    tpc = ax.tripcolor(mm_xy[:, 0], mm_xy[:, 1], m.triangles, T, shading="gouraud", cmap="inferno")
    copper_edges = m.boundary_edges[m.boundary_tags != mm.BORDER_TAG]
    ax.add_collection(LineCollection(mm_xy[copper_edges], colors="white", linewidths=0.25, alpha=0.5))
    ax.plot([hx * unit * 1e3], [hy * unit * 1e3], "c+", markersize=12)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    edge = "board outline" if "domain" in layout else "square's border"
    ax.set_title(f"{args.power} W in {args.source}: hot spot {T[hot]:.1f} °C\n35 µm Cu on 1.6 mm FR4, {edge} at {T_AIR:.0f} °C", fontsize=10)
    fig.colorbar(tpc, ax=ax, label="temperature (°C)", shrink=0.85)
    fig.tight_layout()
    fig.savefig(args.png)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
