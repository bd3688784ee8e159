//! Building linear quadtrees: the point (PR) quadtree and the quadtree of a polygon set.
//!
//! Both builds follow one pattern: find the squares that must be split (the *internal*
//! nodes), and fill the Morton-order gaps between them with the coarsest quadrants that fit
//! ([`fill_gap`]). A gap quadrant's parent always reaches a split square, so it is exactly a
//! leaf of the recursive definition.

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{fill_gap, fill_gap_with, Dilated, Key, MAX_LEVEL};
use crate::layout::geom::{steps, Layout, Point};
use crate::slices::{bucket_bits, gather, gather_buckets, split_slices, Emit};
use crate::tree::{point_cell, LinearTree};

/// The book's point quadtree: split while a square holds more than one point.
///
/// Points on a splitting line go west / south (SPEC). Each leaf holds at most one point.
///
/// ```
/// use mortonmesh::PointTree;
/// let pts = [[0.5, 0.5], [3.0, 3.5], [3.5, 3.0]];
/// let t = PointTree::new(2, &pts).unwrap(); // Q = [0,4]²
/// assert_eq!(t.tree().len(), 7);
/// let i = t.tree().locate_point(3.0, 3.5).unwrap();
/// assert_eq!(t.point_of_leaf(i), Some(1));
/// assert_eq!(t.range(2.0, 2.0, 4.0, 4.0), vec![1, 2]);
/// ```
#[derive(Clone, Debug)]
pub struct PointTree {
    tree: LinearTree,
    /// The points' cells, in key order, with their input index.
    cells: Vec<(Key, u32)>,
    points: Vec<[f64; 2]>,
}

impl PointTree {
    /// Builds the quadtree of `points` in Q = [0, 2^size_log2]².
    ///
    /// Errors: a point outside Q or not finite; two points equal or too close for the deepest
    /// level ([`MAX_LEVEL`]) to separate.
    pub fn new(size_log2: u32, points: &[[f64; 2]]) -> Result<PointTree, Error> {
        LinearTree::root(size_log2)?;
        let u = (1u64 << size_log2) as f64;
        if points.len() > u32::MAX as usize {
            return Err(Error::InvalidTree("more than 2^32 - 1 points".into()));
        }
        let mut cells = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                point_cell(p[0], p[1], size_log2)
                    .map(|c| (c, i as u32))
                    .ok_or(Error::PointOutside {
                        index: i,
                        x: p[0],
                        y: p[1],
                        size: u,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        cells.par_sort_unstable();
        if let Some(w) = cells.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Error::InseparablePoints {
                a: w[0].1.min(w[1].1) as usize,
                b: w[0].1.max(w[1].1) as usize,
            });
        }
        let leaves = point_leaves(&cells);
        Ok(PointTree {
            tree: LinearTree::from_sorted_scanned(size_log2, leaves),
            cells,
            points: points.to_vec(),
        })
    }

    /// The linear quadtree.
    pub fn tree(&self) -> &LinearTree {
        &self.tree
    }

    /// The points, in input order.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The input index of the point in leaf `leaf`, if it holds one.
    pub fn point_of_leaf(&self, leaf: usize) -> Option<usize> {
        let k = self.tree.leaves()[leaf];
        let i = self.cells.partition_point(|c| c.0 < k.first_cell());
        self.cells
            .get(i)
            .filter(|c| c.0 <= k.last_cell())
            .map(|c| c.1 as usize)
    }

