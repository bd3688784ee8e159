//! Shared proptest strategies for the integration tests.
//!
//! [`arb_layout`] builds random *valid* layouts (SPEC, "The quadtree of a set of polygons") on
//! small domains from integer parameters, so that shrinking works: every parameter shrinks
//! towards 0, and 0 means "the simplest choice" (a shape filling its whole cell box, so that
//! neighbours end up exactly one unit apart). [`arb_points`] gives distinct points, many of them
//! on split lines and on the border of Q.
#![allow(dead_code)]

use mortonmesh::{Feature, Layout, Point, Polygon};
use proptest::prelude::*;
use std::collections::HashSet;

/// What one grid cell holds, as small integers (see [`build_layout`]).
#[derive(Clone, Debug)]
pub struct CellSpec {
    /// The shape (taken modulo the number of kinds).
    pub kind: u8,
    /// Shape parameters; 0 is the simplest choice for each.
    pub p: [u16; 6],
    /// Material, 1..=3.
    pub material: u32,
}

/// The number of shape kinds in [`CellSpec::kind`].
pub const KINDS: u8 = 10;

fn param() -> impl Strategy<Value = u16> {
    prop_oneof![3 => Just(0u16), 2 => 0u16..4, 5 => any::<u16>()]
}

/// One cell's spec.
pub fn arb_cell() -> impl Strategy<Value = CellSpec> {
    (0..KINDS, prop::array::uniform6(param()), 1u32..=3).prop_map(|(kind, p, material)| CellSpec {
        kind,
        p,
        material,
    })
}

/// Random valid layouts on Q = [0, 2^D]², D in `0..=max_size_log2`, with at most
/// `max_components` polygons.
///
/// Q is cut into a grid of cells whose boxes are one unit apart (the last row and column reach
/// the border of Q); each cell holds one shape: rectangles, chamfered rectangles, right
/// triangles (unit ones on small cells), octagons, diamonds, staircases (some with 45° steps),
/// polygons with one or two holes (islands inside some holes), pairs of triangles split by a
/// diagonal gap (one feature, two polygons), and x- or y-monotone thick traces with 45° runs.
/// One case in twelve is a single polygon equal to Q; empty layouts come from an empty cell list.
pub fn arb_layout(max_size_log2: u32, max_components: usize) -> impl Strategy<Value = Layout> {
    let general = (
        0..=max_size_log2,
        0usize..=2,
        prop::collection::vec(arb_cell(), 0..=max_components),
    )
        .prop_map(move |(d, extra, cells)| build_layout(d, extra, &cells, max_components));
    let whole = (0..=max_size_log2).prop_map(move |d| {
        let cell = CellSpec {
            kind: 0,
            p: [0; 6],
            material: 1,
        };
        build_layout(d, 0, &[cell], max_components.max(1))
    });
    prop_oneof![11 => general, 1 => whole]
}

/// The layout described by `cells` on Q = [0, 2^d]²: `extra` more grid columns than needed,
/// at most `max_polygons` polygons (later ones are left out).
pub fn build_layout(d: u32, extra: usize, cells: &[CellSpec], max_polygons: usize) -> Layout {
    let u = 1i64 << d;
    let k = cells.len();
    let mut shapes: Vec<Shape> = Vec::new();
    if k > 0 {
        let maxg = (u / 2).max(1) as usize;
        let gx = (ceil_sqrt(k) + extra).min(maxg);
        let gy = k.div_ceil(gx).min(maxg);
        let bound = |g: usize, i: usize| (i as i64 * u) / g as i64;
        let span = |g: usize, i: usize| {
            let hi = if i + 1 == g { u } else { bound(g, i + 1) - 1 };
            (bound(g, i), hi)
        };
        for (j, c) in cells.iter().enumerate().take(gx * gy) {
            let (x0, x1) = span(gx, j % gx);
            let (y0, y1) = span(gy, j / gx);
            cell_shapes(c, Bx { x0, y0, x1, y1 }, &mut shapes);
        }
    }
    let mut features = Vec::new();
    let mut count = 0;
    for s in shapes {
        let take = s.polygons.len().min(max_polygons - count.min(max_polygons));
        if take == 0 {
            break;
        }
        count += take;
        let i = features.len();
        features.push(Feature {
            name: format!("{}{}", s.name, i),
            material: s.material,
            polygons: s.polygons.into_iter().take(take).collect(),
        });
    }
    Layout::new(d, features).expect("arb_layout makes valid layouts")
}

