//! Every feature inside the closed mesh domain M (SPEC, "The mesh domain"): touching the
//! boundary of M, or running along it, is allowed; crossing it or lying outside is not.
//!
//! A feature F (a polygon, connected) lies in the closed M iff the boundary of M misses the
//! interior of F and one interior point of F lies in M. Both are point-location questions on
//! a lattice four times finer, where they are exact:
//!
//! * Every unit step of a domain edge is a unit segment between grid points. Any other unit
//!   step of a feature's boundary meets it at most at its end points or, for two diagonals of
//!   one cell, at the cell's centre. So the step minus those points is at most two open pieces,
//!   each wholly inside or outside F, holding the points at 1/4 and 3/4 of the step; and a
//!   grid point of M's boundary inside F has those points inside F too (F's boundary keeps
//!   at least 1/√2 from a grid point it does not pass through). The boundary of M meets the
//!   interior of F iff one of those quarter points does.
//! * A point a quarter unit inside F from the middle of a step of its outer ring is an interior
//!   point of F (45° is the sharpest corner of an octilinear ring).
//!
//! Point location is even-odd over all rings at once: the components of a valid layout are
//! disjoint and nested as outer ring, hole, outer ring…, so a point is inside some feature iff
//! an odd number of feature rings hold it (and inside M iff an odd number of M's rings do). The
//! edges are put in a grid of cells, and each query counts the crossings of its ray to the
//! nearer side of their box, in the cells between only: the queries on the boundary of M lie
//! near that box's sides (the board's edge), where few edges are, and only the rows holding a
//! query get edges. The boundary's points are located only against the polygons whose bounding
//! octagon holds one (a coarse grid of the points tells which boxes may), which leaves out most
//! copper: a polygon's rings hold a point an odd number of times iff it does.

use super::error::{InputError, InputErrorKind as K, Site};
use crate::layout::geom::{ring_edges, signed_area2, steps, Feature, Layout, Point, Polygon};

/// Where a query point lies with respect to a set of rings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Where {
    Inside,
    Outside,
    OnBoundary,
}

impl Where {
    /// A point on the boundary (`on`), else inside iff its ray crosses the boundary an odd
    /// number of times.
    fn of(on: bool, crossings: usize) -> Where {
        match (on, crossings % 2) {
            (true, _) => Where::OnBoundary,
            (false, 1) => Where::Inside,
            _ => Where::Outside,
        }
    }
}

/// An edge of a ring, scaled by 4, with `y0 <= y1`: horizontal where `y0 == y1` (then
/// `x0 < x1`), else `x0` the x at `y0` and `x1` the x at `y1`.
#[derive(Clone, Copy, Debug, Default)]
struct Seg {
    y0: i64,
    y1: i64,
    x0: i64,
    x1: i64,
}

impl Seg {
    fn new(a: Point, b: Point) -> Seg {
        let (a, b) = ([4 * a[0], 4 * a[1]], [4 * b[0], 4 * b[1]]);
        let (lo, hi) = if (a[1], a[0]) < (b[1], b[0]) {
            (a, b)
        } else {
            (b, a)
        };
        Seg {
            y0: lo[1],
            y1: hi[1],
            x0: lo[0],
            x1: hi[0],
        }
    }

    /// Its x on the line at height `y` (a non-horizontal edge; 45° or vertical).
    fn x_at(&self, y: i64) -> i64 {
        self.x0 + (y - self.y0) * (self.x1 - self.x0).signum()
    }
}

/// The rings' edges in a grid of cells over their bounding box, each edge in every cell it
/// passes through: a point's ray to the nearer side of the box (left or right) meets only
/// the edges of the cells between, not every edge its line crosses (a board's ground pour
/// puts thousands on one line).
struct EdgeGrid {
    /// The box of the edges `[x0, y0, x1, y1]` (scaled by 4), and a cell's width and height
    /// as powers of two (shifts).
    bbox: [i64; 4],
    shift: [u32; 2],
    cols: usize,
    rows: usize,
    /// Cell `c = cols × row + col` holds `segs[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    segs: Vec<Seg>,
}