    /// The input indices of the points in the closed rectangle `[x0,x1] × [y0,y1]`, ascending.
    ///
    /// Walks the implicit quadtree over the key-sorted points: a quadrant wholly inside the
    /// rectangle reports its key range at once, one wholly outside is skipped.
    pub fn range(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<usize> {
        let mut out = Vec::new();
        let h = (1u64 << self.tree.size_log2()) as f64 / (1u64 << MAX_LEVEL) as f64;
        let mut stack = vec![(Key::ROOT, 0usize, self.cells.len())];
        while let Some((q, lo, hi)) = stack.pop() {
            if lo == hi {
                continue;
            }
            let (qx0, qy0) = (q.x() as f64 * h, q.y() as f64 * h);
            let (qx1, qy1) = (qx0 + q.side() as f64 * h, qy0 + q.side() as f64 * h);
            if qx1 < x0 || qx0 > x1 || qy1 < y0 || qy0 > y1 {
                continue;
            }
            if qx0 >= x0 && qx1 <= x1 && qy0 >= y0 && qy1 <= y1 {
                out.extend(self.cells[lo..hi].iter().map(|c| c.1 as usize));
                continue;
            }
            if hi - lo == 1 || q.level() == MAX_LEVEL {
                for c in &self.cells[lo..hi] {
                    let p = self.points[c.1 as usize];
                    if p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1 {
                        out.push(c.1 as usize);
                    }
                }
                continue;
            }
            let mut start = lo;
            for ch in q.children().into_iter().flatten() {
                let end = start + self.cells[start..hi].partition_point(|c| c.0 <= ch.last_cell());
                stack.push((ch, start, end));
                start = end;
            }
        }
        out.sort_unstable();
        out
    }
}

/// Leaves of the PR quadtree of distinct, sorted finest cells.
fn point_leaves(cells: &[(Key, u32)]) -> Vec<Key> {
    if cells.len() <= 1 {
        return vec![Key::ROOT];
    }
    let lca = |a: Key, b: Key| a.common_level(b);
    let n = cells.len();
    let mut out = Vec::with_capacity(4 * n);
    let mut prev: Option<Key> = None;
    for i in 0..n {
        let c = cells[i].0;
        let left = if i > 0 { lca(cells[i - 1].0, c) } else { 0 };
        let right = if i + 1 < n { lca(c, cells[i + 1].0) } else { 0 };
        let leaf = c.ancestor_unchecked(left.max(right) + 1);
        fill_gap(prev, Some(leaf.first_cell()), &mut out);
        out.push(leaf);
        prev = Some(leaf.last_cell());
    }
    fill_gap(prev, None, &mut out);
    out
}

/// The side-2 blocks (level D-1) whose closed squares meet the boundary of a layout: exactly
/// the squares of side 2 that the book's build splits. Sorted, without duplicates.
pub(crate) fn split_blocks(layout: &Layout) -> Vec<Key> {
    let d = layout.size_log2();
    if d == 0 {
        return Vec::new();
    }
    // Blocks per axis. A block's corner is (2 bx, 2 by): its key from the block indices,
    // spread, one bit more.
    let nb = 1i64 << (d - 1);
    let shift = MAX_LEVEL - d + 1;
    // The block indices along one axis whose closed span [2b, 2b+2] contains coordinate v.
    let span = |v: i64| {
        let lo = if v % 2 == 0 { v / 2 - 1 } else { v / 2 };
        (lo.max(0), (v / 2).min(nb - 1))
    };
    let edges: Vec<(Point, Point)> = layout.edges().map(|e| (e.a, e.b)).collect();
    // Bucketed by their top Morton bits as they are made (groups of edges in parallel), then
    // each bucket sorted and deduplicated on its own, in cache, instead of one big sort.
    let group = edges
        .len()
        .div_ceil(4 * rayon::current_num_threads())
        .max(1);
    let groups: Vec<&[(Point, Point)]> = edges.chunks(group).collect();
    // About two blocks per unit step of the boundary.
    let bits = (2 * (d - 1)).min(bucket_bits(2 * layout.perimeter_steps() as usize));
    let below = 2 * (d - 1) - bits;
    let bucket = |k: &Key| (k.index_in_level() >> below) as usize;
    let mut raw = Vec::new();
    let lens = gather_buckets(
        &mut raw,
        &groups,
        Key::ROOT,
        1 << bits,
        bucket,
        // The blocks each edge touches.
        |&(a, b), emit| {
            let (st, n) = steps(a, b);
            // Stepped along in spread coordinates (no dilation per block).
            let mut rect = |(xl, xh): (i64, i64), (yl, yh): (i64, i64)| {
                let mut y = Dilated::new(yl as u32);
                for _ in yl..=yh {
                    let mut x = Dilated::new(xl as u32);
                    for _ in xl..=xh {
                        emit.push(Key::from_dilated(x, y, shift, d - 1));
                        x = x.inc();
                    }
                    y = y.inc();
                }
            };
            if st[0] == 0 || st[1] == 0 {
                // Axis-parallel: one rectangle of blocks.
                let x = (span(a[0].min(b[0])).0, span(a[0].max(b[0])).1);
                let y = (span(a[1].min(b[1])).0, span(a[1].max(b[1])).1);
                rect(x, y);
            } else {
                // Diagonal: the blocks around each lattice point on it.
                for t in 0..=n {
                    rect(span(a[0] + t * st[0]), span(a[1] + t * st[1]));
                }
            }
        },
    );
    let buckets: Vec<&[Key]> = split_slices(&mut raw, &lens)
        .into_par_iter()
        .enumerate()
        .map_init(Vec::new, |marks, (i, b)| {
            let n = sort_distinct(b, marks, (i as u64) << below, below, d - 1);
            &b[..n]
        })
        .collect();
    let mut blocks = Vec::new();
    gather(&mut blocks, &buckets, Key::ROOT, |b, emit| {
        b.iter().for_each(|&k| emit.push(k))
    });
    blocks
}

/// Sorts one bucket of keys at `level` (their places in the level all `top` plus fewer than
/// 2^`below`) and drops repeats, into its first elements; returns how many. Where the bucket
/// is dense in its places (as the split blocks of any board are), by marking them in a bitmap
/// (`marks`, reused) read back in order, instead of a comparison sort.
fn sort_distinct(b: &mut [Key], marks: &mut Vec<u64>, top: u64, below: u32, level: u32) -> usize {
    let dense = below <= 20 && (1usize << below) / 64 <= 4 * b.len() + 64;
    if !dense {
        b.sort_unstable();
        let mut n = 0;
        for i in 0..b.len() {
            if n == 0 || b[n - 1] != b[i] {
                b[n] = b[i];
                n += 1;
            }
        }
        return n;
    }
    // A word per 64 places, by hand: with bitvec's `set` and `iter_ones` the whole run took
    // more instructions than with the comparison sort (1e6 board: 958 M against 955 M; by
    // hand 941 M).
    marks.clear();
    marks.resize((1usize << below).div_ceil(64), 0);
    for k in b.iter() {
        let p = k.index_in_level() - top;
        marks[(p >> 6) as usize] |= 1 << (p & 63);
    }
    let mut n = 0;
    for (w, &word) in marks.iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            let p = (w as u64) << 6 | bits.trailing_zeros() as u64;
            b[n] = Key::from_index_in_level(top + p, level);
            n += 1;
            bits &= bits - 1;
        }
    }
    n
}

