//! GeoJSON to [`Layout`], checking the document's structure, each position and each edge.

use std::path::Path;

use serde_json::Number;

mod lean;

use lean::{Lean, Obj};

use crate::key::MAX_LEVEL;
use crate::layout::check::{check_ring_edges, validate_layout};
use crate::layout::error::{InputError, InputErrorKind as K, Site};
use crate::layout::geom::{Feature, Layout, Point, Polygon};

/// Parses a GeoJSON layout (SPEC, "Input file") and checks every rule of the specification:
/// [`parse_geojson`] followed by [`validate_layout`].
///
/// The document is a `FeatureCollection` with a foreign member `size` = U, a power of two
/// with `log2 U <= MAX_LEVEL`; each feature has a `Polygon` or `MultiPolygon` geometry whose
/// rings are closed (first position repeated last), and optional `properties` with a string
/// `name` (missing or null: the empty string) and an integer `material >= 1` (missing or null:
/// the feature's 1-based index). Other members anywhere are ignored; for a repeated member the
/// last one counts.
///
/// Numbers: a coordinate, `size` or `material` must have an integer value, however spelled:
/// `3`, `3.0` and `3e0` are all 3, `-0.0` is 0, but `1.5` is refused. Numbers too large for a
/// 64-bit float (say `1e400`) are a JSON error; huge but finite ones (`1e30`, or a 40-digit
/// integer) are read as floats and refused for being too large, without any work sized by
/// them. A position must have exactly two numbers: a third (an altitude, allowed by RFC 7946)
/// is refused with [`InputErrorKind::ExtraCoordinate`](super::InputErrorKind::ExtraCoordinate),
/// since a silently dropped altitude could hide a 3D file that is not a board layout.
/// An empty MultiPolygon, or a Polygon without rings, is refused as malformed.
///
/// Nesting deeper than 128 arrays or objects is a JSON error (serde_json's recursion limit), so
/// no document can overflow the stack. The first violation found is reported: structure
/// feature by feature in order, then the geometric rules.
pub fn parse_layout(text: &str) -> Result<Layout, InputError> {
    let layout = parse_geojson(text)?;
    validate_layout(&layout)?;
    Ok(layout)
}

/// [`parse_layout`] on the contents of a file. Errors carry the file name
/// ([`InputError::file`]), so their `Display` starts with it; a file that cannot be read is an
/// [`InputErrorKind::Io`](super::InputErrorKind::Io) error.
pub fn read_layout(path: &Path) -> Result<Layout, InputError> {
    let bytes = std::fs::read(path).map_err(|e| {
        InputError::new(K::Io, format!("cannot read the file: {e}")).with_file(path)
    })?;
    let layout = lean::from_slice(&bytes)
        .map_err(json_error)
        .and_then(|v| layout_from_value(&v))
        .and_then(|l| validate_layout(&l).map(|()| l));
    layout.map_err(|e| e.with_file(path))
}

/// Parses a GeoJSON layout and checks its structure, every position and every edge (closed
/// rings of at least 4 positions, integer coordinates in `[0, size]`, non-zero octilinear
/// edges), but not the geometric rules of [`validate_layout`]: call that next, or use
/// [`parse_layout`], which does both.
pub fn parse_geojson(text: &str) -> Result<Layout, InputError> {
    let value = lean::from_str(text).map_err(json_error)?;
    layout_from_value(&value)
}

/// Where the parser is, cheap to copy; made into a [`Site`] only for an error.
#[derive(Clone, Copy)]
struct At<'a> {
    /// In the domain rather than a feature.
    domain: bool,
    feature: usize,
    name: Option<&'a str>,
    polygon: Option<usize>,
    ring: Option<usize>,
    position: Option<usize>,
}

impl<'a> At<'a> {
    fn feature(feature: usize, name: Option<&'a str>) -> At<'a> {
        At {
            domain: false,
            feature,
            name,
            polygon: None,
            ring: None,
            position: None,
        }
    }

    fn polygon(self, p: usize) -> At<'a> {
        At {
            polygon: Some(p),
            ..self
        }
    }