impl EdgeGrid {
    /// The grid of the rings of `polygons` for locating the points `queries` (scaled by 4),
    /// `side` cells a side (at most; by default about two edges a cell). A query's ray stays
    /// in its row, so the rows holding none are left empty: the grid locates `queries` only.
    fn new<'a>(
        polygons: impl Iterator<Item = &'a Polygon>,
        side: Option<usize>,
        queries: &[Point],
    ) -> EdgeGrid {
        let rings: Vec<&[Point]> = polygons.flat_map(|p| &p.rings).map(|r| &r[..]).collect();
        let mut edges = Vec::with_capacity(rings.iter().map(|r| r.len()).sum());
        for r in rings {
            edges.extend(ring_edges(r).map(|(a, b)| Seg::new(a, b)));
        }
        if edges.is_empty() {
            return EdgeGrid {
                bbox: EMPTY, // holds no point
                shift: [0, 0],
                cols: 1,
                rows: 1,
                start: vec![0, 0],
                segs: Vec::new(),
            };
        }
        let bbox = edges.iter().fold(EMPTY, |b, e| {
            union(b, [e.x0.min(e.x1), e.y0, e.x0.max(e.x1), e.y1])
        });
        // About two edges a cell.
        let side = side
            .unwrap_or_else(|| ((edges.len() / 2) as f64).sqrt() as usize)
            .clamp(1, 256) as i64;
        // The smallest power-of-two cell that `side` cells cover the extent with.
        let shift = |lo: i64, hi: i64| (((hi - lo) / side) as u64 + 1).next_power_of_two().ilog2();
        let shift = [shift(bbox[0], bbox[2]), shift(bbox[1], bbox[3])];
        let mut g = EdgeGrid {
            bbox,
            shift,
            cols: ((bbox[2] - bbox[0]) >> shift[0]) as usize + 1,
            rows: ((bbox[3] - bbox[1]) >> shift[1]) as usize + 1,
            start: Vec::new(),
            segs: Vec::new(),
        };
        let mut used = vec![false; g.rows];
        for q in queries
            .iter()
            .filter(|q| (bbox[1]..=bbox[3]).contains(&q[1]))
        {
            used[g.row(q[1])] = true;
        }
        // Each edge's cells in those rows, then the edges placed cell by cell (a counting
        // sort: a CSR table).
        let mut regs: Vec<(u32, u32)> = Vec::with_capacity(edges.len() + edges.len() / 4);
        for (k, e) in edges.iter().enumerate() {
            g.cells_of(e, &used, |c| regs.push((c as u32, k as u32)));
        }
        let mut start = vec![0u32; g.cols * g.rows + 1];
        for &(c, _) in &regs {
            start[c as usize + 1] += 1;
        }
        for c in 1..start.len() {
            start[c] += start[c - 1];
        }
        let mut segs = vec![Seg::default(); regs.len()];
        let mut at = start.clone();
        for &(c, k) in &regs {
            segs[at[c as usize] as usize] = edges[k as usize];
            at[c as usize] += 1;
        }
        (g.start, g.segs) = (start, segs);
        g
    }

    /// The column (row) holding x (y), scaled, in the box.
    fn col(&self, x: i64) -> usize {
        ((x - self.bbox[0]) >> self.shift[0]) as usize
    }

    fn row(&self, y: i64) -> usize {
        ((y - self.bbox[1]) >> self.shift[1]) as usize
    }

    /// Calls `f` with every cell edge `e` passes through in the rows `used`: for each such
    /// row of its heights, the columns of its x over the part of it in the row.
    fn cells_of(&self, e: &Seg, used: &[bool], mut f: impl FnMut(usize)) {
        let (r0, r1) = (self.row(e.y0), self.row(e.y1));
        for r in (r0..=r1).filter(|&r| used[r]) {
            let (c0, c1) = if e.y0 == e.y1 {
                (self.col(e.x0), self.col(e.x1))
            } else {
                let lo = self.bbox[1] + ((r as i64) << self.shift[1]);
                let (ya, yb) = (e.y0.max(lo), e.y1.min(lo + (1 << self.shift[1]) - 1));
                let (xa, xb) = (e.x_at(ya), e.x_at(yb));
                (self.col(xa.min(xb)), self.col(xa.max(xb)))
            };
            for c in c0..=c1 {
                f(self.cols * r + c);
            }
        }
    }

    /// Where point `q` (scaled by 4), one of the grid's queries, lies. Even-odd along the ray
    /// to the nearer side of the box: a line meets each ring's boundary an even number of
    /// times (counting a non-horizontal edge from `y0` up to, not including, `y1`), so the
    /// crossings left of a point not on the boundary have the parity of those right of it.
    fn locate(&self, q: Point) -> Where {
        let [x, y] = q;
        let b = self.bbox;
        if x < b[0] || x > b[2] || y < b[1] || y > b[3] {
            return Where::Outside;
        }
        let (r, c) = (self.row(y), self.col(x));
        let left = x - b[0] <= b[2] - x;
        let cols = if left { 0..=c } else { c..=self.cols - 1 };
        let (mut on, mut crossings) = (false, 0usize);
        for cc in cols {
            let cell = self.cols * r + cc;
            for e in &self.segs[self.start[cell] as usize..self.start[cell + 1] as usize] {
                if e.y0 == e.y1 {
                    on |= e.y0 == y && e.x0 <= x && x <= e.x1;
                } else if e.y0 <= y && y <= e.y1 {
                    let xe = e.x_at(y);
                    on |= xe == x;
                    let beyond = if left { xe < x } else { xe > x };
                    // Each crossing counted once, in the cell holding it.
                    crossings += (y < e.y1 && beyond && self.col(xe) == cc) as usize;
                }
            }
        }
        Where::of(on, crossings)
    }
}

