//! A deterministic generator of circuit-board-like layouts, for tests, examples and benchmarks.
//!
//! [`board`] fills Q = \[0,U\]² with rectangular pads (some with 45° chamfered corners),
//! octagonal vias, traces (octilinear paths with 45° and 90° bends, outlined as simple
//! polygons), buses of parallel traces, and a few large copper pours with many holes, some
//! holding a pad or via as an island. Every result is a valid input in the sense of the
//! specification: integer vertices in `[0,U]`, octilinear edges, simple rings, holes strictly
//! inside their outer ring and pairwise disjoint, and all polygons pairwise disjoint as closed
//! sets (as close as one unit apart, and some on the border of Q).
//!
//! How validity is guaranteed: Q is cut into a grid of cells whose closed boxes are at least one
//! unit apart; every component lies in the box of its own cell (or of its own block of cells,
//! for pours and buses). Inside a pour, holes lie in disjoint sub-boxes kept clear of the outer
//! ring, and an island lies in a box inset into its hole's interior. Pads and vias are convex by
//! construction; every trace outline is checked for simplicity (exactly, in integers) before it
//! is used, and replaced by a pad if the check fails.
//!
//! Only integer arithmetic and a hand-written splitmix64 generator are used, so the same
//! arguments give the same layout on every machine.

use crate::key::MAX_LEVEL;
use crate::layout::geom::{Feature, Layout, Point, Polygon};

/// The most polygons [`board`] makes: larger requests are clamped to this.
pub const MAX_COMPONENTS: usize = 1 << 20;

/// Material of pads and traces.
const COPPER: u32 = 1;
/// Materials of the two pour nets.
const POUR: [u32; 2] = [2, 3];
/// Material of vias.
const VIA: u32 = 4;

/// A pseudo-random circuit-board layout on Q = [0, 2^size_log2]² with `components` polygons.
///
/// Every pad, via, trace, island and pour counts as one polygon. The result has exactly
/// `min(components, max(1, U/2)²)` of them: each needs a grid cell of at least 2 × 2 units, so
/// small domains hold fewer (U = 1 and U = 2 hold one). Components are sized about
/// `U / sqrt(components)`, so the board is filled whatever the arguments; pours (with holes and
/// islands) and buses appear once cells are at least 8 units wide, traces once they are 8 × 4.
/// The edge-balanced quadtree has about `K · U · sqrt(components)` leaves, K ≈ 12 to 17
/// (growing slowly with U): for example about 1.4·10⁵ leaves for `board(10, 100, _)`,
/// 1.8·10⁶ for `board(12, 1000, _)` and 1.4·10⁸ for `board(16, 14000, _)`; see
/// [`board_for_leaves`] to aim at a leaf count.
///
/// Silly arguments are clamped rather than refused: `size_log2` above [`MAX_LEVEL`] is treated
/// as [`MAX_LEVEL`], `components` above [`MAX_COMPONENTS`] as [`MAX_COMPONENTS`], and
/// `components == 0` gives an empty layout. It never panics, and the same arguments give the
/// same layout on any machine (integer arithmetic and a built-in splitmix64 generator only).
///
/// Features are named `pad<i>`, `via<i>` and `trace<i>` (one polygon each; materials 1, 4 and
/// 1) and `pour1` / `pour2` (all pours of one net; materials 2 and 3).
///
/// ```
/// let layout = mortonmesh::board(10, 100, 42);
/// assert_eq!(layout.size(), 1024);
/// let polygons: usize = layout.features().iter().map(|f| f.polygons.len()).sum();
/// assert_eq!(polygons, 100);
/// assert_eq!(layout, mortonmesh::board(10, 100, 42)); // deterministic
/// ```
pub fn board(size_log2: u32, components: usize, seed: u64) -> Layout {
    let d = size_log2.min(MAX_LEVEL);
    let n = components.min(MAX_COMPONENTS);
    let features = if n == 0 {
        Vec::new()
    } else {
        generate(d, n, seed)
    };
    Layout::new(d, features).expect("the generator makes valid layouts")
}

/// A board whose edge-balanced quadtree has roughly `target_leaves` leaves.
///
/// Measured on [`board`] (release mode, several seeds): within about 15% for targets from 10⁴
/// to 3·10⁸; smaller targets make tiny boards whose leaf counts come in coarse steps, off by up
/// to a factor of 2 (or 4 for the odd seed). The domain doubles for every factor √10 of the
/// target (the smallest D with `target² <= 10^(D+1)`), and the number of components comes from
/// a measured table of K in `leaves ≈ K · U · sqrt(components)`:
///
/// | target leaves | 10⁴ | 10⁵ | 10⁶ | 10⁷ | 10⁸ |
/// |---|---|---|---|---|---|
/// | U | 2^7 | 2^9 | 2^11 | 2^13 | 2^15 |
/// | components | 69 | 298 | 1377 | 6647 | 34113 |
///
/// Deterministic, like [`board`].
///
/// ```
/// use mortonmesh::{Balance, LinearTree};
/// let layout = mortonmesh::board_for_leaves(20_000, 1);
/// let leaves = LinearTree::from_layout(&layout).balance(Balance::Edge).len();
/// assert!((10_000..40_000).contains(&leaves), "{leaves}");
/// ```
pub fn board_for_leaves(target_leaves: usize, seed: u64) -> Layout {
    let (d, n) = size_for_leaves(target_leaves as u64);
    board(d, n, seed)
}

