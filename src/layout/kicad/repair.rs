//! Making every lattice point clean (SPEC: disjoint features, simple rings): net groups that
//! meet at a point are joined, and a point where one group's pieces touch only at a corner (a
//! pinch) is filled, or cut where the outline forbids filling. Around a lattice point lie eight
//! sectors (two per cell, split by the cell's diagonal through the point); the boundary is
//! simple there exactly when the covered sectors form at most one circular run.

use super::octilinear::{is_piece, Cells, Groups, E, FULL, N, NONE, S, W};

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
        let mut cut = 0;
        for (c, m) in self.mask.iter_mut().enumerate() {
            let l = limit.get(c).copied().unwrap_or(0);
            let x = *m & l;
            let x = if is_piece(x) { x } else { 0 };
            if x != *m {
                cut += 1;
                *m = x;
                if x == 0 {
                    self.root[c] = NONE;
                }
            }
        }
        cut
    }

    /// Makes every lattice point clean: at most one net group and one run of covered sectors
    /// around it. Groups meeting at a point are joined; a pinch is filled with cells allowed by
    /// `limit` (`None`: any cell of the lattice), or else its smaller sides are removed.
    pub(crate) fn repair(&mut self, groups: &mut Groups, limit: Option<&[u8]>) -> Repairs {
        let (w, h) = (self.w as i64, self.h as i64);
        let npts = ((w + 1) * (h + 1)) as usize;
        // Only corners of pieces can be unclean: all are queued, in lattice order of their
        // first piece, and taken from the end (points queued again by a repair first). The
        // first queue holds four bytes a point (tens of millions on a large board): the
        // point's x, and whether it lies on the row above its piece's (each row of pieces
        // starts with a mark); points queued again are few, as (x, y).
        let mut queued = vec![false; npts];
        let mut first: Vec<u32> = Vec::new();
        const ABOVE: u32 = 1 << 31;
        // Each row's points follow a mark (taken from the end, the marks count the rows down).
        const ROW: u32 = u32::MAX;
        let pw = self.w + 1;
        for (cy, row) in self.mask.chunks(self.w.max(1)).enumerate() {
            first.push(ROW);
            let (here, above) = (cy * pw, (cy + 1) * pw);
            for (cx, &m) in row.iter().enumerate() {
                if m == 0 {
                    continue;
                }
                let mut queue = |p: usize, e: u32| {
                    if !queued[p] {
                        queued[p] = true;
                        first.push(e);
                    }
                };
                queue(here + cx, cx as u32);
                queue(here + cx + 1, cx as u32 + 1);
                queue(above + cx, cx as u32 | ABOVE);
                queue(above + cx + 1, (cx as u32 + 1) | ABOVE);
            }
        }
        let mut again: Vec<(u32, u32)> = Vec::new();
        // The rows of pieces whose points are not all taken: the last of them is the popped
        // point's.
        let mut rows = self.h as i64;
        let mut forbidden = vec![false; self.mask.len()];
        let mut done = Repairs::default();
        loop {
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
