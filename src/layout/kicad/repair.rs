//! Making every lattice point clean (SPEC: disjoint features, simple rings): net groups that
//! meet at a point are joined, and a point where one group's pieces touch only at a corner (a
//! pinch) is filled, or cut where the outline forbids filling. Around a lattice point lie eight
//! sectors (two per cell, split by the cell's diagonal through the point); the boundary is
//! simple there exactly when the covered sectors form at most one circular run.

use super::octilinear::{
    is_piece, run_end, skip_bytes, word, Cells, Groups, E, FULL, FULL8, N, NONE, S, W,
};
use crate::slices::filled;

/// The eight sectors around a lattice point, counter-clockwise from east: (cell dx, cell dy,
/// quarter). Consecutive sectors share a ray from the point.
const SECTORS: [(i64, i64, u8); 8] = [
    (0, 0, S),
    (0, 0, W),
    (-1, 0, E),
    (-1, 0, S),
    (-1, -1, N),
    (-1, -1, E),
    (0, -1, W),
    (0, -1, N),
];

/// In the repair's first queue: a point on the row above its piece's (the entry is its x).
const ABOVE: u32 = 1 << 31;
/// In the repair's first queue: each row's points follow this mark (taken from the end, the
/// marks count the rows down).
const ROW: u32 = u32::MAX;

/// The repair's first queue, last in first out: entries (see [`ABOVE`], [`ROW`]) as runs of
/// consecutive values `(first, count)`.
#[derive(Default)]
struct Runs(Vec<(u32, u32)>);

impl Runs {
    fn push(&mut self, e: u32) {
        self.push_run(e, 1);
    }

    /// Pushes entry `e` for point `p` unless the point is queued already.
    fn queue(&mut self, queued: &mut [bool], p: usize, e: u32) {
        if !queued[p] {
            queued[p] = true;
            self.push(e);
        }
    }

    /// Pushes `n` entries `e`, `e + 1`, ...
    fn push_run(&mut self, e: u32, n: u32) {
        if let Some((start, m)) = self.0.last_mut() {
            if *start != ROW && *start + *m == e {
                *m += n;
                return;
            }
        }
        self.0.push((e, n));
    }

    fn pop(&mut self) -> Option<u32> {
        let (start, n) = self.0.last_mut()?;
        *n -= 1;
        let e = *start + *n;
        if *n == 0 {
            self.0.pop();
        }
        Some(e)
    }
}

/// What the point-by-point repair did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Repairs {
    /// Pinch points filled.
    pub(crate) filled: usize,
    /// Pinch points resolved by removing the smaller side (where filling would leave the
    /// outline).
    pub(crate) removed: usize,
}

impl Cells {
    /// Keeps only what lies inside `limit` (the outline's pieces).
    pub(crate) fn clip(&mut self, limit: &[u8]) -> usize {
        let (mut cut, n) = (0, self.mask.len());
        let mut c0 = 0;
        while c0 < n {
            // Eight empty cells, or eight inside the outline, at a time: nothing to cut.
            if word(&self.mask, c0) == Some(0) || word(limit, c0) == Some(FULL8) {
                c0 += 8;
                continue;
            }
            for c in c0..(c0 + 8).min(n) {
                let m = self.mask[c];
                let x = m & limit.get(c).copied().unwrap_or(0);
                let x = if is_piece(x) { x } else { 0 };
                if x != m {
                    cut += 1;
                    self.mask[c] = x;
                    if x == 0 {
                        self.root[c] = NONE;
                    }
                }
            }
            c0 += 8;
        }
        cut
    }

    /// Makes every lattice point clean: at most one net group and one run of covered sectors
    /// around it. Groups meeting at a point are joined; a pinch is filled with cells allowed by
    /// `limit` (`None`: any cell of the lattice), or else its smaller sides are removed.
    pub(crate) fn repair(&mut self, groups: &mut Groups, limit: Option<&[u8]>) -> Repairs {
        self.repair_with::<true>(groups, limit)
    }