fn ceil_sqrt(n: usize) -> usize {
    let mut r = 1;
    while r * r < n {
        r += 1;
    }
    r
}

/// A closed box with `x1 > x0`, `y1 > y0`.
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

struct Shape {
    name: &'static str,
    material: u32,
    polygons: Vec<Polygon>,
}

/// A sub-interval `[a, a + size]` of `[0, len]` (`len >= 1`): `psize` 0 is all of it.
fn sub(len: i64, psize: u16, poff: u16) -> (i64, i64) {
    let size = len - (psize as i64 % len);
    let off = poff as i64 % (len - size + 1);
    (off, off + size)
}

/// A square of side `len - psize % len`, `len = min(w, h)`, placed in the box: `(x0, y0, s)`.
fn square_in(b: Bx, psize: u16, poff: u16) -> (i64, i64, i64) {
    let m = b.w().min(b.h());
    let s = m - (psize as i64 % m);
    let ox = poff as i64 % (b.w() - s + 1);
    let oy = (poff as i64 / 7) % (b.h() - s + 1);
    (b.x0 + ox, b.y0 + oy, s)
}

/// The rectangle with corners cut at 45°, `k = [bl, br, tr, tl]`, each `k < side / 2`.
fn chamfered(x0: i64, y0: i64, x1: i64, y1: i64, k: [i64; 4]) -> Vec<Point> {
    let [bl, br, tr, tl] = k;
    let mut r = Vec::new();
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

fn rect_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (ax, bx) = sub(b.w(), p[0], p[1]);
    let (ay, by) = sub(b.h(), p[2], p[3]);
    chamfered(b.x0 + ax, b.y0 + ay, b.x0 + bx, b.y0 + by, [0; 4])
}

fn chamfered_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (ax, bx) = sub(b.w(), p[0], p[1]);
    let (ay, by) = sub(b.h(), p[2], p[3]);
    let kmax = ((bx - ax).min(by - ay) - 1) / 2;
    let mut k = [0; 4];
    if kmax > 0 {
        for (i, c) in k.iter_mut().enumerate() {
            // Corner i gets chamfer 1 + ((p4 >> 4i) & 15) % kmax when its bit of p5 is clear.
            if p[5] >> i & 1 == 0 {
                *c = 1 + ((p[4] >> (4 * i)) & 15) as i64 % kmax;
            }
        }
    }
    chamfered(b.x0 + ax, b.y0 + ay, b.x0 + bx, b.y0 + by, k)
}

/// A right isosceles triangle with legs `s` along the axes at the corner `c % 4` of the square
/// `[x0, x0+s] × [y0, y0+s]`.
fn triangle(x0: i64, y0: i64, s: i64, c: u16) -> Vec<Point> {
    let sq = [[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]];
    let skip = (c as usize + 2) % 4; // the corner opposite the right angle
    (0..4).filter(|&i| i != skip).map(|i| sq[i]).collect()
}

fn triangle_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (x0, y0, s) = square_in(b, p[0], p[1]);
    triangle(x0, y0, s, p[2])
}

fn octagon_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (x0, y0, s) = square_in(b, p[0], p[1]);
    if s >= 3 {
        let k = 1 + p[2] as i64 % ((s - 1) / 2);
        chamfered(x0, y0, x0 + s, y0 + s, [k; 4])
    } else if s == 2 {
        diamond(x0, y0, 1)
    } else {
        chamfered(x0, y0, x0 + 1, y0 + 1, [0; 4])
    }
}

