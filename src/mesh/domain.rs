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

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use rayon::prelude::*;

use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::{Ctx, LeafDomain, Mesh, Records, Sink, BORDER, CHUNK, FINER};

/// Bit of [`Ctx::dsides`]: the domain's boundary cuts the leaf (a unit cell) ...
const CUT: u8 = 16;
/// ... along its SW–NE diagonal.
const SLASH: u8 = 32;

impl Ctx<'_> {
    /// Per leaf: bits (S, E, N, W) of the pieces inside the domain, plus [`CUT`] and [`SLASH`].
    /// `inside` holds the domain's labels (the E piece's for a cut cell).
    pub(super) fn domain_sides(&self, recs: Records<'_>, inside: &[u32]) -> Vec<u8> {
        let mut out = vec![0u8; self.leaves.len()];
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
                        None if inside[i] != 0 => 15,
                        None => 0,
                    };
                }
            });
        out
    }

    /// What the domain does at leaf `i`, for the emitter.
    #[inline]
    pub(super) fn leaf_domain(&self, i: usize) -> LeafDomain {
        let d = self.dsides[i];
        let f = self.flags[i];
        let has = |j: u32, side: usize| self.dsides[j as usize] >> side & 1;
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
            // A finer N side: the leaf `n` is its west half, the next leaf its east half.
            let (east, west) = if f & FINER[N] != 0 {
                (has(n + 1, S), has(n, S))
            } else {
                (has(n, S), has(n, S))
            };
            across |= east << 2 | west << 3;
        }
        LeafDomain {
            sides: d & 15,
            cut: (d & CUT != 0).then_some(d & SLASH != 0),
            across,
        }
    }
}

/// A sink that only counts, for the count pass.
#[derive(Default)]
pub(super) struct Count {
    pub triangles: u32,
    pub edges: u32,
}

impl Sink for Count {
    #[inline]
    fn tri(&mut self, _: u32, _: u32, _: u32, _: u32) {
        self.triangles += 1;
    }
    #[inline]
    fn edge(&mut self, _: u32, _: u32, _: u32) {
        self.edges += 1;
    }
}

impl Mesh {
    /// Drops the vertices no triangle or boundary edge uses, keeping the others' relative
    /// order, and renumbers the indices.
    pub(crate) fn drop_unused_vertices(&mut self) {
        let words: Vec<AtomicU64> = (0..self.vertices.len().div_ceil(64))
            .map(|_| AtomicU64::new(0))
            .collect();
        let mark = |v: &u32| {
            words[*v as usize / 64].fetch_or(1 << (v % 64), Relaxed);
        };
        self.triangles.par_iter().for_each(mark);
        self.boundary_edges.par_iter().for_each(mark);
        let words: Vec<u64> = words.into_iter().map(AtomicU64::into_inner).collect();
        let mut base = Vec::with_capacity(words.len());
        let mut acc = 0u32;
        for w in &words {
            base.push(acc);
            acc += w.count_ones();
        }
        let renumber = |v: &mut u32| {
            let (w, b) = (*v as usize / 64, *v % 64);
            *v = base[w] + (words[w] & ((1u64 << b) - 1)).count_ones();
        };
        self.triangles.par_iter_mut().for_each(renumber);
        self.boundary_edges.par_iter_mut().for_each(renumber);
        self.vertices = self
            .vertices
            .par_iter()
            .enumerate()
            .filter(|(v, _)| words[v / 64] >> (v % 64) & 1 != 0)
            .map(|(_, p)| *p)
            .collect();
    }
}
