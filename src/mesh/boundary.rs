//! Which unit cells the input boundary runs along or across, and on which side the interior is.
//!
//! Every unit step of every edge is recorded on the cells beside it: an axis-parallel step on
//! the two cells sharing that unit side, a diagonal step on the one cell it cuts. The records are
//! sorted by cell key, so the mesh pass can merge-join them with the Morton-ordered leaves.

use rayon::prelude::*;

use crate::key::{Dilated, Key, MAX_LEVEL};
use crate::layout::geom::{ring_edges, steps, Layout, Point};
use crate::pages::AnyBits;
use crate::slices::{bucket_bits, gather_buckets, reset, split_slices};

/// Sides of a cell, in counter-clockwise order from the bottom.
pub(crate) const S: usize = 0;
pub(crate) const E: usize = 1;
pub(crate) const N: usize = 2;
pub(crate) const W: usize = 3;

/// What the boundary does at one unit cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct CellInfo {
    /// The unit cell (a key at level D).
    pub key: Key,
    /// Per side (S, E, N, W): 0 if no boundary runs along it, else `(feature + 1) << 1 | inside`,
    /// where `inside` is 1 if this cell lies on the feature's interior side.
    pub sides: [u32; 4],
    /// 0 if no edge cuts the cell, else `(feature + 1) << 2 | slash << 1 | upper_inside`:
    /// `slash` for the SW–NE diagonal (else NW–SE), `upper_inside` if the triangle above the
    /// diagonal (NW half for a slash, NE half otherwise) is inside the feature.
    pub diag: u32,
}

// SAFETY: a key is a `u64` (its invariant is the library's, not the type's validity), the rest
// `u32`s.
#[allow(unsafe_code)]
unsafe impl AnyBits for CellInfo {}

impl CellInfo {
    /// The feature (0-based) and whether the upper triangle is inside, for a cut cell.
    pub fn cut(&self) -> Option<(bool, u32, bool)> {
        (self.diag != 0).then(|| (self.diag & 2 != 0, (self.diag >> 2) - 1, self.diag & 1 != 0))
    }
}

/// One record: cell, field (0..4 a side, 4 the diagonal), value.
type Rec = (Key, u8, u32);

/// The boundary cells of a layout, sorted by key, one entry per cell.
pub(crate) fn boundary_cells(layout: &Layout) -> Vec<CellInfo> {
    let mut cells = Vec::new();
    boundary_cells_into(layout, &mut cells);
    cells
}

/// How many records the edge from `a` to `b` makes (see [`boundary_cells_into`]).
fn edge_records(a: Point, b: Point, u: i64) -> usize {
    let (st, n) = steps(a, b);
    let per_step = if st[1] == 0 {
        (a[1] < u) as i64 + (a[1] > 0) as i64
    } else if st[0] == 0 {
        (a[0] < u) as i64 + (a[0] > 0) as i64
    } else {
        1
    };
    (n * per_step) as usize
}

/// Hands `emit` the records of one ring (feature `fi`, interior on its left if `left_inside`)
/// in a square of side `u`, with `cell` the key of the unit cell at a point.
#[inline]
fn ring_records(
    fi: u32,
    left_inside: bool,
    r: &[Point],
    u: i64,
    cell: impl Fn(Dilated, Dilated) -> Key,
    mut emit: impl FnMut(Rec),
) {
    let tag = (fi + 1) << 1;
    for (a, b) in ring_edges(r) {
        let (st, n) = steps(a, b);
        // The step's start p, spread (no dilation per cell), moved along with it; the cell it
        // crosses has its lower-left corner at the smaller of p and q = p + st on each axis.
        let (mut dx, mut dy) = (Dilated::new(a[0] as u32), Dilated::new(a[1] as u32));
        for t in 0..n {
            let (px, py) = (a[0] + t * st[0], a[1] + t * st[1]);
            let cx = if st[0] < 0 { dx.dec() } else { dx };
            let cy = if st[1] < 0 { dy.dec() } else { dy };
            if st[1] == 0 {
                // Horizontal: left of an eastward step is the cell above.
                let above_inside = left_inside == (st[0] > 0);
                if py < u {
                    emit((cell(cx, dy), S as u8, tag | above_inside as u32));
                }
                if py > 0 {
                    emit((cell(cx, dy.dec()), N as u8, tag | !above_inside as u32));
                }
            } else if st[0] == 0 {
                // Vertical: left of a northward step is the cell to the west.
                let west_inside = left_inside == (st[1] > 0);
                if px < u {
                    emit((cell(dx, cy), W as u8, tag | !west_inside as u32));
                }
                if px > 0 {
                    emit((cell(dx.dec(), cy), E as u8, tag | west_inside as u32));
                }
            } else {
                // Diagonal: the triangle above it is on the left of an eastward step.
                let slash = st[0] == st[1];
                let upper_inside = left_inside == (st[0] > 0);
                let v = ((fi + 1) << 2) | (slash as u32) << 1 | upper_inside as u32;
                emit((cell(cx, cy), 4, v));
            }
            (dx, dy) = (dx.step(st[0]), dy.step(st[1]));
        }
    }
}

