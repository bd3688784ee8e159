//! The geometric rules: simple rings, holes strictly inside their outer ring and apart, and
//! components pairwise disjoint as closed sets. Exact integer arithmetic, O(n log n) in the
//! number n of edges.
//!
//! # Algorithm
//!
//! Two rings' boundaries are allowed no common point at all, and a ring's edges only the
//! vertex that consecutive edges share. So first every *edge pair* that meets otherwise is
//! looked for, over all rings at once, and only when there is none the *nesting* of the
//! (then pairwise disjoint, simple) rings is worked out and checked.
//!
//! 1. Consecutive edges that fold back onto each other (opposite directions) are found in one
//!    pass, repeated vertices by sorting all vertices.
//! 2. A sweep line moves over x through the distinct vertex x-coordinates (the method of
//!    Shamos and Hoey). Its status, an ordered set (`BTreeSet`), holds the non-vertical edges
//!    crossing the line, ordered by y just right of the later of two edges' left ends; the
//!    edges met so far do not cross, so that order is fixed while both are in the set. An edge
//!    is tested exactly against its neighbours whenever it gets new ones (insertion, and the
//!    removal of an edge between two). Then the leftmost bad meeting of two edges that are
//!    both in the status before its x is found by the time the line gets there (the classic
//!    argument: the edges between two meeting edges all run into the meeting point, and of the
//!    consecutive pairs there at least one is not a pair of consecutive ring edges). What
//!    happens *on* a line x = X is checked there before the status changes: a vertex on X on
//!    an edge crossing X (a look-up in the status), an edge crossing X through the inside of
//!    a vertical edge on X (a look-up), and a vertex inside a vertical edge (a binary search
//!    among the vertices on X). Every reported pair is tested exactly, so a report is never
//!    wrong; what the argument shows is that none is missed.
//! 3. In the same sweep, when the line reaches a ring's lowest leftmost vertex v, the edge
//!    just below v in the status (the first one a ray from just right of v downwards meets) is
//!    looked up. If its ring s has its inside above that edge (from the edge's direction and
//!    s's orientation), v lies in s and s is the innermost ring holding v's ring; otherwise
//!    v's ring has the same innermost enclosing ring as s. Resolving these links gives every
//!    ring's parent in O(n).
//! 4. The layout is valid iff every hole's parent is its own outer ring and every outer ring's
//!    parent is none or a hole of another polygon. Of the rings that break this, the least
//!    deeply nested one is reported (its ancestors are in order, which makes the cause plain).
//!
//! Each sweep event costs O(log n): O(n log n) time and O(n) memory in all.

use std::cmp::Ordering;
use std::collections::BTreeSet;
use std::ops::Bound::{Excluded, Unbounded};

use super::domain::check_inside_domain;
use super::error::{InputError, InputErrorKind as K, Site};
use crate::layout::geom::{signed_area2, Layout, Point, Polygon};

/// Runs the geometric checks of the specification (SPEC, "The quadtree of a set of polygons")
/// on a layout: every ring has at least 3 vertices and non-zero octilinear edges (as
/// [`Layout::new`] also checks), every ring is simple, every hole lies strictly inside its
/// outer ring and apart from the other holes, and all components (polygons, of one feature or
/// of different ones) are pairwise disjoint as closed sets: no crossing, overlap or touching,
/// not even at one point, and no component inside another one except in a hole of it.
///
/// Exact integer arithmetic; O(n log n) time for n edges (a sweep line, see the module
/// source). A polygon without rings is empty and ignored. The first violation found is
/// reported, naming both parties where there are two.
pub fn validate_layout(layout: &Layout) -> Result<(), InputError> {
    for (fi, f) in layout.features().iter().enumerate() {
        let site = Site::feature(fi, Some(&f.name));
        for (pi, p) in f.polygons.iter().enumerate() {
            for (ri, r) in p.rings.iter().enumerate() {
                check_ring_edges(r, || site.polygon(pi).ring(ri))?;
            }
        }
    }
    if let Some(domain) = layout.domain() {
        for (pi, p) in domain.iter().enumerate() {
            for (ri, r) in p.rings.iter().enumerate() {
                check_ring_edges(r, || Site::domain().polygon(pi).ring(ri))?;
            }
        }
    }
    let rings = Rings::new(layout);
    match rings.sweep() {
        Err(bad) => return Err(rings.meeting_error(layout, bad)),
        Ok(links) => rings.check_nesting(layout, &links)?,
    }
    if let Some(domain) = layout.domain() {
        let rings = Rings::domain(domain);
        match rings.sweep() {
            Err(bad) => return Err(rings.meeting_error(layout, bad)),
            Ok(links) => rings.check_nesting(layout, &links)?,
        }
        check_inside_domain(layout, domain)?;
    }
    Ok(())
}

