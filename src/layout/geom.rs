//! The input geometry: octilinear polygons with holes on the integer grid of Q = \[0,U\]².

use crate::error::Error;
use crate::key::MAX_LEVEL;

/// An integer grid point `[x, y]`, each coordinate in `0..=U`.
pub type Point = [i64; 2];

/// A polygon with holes: `rings[0]` is the outer ring, the others are holes.
///
/// Rings are stored open (the first vertex is not repeated at the end); orientation is not
/// relied upon.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Polygon {
    /// Outer ring first, then the holes.
    pub rings: Vec<Vec<Point>>,
}

impl Polygon {
    /// A polygon from its outer ring and holes (open rings).
    pub fn new(outer: Vec<Point>, holes: Vec<Vec<Point>>) -> Polygon {
        let mut rings = Vec::with_capacity(1 + holes.len());
        rings.push(outer);
        rings.extend(holes);
        Polygon { rings }
    }

    /// An axis-parallel rectangle `[x0,x1] × [y0,y1]`.
    pub fn rect(x0: i64, y0: i64, x1: i64, y1: i64) -> Polygon {
        Polygon::new(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]], vec![])
    }
}

/// One input feature (a component, or several disjoint polygons of one material and name).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Feature {
    /// The feature's name (GeoJSON `properties.name`), possibly empty.
    pub name: String,
    /// Material tag, at least 1.
    pub material: u32,
    /// Its polygons.
    pub polygons: Vec<Polygon>,
}

/// A board layout: the square Q = [0, 2^size_log2]², the features inside it, and optionally
/// the part M of Q to mesh (the board outline, SPEC "The mesh domain"; without it M = Q).
///
/// Invariants checked by [`Layout::new`] and [`Layout::with_domain`]: `size_log2 <= MAX_LEVEL`;
/// every ring (of a feature or of the domain) has at least three vertices, every coordinate
/// lies in `0..=U`, every edge is octilinear with non-zero length. Simplicity, disjointness and
/// the features lying inside the domain are the input validator's business
/// ([`crate::validate_layout`]); the quadtree builds never panic on a layout that breaks them,
/// they just describe what is there.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    size_log2: u32,
    features: Vec<Feature>,
    domain: Option<Vec<Polygon>>,
}

/// One edge of a ring, with where it comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Index of the feature.
    pub feature: u32,
    /// Start point.
    pub a: Point,
    /// End point.
    pub b: Point,
}

impl Layout {
    /// A layout on Q = [0, 2^size_log2]², checking the invariants stated at the type.
    pub fn new(size_log2: u32, features: Vec<Feature>) -> Result<Layout, Error> {
        if size_log2 > MAX_LEVEL {
            return Err(Error::DomainTooDeep {
                size_log2,
                max: MAX_LEVEL,
            });
        }
        for (fi, f) in features.iter().enumerate() {
            check_rings(&f.polygons, 1 << size_log2, |polygon, ring, what| {
                Error::Geometry {
                    feature: fi,
                    polygon,
                    ring,
                    what,
                }
            })?;
        }
        Ok(Layout {
            size_log2,
            features,
            domain: None,
        })
    }

    /// This layout with the mesh domain M given by `polygons` (a GeoJSON Polygon is one
    /// polygon, a MultiPolygon several), checking the invariants stated at the type.
    ///
    /// ```
    /// use mortonmesh::{Layout, Polygon};
    /// let board = Layout::empty(4)?.with_domain(vec![Polygon::rect(1, 2, 13, 9)])?;
    /// assert_eq!(board.domain().map(|d| d.len()), Some(1));
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn with_domain(mut self, polygons: Vec<Polygon>) -> Result<Layout, Error> {
        check_rings(&polygons, self.size() as i64, |polygon, ring, what| {
            Error::DomainGeometry {
                polygon,
                ring,
                what,
            }
        })?;
        self.domain = Some(polygons);
        Ok(self)
    }

    /// The mesh domain M, if the layout has one (else M = Q).
    pub fn domain(&self) -> Option<&[Polygon]> {
        self.domain.as_deref()
    }

    /// An empty layout on Q = [0, 2^size_log2]².
    pub fn empty(size_log2: u32) -> Result<Layout, Error> {
        Layout::new(size_log2, vec![])
    }

    /// D, where U = 2^D.
    pub fn size_log2(&self) -> u32 {
        self.size_log2
    }

    /// U, the side of Q.
    pub fn size(&self) -> u64 {
        1 << self.size_log2
    }

    /// The features.
    pub fn features(&self) -> &[Feature] {
        &self.features
    }

