//! The links pass: each leaf finds the leaves holding the cells just east and just north of
//! its lower-left corner (searching forward from its own index, or from where the last link
//! out of a quadrant of the same level landed: a count without branches over the next few
//! leaves, which hold the cell about half the time, else a binary search of the next few
//! dozen, else a galloping search over every 64th leaf's key and a binary search between two).
//! That tells it whether its E and N sides are finer, and it tells a coarser neighbour, always
//! a later leaf, that *its* W or S side is finer, so no leaf searches west or south.
//!
//! (Deriving the links top-down from the parents' instead, each quadrant's found once, was
//! measured slower: the searches are short already, and the time is in the memory traffic.)

use std::mem::MaybeUninit;

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{Dir, Key, MAX_LEVEL};
use crate::mesh::boundary::{E, N, S, W};
use crate::mesh::{prefetch, BORDER, CHUNK, FINER, NONE};
use crate::slices::{reset, set_written, slots};
use crate::tree::{gallop_forward, samples};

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

/// Fills `into` with the links of the leaves (its buffers reused); an error if a leaf's E or
/// N neighbour is two or more levels coarser. (One two or more levels finer is left to the
/// counts' side check, `Ctx::side_balanced`, which sees it too: checking it here as well cost
/// 3 instructions per leaf.)
pub(super) fn links(leaves: &[Key], into: &mut Links) -> Result<(), Error> {
    let n = leaves.len();
    let Links { east, north, flags } = into;
    // The walk writes every link (NONE at the border of Q); flags are ORed.
    reset(flags, n, 0);
    let samples = &samples(leaves);
    let walked: Vec<(bool, Vec<(u32, u8)>)> = slots(east, n)
        .par_chunks_mut(CHUNK)
        .zip(slots(north, n).par_chunks_mut(CHUNK))
        .zip(flags.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(ci, ((es, ns), fs))| {
            let first = ci * CHUNK;
            // Flags for a coarser neighbour (always a later leaf) beyond this chunk.
            let mut later: Vec<(u32, u8)> = Vec::new();
            let mut unbalanced = false;
            let (mut ce, mut cn) = ([0usize; LEVELS], [0usize; LEVELS]);
            for (j, &k) in leaves[first..first + es.len()].iter().enumerate() {
                let i = first + j;
                prefetch(leaves, i + SEARCH_AHEAD);
                let l = k.level();
                let (e, n) = (
                    link(leaves, samples, i, k, Dir::E, &mut ce),
                    link(leaves, samples, i, k, Dir::N, &mut cn),
                );
                (es[j], ns[j]) = (MaybeUninit::new(e), MaybeUninit::new(n));
                // On the S or W border of Q: y or x 0, as Q's.
                let mut own = 0u8;
                if k.same_y(Key::ROOT) {
                    own |= BORDER[S];
                }
                if k.same_x(Key::ROOT) {
                    own |= BORDER[W];
                }
                // Each side's flags, by a closure called twice: as a loop over the two sides
                // the pass took 14 instructions more per leaf (1e6 board).
                let mut side = |t: u32, mine: u8, other: u8, border: u8| {
                    if t == NONE {
                        own |= border;
                        return;
                    }
                    let lt = leaves[t as usize].level();
                    if lt > l {
                        own |= mine;
                    } else if lt < l {
                        match fs.get_mut(t as usize - first) {
                            Some(f) => *f |= other,
                            None => later.push((t, other)),
                        }
                        unbalanced |= lt + 1 < l;
                    }
                };
                side(e, FINER[E], FINER[W], BORDER[E]);
                side(n, FINER[N], FINER[S], BORDER[N]);
                fs[j] |= own;
            }
            (unbalanced, later)
        })
        .collect();
    // SAFETY: the chunks, which cover the `n` slots of each, wrote every one of theirs.
    #[allow(unsafe_code)]
    unsafe {
        set_written(east, n);
        set_written(north, n);
    }
    if walked.iter().any(|w| w.0) {
        return Err(Error::InvalidTree("the tree is not edge-balanced".into()));
    }
    for (t, other) in walked.into_iter().flat_map(|w| w.1) {
        flags[t as usize] |= other;
    }
    Ok(())
}

