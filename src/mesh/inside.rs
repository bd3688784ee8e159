//! Which pieces of each leaf lie inside the mesh domain (SPEC, "The mesh domain").
//!
//! The domain's boundary splits the squares whose open interior it meets, down to unit cells;
//! every tree of the layout refines those splits, so each of its leaves lies in one square
//! the boundary does not split: wholly inside, wholly outside, or a unit cell cut along a
//! diagonal. The descent here visits those squares in Morton order, carrying each square's
//! domain edges (those meeting its open interior) and whether one point of it lies inside,
//! its *probe* (x + 1/4, y + 1/2) for the corner (x, y). No boundary of integer octilinear
//! edges passes through a probe (x and y are not integers, nor are x + y and x − y), so a
//! child's probe is inside if its parent's is and the axis-parallel path between them crosses
//! the boundary an even number of times. Only squares not wholly inside are looked up among
//! the leaves.

use std::ops::Range;

use crate::error::Error;
use crate::key::Key;
use crate::layout::geom::{Layout, Point};
use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::Ctx;
use crate::slices::Sparse;
use crate::tree::lower_bound_from;

/// Bit of the pieces bytes: the domain's boundary cuts the leaf (a unit cell) ...
pub(super) const CUT: u8 = 16;
/// ... along its SW–NE diagonal.
pub(super) const SLASH: u8 = 32;

/// Leaf `i`'s pieces byte in `dsides` (see [`domain_sides`]): bits (S, E, N, W) of its
/// pieces' sides inside the domain, with [`CUT`] and [`SLASH`].
#[inline]
pub(super) fn pieces_at(dsides: &Sparse<u8>, i: usize) -> u8 {
    flip_sides(dsides.get(i))
}

/// Whether leaf `i` lies wholly inside the domain, by its byte in `dsides`.
#[inline]
pub(super) fn wholly_inside(dsides: &Sparse<u8>, i: usize) -> bool {
    dsides.get(i) == 0
}

/// A pieces byte with its sides flipped, both ways: stored so, a leaf wholly inside (sides
/// 15, no cut) is 0.
#[inline]
fn flip_sides(b: u8) -> u8 {
    b ^ 15
}

/// Per leaf of `ctx` (a tree of `layout`, which has a domain), its pieces byte, stored as
/// [`pieces_at`] reads it: 0 for a leaf wholly inside. Returns the leaves near the domain's
/// boundary, in order: those for which `Ctx::leaf_domain_at` finds something other than
/// "wholly inside, and so are the leaves across its E and N sides", that is the leaves not
/// wholly inside and those wholly inside across their W and S sides (whose E or N side they
/// touch; found as each run of the others is written, its leaves in cache). An error if a
/// leaf is coarser than the domain's boundary allows (the tree does not refine the layout's).
///
/// Only the runs of leaves not wholly inside are written: the leaves wholly inside stay the
/// zeros of a [`Sparse`], allocated only near the domain's boundary.
pub(super) fn domain_sides(
    ctx: &Ctx<'_>,
    layout: &Layout,
    out: &mut Sparse<u8>,
) -> Result<Vec<u32>, Error> {
    let d = layout.size_log2();
    let edges: Vec<Edge> = layout.domain_edges().map(Edge::new).collect();
    // The root's probe (1/4, 1/2) is inside if the row from (−3/4, 1/2), outside Q, crosses
    // the boundary an odd number of times.
    let inside = odd(&edges, |e| e.crosses_row(0, -1, 0));
    out.reset(ctx.leaves.len());
    let mut walk = Walk {
        ctx,
        across: Vec::new(),
        at: 0,
        out,
        runs: Vec::new(),
        edges: Vec::with_capacity(2 * edges.len()),
        coarser: false,
    };
    walk.edges
        .extend(edges.iter().filter(|e| e.meets(0, 0, 1 << d)));
    walk.square(Key::ROOT, [0, 0, 1 << d], 0, inside);
    if walk.coarser {
        return Err(Error::InvalidTree(
            "the tree is not a refinement of the layout's".into(),
        ));
    }
    let mut across = walk.across;
    across.sort_unstable();
    across.dedup();
    Ok(merged(&walk.runs, &across))
}

/// The leaves of the runs `runs` and the leaves `across` (sorted, none in a run), in order.
fn merged(runs: &[Range<usize>], across: &[u32]) -> Vec<u32> {
    let mut all = Vec::with_capacity(across.len() + runs.iter().map(|r| r.len()).sum::<usize>());
    let mut rest = across;
    for r in runs {
        let before = rest.partition_point(|&m| (m as usize) < r.start);
        all.extend_from_slice(&rest[..before]);
        rest = &rest[before..];
        all.extend(r.clone().map(|j| j as u32));
    }
    all.extend_from_slice(rest);
    all
}