/// Edge-balanced leaves of `board(d, n, _)` per `U · sqrt(n)`, in 1/1000ths, for `d = 0, 1, ...`
/// and the three thirds of the targets that pick `d` (measured in release mode over a few seeds,
/// at the middle of each third).
const LEAF_K: [[u64; 3]; 21] = [
    [1000, 1000, 1000],
    [2000, 2000, 2000],
    [4000, 4000, 2000],
    [5688, 5688, 3215],
    [7969, 6629, 4504],
    [9125, 7988, 7441],
    [13938, 15873, 8886],
    [10228, 10996, 9358],
    [14478, 11777, 10115],
    [14108, 12405, 11302],
    [14018, 13148, 12109],
    [14717, 13957, 13158],
    [15052, 14596, 13872],
    [15655, 15128, 14972],
    [15813, 16038, 15967],
    [16626, 17046, 16523],
    [17684, 17426, 16942],
    [18200, 18000, 17500],
    [18800, 18600, 18100],
    [19400, 19200, 18700],
    [20000, 19800, 19300],
];

/// `(size_log2, components)` for about `t` balanced leaves.
///
/// The leaf count is about `K · U · sqrt(n)` with K from [`LEAF_K`]. The domain doubles for
/// every factor √10 of the target (the smallest D with t² <= 10^(D+1): 2^7 for 10⁴, 2^13 for
/// 10⁷), so cells grow slowly with the target (about 15 units at 10⁴, 100 at 10⁷), and
/// n = (t / (K U))².
fn size_for_leaves(t: u64) -> (u32, usize) {
    let t = t.clamp(1, 1 << 50) as u128;
    let t2 = t * t;
    let mut d = 0usize;
    let mut p = 10u128; // 10^(d+1)
    while p < t2 && d < LEAF_K.len() - 1 {
        d += 1;
        p *= 10;
    }
    // Which third of (10^d, 10^(d+1)] t² is in: the cut points are 10^(d + 1/3) and
    // 10^(d + 2/3), i.e. 2.154 and 4.642 times 10^d.
    let third = if 1000 * t2 <= 2154 * (p / 10) {
        0
    } else if 1000 * t2 <= 4642 * (p / 10) {
        1
    } else {
        2
    };
    let den = LEAF_K[d][third] as u128 * (1u128 << d);
    let q = 1000 * t;
    let n = (q * q) / (den * den);
    (d as u32, n.clamp(1, MAX_COMPONENTS as u128) as usize)
}

// ---------------------------------------------------------------------------------------------
// Random numbers.

/// splitmix64 (Steele, Lea, Flood 2014).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`; 0 if `n == 0`).
    fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }

    /// Uniform in `lo..=hi`; `lo` if `hi <= lo`.
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        if hi <= lo {
            lo
        } else {
            lo + self.below((hi - lo) as u64 + 1) as i64
        }
    }

    /// True with probability `percent` / 100.
    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

/// A well-mixed seed for stream `i` of `seed`.
fn mix(seed: u64, i: u64) -> u64 {
    let mut r = Rng::new(seed ^ i.wrapping_mul(0xD1B5_4A32_D192_ED03));
    r.next_u64();
    r.next_u64()
}

// ---------------------------------------------------------------------------------------------
// Boxes and the grid of cells.

/// A closed box `[x0,x1] × [y0,y1]` with `x1 > x0`, `y1 > y0`.
#[derive(Clone, Copy, Debug)]
struct Bx {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
}

impl Bx {
    fn w(&self) -> i64 {
        self.x1 - self.x0
    }
    fn h(&self) -> i64 {
        self.y1 - self.y0
    }
}

/// `gx × gy` cells over `[0,u]²`. Column `i` has the box `[b(i), b(i+1) - 1]` with
/// `b(i) = floor(i·u/gx)`, the last one `[b(gx-1), u]`: boxes of neighbouring cells are exactly
/// one unit apart, and each is at least `cmin - 1 >= 1` wide (or `u` wide when `gx == 1`).
struct Grid {
    u: i64,
    gx: usize,
    gy: usize,
    /// `min(floor(u/gx), floor(u/gy))`.
    cmin: i64,
}

impl Grid {
    fn new(u: i64, gx: usize, gy: usize) -> Grid {
        let cmin = (u / gx as i64).min(u / gy as i64);
        Grid { u, gx, gy, cmin }
    }

