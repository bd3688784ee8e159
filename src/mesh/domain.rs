//! The mesh domain in the mesh pass (SPEC, "The mesh domain"): which pieces of each leaf lie
//! inside it, what each leaf keeps, and the vertices left over.
//!
//! The domain's boundary is recorded cell by cell like the features' (`boundary.rs`), and its
//! labels (1 inside, 0 outside) run along Morton order like theirs (`labels.rs`). Its boundary
//! refines only where it crosses the open interior of a square, so an axis-parallel stretch of
//! it may run along the side of a coarse leaf: its records are matched to the leaf holding
//! their cell, not only to an equal one. Leaves outside the domain are dropped at the count:
//! they write no triangle and no edge. Their vertices, numbered before the domain is known,
//! are dropped at the end (those no kept triangle or edge uses), keeping the relative order.

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};

use rayon::prelude::*;

use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::{reset, split_slices, Ctx, LeafDomain, Mesh, Records, BORDER, CHUNK, FINER};

/// Bit of [`Ctx::dsides`]: the domain's boundary cuts the leaf (a unit cell) ...
const CUT: u8 = 16;
/// ... along its SW–NE diagonal.
const SLASH: u8 = 32;

impl Ctx<'_> {
    /// Per leaf: bits (S, E, N, W) of the pieces inside the domain, plus [`CUT`] and [`SLASH`].
    /// `labels[i][1]` is the domain's label of leaf `i` (the E piece's for a cut cell).
    pub(super) fn domain_sides(&self, recs: Records<'_>, labels: &[[u32; 2]], out: &mut Vec<u8>) {
        reset(out, self.leaves.len(), 0);
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(ci, part)| {
                let first = ci * CHUNK;
                let mut c = recs.cursor(self.leaves[first]);
                for (j, o) in part.iter_mut().enumerate() {
                    let i = first + j;
                    let k = self.leaves[i];
                    let cut = recs
                        .at(k, &mut c)
                        .filter(|r| r.key == k)
                        .and_then(|r| r.cut());
                    *o = match cut {
                        Some((slash, _, upper_inside)) => {
                            let (lower, upper) = (!upper_inside as u8, upper_inside as u8);
                            // A slash cell's lower piece touches S and E, a backslash cell's
                            // S and W.
                            let (e, w) = if slash {
                                (lower, upper)
                            } else {
                                (upper, lower)
                            };
                            let bits = lower << S | e << E | upper << N | w << W;
                            bits | CUT | if slash { SLASH } else { 0 }
                        }
                        None if labels[i][1] != 0 => 15,
                        None => 0,
                    };
                }
            });
    }

    /// What the domain does at each leaf, packed as [`LeafDomain::pack`] does, from the
    /// pieces' sides of every leaf and of the leaves across its E and N sides.
    pub(super) fn domain_leaves(&self, dsides: &[u8], out: &mut Vec<u16>) {
        reset(out, self.leaves.len(), 0);
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(ci, part)| {
                for (j, o) in part.iter_mut().enumerate() {
                    let i = ci * CHUNK + j;
                    let d = dsides[i];
                    let f = self.flags[i];
                    let has = |j: u32, side: usize| dsides[j as usize] >> side & 1;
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
                    *o = LeafDomain {
                        sides: d & 15,
                        cut: (d & CUT != 0).then_some(d & SLASH != 0),
                        across,
                    }
                    .pack();
                }
            });
    }

    /// What the domain does at leaf `i`, for the emitter.
    #[inline]
    pub(super) fn leaf_domain(&self, i: usize) -> LeafDomain {
        LeafDomain::unpack(self.dleaf[i])
    }
}

impl Mesh {
    /// Drops the vertices no triangle or boundary edge uses, keeping the others' relative
    /// order, and renumbers the indices.
    pub(crate) fn drop_unused_vertices(&mut self) {
        let nv = self.vertices.len();
        // Plain stores (no read-modify-write): every writer writes the same value.
        let used: Vec<AtomicBool> = (0..nv).map(|_| AtomicBool::new(false)).collect();
        let mark = |vs: &[u32]| {
            for &v in vs {
                used[v as usize].store(true, Relaxed);
            }
        };
        self.triangles.par_chunks(CHUNK).for_each(mark);
        self.boundary_edges.par_chunks(CHUNK).for_each(mark);
        let counts: Vec<usize> = used
            .par_chunks(CHUNK)
            .map(|c| c.iter().filter(|u| u.load(Relaxed)).count())
            .collect();
        let kept: usize = counts.iter().sum();
        if kept == nv {
            return;
        }
        let mut base = Vec::with_capacity(counts.len());
        let mut acc = 0;
        for c in &counts {
            base.push(acc);
            acc += c;
        }
        let mut new_index = vec![0u32; nv];
        let mut vertices = vec![[0u32; 2]; kept];
        new_index
            .par_chunks_mut(CHUNK)
            .zip(used.par_chunks(CHUNK))
            .zip(self.vertices.par_chunks(CHUNK))
            .zip(base.par_iter())
            .zip(split_slices(&mut vertices, &counts))
            .for_each(|((((ni, us), ps), &b), out)| {
                let mut k = 0;
                for ((n, u), p) in ni.iter_mut().zip(us).zip(ps) {
                    *n = (b + k) as u32;
                    if u.load(Relaxed) {
                        out[k] = *p;
                        k += 1;
                    }
                }
            });
        let renumber = |v: &mut u32| *v = new_index[*v as usize];
        self.triangles.par_iter_mut().for_each(renumber);
        self.boundary_edges.par_iter_mut().for_each(renumber);
        self.vertices = vertices;
    }
}