    fn ring(self, r: usize) -> At<'a> {
        At {
            ring: Some(r),
            ..self
        }
    }

    fn position(self, k: usize) -> At<'a> {
        At {
            position: Some(k),
            ..self
        }
    }

    fn site(&self) -> Site {
        let mut s = if self.domain {
            Site::domain()
        } else {
            Site::feature(self.feature, self.name)
        };
        s.polygon = self.polygon;
        s.ring = self.ring;
        s.position = self.position;
        s
    }

    fn err(&self, kind: K, detail: impl std::fmt::Display) -> InputError {
        InputError::at(kind, &self.site(), detail)
    }
}

fn json_error(e: serde_json::Error) -> InputError {
    let mut err = InputError::new(K::Json, format!("malformed JSON: {e}"));
    if e.line() > 0 {
        err.inner.line_column = Some((e.line(), e.column()));
    }
    err
}

/// What a JSON number is worth as an integer, whatever its spelling.
enum IntValue {
    /// An integer below 1e30 in magnitude (every u64 and i64, and integral floats).
    Small(i128),
    /// An integral float of magnitude 1e30 or more.
    Huge { negative: bool },
    /// Not an integer.
    Fraction,
}

fn int_value(n: &Number) -> IntValue {
    if let Some(u) = n.as_u64() {
        IntValue::Small(u as i128)
    } else if let Some(i) = n.as_i64() {
        IntValue::Small(i as i128)
    } else {
        match n.as_f64() {
            Some(f) if f.is_finite() && f.fract() == 0.0 => {
                if f.abs() < 1e30 {
                    IntValue::Small(f as i128)
                } else {
                    IntValue::Huge { negative: f < 0.0 }
                }
            }
            _ => IntValue::Fraction,
        }
    }
}

/// log2 of `size`.
fn size_log2(v: &Lean<'_>) -> Result<u32, InputError> {
    let n = match v {
        Lean::Number(n) => n,
        other => {
            return Err(InputError::new(
                K::SizeNotInteger,
                format!(
                    "\"size\" is {}, not an integer (the side U of the domain, a power of two)",
                    other.what()
                ),
            ))
        }
    };
    let not_pow2 = || {
        InputError::new(
            K::SizeNotPowerOfTwo,
            format!("\"size\" is {n}, not a power of two >= 1"),
        )
    };
    let too_deep = |log: String| {
        InputError::new(
            K::SizeTooDeep,
            format!(
                "\"size\" is {n} = 2^{log}, deeper than the deepest supported level 2^{MAX_LEVEL}"
            ),
        )
    };
    match int_value(n) {
        IntValue::Fraction => Err(InputError::new(
            K::SizeNotInteger,
            format!("\"size\" is {n}, not an integer"),
        )),
        IntValue::Huge { negative: true } => Err(not_pow2()),
        IntValue::Huge { negative: false } => {
            // An integral f64 of at least 1e30: a power of two iff its mantissa bits are zero.
            let f = n.as_f64().unwrap_or(0.0);
            let bits = f.to_bits();
            if bits & ((1u64 << 52) - 1) == 0 {
                let exp = ((bits >> 52) & 0x7ff) as i64 - 1023;
                Err(too_deep(exp.to_string()))
            } else {
                Err(not_pow2())
            }
        }
        IntValue::Small(i) => {
            if i < 1 || i & (i - 1) != 0 {
                Err(not_pow2())
            } else {
                let log = i.trailing_zeros();
                if log > MAX_LEVEL {
                    Err(too_deep(log.to_string()))
                } else {
                    Ok(log)
                }
            }
        }
    }
}