    fn span(&self, g: usize, i: usize, k: usize) -> (i64, i64) {
        let b = |i: usize| (i as i128 * self.u as i128 / g as i128) as i64;
        let hi = if i + k >= g { self.u } else { b(i + k) - 1 };
        (b(i), hi)
    }

    /// The box of the `kx × ky` block of cells with lower-left cell `(cx, cy)`.
    fn block(&self, cx: usize, cy: usize, kx: usize, ky: usize) -> Bx {
        let (x0, x1) = self.span(self.gx, cx, kx);
        let (y0, y1) = self.span(self.gy, cy, ky);
        Bx { x0, y0, x1, y1 }
    }
}

fn ceil_sqrt(n: usize) -> usize {
    let mut r = (n as f64).sqrt() as usize;
    while r * r < n {
        r += 1;
    }
    while r > 1 && (r - 1) * (r - 1) >= n {
        r -= 1;
    }
    r.max(1)
}

// ---------------------------------------------------------------------------------------------
// The plan: which cells hold what.

#[derive(Clone, Copy, Debug)]
enum Kind {
    /// One pad, via or trace in one cell.
    Single,
    /// A pour over `kx × ky` cells with `islands` islands in its holes.
    Pour {
        kx: usize,
        ky: usize,
        islands: usize,
        net: usize,
    },
    /// `traces` parallel traces over `len` cells in a row (or a column).
    Bus {
        len: usize,
        vertical: bool,
        traces: usize,
    },
}

#[derive(Clone, Copy, Debug)]
struct Block {
    cx: usize,
    cy: usize,
    kind: Kind,
    /// Dropped blocks make nothing.
    dropped: bool,
}

impl Block {
    fn count(&self) -> usize {
        if self.dropped {
            return 0;
        }
        match self.kind {
            Kind::Single => 1,
            Kind::Pour { islands, .. } => 1 + islands,
            Kind::Bus { traces, .. } => traces,
        }
    }

    /// Makes one polygon fewer; false if it has none left.
    fn shrink(&mut self) -> bool {
        if self.dropped {
            return false;
        }
        match &mut self.kind {
            Kind::Pour { islands, .. } if *islands > 0 => *islands -= 1,
            Kind::Bus { traces, .. } if *traces > 1 => *traces -= 1,
            _ => self.dropped = true,
        }
        true
    }
}

/// Site spans for pour holes along one axis of the pour block `[lo, hi]`.
fn site_spans(lo: i64, hi: i64, cmin: i64) -> Vec<(i64, i64)> {
    let e = cmin / 4 + 3;
    let pitch = (cmin / 3).max(5);
    let (a, b) = (lo + e, hi - e);
    if b < a {
        return Vec::new();
    }
    let m = ((b - a + 1) / pitch) as usize;
    (0..m)
        .map(|i| {
            let s = a + i as i64 * pitch;
            let t = if i + 1 == m { b } else { s + pitch - 1 };
            (s, t)
        })
        .collect()
}

/// Which cells hold what: pours first, then buses and singles in row-major order.
fn plan(grid: &Grid, seed: u64) -> (Vec<Block>, Rng) {
    let (gx, gy) = (grid.gx, grid.gy);
    let mut prng = Rng::new(mix(seed, 0));
    let mut occ = vec![false; gx * gy];
    let mut blocks: Vec<Block> = Vec::new();
    let free = |occ: &[bool], cx: usize, cy: usize, kx: usize, ky: usize| {
        (cy..cy + ky).all(|y| (cx..cx + kx).all(|x| !occ[y * gx + x]))
    };
    let take = |occ: &mut [bool], cx: usize, cy: usize, kx: usize, ky: usize| {
        for y in cy..cy + ky {
            for x in cx..cx + kx {
                occ[y * gx + x] = true;
            }
        }
    };
    let big = grid.cmin >= 8;

    // A few large pours.
    if big && gx >= 2 && gy >= 2 {
        let g = gx.min(gy);
        let pours = (g / 12 + 1).min(8);
        let (lo, hi) = ((g / 10).max(2) as i64, (g / 5).max(2) as i64);
        for p in 0..pours {
            let kx = (prng.range(lo, hi) as usize).min(gx);
            let ky = (prng.range(lo, hi) as usize).min(gy);
            for _ in 0..8 {
                let cx = prng.below((gx - kx + 1) as u64) as usize;
                let cy = prng.below((gy - ky + 1) as u64) as usize;
                if free(&occ, cx, cy, kx, ky) {
                    take(&mut occ, cx, cy, kx, ky);
                    let b = grid.block(cx, cy, kx, ky);
                    let sites = site_spans(b.x0, b.x1, grid.cmin).len()
                        * site_spans(b.y0, b.y1, grid.cmin).len();
                    let islands = (kx * ky - 1).min(sites);
                    let net = p % 2;
                    blocks.push(Block {
                        cx,
                        cy,
                        kind: Kind::Pour {
                            kx,
                            ky,
                            islands,
                            net,
                        },
                        dropped: false,
                    });
                    break;
                }
            }
        }
    }

    // Buses and single components in the remaining cells.
    for cy in 0..gy {
        for cx in 0..gx {
            if occ[cy * gx + cx] {
                continue;
            }
            if big && prng.chance(4) {
                let len = prng.range(2, 4) as usize;
                let vertical = prng.chance(50);
                let (kx, ky) = if vertical { (1, len) } else { (len, 1) };
                if cx + kx <= gx && cy + ky <= gy && free(&occ, cx, cy, kx, ky) {
                    take(&mut occ, cx, cy, kx, ky);
                    blocks.push(Block {
                        cx,
                        cy,
                        kind: Kind::Bus {
                            len,
                            vertical,
                            traces: len,
                        },
                        dropped: false,
                    });
                    continue;
                }
            }
            occ[cy * gx + cx] = true;
            blocks.push(Block {
                cx,
                cy,
                kind: Kind::Single,
                dropped: false,
            });
        }
    }

    (blocks, prng)
}

