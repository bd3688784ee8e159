//! Layouts made in memory, checked exactly as the GeoJSON reader checks a file.

use crate::key::MAX_LEVEL;
use crate::layout::check::{check_ring_edges, validate_layout};
use crate::layout::error::{InputError, InputErrorKind as K, Site};
use crate::layout::geom::{Feature, Layout, Point, Polygon};

/// Polygons as integer rings: per polygon, its outer ring first, then its holes.
pub type Rings = Vec<Vec<Vec<Point>>>;

/// A layout built from integer rings, without GeoJSON, and validated by [`LayoutBuilder::build`]
/// with the same rules, the same [`InputErrorKind`](crate::InputErrorKind)s and the same
/// messages as [`crate::parse_layout`] gives for the equivalent GeoJSON document.
///
/// Rings may be given open (`[a, b, c]`) or closed (`[a, b, c, a]`): a ring whose last
/// position equals its first is taken as closed, any other ring is closed by the builder.
/// Positions in messages are numbered as in the closed ring, as GeoJSON numbers them.
/// A feature's material `None` is its 1-based index, as in GeoJSON.
///
/// ```
/// use mortonmesh::{InputErrorKind, LayoutBuilder};
/// let layout = LayoutBuilder::new(16)
///     .feature("pad", Some(1), vec![vec![vec![[2, 2], [6, 2], [6, 4], [2, 4]]]])
///     // A ring with a hole, closed.
///     .feature("pour", None, vec![vec![
///         vec![[8, 8], [14, 8], [14, 14], [8, 14], [8, 8]],
///         vec![[10, 10], [12, 10], [12, 12], [10, 12]],
///     ]])
///     .build()?;
/// assert_eq!(layout.features()[1].material, 2);
///
/// let bad = LayoutBuilder::new(16)
///     .feature("skew", Some(1), vec![vec![vec![[0, 0], [3, 1], [0, 4]]]])
///     .build()
///     .unwrap_err();
/// assert_eq!(bad.kind(), InputErrorKind::NotOctilinear);
/// assert!(bad.message().starts_with("feature 0 \"skew\", polygon 0, ring 0 (outer), edge 0"));
/// # Ok::<(), mortonmesh::InputError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LayoutBuilder {
    size: u64,
    features: Vec<(String, Option<u32>, Rings)>,
    domain: Option<Rings>,
}

impl LayoutBuilder {
    /// A builder for a layout on Q = [0, size]² (`size` a power of two, checked by
    /// [`LayoutBuilder::build`]).
    pub fn new(size: u64) -> LayoutBuilder {
        LayoutBuilder {
            size,
            ..LayoutBuilder::default()
        }
    }

    /// Adds a feature (see [`LayoutBuilder::push_feature`]).
    pub fn feature(
        mut self,
        name: impl Into<String>,
        material: Option<u32>,
        polygons: Rings,
    ) -> Self {
        self.push_feature(name, material, polygons);
        self
    }

    /// Adds a feature: its name, its material (`None`: its 1-based index) and its polygons.
    pub fn push_feature(
        &mut self,
        name: impl Into<String>,
        material: Option<u32>,
        polygons: Rings,
    ) -> &mut Self {
        self.features.push((name.into(), material, polygons));
        self
    }

    /// Sets the mesh domain M (SPEC, "The mesh domain"): one or more polygons with holes, as
    /// GeoJSON's top-level `domain` member.
    pub fn domain(mut self, polygons: Rings) -> Self {
        self.domain = Some(polygons);
        self
    }

