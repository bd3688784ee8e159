//! The mesh domain in the mesh pass (SPEC, "The mesh domain"): what each leaf keeps, and
//! which vertices are kept, from which pieces of each leaf lie inside it (`inside.rs`).
//!
//! Leaves outside the domain are dropped at the count: they write no triangle and no edge. A
//! vertex is kept if it lies in the closed domain, that is if a piece of a leaf touching it is
//! inside: each such leaf marks the vertices it touches in their owners' masks before they are
//! numbered, so they are numbered once, without gaps, in the order they would have without a
//! domain. The labels walk counts the triangles and edges as if there were no domain; this
//! walk corrects the counts where the domain changes them. Only leaves near the domain's
//! boundary or outside it are walked (found by `inside.rs`): the rest are wholly inside with
//! their neighbours, and keep everything.

use std::ops::Range;

use rayon::prelude::*;

use crate::key::Dir;
use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::fill::OWNED;
use crate::mesh::inside::{pieces_at, wholly_inside, CUT, SLASH};
use crate::mesh::{Ctx, LeafDomain, BORDER, CHUNK, FINER};
use crate::slices::Sparse;

/// The entries of `sorted` (leaf indices, ascending) that lie in `r`.
fn within(sorted: &[u32], r: Range<usize>) -> &[u32] {
    let lo = sorted.partition_point(|&i| (i as usize) < r.start);
    let hi = sorted.partition_point(|&i| (i as usize) < r.end);
    &sorted[lo..hi]
}

/// Marks for leaves beyond a chunk: the leaf and the bits of its vertices to keep.
type Marks = Vec<(u32, u8)>;