fn generate(d: u32, n: usize, seed: u64) -> Vec<Feature> {
    let u = 1i64 << d;
    let maxg = ((u / 2).max(1) as usize).min(MAX_COMPONENTS);
    let mut gx = ceil_sqrt(n).min(maxg);
    let mut gy = n.div_ceil(gx).min(maxg);
    // Pours on small cells may have fewer hole sites than they need for one island per cell:
    // then grow the grid until the plan has room for n polygons (or the grid is full).
    let (grid, mut blocks, mut prng) = loop {
        let grid = Grid::new(u, gx, gy);
        let (blocks, prng) = plan(&grid, seed);
        let total: usize = blocks.iter().map(Block::count).sum();
        if total >= n || (gx == maxg && gy == maxg) {
            break (grid, blocks, prng);
        }
        gx = (gx + 1).min(maxg);
        gy = (gy + 1).min(maxg);
    };

    // Exactly n polygons if there are at least n: drop singles spread evenly, then shrink
    // pours and buses from the end.
    let total: usize = blocks.iter().map(Block::count).sum();
    let mut excess = total.saturating_sub(n);
    let singles = blocks
        .iter()
        .filter(|b| matches!(b.kind, Kind::Single))
        .count();
    let mut to_drop = excess.min(singles);
    excess -= to_drop;
    let mut left = singles as u64;
    for b in blocks.iter_mut() {
        if matches!(b.kind, Kind::Single) {
            if prng.below(left) < to_drop as u64 {
                b.dropped = true;
                to_drop -= 1;
            }
            left -= 1;
        }
    }
    for b in blocks.iter_mut().rev() {
        while excess > 0 && b.shrink() {
            excess -= 1;
        }
    }

    let mut out = Out::default();
    for (i, b) in blocks.iter().enumerate() {
        if b.dropped {
            continue;
        }
        let mut rng = Rng::new(mix(seed, i as u64 + 1));
        match b.kind {
            Kind::Single => single(&mut rng, grid.block(b.cx, b.cy, 1, 1), &mut out),
            Kind::Pour {
                kx,
                ky,
                islands,
                net,
            } => pour(
                &mut rng,
                grid.block(b.cx, b.cy, kx, ky),
                grid.cmin,
                islands,
                net,
                &mut out,
            ),
            Kind::Bus {
                len,
                vertical,
                traces,
            } => {
                let (kx, ky) = if vertical { (1, len) } else { (len, 1) };
                let bx = grid.block(b.cx, b.cy, kx, ky);
                match bus(&mut rng, bx, vertical, traces) {
                    Some(rings) => {
                        for r in rings {
                            out.add(Comp::Trace, r);
                        }
                    }
                    None => {
                        for k in 0..traces {
                            let (x, y) = if vertical { (0, k) } else { (k, 0) };
                            single(&mut rng, grid.block(b.cx + x, b.cy + y, 1, 1), &mut out);
                        }
                    }
                }
            }
        }
    }
    out.finish()
}

// ---------------------------------------------------------------------------------------------
// Output.

#[derive(Clone, Copy)]
enum Comp {
    Pad,
    Via,
    Trace,
}

#[derive(Default)]
struct Out {
    features: Vec<Feature>,
    counts: [usize; 3],
    pours: [Vec<Polygon>; 2],
}

impl Out {
    fn add(&mut self, c: Comp, ring: Vec<Point>) {
        let (stem, material, i) = match c {
            Comp::Pad => ("pad", COPPER, 0),
            Comp::Via => ("via", VIA, 1),
            Comp::Trace => ("trace", COPPER, 2),
        };
        self.counts[i] += 1;
        self.features.push(Feature {
            name: format!("{stem}{}", self.counts[i]),
            material,
            polygons: vec![Polygon::new(ring, Vec::new())],
        });
    }

    fn finish(mut self) -> Vec<Feature> {
        for (net, polygons) in self.pours.into_iter().enumerate() {
            if !polygons.is_empty() {
                self.features.push(Feature {
                    name: format!("pour{}", net + 1),
                    material: POUR[net],
                    polygons,
                });
            }
        }
        self.features
    }
}

