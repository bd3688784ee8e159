//! The input reader and validator (SPEC, "Input file" and "Bad input"): one test per error
//! kind, the real boards, the board generator, a brute-force oracle for the geometric checks,
//! mutated documents (never a panic), and the 10^5-component timing (ignored; run it with
//! `cargo test --release --test input_errors -- --ignored --nocapture`).

use std::collections::HashSet;
use std::path::Path;
use std::time::Instant;

use mortonmesh::{
    board, parse_geojson, parse_layout, read_layout, validate_layout, Feature, InputError,
    InputErrorKind as K, Layout, Point, Polygon,
};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Helpers.

/// A FeatureCollection of size `size` with the given features (JSON texts).
fn doc(size: &str, features: &[String]) -> String {
    format!(
        r#"{{"type": "FeatureCollection", "size": {size}, "features": [{}]}}"#,
        features.join(", ")
    )
}

/// A feature named `name` with material 1 and the given geometry (JSON text).
fn feat(name: &str, geometry: &str) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"name": "{name}", "material": 1}}, "geometry": {geometry}}}"#
    )
}

/// A Polygon geometry from rings given as coordinate lists (closed here).
fn poly(rings: &[&[[i64; 2]]]) -> String {
    format!(
        r#"{{"type": "Polygon", "coordinates": {}}}"#,
        rings_json(rings)
    )
}

fn multi(polys: &[&[&[[i64; 2]]]]) -> String {
    let ps: Vec<String> = polys.iter().map(|p| rings_json(p)).collect();
    format!(
        r#"{{"type": "MultiPolygon", "coordinates": [{}]}}"#,
        ps.join(", ")
    )
}

fn rings_json(rings: &[&[[i64; 2]]]) -> String {
    let rs: Vec<String> = rings
        .iter()
        .map(|r| {
            let mut ps: Vec<String> = r.iter().map(|p| format!("[{}, {}]", p[0], p[1])).collect();
            ps.push(format!("[{}, {}]", r[0][0], r[0][1]));
            format!("[{}]", ps.join(", "))
        })
        .collect();
    format!("[{}]", rs.join(", "))
}

