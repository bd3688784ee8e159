//! Float shapes → octilinear integer polygons that hug them, on the unit lattice.
//!
//! Every unit cell is cut by its two diagonals into four *quarters* (S, E, N, W). A shape
//! covers a quarter when it holds the quarter's centroid (exact scanline sampling; centroids
//! never lie on a lattice line or a lattice diagonal). Per cell, the covered quarters become a
//! *piece*: nothing, the full cell, or one of the four half cells cut along a diagonal (three
//! or four quarters → full, two adjacent → that half, two opposite → full so thin features
//! survive, one → nothing). Pieces have integer corners, axis or diagonal sides, and the union
//! of a net's pieces is an octilinear integer polygon set whose boundary stays within about
//! half a unit of the true one: a staircase that follows curves, and the exact shape where
//! the shape is itself octilinear on the lattice.
//!
//! Two closed pieces meet only at lattice points, so the output rules (disjoint nets, simple
//! rings) are checked and repaired point by point: nets meeting at a point are merged, and a
//! point where one net's pieces touch only at a corner (a pinch) is filled (or, where the
//! outline forbids that, the smaller side is removed), until every point is clean. Then the
//! boundary is traced into rings; all of it is exact integer work.

/// Quarter bits of a cell's mask.
pub(crate) const S: u8 = 1;
pub(crate) const E: u8 = 2;
pub(crate) const N: u8 = 4;
pub(crate) const W: u8 = 8;
/// The whole cell.
pub(crate) const FULL: u8 = 15;

/// No owner.
pub(crate) const NONE: u32 = u32::MAX;

/// The piece a set of covered quarters becomes (see the module doc).
pub(crate) fn normalize(m: u8) -> u8 {
    match m & FULL {
        0 | 1 | 2 | 4 | 8 => 0,
        3 | 6 | 12 | 9 => m & FULL,
        _ => FULL,
    }
}

fn is_piece(m: u8) -> bool {
    matches!(m, 0 | 3 | 6 | 9 | 12 | FULL)
}

/// Union-find over net ids, with path halving.
#[derive(Clone, Debug, Default)]
pub(crate) struct Groups {
    parent: Vec<u32>,
}

impl Groups {
    pub(crate) fn new(n: usize) -> Groups {
        Groups {
            parent: (0..n as u32).collect(),
        }
    }

    /// A new singleton group; returns its id.
    pub(crate) fn add(&mut self) -> u32 {
        let id = self.parent.len() as u32;
        self.parent.push(id);
        id
    }

    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while let Some(&p) = self.parent.get(x as usize) {
            if p == x {
                break;
            }
            let gp = self.parent.get(p as usize).copied().unwrap_or(p);
            self.parent[x as usize] = gp;
            x = gp;
        }
        x
    }

    /// Joins the groups of `a` and `b`; true if they were apart.
    pub(crate) fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb || ra as usize >= self.parent.len() || rb as usize >= self.parent.len() {
            return false;
        }
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        self.parent[hi as usize] = lo;
        true
    }
}

/// Per quarter of each cell of a `w` × `h` lattice, the net painted there.
pub(crate) struct Raster {
    pub(crate) w: usize,
    pub(crate) h: usize,
    owner: Vec<u32>,
}

/// Sample rows of a cell row: (y offset, quarter bits and x offsets sampled on it).
const ROWS: [(f64, [(f64, u8); 2]); 3] = [
    (1.0 / 6.0, [(0.5, S), (0.5, S)]),
    (0.5, [(1.0 / 6.0, W), (5.0 / 6.0, E)]),
    (5.0 / 6.0, [(0.5, N), (0.5, N)]),
];

fn bit_index(b: u8) -> usize {
    match b {
        S => 0,
        E => 1,
        N => 2,
        _ => 3,
    }
}

/// What painting one shape did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Painted {
    /// Quarters it covers inside the lattice.
    pub(crate) quarters: usize,
    /// Of those, quarters outside the limit (the outline); at least 1 if the shape reaches
    /// past the lattice.
    pub(crate) outside: usize,
}

impl Raster {
    pub(crate) fn new(w: usize, h: usize) -> Raster {
        Raster {
            w,
            h,
            owner: vec![NONE; 4 * w * h],
        }
    }