// ---------------------------------------------------------------------------------------------
// Shapes.

/// A sub-interval of `[lo, hi]` (length >= 1): often all of it, often flush with one end.
fn span(rng: &mut Rng, lo: i64, hi: i64) -> (i64, i64) {
    let len = hi - lo;
    let size = if rng.chance(30) {
        len
    } else {
        len - rng.range(0, len / 2)
    };
    let a = lo + offset(rng, len - size);
    (a, a + size)
}

/// An offset in `0..=room`, flush with either end half of the time.
fn offset(rng: &mut Rng, room: i64) -> i64 {
    match rng.below(4) {
        0 => 0,
        1 => room,
        _ => rng.range(0, room),
    }
}

/// The rectangle `[x0,x1] × [y0,y1]` with corners cut at 45° by `k = [bl, br, tr, tl]`
/// (0 = square corner). Needs `k[i] + k[j] < side` for the two corners of every side.
fn chamfered(x0: i64, y0: i64, x1: i64, y1: i64, k: [i64; 4]) -> Vec<Point> {
    let mut r = Vec::with_capacity(8);
    let [bl, br, tr, tl] = k;
    if bl > 0 {
        r.extend([[x0, y0 + bl], [x0 + bl, y0]]);
    } else {
        r.push([x0, y0]);
    }
    if br > 0 {
        r.extend([[x1 - br, y0], [x1, y0 + br]]);
    } else {
        r.push([x1, y0]);
    }
    if tr > 0 {
        r.extend([[x1, y1 - tr], [x1 - tr, y1]]);
    } else {
        r.push([x1, y1]);
    }
    if tl > 0 {
        r.extend([[x0 + tl, y1], [x0, y1 - tl]]);
    } else {
        r.push([x0, y1]);
    }
    r
}

/// A pad: a rectangle in the box, some with chamfered corners.
fn pad_ring(rng: &mut Rng, b: Bx) -> Vec<Point> {
    let (x0, x1) = span(rng, b.x0, b.x1);
    let (y0, y1) = span(rng, b.y0, b.y1);
    let m = (x1 - x0).min(y1 - y0);
    let mut k = [0; 4];
    if m >= 3 && rng.chance(40) {
        let kmax = (m - 1) / 2;
        for c in &mut k {
            if rng.chance(60) {
                *c = rng.range(1, kmax);
            }
        }
    }
    chamfered(x0, y0, x1, y1, k)
}

/// A via: an octagon in a square in the box (a diamond, a unit square or a unit right
/// triangle when the box is tiny).
fn via_ring(rng: &mut Rng, b: Bx) -> Vec<Point> {
    let m = b.w().min(b.h());
    let s = rng.range((m / 3).max(1), m);
    let x0 = b.x0 + offset(rng, b.w() - s);
    let y0 = b.y0 + offset(rng, b.h() - s);
    if s >= 3 {
        let k = ((s * 29 + 50) / 100).clamp(1, (s - 1) / 2);
        chamfered(x0, y0, x0 + s, y0 + s, [k; 4])
    } else if s == 2 {
        vec![
            [x0 + 1, y0],
            [x0 + 2, y0 + 1],
            [x0 + 1, y0 + 2],
            [x0, y0 + 1],
        ]
    } else {
        let sq = [[x0, y0], [x0 + 1, y0], [x0 + 1, y0 + 1], [x0, y0 + 1]];
        match rng.below(5) {
            4 => sq.to_vec(),
            c => {
                let c = c as usize;
                (0..4).filter(|&i| i != c).map(|i| sq[i]).collect()
            }
        }
    }
}

/// One component in one cell.
fn single(rng: &mut Rng, b: Bx, out: &mut Out) {
    match rng.below(100) {
        0..=39 => out.add(Comp::Pad, pad_ring(rng, b)),
        40..=64 => out.add(Comp::Via, via_ring(rng, b)),
        _ => match trace_ring(rng, b) {
            Some(r) => out.add(Comp::Trace, r),
            None => out.add(Comp::Pad, pad_ring(rng, b)),
        },
    }
}