/// How many leaves ahead of the walk the links pass fetches keys. A search that leaves the
/// first window (one in six) probes keys up to a few hundred leaves on, which the walk's own
/// stream has not brought in yet: fetched this far ahead they are in cache (1e7 board: the
/// pass 0.93 of its time on one thread, 0.955 on two; 512 and 1024 were not clearly better).
const SEARCH_AHEAD: usize = 256;

/// One search cursor per level of the quadrant a link crosses out of.
const LEVELS: usize = MAX_LEVEL as usize;

/// The leaf holding the cell across side `d` (E or N) of the SW corner of leaf `i` (key `k`),
/// [`NONE`] at the border of Q. Always inlined, so that each direction's code is specialised
/// (the key arithmetic for a constant direction is a few instructions).
///
/// `cursors[a]` is the last leaf found for a link out of a level-`a + 1` quadrant into its
/// sibling. Such links, taken in Morton order, ask for cells in Morton order (along one
/// sibling's side they go up that side; from one quadrant to the next, the siblings come in
/// the quadrants' order), so the search starts at the cursor or at `i`, whichever is later:
/// a short step along the sibling's side instead of a gallop from `i` across the quadrant.
#[inline(always)]
fn link(
    leaves: &[Key],
    samples: &[Key],
    i: usize,
    k: Key,
    d: Dir,
    cursors: &mut [usize; LEVELS],
) -> u32 {
    // East of a west child is its sibling, where the next leaf starts (the root is no child).
    if d == Dir::E && k.level() > 0 && k.child_index() & 1 == 0 {
        return i as u32 + 1;
    }
    // North of a south child is its sibling (found without the general neighbour's
    // arithmetic), which starts two places on when the sibling between is a leaf too (the
    // common case): tried first.
    let south = d == Dir::N && k.level() > 0 && k.child_index() & 2 == 0;
    let (nb, common) = if south {
        (k.sibling_unchecked(k.child_index() | 2), k.level() - 1)
    } else {
        let Some(nb) = k.neighbour(d) else {
            return NONE;
        };
        (nb, k.common_level(nb))
    };
    let cell = nb.first_cell();
    let holds = |t: usize| {
        leaves.get(t).is_some_and(|&l| l <= cell) && leaves.get(t + 1).is_none_or(|&l| l > cell)
    };
    if south && holds(i + 2) {
        i as u32 + 2
    } else {
        let cursor = &mut cursors[common as usize];
        *cursor = gallop_forward(leaves, samples, i.max(*cursor), cell);
        *cursor as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tree::LinearTree;
    use crate::Balance;
    use proptest::prelude::*;

    proptest! {
        /// Every link is the leaf a plain binary search finds (the cursors only shorten the
        /// search), and the flags say which sides are finer, on random balanced trees.
        #[test]
        fn links_match_a_plain_search(picks in prop::collection::vec(any::<u64>(), 0..400), d in 1..=9u32) {
            let mut leaves = vec![Key::ROOT];
            for p in picks {
                let i = (p as usize) % leaves.len();
                let k = leaves[i];
                if k.level() < d {
                    leaves.splice(i..=i, k.children().unwrap());
                }
            }
            let tree = LinearTree::from_leaves(d, leaves).unwrap().balance(Balance::Edge);
            let leaves = tree.leaves();
            let mut got = Links::default();
            links(leaves, &mut got).unwrap();
            for (i, &k) in leaves.iter().enumerate() {
                for (d, link, side) in [(Dir::E, got.east[i], E), (Dir::N, got.north[i], N)] {
                    let want = k.neighbour(d).map_or(NONE, |nb| {
                        (leaves.partition_point(|&l| l <= nb.first_cell()) - 1) as u32
                    });
                    prop_assert_eq!(link, want, "leaf {} {:?} side {:?}", i, k, d);
                    let finer = tree.neighbours(i, d).len() > 1;
                    prop_assert_eq!(got.flags[i] & FINER[side] != 0, finer);
                }
            }
        }
    }
}
