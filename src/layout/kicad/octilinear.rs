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
//! boundary is traced into rings; all of it is exact integer work. This module paints and
//! makes pieces; `repair.rs` cleans the lattice points and `trace.rs` traces the rings.

use crate::slices::filled;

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

pub(crate) fn is_piece(m: u8) -> bool {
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

/// Per quarter of each cell of a `w` × `h` lattice, the net painted there: per cell one net
/// and the quarters it painted, and for the few cells where several nets painted (their copper
/// comes within a cell of each other) the net of each quarter apart. (Five bytes a cell, where
/// a net per quarter was sixteen: a large board's lattice has tens of millions of cells.)
pub(crate) struct Raster {
    pub(crate) w: usize,
    pub(crate) h: usize,
    /// Per cell: the net that painted it, [`NONE`] if none; for a cell of several nets, its
    /// index in `mixed`.
    owner: Vec<u32>,
    /// Per cell: the quarters its net painted, or [`MIXED`].
    quarters: Vec<u8>,
    /// Per cell of several nets: (cell, the net of each quarter S, E, N, W).
    mixed: Vec<(usize, [u32; 4])>,
}

/// The mark of a cell in which several nets painted.
const MIXED: u8 = 0x80;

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
    /// Whether it reaches past the lattice (the outline's bounding box), so outside the
    /// outline; what it covers inside the lattice but outside the outline is told apart
    /// once the outline is known ([`reaches_outside`]).
    pub(crate) past: bool,
    /// The lattice cells its quarters may lie in (x0, x1, y0, y1, inclusive; a cell wider
    /// on every side than its bounding box), `None` if that misses the lattice.
    pub(crate) cells: Option<[usize; 4]>,
}

impl Painted {
    /// What painting this and then `other` did.
    pub(crate) fn add(&mut self, other: Painted) {
        self.quarters += other.quarters;
        self.past |= other.past;
        self.cells = match (self.cells, other.cells) {
            (Some(a), Some(b)) => Some([
                a[0].min(b[0]),
                a[1].max(b[1]),
                a[2].min(b[2]),
                a[3].max(b[3]),
            ]),
            (a, b) => a.or(b),
        };
    }
}

/// The cells `i` of `0..n` within a cell of `[lo, hi]`, inclusive, if any.
fn cell_span(lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
    let (l, h) = (lo.floor() - 1.0, hi.floor() + 1.0);
    (l.is_finite() && h >= 0.0 && l <= n as f64 - 1.0)
        .then(|| (l.max(0.0) as usize, (h as usize).min(n - 1)))
}

/// Calls `covered(cells, quarter bit)` for every run of cells (consecutive in a row) of a
/// `w` × `h` lattice whose quarter `bit` has its centroid in the even-odd fill of `rings`
/// (unit coordinates); returns what that painted besides the quarters: whether the rings reach
/// past the lattice by more than a sample's offset (the lattice is the outline's bounding box,
/// so that is reaching outside the outline), and the cells the quarters may lie in.
fn covered_quarters(
    rings: &[Vec<[f64; 2]>],
    w: usize,
    h: usize,
    mut covered: impl FnMut(std::ops::Range<usize>, u8),
) -> Painted {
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
    let m = 1.0 / 6.0;
    let reach = Painted {
        quarters: 0,
        past: xlo < -m || ylo < -m || xhi > w as f64 + m || yhi > h as f64 + m,
        cells: cell_span(xlo, xhi, w)
            .zip(cell_span(ylo, yhi, h))
            .map(|((x0, x1), (y0, y1))| [x0, x1, y0, y1]),
    };
    if !(ylo.is_finite() && yhi.is_finite()) || yhi < 0.0 || ylo > h as f64 {
        return reach;
    }
    let j0 = ylo.floor().max(0.0) as usize;
    let j1 = (yhi.floor().max(0.0) as usize).min(h.saturating_sub(1));
    if j0 > j1 {
        return reach;
    }
    // Every sample row's crossings, as (sample row, x): one buffer, not one per row.
    let mut xs: Vec<(usize, f64)> = Vec::new();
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
                        xs.push((3 * (j - j0) + t, x));
                    }
                }
            }
        }
    }
    let wf = w as f64;
    xs.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    for row in xs.chunk_by(|a, b| a.0 == b.0) {
        if row.len() < 2 {
            continue;
        }
        let k = row[0].0;
        let j = j0 + k / 3;
        let samples = &ROWS[k % 3].1;
        let distinct = if k % 3 == 1 { 2 } else { 1 };
        for pair in row.chunks_exact(2) {
            let (xa, xb) = (pair[0].1, pair[1].1);
            for &(dx, bit) in &samples[..distinct] {
                // Cells i with xa < i + dx < xb.
                let i0 = (xa - dx).floor() + 1.0;
                let i1 = (xb - dx).ceil() - 1.0;
                let (i0, i1) = (i0.max(0.0), i1.min(wf - 1.0));
                if i0 > i1 {
                    continue;
                }
                covered(j * w + i0 as usize..j * w + i1 as usize + 1, bit);
            }
        }
    }
    reach
}

