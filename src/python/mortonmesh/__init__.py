"""Quadtree finite-element meshes of circuit-board layouts.

A layout is a set of disjoint octilinear polygons (with holes) on the integer grid of the
square Q = [0, U]^2, U a power of two, optionally with a board outline (the mesh domain).
The mesh is conforming, has only 45 and 90 degree angles, respects every input edge and is
fine near copper, coarse far from it (de Berg et al., Computational Geometry, ch. 14).

    import mortonmesh as mm
    m = mm.mesh("board.geojson")                 # or mesh_geojson(text), mesh_polygons(...)
    meshes, summary = mm.mesh_kicad("board.kicad_pcb", layers=["F.Cu", "B.Cu"])
    m.vertices, m.triangles, m.regions           # read-only numpy views, no copies
    m.boundary_edges[m.boundary_tags == mm.BORDER_TAG]   # the board's border
    m.locate([[10.5, 3.25]])                     # -> array([triangle index]) , -1 outside

Meshing releases the GIL and runs on all cores (``threads=N`` for a pool of N). Bad input
raises :class:`InputError` (a ValueError) with the command line's message; ``e.kind`` names
the rule broken (e.g. ``"NotOctilinear"``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from ._native import (
    BORDER_TAG,
    InputError,
    Mesh,
    MeshError,
    __version__,
    gen_board,
    tree,
)
from . import _native

__all__ = [
    "BORDER_TAG",
    "InputError",
    "Mesh",
    "MeshError",
    "__version__",
    "gen_board",
    "mesh",
    "mesh_geojson",
    "mesh_kicad",
    "mesh_polygons",
    "tree",
]


def mesh(
    path: Union[str, "os.PathLike[str]"], balance: str = "edge", threads: Optional[int] = None
) -> Mesh:
    """Reads, validates and meshes a GeoJSON layout file.

    ``balance`` is ``"edge"`` (the book's 2:1 balance) or ``"corner"``; ``threads`` None uses
    all cores. Raises :class:`InputError` for a bad layout (message prefixed with the file
    name, as the command line prints it) and OSError if the file cannot be read.
    """
    return _native.mesh(os.fspath(path), balance, threads)


def mesh_geojson(
    text: Union[str, bytes, Mapping[str, Any]], balance: str = "edge", threads: Optional[int] = None
) -> Mesh:
    """Parses, validates and meshes a GeoJSON layout given as text, UTF-8 bytes or a dict.

    A ``FeatureCollection`` with a top-level ``size`` (U) and Polygon / MultiPolygon features
    with ``properties.name`` and ``properties.material`` (see the project's SPEC). bytes are
    read in place; a str is encoded once; a dict is serialised with ``json.dumps`` first.
    """
    if isinstance(text, Mapping):
        text = json.dumps(text)
    return _native.mesh_geojson(text, balance, threads)


def mesh_kicad(
    path: Union[str, "os.PathLike[str]"],
    layers: Sequence[str] = ("F.Cu",),
    grid: str = "25um",
    nets: Sequence[str] = (),
    balance: str = "edge",
    threads: Optional[int] = None,
) -> tuple[dict[str, Mesh], str]:
    """Imports a KiCad board (``.kicad_pcb``, KiCad 4 to 10) and meshes its copper layers.

    Each layer becomes a layout on the ``grid`` (``"25um"``, ``"0.025mm"``, ``"1mil"``: one
    unit) with the board outline (Edge.Cuts) as its mesh domain, so the mesh covers exactly the
    board and its border edges (tag :data:`BORDER_TAG`) are the board's edge. ``nets`` keeps
    only those nets' copper (``*`` matches any characters). Returns the meshes by layer, in
    the order asked for, and the import summary the command line prints (nets merged, shapes
    approximated, copper left out). Raises :class:`InputError` for a bad board (``kind`` e.g.
    ``"UnknownLayer"``, ``"NoOutline"``, ``"BadGrid"``) and OSError if it cannot be read.
    """
    if isinstance(layers, str):
        layers = [layers]
    if isinstance(nets, str):
        nets = [nets]
    if len(set(layers)) != len(layers):
        raise ValueError(f"layers {list(layers)!r}: each layer once")
    pairs, summary = _native._mesh_kicad(
        os.fspath(path), list(layers), grid, list(nets), balance, threads
    )
    return dict(pairs), summary


def _ring(r: Any) -> np.ndarray:
    a = np.asarray(r)
    if a.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"a ring must be an (n, 2) array of integer points, not shape {a.shape}")
    if a.dtype.kind == "f":
        if not np.all(np.isfinite(a)) or not np.all(a == np.round(a)):
            raise ValueError("ring coordinates must be integers")
    elif a.dtype.kind not in "iu":
        raise ValueError(f"ring coordinates must be integers, not {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.int64)


def _polygons(polygons: Iterable[Sequence[Any]]) -> list:
    return [[_ring(r) for r in p] for p in polygons]


def mesh_polygons(
    size: int,
    features: Iterable[Mapping[str, Any]],
    domain: Optional[Iterable[Sequence[Any]]] = None,
    balance: str = "edge",
    threads: Optional[int] = None,
) -> Mesh:
    """Validates and meshes a layout given as integer rings, without GeoJSON.

    ``features``: dicts with ``"polygons"`` (a list of polygons, each a list of rings: the
    outer ring, then its holes; a ring an (n, 2) integer array or list of pairs, open or
    closed), and optionally ``"name"`` (default "") and ``"material"`` (>= 1; default the
    1-based index). ``domain``: the board outline as a list of polygons in the same form, or
    None for all of Q = [0, size]^2. The checks, InputError kinds and messages are those of
    :func:`mesh_geojson` for the same layout written as GeoJSON.
    """
    feats = [
        (str(f.get("name", "") or ""), f.get("material"), _polygons(f["polygons"]))
        for f in features
    ]
    dom = None if domain is None else _polygons(domain)
    return _native._mesh_polygons(size, feats, dom, balance, threads)
