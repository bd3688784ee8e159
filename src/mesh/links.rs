//! The links pass: each leaf finds the leaves holding the cells just east and just north of
//! its lower-left corner (galloping search from its own index). That tells it whether its E and
//! N sides are finer, and it tells a coarser neighbour that *its* W or S side is finer (an
//! atomic flag), so no leaf searches west or south.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering::Relaxed};

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{Dir, Key};
use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::{reset, BORDER, CHUNK, FINER, NONE};
use crate::tree::gallop;

/// What the links pass finds, per leaf.
#[derive(Debug, Default)]
pub(super) struct Links {
    /// The leaf holding the cell east of the leaf's SW corner, [`NONE`] at the border of Q.
    pub east: Vec<u32>,
    /// The leaf holding the cell north of it.
    pub north: Vec<u32>,
    /// Finer sides and sides on the border of Q ([`FINER`], [`BORDER`]).
    pub flags: Vec<u8>,
}

/// Fills `into` with the links of the leaves (its buffers reused); an error if two
/// edge-neighbours differ by more than one level.
pub(super) fn links(
    leaves: &[Key],
    into: &mut Links,
    theirs: &mut Vec<AtomicU8>,
) -> Result<(), Error> {
    let n = leaves.len();
    let Links { east, north, flags } = into;
    reset(east, n, NONE);
    reset(north, n, NONE);
    reset(flags, n, 0);
    // Flags a leaf sets on a coarser neighbour, which may lie in another chunk.
    theirs.truncate(n);
    theirs.iter().for_each(|t| t.store(0, Relaxed));
    theirs.resize_with(n, || AtomicU8::new(0));
    let theirs = &theirs[..];
    let unbalanced = AtomicBool::new(false);
    east.par_chunks_mut(CHUNK)
        .zip(north.par_chunks_mut(CHUNK))
        .zip(flags.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ci, ((es, ns), fs))| {
            for (j, ((e, no), f)) in es.iter_mut().zip(ns.iter_mut()).zip(fs).enumerate() {
                let i = ci * CHUNK + j;
                let k = leaves[i];
                let l = k.level();
                let mut own = 0u8;
                for (side, d) in [(S, Dir::S), (W, Dir::W)] {
                    if k.neighbour(d).is_none() {
                        own |= BORDER[side];
                    }
                }
                for (d, link, mine, other) in [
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
                            theirs[t].fetch_or(other, Relaxed);
                        }
                        if lt.abs_diff(l) > 1 {
                            unbalanced.store(true, Relaxed);
                        }
                    } else {
                        own |= if d == Dir::E { BORDER[E] } else { BORDER[N] };
                    }
                }
                *f = own;
            }
        });
    if unbalanced.into_inner() {
        return Err(Error::InvalidTree("the tree is not edge-balanced".into()));
    }
    flags
        .par_chunks_mut(CHUNK)
        .zip(theirs.par_chunks(CHUNK))
        .for_each(|(fs, ts)| {
            fs.iter_mut()
                .zip(ts)
                .for_each(|(f, t)| *f |= t.load(Relaxed))
        });
    Ok(())
}