fn diamond(x0: i64, y0: i64, r: i64) -> Vec<Point> {
    vec![
        [x0 + r, y0],
        [x0 + 2 * r, y0 + r],
        [x0 + r, y0 + 2 * r],
        [x0, y0 + r],
    ]
}

fn diamond_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (x0, y0, s) = square_in(b, p[0], p[1]);
    if s >= 2 {
        diamond(x0, y0, s / 2)
    } else {
        triangle(x0, y0, 1, p[2])
    }
}

/// Splits `total >= n >= 1` into `n` positive parts, driven by `seed`.
fn parts(total: i64, n: i64, seed: u16) -> Vec<i64> {
    let mut v = vec![1; n as usize];
    let mut rest = total - n;
    let mut s = seed as u32;
    for (i, x) in v.iter_mut().enumerate() {
        if i as i64 == n - 1 {
            *x += rest;
        } else {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            let take = (s >> 8) as i64 % (rest + 1);
            *x += take;
            rest -= take;
        }
    }
    v
}

/// A staircase: from the lower-left corner along the bottom, then up and left in `n` steps
/// (some convex step corners cut at 45°), then down the left side; mirrored by `p[5]`.
fn staircase_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let (ax, bx) = sub(b.w(), p[0], p[1]);
    let (ay, by) = sub(b.h(), p[2], 0);
    let (sw, sh) = (bx - ax, by - ay);
    let n = (1 + p[3] as i64 % 4).min(sw).min(sh);
    let ds = parts(sw, n, p[4]);
    let es = parts(sh, n, p[4].rotate_left(5));
    let mut r: Vec<Point> = vec![[0, 0], [sw, 0]];
    let (mut x, mut y) = (sw, 0);
    for i in 0..n as usize {
        let (e, dd) = (es[i], ds[i]);
        let cut = p[5] >> (i + 2) & 1 == 1 && e >= 2 && dd >= 2;
        y += e;
        if cut {
            r.push([x, y - 1]);
            r.push([x - 1, y]);
        } else {
            r.push([x, y]);
        }
        x -= dd;
        r.push([x, y]);
    }
    // The last vertex is (0, sh); the closing edge goes down to (0, 0).
    let (fx, fy) = (p[5] & 1 == 1, p[5] & 2 == 2);
    r.into_iter()
        .map(|[x, y]| {
            let x = if fx { sw - x } else { x };
            let y = if fy { sh - y } else { y };
            [b.x0 + ax + x, b.y0 + ay + y]
        })
        .collect()
}

/// An x-monotone band (or y-monotone when `p[5]` is odd): a centre line of flat and 45° runs,
/// thickened vertically by `t`.
fn band_in(b: Bx, p: &[u16]) -> Vec<Point> {
    let transpose = p[5] & 1 == 1;
    let (w, h) = if transpose {
        (b.h(), b.w())
    } else {
        (b.w(), b.h())
    };
    let t = 1 + p[0] as i64 % h.max(1);
    let j = h - t; // the centre line's lower edge stays in 0..=j
    let mut y = p[1] as i64 % (j + 1);
    // Breakpoints (x, y) of the lower edge.
    let mut pts: Vec<Point> = vec![[0, y]];
    let mut x = 0;
    let mut s = p[2] as u32 | (p[3] as u32) << 16;
    let mut prev: Option<i64> = None;
    while x < w {
        let mut len = (1 + (s & 7) as i64).min(w - x);
        let mut slope = match (s >> 3) & 3 {
            1 => 1,
            2 => -1,
            _ => 0,
        };
        s = s.rotate_right(5) ^ 0x9E37_79B9;
        if slope == 1 {
            len = len.min(j - y);
        } else if slope == -1 {
            len = len.min(y);
        }
        if len == 0 {
            // No room to climb or fall: go flat.
            slope = 0;
            len = (1 + (s & 3) as i64).min(w - x);
        }
        x += len;
        y += slope * len;
        if prev == Some(slope) {
            *pts.last_mut().unwrap() = [x, y];
        } else {
            pts.push([x, y]);
        }
        prev = Some(slope);
    }
    // Lower chain, then the upper chain backwards.
    let mut ring: Vec<Point> = pts.clone();
    ring.extend(pts.iter().rev().map(|&[x, y]| [x, y + t]));
    ring.into_iter()
        .map(|[x, y]| {
            let (x, y) = if transpose { (y, x) } else { (x, y) };
            [b.x0 + x, b.y0 + y]
        })
        .collect()
}