/// A pour over the block box `b`: an outer rectangle (inset by 0..2, corners maybe chamfered)
/// with holes in disjoint sites, `islands` of them holding a pad or via.
fn pour(rng: &mut Rng, b: Bx, cmin: i64, islands: usize, net: usize, out: &mut Out) {
    // The sites start e = cmin/4 + 3 inside b; the outer ring is inset by at most 2 and its
    // chamfers are at most cmin/2 - 1 < 2(e - 2), so no site touches the outer ring.
    let mut ins = || if rng.chance(50) { 0 } else { rng.range(1, 2) };
    let (x0, y0, x1, y1) = (b.x0 + ins(), b.y0 + ins(), b.x1 - ins(), b.y1 - ins());
    let kmax = (cmin / 2 - 1).max(1);
    let mut k = [0; 4];
    for c in &mut k {
        if rng.chance(50) {
            *c = rng.range(1, kmax);
        }
    }
    let outer = chamfered(x0, y0, x1, y1, k);
    let xs = site_spans(b.x0, b.x1, cmin);
    let ys = site_spans(b.y0, b.y1, cmin);
    let mut sites_left = (xs.len() * ys.len()) as u64;
    let mut want = islands as u64;
    let mut holes = Vec::new();
    for &(sy0, sy1) in &ys {
        for &(sx0, sx1) in &xs {
            let s = Bx {
                x0: sx0,
                y0: sy0,
                x1: sx1,
                y1: sy1,
            };
            let island = rng.below(sites_left) < want;
            sites_left -= 1;
            if island {
                want -= 1;
                // A clearance hole (rectangle or octagon, at least 3 wide) around a pad or via.
                let hw = s.w() - rng.range(0, (s.w() - 3) / 3);
                let hh = s.h() - rng.range(0, (s.h() - 3) / 3);
                let hx = s.x0 + offset(rng, s.w() - hw);
                let hy = s.y0 + offset(rng, s.h() - hh);
                let m = hw.min(hh);
                let kc = if m >= 5 && rng.chance(60) {
                    rng.range(1, (m - 1) / 2)
                } else {
                    0
                };
                holes.push(chamfered(hx, hy, hx + hw, hy + hh, [kc; 4]));
                // Inset so that even the island's bounding box avoids the chamfers.
                let dd = kc / 2 + 1;
                let ib = Bx {
                    x0: hx + dd,
                    y0: hy + dd,
                    x1: hx + hw - dd,
                    y1: hy + hh - dd,
                };
                if rng.chance(60) {
                    out.add(Comp::Via, via_ring(rng, ib));
                } else {
                    out.add(Comp::Pad, pad_ring(rng, ib));
                }
            } else if rng.chance(45) {
                holes.push(if rng.chance(50) {
                    pad_ring(rng, s)
                } else {
                    via_ring(rng, s)
                });
            }
        }
    }
    out.pours[net].push(Polygon::new(outer, holes));
}

// ---------------------------------------------------------------------------------------------
// Traces.

/// A run of a trace's centre line: a unit step and how many steps.
type Run = ([i64; 2], i64);

const E: [i64; 2] = [1, 0];
const N: [i64; 2] = [0, 1];
const NE: [i64; 2] = [1, 1];
const SE: [i64; 2] = [1, -1];

fn is_diag(d: [i64; 2]) -> bool {
    d[0] != 0 && d[1] != 0
}

/// A local frame in a box: optionally transposed, then mirrored.
struct Frame {
    b: Bx,
    transpose: bool,
    fx: bool,
    fy: bool,
}

impl Frame {
    fn random(rng: &mut Rng, b: Bx, transpose: bool) -> Frame {
        Frame {
            b,
            transpose,
            fx: rng.chance(50),
            fy: rng.chance(50),
        }
    }

    /// Width and height of the local frame.
    fn dims(&self) -> (i64, i64) {
        if self.transpose {
            (self.b.h(), self.b.w())
        } else {
            (self.b.w(), self.b.h())
        }
    }

    /// Maps a ring inside `[0,w] × [0,h]` to the box; `None` if it does not fit.
    fn map(&self, ring: Vec<Point>) -> Option<Vec<Point>> {
        let (w, h) = self.dims();
        ring.into_iter()
            .map(|[x, y]| {
                if !(0..=w).contains(&x) || !(0..=h).contains(&y) {
                    return None;
                }
                let x = if self.fx { w - x } else { x };
                let y = if self.fy { h - y } else { y };
                let (x, y) = if self.transpose { (y, x) } else { (x, y) };
                Some([self.b.x0 + x, self.b.y0 + y])
            })
            .collect()
    }
}