/// The deepest squares whose *open interior* meets the boundary of the layout's mesh domain
/// (SPEC: those are split too), as keys at mixed levels, unsorted. An axis-parallel edge on the
/// line x = c lies on the midline of the squares of side 2^(v+1), v the number of trailing
/// zero bits of c, that straddle it, and on grid lines of every finer square; a diagonal edge
/// crosses the side-2 block around each unit cell it cuts.
fn domain_blocks(layout: &Layout) -> Vec<Key> {
    let d = layout.size_log2();
    let u = layout.size() as i64;
    let shift = MAX_LEVEL - d;
    let mut out = Vec::new();
    if d == 0 {
        return out; // a unit square is never split
    }
    let mut push = |x: i64, y: i64, side: i64| {
        let level = d - side.trailing_zeros();
        out.push(Key::from_xy(
            (x as u32) << shift,
            (y as u32) << shift,
            level,
        ));
    };
    for (a, b) in layout.domain_edges() {
        let (st, n) = steps(a, b);
        if st[0] != 0 && st[1] != 0 {
            for t in 0..n {
                let (cx, cy) = (a[0] + t * st[0], a[1] + t * st[1]);
                let (cx, cy) = (cx.min(cx + st[0]), cy.min(cy + st[1]));
                push(cx & !1, cy & !1, 2);
            }
            continue;
        }
        // Axis-parallel: `c` across, `[lo, hi]` along.
        let vertical = st[0] == 0;
        let (c, lo, hi) = if vertical {
            (a[0], a[1].min(b[1]), a[1].max(b[1]))
        } else {
            (a[1], a[0].min(b[0]), a[0].max(b[0]))
        };
        if c <= 0 || c >= u {
            continue; // on the border of Q: inside no square
        }
        let side = 2i64 << c.trailing_zeros();
        let across = c - side / 2;
        // Squares whose open span along the edge meets (lo, hi).
        let mut along = lo.div_euclid(side) * side;
        while along < hi {
            if vertical {
                push(across, along, side);
            } else {
                push(along, across, side);
            }
            along += side;
        }
    }
    out
}