    /// Every edge of every ring.
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        self.features.iter().enumerate().flat_map(|(fi, f)| {
            f.polygons
                .iter()
                .flat_map(|p| p.rings.iter())
                .flat_map(move |r| {
                    ring_edges(r).map(move |(a, b)| Edge {
                        feature: fi as u32,
                        a,
                        b,
                    })
                })
        })
    }

    /// Every edge of every ring of the mesh domain (none without a domain).
    pub(crate) fn domain_edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        self.domain
            .iter()
            .flatten()
            .flat_map(|p| p.rings.iter())
            .flat_map(|r| ring_edges(r))
    }

    /// The domain as a layout of one feature (material 1), for the passes that treat its
    /// boundary like a feature's.
    pub(crate) fn domain_layout(&self) -> Option<Layout> {
        self.domain.as_ref().map(|d| Layout {
            size_log2: self.size_log2,
            features: vec![Feature {
                name: String::new(),
                material: 1,
                polygons: d.clone(),
            }],
            domain: None,
        })
    }

    /// Every ring with its feature index and whether the feature's interior lies left of its
    /// edges (an outer ring counter-clockwise, or a hole clockwise).
    pub(crate) fn rings(&self) -> impl Iterator<Item = (u32, bool, &[Point])> + '_ {
        self.features.iter().enumerate().flat_map(|(fi, f)| {
            f.polygons.iter().flat_map(move |p| {
                p.rings.iter().enumerate().map(move |(ri, r)| {
                    let ccw = signed_area2(r) > 0;
                    (fi as u32, (ri == 0) == ccw, r.as_slice())
                })
            })
        })
    }

    /// Per edge of [`Layout::edges`]: true if the feature's interior lies left of the edge
    /// (outer rings counter-clockwise, holes clockwise).
    pub(crate) fn interior_left(&self) -> Vec<bool> {
        let mut out = Vec::with_capacity(self.edge_count());
        for (_, left, r) in self.rings() {
            out.extend(std::iter::repeat_n(left, r.len()));
        }
        out
    }

    /// Total number of edges.
    pub fn edge_count(&self) -> usize {
        self.features
            .iter()
            .flat_map(|f| f.polygons.iter())
            .flat_map(|p| p.rings.iter())
            .map(|r| r.len())
            .sum()
    }

    /// p(S): the total perimeter, counting a diagonal edge by its number of unit steps.
    pub fn perimeter_steps(&self) -> u64 {
        self.edges()
            .map(|e| (e.b[0] - e.a[0]).abs().max((e.b[1] - e.a[1]).abs()) as u64)
            .sum()
    }
}

