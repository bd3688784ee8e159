//! Which unit cells the input boundary runs along or across, and on which side the interior is.
//!
//! Every unit step of every edge is recorded on the cells beside it: an axis-parallel step on
//! the two cells sharing that unit side, a diagonal step on the one cell it cuts. The records are
//! sorted by cell key, so the mesh pass can merge-join them with the Morton-ordered leaves.

use rayon::prelude::*;

use crate::key::{Key, MAX_LEVEL};
use crate::layout::geom::{ring_edges, steps, Layout, Point};
use crate::slices::{reset, split_slices};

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
    cell: impl Fn(i64, i64) -> Key,
    mut emit: impl FnMut(Rec),
) {
    let tag = (fi + 1) << 1;
    for (a, b) in ring_edges(r) {
        let (st, n) = steps(a, b);
        for t in 0..n {
            let (px, py) = (a[0] + t * st[0], a[1] + t * st[1]);
            let (qx, qy) = (px + st[0], py + st[1]);
            let (cx, cy) = (px.min(qx), py.min(qy));
            if st[1] == 0 {
                // Horizontal: left of an eastward step is the cell above.
                let above_inside = left_inside == (st[0] > 0);
                if py < u {
                    emit((cell(cx, py), S as u8, tag | above_inside as u32));
                }
                if py > 0 {
                    emit((cell(cx, py - 1), N as u8, tag | !above_inside as u32));
                }
            } else if st[0] == 0 {
                // Vertical: left of a northward step is the cell to the west.
                let west_inside = left_inside == (st[1] > 0);
                if px < u {
                    emit((cell(px, cy), W as u8, tag | !west_inside as u32));
                }
                if px > 0 {
                    emit((cell(px - 1, cy), E as u8, tag | west_inside as u32));
                }
            } else {
                // Diagonal: the triangle above it is on the left of an eastward step.
                let slash = st[0] == st[1];
                let upper_inside = left_inside == (st[0] > 0);
                let v = ((fi + 1) << 2) | (slash as u32) << 1 | upper_inside as u32;
                emit((cell(cx, cy), 4, v));
            }
        }
    }
}

/// A record's sort key, (cell, field) in one integer: the level bits of unit-cell keys are all
/// D, so the field takes their place.
#[inline]
fn sort_key(r: &Rec) -> u64 {
    (r.0.raw() & !31) | r.1 as u64
}

/// [`boundary_cells`] into `cells` (cleared first, its allocation reused). The records are
/// made afresh and freed before the mesh pass goes on, so that they do not add to its peak.
///
/// The records are sorted by a radix step fused into their generation: groups of rings count
/// their records per bucket of the cells' top Morton bits, then write each record straight
/// into its group's slice of its bucket; each bucket (a few thousand records) is then sorted on
/// its own, in cache. The sort is total (the value breaks ties, which only an invalid layout
/// could have: the features' boundaries are disjoint), so the result does not depend on how
/// the rings were grouped, that is on the threads.
pub(crate) fn boundary_cells_into(layout: &Layout, cells: &mut Vec<CellInfo>) {
    let d = layout.size_log2();
    let u = layout.size() as i64;
    let shift = MAX_LEVEL - d;
    let cell = |x: i64, y: i64| Key::from_xy((x as u32) << shift, (y as u32) << shift, d);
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
    let bits = (2 * d).min(10);
    let nb = 1usize << bits;
    let bucket = |k: Key| (k.raw() >> 1 >> (62 - bits)) as usize;
    let each = |g: &[(u32, bool, &[Point])], emit: &mut dyn FnMut(Rec)| {
        for &(fi, left_inside, r) in g {
            ring_records(fi, left_inside, r, u, cell, &mut *emit);
        }
    };
    let counts: Vec<Vec<usize>> = group_rings
        .par_iter()
        .map(|g| {
            let mut c = vec![0; nb];
            each(g, &mut |r| c[bucket(r.0)] += 1);
            c
        })
        .collect();
    // Bucket by bucket, each group's slice.
    let mut recs: Vec<Rec> = Vec::new();
    reset(&mut recs, total, (Key::ROOT, 0, 0));
    let slice_lens: Vec<usize> = (0..nb)
        .flat_map(|b| counts.iter().map(move |c| c[b]))
        .collect();
    let mut outs: Vec<Vec<&mut [Rec]>> = counts.iter().map(|_| Vec::with_capacity(nb)).collect();
    for (i, s) in split_slices(&mut recs, &slice_lens).into_iter().enumerate() {
        outs[i % counts.len()].push(s);
    }
    group_rings.par_iter().zip(outs).for_each(|(g, mut out)| {
        let mut at = vec![0; nb];
        each(g, &mut |r| {
            let b = bucket(r.0);
            out[b][at[b]] = r;
            at[b] += 1;
        });
    });
    let bucket_lens: Vec<usize> = (0..nb).map(|b| counts.iter().map(|c| c[b]).sum()).collect();
    let mut buckets = split_slices(&mut recs, &bucket_lens);
    buckets
        .par_iter_mut()
        .for_each(|b| b.sort_unstable_by_key(|r| (sort_key(r), r.2)));
    // Merged into one cell each, bucket by bucket (a cell's records share its bucket): each
    // bucket counts its cells (cheaply, by runs), then writes them into its slice of `cells`.
    let lens: Vec<usize> = buckets
        .par_iter()
        .map(|b| b.chunk_by(|x, y| x.0 == y.0).count())
        .collect();
    reset(cells, lens.iter().sum(), CellInfo::default());
    buckets
        .par_iter()
        .zip(split_slices(cells, &lens))
        .for_each(|(bucket, out)| {
            for (c, run) in out.iter_mut().zip(bucket.chunk_by(|x, y| x.0 == y.0)) {
                c.key = run[0].0;
                for &(_, field, v) in run {
                    match field {
                        4 => c.diag = v,
                        f => c.sides[f as usize] = v,
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::geom::{Feature, Polygon};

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