/// The descent's state: the leaves (with their links), the cursor among them, and the output.
struct Walk<'a> {
    ctx: &'a Ctx<'a>,
    /// The leaves wholly inside across the W and S sides of those written.
    across: Vec<u32>,
    /// Every leaf before it lies before the squares still to visit.
    at: usize,
    out: &'a mut Sparse<u8>,
    runs: Vec<Range<usize>>,
    /// A stack of edge lists: the current square's are `edges[from..]`.
    edges: Vec<Edge>,
    /// Whether a leaf is coarser than a square the domain's boundary leaves whole (the tree
    /// does not refine its splits).
    coarser: bool,
}

impl Walk<'_> {
    /// Visits the square `k`, with corner (x, y) and side s in layout units, whose edges are
    /// `self.edges[from..]` and whose probe is `inside` or not.
    fn square(&mut self, k: Key, [x, y, s]: [i64; 3], from: usize, inside: bool) {
        let to = self.edges.len();
        let edges = &self.edges[from..to];
        let uniform = if inside { 15 } else { 0 };
        if edges.is_empty() {
            return self.emit(k, uniform);
        }
        if s == 1 {
            // Only a diagonal meets a unit cell's open interior, and one diagonal at most
            // (two would cross at its centre). The probe is above a slash, below a backslash.
            let slash = edges[0].kind == Kind::Up;
            let (probe, other) = (inside as u8, (inside ^ (edges.len() % 2 == 1)) as u8);
            let (lower, upper) = if slash {
                (other, probe)
            } else {
                (probe, other)
            };
            if lower == upper {
                return self.emit(k, uniform); // the same diagonal twice
            }
            // A slash cell's lower piece touches S and E, a backslash cell's S and W.
            let (e, w) = if slash {
                (lower, upper)
            } else {
                (upper, lower)
            };
            let bits = lower << S | e << E | upper << N | w << W;
            return self.emit(k, bits | CUT | if slash { SLASH } else { 0 });
        }
        let h = s / 2;
        let se = inside ^ odd(edges, |e| e.crosses_row(y, x, x + h));
        let probes = [
            inside,
            se,
            inside ^ odd(edges, |e| e.crosses_column(x, y, y + h)),
            se ^ odd(edges, |e| e.crosses_column(x + h, y, y + h)),
        ];
        for (i, probe) in probes.into_iter().enumerate() {
            let (cx, cy) = (x + h * (i as i64 & 1), y + h * (i as i64 >> 1));
            for j in from..to {
                let e = self.edges[j];
                if e.meets(cx, cy, h) {
                    self.edges.push(e);
                }
            }
            // Most children are wholly inside: nothing to do.
            if !probe || self.edges.len() > to {
                self.square(k.child_unchecked(i as u32), [cx, cy, h], to, probe);
                self.edges.truncate(to);
            }
        }
    }

    /// Square `k` is not split by the domain's boundary and has the pieces byte `pieces`:
    /// unless it is wholly inside, its leaves get it.
    fn emit(&mut self, k: Key, pieces: u8) {
        if pieces == 15 {
            return;
        }
        let leaves = &self.ctx.leaves[..];
        let lo = lower_bound_from(leaves, self.at, k);
        self.coarser |= lo > 0 && leaves[lo - 1].is_ancestor_of(k);
        let mut hi = lo;
        while hi < leaves.len() && k.contains(leaves[hi]) {
            hi += 1;
        }
        self.out.fill(lo..hi, flip_sides(pieces));
        // Those leaves precede the run's (in it, or in a square visited before): written
        // already if not wholly inside. Only leaves on the square's W or S side have such
        // leaves across it (the others' are in the square).
        let on_w_or_s = (lo..hi).filter(|&j| leaves[j].same_x(k) || leaves[j].same_y(k));
        for j in on_w_or_s {
            for m in self.ctx.across_w_and_s(j).into_iter().flatten() {
                if wholly_inside(self.out, m) {
                    self.across.push(m as u32);
                }
            }
        }
        match self.runs.last_mut() {
            Some(r) if r.end == lo => r.end = hi,
            _ => self.runs.push(lo..hi),
        }
        self.at = hi;
    }
}

/// Whether an odd number of `edges` pass `test`.
fn odd(edges: &[Edge], test: impl Fn(&Edge) -> bool) -> bool {
    edges.iter().filter(|e| test(e)).count() % 2 == 1
}

/// The direction of a domain edge.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Vertical: x = c.
    V,
    /// Horizontal: y = c.
    H,
    /// Diagonal up: y = x + c.
    Up,
    /// Diagonal down: y = c − x.
    Down,
}

/// A domain edge: its line, and its span `lo..=hi` along y (vertical) or x (the others).
#[derive(Clone, Copy)]
struct Edge {
    kind: Kind,
    c: i64,
    lo: i64,
    hi: i64,
}

