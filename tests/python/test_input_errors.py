"""Every InputError kind reaches Python as mm.InputError (a ValueError) with the CLI's
message and a `kind` attribute; the kinds covered are checked against the Rust enum."""

import json
import re
import subprocess

import numpy as np
import pytest

import mortonmesh as mm

from conftest import ROOT


def fc(features, size=16, **top):
    return json.dumps({"type": "FeatureCollection", "size": size, **top, "features": features})


def feat(coords, kind="Polygon", name="f", material=1, **extra):
    props = {"name": name, "material": material}
    return {"type": "Feature", "properties": props, "geometry": {"type": kind, "coordinates": coords}, **extra}


def rect(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]


PAD = feat([rect(1, 1, 5, 3)], name="pad")

CASES = {
    "Json": "{",
    "NotAnObject": "[]",
    "NotAFeatureCollection": json.dumps({"type": "Feature"}),
    "SizeMissing": json.dumps({"type": "FeatureCollection", "features": []}),
    "SizeNotInteger": json.dumps({"type": "FeatureCollection", "size": 1.5, "features": []}),
    "SizeNotPowerOfTwo": fc([], size=12),
    "SizeTooDeep": fc([], size=2**30),
    "FeaturesMissing": json.dumps({"type": "FeatureCollection", "size": 8}),
    "FeaturesNotArray": json.dumps({"type": "FeatureCollection", "size": 8, "features": {}}),
    "FeatureNotObject": fc([1]),
    "NotAFeature": fc([{"type": "Point"}]),
    "PropertiesNotObject": fc([{"type": "Feature", "properties": 3, "geometry": None}]),
    "NameNotString": fc([{"type": "Feature", "properties": {"name": 3}, "geometry": None}]),
    "BadMaterial": fc([feat([rect(1, 1, 3, 3)], material=0)]),
    "GeometryMissing": fc([{"type": "Feature", "properties": {}}]),
    "UnsupportedGeometry": fc([feat([1, 1], kind="Point")]),
    "CoordinatesMalformed": fc([feat(3)]),
    "RingTooShort": fc([feat([[[0, 0], [2, 0], [0, 0]]])]),
    "RingNotClosed": fc([feat([[[0, 0], [2, 0], [2, 2], [0, 2]]])]),
    "PositionTooShort": fc([feat([[[0], [2, 0], [2, 2], [0, 0]]])]),
    "ExtraCoordinate": fc([feat([[[0, 0, 1], [2, 0], [2, 2], [0, 0]]])]),
    "CoordinateNotInteger": fc([feat([[[0, 0], [2.5, 0], [2, 2], [0, 0]]])]),
    "CoordinateNegative": fc([feat([[[0, 0], [-2, 0], [0, 2], [0, 0]]])]),
    "CoordinateTooLarge": fc([feat([rect(1, 1, 17, 3)])]),
    "ZeroLengthEdge": fc([feat([[[1, 1], [1, 1], [3, 1], [3, 3], [1, 1]]])]),
    "NotOctilinear": fc([feat([[[0, 0], [3, 1], [0, 4], [0, 0]]])]),
    "SelfIntersection": fc([feat([[[0, 0], [4, 4], [4, 0], [0, 4], [0, 0]]])]),
    "HoleNotInside": fc([feat([rect(1, 1, 5, 5), rect(4, 4, 8, 8)])]),
    "HolesOverlap": fc([feat([rect(1, 1, 9, 9), rect(2, 2, 5, 5), rect(4, 4, 7, 7)])]),
    "ComponentsIntersect": fc([PAD, feat([rect(4, 2, 8, 6)], name="over")]),
    "ComponentInside": fc([feat([rect(0, 0, 10, 10)], name="big"), feat([rect(2, 2, 4, 4)], name="in")]),
    "CrossesDomain": fc([PAD], domain={"type": "Polygon", "coordinates": [rect(4, 0, 16, 16)]}),
    "OutsideDomain": fc([PAD], domain={"type": "Polygon", "coordinates": [rect(8, 8, 16, 16)]}),
}


def rust_kinds():
    src = (ROOT / "src" / "layout" / "error.rs").read_text()
    body = src[src.index("pub enum InputErrorKind") :]
    body = body[: body.index("\n}")]
    return set(re.findall(r"^    ([A-Z][A-Za-z]+),$", body, re.M))


# Kinds only the KiCad importer raises (the Python package reads GeoJSON and rings only).
KICAD_ONLY = {
    "NotKicad", "SexprMalformed", "UnknownLayer", "NoOutline", "OutlineNotClosed", "BadGrid",
    "BoardTooLarge", "ImportInvariant",
}


def test_every_kind_is_covered():
    # Io is not a ValueError: a file that cannot be read raises OSError; NotUtf8 has its own
    # test (its input is not text). Both below.
    assert rust_kinds() - {"Io", "NotUtf8"} - KICAD_ONLY == set(CASES), (
        "add a case for each new InputErrorKind (or list it as KiCad-only)"
    )