/// True if the even-odd fill of `rings` covers a quarter that `limit` (cell masks of the
/// outline) does not.
pub(crate) fn reaches_outside(rings: &[Vec<[f64; 2]>], w: usize, h: usize, limit: &[u8]) -> bool {
    let mut outside = false;
    covered_quarters(rings, w, h, |cells, bit| {
        outside |= limit[cells].iter().any(|&l| l & bit == 0)
    });
    outside
}

/// The pieces of the even-odd fill of `rings` alone (one net, group 0) on a `w` × `h`
/// lattice: what painting them on an empty [`Raster`] and [`Raster::pieces`] give, without
/// the raster's four owners per cell.
pub(crate) fn single_net_pieces(rings: &[Vec<[f64; 2]>], w: usize, h: usize) -> Cells {
    let mut mask = filled(w * h, 0u8);
    covered_quarters(rings, w, h, |cells, bit| {
        mask[cells].iter_mut().for_each(|m| *m |= bit)
    });
    let mut root = filled(w * h, NONE);
    let n = w * h;
    let mut c = 0;
    while c < n {
        // Eight empty or eight whole cells at a time: their quarters are their pieces.
        match word(&mask, c) {
            Some(0) => {}
            Some(FULL8) => root[c..c + 8].fill(0),
            _ => {
                for k in c..(c + 8).min(n) {
                    mask[k] = normalize(mask[k]);
                    if mask[k] != 0 {
                        root[k] = 0;
                    }
                }
            }
        }
        c += 8;
    }
    Cells { w, h, mask, root }
}

impl Raster {
    pub(crate) fn new(w: usize, h: usize) -> Raster {
        Raster {
            w,
            h,
            owner: filled(w * h, NONE),
            quarters: filled(w * h, 0),
            mixed: Vec::new(),
        }
    }

    /// Paints the even-odd fill of `rings` (unit coordinates) with net `id`; a quarter that
    /// another net holds already joins the two nets in `groups` (their copper overlaps).
    pub(crate) fn paint(
        &mut self,
        rings: &[Vec<[f64; 2]>],
        id: u32,
        groups: &mut Groups,
    ) -> Painted {
        let mut quarters = 0;
        let Raster {
            w,
            h,
            owner,
            quarters: qs,
            mixed,
        } = self;
        let reach = covered_quarters(rings, *w, *h, |cells, bit| {
            quarters += cells.len();
            // Most runs (tracks, pours) meet no other net: painted in bulk.
            let (os, run) = (&mut owner[cells.clone()], &mut qs[cells.clone()]);
            // (Both tests without an early exit, so that they run on vector lanes.)
            if !run.contains(&MIXED) && os.iter().fold(true, |a, &o| a & (o == NONE || o == id)) {
                os.fill(id);
                run.iter_mut().for_each(|q| *q |= bit);
                return;
            }
            for cell in cells {
                let (o, q) = (owner[cell], qs[cell]);
                if q == MIXED {
                    let slot = &mut mixed[o as usize].1[bit_index(bit)];
                    if *slot == NONE {
                        *slot = id;
                    } else if *slot != id {
                        groups.union(*slot, id);
                    }
                } else if o == NONE || o == id {
                    owner[cell] = id;
                    qs[cell] = q | bit;
                } else if q & bit != 0 {
                    groups.union(o, id);
                } else {
                    // A second net in this cell: its quarters apart from now on.
                    let mut by = [NONE; 4];
                    for b in [S, E, N, W] {
                        if q & b != 0 {
                            by[bit_index(b)] = o;
                        }
                    }
                    by[bit_index(bit)] = id;
                    owner[cell] = mixed.len() as u32;
                    qs[cell] = MIXED;
                    mixed.push((cell, by));
                }
            }
        });
        Painted { quarters, ..reach }
    }