    /// Paints the even-odd fill of `rings` (unit coordinates) with net `id`; a quarter that
    /// another net holds already joins the two nets in `groups` (their copper overlaps).
    /// `limit` (cell masks of the outline) only counts what lies outside it.
    pub(crate) fn paint(
        &mut self,
        rings: &[Vec<[f64; 2]>],
        id: u32,
        groups: &mut Groups,
        limit: Option<&[u8]>,
    ) -> Painted {
        let mut out = Painted::default();
        let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut xlo, mut xhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in rings {
            for p in r {
                ylo = ylo.min(p[1]);
                yhi = yhi.max(p[1]);
                xlo = xlo.min(p[0]);
                xhi = xhi.max(p[0]);
            }
        }
        // Reaching past the lattice by more than a sample's offset is reaching outside the
        // outline (the lattice is the outline's bounding box).
        let m = 1.0 / 6.0;
        if xlo < -m || ylo < -m || xhi > self.w as f64 + m || yhi > self.h as f64 + m {
            out.outside += 1;
        }
        if !(ylo.is_finite() && yhi.is_finite()) || yhi < 0.0 || ylo > self.h as f64 {
            return out;
        }
        let j0 = ylo.floor().max(0.0) as usize;
        let j1 = (yhi.floor().max(0.0) as usize).min(self.h.saturating_sub(1));
        if j0 > j1 {
            return out;
        }
        let nrows = 3 * (j1 - j0 + 1);
        let mut xs: Vec<Vec<f64>> = vec![Vec::new(); nrows];
        for r in rings {
            let n = r.len();
            for k in 0..n {
                let (a, b) = (r[k], r[(k + 1) % n]);
                let (lo, hi) = if a[1] <= b[1] { (a, b) } else { (b, a) };
                if hi[1] - lo[1] <= 0.0 {
                    continue;
                }
                let ja = (lo[1].floor().max(j0 as f64) as usize).max(j0);
                let jb = (hi[1].floor().max(0.0) as usize).min(j1);
                for j in ja..=jb {
                    for (t, row) in ROWS.iter().enumerate() {
                        let ys = j as f64 + row.0;
                        if lo[1] <= ys && ys < hi[1] {
                            let x = lo[0] + (ys - lo[1]) * (hi[0] - lo[0]) / (hi[1] - lo[1]);
                            xs[3 * (j - j0) + t].push(x);
                        }
                    }
                }
            }
        }
        let w = self.w as f64;
        for (k, row) in xs.iter_mut().enumerate() {
            if row.len() < 2 {
                continue;
            }
            row.sort_by(f64::total_cmp);
            let j = j0 + k / 3;
            let samples = &ROWS[k % 3].1;
            let distinct = if k % 3 == 1 { 2 } else { 1 };
            for pair in row.chunks_exact(2) {
                let (xa, xb) = (pair[0], pair[1]);
                for &(dx, bit) in &samples[..distinct] {
                    // Cells i with xa < i + dx < xb.
                    let i0 = (xa - dx).floor() + 1.0;
                    let i1 = (xb - dx).ceil() - 1.0;
                    let (i0, i1) = (i0.max(0.0), i1.min(w - 1.0));
                    if i0 > i1 {
                        continue;
                    }
                    for i in i0 as usize..=i1 as usize {
                        let cell = j * self.w + i;
                        let q = 4 * cell + bit_index(bit);
                        out.quarters += 1;
                        if limit.is_some_and(|l| l[cell] & bit == 0) {
                            out.outside += 1;
                        }
                        let o = self.owner[q];
                        if o == NONE {
                            self.owner[q] = id;
                        } else if o != id {
                            groups.union(o, id);
                        }
                    }
                }
            }
        }
        out
    }