/// A ring shape (0 rectangle, 1 octagon, 2 triangle, 3 diamond) filling a hole box, and the
/// box an island may use inside it (only for rectangles and octagons).
fn hole_in(b: Bx, kind: u16, k: u16) -> (Vec<Point>, Option<Bx>) {
    let m = b.w().min(b.h());
    match kind % 4 {
        0 => (
            chamfered(b.x0, b.y0, b.x1, b.y1, [0; 4]),
            (m >= 3).then(|| Bx {
                x0: b.x0 + 1,
                y0: b.y0 + 1,
                x1: b.x1 - 1,
                y1: b.y1 - 1,
            }),
        ),
        1 if m >= 3 => {
            let kc = 1 + k as i64 % ((m - 1) / 2);
            let dd = kc / 2 + 1;
            let ib = (m - 2 * dd >= 1).then(|| Bx {
                x0: b.x0 + dd,
                y0: b.y0 + dd,
                x1: b.x1 - dd,
                y1: b.y1 - dd,
            });
            (chamfered(b.x0, b.y0, b.x1, b.y1, [kc; 4]), ib)
        }
        2 => (triangle(b.x0, b.y0, m, k), None),
        _ if m >= 2 => (diamond(b.x0, b.y0, m / 2), None),
        _ => (chamfered(b.x0, b.y0, b.x1, b.y1, [0; 4]), None),
    }
}

/// A polygon with one or two holes, islands in some of them; a plain rectangle if too small.
fn holed_in(b: Bx, p: &[u16], material: u32, out: &mut Vec<Shape>) {
    let (ax, bx) = sub(b.w(), p[0], p[1]);
    let (ay, by) = sub(b.h(), p[0] >> 8, p[1] >> 8);
    let (x0, y0, x1, y1) = (b.x0 + ax, b.y0 + ay, b.x0 + bx, b.y0 + by);
    let m = (x1 - x0).min(y1 - y0);
    if m < 3 {
        out.push(one("rect", material, chamfered(x0, y0, x1, y1, [0; 4])));
        return;
    }
    // Outer chamfer kc (< m/2); holes start e = kc/2 + 1 inside, clear of the cut corners.
    let mut kc = p[2] as i64 % ((m - 1) / 2 + 1);
    if m - 2 * (kc / 2 + 1) < 1 {
        kc = 0;
    }
    let e = kc / 2 + 1;
    let inner = Bx {
        x0: x0 + e,
        y0: y0 + e,
        x1: x1 - e,
        y1: y1 - e,
    };
    let two = p[3] & 1 == 1;
    let horizontal = inner.w() >= inner.h();
    let len = if horizontal { inner.w() } else { inner.h() };
    let mut boxes = vec![inner];
    if two && len >= 3 {
        // Two holes side by side, one unit apart.
        let cut = 1 + (p[3] >> 1) as i64 % (len - 2);
        let (mut b1, mut b2) = (inner, inner);
        if horizontal {
            b1.x1 = inner.x0 + cut;
            b2.x0 = b1.x1 + 1;
        } else {
            b1.y1 = inner.y0 + cut;
            b2.y0 = b1.y1 + 1;
        }
        boxes = vec![b1, b2];
    }
    let mut holes = Vec::new();
    let mut islands = Vec::new();
    for (i, hb) in boxes.into_iter().enumerate() {
        let q = p[4] >> (8 * i);
        let (ring, ib) = hole_in(hb, q & 3, q >> 2);
        holes.push(ring);
        if let Some(ib) = ib {
            if (q >> 4) & 1 == 0 {
                let ip = [q >> 5, 0, q >> 6, 0, 0, 0];
                let ring = match (q >> 7) & 1 {
                    0 => rect_in(ib, &ip),
                    _ => octagon_in(ib, &ip),
                };
                islands.push(one("island", material % 3 + 1, ring));
            }
        }
    }
    out.push(Shape {
        name: "holed",
        material,
        polygons: vec![Polygon::new(chamfered(x0, y0, x1, y1, [kc; 4]), holes)],
    });
    out.extend(islands);
}