    /// [`Cells::repair`], with (`FAST`) or without its shortcuts through runs of whole
    /// cells (the tests compare the two).
    fn repair_with<const FAST: bool>(
        &mut self,
        groups: &mut Groups,
        limit: Option<&[u8]>,
    ) -> Repairs {
        let (w, h) = (self.w as i64, self.h as i64);
        let npts = ((w + 1) * (h + 1)) as usize;
        // Only corners of pieces can be unclean: all are queued, in lattice order of their
        // first piece, and taken from the end (points queued again by a repair first). The
        // first queue holds each point's x and whether it lies on the row above its piece's
        // (each row of pieces starts with a mark), in runs along the rows (tens of millions
        // of points on a large board, a few runs a row); points queued again are few, as
        // (x, y).
        let mut queued = filled(npts, false);
        let mut first = if FAST {
            self.first_queue(&mut queued)
        } else {
            self.first_queue_plain(&mut queued)
        };
        let mut again: Vec<(u32, u32)> = Vec::new();
        // The rows of pieces whose points are not all taken: the last of them is the popped
        // point's.
        let mut rows = self.h as i64;
        let mut forbidden = vec![false; self.mask.len()];
        let mut done = Repairs::default();
        loop {
            if FAST && again.is_empty() {
                self.skip_clean(&mut first, &mut queued, rows);
            }
            let (x, y) = if let Some((x, y)) = again.pop() {
                (x as i64, y as i64)
            } else if let Some(e) = first.pop() {
                if e == ROW {
                    rows -= 1;
                    continue;
                }
                ((e & !ABOVE) as i64, rows - 1 + (e & ABOVE != 0) as i64)
            } else {
                break;
            };
            queued[(y * (w + 1) + x) as usize] = false;
            if self.inside_one_group(x, y) {
                continue;
            }
            let mut cov = [false; 8];
            let mut cellof = [None; 8];
            let mut root = NONE;
            for (k, &(dx, dy, bit)) in SECTORS.iter().enumerate() {
                if let Some(c) = self.cell(x + dx, y + dy) {
                    cellof[k] = Some(c);
                    if self.mask[c] & bit != 0 {
                        cov[k] = true;
                        // Most points see one group id only: look groups up only when not.
                        let raw = self.root[c];
                        if root == NONE {
                            root = raw;
                        } else if raw != root {
                            let (a, b) = (groups.find(root), groups.find(raw));
                            if a != b {
                                groups.union(a, b);
                            }
                            root = groups.find(a);
                        }
                    }
                }
            }
            let runs = (0..8).filter(|&k| cov[k] && !cov[(k + 7) % 8]).count();
            if runs <= 1 {
                continue;
            }
            let root = groups.find(root);
            // Runs of uncovered sectors (gaps): keep the largest, fill the others.
            let gaps = runs_of(&cov, false);
            let largest = gaps
                .iter()
                .enumerate()
                .max_by_key(|(_, g)| g.len())
                .map_or(0, |(i, _)| i);
            let mut fill: Vec<(usize, u8)> = Vec::new();
            let mut can_fill = true;
            for (gi, g) in gaps.iter().enumerate() {
                if gi == largest {
                    continue;
                }
                for &k in g {
                    let Some(c) = cellof[k] else {
                        can_fill = false;
                        continue;
                    };
                    let allowed = limit.map_or(FULL, |l| l[c]);
                    if forbidden[c] || allowed & SECTORS[k].2 == 0 {
                        can_fill = false;
                    }
                    fill.push((c, allowed));
                }
            }
            let mut changed: Vec<usize> = Vec::new();
            if can_fill {
                for (c, allowed) in fill {
                    if self.mask[c] != allowed {
                        if self.root[c] != NONE && self.mask[c] != 0 {
                            groups.union(root, self.root[c]);
                        }
                        self.mask[c] = allowed;
                        self.root[c] = root;
                        changed.push(c);
                    }
                }
                done.filled += 1;
            } else {
                let covered = runs_of(&cov, true);
                let keep = covered
                    .iter()
                    .enumerate()
                    .max_by_key(|(_, r)| r.len())
                    .map_or(0, |(i, _)| i);
                for (ri, r) in covered.iter().enumerate() {
                    if ri == keep {
                        continue;
                    }
                    for &k in r {
                        if let Some(c) = cellof[k] {
                            if self.mask[c] != 0 {
                                self.mask[c] = 0;
                                self.root[c] = NONE;
                                changed.push(c);
                            }
                            forbidden[c] = true;
                        }
                    }
                }
                done.removed += 1;
            }
            // Recheck the corners of every changed cell (this point among them).
            for c in changed {
                let (cx, cy) = ((c % self.w) as i64, (c / self.w) as i64);
                for (ox, oy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = ((cy + oy) * (w + 1) + cx + ox) as usize;
                    if !queued[p] {
                        queued[p] = true;
                        again.push(((cx + ox) as u32, (cy + oy) as u32));
                    }
                }
            }
        }
        done
    }

