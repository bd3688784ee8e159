//! The links pass: each leaf finds the leaves holding the cells just east and just north of
//! its lower-left corner (galloping search from its own index). That tells it whether its E and
//! N sides are finer, and it tells a coarser neighbour that *its* W or S side is finer (an
//! atomic flag), so no leaf searches west or south.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering::Relaxed};

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{Dir, Key};
use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::{BORDER, CHUNK, FINER, NONE};
use crate::tree::gallop;

/// What the links pass finds, per leaf.
pub(super) struct Links {
    /// The leaf holding the cell east of the leaf's SW corner, [`NONE`] at the border of Q.
    pub east: Vec<u32>,
    /// The leaf holding the cell north of it.
    pub north: Vec<u32>,
    /// Finer sides and sides on the border of Q ([`FINER`], [`BORDER`]).
    pub flags: Vec<u8>,
}

/// The links of the leaves; an error if two edge-neighbours differ by more than one level.
pub(super) fn links(leaves: &[Key]) -> Result<Links, Error> {
    let n = leaves.len();
    let flags: Vec<AtomicU8> = (0..n).map(|_| AtomicU8::new(0)).collect();
    let mut east = vec![NONE; n];
    let mut north = vec![NONE; n];
    let unbalanced = AtomicBool::new(false);
    east.par_chunks_mut(CHUNK)
        .zip(north.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ci, (es, ns))| {
            for (j, (e, no)) in es.iter_mut().zip(ns.iter_mut()).enumerate() {
                let i = ci * CHUNK + j;
                let k = leaves[i];
                let l = k.level();
                let mut own = 0u8;
                for (side, d) in [(S, Dir::S), (W, Dir::W)] {
                    if k.neighbour(d).is_none() {
                        own |= BORDER[side];
                    }
                }
                for (d, link, mine, theirs) in [
                    (Dir::E, &mut *e, FINER[E], FINER[W]),
                    (Dir::N, &mut *no, FINER[N], FINER[S]),
                ] {
                    if let Some(nb) = k.neighbour(d) {
                        // East of a west child is its sibling, where the next leaf starts.
                        let t = if d == Dir::E && k.child_index() & 1 == 0 {
                            i + 1
                        } else {
                            gallop(leaves, i, nb.first_cell())
                        };
                        *link = t as u32;
                        let lt = leaves[t].level();
                        if lt > l {
                            own |= mine;
                        } else if lt < l {
                            flags[t].fetch_or(theirs, Relaxed);
                        }
                        if lt.abs_diff(l) > 1 {
                            unbalanced.store(true, Relaxed);
                        }
                    } else {
                        own |= if d == Dir::E { BORDER[E] } else { BORDER[N] };
                    }
                }
                if own != 0 {
                    flags[i].fetch_or(own, Relaxed);
                }
            }
        });
    if unbalanced.into_inner() {
        return Err(Error::InvalidTree("the tree is not edge-balanced".into()));
    }
    let flags: Vec<u8> = flags.into_iter().map(AtomicU8::into_inner).collect();
    Ok(Links { east, north, flags })
}