/// The blocks to split for a layout: those of [`split_blocks`] and, with a mesh domain, of
/// [`domain_blocks`], sorted, without the ones that hold another (their split is implied).
fn all_blocks(layout: &Layout) -> Vec<Key> {
    let blocks = split_blocks(layout);
    if layout.domain().is_none() {
        return blocks;
    }
    let mut domain = domain_blocks(layout);
    domain.par_sort_unstable();
    domain.dedup();
    // A domain block holding another block goes. An ancestor sorts just before its
    // descendants, so it holds the next domain block or the first split block after it, if
    // any; no split block (side 2, the finest) holds a domain block but an equal one.
    let mut at = 0;
    let kept: Vec<(usize, Key)> = domain
        .iter()
        .enumerate()
        .filter_map(|(i, &b)| {
            at += blocks[at..].partition_point(|&s| s < b);
            let holds = |next: Option<&Key>| next.is_some_and(|&n| b.contains(n));
            (!holds(domain.get(i + 1)) && !holds(blocks.get(at))).then_some((at, b))
        })
        .collect();
    if kept.is_empty() {
        return blocks;
    }
    // The few kept, merged in: the split blocks copied in runs between them.
    let mut out = Vec::with_capacity(blocks.len() + kept.len());
    let mut from = 0;
    for (at, b) in kept {
        out.extend_from_slice(&blocks[from..at]);
        out.push(b);
        from = at;
    }
    out.extend_from_slice(&blocks[from..]);
    out
}