fn layout_from_value(v: &Lean<'_>) -> Result<Layout, InputError> {
    let top = v.as_object().ok_or_else(|| {
        InputError::new(
            K::NotAnObject,
            format!(
                "the top level is {}, not a GeoJSON FeatureCollection object",
                v.what()
            ),
        )
    })?;
    match top.get("type") {
        Some(Lean::String(s)) if s == "FeatureCollection" => {}
        Some(Lean::String(s)) => {
            return Err(InputError::new(
                K::NotAFeatureCollection,
                format!("the top level \"type\" is {s:?}, not \"FeatureCollection\""),
            ))
        }
        Some(other) => {
            return Err(InputError::new(
                K::NotAFeatureCollection,
                format!(
                    "the top level \"type\" is {}, not \"FeatureCollection\"",
                    other.what()
                ),
            ))
        }
        None => {
            return Err(InputError::new(
                K::NotAFeatureCollection,
                "the top level has no \"type\"; expected \"FeatureCollection\"".into(),
            ))
        }
    }
    let d = match top.get("size") {
        Some(s) => size_log2(s)?,
        None => {
            return Err(InputError::new(
                K::SizeMissing,
                "the top level has no \"size\" (the side U of the domain, a power of two)".into(),
            ))
        }
    };
    let u = 1i64 << d;
    let features = match top.get("features").map(|f| (f, f.as_array())) {
        Some((_, Some(a))) => a,
        Some((other, None)) => {
            return Err(InputError::new(
                K::FeaturesNotArray,
                format!("\"features\" is {}, not an array", other.what()),
            ))
        }
        None => {
            return Err(InputError::new(
                K::FeaturesMissing,
                "the top level has no \"features\" array".into(),
            ))
        }
    };
    let mut out = Vec::with_capacity(features.len());
    for (fi, f) in features.iter().enumerate() {
        out.push(parse_feature(fi, f, u)?);
    }
    // Unreachable: every rule of Layout::new and Layout::with_domain was checked here.
    let unreachable = |e: crate::Error| InputError::new(K::CoordinatesMalformed, e.to_string());
    let layout = Layout::new(d, out).map_err(unreachable)?;
    match top.get("domain") {
        None | Some(Lean::Null) => Ok(layout),
        Some(v) => {
            let at = At {
                domain: true,
                ..At::feature(0, None)
            };
            let polygons = parse_geometry(at, v, "\"domain\"", u)?;
            layout.with_domain(polygons).map_err(unreachable)
        }
    }
}

fn parse_feature(fi: usize, f: &Lean<'_>, u: i64) -> Result<Feature, InputError> {
    let site = Site::feature(fi, None);
    let obj = f.as_object().ok_or_else(|| {
        InputError::at(
            K::FeatureNotObject,
            &site,
            format!("is {}, not a GeoJSON Feature object", f.what()),
        )
    })?;
    match obj.get("type") {
        Some(Lean::String(s)) if s == "Feature" => {}
        Some(Lean::String(s)) => {
            return Err(InputError::at(
                K::NotAFeature,
                &site,
                format!("\"type\" is {s:?}, not \"Feature\""),
            ))
        }
        Some(other) => {
            return Err(InputError::at(
                K::NotAFeature,
                &site,
                format!("\"type\" is {}, not \"Feature\"", other.what()),
            ))
        }
        None => {
            return Err(InputError::at(
                K::NotAFeature,
                &site,
                "has no \"type\"; expected \"Feature\"",
            ))
        }
    }
    let (name, material) = match obj.get("properties") {
        None | Some(Lean::Null) => (String::new(), None),
        Some(Lean::Object(p)) => properties(&site, Obj(p))?,
        Some(other) => {
            return Err(InputError::at(
                K::PropertiesNotObject,
                &site,
                format!("\"properties\" is {}, not an object or null", other.what()),
            ))
        }
    };
    let site = Site::feature(fi, Some(&name));
    let at = At::feature(fi, Some(&name));
    let material = match material {
        Some(m) => m,
        None => u32::try_from(fi + 1).map_err(|_| {
            InputError::at(
                K::BadMaterial,
                &site,
                "has no \"material\", and its 1-based index does not fit a u32",
            )
        })?,
    };
    let geometry = match obj.get("geometry") {
        None | Some(Lean::Null) => {
            return Err(InputError::at(
                K::GeometryMissing,
                &site,
                "has no \"geometry\" (or a null one); a Polygon or MultiPolygon is required",
            ))
        }
        Some(g) => g,
    };
    let polygons = parse_geometry(at, geometry, "\"geometry\"", u)?;
    Ok(Feature {
        name,
        material,
        polygons,
    })
}

