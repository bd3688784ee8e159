//! Region labels along Morton order: each leaf learns which feature's interior holds it.

use rayon::prelude::*;

use crate::key::{Dir, Key};
use crate::mesh::{prefetch, seed_labels, Ctx, Records, AHEAD, CHUNK};
use crate::slices::{filled_slots, set_written, slots};

/// A chunk's placeholders: per placeholder, the earlier leaf that pushes and the piece it pushes.
type Pushers = Vec<(u32, usize)>;

/// Bit of a label that stands for another: the rest is its index among its chunk's
/// placeholders, whose labels [`Ctx::labels`] gives per chunk.
const PLACEHOLDER: u32 = 1 << 31;

/// The label `lab` of a leaf of a chunk whose placeholders' labels are `resolved`.
#[inline]
pub(super) fn label_of(lab: u32, resolved: &[u32]) -> u32 {
    if lab & PLACEHOLDER != 0 {
        resolved[(lab & !PLACEHOLDER) as usize]
    } else {
        lab
    }
}

impl Ctx<'_> {
    /// Region labels (feature + 1, or 0) per leaf. A boundary cell is labelled from its record;
    /// any other leaf takes the label its pusher pushes: the earlier leaf whose east or north
    /// link reaches it. (For a cut cell the stored label is its E piece's; its triangles take
    /// theirs from the record.)
    ///
    /// In parallel over chunks of the Morton order: within a chunk labels are pushed along the
    /// links in order; a leaf whose pusher lies in an earlier chunk finds that pusher (the leaf
    /// west or south of its SW cell) and gets a placeholder naming it. The placeholders, a few
    /// per chunk, are then resolved chunk after chunk; the fill substitutes them as it reads
    /// the labels ([`label_of`]), instead of a pass over all of them here.
    ///
    /// The walk also does the count pass ([`Ctx::count_leaf`], as if there were no domain)
    /// into `vbase`. Returns the chunks' totals and, per chunk, its placeholders' labels.
    pub(super) fn labels(
        &self,
        lab: &mut Vec<u32>,
        vbase: &mut Vec<u32>,
    ) -> (Vec<[u32; 4]>, Vec<Vec<u32>>) {
        // Not pushed yet (no label, feature + 1 or placeholder, takes this value).
        const UNSET: u32 = u32::MAX;
        let n = self.leaves.len();
        let recs = self.copper();
        // Each chunk fills its labels and vertex bases as it starts, in cache.
        let (tables, totals): (Vec<Pushers>, Vec<[u32; 4]>) = slots(lab, n)
            .par_chunks_mut(CHUNK)
            .zip(slots(vbase, n).par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, (labs, vb))| {
                let first = ci * CHUNK;
                let (labs, vb) = (filled_slots(labs, UNSET), filled_slots(vb, 0));
                let mut table: Pushers = Vec::new();
                let mut cursor = recs.cursor(self.leaves[first]);
                let mut t = [0u32; 4];
                // The chunk's keys and links, sliced once (no bounds check per leaf).
                let r = first..first + labs.len();
                let links = self.east[r.clone()].iter().zip(&self.north[r.clone()]);
                for (j, (&k, (&east, &north))) in self.leaves[r].iter().zip(links).enumerate() {
                    let i = first + j;
                    if let Some(&t) = self.north.get(i + AHEAD) {
                        let t = t as usize;
                        // For `side_balanced`, in the counts.
                        prefetch(&self.leaves, t);
                        prefetch(&self.east, t);
                    }
                    let rec = recs.at(k, &mut cursor);
                    self.count_leaf(i, rec, &mut vb[j], &mut t);
                    // The pieces touching the E and the N side.
                    let [le, ln] = match rec.and_then(seed_labels) {
                        Some(seed) => seed,
                        None if labs[j] != UNSET => [labs[j]; 2],
                        // A leaf neither seeded nor pushed within the chunk asks its pusher.
                        None => {
                            let l = self.pusher(i).map_or(0, |p| {
                                table.push(p);
                                PLACEHOLDER | (table.len() as u32 - 1)
                            });
                            [l; 2] // 0: the leaf at the origin
                        }
                    };
                    labs[j] = le;
                    for (t, l) in [(east, le), (north, ln)] {
                        // Within the chunk (a later leaf, or NONE beyond it): one comparison.
                        if let Some(v) = labs.get_mut((t as usize).wrapping_sub(first)) {
                            if *v == UNSET {
                                *v = l;
                            }
                        }
                    }
                }
                (table, t)
            })
            .unzip();
        // SAFETY: the chunks, which cover the `n` slots of each, filled theirs.
        #[allow(unsafe_code)]
        unsafe {
            set_written(lab, n);
            set_written(vbase, n);
        }
        // What each pusher pushes, in parallel: a read far back in the labels (and for a cut
        // cell a search of the records), so a cache miss or several each. A placeholder
        // among them names one of the pusher's chunk's, with the chunk's index.
        let pushed: Vec<Vec<(u32, u32)>> = tables
            .par_iter()
            .map(|table| {
                let push = |&(m, piece): &(u32, usize)| {
                    let m = m as usize;
                    let v = Self::cut_piece(recs, self.leaves[m], piece).unwrap_or(lab[m]);
                    ((m / CHUNK) as u32, v)
                };
                table.iter().map(push).collect()
            })
            .collect();
        // Then the placeholders, in chunk order: each names one of an earlier chunk.
        let mut resolved: Vec<Vec<u32>> = Vec::with_capacity(pushed.len());
        for p in &pushed {
            let r = p
                .iter()
                .map(|&(c, v)| label_of(v, &resolved[c as usize]))
                .collect();
            resolved.push(r);
        }
        (totals, resolved)
    }

    /// The earlier leaf that pushes leaf `i` its label, with the piece it pushes (0: its E
    /// piece, 1: its N piece): the leaf west of `i`'s SW cell if its east link is `i`, else the
    /// leaf south of it (one of the two always is; see `docs/ALGORITHM.md`). `None` at the origin.
    fn pusher(&self, i: usize) -> Option<(u32, usize)> {
        let w = self.across_sw_cell(i, Dir::W);
        if let Some(m) = w.filter(|&m| self.east[m] as usize == i) {
            return Some((m as u32, 0));
        }
        self.across_sw_cell(i, Dir::S)
            .filter(|&m| self.north[m] as usize == i)
            .map(|m| (m as u32, 1))
    }

    /// The label of piece `piece` (0: E, 1: N) of leaf `k` if it is a cut cell.
    fn cut_piece(recs: Records<'_>, k: Key, piece: usize) -> Option<u32> {
        recs.cut_at(k).and_then(seed_labels).map(|l| l[piece])
    }
}