    /// Turns quarters into pieces, one net group per cell: groups whose pieces share a cell
    /// meet there, and are joined.
    pub(crate) fn pieces(self, groups: &mut Groups) -> Cells {
        let Raster {
            w,
            h,
            owner,
            quarters,
            mixed,
        } = self;
        // The buffers become the pieces' (mask, group) in place.
        let mut cells = Cells {
            w,
            h,
            mask: quarters,
            root: owner,
        };
        let n = w * h;
        let mut c0 = 0;
        while c0 < n {
            // Eight empty cells, or eight whole cells of one net each, at a time: they are
            // their pieces already (a cell's owner is set with its first quarter).
            if matches!(word(&cells.mask, c0), Some(0 | FULL8)) {
                c0 += 8;
                continue;
            }
            for c in c0..(c0 + 8).min(n) {
                let (q, o) = (cells.mask[c], cells.root[c]);
                if q == MIXED {
                    continue;
                }
                // One net's quarters (or none): the piece they make (its net's group found at
                // the end, once groups are joined).
                let m = if o == NONE { 0 } else { normalize(q) };
                cells.mask[c] = m;
                cells.root[c] = if m == 0 { NONE } else { o };
            }
            c0 += 8;
        }
        // Cells holding quarters of more than one group: only these change as groups join
        // (joins only merge, so the groups' final partition is the same in any order).
        let mut several: Vec<&(usize, [u32; 4])> = Vec::new();
        let mut joined = false;
        for m in &mixed {
            let (j, s) = piece(m, groups, &mut cells);
            joined |= j;
            if s {
                several.push(m);
            }
        }
        while joined {
            joined = false;
            for &m in &several {
                joined |= piece(m, groups, &mut cells).0;
            }
        }
        // Neighbours mostly share a net: its group found once for a run of them.
        let mut last = (NONE, NONE);
        for r in cells.root.iter_mut().filter(|r| **r != NONE) {
            if *r != last.0 {
                last = (*r, groups.find(*r));
            }
            *r = last.1;
        }
        cells
    }
}