/// Classifies `queries` (coordinates scaled by 4) against the rings of `polygons` (unscaled).
fn locate<'a>(polygons: impl Iterator<Item = &'a Polygon>, queries: &[Point]) -> Vec<Where> {
    let grid = EdgeGrid::new(polygons, None, queries);
    queries.iter().map(|&q| grid.locate(q)).collect()
}

/// Shows a point of the 4× lattice in grid units.
fn show(p: Point) -> String {
    let c = |v: i64| {
        if v % 4 == 0 {
            (v / 4).to_string()
        } else {
            format!("{}", v as f64 / 4.0)
        }
    };
    format!("({}, {})", c(p[0]), c(p[1]))
}

/// Even-odd test of one point (scaled by 4) against one polygon, for naming the culprit.
fn polygon_holds(p: &Polygon, q: Point) -> bool {
    locate(std::iter::once(p), &[q])[0] == Where::Inside
}

/// The box of no point (`[x0, y0, x1, y1]`, empty as x0 > x1).
const EMPTY: [i64; 4] = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];

fn bounding_box(points: impl IntoIterator<Item = Point>) -> [i64; 4] {
    points
        .into_iter()
        .fold(EMPTY, |b, v| union(b, [v[0], v[1], v[0], v[1]]))
}

/// The bounding box of a ring in the diagonal coordinates (x + y, x − y): with its box, its
/// bounding octagon.
fn diagonal_box(ring: &[Point]) -> [i64; 4] {
    bounding_box(ring.iter().map(|v| [v[0] + v[1], v[0] - v[1]]))
}