/// The outline of a thick octilinear path: centre line from `s` along `runs` (direction, length),
/// the band reaching `a.0` to the left and `a.1` to the right of axis-parallel runs, and shifted
/// lines by `b.0` / `b.1` in the constant of diagonal runs (a vertical or horizontal shift).
/// The first and last runs must be axis-parallel (the caps are perpendicular to them). `None`
/// if a corner is not an integer point or the outline is not a simple ring.
fn outline(s: Point, runs: &[Run], a: (i64, i64), b: (i64, i64)) -> Option<Vec<Point>> {
    let n = runs.len();
    if n == 0 || is_diag(runs[0].0) || is_diag(runs[n - 1].0) || a.0 + a.1 < 1 {
        return None;
    }
    type Line = ([i64; 2], i64);
    let mut left: Vec<Line> = Vec::with_capacity(n);
    let mut right: Vec<Line> = Vec::with_capacity(n);
    let mut p = s;
    for &(d, len) in runs {
        let nrm = [-d[1], d[0]];
        let c = nrm[0] * p[0] + nrm[1] * p[1];
        let (ol, or) = if is_diag(d) { b } else { a };
        left.push((nrm, c + ol));
        right.push((nrm, c - or));
        p = [p[0] + d[0] * len, p[1] + d[1] * len];
    }
    let meet = |(n1, c1): Line, (n2, c2): Line| -> Option<Point> {
        let det = n1[0] * n2[1] - n1[1] * n2[0];
        if det == 0 {
            return None;
        }
        let xn = c1 * n2[1] - c2 * n1[1];
        let yn = n1[0] * c2 - n2[0] * c1;
        (xn % det == 0 && yn % det == 0).then(|| [xn / det, yn / det])
    };
    let n0 = [-runs[0].0[1], runs[0].0[0]];
    let nl = [-runs[n - 1].0[1], runs[n - 1].0[0]];
    let mut ring = Vec::with_capacity(2 * n + 2);
    ring.push([s[0] - n0[0] * a.1, s[1] - n0[1] * a.1]);
    for i in 0..n - 1 {
        ring.push(meet(right[i], right[i + 1])?);
    }
    ring.push([p[0] - nl[0] * a.1, p[1] - nl[1] * a.1]);
    ring.push([p[0] + nl[0] * a.0, p[1] + nl[1] * a.0]);
    for i in (0..n - 1).rev() {
        ring.push(meet(left[i], left[i + 1])?);
    }
    ring.push([s[0] + n0[0] * a.0, s[1] + n0[1] * a.0]);
    simple_ring(&ring).then_some(ring)
}

/// An x-monotone centre line from `(sx, y)` to `x = ex` alternating E runs (at least `lmin`
/// long) with NE/SE runs, staying within `lo..=hi` in y; it ends with an E run.
fn xmono_runs(
    rng: &mut Rng,
    sx: i64,
    ex: i64,
    y: i64,
    (lo, hi): (i64, i64),
    lmin: i64,
    max_runs: usize,
) -> Option<(Point, Vec<Run>)> {
    if ex - sx < lmin || y < lo || y > hi {
        return None;
    }
    let w = ex - sx;
    let (mut x, mut y0) = (sx, y);
    let mut runs = Vec::new();
    loop {
        let rem = ex - x;
        let mut l = rng.range(lmin, (w / 3).max(lmin)).min(rem);
        if rem - l < lmin + 1 || runs.len() + 3 > max_runs {
            l = rem;
        }
        runs.push((E, l));
        x += l;
        if x >= ex {
            break;
        }
        let (up, down) = (hi - y0, y0 - lo);
        let dir = match (up > 0, down > 0) {
            (true, true) => {
                if rng.chance(50) {
                    NE
                } else {
                    SE
                }
            }
            (true, false) => NE,
            (false, true) => SE,
            (false, false) => {
                // Nowhere to go: stretch the last run to the end.
                runs.last_mut().expect("just pushed").1 += ex - x;
                break;
            }
        };
        let room = if dir == NE { up } else { down }.min(ex - x - lmin);
        let dlen = rng.range(1, room.min((w / 4).max(1)));
        runs.push((dir, dlen));
        x += dlen;
        y0 += dir[1] * dlen;
    }
    Some(([sx, y], runs))
}

/// A trace in one cell, or `None` if the cell is too small or the outline fails its check.
fn trace_ring(rng: &mut Rng, b: Bx) -> Option<Vec<Point>> {
    let transpose = rng.chance(50);
    let f = Frame::random(rng, b, transpose);
    let (w, h) = f.dims();
    if w < 8 || h < 4 {
        return None;
    }
    let t = rng.range(1, (h.min(w) / 5).max(1));
    let a = (t / 2, t - t / 2);
    // Diagonal runs as wide as the straight ones (shift by a) or about √2 times wider.
    let wide = rng.chance(50);
    let bo = |x: i64| if wide { (x * 141 + 50) / 100 } else { x };
    let bb = (bo(a.0), bo(a.1));
    let m = a.0.max(a.1).max(bb.0).max(bb.1);
    let (start, runs) = if h >= 8 && rng.chance(40) {
        // A staircase of E, NE and N runs with 45° and 90° bends.
        let lmin = 2 * m + 1;
        let (xmax, ymax) = (w - m, h - m);
        if xmax - m < lmin || ymax - m < lmin {
            return None;
        }
        let s = [
            m + rng.range(0, (xmax - m) / 4),
            m + rng.range(0, (ymax - m) / 4),
        ];
        let mut p = s;
        let mut dir = if rng.chance(50) { E } else { N };
        let mut runs = Vec::new();
        for _ in 0..rng.range(1, 6) {
            let room = match dir {
                E => xmax - p[0],
                N => ymax - p[1],
                _ => (xmax - p[0]).min(ymax - p[1]),
            };
            if room < lmin {
                break;
            }
            let len = rng.range(lmin, room.min((w.max(h) / 3).max(lmin)));
            runs.push((dir, len));
            p = [p[0] + dir[0] * len, p[1] + dir[1] * len];
            dir = match dir {
                E if rng.chance(70) => NE,
                E => N,
                N if rng.chance(70) => NE,
                N => E,
                _ if rng.chance(50) => E,
                _ => N,
            };
        }
        if runs.last().is_some_and(|r| is_diag(r.0)) {
            runs.pop();
        }
        (s, runs)
    } else {
        // An x-monotone trace of E, NE and SE runs.
        let (lo, hi) = (a.1.max(bb.1), h - a.0.max(bb.0));
        if hi < lo {
            return None;
        }
        let lmin = 2 * (bb.0 - a.0).max(bb.1 - a.1).max(0) + 1;
        let sx = if rng.chance(30) {
            0
        } else {
            rng.range(0, w / 6)
        };
        let ex = if rng.chance(30) {
            w
        } else {
            w - rng.range(0, w / 6)
        };
        let y = rng.range(lo, hi);
        xmono_runs(rng, sx, ex, y, (lo, hi), lmin, 7)?
    };
    f.map(outline(start, &runs, a, bb)?)
}