    /// Turns quarters into pieces, one net group per cell: groups whose pieces share a cell
    /// meet there, and are joined.
    pub(crate) fn pieces(&self, groups: &mut Groups) -> Cells {
        let n = self.w * self.h;
        let mut cells = Cells {
            w: self.w,
            h: self.h,
            mask: vec![0; n],
            root: vec![NONE; n],
        };
        loop {
            let mut joined = false;
            for c in 0..n {
                let mut by: [(u32, u8); 4] = [(NONE, 0); 4];
                let mut k = 0;
                for (qi, bit) in [S, E, N, W].into_iter().enumerate() {
                    let o = self.owner[4 * c + qi];
                    if o == NONE {
                        continue;
                    }
                    let r = groups.find(o);
                    match by[..k].iter_mut().find(|e| e.0 == r) {
                        Some(e) => e.1 |= bit,
                        None => {
                            by[k] = (r, bit);
                            k += 1;
                        }
                    }
                }
                let live: Vec<(u32, u8)> = by[..k]
                    .iter()
                    .copied()
                    .filter(|&(_, m)| normalize(m) != 0)
                    .collect();
                match live.as_slice() {
                    [] => {
                        cells.mask[c] = 0;
                        cells.root[c] = NONE;
                    }
                    [(r, m)] => {
                        cells.mask[c] = normalize(*m);
                        cells.root[c] = *r;
                    }
                    [(r, _), rest @ ..] => {
                        for (o, _) in rest {
                            joined |= groups.union(*r, *o);
                        }
                        let all = by[..k].iter().fold(0, |a, e| a | e.1);
                        cells.mask[c] = normalize(all);
                        cells.root[c] = groups.find(*r);
                    }
                }
            }
            if !joined {
                return cells;
            }
        }
    }
}

/// A traced component: its net group and rings (outer first, then holes).
pub(crate) type Component = (u32, Vec<Vec<[i64; 2]>>);