/// Whether two closed boxes meet.
fn meet(a: [i64; 4], b: [i64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Polygon `pi` of feature `fi`, for an error.
fn feature_site(features: &[Feature], fi: usize, pi: usize) -> Site {
    Site::feature(fi, Some(&features[fi].name)).polygon(pi)
}

fn union(a: [i64; 4], b: [i64; 4]) -> [i64; 4] {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
}

/// How many query points (scaled by 4) lie in each cell of a coarse grid over a box, summed
/// over the cells below and left of each grid corner: whether a box may hold a query is then
/// four look-ups. Conservative: a cell counts whole.
struct QueryGrid {
    /// The box's lower corner and the side of a cell, in grid units.
    x0: i64,
    y0: i64,
    side: i64,
    /// Cells per row and column.
    cells: usize,
    /// `sums[(cells + 1) * y + x]`: the queries in the cells left of x and below y.
    sums: Vec<u32>,
}

impl QueryGrid {
    /// At most this many cells a side: the table stays small beside the edges swept.
    const CELLS: i64 = 128;

    /// The grid of `queries` over `bbox`, with about four cells a query (the table costs what
    /// the queries do), at most [`QueryGrid::CELLS`] a side.
    fn new(queries: &[Point], bbox: [i64; 4]) -> QueryGrid {
        let most = (2.0 * (queries.len() as f64).sqrt()) as i64;
        QueryGrid::with_cells(queries, bbox, most.clamp(1, Self::CELLS))
    }

    /// The grid of `queries` over `bbox`, at most `most` cells a side.
    fn with_cells(queries: &[Point], bbox: [i64; 4], most: i64) -> QueryGrid {
        let extent = (bbox[2] - bbox[0]).max(bbox[3] - bbox[1]).max(0) + 1;
        let side = (extent + most - 1) / most;
        let cells = ((extent + side - 1) / side) as usize;
        let mut g = QueryGrid {
            x0: bbox[0],
            y0: bbox[1],
            side,
            cells,
            sums: vec![0; (cells + 1) * (cells + 1)],
        };
        let w = cells + 1;
        for q in queries {
            // The unit square a query lies in (its lower left corner), clamped to the grid.
            let [cx, cy] = [
                g.cell(q[0].div_euclid(4), g.x0),
                g.cell(q[1].div_euclid(4), g.y0),
            ];
            g.sums[w * (cy + 1) + cx + 1] += 1;
        }
        // Wrapping: the sums are exact modulo 2^32, and no box holds as many queries.
        for y in 1..w {
            for x in 1..w {
                let (l, d, ld) = (
                    g.sums[w * y + x - 1],
                    g.sums[w * (y - 1) + x],
                    g.sums[w * (y - 1) + x - 1],
                );
                let s = &mut g.sums[w * y + x];
                *s = s.wrapping_add(l).wrapping_add(d).wrapping_sub(ld);
            }
        }
        g
    }

    /// The cell (along one axis) holding grid coordinate `v`, with `lo` the grid's start.
    fn cell(&self, v: i64, lo: i64) -> usize {
        ((v - lo) / self.side).clamp(0, self.cells as i64 - 1) as usize
    }

    /// Whether a query may lie in the closed box `b` (grid units): one lies in a cell it
    /// meets. A query in `b` has its unit square's corner in `b`, hence in such a cell.
    fn any_in(&self, b: [i64; 4]) -> bool {
        if b[0] > b[2] {
            return false;
        }
        let w = self.cells + 1;
        let (x0, x1) = (self.cell(b[0], self.x0), self.cell(b[2], self.x0) + 1);
        let (y0, y1) = (self.cell(b[1], self.y0), self.cell(b[3], self.y0) + 1);
        let s = |x: usize, y: usize| self.sums[w * y + x];
        s(x1, y1)
            .wrapping_sub(s(x0, y1))
            .wrapping_sub(s(x1, y0))
            .wrapping_add(s(x0, y0))
            > 0
    }
}

/// Checks that every feature of `layout` lies in its closed domain `domain` (SPEC: touching
/// and running along the boundary allowed). Assumes both already passed the ring and
/// disjointness rules.
pub(crate) fn check_inside_domain(layout: &Layout, domain: &[Polygon]) -> Result<(), InputError> {
    let features = layout.features();
    // Each polygon's bounding box (its outer ring's), and theirs together.
    let boxes: Vec<[i64; 4]> = features
        .iter()
        .flat_map(|f| &f.polygons)
        .map(|p| {
            p.rings
                .first()
                .map_or(EMPTY, |r| bounding_box(r.iter().copied()))
        })
        .collect();
    let bbox = boxes.iter().fold(EMPTY, |a, b| union(a, *b));
    if bbox[0] > bbox[2] {
        return Ok(()); // no feature has a point
    }
    // The quarter points of every unit step of the domain's boundary, within the features'
    // bounding box (no feature can hold the others).
    let mut queries: Vec<Point> = Vec::new();
    let mut origin: Vec<[usize; 3]> = Vec::new();
    for (pi, p) in domain.iter().enumerate() {
        for (ri, r) in p.rings.iter().enumerate() {
            for (ei, (a, b)) in ring_edges(r).enumerate() {
                if !meet(bounding_box([a, b]), bbox) {
                    continue; // its points lie in its box
                }
                let (st, n) = steps(a, b);
                for t in 0..n {
                    let c = [a[0] + t * st[0], a[1] + t * st[1]];
                    for k in [1, 3] {
                        let q = [4 * c[0] + k * st[0], 4 * c[1] + k * st[1]];
                        if (4 * bbox[0]..=4 * bbox[2]).contains(&q[0])
                            && (4 * bbox[1]..=4 * bbox[3]).contains(&q[1])
                        {
                            queries.push(q);
                            origin.push([pi, ri, ei]);
                        }
                    }
                }
            }
        }
    }
    // Only the polygons whose bounding octagon holds a query can hold one, so the sweep takes
    // only their edges (most copper lies away from the board's edge, and a ground pour that
    // follows a rounded board corner at a clearance holds the corner's points in its box, not
    // in its octagon). Exact: a polygon's rings hold a point an odd number of times iff the
    // polygon does, so leaving out polygons that hold none of the points changes no parity.
    // The coarse grid tells the boxes that may hold one; the queries in the rows of such a
    // box are then looked at.
    let grid = QueryGrid::new(&queries, bbox);
    let mut by_y = queries.clone();
    by_y.sort_unstable_by_key(|q| (q[1], q[0]));
    let octagon_holds_one = |p: &Polygon, b: [i64; 4]| {
        let from = by_y.partition_point(|q| q[1] < 4 * b[1]);
        let mut in_box = by_y[from..]
            .iter()
            .take_while(|q| q[1] <= 4 * b[3])
            .filter(|q| (4 * b[0]..=4 * b[2]).contains(&q[0]));
        // The extremes of x + y and x − y, found at the first query in the box.
        let ring = p.rings.first().map_or(&[][..], |r| &r[..]);
        let mut diagonals = None;
        in_box.any(|q| {
            let d = *diagonals.get_or_insert_with(|| diagonal_box(ring));
            (4 * d[0]..=4 * d[2]).contains(&(q[0] + q[1]))
                && (4 * d[1]..=4 * d[3]).contains(&(q[0] - q[1]))
        })
    };
    let near = features
        .iter()
        .flat_map(|f| &f.polygons)
        .zip(&boxes)
        .filter(|(p, b)| grid.any_in(**b) && octagon_holds_one(p, **b))
        .map(|(p, _)| p);
    let hits = locate(near, &queries);
    if let Some(k) = hits.iter().position(|&w| w == Where::Inside) {
        let q = queries[k];
        let [pi, ri, ei] = origin[k];
        let culprit = features.iter().enumerate().find_map(|(fi, f)| {
            f.polygons
                .iter()
                .position(|p| polygon_holds(p, q))
                .map(|pj| (fi, pj))
        });
        let (fi, pj) = culprit.unwrap_or((0, 0));
        let site = feature_site(features, fi, pj);
        let other = Site::domain().polygon(pi).ring(ri).edge(ei);
        let message = format!(
            "{site}: the domain boundary ({other}) passes through its interior at {}: a feature must lie inside the domain (touching or running along its boundary is allowed)",
            show(q)
        );
        return Err(InputError::pair(K::CrossesDomain, &site, &other, message));
    }
    check_interior_points(features, domain)
}

/// Checks that one interior point of each polygon of `features` lies in the domain: a quarter
/// unit inside from the middle of the first step of its outer ring.
fn check_interior_points(features: &[Feature], domain: &[Polygon]) -> Result<(), InputError> {
    let mut probes: Vec<Point> = Vec::new();
    let mut owners: Vec<(usize, usize)> = Vec::new();
    for (fi, f) in features.iter().enumerate() {
        for (pi, p) in f.polygons.iter().enumerate() {
            let Some(r) = p.rings.first().filter(|r| r.len() >= 3) else {
                continue;
            };
            let (a, b) = (r[0], r[1]);
            let (st, _) = steps(a, b);
            let ccw = signed_area2(r) > 0;
            let n = if ccw {
                [-st[1], st[0]]
            } else {
                [st[1], -st[0]]
            };
            probes.push([4 * a[0] + 2 * st[0] + n[0], 4 * a[1] + 2 * st[1] + n[1]]);
            owners.push((fi, pi));
        }
    }
    let inside = locate(domain.iter(), &probes);
    if let Some(k) = inside.iter().position(|&w| w != Where::Inside) {
        let (fi, pi) = owners[k];
        let site = feature_site(features, fi, pi);
        let other = Site::domain();
        let message = format!(
            "{site} lies outside the domain (its interior point {} is not in it): a feature must lie inside the domain",
            show(probes[k])
        );
        return Err(InputError::pair(K::OutsideDomain, &site, &other, message));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An 8 × 8 square with a 4 × 4 hole, and a diamond touching it at (8, 4).
    fn square_with_hole_and_diamond() -> [Polygon; 2] {
        let sq = Polygon::new(
            vec![[0, 0], [8, 0], [8, 8], [0, 8]],
            vec![vec![[2, 2], [2, 6], [6, 6], [6, 2]]],
        );
        let diamond = Polygon::new(vec![[12, 0], [16, 4], [12, 8], [8, 4]], vec![]);
        [sq, diamond]
    }

    #[test]
    fn even_odd_with_boundary() {
        let ps = square_with_hole_and_diamond();
        let q = |x: f64, y: f64| [(4.0 * x) as i64, (4.0 * y) as i64];
        let got = locate(
            ps.iter(),
            &[
                q(1.0, 1.0),
                q(4.0, 4.0),
                q(0.0, 3.0),
                q(2.0, 4.0),
                q(12.0, 4.0),
                q(10.0, 2.0),
                q(9.75, 2.0),
                q(20.0, 1.0),
                q(8.0, 4.0),
            ],
        );
        use Where::*;
        assert_eq!(
            got,
            [
                Inside, Outside, OnBoundary, OnBoundary, Inside, OnBoundary, Outside, Outside,
                OnBoundary
            ]
        );
    }

    /// The grid never misses a query in a box (cells of side 1 and of side 3 here, and the
    /// coarser ones five queries get by default; boxes touching a query at each of their
    /// sides), and finds none where no cell has one.
    #[test]
    fn query_grid_is_conservative() {
        let queries: Vec<Point> = vec![[5, 7], [40, 0], [-6, 23], [100, 100], [62, 62]];
        for (extent, fine) in [(20, true), (300, true), (20, false), (300, false)] {
            let bbox = [-3, -2, extent, extent];
            let g = if fine {
                QueryGrid::with_cells(&queries, bbox, QueryGrid::CELLS)
            } else {
                QueryGrid::new(&queries, bbox)
            };
            let mut misses = 0;
            for x0 in -4..30 {
                for y0 in -4..30 {
                    for (w, h) in [(0, 0), (1, 2), (6, 3), (40, 40)] {
                        let b = [x0, y0, x0 + w, y0 + h];
                        let holds = queries.iter().any(|q| {
                            (4 * b[0]..=4 * b[2]).contains(&q[0])
                                && (4 * b[1]..=4 * b[3]).contains(&q[1])
                        });
                        assert!(
                            !holds || g.any_in(b),
                            "{b:?} holds a query, extent {extent}"
                        );
                        misses += !g.any_in(b) as usize;
                    }
                }
            }
            assert!(misses > 0 || !fine);
        }
        assert!(!QueryGrid::new(&queries, [0, 0, 9, 9]).any_in(EMPTY));
    }

    /// Every grid (one cell, a few, one per unit or finer) and both rays (left and right,
    /// whichever side is nearer) agree with a scan of all the edges along the ray to the
    /// right: every quarter point of a window around the rings, their corners and edges
    /// included.
    #[test]
    fn grids_agree_with_a_scan_of_every_edge() {
        let ps = square_with_hole_and_diamond();
        let segs: Vec<Seg> = ps
            .iter()
            .flat_map(|p| p.rings.iter())
            .flat_map(|r| ring_edges(r))
            .map(|(a, b)| Seg::new(a, b))
            .collect();
        let scan = |[x, y]: Point| {
            let (mut on, mut right) = (false, 0);
            for e in &segs {
                if e.y0 == e.y1 {
                    on |= e.y0 == y && e.x0 <= x && x <= e.x1;
                } else if e.y0 <= y && y <= e.y1 {
                    let xe = e.x_at(y);
                    on |= xe == x;
                    right += (y < e.y1 && xe > x) as usize;
                }
            }
            Where::of(on, right)
        };
        let qs: Vec<Point> = (-2..40)
            .flat_map(|y| (-4..80).map(move |x| [x, y]))
            .collect();
        let want: Vec<Where> = qs.iter().map(|&q| scan(q)).collect();
        for side in [1, 2, 3, 7, 16, 100] {
            let g = EdgeGrid::new(ps.iter(), Some(side), &qs);
            let got: Vec<Where> = qs.iter().map(|&q| g.locate(q)).collect();
            assert_eq!(got, want, "{side} cells a side");
            // Built for a few of the points (the other rows left empty), it locates those.
            for (every, from) in [(97, 0), (13, 5), (1000, 0)] {
                let (few, want): (Vec<Point>, Vec<Where>) =
                    (qs.iter().zip(&want).skip(from).step_by(every)).unzip();
                let g = EdgeGrid::new(ps.iter(), Some(side), &few);
                let got: Vec<Where> = few.iter().map(|&q| g.locate(q)).collect();
                assert_eq!(got, want, "{side} cells a side, every {every}th point");
            }
        }
        assert_eq!(locate(ps.iter(), &qs), want);
        assert!(locate([].iter(), &qs).iter().all(|&w| w == Where::Outside));
        for w in [Where::Inside, Where::Outside, Where::OnBoundary] {
            assert!(want.contains(&w));
        }
    }
}