    /// The repair's first queue: for each row of pieces, a mark, then each piece's corners
    /// SW, SE, NW, NE unless queued already (marked in `queued`).
    fn first_queue(&self, queued: &mut [bool]) -> Runs {
        let mut first = Runs::default();
        let pw = self.w + 1;
        for (cy, row) in self.mask.chunks(self.w.max(1)).enumerate() {
            first.push(ROW);
            let (here, above) = (cy * pw, (cy + 1) * pw);
            let mut a = skip_bytes(row, 0, 0);
            while a < row.len() {
                // A stretch of pieces, cells a..end: the cell before each queued its W
                // corners, and the row above is queued by this row alone.
                let end = run_end(row, a);
                first.queue(queued, here + a, a as u32);
                first.queue(queued, here + a + 1, a as u32 + 1);
                if queued[here + a + 2..=here + end].iter().all(|&q| q) {
                    // The common case (the row below queued the rest of this row's corners):
                    // the row above's, as one run.
                    queued[above + a..=above + end].fill(true);
                    first.push_run(a as u32 | ABOVE, (end - a + 1) as u32);
                } else {
                    // Cell by cell: the first cell's NW and NE corners, then each next cell's
                    // SE and NE corners.
                    queued[above + a..=above + a + 1].fill(true);
                    first.push_run(a as u32 | ABOVE, 2);
                    for cx in a + 1..end {
                        first.queue(queued, here + cx + 1, cx as u32 + 1);
                        queued[above + cx + 1] = true;
                        first.push((cx as u32 + 1) | ABOVE);
                    }
                }
                a = skip_bytes(row, end, 0);
            }
        }
        first
    }

    /// [`Cells::first_queue`] cell by cell, corner by corner (for the tests).
    fn first_queue_plain(&self, queued: &mut [bool]) -> Runs {
        let mut first = Runs::default();
        let pw = self.w + 1;
        for (cy, row) in self.mask.chunks(self.w.max(1)).enumerate() {
            first.push(ROW);
            let (here, above) = (cy * pw, (cy + 1) * pw);
            for (cx, _) in row.iter().enumerate().filter(|(_, &m)| m != 0) {
                first.queue(queued, here + cx, cx as u32);
                first.queue(queued, here + cx + 1, cx as u32 + 1);
                first.queue(queued, above + cx, cx as u32 | ABOVE);
                first.queue(queued, above + cx + 1, (cx as u32 + 1) | ABOVE);
            }
        }
        first
    }

    /// Takes from the end of the first queue's last run (its current row of pieces being
    /// `rows - 1`) the points that are [inside one group](Cells::inside_one_group): what the
    /// loop would do with them one by one (nothing but unqueue them) when no point is queued
    /// again, in a few instructions a point instead of a hundred. Most points of a board are
    /// in such runs.
    fn skip_clean(&self, first: &mut Runs, queued: &mut [bool], rows: i64) {
        let first = &mut first.0;
        let Some(&(start, n)) = first.last() else {
            return;
        };
        if start == ROW {
            return;
        }
        let y = rows - 1 + (start & ABOVE != 0) as i64;
        if y <= 0 || y >= self.h as i64 {
            return;
        }
        let (w, y) = (self.w, y as usize);
        let (mlo, mhi) = (
            &self.mask[(y - 1) * w..y * w],
            &self.mask[y * w..(y + 1) * w],
        );
        let (rlo, rhi) = (
            &self.root[(y - 1) * w..y * w],
            &self.root[y * w..(y + 1) * w],
        );
        // Cell column x whole in both rows, of one raw group id.
        let whole = |x: usize| mlo[x] == FULL && mhi[x] == FULL && rlo[x] == rhi[x];
        let (lo, hi) = (
            (start & !ABOVE) as usize,
            (start & !ABOVE) as usize + n as usize - 1,
        );
        if hi == 0 || hi >= w || !whole(hi) {
            return;
        }
        // Point x is clean when columns x - 1 and x are whole and of one group; column x is
        // known whole from the step before.
        let mut x = hi;
        // Eight columns at a time where all are whole, of the group of column x.
        let r = rlo[hi];
        while x >= lo + 8
            && word(mlo, x - 8) == Some(FULL8)
            && word(mhi, x - 8) == Some(FULL8)
            && rlo[x - 8..x] == [r; 8]
            && rhi[x - 8..x] == [r; 8]
        {
            x -= 8;
        }
        while x > lo && whole(x - 1) && rlo[x] == rlo[x - 1] {
            x -= 1;
        }
        if x == lo && x >= 1 && whole(x - 1) && rlo[x] == rlo[x - 1] {
            // The whole run.
            first.pop();
            x = lo - 1;
        } else if let Some(last) = first.last_mut() {
            last.1 = (x - lo + 1) as u32;
        }
        let row = y * (w + 1);
        queued[row + x + 1..=row + hi].fill(false);
    }