/// Two right triangles splitting a square along a diagonal, a 1/√2 gap between them (one
/// feature, two polygons); a unit triangle if the square has side 1.
fn split_in(b: Bx, p: &[u16]) -> Vec<Polygon> {
    let (x0, y0, s) = square_in(b, p[0], p[1]);
    let flip = p[2] & 1 == 1;
    let f = |v: Vec<Point>| {
        Polygon::new(
            v.into_iter()
                .map(|[x, y]| if flip { [2 * x0 + s - x, y] } else { [x, y] })
                .collect(),
            vec![],
        )
    };
    let far = f(vec![[x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]]);
    if s < 2 {
        return vec![far];
    }
    let near = f(vec![[x0, y0], [x0 + s - 1, y0], [x0, y0 + s - 1]]);
    vec![near, far]
}

fn one(name: &'static str, material: u32, ring: Vec<Point>) -> Shape {
    Shape {
        name,
        material,
        polygons: vec![Polygon::new(ring, vec![])],
    }
}

fn cell_shapes(c: &CellSpec, b: Bx, out: &mut Vec<Shape>) {
    let p = &c.p;
    let m = c.material;
    match c.kind % KINDS {
        0 => out.push(one("rect", m, rect_in(b, p))),
        1 => out.push(one("chamfered", m, chamfered_in(b, p))),
        2 => out.push(one("triangle", m, triangle_in(b, p))),
        3 => out.push(one("octagon", m, octagon_in(b, p))),
        4 => out.push(one("diamond", m, diamond_in(b, p))),
        5 => out.push(one("staircase", m, staircase_in(b, p))),
        6 | 7 => holed_in(b, p, m, out),
        8 => out.push(Shape {
            name: "split",
            material: m,
            polygons: split_in(b, p),
        }),
        _ => out.push(one("band", m, band_in(b, p))),
    }
}

/// One coordinate in `[0, U]`: `kind` 0 the border, 1 a split line (a multiple of U/2^k),
/// 2 an integer, 3 a multiple of U/2^20.
fn coord(d: u32, kind: u8, a: u32, k: u32) -> f64 {
    let u = (1u64 << d) as f64;
    match kind % 4 {
        0 => {
            if a & 1 == 0 {
                0.0
            } else {
                u
            }
        }
        1 => {
            let k = k % (d + 4);
            let m = a as u64 % ((1u64 << k) + 1);
            m as f64 * u / (1u64 << k) as f64
        }
        2 => (a as u64 % ((1u64 << d) + 1)) as f64,
        _ => (a as u64 % ((1u64 << 20) + 1)) as f64 * u / (1u64 << 20) as f64,
    }
}

/// A size_log2 D in `0..=10` and up to `max_n` distinct points of [0, U]², many of them on
/// split lines (multiples of U/2^k, k up to D + 3) and on the border of Q. All coordinates are
/// multiples of U/2^20, so any two points are separable by a quadtree of depth 21.
pub fn arb_points(max_n: usize) -> impl Strategy<Value = (u32, Vec<[f64; 2]>)> {
    let c = || (0u8..4, any::<u32>(), 0u32..16);
    (0u32..=10, prop::collection::vec((c(), c()), 0..=max_n)).prop_map(|(d, specs)| {
        let mut seen = HashSet::new();
        let mut pts = Vec::new();
        for ((kx, ax, lx), (ky, ay, ly)) in specs {
            let p = [coord(d, kx, ax, lx), coord(d, ky, ay, ly)];
            if seen.insert((p[0].to_bits(), p[1].to_bits())) {
                pts.push(p);
            }
        }
        (d, pts)
    })
}