@pytest.mark.parametrize("kind", sorted(CASES))
def test_kind_and_message_equal_the_cli(kind, cli, tmp):
    text = CASES[kind]
    path = tmp / f"{kind}.geojson"
    path.write_text(text)
    run = subprocess.run([str(cli), "check", str(path)], capture_output=True, text=True)
    assert run.returncode == 2
    cli_line = run.stderr.strip()
    with pytest.raises(mm.InputError) as e:
        mm.mesh_geojson(text)
    assert isinstance(e.value, ValueError)
    assert e.value.kind == kind
    assert f"{path}: {e.value}" == cli_line
    with pytest.raises(mm.InputError) as e:
        mm.mesh(path)
    assert e.value.kind == kind and str(e.value) == cli_line
    with pytest.raises(mm.InputError):
        mm.mesh_geojson(text.encode())


def test_unreadable_files_are_oserrors(cli, tmp):
    missing = tmp / "missing.geojson"
    run = subprocess.run([str(cli), "check", str(missing)], capture_output=True, text=True)
    with pytest.raises(OSError) as e:
        mm.mesh(missing)
    assert str(e.value) == run.stderr.strip()


def test_not_utf8_equals_the_cli(cli, tmp):
    data = b'{"type": "FeatureCollection", "size": 8, "features": [\xff]}'
    path = tmp / "latin1.geojson"
    path.write_bytes(data)
    run = subprocess.run([str(cli), "check", str(path)], capture_output=True, text=True)
    assert run.returncode == 2
    with pytest.raises(mm.InputError) as e:
        mm.mesh(path)
    assert e.value.kind == "NotUtf8" and str(e.value) == run.stderr.strip()
    with pytest.raises(mm.InputError) as e:
        mm.mesh_geojson(data)
    assert e.value.kind == "NotUtf8" and f"{path}: {e.value}" == run.stderr.strip()


# The geometric kinds through mesh_polygons: same kind and message as the GeoJSON.
POLYGON_CASES = {
    "SizeNotPowerOfTwo": (12, [], None),
    "BadMaterial": (16, [{"name": "f", "material": 0, "polygons": [[rect(1, 1, 3, 3)]]}], None),
    "RingTooShort": (16, [{"name": "f", "material": 1, "polygons": [[[[0, 0], [2, 0]]]]}], None),
    "CoordinateNegative": (16, [{"name": "f", "material": 1, "polygons": [[[[0, 0], [-2, 0], [0, 2]]]]}], None),
    "CoordinateTooLarge": (16, [{"name": "f", "material": 1, "polygons": [[rect(1, 1, 17, 3)]]}], None),
    "NotOctilinear": (16, [{"name": "f", "material": 1, "polygons": [[np.array([[0, 0], [3, 1], [0, 4]])]]}], None),
    "SelfIntersection": (16, [{"name": "f", "material": 1, "polygons": [[[[0, 0], [4, 4], [4, 0], [0, 4]]]]}], None),
    "ComponentsIntersect": (
        16,
        [{"name": "pad", "material": 1, "polygons": [[rect(1, 1, 5, 3)]]}, {"name": "over", "material": 1, "polygons": [[rect(4, 2, 8, 6)]]}],
        None,
    ),
    "OutsideDomain": (16, [{"name": "pad", "material": 1, "polygons": [[rect(1, 1, 5, 3)]]}], [[rect(8, 8, 16, 16)]]),
}


def as_geojson(size, features, domain):
    def closed(r):
        r = [list(map(int, p)) for p in np.asarray(r).tolist()]
        return r if len(r) > 1 and r[0] == r[-1] else r + r[:1]

    def multi(polys):
        return {"type": "MultiPolygon", "coordinates": [[closed(r) for r in p] for p in polys]}

    top = {"type": "FeatureCollection", "size": size}
    if domain is not None:
        top["domain"] = multi(domain)
    top["features"] = [
        {"type": "Feature", "properties": {"name": f["name"], "material": f["material"]}, "geometry": multi(f["polygons"])}
        for f in features
    ]
    return json.dumps(top)


@pytest.mark.parametrize("kind", sorted(POLYGON_CASES))
def test_mesh_polygons_errors_equal_geojson(kind):
    size, features, domain = POLYGON_CASES[kind]
    with pytest.raises(mm.InputError) as a:
        mm.mesh_polygons(size, features, domain=domain)
    with pytest.raises(mm.InputError) as b:
        mm.mesh_geojson(as_geojson(size, features, domain))
    assert a.value.kind == b.value.kind == kind
    assert str(a.value) == str(b.value)


def test_mesh_polygons_matches_geojson():
    features = [
        {"name": "pad", "material": 2, "polygons": [[np.array([[1, 1], [5, 1], [6, 2], [6, 3], [1, 3]])]]},
        {"name": "pour", "polygons": [[rect(8, 8, 15, 15), [[10, 10], [12, 10], [12, 12], [10, 12]]]]},
    ]
    domain = [[[[0, 0], [16, 0], [16, 16], [0, 16]]]]
    a = mm.mesh_polygons(16, features, domain=domain)
    features[1]["material"] = 2  # the 1-based index, as GeoJSON's default
    b = mm.mesh_geojson(as_geojson(16, features, domain))
    for name in ["vertices", "triangles", "regions", "boundary_edges", "boundary_tags"]:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.feature_names == ["pad", "pour"] and a.feature_materials == [2, 2]
    with pytest.raises(ValueError):
        mm.mesh_polygons(16, [{"polygons": [[[[0.5, 0], [2, 0], [2, 2]]]]}])