    /// True if the four cells around lattice point (x, y) are whole pieces of one raw group
    /// id: all eight sectors covered, nothing to join, clean (most points of a board).
    #[inline]
    fn inside_one_group(&self, x: i64, y: i64) -> bool {
        if x == 0 || y == 0 || x >= self.w as i64 || y >= self.h as i64 {
            return false;
        }
        let (x, y) = (x as usize, y as usize);
        let (below, above) = ((y - 1) * self.w + x - 1, y * self.w + x - 1);
        let r = self.root[below];
        [below, below + 1, above, above + 1]
            .iter()
            .all(|&c| self.mask[c] == FULL && self.root[c] == r)
    }
}

/// Circular runs of sectors whose coverage equals `want`, as lists of sector indices.
fn runs_of(cov: &[bool; 8], want: bool) -> Vec<Vec<usize>> {
    let Some(start) = (0..8).find(|&k| cov[k] != want) else {
        return vec![(0..8).collect()];
    };
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut cur: Vec<usize> = Vec::new();
    for o in 1..=8 {
        let k = (start + o) % 8;
        if cov[k] == want {
            cur.push(k);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lattice of pieces (mostly whole, so that the shortcuts have runs to take) of `nets`
    /// groups in blocks (so that whole runs of one group meet whole runs of another), and a
    /// limit for the fill.
    fn lattice() -> impl proptest::strategy::Strategy<Value = (Cells, Option<Vec<u8>>, usize)> {
        use proptest::prelude::*;
        // Per cell: its piece (whole where the draw is below `dense`), and a net that
        // overrides its block's where the draw is below 16.
        let cell = (0u8..=255, 0u8..=255, 0u32..4);
        (
            1usize..30,
            1usize..12,
            1usize..4,
            1usize..12,
            1usize..5,
            64u8..=255,
        )
            .prop_flat_map(move |(w, h, nets, bw, bh, dense)| {
                (
                    proptest::collection::vec(cell.clone(), w * h),
                    proptest::option::of(proptest::collection::vec(0u8..16, w * h)),
                )
                    .prop_map(move |(draws, limit)| {
                        const PIECES: [u8; 8] = [0, 0, 0, S | E, E | N, N | W, W | S, FULL];
                        let piece = |d: u8| {
                            if d < dense {
                                FULL
                            } else {
                                PIECES[d as usize % 8]
                            }
                        };
                        let mask: Vec<u8> = draws.iter().map(|&(d, _, _)| piece(d)).collect();
                        let root = draws
                            .iter()
                            .zip(&mask)
                            .enumerate()
                            .map(|(c, (&(_, noise, net), &m))| {
                                let block = c % w / bw + c / w / bh;
                                if m == 0 {
                                    NONE
                                } else if noise < 16 {
                                    net % nets as u32
                                } else {
                                    (block % nets) as u32
                                }
                            })
                            .collect();
                        // The limit covers the pieces, as the outline's does a layer's.
                        let limit = limit.map(|l| {
                            l.iter()
                                .zip(&mask)
                                .map(|(&a, &b)| if b != 0 { FULL } else { piece(a * 16) })
                                .collect()
                        });
                        (Cells { w, h, mask, root }, limit, nets)
                    })
            })
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        #[test]
        fn shortcuts_repair_as_point_by_point((cells, limit, nets) in lattice()) {
            let (mut fast, mut plain) = (cells.clone(), cells);
            let (mut gf, mut gp) = (Groups::new(nets), Groups::new(nets));
            let rf = fast.repair_with::<true>(&mut gf, limit.as_deref());
            let rp = plain.repair_with::<false>(&mut gp, limit.as_deref());
            proptest::prop_assert_eq!(&fast.mask, &plain.mask);
            proptest::prop_assert_eq!(&fast.root, &plain.root);
            proptest::prop_assert_eq!((rf.filled, rf.removed), (rp.filled, rp.removed));
            let find = |g: &mut Groups| (0..nets as u32).map(|i| g.find(i)).collect::<Vec<_>>();
            proptest::prop_assert_eq!(find(&mut gf), find(&mut gp));
        }

        #[test]
        fn skip_clean_takes_the_points_inside_one_group(
            (cells, _, _) in lattice(),
            lo in 0usize..30,
            n in 1usize..30,
        ) {
            // A run of the row above some row of pieces, points lo..=hi.
            let lo = lo.min(cells.w);
            let hi = (lo + n - 1).min(cells.w);
            for y in 0..=cells.h {
                let npts = (cells.w + 1) * (cells.h + 1);
                let mut queued = vec![true; npts];
                let mut first = Runs::default();
                first.push_run(lo as u32 | ABOVE, (hi - lo + 1) as u32);
                cells.skip_clean(&mut first, &mut queued, y as i64);
                let left = first.0.last().map_or(0, |r| r.1 as usize);
                // Taken: the points from hi down to the first not inside one group.
                let want = (lo..=hi)
                    .rev()
                    .take_while(|&x| cells.inside_one_group(x as i64, y as i64))
                    .count();
                proptest::prop_assert_eq!(hi - lo + 1 - left, want);
                let unqueued: Vec<usize> = (0..npts).filter(|&p| !queued[p]).collect();
                let row = y * (cells.w + 1);
                proptest::prop_assert_eq!(unqueued, (row + hi + 1 - want..=row + hi).collect::<Vec<_>>());
            }
        }

        #[test]
        fn clip_keeps_the_pieces_inside_the_limit((cells, limit, _) in lattice(), outline in proptest::collection::vec(0u8..16, 0..400)) {
            // Any limit, not only one covering the pieces.
            let limit: Vec<u8> = (0..cells.mask.len())
                .map(|c| limit.as_ref().map_or(FULL, |l| l[c] & outline.get(c).copied().unwrap_or(FULL)))
                .collect();
            let mut got = cells.clone();
            let cut = got.clip(&limit);
            let want: Vec<u8> = cells
                .mask
                .iter()
                .zip(&limit)
                .map(|(&m, &l)| if is_piece(m & l) { m & l } else { 0 })
                .collect();
            proptest::prop_assert_eq!(&got.mask, &want);
            proptest::prop_assert_eq!(cut, cells.mask.iter().zip(&want).filter(|(a, b)| a != b).count());
            let roots: Vec<u32> = want
                .iter()
                .zip(&cells.root)
                .map(|(&m, &r)| if m == 0 { NONE } else { r })
                .collect();
            proptest::prop_assert_eq!(&got.root, &roots);
        }

        #[test]
        fn the_first_queue_in_runs_is_the_corners_in_order((cells, _, _) in lattice()) {
            let npts = (cells.w + 1) * (cells.h + 1);
            let (mut qf, mut qp) = (vec![false; npts], vec![false; npts]);
            let (mut f, mut p) = (cells.first_queue(&mut qf), cells.first_queue_plain(&mut qp));
            proptest::prop_assert_eq!(&qf, &qp);
            let (mut ef, mut ep) = (Vec::new(), Vec::new());
            while let Some(e) = f.pop() {
                ef.push(e);
            }
            while let Some(e) = p.pop() {
                ep.push(e);
            }
            proptest::prop_assert_eq!(ef, ep);
        }
    }

    #[test]
    fn skip_clean_stops_at_another_group_above_a_whole_row() {
        // Two whole rows of group 0 but for one cell of the upper row: the run of points
        // 1..=11 along their shared line is clean from 11 down to 5 only, eight at a time
        // and then one by one.
        let (w, h) = (12, 2);
        let mut root = vec![0; w * h];
        root[w + 3] = 1;
        let cells = Cells {
            w,
            h,
            mask: vec![FULL; w * h],
            root,
        };
        let mut queued = vec![true; (w + 1) * (h + 1)];
        let mut first = Runs::default();
        first.push_run(1 | ABOVE, 11);
        cells.skip_clean(&mut first, &mut queued, 1);
        assert_eq!(first.0, [(1 | ABOVE, 4)]);
        let unqueued: Vec<usize> = (0..queued.len()).filter(|&p| !queued[p]).collect();
        assert_eq!(unqueued, (w + 1 + 5..=w + 1 + 11).collect::<Vec<_>>());
    }

    /// A pinch above whole rows (the shortcuts' runs below it): filled, once.
    #[test]
    fn a_pinch_inside_a_whole_run_is_repaired() {
        // Two whole rows of one group, and above them two cells touching at a corner.
        let (w, h) = (6, 4);
        let mut mask = vec![FULL; w * 2];
        mask.extend([0, 0, FULL, 0, 0, 0, 0, 0, 0, FULL, 0, 0]);
        let root = mask
            .iter()
            .map(|&m| if m == 0 { NONE } else { 0 })
            .collect();
        let mut cells = Cells { w, h, mask, root };
        let mut g = Groups::new(1);
        let done = cells.repair(&mut g, None);
        assert_eq!((done.filled, done.removed), (1, 0));
        assert_eq!(cells.mask.iter().filter(|&&m| m != 0).count(), 12 + 3);
    }
}
