//! Tracing the boundary of clean pieces into rings: every piece contributes its sides not
//! shared with a covering neighbour and its diagonal, each directed with the copper on its
//! left; at a clean lattice point exactly one such edge leaves, so the edges chain into simple
//! rings. Outer rings turn counter-clockwise, holes clockwise, and each ring belongs to the
//! connected component of the piece on its left.

use super::octilinear::{
    skip_bytes, word, Cells, Component, Groups, E, FULL, FULL8, N, NONE, S, W,
};
use crate::slices::filled;

impl Cells {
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
        // Per lattice point, the direction of the boundary edge leaving it (an index into
        // DIRS), or NO_EDGE, or, once traced, TRACED. (The piece on an edge's left follows
        // from its start and direction: nothing more per point.)
        const NO_EDGE: u8 = u8::MAX;
        const TRACED: u8 = u8::MAX - 1;
        let mut next = filled(npts, NO_EDGE);
        // Connected components, over runs of cells joined across their E and W sides (one
        // union per run and run below it, not per cell): they tell which holes a ring has.
        let mut comp = Groups::new(0);
        let mut run_of = vec![0u32; self.mask.len()];
        let mut last_union = (NONE, NONE);
        // The rows below and above each row (empty beyond the lattice), and each cell's left
        // and right neighbours, read from slices: no bounds test per neighbour.
        let blank = vec![0u8; self.w];
        let row = |j: i64| {
            if (0..h).contains(&j) {
                &self.mask[j as usize * self.w..][..self.w]
            } else {
                &blank[..]
            }
        };
        for j in 0..h {
            let (below, here, above) = (row(j - 1), row(j), row(j + 1));
            let mut iu = 0;
            while iu < here.len() {
                let m = here[iu];
                let c = j as usize * self.w + iu;
                if m == 0 {
                    iu = skip_bytes(here, iu, 0);
                    continue;
                }
                // A stretch of whole cells with whole cells on all four sides (inside a pour, or
                // the outline's lattice): no edge, and the run of the cell before it, joined
                // once to the run below (the whole cells below are one run too).
                if m == FULL && iu > 0 && here[iu - 1] == FULL {
                    let n = whole_stretch([below, here, above], iu);
                    if n > 0 {
                        let run = run_of[c - 1];
                        run_of[c..c + n].fill(run);
                        join_runs(&mut comp, &mut last_union, (run, run_of[c - self.w]));
                        iu += n;
                        continue;
                    }
                }
                let i = iu as i64;
                let left = if iu > 0 { here[iu - 1] } else { 0 };
                let right = here.get(iu + 1).copied().unwrap_or(0);
                let (under, over) = (below[iu], above[iu]);
                let run = if m & W != 0 && left & E != 0 {
                    run_of[c - 1]
                } else {
                    comp.add()
                };
                run_of[c] = run;
                if m & S != 0 && under & N != 0 {
                    join_runs(&mut comp, &mut last_union, (run, run_of[c - self.w]));
                }
                // Each edge of the piece's boundary, with the piece on its left.
                let mut edge = |a: (i64, i64), b: (i64, i64)| {
                    let p = a.1 as usize * pw + a.0 as usize;
                    if next[p] != NO_EDGE {
                        return Err(format!(
                            "two boundary edges leave lattice point ({}, {})",
                            a.0, a.1
                        ));
                    }
                    next[p] = dir_of(b.0 - a.0, b.1 - a.1);
                    Ok(())
                };
                if m & S != 0 && under & N == 0 {
                    edge((i, j), (i + 1, j))?;
                }
                if m & E != 0 && right & W == 0 {
                    edge((i + 1, j), (i + 1, j + 1))?;
                }
                if m & N != 0 && over & S == 0 {
                    edge((i + 1, j + 1), (i, j + 1))?;
                }
                if m & W != 0 && left & E == 0 {
                    edge((i, j + 1), (i, j))?;
                }
                match m {
                    3 => edge((i + 1, j + 1), (i, j))?,
                    6 => edge((i, j + 1), (i + 1, j))?,
                    12 => edge((i, j), (i + 1, j + 1))?,
                    9 => edge((i + 1, j), (i, j + 1))?,
                    _ => {}
                }
                iu += 1;
            }
        }
        let mut out: Vec<Component> = Vec::new();
        let mut slot: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
        let mut holes: Vec<(u32, Vec<[i64; 2]>)> = Vec::new();
        let mut from = 0;
        loop {
            let s = skip_bytes(&next, from, NO_EDGE);
            let Some(&first) = next.get(s) else {
                break;
            };
            from = s + 1;
            if first == TRACED {
                continue;
            }
            let mut pts: Vec<([i64; 2], u8)> = Vec::new();
            let mut p = s;
            loop {
                let d = next[p];
                if d == TRACED {
                    break;
                }
                next[p] = TRACED;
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
            // The piece on the left of the first edge: the cell whose side or diagonal it is.
            let (sx, sy) = ((s % pw) as i64, (s / pw) as i64);
            let cell = self
                .cell(
                    sx - (2..=5).contains(&first) as i64,
                    sy - (first >= 4) as i64,
                )
                .ok_or_else(|| format!("a boundary edge outside the lattice at ({sx}, {sy})"))?;
            let group = groups.find(self.root[cell]);
            let c = comp.find(run_of[cell]);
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

/// Joins a run of cells to the run below it, unless that pair was the last joined (a run meets
/// the run below along its whole length: one union, not one per cell).
fn join_runs(comp: &mut Groups, last: &mut (u32, u32), pair: (u32, u32)) {
    if *last != pair {
        comp.union(pair.0, pair.1);
        *last = pair;
    }
}

/// How many cells from `from` on in the middle row are whole, with whole cells below, above
/// and to the right: eight at a time where all are.
fn whole_stretch([below, here, above]: [&[u8]; 3], from: usize) -> usize {
    let mut k = from;
    while word(here, k) == Some(FULL8)
        && word(here, k + 1) == Some(FULL8)
        && word(below, k) == Some(FULL8)
        && word(above, k) == Some(FULL8)
    {
        k += 8;
    }
    while here.get(k) == Some(&FULL)
        && below.get(k) == Some(&FULL)
        && above.get(k) == Some(&FULL)
        && here.get(k + 1) == Some(&FULL)
    {
        k += 1;
    }
    k - from
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn whole_stretch_counts_cell_by_cell(
            rows in proptest::collection::vec(
                proptest::collection::vec(proptest::sample::select(vec![FULL; 30].into_iter().chain([0, 3]).collect::<Vec<_>>()), 30),
                3,
            ),
            n in 0usize..31,
            from in 0usize..31,
        ) {
            let (below, here, above) = (&rows[0][..], &rows[1][..n], &rows[2][..]);
            let inside = |k: usize| {
                here[k] == FULL && below[k] == FULL && above[k] == FULL && here.get(k + 1) == Some(&FULL)
            };
            let want = (from..here.len()).take_while(|&k| inside(k)).count();
            proptest::prop_assert_eq!(whole_stretch([below, here, above], from), want);
        }
    }
}