fn rect(x0: i64, y0: i64, x1: i64, y1: i64) -> [[i64; 2]; 4] {
    [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

/// A valid document: feature 0 "pad" (a square), the test features after it.
fn with_pad(size: &str, more: &[String]) -> String {
    let mut fs = vec![feat("pad", &poly(&[&rect(0, 0, 2, 2)]))];
    fs.extend_from_slice(more);
    doc(size, &fs)
}

/// Parses `text`, expecting an error of `kind`; checks the message is one line and contains
/// each of `needles`.
fn expect(text: &str, kind: K, needles: &[&str]) -> InputError {
    let err = match parse_layout(text) {
        Ok(_) => panic!("expected {kind:?}, got Ok for {text}"),
        Err(e) => e,
    };
    let msg = err.to_string();
    assert_eq!(err.kind(), kind, "wrong kind; message: {msg}");
    assert!(!msg.contains('\n'), "message has a line break: {msg}");
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
    eprintln!("{kind:?}: {msg}");
    err
}

fn ok(text: &str) -> Layout {
    match parse_layout(text) {
        Ok(l) => l,
        Err(e) => panic!("expected Ok, got {e} for {text}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Document structure.

#[test]
fn malformed_json_has_line_and_column() {
    let e = expect(
        "{\"type\": \"FeatureCollection\",\n \"size\": 4,, }",
        K::Json,
        &["line 2"],
    );
    assert_eq!(e.line_column().map(|(l, _)| l), Some(2));
    expect("", K::Json, &["malformed JSON"]);
    expect(r#"{"type": "FeatureCollection"} trailing"#, K::Json, &[]);
    // A number beyond f64 is a JSON error, not a panic.
    expect(
        &with_pad(
            "4",
            &[feat(
                "n",
                &poly(&[&rect(0, 0, 1, 1)]).replace("[1, 1]", "[1e400, 1]"),
            )],
        ),
        K::Json,
        &[],
    );
}

#[test]
fn deep_nesting_is_an_error_not_an_overflow() {
    for depth in [200, 10_000, 1_000_000] {
        let text = "[".repeat(depth);
        expect(&text, K::Json, &["recursion limit"]);
        let text = format!("{}{}", "[".repeat(depth), "]".repeat(depth));
        expect(&text, K::Json, &["recursion limit"]);
        let text = "{\"a\":".repeat(depth);
        expect(&text, K::Json, &[]);
        // Deep nesting inside the coordinates.
        let text = format!(
            r#"{{"type": "FeatureCollection", "size": 4, "features": [{{"type": "Feature", "geometry": {{"type": "Polygon", "coordinates": {}0{}}}}}]}}"#,
            "[".repeat(depth),
            "]".repeat(depth)
        );
        expect(&text, K::Json, &["recursion limit"]);
    }
}

#[test]
fn top_level_not_an_object() {
    expect("[1, 2]", K::NotAnObject, &["an array"]);
    expect("42", K::NotAnObject, &["a number"]);
    expect("null", K::NotAnObject, &[]);
}

#[test]
fn top_level_not_a_feature_collection() {
    expect(
        r#"{"size": 4, "features": []}"#,
        K::NotAFeatureCollection,
        &["no \"type\""],
    );
    expect(
        r#"{"type": "Feature", "size": 4, "features": []}"#,
        K::NotAFeatureCollection,
        &["\"Feature\""],
    );
    expect(
        r#"{"type": 7, "size": 4, "features": []}"#,
        K::NotAFeatureCollection,
        &["a number"],
    );
}

#[test]
fn size_missing() {
    expect(
        r#"{"type": "FeatureCollection", "features": []}"#,
        K::SizeMissing,
        &["\"size\""],
    );
}

#[test]
fn size_not_integer() {
    for s in ["1.5", "\"1024\"", "null", "[4]", "1024.5", "1e-3"] {
        expect(&doc(s, &[]), K::SizeNotInteger, &["\"size\""]);
    }
}

#[test]
fn size_not_power_of_two() {
    for s in [
        "0",
        "1000",
        "-4",
        "3",
        "6.0",
        "1e30",
        "-1e300",
        "123456789012345678901234567890",
    ] {
        expect(&doc(s, &[]), K::SizeNotPowerOfTwo, &["power of two"]);
    }
}

#[test]
fn size_too_deep() {
    // 2^30, 2^40, 2^63, 2^64 (beyond u64: a float), 2^100.
    for s in [
        "1073741824",
        "1099511627776",
        "9223372036854775808",
        "18446744073709551616",
    ] {
        expect(&doc(s, &[]), K::SizeTooDeep, &["deeper", "2^29"]);
    }
}

#[test]
fn sizes_accepted() {
    assert_eq!(ok(&doc("1", &[])).size(), 1);
    assert_eq!(ok(&doc("1024.0", &[])).size(), 1024);
    assert_eq!(ok(&doc("1.024e3", &[])).size(), 1024);
    assert_eq!(ok(&doc("536870912", &[])).size(), 1 << 29);
}

#[test]
fn features_missing_or_not_array() {
    expect(
        r#"{"type": "FeatureCollection", "size": 4}"#,
        K::FeaturesMissing,
        &["\"features\""],
    );
    expect(
        r#"{"type": "FeatureCollection", "size": 4, "features": {}}"#,
        K::FeaturesNotArray,
        &["an object"],
    );
    expect(
        r#"{"type": "FeatureCollection", "size": 4, "features": null}"#,
        K::FeaturesNotArray,
        &["null"],
    );
}

#[test]
fn feature_not_object() {
    expect(
        &with_pad("4", &["17".into()]),
        K::FeatureNotObject,
        &["feature 1", "a number"],
    );
}

#[test]
fn not_a_feature() {
    let g = poly(&[&rect(0, 0, 1, 1)]);
    expect(
        &with_pad("4", &[format!(r#"{{"geometry": {g}}}"#)]),
        K::NotAFeature,
        &["feature 1", "no \"type\""],
    );
    expect(
        &with_pad("4", &[format!(r#"{{"type": "Polygon", "geometry": {g}}}"#)]),
        K::NotAFeature,
        &["feature 1", "\"Polygon\""],
    );
}

#[test]
fn properties_not_object() {
    let g = poly(&[&rect(3, 3, 4, 4)]);
    expect(
        &with_pad(
            "4",
            &[format!(
                r#"{{"type": "Feature", "properties": [1], "geometry": {g}}}"#
            )],
        ),
        K::PropertiesNotObject,
        &["feature 1", "an array"],
    );
}

#[test]
fn name_not_string() {
    let g = poly(&[&rect(3, 3, 4, 4)]);
    expect(
        &with_pad(
            "4",
            &[format!(
                r#"{{"type": "Feature", "properties": {{"name": 5}}, "geometry": {g}}}"#
            )],
        ),
        K::NameNotString,
        &["feature 1", "\"name\"", "a number"],
    );
}

#[test]
fn bad_material() {
    let g = poly(&[&rect(3, 3, 4, 4)]);
    for m in [
        "0",
        "-1",
        "1.5",
        "\"1\"",
        "true",
        "4294967296",
        "1e30",
        "[]",
    ] {
        let f = format!(
            r#"{{"type": "Feature", "properties": {{"name": "m", "material": {m}}}, "geometry": {g}}}"#
        );
        expect(
            &with_pad("4", &[f]),
            K::BadMaterial,
            &["feature 1 \"m\"", "\"material\""],
        );
    }
}

#[test]
fn properties_defaults_and_extra_members() {
    let g = poly(&[&rect(3, 3, 4, 4)]);
    let fs = [
        // No properties: name "", material = 1-based index.
        format!(r#"{{"type": "Feature", "geometry": {g}}}"#),
    ];
    let l = ok(&with_pad("4", &fs));
    assert_eq!(l.features()[1].name, "");
    assert_eq!(l.features()[1].material, 2);
    let g2 = poly(&[&rect(0, 3, 1, 4)]);
    let text = doc(
        "4",
        &[
            format!(r#"{{"type": "Feature", "id": 9, "bbox": [0, 0, 1, 1], "properties": {{"name": null, "material": null, "net": "GND", "layer": {{"a": [1, 2]}}}}, "geometry": {g}}}"#),
            format!(r#"{{"type": "Feature", "properties": {{"name": "x", "material": 7.0}}, "geometry": {g2}}}"#),
            format!(r#"{{"type": "Feature", "properties": null, "geometry": {}}}"#, poly(&[&rect(0, 0, 1, 1)])),
        ],
    )
    .replace(r#""size": 4"#, r#""size": 4, "crs": null, "name": "board""#);
    let l = ok(&text);
    assert_eq!(l.features()[0].name, "");
    assert_eq!(l.features()[0].material, 1);
    assert_eq!(l.features()[1].material, 7);
    assert_eq!(l.features()[2].material, 3);
    // Coordinates written as floats with integer values are accepted.
    let l = ok(&doc(
        "4",
        &[feat(
            "f",
            r#"{"type": "Polygon", "coordinates": [[[0.0, 0], [2e0, 0], [2, 2.0], [0, 2], [-0.0, 0]]]}"#,
        )],
    ));
    assert_eq!(
        l.features()[0].polygons[0].rings[0],
        vec![[0, 0], [2, 0], [2, 2], [0, 2]]
    );
}

#[test]
fn geometry_missing() {
    expect(
        &with_pad(
            "4",
            &[r#"{"type": "Feature", "properties": {"name": "g"}}"#.into()],
        ),
        K::GeometryMissing,
        &["feature 1 \"g\""],
    );
    expect(
        &with_pad(
            "4",
            &[r#"{"type": "Feature", "properties": {"name": "g"}, "geometry": null}"#.into()],
        ),
        K::GeometryMissing,
        &["feature 1 \"g\""],
    );
}

#[test]
fn unsupported_geometry() {
    for g in [
        r#"{"type": "Point", "coordinates": [1, 1]}"#,
        r#"{"type": "LineString", "coordinates": [[1, 1], [2, 2]]}"#,
        r#"{"type": "GeometryCollection", "geometries": []}"#,
        r#"{"coordinates": []}"#,
        r#"[1, 2]"#,
        r#""Polygon""#,
    ] {
        expect(
            &with_pad("4", &[feat("g", g)]),
            K::UnsupportedGeometry,
            &["feature 1 \"g\""],
        );
    }
}

#[test]
fn coordinates_malformed() {
    let cases = [
        (r#"{"type": "Polygon"}"#, "no \"coordinates\""),
        (r#"{"type": "Polygon", "coordinates": 5}"#, "a number"),
        (r#"{"type": "Polygon", "coordinates": []}"#, "no rings"),
        (
            r#"{"type": "MultiPolygon", "coordinates": []}"#,
            "no polygons",
        ),
        (
            r#"{"type": "MultiPolygon", "coordinates": {}}"#,
            "an object",
        ),
        // Polygon nesting under MultiPolygon: positions where rings should be.
        (
            r#"{"type": "MultiPolygon", "coordinates": [[[3, 3], [4, 3], [4, 4], [3, 3]]]}"#,
            "polygon 0, ring 0 (outer), position 0",
        ),
        // MultiPolygon nesting under Polygon: rings where positions should be.
        (
            r#"{"type": "Polygon", "coordinates": [[[[3, 3], [4, 3], [4, 4], [3, 3]]]]}"#,
            "position 0",
        ),
        (r#"{"type": "Polygon", "coordinates": [5]}"#, "ring 0"),
        (
            r#"{"type": "Polygon", "coordinates": [[[3, 3], [4, "3"], [4, 4], [3, 3]]]}"#,
            "a string",
        ),
        (
            r#"{"type": "Polygon", "coordinates": [[[3, 3], [4, null], [4, 4], [3, 3]]]}"#,
            "null",
        ),
    ];
    for (g, needle) in cases {
        expect(
            &with_pad("4", &[feat("c", g)]),
            K::CoordinatesMalformed,
            &["feature 1 \"c\"", needle],
        );
    }
}

#[test]
fn ring_too_short() {
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3], [4, 4], [3, 3]]]}"#;
    expect(
        &with_pad("4", &[feat("r", g)]),
        K::RingTooShort,
        &["feature 1 \"r\"", "ring 0", "3 position"],
    );
    let g = r#"{"type": "Polygon", "coordinates": [[]]}"#;
    expect(
        &with_pad("4", &[feat("r", g)]),
        K::RingTooShort,
        &["ring 0"],
    );
    // In a hole.
    let g = r#"{"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 4], [0, 0]], [[1, 1], [1, 1]]]}"#;
    expect(
        &doc("4", &[feat("r", g)]),
        K::RingTooShort,
        &["feature 0 \"r\"", "ring 1 (hole)"],
    );
}

#[test]
fn ring_not_closed() {
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3], [4, 3], [4, 4], [3, 4]]]}"#;
    expect(
        &with_pad("4", &[feat("o", g)]),
        K::RingNotClosed,
        &["feature 1 \"o\"", "polygon 0", "ring 0", "[3, 3]", "[3, 4]"],
    );
}

#[test]
fn position_too_short() {
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3], [4], [4, 4], [3, 3]]]}"#;
    expect(
        &with_pad("4", &[feat("p", g)]),
        K::PositionTooShort,
        &["feature 1 \"p\"", "ring 0", "position 1"],
    );
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3], [], [4, 4], [3, 3]]]}"#;
    expect(
        &with_pad("4", &[feat("p", g)]),
        K::PositionTooShort,
        &["position 1"],
    );
}

#[test]
fn third_coordinate_rejected() {
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3, 0], [4, 3, 0], [4, 4, 0], [3, 3, 0]]]}"#;
    expect(
        &with_pad("4", &[feat("z", g)]),
        K::ExtraCoordinate,
        &["feature 1 \"z\"", "position 0", "altitude"],
    );
}

#[test]
fn coordinate_not_integer() {
    let g = r#"{"type": "Polygon", "coordinates": [[[3, 3], [4, 3], [4, 3.5], [3, 3]]]}"#;
    expect(
        &with_pad("4", &[feat("i", g)]),
        K::CoordinateNotInteger,
        &["feature 1 \"i\"", "position 2", "3.5"],
    );
}

#[test]
fn coordinate_negative() {
    for v in ["-1", "-1e30", "-9223372036854775809", "-0.5e1"] {
        let g = format!(
            r#"{{"type": "Polygon", "coordinates": [[[3, 3], [{v}, 3], [4, 4], [3, 3]]]}}"#
        );
        expect(
            &with_pad("4", &[feat("n", &g)]),
            K::CoordinateNegative,
            &["feature 1 \"n\"", "position 1", "negative"],
        );
    }
}

#[test]
fn coordinate_too_large() {
    for v in [
        "5",
        "4.000000001e0",
        "1e30",
        "1e308",
        "1000000000000000000000000000000",
        "18446744073709551615",
        "9223372036854775807",
    ] {
        if v == "4.000000001e0" {
            // Not an integer: that rule comes first.
            let g = format!(
                r#"{{"type": "Polygon", "coordinates": [[[3, 3], [{v}, 3], [4, 4], [3, 3]]]}}"#
            );
            expect(
                &with_pad("4", &[feat("l", &g)]),
                K::CoordinateNotInteger,
                &[],
            );
            continue;
        }
        let g = format!(
            r#"{{"type": "Polygon", "coordinates": [[[3, 3], [{v}, 3], [4, 4], [3, 3]]]}}"#
        );
        expect(
            &with_pad("4", &[feat("l", &g)]),
            K::CoordinateTooLarge,
            &["feature 1 \"l\"", "position 1", "exceeds size 4"],
        );
    }
    // On the border is fine.
    ok(&with_pad("4", &[feat("b", &poly(&[&rect(3, 3, 4, 4)]))]));
}

#[test]
fn zero_length_edge() {
    let g = r#"{"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 0], [4, 4], [0, 0]]]}"#;
    expect(
        &doc("4", &[feat("z", g)]),
        K::ZeroLengthEdge,
        &["feature 0 \"z\"", "ring 0", "edge 1", "positions 1 and 2"],
    );
    // The repeated closing position counted twice.
    let g = r#"{"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 4], [0, 0], [0, 0]]]}"#;
    expect(&doc("4", &[feat("z", g)]), K::ZeroLengthEdge, &["edge 3"]);
}

#[test]
fn not_octilinear() {
    let g = r#"{"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [3, 2], [0, 0]]]}"#;
    expect(
        &doc("4", &[feat("o", g)]),
        K::NotOctilinear,
        &["feature 0 \"o\"", "ring 0", "edge 1", "[4, 0]-[3, 2]"],
    );
}

// ---------------------------------------------------------------------------------------------
// Geometry.

#[test]
fn self_intersection() {
    // A bow tie: edges 0 and 2 cross at (6, 6).
    let bow: &[[i64; 2]] = &[[4, 4], [8, 8], [8, 4], [4, 8]];
    let e = expect(
        &with_pad("8", &[feat("bow", &poly(&[bow]))]),
        K::SelfIntersection,
        &[
            "feature 1 \"bow\"",
            "polygon 0",
            "ring 0",
            "edge 0",
            "edge 2",
            "(6, 6)",
        ],
    );
    assert_eq!(e.site().map(|s| s.feature), Some(1));
    // Diagonals crossing at a half-integer point.
    let bow: &[[i64; 2]] = &[[0, 0], [1, 1], [1, 0], [0, 1]];
    expect(
        &doc("8", &[feat("b", &poly(&[bow]))]),
        K::SelfIntersection,
        &["(0.5, 0.5)"],
    );
    // Touching itself at a vertex (a figure 8 through (2, 2)).
    let eight: &[[i64; 2]] = &[
        [0, 0],
        [2, 0],
        [2, 2],
        [4, 2],
        [4, 4],
        [2, 4],
        [2, 2],
        [0, 2],
    ];
    expect(
        &doc("8", &[feat("eight", &poly(&[eight]))]),
        K::SelfIntersection,
        &["feature 0 \"eight\"", "(2, 2)"],
    );
    // A vertex on another edge: the notch's tip (2, 0) touches edge 0.
    let t: &[[i64; 2]] = &[
        [0, 0],
        [4, 0],
        [4, 4],
        [3, 4],
        [3, 1],
        [2, 0],
        [1, 1],
        [1, 4],
        [0, 4],
    ];
    expect(
        &doc("8", &[feat("t", &poly(&[t]))]),
        K::SelfIntersection,
        &["feature 0 \"t\"", "edge 0", "(2, 0)"],
    );
    // A spike back along itself, touching edge 0.
    let spike: &[[i64; 2]] = &[[0, 0], [4, 0], [4, 4], [2, 4], [2, 0], [2, 2], [0, 2]];
    expect(
        &doc("8", &[feat("s", &poly(&[spike]))]),
        K::SelfIntersection,
        &["feature 0 \"s\""],
    );
    // Consecutive edges folding back onto each other.
    let fold: &[[i64; 2]] = &[[0, 0], [4, 0], [2, 0], [2, 2], [0, 2]];
    expect(
        &doc("8", &[feat("fold", &poly(&[fold]))]),
        K::SelfIntersection,
        &["feature 0 \"fold\"", "edge 0", "edge 1"],
    );
    // Three collinear vertices.
    let flat: &[[i64; 2]] = &[[0, 0], [2, 0], [1, 0]];
    expect(
        &doc("8", &[feat("flat", &poly(&[flat]))]),
        K::SelfIntersection,
        &["feature 0 \"flat\""],
    );
    // A hole that is not simple.
    let outer = rect(0, 0, 8, 8);
    let hole: &[[i64; 2]] = &[[1, 1], [3, 3], [3, 1], [1, 3]];
    expect(
        &doc("8", &[feat("h", &poly(&[&outer, hole]))]),
        K::SelfIntersection,
        &["ring 1 (hole)"],
    );
    // Collinear but straight through (a redundant vertex) is fine.
    ok(&doc(
        "8",
        &[feat(
            "ok",
            &poly(&[&[[0, 0], [2, 0], [4, 0], [4, 4], [0, 4]]]),
        )],
    ));
}

#[test]
fn hole_not_inside() {
    let outer = rect(0, 0, 4, 4);
    // Outside.
    expect(
        &with_pad(
            "8",
            &[feat("h", &poly(&[&rect(3, 3, 7, 7), &rect(5, 0, 6, 1)]))],
        ),
        K::HoleNotInside,
        &[
            "feature 1 \"h\"",
            "polygon 0",
            "ring 1 (hole)",
            "outer ring",
        ],
    );
    // Crossing the outer ring.
    expect(
        &doc("8", &[feat("h", &poly(&[&outer, &rect(1, 1, 6, 2)]))]),
        K::HoleNotInside,
        &["feature 0 \"h\"", "ring 0", "ring 1", "strictly inside"],
    );
    // Touching it at one point.
    expect(
        &doc(
            "8",
            &[feat(
                "h",
                &poly(&[&outer, &[[1, 1], [2, 0], [3, 1], [2, 2]]]),
            )],
        ),
        K::HoleNotInside,
        &["ring 1", "(2, 0)"],
    );
    // Along an edge.
    expect(
        &doc("8", &[feat("h", &poly(&[&outer, &rect(0, 1, 1, 2)]))]),
        K::HoleNotInside,
        &[],
    );
    // Holding the outer ring.
    expect(
        &doc(
            "8",
            &[feat("h", &poly(&[&rect(2, 2, 3, 3), &rect(1, 1, 5, 5)]))],
        ),
        K::HoleNotInside,
        &["ring 1"],
    );
}

#[test]
fn holes_overlap() {
    let outer = rect(0, 0, 8, 8);
    // Crossing.
    expect(
        &doc(
            "8",
            &[feat(
                "hh",
                &poly(&[&outer, &rect(1, 1, 4, 4), &rect(3, 3, 6, 6)]),
            )],
        ),
        K::HolesOverlap,
        &["feature 0 \"hh\"", "polygon 0", "ring 1", "ring 2"],
    );
    // Touching at a corner.
    expect(
        &doc(
            "8",
            &[feat(
                "hh",
                &poly(&[&outer, &rect(1, 1, 3, 3), &rect(3, 3, 5, 5)]),
            )],
        ),
        K::HolesOverlap,
        &["(3, 3)"],
    );
    // One inside the other.
    let e = expect(
        &doc(
            "8",
            &[feat(
                "hh",
                &poly(&[&outer, &rect(1, 1, 7, 7), &rect(2, 2, 3, 3)]),
            )],
        ),
        K::HolesOverlap,
        &["ring 2 (hole)", "inside ring 1"],
    );
    assert_eq!(e.other().and_then(|s| s.ring), Some(1));
}

/// A name, two rectangles, and a text the message must contain.
type Case = (&'static str, [[i64; 2]; 4], [[i64; 2]; 4], &'static str);

#[test]
fn components_intersect() {
    let cases: [Case; 4] = [
        ("overlap", rect(0, 0, 4, 4), rect(2, 2, 6, 6), ""),
        ("edge", rect(0, 0, 4, 4), rect(4, 0, 8, 4), ""),
        ("corner", rect(0, 0, 4, 4), rect(4, 4, 8, 8), "(4, 4)"),
        ("tee", rect(0, 0, 4, 4), rect(2, 4, 3, 8), ""),
    ];
    for (name, a, b, at) in cases {
        let text = doc("8", &[feat("a", &poly(&[&a])), feat(name, &poly(&[&b]))]);
        let e = expect(
            &text,
            K::ComponentsIntersect,
            &["feature 0 \"a\"", &format!("feature 1 {name:?}"), at],
        );
        let (s, o) = (e.site().expect("site"), e.other().expect("other"));
        assert_eq!((s.feature, o.feature), (0, 1));
        assert!(s.edge.is_some() && o.edge.is_some());
    }
    // Two polygons of one MultiPolygon touching at a point (a diagonal one).
    let d: &[[i64; 2]] = &[[4, 4], [6, 6], [4, 6]];
    let text = doc("8", &[feat("m", &multi(&[&[&rect(0, 0, 4, 4)], &[d]]))]);
    expect(
        &text,
        K::ComponentsIntersect,
        &[
            "feature 0 \"m\", polygon 0",
            "feature 0 \"m\", polygon 1",
            "(4, 4)",
        ],
    );
    // A component in a hole touching the hole's boundary.
    let text = doc(
        "8",
        &[
            feat("pour", &poly(&[&rect(0, 0, 8, 8), &rect(2, 2, 6, 6)])),
            feat("island", &poly(&[&rect(3, 3, 6, 5)])),
        ],
    );
    expect(
        &text,
        K::ComponentsIntersect,
        &[
            "feature 0 \"pour\"",
            "ring 1 (hole)",
            "feature 1 \"island\"",
        ],
    );
    // Far apart, one unit apart, on the border, in a hole: fine.
    ok(&doc(
        "8",
        &[
            feat("pour", &poly(&[&rect(0, 0, 8, 8), &rect(2, 2, 6, 6)])),
            feat("island", &poly(&[&rect(3, 3, 5, 5)])),
        ],
    ));
}

#[test]
fn component_inside_another() {
    let e = expect(
        &doc(
            "8",
            &[
                feat("big", &poly(&[&rect(0, 0, 8, 8)])),
                feat("small", &poly(&[&rect(2, 2, 3, 3)])),
            ],
        ),
        K::ComponentInside,
        &["feature 1 \"small\"", "feature 0 \"big\"", "inside"],
    );
    assert_eq!(
        (e.site().map(|s| s.feature), e.other().map(|s| s.feature)),
        (Some(1), Some(0))
    );
    // The big one listed second; and an island in the pour's material beside a hole.
    expect(
        &doc(
            "8",
            &[
                feat("small", &poly(&[&rect(6, 6, 7, 7)])),
                feat("pour", &poly(&[&rect(0, 0, 8, 8), &rect(2, 2, 4, 4)])),
            ],
        ),
        K::ComponentInside,
        &["feature 0 \"small\"", "feature 1 \"pour\""],
    );
    // Inside one hole of a MultiPolygon's polygon and in the material of another polygon.
    expect(
        &doc(
            "16",
            &[
                feat(
                    "m",
                    &multi(&[
                        &[&rect(0, 0, 8, 8), &rect(1, 1, 7, 7)],
                        &[&rect(2, 2, 6, 6)],
                    ]),
                ),
                feat("x", &poly(&[&rect(3, 3, 4, 4)])),
            ],
        ),
        K::ComponentInside,
        &["feature 1 \"x\"", "feature 0 \"m\", polygon 1"],
    );
    // Nested correctly (pour, hole, island, hole, island): fine.
    ok(&doc(
        "16",
        &[
            feat("pour", &poly(&[&rect(0, 0, 16, 16), &rect(1, 1, 15, 15)])),
            feat("ring", &poly(&[&rect(2, 2, 14, 14), &rect(3, 3, 13, 13)])),
            feat("dot", &poly(&[&rect(4, 4, 5, 5)])),
        ],
    ));
}

#[test]
fn names_are_escaped_and_shortened() {
    let long = "x".repeat(500);
    let text = doc(
        "8",
        &[
            feat("a\\nb", &poly(&[&rect(0, 0, 4, 4)])),
            feat(&long, &poly(&[&rect(2, 2, 6, 6)])),
        ],
    );
    let e = expect(&text, K::ComponentsIntersect, &["\"a\\nb\"", "..."]);
    assert!(e.to_string().len() < 400, "{e}");
}

// ---------------------------------------------------------------------------------------------
// Files.

#[test]
fn read_layout_errors_carry_the_file() {
    let missing = Path::new("/nonexistent/dir/board.geojson");
    let e = read_layout(missing).expect_err("missing file");
    assert_eq!(e.kind(), K::Io);
    assert_eq!(e.file(), Some(missing));
    assert!(
        e.to_string()
            .starts_with("/nonexistent/dir/board.geojson: "),
        "{e}"
    );
    let dir = std::env::temp_dir().join(format!("mortonmesh-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.geojson");
    std::fs::write(&bad, b"{\"type\": \"FeatureCollection\", \xff}").expect("write");
    let e = read_layout(&bad).expect_err("bad file");
    assert_eq!(e.kind(), K::Json);
    assert!(
        e.to_string().starts_with(&format!("{}: ", bad.display())),
        "{e}"
    );
    let good = dir.join("good.geojson");
    std::fs::write(&good, with_pad("4", &[])).expect("write");
    assert_eq!(read_layout(&good).expect("good file").features().len(), 1);
    let e = read_layout(&dir).expect_err("a directory");
    assert_eq!(e.kind(), K::Io);
    let _ = std::fs::remove_dir_all(&dir);
    let e = parse_layout("[]").expect_err("x").with_file("a/b.geojson");
    assert_eq!(
        e.to_string(),
        "a/b.geojson: the top level is an array, not a GeoJSON FeatureCollection object"
    );
}

const BOARDS: [&str; 5] = [
    "aioc_k1_fcu.geojson",
    "aioc_k1_fcu_100um.geojson",
    "corne_cherry_bcu.geojson",
    "corne_cherry_fcu.geojson",
    "tinyfpga_bx_fcu.geojson",
];

#[test]
fn real_boards_parse_and_validate() {
    for name in BOARDS {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/boards")).join(name);
        if !path.exists() {
            assert!(
                std::env::var("MORTONMESH_REQUIRE_SHARED").as_deref() != Ok("1"),
                "{} is missing and MORTONMESH_REQUIRE_SHARED=1",
                path.display()
            );
            eprintln!("note: {} is missing; skipped", path.display());
            continue;
        }
        let t = Instant::now();
        let layout = match read_layout(&path) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        };
        eprintln!(
            "{name}: {} features, {} edges, U = {}, read and validated in {:?}",
            layout.features().len(),
            layout.edge_count(),
            layout.size(),
            t.elapsed()
        );
        assert!(layout.edge_count() > 1000);
    }
}

#[test]
fn generated_boards_validate() {
    for (d, n, seed) in [
        (6, 10, 1),
        (8, 50, 2),
        (10, 100, 3),
        (10, 300, 4),
        (12, 1000, 5),
        (4, 3, 6),
        (0, 1, 7),
        (1, 5, 8),
    ] {
        let l = board(d, n, seed);
        if let Err(e) = validate_layout(&l) {
            panic!("board({d}, {n}, {seed}): {e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A brute-force oracle for the geometric rules, on random small layouts.

fn cross(o: Point, a: Point, b: Point) -> i128 {
    (a[0] - o[0]) as i128 * (b[1] - o[1]) as i128 - (a[1] - o[1]) as i128 * (b[0] - o[0]) as i128
}

fn on_seg(a: Point, b: Point, p: Point) -> bool {
    cross(a, b, p) == 0
        && a[0].min(b[0]) <= p[0]
        && p[0] <= a[0].max(b[0])
        && a[1].min(b[1]) <= p[1]
        && p[1] <= a[1].max(b[1])
}

fn meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (d1, d2) = (cross(a, b, c).signum(), cross(a, b, d).signum());
    let (d3, d4) = (cross(c, d, a).signum(), cross(c, d, b).signum());
    (d1 * d2 < 0 && d3 * d4 < 0)
        || on_seg(a, b, c)
        || on_seg(a, b, d)
        || on_seg(c, d, a)
        || on_seg(c, d, b)
}

/// p strictly inside ring r (p not on r): crossing number.
fn inside(p: Point, r: &[Point]) -> bool {
    let mut c = false;
    for i in 0..r.len() {
        let (a, b) = (r[i], r[(i + 1) % r.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) && (cross(a, b, p) > 0) == (b[1] > a[1]) {
            c = !c;
        }
    }
    c
}

/// The kinds of every violation, brute force; empty if valid.
fn oracle(l: &Layout) -> HashSet<K> {
    // (feature, polygon, ring, vertices)
    let mut rings: Vec<(usize, usize, usize, &[Point])> = Vec::new();
    for (fi, f) in l.features().iter().enumerate() {
        for (pi, p) in f.polygons.iter().enumerate() {
            for (ri, r) in p.rings.iter().enumerate() {
                rings.push((fi, pi, ri, r));
            }
        }
    }
    let mut kinds = HashSet::new();
    for (g, &(fg, pg, rg, r)) in rings.iter().enumerate() {
        for (h, &(fh, ph, rh, s)) in rings.iter().enumerate().skip(g) {
            for i in 0..r.len() {
                for j in 0..s.len() {
                    if g == h && j <= i {
                        continue;
                    }
                    let (a, b) = (r[i], r[(i + 1) % r.len()]);
                    let (c, d) = (s[j], s[(j + 1) % s.len()]);
                    if !meet(a, b, c, d) {
                        continue;
                    }
                    if g == h {
                        let n = r.len();
                        let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                        if adjacent {
                            // Shared vertex w; the others u, z: bad iff same direction from w.
                            let (w, u, z) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                            let sgn = |p: Point| [(p[0] - w[0]).signum(), (p[1] - w[1]).signum()];
                            if sgn(u) != sgn(z) {
                                continue;
                            }
                        }
                        kinds.insert(K::SelfIntersection);
                    } else if (fg, pg) == (fh, ph) {
                        kinds.insert(if rg == 0 || rh == 0 {
                            K::HoleNotInside
                        } else {
                            K::HolesOverlap
                        });
                    } else {
                        kinds.insert(K::ComponentsIntersect);
                    }
                }
            }
        }
    }
    if !kinds.is_empty() {
        return kinds;
    }
    for f in l.features() {
        for p in &f.polygons {
            for (hi, h) in p.rings.iter().enumerate().skip(1) {
                if !inside(h[0], &p.rings[0]) {
                    kinds.insert(K::HoleNotInside);
                }
                for (gi, g) in p.rings.iter().enumerate().skip(1) {
                    if gi != hi && inside(h[0], g) {
                        kinds.insert(K::HolesOverlap);
                    }
                }
            }
        }
    }
    let polys: Vec<(usize, usize, &Polygon)> = l
        .features()
        .iter()
        .enumerate()
        .flat_map(|(fi, f)| {
            f.polygons
                .iter()
                .enumerate()
                .map(move |(pi, p)| (fi, pi, p))
        })
        .collect();
    let material = |q: &Polygon, v: Point| {
        inside(v, &q.rings[0]) && !q.rings[1..].iter().any(|h| inside(v, h))
    };
    for &(fa, pa, a) in &polys {
        for &(fb, pb, b) in &polys {
            if (fa, pa) != (fb, pb) && a.rings.iter().any(|r| material(b, r[0])) {
                kinds.insert(K::ComponentInside);
            }
        }
    }
    kinds
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> i64 {
        (self.next() % n) as i64
    }
}

/// A random ring on [0, 16]²: a rectangle, a diamond, a right triangle, an octagon, or a random
/// octilinear walk closed by a diagonal and an axis step (often not simple).
fn random_ring(rng: &mut Rng, lo: i64, span: i64) -> Option<Vec<Point>> {
    let x = lo + rng.below(span as u64);
    let y = lo + rng.below(span as u64);
    let w = 1 + rng.below(span as u64 / 2 + 1);
    let h = 1 + rng.below(span as u64 / 2 + 1);
    let mut r: Vec<Point> = match rng.below(6) {
        0 | 1 => vec![[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
        2 => vec![
            [x, y + w],
            [x + w, y],
            [x + 2 * w, y + w],
            [x + w, y + 2 * w],
        ],
        3 => match rng.below(4) {
            0 => vec![[x, y], [x + w, y], [x, y + w]],
            1 => vec![[x, y], [x + w, y], [x + w, y + w]],
            2 => vec![[x, y], [x + w, y + w], [x, y + w]],
            _ => vec![[x + w, y], [x + w, y + w], [x, y + w]],
        },
        4 => {
            let c = 1 + rng.below(2);
            vec![
                [x + c, y],
                [x + c + w, y],
                [x + 2 * c + w, y + c],
                [x + 2 * c + w, y + c + h],
                [x + c + w, y + 2 * c + h],
                [x + c, y + 2 * c + h],
                [x, y + c + h],
                [x, y + c],
            ]
        }
        _ => {
            const DIRS: [[i64; 2]; 8] = [
                [1, 0],
                [1, 1],
                [0, 1],
                [-1, 1],
                [-1, 0],
                [-1, -1],
                [0, -1],
                [1, -1],
            ];
            let mut v = vec![[x, y]];
            for _ in 0..2 + rng.below(5) {
                let d = DIRS[rng.below(8) as usize];
                let k = 1 + rng.below(4);
                let p = v[v.len() - 1];
                v.push([p[0] + d[0] * k, p[1] + d[1] * k]);
            }
            let e = v[v.len() - 1];
            let (dx, dy) = (x - e[0], y - e[1]);
            let m = dx.abs().min(dy.abs());
            v.push([e[0] + dx.signum() * m, e[1] + dy.signum() * m]);
            v
        }
    };
    r.dedup();
    while r.len() > 1 && r.first() == r.last() {
        r.pop();
    }
    if r.len() < 3
        || r.iter()
            .any(|p| !(0..=16).contains(&p[0]) || !(0..=16).contains(&p[1]))
    {
        return None;
    }
    Some(r)
}

/// Up to `nf` features of up to `np` polygons with up to `nh` holes, on [0, 2^d]².
fn random_layout(rng: &mut Rng, [nf, np, nh]: [u64; 3], d: u32) -> Option<Layout> {
    let lim = 1i64 << d;
    let mut features = Vec::new();
    for fi in 0..1 + rng.below(nf) {
        let mut polygons = Vec::new();
        for _ in 0..1 + rng.below(np) {
            let outer = random_ring(rng, 0, lim * 3 / 4)?;
            let mut rings = vec![outer.clone()];
            for _ in 0..rng.below(nh + 1) {
                // Holes mostly inside the outer ring's box.
                let (x0, y0) = (
                    outer.iter().map(|p| p[0]).min()?,
                    outer.iter().map(|p| p[1]).min()?,
                );
                let x1 = outer.iter().map(|p| p[0]).max()?;
                let span = (x1 - x0).max(2);
                let h = random_ring(rng, x0.min(y0), span)?;
                rings.push(h);
            }
            polygons.push(Polygon { rings });
        }
        features.push(Feature {
            name: format!("f{fi}"),
            material: 1,
            polygons,
        });
    }
    Layout::new(d, features).ok()
}

#[test]
fn geometric_checks_agree_with_brute_force() {
    let mut rng = Rng(12345);
    let (mut valid, mut total) = (0, 0);
    let mut seen = HashSet::new();
    let cases = if cfg!(debug_assertions) {
        20_000
    } else {
        200_000
    };
    while total < cases {
        // Mostly crowded small layouts; every fourth one sparser, with more components.
        let l = if total % 4 == 3 {
            random_layout(&mut rng, [8, 3, 3], 5)
        } else {
            random_layout(&mut rng, [3, 2, 2], 4)
        };
        let Some(l) = l else {
            continue;
        };
        total += 1;
        let want = oracle(&l);
        match validate_layout(&l) {
            Ok(()) => {
                assert!(
                    want.is_empty(),
                    "validate_layout accepted a layout with {want:?}: {l:?}"
                );
                valid += 1;
            }
            Err(e) => {
                assert!(
                    want.contains(&e.kind()),
                    "validate_layout said {e} ({:?}); the oracle found {want:?}: {l:?}",
                    e.kind()
                );
                seen.insert(e.kind());
            }
        }
    }
    eprintln!("{total} random layouts, {valid} valid; kinds seen: {seen:?}");
    assert!(valid > total / 50, "too few valid cases: {valid}");
    assert_eq!(seen.len(), 5, "{seen:?}");
}

/// Random valid layouts built by nesting (pours with holes with islands), to exercise the
/// containment logic on valid inputs as well.
#[test]
fn nested_random_layouts_are_valid() {
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let mut features = Vec::new();
        // Concentric squares: ring k at inset 2k; even k outer rings, odd k their holes.
        let depth = 1 + rng.below(7) as usize;
        let mut polygons = Vec::new();
        let mut k = 0;
        while k < depth {
            let i = 2 * k as i64;
            let outer = rect(i, i, 32 - i, 32 - i).to_vec();
            let mut rings = vec![outer];
            if k + 1 < depth {
                let j = i + 1;
                rings.push(rect(j, j, 32 - j, 32 - j).to_vec());
            }
            polygons.push(Polygon { rings });
            k += 2;
        }
        let name = format!("n{}", rng.below(10));
        features.push(Feature {
            name,
            material: 1,
            polygons,
        });
        let l = Layout::new(5, features).expect("layout");
        assert!(oracle(&l).is_empty());
        validate_layout(&l).expect("nested squares are valid");
    }
}

// ---------------------------------------------------------------------------------------------
// Mutated documents: Ok or a typed error, never a panic.

fn base_docs() -> Vec<String> {
    vec![
        doc(
            "16",
            &[
                feat(
                    "pour",
                    &poly(&[
                        &rect(0, 0, 16, 16),
                        &rect(2, 2, 8, 8),
                        &rect(10, 10, 14, 14),
                    ]),
                ),
                feat("island", &poly(&[&rect(3, 3, 5, 5)])),
                feat(
                    "m",
                    &multi(&[
                        &[&rect(11, 11, 12, 12)],
                        &[&[[4, 10], [6, 12], [4, 14], [2, 12]]],
                    ]),
                ),
            ],
        ),
        doc(
            "8",
            &[format!(
                r#"{{"type": "Feature", "properties": {{"name": "x", "material": 3, "extra": [1, {{"a": null}}]}}, "geometry": {}}}"#,
                poly(&[&[[0, 0], [8, 0], [8, 8], [4, 4], [0, 8]]])
            )],
        ),
    ]
}

fn mutate(text: &str, ops: &[(u8, usize, u8)]) -> String {
    let mut b = text.as_bytes().to_vec();
    const NUMBERS: [&str; 10] = [
        "-1",
        "1.5",
        "1e30",
        "1e400",
        "-0",
        "99999999999999999999999",
        "3.0",
        "NaN",
        "2",
        "0",
    ];
    for &(op, at, v) in ops {
        if b.is_empty() {
            break;
        }
        let at = at % b.len();
        match op % 7 {
            0 => b[at] ^= 1 << (v % 8),
            1 => b.truncate(at),
            2 => {
                // Replace the number starting at or after `at`.
                if let Some(s) = (at..b.len()).find(|&i| b[i].is_ascii_digit()) {
                    let e = (s..b.len())
                        .find(|&i| !b[i].is_ascii_digit())
                        .unwrap_or(b.len());
                    let n = NUMBERS[v as usize % NUMBERS.len()];
                    b.splice(s..e, n.bytes());
                }
            }
            3 => {
                let end = (at + v as usize % 40).min(b.len());
                b.drain(at..end);
            }
            4 => {
                let n = 1 + v as usize * 40;
                b.splice(at..at, std::iter::repeat_n(b'[', n));
            }
            5 => {
                // Duplicate a chunk.
                let end = (at + v as usize % 60).min(b.len());
                let chunk: Vec<u8> = b[at..end].to_vec();
                b.splice(at..at, chunk);
            }
            _ => b[at] = b"{}[],:\"0-e."[v as usize % 11],
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_documents_never_panic(
        which in 0usize..2,
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..6),
    ) {
        let text = mutate(&base_docs()[which], &ops);
        match parse_layout(&text) {
            Ok(l) => prop_assert!(validate_layout(&l).is_ok()),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{:?}", msg);
            }
        }
        let _ = parse_geojson(&text);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_layout(&text);
    }

    #[test]
    fn random_json_never_panics(v in arb_json()) {
        let text = v.to_string();
        let _ = parse_layout(&text);
        let wrapped = format!(r#"{{"type": "FeatureCollection", "size": 8, "features": [{{"type": "Feature", "geometry": {{"type": "Polygon", "coordinates": {text}}}}}]}}"#);
        let _ = parse_layout(&wrapped);
    }
}

fn arb_json() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::Value;
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        (-3i64..20).prop_map(Value::from),
        any::<f64>().prop_map(Value::from),
        "[a-z]{0,4}".prop_map(Value::String),
    ];
    leaf.prop_recursive(6, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(
                "type|size|features|coordinates|geometry|properties|name|material",
                inner,
                0..4
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

// ---------------------------------------------------------------------------------------------
// Timing.

/// n unit-spaced 2 × 2 squares in rows, inside a pour's hole each `holes`-th square, plus the
/// pour (one feature per component, as a board has).
fn many_squares(n: usize, in_pour: bool) -> (Layout, String) {
    let side = ((n as f64).sqrt().ceil() as i64).max(1);
    let u_needed = 3 * side + 8;
    let d = 64 - (u_needed as u64).leading_zeros();
    let mut features = Vec::with_capacity(n + 1);
    let mut json = Vec::with_capacity(n + 1);
    for i in 0..n as i64 {
        let (x, y) = (4 + 3 * (i % side), 4 + 3 * (i / side));
        let r = rect(x, y, x + 2, y + 2);
        json.push(feat(&format!("s{i}"), &poly(&[&r])));
        features.push(Feature {
            name: format!("s{i}"),
            material: 1,
            polygons: vec![Polygon {
                rings: vec![r.to_vec()],
            }],
        });
    }
    if in_pour {
        // A pour around everything with one hole per square (1 unit of clearance).
        let u = 1i64 << d;
        let mut rings = vec![rect(0, 0, u, u).to_vec()];
        let mut jr = vec![rect(0, 0, u, u)];
        // One big hole around all the squares keeps the pour valid with ~n·4 edges elsewhere.
        let hole = rect(2, 2, 4 + 3 * side + 1, 4 + 3 * side + 1);
        rings.push(hole.to_vec());
        jr.push(hole);
        let jrs: Vec<&[[i64; 2]]> = jr.iter().map(|r| &r[..]).collect();
        json.push(feat("pour", &poly(&jrs)));
        features.push(Feature {
            name: "pour".into(),
            material: 1,
            polygons: vec![Polygon { rings }],
        });
    }
    let layout = Layout::new(d, features).expect("layout");
    let text = doc(&(1u64 << d).to_string(), &json);
    (layout, text)
}

/// A pour with n square holes, each holding a square island: the case that would make a
/// naive containment test quadratic.
fn pour_with_islands(n: usize) -> Layout {
    let side = ((n as f64).sqrt().ceil() as i64).max(1);
    let d = 64 - ((6 * side + 4) as u64).leading_zeros();
    let u = 1i64 << d;
    let mut rings = vec![rect(0, 0, u, u).to_vec()];
    let mut islands = Vec::with_capacity(n);
    for i in 0..n as i64 {
        let (x, y) = (2 + 6 * (i % side), 2 + 6 * (i / side));
        rings.push(rect(x, y, x + 5, y + 5).to_vec());
        islands.push(Polygon {
            rings: vec![rect(x + 1, y + 1, x + 4, y + 4).to_vec()],
        });
    }
    let features = vec![
        Feature {
            name: "pour".into(),
            material: 2,
            polygons: vec![Polygon { rings }],
        },
        Feature {
            name: "islands".into(),
            material: 1,
            polygons: islands,
        },
    ];
    Layout::new(d, features).expect("layout")
}

/// Long parallel traces (thin rectangles) across the board: bad for grid bucketing.
fn parallel_traces(n: usize, len: i64) -> Layout {
    let d = 64 - ((2 * n as i64 + len + 4) as u64).leading_zeros();
    let polygons = (0..n as i64)
        .map(|i| Polygon {
            rings: vec![rect(1, 1 + 2 * i, 1 + len, 2 + 2 * i).to_vec()],
        })
        .collect();
    Layout::new(
        d,
        vec![Feature {
            name: "bus".into(),
            material: 1,
            polygons,
        }],
    )
    .expect("layout")
}

#[test]
fn ten_thousand_components_validate() {
    let (l, text) = many_squares(10_000, true);
    validate_layout(&l).expect("valid");
    assert!(
        parse_layout(&text).expect("valid") == l,
        "parsed layout differs"
    );
    validate_layout(&pour_with_islands(2_000)).expect("valid");
    validate_layout(&parallel_traces(1_000, 1_000)).expect("valid");
}

#[test]
#[ignore = "timing: run in release mode with --ignored --nocapture"]
fn hundred_thousand_components_timing() {
    let (l, text) = many_squares(100_000, true);
    let t = Instant::now();
    validate_layout(&l).expect("valid");
    let tv = t.elapsed();
    let t = Instant::now();
    let parsed = parse_geojson(&text).expect("valid");
    let tp = t.elapsed();
    assert!(parsed == l, "parsed layout differs");
    let t = Instant::now();
    parse_layout(&text).expect("valid");
    let tf = t.elapsed();
    eprintln!(
        "1e5 squares + pour: {} edges, {} MB of JSON: validate_layout {tv:?}, parse_geojson {tp:?}, parse_layout {tf:?}",
        l.edge_count(),
        text.len() / 1_000_000
    );
    let l = pour_with_islands(100_000);
    let t = Instant::now();
    validate_layout(&l).expect("valid");
    eprintln!(
        "pour with 1e5 holes and 1e5 islands: {} edges: validate_layout {:?}",
        l.edge_count(),
        t.elapsed()
    );
    let l = parallel_traces(25_000, 50_000);
    let t = Instant::now();
    validate_layout(&l).expect("valid");
    eprintln!(
        "25_000 parallel traces 50_000 long: {} edges: validate_layout {:?}",
        l.edge_count(),
        t.elapsed()
    );
    // Invalid: the last square moved onto its neighbour.
    let (l2, _) = many_squares(100_000, false);
    let mut fs = l2.features().to_vec();
    let last = fs.len() - 1;
    let r = &mut fs[last].polygons[0].rings[0];
    for p in r.iter_mut() {
        p[0] -= 1;
    }
    let l2 = Layout::new(l2.size_log2(), fs).expect("layout");
    let t = Instant::now();
    let e = validate_layout(&l2).expect_err("touching");
    eprintln!("invalid 1e5 squares: {} in {:?}", e, t.elapsed());
    if !cfg!(debug_assertions) {
        assert!(tv.as_secs_f64() < 1.0, "validate_layout took {tv:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// The mesh domain (SPEC, "The mesh domain").

/// A document with the given features and `"domain": geometry`.
fn with_domain(size: &str, features: &[String], domain: &str) -> String {
    format!(
        r#"{{"type": "FeatureCollection", "size": {size}, "features": [{}], "domain": {domain}}}"#,
        features.join(", ")
    )
}

#[test]
fn domain_structure_and_ring_errors_name_the_domain() {
    let pad = feat("pad", &poly(&[&rect(4, 4, 6, 6)]));
    let f = std::slice::from_ref(&pad);
    expect(
        &with_domain("16", f, "3"),
        K::UnsupportedGeometry,
        &["\"domain\" is a number"],
    );
    expect(
        &with_domain("16", f, r#"{"type": "Point", "coordinates": [1, 1]}"#),
        K::UnsupportedGeometry,
        &["domain", "Point"],
    );
    expect(
        &with_domain("16", f, &poly(&[&rect(0, 0, 17, 8)])),
        K::CoordinateTooLarge,
        &["domain, polygon 0, ring 0 (outer), position 1"],
    );
    expect(
        &with_domain("16", f, &poly(&[&[[0, 0], [8, 0], [3, 9]]])),
        K::NotOctilinear,
        &["domain, polygon 0, ring 0"],
    );
    expect(
        &with_domain("16", f, &poly(&[&[[0, 0], [8, 8], [8, 0], [0, 8]]])),
        K::SelfIntersection,
        &["domain, polygon 0, ring 0"],
    );
    expect(
        &with_domain("16", f, &poly(&[&rect(0, 0, 10, 10), &rect(8, 8, 12, 12)])),
        K::HoleNotInside,
        &["domain, polygon 0"],
    );
    expect(
        &with_domain(
            "16",
            f,
            &poly(&[&rect(0, 0, 12, 12), &rect(1, 1, 3, 3), &rect(3, 1, 5, 3)]),
        ),
        K::HolesOverlap,
        &["domain, polygon 0"],
    );
    expect(
        &with_domain(
            "16",
            f,
            &multi(&[&[&rect(0, 0, 10, 10)], &[&rect(10, 0, 14, 4)]]),
        ),
        K::ComponentsIntersect,
        &["domain, polygon 0", "domain, polygon 1"],
    );
    expect(
        &with_domain(
            "16",
            f,
            &multi(&[&[&rect(0, 0, 10, 10)], &[&rect(2, 2, 3, 3)]]),
        ),
        K::ComponentInside,
        &["domain, polygon 1", "lies inside domain, polygon 0"],
    );
    // A domain without features, and one with null: fine.
    ok(&with_domain("16", &[], &poly(&[&rect(0, 0, 10, 10)])));
    assert!(ok(&with_domain("16", f, "null")).domain().is_none());
}

#[test]
fn features_must_lie_in_the_closed_domain() {
    let dom = poly(&[&rect(2, 2, 14, 12), &rect(6, 6, 9, 9)]);
    let f = |name: &str, g: String| feat(name, &g);
    // Touching the outline, running along it, around the cut-out: fine.
    ok(&with_domain(
        "16",
        &[
            f("along", poly(&[&rect(2, 2, 14, 3)])),
            f("corner", poly(&[&[[12, 12], [14, 10], [14, 12]]])),
            f("around", poly(&[&rect(5, 5, 10, 10), &rect(6, 6, 9, 9)])),
        ],
        &dom,
    ));
    // Crossing the outline, and crossing into the cut-out.
    let e = expect(
        &with_domain(
            "16",
            &[
                f("pad", poly(&[&rect(4, 3, 5, 4)])),
                f("over", poly(&[&rect(12, 4, 15, 6)])),
            ],
            &dom,
        ),
        K::CrossesDomain,
        &[
            "feature 1 \"over\"",
            "domain, polygon 0, ring 0 (outer), edge 1",
            "passes through its interior",
        ],
    );
    assert_eq!(e.site().map(|s| s.feature), Some(1));
    assert!(e.other().is_some_and(|s| s.domain));
    expect(
        &with_domain("16", &[f("dip", poly(&[&rect(7, 4, 8, 7)]))], &dom),
        K::CrossesDomain,
        &["feature 0 \"dip\"", "ring 1 (hole)"],
    );
    // Wholly outside, wholly in the cut-out, and a feature holding the cut-out as its interior.
    expect(
        &with_domain("16", &[f("off", poly(&[&rect(0, 13, 3, 15)]))], &dom),
        K::OutsideDomain,
        &["feature 0 \"off\"", "lies outside the domain"],
    );
    expect(
        &with_domain("16", &[f("in-hole", poly(&[&rect(7, 7, 8, 8)]))], &dom),
        K::OutsideDomain,
        &["in-hole"],
    );
    expect(
        &with_domain("16", &[f("cover", poly(&[&rect(6, 6, 9, 9)]))], &dom),
        K::OutsideDomain,
        &["cover"],
    );
    expect(
        &with_domain("16", &[f("lid", poly(&[&rect(5, 5, 10, 10)]))], &dom),
        K::CrossesDomain,
        &["lid"],
    );
    // Diagonals: a copper triangle along the chamfer is fine, one across it is not.
    let chamfer = poly(&[&[[0, 0], [10, 0], [14, 4], [14, 14], [0, 14]]]);
    ok(&with_domain(
        "16",
        &[f("t", poly(&[&[[8, 0], [10, 0], [12, 2], [10, 2]]]))],
        &chamfer,
    ));
    expect(
        &with_domain("16", &[f("x", poly(&[&rect(11, 0, 13, 2)]))], &chamfer),
        K::CrossesDomain,
        &["\"x\""],
    );
}