    /// Checks everything [`crate::parse_layout`] checks, in the same order (size, then each
    /// feature's material, polygons, positions and edges, then the domain, then the geometric
    /// rules of [`validate_layout`]), and makes the layout.
    pub fn build(self) -> Result<Layout, InputError> {
        let d = size_log2(self.size)?;
        let u = 1i64 << d;
        let mut features = Vec::with_capacity(self.features.len());
        for (fi, (name, material, rings)) in self.features.into_iter().enumerate() {
            let site = Site::feature(fi, Some(&name));
            let material = match material {
                Some(m) if m >= 1 => m,
                Some(m) => {
                    return Err(InputError::at(
                        K::BadMaterial,
                        &site,
                        format!(
                            "properties \"material\" is {m}, not an integer from 1 to {}",
                            u32::MAX
                        ),
                    ))
                }
                None => u32::try_from(fi + 1).map_err(|_| {
                    InputError::at(
                        K::BadMaterial,
                        &site,
                        "has no \"material\", and its 1-based index does not fit a u32",
                    )
                })?,
            };
            let polygons = polygons(&site, rings, u)?;
            features.push(Feature {
                name,
                material,
                polygons,
            });
        }
        // Unreachable: every rule of Layout::new and Layout::with_domain was checked here.
        let unreachable = |e: crate::Error| InputError::new(K::CoordinatesMalformed, e.to_string());
        let mut layout = Layout::new(d, features).map_err(unreachable)?;
        if let Some(rings) = self.domain {
            let polygons = polygons(&Site::domain(), rings, u)?;
            layout = layout.with_domain(polygons).map_err(unreachable)?;
        }
        validate_layout(&layout)?;
        Ok(layout)
    }
}

/// log2 of `size`, with the GeoJSON reader's messages.
fn size_log2(n: u64) -> Result<u32, InputError> {
    if n == 0 || !n.is_power_of_two() {
        return Err(InputError::new(
            K::SizeNotPowerOfTwo,
            format!("\"size\" is {n}, not a power of two >= 1"),
        ));
    }
    let log = n.trailing_zeros();
    if log > MAX_LEVEL {
        return Err(InputError::new(
            K::SizeTooDeep,
            format!(
                "\"size\" is {n} = 2^{log}, deeper than the deepest supported level 2^{MAX_LEVEL}"
            ),
        ));
    }
    Ok(log)
}

/// The polygons of a feature or of the domain, each position and ring checked.
fn polygons(site: &Site, rings: Rings, u: i64) -> Result<Vec<Polygon>, InputError> {
    if rings.is_empty() {
        return Err(InputError::at(
            K::CoordinatesMalformed,
            site,
            "the MultiPolygon has no polygons",
        ));
    }
    let mut out = Vec::with_capacity(rings.len());
    for (pi, p) in rings.into_iter().enumerate() {
        let site = site.polygon(pi);
        if p.is_empty() {
            return Err(InputError::at(
                K::CoordinatesMalformed,
                &site,
                "the polygon has no rings; it needs at least its outer ring",
            ));
        }
        let mut polygon = Vec::with_capacity(p.len());
        for (ri, r) in p.into_iter().enumerate() {
            polygon.push(ring(&site.ring(ri), r, u)?);
        }
        out.push(Polygon { rings: polygon });
    }
    Ok(out)
}

/// An open ring, checked as the GeoJSON reader checks the same ring written closed.
fn ring(site: &Site, mut ring: Vec<Point>, u: i64) -> Result<Vec<Point>, InputError> {
    for (k, p) in ring.iter().enumerate() {
        let at = Site {
            position: Some(k),
            ..site.clone()
        };
        for (axis, v) in [("x", p[0]), ("y", p[1])] {
            if v < 0 {
                return Err(InputError::at(
                    K::CoordinateNegative,
                    &at,
                    format!("{axis} = {v} is negative; coordinates lie in [0, {u}]"),
                ));
            }
            if v > u {
                return Err(InputError::at(
                    K::CoordinateTooLarge,
                    &at,
                    format!("{axis} = {v} exceeds size {u}"),
                ));
            }
        }
    }
    let closed = ring.len() >= 2 && ring.first() == ring.last();
    let positions = ring.len() + usize::from(!closed && !ring.is_empty());
    if positions < 4 {
        return Err(InputError::at(
            K::RingTooShort,
            site,
            format!(
                "the ring has {positions} position(s); a closed ring needs at least 4 (3 vertices and the first repeated)"
            ),
        ));
    }
    if closed {
        ring.pop();
    }
    check_ring_edges(&ring, || site.clone())?;
    Ok(ring)
}