/// The per-ring invariants of [`Layout`]: at least three vertices, coordinates in `0..=u`,
/// octilinear edges of non-zero length.
fn check_rings(
    polygons: &[Polygon],
    u: i64,
    at: impl Fn(usize, usize, String) -> Error,
) -> Result<(), Error> {
    for (pi, p) in polygons.iter().enumerate() {
        for (ri, r) in p.rings.iter().enumerate() {
            let at = |what: String| at(pi, ri, what);
            if r.len() < 3 {
                return Err(at(format!("ring has {} vertices, fewer than 3", r.len())));
            }
            for (vi, v) in r.iter().enumerate() {
                if !(0..=u).contains(&v[0]) || !(0..=u).contains(&v[1]) {
                    return Err(at(format!(
                        "vertex {vi} ({}, {}) lies outside [0, {u}]",
                        v[0], v[1]
                    )));
                }
            }
            for (ei, (a, b)) in ring_edges(r).enumerate() {
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                if dx == 0 && dy == 0 {
                    return Err(at(format!("edge {ei} has zero length")));
                }
                if !(dx == 0 || dy == 0 || dx.abs() == dy.abs()) {
                    return Err(at(format!(
                        "edge {ei} ({}, {})-({}, {}) is not octilinear",
                        a[0], a[1], b[0], b[1]
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Twice the signed area of a ring (positive if counter-clockwise), exact.
pub(crate) fn signed_area2(r: &[Point]) -> i128 {
    ring_edges(r)
        .map(|(a, b)| a[0] as i128 * b[1] as i128 - b[0] as i128 * a[1] as i128)
        .sum()
}

/// The closed edges `(v[i], v[i+1])` of an open ring, the last one closing it.
pub(crate) fn ring_edges(r: &[Point]) -> impl Iterator<Item = (Point, Point)> + '_ {
    r.iter()
        .copied()
        .zip(r.iter().copied().cycle().skip(1))
        .take(r.len())
}

/// True if the closed segment `a`–`b` meets the closed box `[x0,x1] × [y0,y1]` (exact).
pub(crate) fn segment_meets_box(a: Point, b: Point, x0: i64, y0: i64, x1: i64, y1: i64) -> bool {
    if a[0].max(b[0]) < x0 || a[0].min(b[0]) > x1 || a[1].max(b[1]) < y0 || a[1].min(b[1]) > y1 {
        return false;
    }
    // The bounding boxes meet; the segment misses the box only if all four corners lie strictly
    // on one side of its line.
    let (dx, dy) = ((b[0] - a[0]) as i128, (b[1] - a[1]) as i128);
    let side = |x: i64, y: i64| {
        let c = dx * (y - a[1]) as i128 - dy * (x - a[0]) as i128;
        c.signum()
    };
    let s = [side(x0, y0), side(x1, y0), side(x0, y1), side(x1, y1)];
    !(s.iter().all(|&v| v > 0) || s.iter().all(|&v| v < 0))
}

/// True if the closed segment `a`–`b` (grid points, octilinear) meets the open box
/// `(x0,x1) × (y0,y1)` (grid coordinates). Exact: where such a segment meets the open box it
/// holds a point at least half a unit inside it (a unit cell's centre, or a stretch of an axis
/// line an integer away from the sides), so the closed box shrunk by half a unit decides, in
/// doubled coordinates.
pub(crate) fn segment_meets_open_box(
    a: Point,
    b: Point,
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
) -> bool {
    x1 > x0
        && y1 > y0
        && segment_meets_box(
            [2 * a[0], 2 * a[1]],
            [2 * b[0], 2 * b[1]],
            2 * x0 + 1,
            2 * y0 + 1,
            2 * x1 - 1,
            2 * y1 - 1,
        )
}

/// The unit steps of an octilinear edge: `(step, count)` with `a + count * step == b`.
#[inline]
pub(crate) fn steps(a: Point, b: Point) -> ([i64; 2], i64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let n = dx.abs().max(dy.abs());
    ([dx.signum(), dy.signum()], n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_predicate_touching_counts() {
        // Touching only at a corner.
        assert!(segment_meets_box([2, 2], [4, 4], 0, 0, 2, 2));
        // Diagonal passing just outside the corner.
        assert!(!segment_meets_box([3, 0], [5, 2], 0, 0, 2, 2));
        assert!(segment_meets_box([2, 0], [4, 2], 0, 0, 2, 2));
        // Horizontal along the top side.
        assert!(segment_meets_box([-5, 2], [10, 2], 0, 0, 2, 2));
        assert!(!segment_meets_box([-5, 3], [10, 3], 0, 0, 2, 2));
        // Anti-diagonal cutting a corner region.
        assert!(segment_meets_box([0, 3], [3, 0], 0, 0, 2, 2));
        assert!(!segment_meets_box([0, 5], [5, 0], 0, 0, 2, 2));
        assert!(segment_meets_box([0, 4], [4, 0], 0, 0, 2, 2));
    }

    #[test]
    fn open_box_predicate() {
        // Along a side, or through a corner only: no.
        assert!(!segment_meets_open_box([0, 2], [4, 2], 0, 0, 2, 2));
        assert!(!segment_meets_open_box([2, 2], [4, 4], 0, 0, 2, 2));
        assert!(!segment_meets_open_box([0, 2], [2, 0], 0, 0, 1, 1));
        // Through the inside.
        assert!(segment_meets_open_box([1, -3], [1, 5], 0, 0, 2, 2));
        assert!(segment_meets_open_box([0, 0], [1, 1], 0, 0, 1, 1));
        assert!(segment_meets_open_box([0, 1], [1, 0], 0, 0, 2, 2));
        // An end point inside.
        assert!(segment_meets_open_box([1, 1], [1, 5], 0, 0, 2, 2));
        assert!(!segment_meets_open_box([1, 2], [1, 5], 0, 0, 2, 2));
    }

    #[test]
    fn layout_checks() {
        assert!(Layout::new(2, vec![]).is_ok());
        assert!(Layout::new(MAX_LEVEL + 1, vec![]).is_err());
        let f = |p: Polygon| Feature {
            name: "f".into(),
            material: 1,
            polygons: vec![p],
        };
        assert!(Layout::new(2, vec![f(Polygon::rect(0, 0, 4, 4))]).is_ok());
        assert!(Layout::new(2, vec![f(Polygon::rect(0, 0, 5, 4))]).is_err());
        let skew = Polygon::new(vec![[0, 0], [2, 1], [0, 2]], vec![]);
        assert!(Layout::new(2, vec![f(skew)]).is_err());
        let l = Layout::new(
            3,
            vec![f(Polygon::new(vec![[0, 0], [4, 4], [0, 4]], vec![]))],
        )
        .unwrap();
        assert_eq!(l.perimeter_steps(), 12);
        assert_eq!(l.edge_count(), 3);
    }
}