impl LinearTree {
    /// The quadtree of a polygon set (the mesh's quadtree): a square is split while its side is
    /// larger than one grid unit and its closed square meets the boundary of some polygon, or
    /// its open interior meets the boundary of the layout's mesh domain.
    ///
    /// Runs in O(p(S) log p(S)): every edge marks the side-2 blocks it touches (a handful per
    /// unit of length), and the leaves are the children of those blocks plus the coarsest
    /// quadrants between them. No edge is tested against any square.
    ///
    /// ```
    /// use mortonmesh::{Feature, Layout, LinearTree, Polygon};
    /// let pad = Feature { name: "pad".into(), material: 1, polygons: vec![Polygon::rect(1, 1, 3, 2)] };
    /// let layout = Layout::new(3, vec![pad]).unwrap();
    /// let t = LinearTree::from_layout(&layout);
    /// assert!(t.validate().is_ok());
    /// assert_eq!(t.depth(), 3);
    /// ```
    pub fn from_layout(layout: &Layout) -> LinearTree {
        let d = layout.size_log2();
        let blocks = all_blocks(layout);
        if blocks.is_empty() {
            return LinearTree::from_sorted_unchecked(d, vec![Key::ROOT], 0);
        }
        // Each chunk of blocks hands out its leaves: the gap before each block, its children.
        const CHUNK: usize = 1 << 12;
        let chunk_leaves = |ci: usize, ch: &[Key], emit: &mut Emit<'_, Key>| {
            let mut prev = (ci > 0).then(|| blocks[ci * CHUNK - 1].last_cell());
            for b in ch {
                fill_gap_with(prev, Some(b.first_cell()), |k| emit.push(k));
                (0..4).for_each(|i| emit.push(b.child_unchecked(i)));
                prev = Some(b.last_cell());
            }
            if (ci + 1) * CHUNK >= blocks.len() {
                fill_gap_with(prev, None, |k| emit.push(k));
            }
        };
        let chunks: Vec<(usize, &[Key])> = blocks.chunks(CHUNK).enumerate().collect();
        let mut leaves = Vec::new();
        gather(&mut leaves, &chunks, Key::ROOT, |&(ci, ch), emit| {
            chunk_leaves(ci, ch, emit)
        });
        // The deepest leaves are the children of the deepest blocks (the gaps' are coarser).
        let depth = blocks.iter().map(|b| b.level() + 1).max().unwrap_or(0);
        LinearTree::from_sorted_unchecked(d, leaves, depth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::geom::{Feature, Polygon};

    #[test]
    fn empty_and_single_point() {
        assert_eq!(
            PointTree::new(3, &[]).unwrap().tree().leaves(),
            &[Key::ROOT]
        );
        let t = PointTree::new(3, &[[1.0, 2.0]]).unwrap();
        assert_eq!(t.tree().leaves(), &[Key::ROOT]);
        assert_eq!(t.point_of_leaf(0), Some(0));
    }

    #[test]
    fn point_errors() {
        assert!(matches!(
            PointTree::new(1, &[[0.0, 0.0], [3.0, 0.0]]),
            Err(Error::PointOutside { index: 1, .. })
        ));
        assert!(matches!(
            PointTree::new(1, &[[0.5, 0.5], [1.0, 1.0], [0.5, 0.5]]),
            Err(Error::InseparablePoints { a: 0, b: 2 })
        ));
        // Closer than 2^-29 of the side: inseparable too.
        assert!(matches!(
            PointTree::new(0, &[[0.3, 0.5], [0.3 + 1e-12, 0.5]]),
            Err(Error::InseparablePoints { .. })
        ));
    }

    #[test]
    fn points_on_split_lines() {
        // (2,2) is on both root split lines of [0,4]²: it goes SW, (2.5, 2.5) goes NE.
        let t = PointTree::new(2, &[[2.0, 2.0], [2.5, 2.5]]).unwrap();
        assert_eq!(t.tree().leaves(), &Key::ROOT.children().unwrap());
        assert_eq!(t.point_of_leaf(0), Some(0));
        assert_eq!(t.point_of_leaf(3), Some(1));
    }

    #[test]
    fn polygon_equal_to_q_and_unit_domain() {
        let f = |p| Feature {
            name: String::new(),
            material: 1,
            polygons: vec![p],
        };
        // U = 1: nothing can be split.
        let l = Layout::new(0, vec![f(Polygon::rect(0, 0, 1, 1))]).unwrap();
        assert_eq!(LinearTree::from_layout(&l).leaves(), &[Key::ROOT]);
        // A polygon equal to Q splits exactly the squares along the border.
        let l = Layout::new(3, vec![f(Polygon::rect(0, 0, 8, 8))]).unwrap();
        let t = LinearTree::from_layout(&l);
        t.validate().unwrap();
        // The four level-1 squares each touch the border, as do their border children...
        // 28 unit squares line the border, 4 of the level-2 centre squares stay whole.
        let units = t.leaves().iter().filter(|k| k.level() == 3).count();
        assert_eq!(units, 48);
        assert_eq!(t.len(), 48 + 4);
    }

    /// Both ways of [`sort_distinct`] (a bitmap where the bucket is dense in its places, else
    /// a comparison sort) give the bucket's distinct keys in order, on buckets with repeats.
    #[test]
    fn sort_distinct_both_ways() {
        let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15_u64);
        let mut marks = Vec::new();
        // (places' bits, keys): dense, sparse, and too many places for a bitmap.
        for (below, len) in [
            (6, 500),
            (10, 3000),
            (14, 5000),
            (16, 50),
            (24, 2000),
            (40, 300),
        ] {
            let level = 25;
            let top = 5u64 << below;
            // Drawn from half as many places: repeats.
            let pool: Vec<u64> = (0..len / 2).map(|_| next() % (1 << below)).collect();
            let mut b: Vec<Key> = (0..len)
                .map(|_| Key::from_index_in_level(top + pool[next() as usize % pool.len()], level))
                .collect();
            let mut want = b.clone();
            want.sort_unstable();
            want.dedup();
            assert!(want.len() < b.len());
            let n = sort_distinct(&mut b, &mut marks, top, below, level);
            assert_eq!(&b[..n], &want[..], "below = {below}");
        }
    }
}