/// Runs `f` on a fresh rayon pool of `threads` threads (for thread-count independence tests).
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// `lo + v` taken into `lo..=hi` (just `lo` if the range is empty).
fn pick(v: u16, lo: i64, hi: i64) -> i64 {
    if hi <= lo {
        lo
    } else {
        lo + v as i64 % (hi - lo + 1)
    }
}

/// A mesh domain on Q = [0, 2^d]² from small parameters: `kind` picks a rectangle (any aspect
/// ratio, anywhere), a rectangle with chamfered corners, an L shape, a rectangle with a
/// rectangular or diamond cut-out, two separate rectangles, an octagon, or Q itself.
pub fn domain_polygons(d: u32, kind: u8, p: [u16; 6]) -> Vec<Polygon> {
    let u = 1i64 << d;
    let c = pick;
    let x0 = c(p[0], 0, u - 2);
    let y0 = c(p[1], 0, u - 2);
    // Small parameters give large domains (most features fit), large ones anything.
    let x1 = u - c(p[2], 0, u - x0 - 2);
    let y1 = u - c(p[3], 0, u - y0 - 2);
    domain_in(d, kind, p, [x0, y0, x1, y1])
}

/// [`domain_polygons`] within the box `[x0, y0, x1, y1]` (at least 2 × 2).
pub fn domain_in(d: u32, kind: u8, p: [u16; 6], [x0, y0, x1, y1]: [i64; 4]) -> Vec<Polygon> {
    let u = 1i64 << d;
    let c = pick;
    let (w, h) = (x1 - x0, y1 - y0);
    match kind % 8 {
        0 => vec![Polygon::rect(x0, y0, x1, y1)],
        1 => {
            let k = c(p[4], 1, (w.min(h) / 2).max(1));
            let k = if 2 * k >= w.min(h) { 0 } else { k };
            if k == 0 {
                return vec![Polygon::rect(x0, y0, x1, y1)];
            }
            let m = p[5] % 16; // which corners are cut
            let mut r = Vec::new();
            let cut = |i: u16| m & (1 << i) != 0;
            if cut(0) {
                r.extend([[x0, y0 + k], [x0 + k, y0]])
            } else {
                r.push([x0, y0])
            }
            if cut(1) {
                r.extend([[x1 - k, y0], [x1, y0 + k]])
            } else {
                r.push([x1, y0])
            }
            if cut(2) {
                r.extend([[x1, y1 - k], [x1 - k, y1]])
            } else {
                r.push([x1, y1])
            }
            if cut(3) {
                r.extend([[x0 + k, y1], [x0, y1 - k]])
            } else {
                r.push([x0, y1])
            }
            vec![Polygon::new(r, vec![])]
        }
        2 => {
            let mx = c(p[4], x0 + 1, x1 - 1);
            let my = c(p[5], y0 + 1, y1 - 1);
            vec![Polygon::new(
                vec![[x0, y0], [x1, y0], [x1, my], [mx, my], [mx, y1], [x0, y1]],
                vec![],
            )]
        }
        3 if w >= 4 && h >= 4 => {
            let hx0 = c(p[4], x0 + 1, x1 - 3);
            let hy0 = c(p[5], y0 + 1, y1 - 3);
            let hx1 = c(p[4] / 7, hx0 + 1, x1 - 1);
            let hy1 = c(p[5] / 7, hy0 + 1, y1 - 1);
            vec![Polygon::new(
                vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
                vec![vec![[hx0, hy0], [hx0, hy1], [hx1, hy1], [hx1, hy0]]],
            )]
        }
        4 if w >= 6 && h >= 6 => {
            let r = c(p[4], 1, (w.min(h) - 2) / 2);
            let (cx, cy) = (x0 + w / 2, y0 + h / 2);
            vec![Polygon::new(
                vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
                vec![vec![[cx, cy - r], [cx + r, cy], [cx, cy + r], [cx - r, cy]]],
            )]
        }
        5 if w >= 3 => {
            let mx = c(p[4], x0 + 1, x1 - 2);
            let gap = c(p[5], 1, x1 - mx - 1);
            vec![
                Polygon::rect(x0, y0, mx, y1),
                Polygon::rect(mx + gap, c(p[5] / 3, y0, y1 - 1), x1, y1),
            ]
        }
        6 if w >= 3 && h >= 3 => {
            let k = c(p[4], 1, (w.min(h) - 1) / 2);
            vec![Polygon::new(
                vec![
                    [x0 + k, y0],
                    [x1 - k, y0],
                    [x1, y0 + k],
                    [x1, y1 - k],
                    [x1 - k, y1],
                    [x0 + k, y1],
                    [x0, y1 - k],
                    [x0, y0 + k],
                ],
                vec![],
            )]
        }
        7 => vec![Polygon::rect(0, 0, u, u)],
        _ => vec![Polygon::rect(x0, y0, x1, y1)],
    }
}