/// The polygons of a Polygon or MultiPolygon geometry object `v` (the value of `member`).
fn parse_geometry(
    at: At<'_>,
    v: &Lean<'_>,
    member: &str,
    u: i64,
) -> Result<Vec<Polygon>, InputError> {
    let site = at.site();
    let geometry = match v {
        Lean::Object(g) => Obj(g),
        other => {
            return Err(InputError::at(
                K::UnsupportedGeometry,
                &site,
                format!(
                    "{member} is {}, not a Polygon or MultiPolygon object",
                    other.what()
                ),
            ))
        }
    };
    let multi = match geometry.get("type") {
        Some(Lean::String(s)) if s == "Polygon" => false,
        Some(Lean::String(s)) if s == "MultiPolygon" => true,
        Some(Lean::String(s)) => {
            return Err(InputError::at(
                K::UnsupportedGeometry,
                &site,
                format!("geometry type {s:?} is not supported; expected Polygon or MultiPolygon"),
            ))
        }
        Some(other) => {
            return Err(InputError::at(
                K::UnsupportedGeometry,
                &site,
                format!(
                    "geometry \"type\" is {}; expected \"Polygon\" or \"MultiPolygon\"",
                    other.what()
                ),
            ))
        }
        None => {
            return Err(InputError::at(
                K::UnsupportedGeometry,
                &site,
                "the geometry has no \"type\"; expected \"Polygon\" or \"MultiPolygon\"",
            ))
        }
    };
    let coords = geometry.get("coordinates").ok_or_else(|| {
        InputError::at(
            K::CoordinatesMalformed,
            &site,
            "the geometry has no \"coordinates\"",
        )
    })?;
    let polygons = if multi {
        let list = coords.as_array().ok_or_else(|| {
            InputError::at(
                K::CoordinatesMalformed,
                &site,
                format!(
                    "MultiPolygon \"coordinates\" is {}, not an array of polygons",
                    coords.what()
                ),
            )
        })?;
        if list.is_empty() {
            return Err(InputError::at(
                K::CoordinatesMalformed,
                &site,
                "the MultiPolygon has no polygons",
            ));
        }
        let mut polygons = Vec::with_capacity(list.len());
        for (pi, p) in list.iter().enumerate() {
            polygons.push(parse_polygon(at.polygon(pi), p, u)?);
        }
        polygons
    } else {
        vec![parse_polygon(at.polygon(0), coords, u)?]
    };
    Ok(polygons)
}

/// `name` and `material` (None: the default).
fn properties(site: &Site, p: Obj<'_, '_>) -> Result<(String, Option<u32>), InputError> {
    let name = match p.get("name") {
        None | Some(Lean::Null) => String::new(),
        Some(Lean::String(s)) => s.to_string(),
        Some(other) => {
            return Err(InputError::at(
                K::NameNotString,
                site,
                format!("properties \"name\" is {}, not a string", other.what()),
            ))
        }
    };
    let site = Site::feature(site.feature, Some(&name));
    let bad = |shown: String| {
        InputError::at(
            K::BadMaterial,
            &site,
            format!(
                "properties \"material\" is {shown}, not an integer from 1 to {}",
                u32::MAX
            ),
        )
    };
    let material = match p.get("material") {
        None | Some(Lean::Null) => None,
        Some(Lean::Number(n)) => match int_value(n) {
            IntValue::Small(m) if (1..=u32::MAX as i128).contains(&m) => Some(m as u32),
            _ => return Err(bad(n.to_string())),
        },
        Some(other) => return Err(bad(other.what().to_string())),
    };
    Ok((name, material))
}