impl Ctx<'_> {
    /// What the domain does at each leaf, packed as [`LeafDomain::pack`] does, from the
    /// pieces' sides of every leaf and of the leaves across its E and N sides; in `used`, per
    /// leaf, which of the vertices it owns lie in the domain (bits of `fill::own`); and the
    /// chunks' counts of triangles and edges in `totals`, counted by the labels walk as if
    /// there were no domain, corrected where the domain changes them ([`Ctx::domain_counts`]).
    /// Returns the leaves (in order) the domain does something at, those whose packed value
    /// is not 0: the only ones that may not keep all the vertices they own.
    ///
    /// Most leaves lie wholly inside with their E and N neighbours: they keep all their own
    /// vertices and what the labels walk counted, and nothing needs to be read for them. Only
    /// the others (leaves not wholly inside, and those whose E or N side touches one) are
    /// walked, so the pass costs what the domain's boundary and outside hold.
    pub(super) fn domain_leaves(
        &self,
        dsides: &Sparse<u8>,
        slow: &[u32],
        out: &mut Sparse<u16>,
        used: &mut Sparse<u8>,
        totals: &mut [[u32; 4]],
    ) -> Vec<u32> {
        // Every leaf as if wholly inside with its neighbours: 0 (its mask is not read: such a
        // leaf keeps all it owns, see `Ctx::vmask_of`) ...
        let n = self.flags.len();
        out.reset(n);
        used.reset(n);
        // ... then the others, chunk by chunk. A leaf's vertices are owned by itself or by
        // later leaves (those holding a cell north or east of its SW cell); marks beyond the
        // chunk wait for the end.
        let (later, acted): (Vec<Marks>, Vec<Vec<u32>>) = out
            .par_blocks_mut()
            .zip(used.par_blocks_mut())
            .zip(totals.par_iter_mut())
            .enumerate()
            .map(|(ci, ((part, used), t))| {
                let first = ci * CHUNK;
                let slow = within(slow, first..(first + CHUNK).min(n));
                let (mut later, mut acted) = (Vec::new(), Vec::new());
                let Some(&start) = slow.first() else {
                    return (later, acted);
                };
                let (part, used) = (part.into_slice(), used.into_slice());
                let mut c = self.cell_cursor(start as usize);
                for &i in slow {
                    let (i, j) = (i as usize, i as usize - first);
                    let (dom, full) = self.leaf_domain_at(i, dsides);
                    let cell = self.cell(i, &mut c);
                    if t[0] != u32::MAX {
                        let (tr, b) = self.counts(i, cell, None);
                        let (dtr, db) = self.counts(i, cell, Some(&dom));
                        t[1] = t[1] - tr + dtr;
                        t[2] = t[2] - b + db;
                        t[3] = t[3] - (tr > 0) as u32 + (dtr > 0) as u32;
                    }
                    if dom.sides == 15 && full {
                        // Its vertices are all inside, and the neighbours mark their own;
                        // any leaf its vertices' owners still need marks it (see `mark_used`).
                        used[j] |= OWNED[self.flags[i] as usize];
                    } else if dom.sides != 0 {
                        self.mark_used(i, dom.sides, |o, bit| {
                            // A leaf wholly inside marks all its vertices itself.
                            if o as usize != i && wholly_inside(dsides, o as usize) {
                                return;
                            }
                            match (o as usize).checked_sub(first) {
                                Some(k) if k < used.len() => used[k] |= bit,
                                _ => later.push((o, bit)),
                            }
                        });
                    }
                    part[j] = dom.pack(self.flags[i]);
                    if part[j] != 0 {
                        acted.push(i as u32);
                    }
                }
                (later, acted)
            })
            .unzip();
        for (o, bit) in later.into_iter().flatten() {
            *used.get_mut(o as usize) |= bit;
        }
        acted.concat()
    }

    /// The leaves of `leaves` (a range of leaf indices) the domain does something at.
    pub(super) fn acted_in(&self, leaves: Range<usize>) -> &[u32] {
        within(&self.dacted, leaves)
    }

    /// The leaves across the W and S sides of leaf `j`: at each side's lower (west) end, and
    /// where that one is finer, the side's other leaf, north (east) of it.
    #[inline]
    pub(super) fn across_w_and_s(&self, j: usize) -> [Option<usize>; 4] {
        let level = self.leaves[j].level();
        let across = |d: Dir, next: &[u32]| {
            let m = self.across_sw_cell(j, d);
            let other = m
                .filter(|&m| self.leaves[m].level() > level)
                .and_then(|m| next.get(m).map(|&o| o as usize))
                .filter(|&o| o < self.leaves.len());
            [m, other]
        };
        let [w0, w1] = across(Dir::W, &self.north);
        let [s0, s1] = across(Dir::S, &self.east);
        [w0, w1, s0, s1]
    }

    /// What the domain does at leaf `i`, from the pieces' sides of it and of the leaves across
    /// its E and N sides; and whether those leaves are wholly inside.
    #[inline]
    fn leaf_domain_at(&self, i: usize, dsides: &Sparse<u8>) -> (LeafDomain, bool) {
        let d = pieces_at(dsides, i);
        let f = self.flags[i];
        let mut full = true;
        let mut has = |j: u32, side: usize| {
            let dj = pieces_at(dsides, j as usize);
            full &= dj & 15 == 15;
            dj >> side & 1
        };
        let mut across = 0u8;
        if f & BORDER[E] == 0 {
            let e = self.east[i];
            let lower = has(e, W);
            let upper = if f & FINER[E] != 0 {
                has(self.north[e as usize], W)
            } else {
                lower
            };
            across |= lower | upper << 1;
        }
        if f & BORDER[N] == 0 {
            let n = self.north[i];
            // A finer N side: the leaf `n` is its west half, the next its east half.
            let (east, west) = if f & FINER[N] != 0 {
                (has(n + 1, S), has(n, S))
            } else {
                (has(n, S), has(n, S))
            };
            across |= east << 2 | west << 3;
        }
        let dom = LeafDomain {
            sides: d & 15,
            cut: (d & CUT != 0).then_some(d & SLASH != 0),
            across,
        };
        (dom, full)
    }

    /// Marks, by `mark(owner, bit)`, the vertices of leaf `i` that a piece inside the domain
    /// touches (`sides`: the pieces' bits, as [`LeafDomain::sides`]).
    ///
    /// A vertex is used if any piece touching it is inside, so one mark suffices, and a leaf
    /// wholly inside whose E and N neighbours are too marks only its own vertices: the owners of
    /// its others are those neighbours (wholly inside, marking their own), except the owner
    /// of its NE corner, which is the north neighbour of its upper E neighbour, and that
    /// neighbour marks the corner if its owner is not wholly inside.
    #[inline]
    fn mark_used(&self, i: usize, sides: u8, mut mark: impl FnMut(u32, u8)) {
        let v = self.vertices_by(i, |bit| (i as u32, bit), |o, bit| (o, bit));
        let inside = |side: usize| sides >> side & 1 != 0;
        // A corner is touched by the pieces on its two sides.
        for ((o, bit), [a, b]) in v.corners.into_iter().zip([[S, W], [S, E], [N, E], [N, W]]) {
            if inside(a) || inside(b) {
                mark(o, bit);
            }
        }
        for (side, m) in v.mids.into_iter().enumerate() {
            if let Some((o, bit)) = m.filter(|_| inside(side)) {
                mark(o, bit);
            }
        }
        if let Some((o, bit)) = v.centre {
            mark(o, bit);
        }
    }

    /// What the domain does at leaf `i`, for the emitter: `None` where the leaf and its
    /// neighbours are wholly inside, for which the emitter writes what it would without a
    /// domain.
    #[inline]
    pub(super) fn leaf_domain(&self, i: usize) -> Option<LeafDomain> {
        let d = self.dleaf.get(i);
        (d != 0).then(|| LeafDomain::unpack(d, self.flags[i]))
    }
}