impl Edge {
    /// The edge from `a` to `b` (octilinear).
    fn new((a, b): (Point, Point)) -> Edge {
        let span = |i: usize| (a[i].min(b[i]), a[i].max(b[i]));
        let (kind, c, (lo, hi)) = if a[0] == b[0] {
            (Kind::V, a[0], span(1))
        } else if a[1] == b[1] {
            (Kind::H, a[1], span(0))
        } else if (b[1] - a[1]) == (b[0] - a[0]) {
            (Kind::Up, a[1] - a[0], span(0))
        } else {
            (Kind::Down, a[0] + a[1], span(0))
        };
        Edge { kind, c, lo, hi }
    }

    /// Whether the edge meets the open interior of the square with corner (x, y) and side s.
    #[inline]
    fn meets(&self, x: i64, y: i64, s: i64) -> bool {
        let Edge { c, lo, hi, .. } = *self;
        match self.kind {
            Kind::V => x < c && c < x + s && lo.max(y) < hi.min(y + s),
            Kind::H => y < c && c < y + s && lo.max(x) < hi.min(x + s),
            // Its x where y runs over (y, y + s): (y − c, y + s − c) up, (c − y − s, c − y) down.
            Kind::Up => lo.max(x).max(y - c) < hi.min(x + s).min(y + s - c),
            Kind::Down => lo.max(x).max(c - y - s) < hi.min(x + s).min(c - y),
        }
    }

    /// Whether the edge crosses the row y + 1/2 between x = a + 1/4 and b + 1/4 (a < b).
    #[inline]
    fn crosses_row(&self, y: i64, a: i64, b: i64) -> bool {
        let Edge { c, lo, hi, .. } = *self;
        // A diagonal crosses the row at x = at + 1/2.
        let at = match self.kind {
            Kind::V => return lo <= y && y < hi && a < c && c <= b,
            Kind::H => return false,
            Kind::Up => y - c,
            Kind::Down => c - y - 1,
        };
        lo <= at && at < hi && a <= at && at < b
    }

    /// Whether the edge crosses the column x + 1/4 between y = a + 1/2 and b + 1/2 (a < b).
    #[inline]
    fn crosses_column(&self, x: i64, a: i64, b: i64) -> bool {
        let Edge { c, lo, hi, .. } = *self;
        // The edge crosses the column at y = at ± 1/4, or at y = c (horizontal).
        let at = match self.kind {
            Kind::V => return false,
            Kind::H => c,
            Kind::Up => x + c,
            Kind::Down => c - x,
        };
        lo <= x && x < hi && a < at && at <= b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The points of the edge from `a` to `b` at every quarter unit along it, in units of 1/4.
    fn quarter_points(a: Point, b: Point) -> impl Iterator<Item = (i64, i64)> {
        let n = (b[0] - a[0]).abs().max((b[1] - a[1]).abs()) * 4;
        let st = ((b[0] - a[0]).signum(), (b[1] - a[1]).signum());
        (0..=n).map(move |t| (4 * a[0] + t * st.0, 4 * a[1] + t * st.1))
    }

    fn edge() -> impl Strategy<Value = (Point, Point)> {
        (0i64..12, 0i64..12, 0usize..8, 1i64..6).prop_map(|(x, y, d, n)| {
            let [dx, dy] = [
                [1, 0],
                [-1, 0],
                [0, 1],
                [0, -1],
                [1, 1],
                [-1, -1],
                [1, -1],
                [-1, 1],
            ][d];
            ([x, y], [x + dx * n, y + dy * n])
        })
    }

    proptest! {
        /// `meets` against the edge's points: an octilinear lattice segment meets an open
        /// lattice square iff one of its points at a half (so at a quarter) unit does.
        #[test]
        fn meets_is_exact(e in edge(), x in 0i64..12, y in 0i64..12, s in 1i64..6) {
            let inside = |(px, py): (i64, i64)| {
                4 * x < px && px < 4 * (x + s) && 4 * y < py && py < 4 * (y + s)
            };
            let brute = quarter_points(e.0, e.1).any(inside);
            prop_assert_eq!(Edge::new(e).meets(x, y, s), brute);
        }

        /// The crossings of the probes' paths against the edge's points: the row y + 1/2
        /// from x = a + 1/4 to b + 1/4, and the column x + 1/4 from y = a + 1/2 to b + 1/2.
        #[test]
        fn crossings_are_exact(e in edge(), c in -1i64..12, a in -1i64..12, len in 1i64..6) {
            let b = a + len;
            let row = |(px, py): (i64, i64)| py == 4 * c + 2 && 4 * a + 1 < px && px < 4 * b + 1;
            let column = |(px, py): (i64, i64)| px == 4 * c + 1 && 4 * a + 2 < py && py < 4 * b + 2;
            let e2 = Edge::new(e);
            prop_assert_eq!(e2.crosses_row(c, a, b), quarter_points(e.0, e.1).any(row));
            prop_assert_eq!(e2.crosses_column(c, a, b), quarter_points(e.0, e.1).any(column));
        }
    }
}