/// Checks a ring's edges (the ring stored open): at least 3 vertices, no zero-length edge,
/// every edge octilinear. Positions and edges are numbered as in the file.
pub(crate) fn check_ring_edges(ring: &[Point], site: impl Fn() -> Site) -> Result<(), InputError> {
    if ring.len() < 3 {
        return Err(InputError::at(
            K::RingTooShort,
            &site(),
            format!("the ring has {} vertices; it needs at least 3", ring.len()),
        ));
    }
    let n = ring.len();
    for (k, (a, b)) in ring.iter().zip(ring.iter().cycle().skip(1)).enumerate() {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        if dx == 0 && dy == 0 {
            return Err(InputError::at(
                K::ZeroLengthEdge,
                &site().edge(k),
                format!(
                    "positions {k} and {} are both [{}, {}]: a zero-length edge",
                    k + 1,
                    a[0],
                    a[1]
                ),
            ));
        }
        if !(dx == 0 || dy == 0 || dx.abs() == dy.abs()) {
            let last = if k + 1 == n {
                " (the closing edge)"
            } else {
                ""
            };
            return Err(InputError::at(
                K::NotOctilinear,
                &site().edge(k),
                format!(
                    "[{}, {}]-[{}, {}]{last} is not octilinear: it needs dx = 0, dy = 0 or |dx| = |dy|",
                    a[0], a[1], b[0], b[1]
                ),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Exact predicates.

fn cross(o: Point, a: Point, b: Point) -> i128 {
    (a[0] - o[0]) as i128 * (b[1] - o[1]) as i128 - (a[1] - o[1]) as i128 * (b[0] - o[0]) as i128
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    cross(a, b, p) == 0
        && a[0].min(b[0]) <= p[0]
        && p[0] <= a[0].max(b[0])
        && a[1].min(b[1]) <= p[1]
        && p[1] <= a[1].max(b[1])
}

/// A common point of the closed segments a–b and c–d, as `(x·den, y·den, den)`, den > 0.
fn meeting_point(a: Point, b: Point, c: Point, d: Point) -> Option<[i128; 3]> {
    let whole = |p: Point| Some([p[0] as i128, p[1] as i128, 1]);
    if on_segment(a, b, c) {
        return whole(c);
    }
    if on_segment(a, b, d) {
        return whole(d);
    }
    if on_segment(c, d, a) {
        return whole(a);
    }
    if on_segment(c, d, b) {
        return whole(b);
    }
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    if d1.signum() * d2.signum() < 0 && d3.signum() * d4.signum() < 0 {
        // c + (d - c)·t with t = d1 / (d1 - d2).
        let mut den = d1 - d2;
        let mut x = c[0] as i128 * den + (d[0] - c[0]) as i128 * d1;
        let mut y = c[1] as i128 * den + (d[1] - c[1]) as i128 * d1;
        if den < 0 {
            (den, x, y) = (-den, -x, -y);
        }
        return Some([x, y, den]);
    }
    None
}

fn show_point(p: [i128; 3]) -> String {
    let coord = |v: i128| {
        if v % p[2] == 0 {
            (v / p[2]).to_string()
        } else {
            (v as f64 / p[2] as f64).to_string()
        }
    };
    format!("({}, {})", coord(p[0]), coord(p[1]))
}

fn dir(a: Point, b: Point) -> [i64; 2] {
    [(b[0] - a[0]).signum(), (b[1] - a[1]).signum()]
}

// ---------------------------------------------------------------------------------------------
// All rings in one flat array.

/// Ring `g` has vertices `pts[start[g]..start[g + 1]]`; edge `k` runs from vertex `k` to the
/// next vertex of its ring.
struct Rings {
    pts: Vec<Point>,
    ring_of: Vec<usize>,
    start: Vec<usize>,
    /// Feature, polygon and ring index of each ring.
    meta: Vec<[usize; 3]>,
    /// Counter-clockwise?
    ccw: Vec<bool>,
    /// The rings of the mesh domain rather than of the features.
    domain: bool,
}

/// Two edges that meet where they must not.
#[derive(Clone, Copy, Debug)]
struct Meeting(usize, usize);

/// What the sweep found below a ring's lowest leftmost vertex.
#[derive(Clone, Copy, Debug)]
enum Link {
    /// Not reached (cannot happen after a complete sweep).
    Unset,
    /// Nothing below: the ring is not inside any other.
    Top,
    /// The edge just below is of ring `.0`; `.1`: the vertex lies inside that ring.
    Below(usize, bool),
}

const PROBE: usize = usize::MAX;

/// A non-vertical edge in the sweep status (left end, slope −1, 0 or 1, edge id), or a probe
/// point `(x, y / 2)` with odd `y` (id [`PROBE`]), which sorts between edges whose y at `x` is
/// below `y / 2` and those above.
#[derive(Clone, Copy, Debug)]
struct Key {
    x: i64,
    y: i64,
    slope: i64,
    id: usize,
}

impl Key {
    fn probe(x: i64, y2: i64) -> Key {
        Key {
            x,
            y: y2,
            slope: 0,
            id: PROBE,
        }
    }

    fn y_at(&self, x: i64) -> i64 {
        self.y + (x - self.x) * self.slope
    }
}

impl Ord for Key {
    fn cmp(&self, o: &Key) -> Ordering {
        match (self.id == PROBE, o.id == PROBE) {
            (false, false) => {
                if self.id == o.id {
                    return Ordering::Equal;
                }
                let x = self.x.max(o.x);
                self.y_at(x)
                    .cmp(&o.y_at(x))
                    .then(self.slope.cmp(&o.slope))
                    .then(self.id.cmp(&o.id))
            }
            (false, true) => (2 * self.y_at(o.x)).cmp(&o.y),
            (true, false) => (2 * o.y_at(self.x)).cmp(&self.y).reverse(),
            (true, true) => (self.x, self.y).cmp(&(o.x, o.y)),
        }
    }
}

impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Key) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl PartialEq for Key {
    fn eq(&self, o: &Key) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Key {}

impl Rings {
    fn new(layout: &Layout) -> Rings {
        let n = layout.edge_count();
        let mut r = Rings::empty(n, false);
        for (fi, f) in layout.features().iter().enumerate() {
            r.push(fi, &f.polygons);
        }
        r
    }

    /// The rings of a mesh domain, checked like one feature's.
    fn domain(polygons: &[Polygon]) -> Rings {
        let n = polygons.iter().flat_map(|p| &p.rings).map(Vec::len).sum();
        let mut r = Rings::empty(n, true);
        r.push(0, polygons);
        r
    }

    fn empty(edges: usize, domain: bool) -> Rings {
        Rings {
            pts: Vec::with_capacity(edges),
            ring_of: Vec::with_capacity(edges),
            start: vec![0],
            meta: Vec::new(),
            ccw: Vec::new(),
            domain,
        }
    }

    fn push(&mut self, fi: usize, polygons: &[Polygon]) {
        for (pi, p) in polygons.iter().enumerate() {
            for (ri, ring) in p.rings.iter().enumerate() {
                let g = self.meta.len();
                self.pts.extend_from_slice(ring);
                self.ring_of.extend(std::iter::repeat_n(g, ring.len()));
                self.start.push(self.pts.len());
                self.meta.push([fi, pi, ri]);
                self.ccw.push(signed_area2(ring) > 0);
            }
        }
    }

    fn next(&self, k: usize) -> usize {
        let g = self.ring_of[k];
        if k + 1 == self.start[g + 1] {
            self.start[g]
        } else {
            k + 1
        }
    }

    fn prev(&self, k: usize) -> usize {
        let g = self.ring_of[k];
        if k == self.start[g] {
            self.start[g + 1] - 1
        } else {
            k - 1
        }
    }

    fn seg(&self, e: usize) -> (Point, Point) {
        (self.pts[e], self.pts[self.next(e)])
    }

    /// The sweep key of a non-vertical edge.
    fn key(&self, e: usize) -> Key {
        let (a, b) = self.seg(e);
        let (l, r) = if a[0] < b[0] { (a, b) } else { (b, a) };
        Key {
            x: l[0],
            y: l[1],
            slope: (r[1] - l[1]).signum(),
            id: e,
        }
    }

    /// Do edges e and f meet where they must not? Exact.
    fn bad_pair(&self, e: usize, f: usize) -> bool {
        if e == f {
            return false;
        }
        let ((a, b), (c, d)) = (self.seg(e), self.seg(f));
        if meeting_point(a, b, c, d).is_none() {
            return false;
        }
        if self.ring_of[e] == self.ring_of[f] {
            // Consecutive edges may share their common vertex, unless they fold back.
            if self.next(e) == f {
                return dir(a, b) == dir(d, c);
            }
            if self.next(f) == e {
                return dir(c, d) == dir(b, a);
            }
        }
        true
    }

    fn test(&self, e: usize, f: usize) -> Result<(), Meeting> {
        if self.bad_pair(e, f) {
            Err(Meeting(e, f))
        } else {
            Ok(())
        }
    }

    /// Steps 1–3 of the module doc: a bad meeting, or the link of every ring.
    fn sweep(&self) -> Result<Vec<Link>, Meeting> {
        let n = self.pts.len();
        // Folds.
        for k in 0..n {
            let p = self.prev(k);
            if p != k && self.bad_pair(p, k) {
                return Err(Meeting(p, k));
            }
        }
        // Vertices by (x, y); a repeated vertex.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_unstable_by_key(|&k| (self.pts[k][0], self.pts[k][1], k));
        for w in order.windows(2) {
            if self.pts[w[0]] == self.pts[w[1]] {
                return Err(Meeting(w[0], w[1]));
            }
        }
        // Edge events.
        let mut starts: Vec<(i64, usize)> = Vec::with_capacity(n);
        let mut ends: Vec<(i64, usize)> = Vec::with_capacity(n);
        let mut verticals: Vec<(i64, i64, i64, usize)> = Vec::new();
        for e in 0..n {
            let (a, b) = self.seg(e);
            if a[0] == b[0] {
                verticals.push((a[0], a[1].min(b[1]), a[1].max(b[1]), e));
            } else {
                starts.push((a[0].min(b[0]), e));
                ends.push((a[0].max(b[0]), e));
            }
        }
        starts.sort_unstable();
        ends.sort_unstable();
        verticals.sort_unstable();

        let mut links = vec![Link::Unset; self.meta.len()];
        let mut seen = vec![false; self.meta.len()];
        let mut status: BTreeSet<Key> = BTreeSet::new();
        let (mut si, mut ei, mut vi) = (0, 0, 0);
        let mut i = 0;
        while i < n {
            let x = self.pts[order[i]][0];
            let mut j = i;
            while j < n && self.pts[order[j]][0] == x {
                j += 1;
            }
            let here = &order[i..j];
            i = j;

            // On the line x: a vertex on an edge crossing or ending at x.
            for &v in here {
                let y = self.pts[v][1];
                for e in status.range((Excluded(Key::probe(x, 2 * y - 1)), Unbounded)) {
                    if e.y_at(x) != y {
                        break;
                    }
                    if e.id != v && self.next(e.id) != v {
                        self.test(e.id, v)?;
                    }
                }
            }
            // On the line x: vertical edges against crossing edges and vertices.
            while vi < verticals.len() && verticals[vi].0 <= x {
                let (_, y0, y1, e) = verticals[vi];
                vi += 1;
                if let Some(f) = status
                    .range((Excluded(Key::probe(x, 2 * y0 + 1)), Unbounded))
                    .next()
                {
                    if f.y_at(x) < y1 {
                        self.test(e, f.id)?;
                    }
                }
                let w = here.partition_point(|&w| self.pts[w][1] <= y0);
                if let Some(&w) = here.get(w) {
                    if self.pts[w][1] < y1 {
                        self.test(e, w)?;
                    }
                }
            }
            // Edges ending at x leave; their neighbours become adjacent.
            while ei < ends.len() && ends[ei].0 <= x {
                let key = self.key(ends[ei].1);
                ei += 1;
                let below = status.range(..key).next_back().copied();
                let above = status.range((Excluded(key), Unbounded)).next().copied();
                status.remove(&key);
                if let (Some(p), Some(q)) = (below, above) {
                    self.test(p.id, q.id)?;
                }
            }
            // Edges starting at x enter.
            while si < starts.len() && starts[si].0 <= x {
                let key = self.key(starts[si].1);
                si += 1;
                status.insert(key);
                if let Some(p) = status.range(..key).next_back() {
                    self.test(p.id, key.id)?;
                }
                if let Some(q) = status.range((Excluded(key), Unbounded)).next() {
                    self.test(key.id, q.id)?;
                }
            }
            // Rings whose lowest leftmost vertex is here: what lies just below it?
            for &v in here {
                let g = self.ring_of[v];
                if seen[g] {
                    continue;
                }
                seen[g] = true;
                let y = self.pts[v][1];
                links[g] = match status.range(..Key::probe(x, 2 * y - 1)).next_back() {
                    None => Link::Top,
                    Some(e) => {
                        let s = self.ring_of[e.id];
                        let (a, b) = self.seg(e.id);
                        Link::Below(s, (b[0] > a[0]) == self.ccw[s])
                    }
                };
            }
        }
        Ok(links)
    }

    fn site(&self, layout: &Layout, g: usize) -> Site {
        let [fi, pi, ri] = self.meta[g];
        if self.domain {
            return Site::domain().polygon(pi).ring(ri);
        }
        let name = layout.features().get(fi).map(|f| f.name.as_str());
        Site::feature(fi, name).polygon(pi).ring(ri)
    }

    fn edge_text(&self, e: usize) -> String {
        let (a, b) = self.seg(e);
        let k = e - self.start[self.ring_of[e]];
        format!("edge {k} [{}, {}]-[{}, {}]", a[0], a[1], b[0], b[1])
    }

    /// The error for two edges that meet.
    fn meeting_error(&self, layout: &Layout, Meeting(mut e, mut f): Meeting) -> InputError {
        // Report in input order: the lower ring (then edge) first.
        if (self.ring_of[f], f) < (self.ring_of[e], e) {
            (e, f) = (f, e);
        }
        let (ge, gf) = (self.ring_of[e], self.ring_of[f]);
        let ((a, b), (c, d)) = (self.seg(e), self.seg(f));
        let at = meeting_point(a, b, c, d)
            .map_or_else(String::new, |p| format!(" at {}", show_point(p)));
        let (se, sf) = (self.site(layout, ge), self.site(layout, gf));
        let (me, mf) = (self.meta[ge], self.meta[gf]);
        let edge_site = |s: &Site, e: usize| s.edge(e - self.start[self.ring_of[e]]);
        if ge == gf {
            let detail = format!(
                "{} and {} meet{at}: a ring must be simple (only consecutive edges may meet, at their common vertex)",
                self.edge_text(e),
                self.edge_text(f)
            );
            let mut err = InputError::at(K::SelfIntersection, &se, detail);
            err.inner.other = Some(edge_site(&se, f));
            err.inner.site = Some(edge_site(&se, e));
            return err;
        }
        if me[0] == mf[0] && me[1] == mf[1] {
            // One polygon: outer against hole, or two holes.
            let (lo, hi) = (me[2], mf[2]);
            let poly = se.polygon_only();
            let (kind, rule) = if lo == 0 {
                (
                    K::HoleNotInside,
                    "a hole must lie strictly inside its outer ring, not touching it",
                )
            } else {
                (
                    K::HolesOverlap,
                    "the holes of a polygon must be disjoint, not even touching",
                )
            };
            let message = format!(
                "{poly}: ring {lo} {} and ring {hi} {} meet{at}: {rule}",
                self.edge_text(e),
                self.edge_text(f)
            );
            return InputError::pair(kind, &edge_site(&se, e), &edge_site(&sf, f), message);
        }
        let message = format!(
            "{se}, {} meets {sf}, {}{at}: components must be disjoint (no crossing, overlap or touching, not even at a point)",
            self.edge_text(e),
            self.edge_text(f)
        );
        InputError::pair(
            K::ComponentsIntersect,
            &edge_site(&se, e),
            &edge_site(&sf, f),
            message,
        )
    }

    /// Step 4 of the module doc.
    fn check_nesting(&self, layout: &Layout, links: &[Link]) -> Result<(), InputError> {
        let rings = links.len();
        const NEW: u8 = 0;
        const BUSY: u8 = 1;
        const DONE: u8 = 2;
        // Parents, from the links (iteratively: chains can be long).
        let mut parent: Vec<Option<usize>> = vec![None; rings];
        let mut state = vec![NEW; rings];
        let mut stack = Vec::new();
        for g0 in 0..rings {
            if state[g0] == DONE {
                continue;
            }
            state[g0] = BUSY;
            stack.push(g0);
            while let Some(&g) = stack.last() {
                match links[g] {
                    Link::Below(s, false) if state[s] == NEW => {
                        state[s] = BUSY;
                        stack.push(s);
                        continue;
                    }
                    Link::Below(s, false) if state[s] == DONE => parent[g] = parent[s],
                    Link::Below(s, true) => parent[g] = Some(s),
                    // A cycle (impossible once no edges meet) or no link: top level.
                    _ => parent[g] = None,
                }
                state[g] = DONE;
                stack.pop();
            }
        }
        // Depths.
        let mut depth = vec![0usize; rings];
        let mut state = vec![NEW; rings];
        for g0 in 0..rings {
            let mut g = g0;
            while state[g] == NEW {
                state[g] = BUSY;
                stack.push(g);
                match parent[g] {
                    Some(p) if state[p] != BUSY => g = p,
                    _ => break,
                }
            }
            while let Some(g) = stack.pop() {
                depth[g] = match parent[g] {
                    Some(p) if state[p] == DONE => depth[p] + 1,
                    _ => 0,
                };
                state[g] = DONE;
            }
        }
        let outer_of = |g: usize| g - self.meta[g][2];
        let fails = |g: usize| {
            if self.meta[g][2] == 0 {
                // An outer ring lies in no polygon's material: at top level or in a hole of
                // another polygon.
                matches!(parent[g], Some(p) if self.meta[p][2] == 0 || outer_of(p) == g)
            } else {
                parent[g] != Some(outer_of(g))
            }
        };
        let Some(g) = (0..rings)
            .filter(|&g| fails(g))
            .min_by_key(|&g| (depth[g], g))
        else {
            return Ok(());
        };
        let site = self.site(layout, g);
        let outer = outer_of(g);
        if self.meta[g][2] == 0 {
            let p = parent[g].unwrap_or(g);
            if self.meta[p][2] == 0 {
                let other = self.site(layout, p);
                let message = format!(
                    "{site} lies inside {other}, not in a hole of it: components must be disjoint"
                );
                return Err(InputError::pair(K::ComponentInside, &site, &other, message));
            }
            // Inside one of its own holes: that hole is not inside the outer ring.
            return Err(InputError::at(
                K::HoleNotInside,
                &self.site(layout, p),
                "the hole is not inside its polygon's outer ring (ring 0), it holds it",
            ));
        }
        // A hole whose innermost enclosing ring is not its outer ring: is the outer ring an
        // ancestor at all? If so, the ring just below it on the way up is another hole.
        let mut below = g;
        let mut up = parent[g];
        let mut steps = 0;
        while let Some(p) = up {
            if p == outer || steps > rings {
                break;
            }
            below = p;
            up = parent[p];
            steps += 1;
        }
        if up == Some(outer) && below != g && outer_of(below) == outer && self.meta[below][2] != 0 {
            let other = self.site(layout, below);
            let message = format!(
                "{site} lies inside ring {} (hole) of the same polygon: the holes of a polygon must be disjoint",
                self.meta[below][2]
            );
            return Err(InputError::pair(K::HolesOverlap, &site, &other, message));
        }
        let mut err = InputError::at(
            K::HoleNotInside,
            &site,
            "the hole is not inside its polygon's outer ring (ring 0)",
        );
        if let Some(p) = parent[g] {
            if self.meta[p][0] != self.meta[g][0] || self.meta[p][1] != self.meta[g][1] {
                let other = self.site(layout, p);
                err.inner.message.push_str(&format!("; it lies in {other}"));
                err.inner.other = Some(other);
            }
        }
        Err(err)
    }
}