fn parse_polygon(at: At<'_>, v: &Lean<'_>, u: i64) -> Result<Polygon, InputError> {
    let rings = v.as_array().ok_or_else(|| {
        at.err(
            K::CoordinatesMalformed,
            format!("expected a polygon (an array of rings), found {}", v.what()),
        )
    })?;
    if rings.is_empty() {
        return Err(at.err(
            K::CoordinatesMalformed,
            "the polygon has no rings; it needs at least its outer ring",
        ));
    }
    let mut out = Vec::with_capacity(rings.len());
    for (ri, r) in rings.iter().enumerate() {
        out.push(parse_ring(at.ring(ri), r, u)?);
    }
    Ok(Polygon { rings: out })
}

/// An open ring (closing position dropped), with each position and edge checked.
fn parse_ring(at: At<'_>, v: &Lean<'_>, u: i64) -> Result<Vec<Point>, InputError> {
    let positions = v.as_array().ok_or_else(|| {
        at.err(
            K::CoordinatesMalformed,
            format!(
                "expected a ring (an array of positions), found {}",
                v.what()
            ),
        )
    })?;
    let mut ring: Vec<Point> = Vec::with_capacity(positions.len());
    for (k, p) in positions.iter().enumerate() {
        let at = at.position(k);
        if let Lean::Pair(x, y) = p {
            ring.push([coordinate(at, "x", x, u)?, coordinate(at, "y", y, u)?]);
            continue;
        }
        let numbers = p.as_array().ok_or_else(|| {
            at.err(
                K::CoordinatesMalformed,
                format!(
                    "expected a position (an array [x, y] of numbers), found {}",
                    p.what()
                ),
            )
        })?;
        if let Some((i, c)) = numbers.iter().enumerate().find(|(_, c)| !c.is_number()) {
            let hint = if c.is_array() {
                " (wrong nesting?)"
            } else {
                ""
            };
            return Err(at.err(
                K::CoordinatesMalformed,
                format!("coordinate {i} is {}, not a number{hint}", c.what()),
            ));
        }
        // Not a pair of numbers: too few or too many.
        let kind = if numbers.len() < 2 {
            K::PositionTooShort
        } else {
            K::ExtraCoordinate
        };
        let detail = if numbers.len() < 2 {
            format!(
                "the position has {} number(s); it needs two, [x, y]",
                numbers.len()
            )
        } else {
            format!(
                "the position has {} numbers; only 2D positions [x, y] are accepted (no altitude)",
                numbers.len()
            )
        };
        return Err(at.err(kind, detail));
    }
    let (first, last) = match (ring.first(), ring.last()) {
        (Some(&f), Some(&l)) if ring.len() >= 4 => (f, l),
        _ => {
            return Err(at.err(K::RingTooShort, format!(
                    "the ring has {} position(s); a closed ring needs at least 4 (3 vertices and the first repeated)",
                    ring.len()
                ),
            ))
        }
    };
    if first != last {
        return Err(at.err(K::RingNotClosed, format!(
                "the ring is not closed: its first position [{}, {}] differs from its last position {} [{}, {}]",
                first[0],
                first[1],
                ring.len() - 1,
                last[0],
                last[1]
            ),
        ));
    }
    ring.pop();
    check_ring_edges(&ring, || at.site())?;
    Ok(ring)
}

/// One coordinate: an integer in `0..=u`.
fn coordinate(at: At<'_>, axis: &str, n: &Number, u: i64) -> Result<i64, InputError> {
    let too_large = || {
        at.err(
            K::CoordinateTooLarge,
            format!("{axis} = {n} exceeds size {u}"),
        )
    };
    let negative = || {
        at.err(
            K::CoordinateNegative,
            format!("{axis} = {n} is negative; coordinates lie in [0, {u}]"),
        )
    };
    match int_value(n) {
        IntValue::Fraction => Err(at.err(
            K::CoordinateNotInteger,
            format!("{axis} = {n} is not an integer"),
        )),
        IntValue::Huge { negative: true } => Err(negative()),
        IntValue::Huge { negative: false } => Err(too_large()),
        IntValue::Small(i) if i < 0 => Err(negative()),
        IntValue::Small(i) if i > u as i128 => Err(too_large()),
        IntValue::Small(i) => Ok(i as i64),
    }
}