/// A record as one integer whose order is the records' (cell, field, value): the cell's key
/// tagged with the field in the high half, the value in the low (sorting integers is faster
/// than sorting tuples).
#[inline]
fn packed(r: Rec) -> u128 {
    (r.0.tagged(r.1) as u128) << 64 | r.2 as u128
}

/// The record of [`packed`], whose cell is at level `d`.
#[inline]
fn unpacked(p: u128, d: u32) -> Rec {
    let (key, field) = Key::untagged((p >> 64) as u64, d);
    (key, field, p as u32)
}

/// What a packed record's bucket is sorted by: its cell's place in Morton order without the
/// bucket's top bits (the `below` others), then the field.
#[inline]
fn within_bucket(p: u128, d: u32, below: u32) -> u32 {
    let (k, field, _) = unpacked(p, d);
    ((k.index_in_level() & ((1 << below) - 1)) << 3 | field as u64) as u32
}

/// [`boundary_cells`] into `cells` (cleared first, its allocation reused). The records are
/// made afresh and freed before the mesh pass goes on, so that they do not add to its peak.
///
/// The records are sorted by a radix step fused into their generation: groups of rings count
/// their records per bucket of the cells' top Morton bits, then write each record straight
/// into its group's slice of its bucket, in the rings' order; each bucket (a few thousand
/// records) is then sorted on its own, in cache, by a stable sort. Two records of one cell and
/// field (which only an invalid layout has: the features' boundaries are disjoint) thus keep
/// the rings' order, so the result does not depend on how the rings were grouped, that is on
/// the threads.
pub(crate) fn boundary_cells_into(layout: &Layout, cells: &mut Vec<CellInfo>) {
    let d = layout.size_log2();
    let u = layout.size() as i64;
    let shift = MAX_LEVEL - d;
    let cell = |x: Dilated, y: Dilated| Key::from_dilated(x, y, shift, d);
    // Rings with their feature and whether their left side is the interior.
    let rings: Vec<(u32, bool, &[Point])> = layout.rings().collect();
    let lens: Vec<usize> = rings
        .par_iter()
        .map(|&(_, _, r)| ring_edges(r).map(|(a, b)| edge_records(a, b, u)).sum())
        .collect();
    let total: usize = lens.iter().sum();
    // Groups of consecutive rings with about equal numbers of records.
    let groups = 4 * rayon::current_num_threads();
    let mut starts = vec![0];
    let mut acc = 0;
    for (i, &l) in lens.iter().enumerate() {
        acc += l;
        if acc * groups >= total * starts.len() && i + 1 < lens.len() {
            starts.push(i + 1);
        }
    }
    starts.push(rings.len());
    let group_rings: Vec<&[(u32, bool, &[Point])]> =
        starts.windows(2).map(|w| &rings[w[0]..w[1]]).collect();
    // Some thousands of records a bucket (sixteen times what `bucket_bits` aims at): a radix
    // pass's 2^11 counters cost little beside them (callgrind: 1e6 board 938.9 -> 936.7 M,
    // AIOC 334.7 -> 333.9 M).
    let bits = (2 * d).min(bucket_bits(total / 16));
    // A record's bucket: the top `bits` of its cell's place in Morton order.
    let below = 2 * d - bits;
    let bucket = |p: &u128| (unpacked(*p, d).0.index_in_level() >> below) as usize;
    let mut recs: Vec<u128> = Vec::new();
    let bucket_lens = gather_buckets(
        &mut recs,
        &group_rings,
        0,
        1 << bits,
        bucket,
        |&(fi, left_inside, r), emit| {
            ring_records(fi, left_inside, r, u, cell, |rec| emit.push(packed(rec)));
        },
    );
    let mut buckets = split_slices(&mut recs, &bucket_lens);
    // Merged into one cell each, bucket by bucket (a cell's records share its bucket): each
    // bucket counts its cells (by runs, while it is in cache from its sort), then writes
    // them into its slice of `cells`.
    let same_cell = |x: &u128, y: &u128| Key::same_untagged((x >> 64) as u64, (y >> 64) as u64);
    let lens: Vec<usize> = buckets
        .par_iter_mut()
        .map_init(SortScratch::default, |scratch, b| {
            sort_bucket(b, scratch, below + 3, |p| within_bucket(p, d, below));
            b.chunk_by(same_cell).count()
        })
        .collect();
    reset(cells, lens.iter().sum(), CellInfo::default());
    buckets
        .par_iter()
        .zip(split_slices(cells, &lens))
        .for_each(|(bucket, out)| {
            for (c, run) in out.iter_mut().zip(bucket.chunk_by(same_cell)) {
                c.key = unpacked(run[0], d).0;
                for (_, field, v) in run.iter().map(|&p| unpacked(p, d)) {
                    match field {
                        4 => c.diag = v,
                        f => c.sides[f as usize] = v,
                    }
                }
            }
        });
}