/// `m` parallel x-monotone traces across a block (transposed for a vertical block), one unit or
/// more apart; `None` if they do not fit.
fn bus(rng: &mut Rng, b: Bx, vertical: bool, m: usize) -> Option<Vec<Vec<Point>>> {
    let f = Frame::random(rng, b, vertical);
    let (w, h) = f.dims();
    let mi = m as i64;
    let mut t = rng.range(1, (h / (3 * mi)).max(1));
    let mut g = if rng.chance(50) { 1 } else { rng.range(1, t) };
    if h - (mi - 1) * (t + g) - t < 0 {
        t = 1;
        g = 1;
    }
    let p = t + g;
    let j = h - (mi - 1) * p - t;
    if j < 0 || w < 4 {
        return None;
    }
    // Diagonal runs shifted vertically by as much as straight ones: at each x every trace is
    // the vertical interval [f(x) + i·p - a.1, f(x) + i·p + a.0], so they are disjoint.
    let a = (t / 2, t - t / 2);
    let y = a.1 + rng.range(0, j);
    let (s, runs) = xmono_runs(rng, 0, w, y, (a.1, a.1 + j), 1, 11)?;
    let last = runs.len() - 1;
    let mut rings = Vec::with_capacity(m);
    for i in 0..mi {
        let mut r = runs.clone();
        let cut = |rng: &mut Rng, len: i64| rng.range(0, ((len - 1) / 2).min(w / 8));
        let ds = cut(rng, r[0].1);
        r[0].1 -= ds;
        let de = cut(rng, r[last].1);
        r[last].1 -= de;
        let ring = outline([s[0] + ds, s[1] + i * p], &r, a, a)?;
        rings.push(f.map(ring)?);
    }
    Some(rings)
}

// ---------------------------------------------------------------------------------------------
// Exact predicates for the trace check.

fn cross(o: Point, a: Point, b: Point) -> i128 {
    (a[0] - o[0]) as i128 * (b[1] - o[1]) as i128 - (a[1] - o[1]) as i128 * (b[0] - o[0]) as i128
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    cross(a, b, p) == 0
        && p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

/// True if the closed segments `a`–`b` and `c`–`d` have a common point.
fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (d1, d2) = (cross(a, b, c).signum(), cross(a, b, d).signum());
    let (d3, d4) = (cross(c, d, a).signum(), cross(c, d, b).signum());
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    on_segment(a, b, c) || on_segment(a, b, d) || on_segment(c, d, a) || on_segment(c, d, b)
}

/// True if the open ring is simple: octilinear non-zero edges, no two consecutive edges
/// collinear, no two other edges meeting.
fn simple_ring(r: &[Point]) -> bool {
    let n = r.len();
    if n < 3 {
        return false;
    }
    let at = |i: usize| r[i % n];
    for i in 0..n {
        let (a, b) = (at(i), at(i + 1));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        if (dx == 0 && dy == 0) || !(dx == 0 || dy == 0 || dx.abs() == dy.abs()) {
            return false;
        }
        if cross(a, b, at(i + 2)) == 0 {
            return false;
        }
    }
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            if segments_meet(at(i), at(i + 1), at(j), at(j + 1)) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_splitmix() {
        // Reference values of splitmix64 from seed 0.
        let mut r = Rng::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn ceil_sqrt_exact() {
        for n in 1..2000 {
            let r = ceil_sqrt(n);
            assert!(r * r >= n && (r - 1) * (r - 1) < n, "{n}");
        }
    }

    #[test]
    fn simple_ring_check() {
        assert!(simple_ring(&[[0, 0], [2, 0], [0, 2]]));
        // Overlapping edges.
        assert!(!simple_ring(&[[0, 0], [2, 0], [2, 2], [4, 2], [4, 0]]));
        // Bow tie.
        assert!(!simple_ring(&[[0, 0], [2, 2], [2, 0], [0, 2]]));
        // Collinear vertex.
        assert!(!simple_ring(&[[0, 0], [1, 0], [2, 0], [2, 2]]));
    }
}