/// The piece of cell `c` from the nets of its quarters `q` (S, E, N, W) and their groups, into
/// `cells`; whether it joined groups, and whether quarters of several groups lie in it.
fn piece(&(c, q): &(usize, [u32; 4]), groups: &mut Groups, cells: &mut Cells) -> (bool, bool) {
    let mut by: [(u32, u8); 4] = [(NONE, 0); 4];
    let mut k = 0;
    for (o, bit) in q.into_iter().zip([S, E, N, W]) {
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
    // The groups whose quarters make a piece here (at most four, no allocation).
    let mut live: [(u32, u8); 4] = [(NONE, 0); 4];
    let mut nl = 0;
    for &e in &by[..k] {
        if normalize(e.1) != 0 {
            live[nl] = e;
            nl += 1;
        }
    }
    let mut joined = false;
    match &live[..nl] {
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
    (joined, k > 1)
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

impl Cells {
    pub(crate) fn cell(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h)
            .then(|| y as usize * self.w + x as usize)
    }
}

/// The eight bytes of `s` from `i` as one word, if there are eight: the lattice's long runs
/// (empty rows, whole pours, the outline's inside) are read a word at a time.
#[inline]
pub(crate) fn word(s: &[u8], i: usize) -> Option<u64> {
    let bytes: [u8; 8] = s.get(i..i + 8)?.try_into().ok()?;
    Some(u64::from_ne_bytes(bytes))
}

/// Eight whole cells' masks as one [`word`].
pub(crate) const FULL8: u64 = u64::from_ne_bytes([FULL; 8]);

/// The first index from `i` on where `s` holds a byte other than `b`, or `s.len()`.
pub(crate) fn skip_bytes(s: &[u8], mut i: usize, b: u8) -> usize {
    let b8 = u64::from_ne_bytes([b; 8]);
    while word(s, i) == Some(b8) {
        i += 8;
    }
    while s.get(i) == Some(&b) {
        i += 1;
    }
    i
}

/// The first index from `i` on where `s` holds a zero byte, or `s.len()`.
pub(crate) fn run_end(s: &[u8], mut i: usize) -> usize {
    const ONES: u64 = u64::from_ne_bytes([1; 8]);
    const HIGH: u64 = u64::from_ne_bytes([0x80; 8]);
    // No byte of v is zero iff (v - ONES) & !v & HIGH is zero.
    while let Some(v) = word(s, i) {
        if v.wrapping_sub(ONES) & !v & HIGH != 0 {
            break;
        }
        i += 8;
    }
    while s.get(i).is_some_and(|&b| b != 0) {
        i += 1;
    }
    i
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

    /// The raster as it was, one net per quarter: the reference for [`Raster`], which keeps
    /// one net per cell and the quarters apart only where several nets paint a cell.
    fn reference_pieces(
        shapes: &[(Vec<Vec<[f64; 2]>>, u32)],
        w: usize,
        h: usize,
        nets: usize,
    ) -> (Cells, Vec<u32>) {
        let mut g = Groups::new(nets);
        let mut owner = vec![NONE; 4 * w * h];
        for (rings, id) in shapes {
            covered_quarters(rings, w, h, |cells, bit| {
                for cell in cells {
                    let q = &mut owner[4 * cell + bit_index(bit)];
                    if *q == NONE {
                        *q = *id;
                    } else if *q != *id {
                        g.union(*q, *id);
                    }
                }
            });
        }
        let mut cells = Cells {
            w,
            h,
            mask: vec![0; w * h],
            root: vec![NONE; w * h],
        };
        let quarters = |c: usize| {
            (
                c,
                [
                    owner[4 * c],
                    owner[4 * c + 1],
                    owner[4 * c + 2],
                    owner[4 * c + 3],
                ],
            )
        };
        let mut joined = true;
        while joined {
            joined = false;
            for c in 0..w * h {
                joined |= piece(&quarters(c), &mut g, &mut cells).0;
            }
        }
        for r in cells.root.iter_mut().filter(|r| **r != NONE) {
            *r = g.find(*r);
        }
        let groups = (0..nets as u32).map(|i| g.find(i)).collect();
        (cells, groups)
    }

    proptest::proptest! {
        #[test]
        fn byte_runs_are_found_a_word_at_a_time(
            s in proptest::collection::vec(proptest::sample::select(vec![0u8, 15, 15, 15, 15, 15, 3, 0x80, 0xff]), 0..40),
            i in 0usize..45,
        ) {
            let plain = |f: &dyn Fn(u8) -> bool| (i..s.len()).find(|&k| f(s[k])).unwrap_or(s.len().max(i));
            proptest::prop_assert_eq!(skip_bytes(&s, i, 15), plain(&|b| b != 15));
            proptest::prop_assert_eq!(skip_bytes(&s, i, 0), plain(&|b| b != 0));
            proptest::prop_assert_eq!(run_end(&s, i), plain(&|b| b == 0));
        }

        #[test]
        fn single_net_pieces_are_a_raster_of_one_net(
            rects in proptest::collection::vec((0.0..20.0f64, 0.0..6.0f64, 0.2..12.0f64, 0.2..5.0f64), 1..6)
        ) {
            // Even-odd fill of overlapping rectangles: whole runs, holes, partial cells.
            let (w, h) = (21, 7);
            let rings: Vec<Vec<[f64; 2]>> = rects
                .iter()
                .map(|&(x, y, a, b)| vec![[x, y], [x + a, y], [x + a, y + b], [x, y + b]])
                .collect();
            let got = single_net_pieces(&rings, w, h);
            let mut g = Groups::new(1);
            let mut r = Raster::new(w, h);
            r.paint(&rings, 0, &mut g);
            let want = r.pieces(&mut g);
            proptest::prop_assert_eq!(got.mask, want.mask);
            proptest::prop_assert_eq!(got.root, want.root);
        }

        #[test]
        fn raster_matches_one_net_per_quarter(
            shapes in proptest::collection::vec(
                (0.0..8.0f64, 0.0..8.0f64, 0.2..4.0f64, 0.2..4.0f64, 0u32..4, proptest::bool::ANY),
                1..10,
            )
        ) {
            let (w, h) = (9, 9);
            // Rectangles and right triangles (whose diagonals cut quarters) of four nets.
            let shapes: Vec<(Vec<Vec<[f64; 2]>>, u32)> = shapes
                .into_iter()
                .map(|(x, y, a, b, id, tri)| {
                    let ring = if tri {
                        vec![[x, y], [x + a, y], [x, y + b]]
                    } else {
                        vec![[x, y], [x + a, y], [x + a, y + b], [x, y + b]]
                    };
                    (vec![ring], id)
                })
                .collect();
            let (want, want_groups) = reference_pieces(&shapes, w, h, 4);
            let mut g = Groups::new(4);
            let mut r = Raster::new(w, h);
            for (rings, id) in &shapes {
                r.paint(rings, *id, &mut g);
            }
            let got = r.pieces(&mut g);
            proptest::prop_assert_eq!(&got.mask, &want.mask);
            proptest::prop_assert_eq!(&got.root, &want.root);
            let got_groups: Vec<u32> = (0..4).map(|i| g.find(i)).collect();
            proptest::prop_assert_eq!(got_groups, want_groups);
        }
    }

    #[test]
    fn a_half_cell_square_traces_to_a_triangle() {
        let mut r = Raster::new(2, 2);
        let mut g = Groups::new(1);
        r.paint(&[vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]], 0, &mut g);
        let mut cells = r.pieces(&mut g);
        cells.repair(&mut g, None);
        let rings = cells.trace(&mut g).unwrap();
        assert_eq!(rings, vec![(0, vec![vec![[0, 0], [2, 0], [2, 2]]])]);
    }
}