/// `layout` with the domain `domain`, keeping only the features that lie inside it.
pub fn with_domain(layout: &Layout, domain: Vec<Polygon>) -> Layout {
    let d = layout.size_log2();
    let inside = |f: &Feature| {
        Layout::new(d, vec![f.clone()])
            .and_then(|l| l.with_domain(domain.clone()))
            .map(|l| mortonmesh::validate_layout(&l).is_ok())
            .unwrap_or(false)
    };
    let features: Vec<Feature> = layout
        .features()
        .iter()
        .filter(|f| inside(f))
        .cloned()
        .collect();
    Layout::new(d, features)
        .and_then(|l| l.with_domain(domain))
        .expect("arb_domain_layout makes valid layouts")
}

/// Random valid layouts with a mesh domain (see [`domain_polygons`]): the features of an
/// [`arb_layout`] on a square of half the side, placed anywhere in Q (side 4 to
/// 2^`max_size_log2`), inside a domain around them (a margin of 0 to a few units, or more),
/// keeping the features that lie inside it.
pub fn arb_domain_layout(
    max_size_log2: u32,
    max_components: usize,
) -> impl Strategy<Value = Layout> {
    (
        arb_layout(max_size_log2 - 1, max_components),
        0u8..8,
        prop::array::uniform6(param()),
        prop::array::uniform4(param()),
    )
        .prop_filter("Q of side 4 at least", |(l, _, _, _)| l.size_log2() >= 1)
        .prop_map(|(l, kind, p, m)| {
            let d = l.size_log2() + 1;
            let h = 1i64 << l.size_log2();
            let c = |v: u16, hi: i64| v as i64 % (hi + 1);
            let (ox, oy) = (c(m[0], h), c(m[1], h));
            let moved: Vec<Feature> = l
                .features()
                .iter()
                .map(|f| Feature {
                    polygons: f
                        .polygons
                        .iter()
                        .map(|p| Polygon {
                            rings: p
                                .rings
                                .iter()
                                .map(|r| r.iter().map(|v| [v[0] + ox, v[1] + oy]).collect())
                                .collect(),
                        })
                        .collect(),
                    ..f.clone()
                })
                .collect();
            let margin = |v: u16| [0, 0, 1, 2, 5][v as usize % 5];
            let bx = [
                (ox - margin(m[2])).max(0),
                (oy - margin(m[3])).max(0),
                (ox + h + margin(m[2] / 5)).min(2 * h),
                (oy + h + margin(m[3] / 5)).min(2 * h),
            ];
            let l = Layout::new(d, moved).expect("moved inside Q");
            with_domain(&l, domain_in(d, kind, p, bx))
        })
}