/// Reused buffers of [`sort_bucket`]: the sort keys, their copy for the radix passes, and the
/// records in their new order.
#[derive(Default)]
struct SortScratch {
    keys: Vec<u64>,
    tmp: Vec<u64>,
    recs: Vec<u128>,
}

/// Sorts one bucket's packed records (see [`packed`]) by cell and field: a stable LSD radix
/// sort by `rest` (`width` bits: the cell within the bucket and the field). Each record's
/// `rest` is taken apart from its packed key once, beside its index, and the radix passes move
/// those 8-byte keys; the records follow in one gather. Wide keys (very fine grids) and small
/// buckets take a comparison sort in the records' integer order (total: by value where cell
/// and field tie).
fn sort_bucket(b: &mut [u128], scratch: &mut SortScratch, width: u32, rest: impl Fn(u128) -> u32) {
    // Up to three passes of 11 bits, as far as `rest`, a `u32`, reaches.
    const DIGIT: u32 = 11;
    if width > 32 || b.len() < 64 {
        b.sort_unstable();
        return;
    }
    let passes = width.div_ceil(DIGIT);
    let w = width.div_ceil(passes);
    let SortScratch { keys, tmp, recs } = scratch;
    // A key's low half is the record's index in the bucket.
    debug_assert!(b.len() <= u32::MAX as usize);
    keys.clear();
    keys.extend(
        b.iter()
            .enumerate()
            .map(|(i, &p)| (rest(p) as u64) << 32 | i as u64),
    );
    tmp.clear();
    tmp.resize(b.len(), 0);
    let mut count = vec![0usize; 1 << w];
    let (mut src, mut dst): (&mut [u64], &mut [u64]) = (keys, tmp);
    for pass in 0..passes {
        let digit = |k: u64| (k >> (32 + pass * w) & ((1 << w) - 1)) as usize;
        count.fill(0);
        for &k in src.iter() {
            count[digit(k)] += 1;
        }
        let mut at = 0;
        for c in count.iter_mut() {
            (*c, at) = (at, at + *c);
        }
        for &k in src.iter() {
            let c = &mut count[digit(k)];
            dst[*c] = k;
            *c += 1;
        }
        std::mem::swap(&mut src, &mut dst);
    }
    recs.clear();
    recs.extend(src.iter().map(|&k| b[k as u32 as usize]));
    b.copy_from_slice(recs);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::geom::{Feature, Polygon};

    #[test]
    fn bucket_sort_is_stable_by_cell_and_field() {
        // Random records of unit cells at level d, with repeated (cell, field) pairs whose
        // values differ: the radix sort (one pass, two or three) orders them as a stable sort
        // by cell and field does; a small bucket takes the records' integer order.
        let mut next = crate::testing::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for (d, len) in [
            (4, 100),
            (7, 300),
            (9, 2000),
            (13, 5000),
            (16, 3000),
            (9, 40),
        ] {
            let below = 2 * d - (2 * d).min(10);
            // One bucket: the top bits fixed, the others random.
            let top = next() % (1 << (2 * d - below));
            let recs: Vec<u128> = (0..len)
                .map(|_| {
                    let place = (top << below) | (next() % (1 << below));
                    let key = Key::from_index_in_level(place, d);
                    packed((key, (next() % 5) as u8, (next() % 3) as u32))
                })
                .collect();
            let mut want = recs.clone();
            if len < 64 {
                want.sort_unstable();
            } else {
                want.sort_by_key(|p| p >> 64);
            }
            let mut got = recs;
            sort_bucket(&mut got, &mut SortScratch::default(), below + 3, |p| {
                within_bucket(p, d, below)
            });
            assert_eq!(got, want, "d = {d}");
        }
    }

    #[test]
    fn unit_triangle_cells() {
        // Unit right triangle (0,0),(1,0),(0,1) in U = 2, clockwise input.
        let f = Feature {
            name: "t".into(),
            material: 3,
            polygons: vec![Polygon::new(vec![[0, 0], [0, 1], [1, 0]], vec![])],
        };
        let l = Layout::new(1, vec![f]).unwrap();
        let cells = boundary_cells(&l);
        let c0 = cells[0];
        assert_eq!(c0.key, Key::from_xy(0, 0, 1));
        // Inside on the S and W sides of cell (0,0); the cut is NW–SE with the lower half inside.
        assert_eq!(c0.sides[S], (1 << 1) | 1);
        assert_eq!(c0.sides[W], (1 << 1) | 1);
        assert_eq!(c0.cut(), Some((false, 0, false)));
        // The cell above (0,1) sees... nothing: only the vertex (0,1) touches it.
        assert!(cells
            .iter()
            .all(|c| c.key != Key::from_xy(0, 1 << (MAX_LEVEL - 1), 1)));
    }
}