/// One piece per cell: its mask (see [`normalize`]) and net group.
#[derive(Clone, Debug)]
pub(crate) struct Cells {
    pub(crate) w: usize,
    pub(crate) h: usize,
    pub(crate) mask: Vec<u8>,
    pub(crate) root: Vec<u32>,
}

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
    fn cell(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h)
            .then(|| y as usize * self.w + x as usize)
    }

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
        let mut queued = vec![true; npts];
        let mut work: Vec<u32> = (0..npts as u32).collect();
        let mut forbidden = vec![false; self.mask.len()];
        let mut done = Repairs::default();
        while let Some(pi) = work.pop() {
            queued[pi as usize] = false;
            let (x, y) = (pi as i64 % (w + 1), pi as i64 / (w + 1));
            let mut cov = [false; 8];
            let mut cellof = [None; 8];
            let mut root = NONE;
            for (k, &(dx, dy, bit)) in SECTORS.iter().enumerate() {
                if let Some(c) = self.cell(x + dx, y + dy) {
                    cellof[k] = Some(c);
                    if self.mask[c] & bit != 0 {
                        cov[k] = true;
                        let r = groups.find(self.root[c]);
                        if root == NONE {
                            root = r;
                        } else if r != root {
                            groups.union(root, r);
                            root = groups.find(root);
                        }
                    }
                }
            }
            let runs = (0..8).filter(|&k| cov[k] && !cov[(k + 7) % 8]).count();
            if runs <= 1 {
                continue;
            }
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
                        work.push(p as u32);
                    }
                }
            }
        }
        done
    }

    /// The boundary rings, per component: `(group, outer ring, holes)`, rings open, with
    /// collinear vertices merged. Needs a repaired lattice (else an error says where).
    pub(crate) fn trace(&self, groups: &mut Groups) -> Result<Vec<Component>, String> {
        const DIRS: [(i64, i64); 8] = [
            (1, 0),
            (1, 1),
            (0, 1),
            (-1, 1),
            (-1, 0),
            (-1, -1),
            (0, -1),
            (1, -1),
        ];
        let dir_of = |dx: i64, dy: i64| DIRS.iter().position(|&d| d == (dx, dy)).unwrap_or(0) as u8;
        let (w, h) = (self.w as i64, self.h as i64);
        let pw = (w + 1) as usize;
        let npts = pw * (h + 1) as usize;
        let mut next = vec![u8::MAX; npts];
        let mut left = vec![0u32; npts];
        let mask_at = |x: i64, y: i64| self.cell(x, y).map_or(0, |c| self.mask[c]);
        let mut comp = Groups::new(self.mask.len());
        for c in 0..self.mask.len() {
            let m = self.mask[c];
            if m == 0 {
                continue;
            }
            let (i, j) = ((c % self.w) as i64, (c / self.w) as i64);
            if m & S != 0 && mask_at(i, j - 1) & N != 0 {
                if let Some(b) = self.cell(i, j - 1) {
                    comp.union(c as u32, b as u32);
                }
            }
            if m & E != 0 && mask_at(i + 1, j) & W != 0 {
                if let Some(b) = self.cell(i + 1, j) {
                    comp.union(c as u32, b as u32);
                }
            }
            let mut edges: Vec<((i64, i64), (i64, i64))> = Vec::with_capacity(4);
            if m & S != 0 && mask_at(i, j - 1) & N == 0 {
                edges.push(((i, j), (i + 1, j)));
            }
            if m & E != 0 && mask_at(i + 1, j) & W == 0 {
                edges.push(((i + 1, j), (i + 1, j + 1)));
            }
            if m & N != 0 && mask_at(i, j + 1) & S == 0 {
                edges.push(((i + 1, j + 1), (i, j + 1)));
            }
            if m & W != 0 && mask_at(i - 1, j) & E == 0 {
                edges.push(((i, j + 1), (i, j)));
            }
            match m {
                3 => edges.push(((i + 1, j + 1), (i, j))),
                6 => edges.push(((i, j + 1), (i + 1, j))),
                12 => edges.push(((i, j), (i + 1, j + 1))),
                9 => edges.push(((i + 1, j), (i, j + 1))),
                _ => {}
            }
            for (a, b) in edges {
                let p = a.1 as usize * pw + a.0 as usize;
                if next[p] != u8::MAX {
                    return Err(format!(
                        "two boundary edges leave lattice point ({}, {})",
                        a.0, a.1
                    ));
                }
                next[p] = dir_of(b.0 - a.0, b.1 - a.1);
                left[p] = c as u32;
            }
        }
        let mut out: Vec<Component> = Vec::new();
        let mut slot: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
        let mut holes: Vec<(u32, Vec<[i64; 2]>)> = Vec::new();
        let mut seen = vec![false; npts];
        for s in 0..npts {
            if next[s] == u8::MAX || seen[s] {
                continue;
            }
            let mut pts: Vec<([i64; 2], u8)> = Vec::new();
            let mut p = s;
            loop {
                if seen[p] {
                    break;
                }
                seen[p] = true;
                let d = next[p];
                let Some(&(dx, dy)) = DIRS.get(d as usize) else {
                    return Err(format!("the boundary stops at lattice point {}", p));
                };
                let (x, y) = ((p % pw) as i64, (p / pw) as i64);
                pts.push(([x, y], d));
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx > w || ny > h {
                    return Err(format!("the boundary leaves the lattice at ({x}, {y})"));
                }
                p = ny as usize * pw + nx as usize;
            }
            if p != s {
                return Err(format!(
                    "a boundary ring does not close at lattice point {}",
                    p
                ));
            }
            let n = pts.len();
            let ring: Vec<[i64; 2]> = (0..n)
                .filter(|&k| pts[(k + n - 1) % n].1 != pts[k].1)
                .map(|k| pts[k].0)
                .collect();
            let cell = left[s];
            let group = groups.find(self.root[cell as usize]);
            let c = comp.find(cell);
            if crate::layout::geom::signed_area2(&ring) > 0 {
                slot.insert(c, out.len());
                out.push((group, vec![ring]));
            } else {
                holes.push((c, ring));
            }
        }
        for (c, ring) in holes {
            match slot.get(&c) {
                Some(&k) => out[k].1.push(ring),
                None => return Err("a hole without its outer ring".into()),
            }
        }
        Ok(out)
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

    #[test]
    fn pieces_of_quarters() {
        assert_eq!(normalize(S | E | N), FULL);
        assert_eq!(normalize(S | N), FULL);
        assert_eq!(normalize(S | E), S | E);
        assert_eq!(normalize(W), 0);
    }

    #[test]
    fn a_checkerboard_pinch_is_filled() {
        let mut cells = Cells {
            w: 2,
            h: 2,
            mask: vec![FULL, 0, 0, FULL],
            root: vec![0, NONE, NONE, 0],
        };
        let mut g = Groups::new(1);
        let r = cells.repair(&mut g, None);
        assert_eq!(r.filled, 1);
        let rings = cells.trace(&mut g).unwrap();
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].1.len(), 1);
    }

    #[test]
    fn a_half_cell_square_traces_to_a_triangle() {
        let mut r = Raster::new(2, 2);
        let mut g = Groups::new(1);
        r.paint(&[vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]], 0, &mut g, None);
        let mut cells = r.pieces(&mut g);
        cells.repair(&mut g, None);
        let rings = cells.trace(&mut g).unwrap();
        assert_eq!(rings, vec![(0, vec![vec![[0, 0], [2, 0], [2, 2]]])]);
    }
}
