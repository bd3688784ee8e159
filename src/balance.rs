//! 2:1 balance as a level-by-level ripple over sorted key arrays.
//!
//! A tree is edge-balanced iff for every *internal* node p at level m ≥ 1, each same-size side
//! neighbour of p is a node of the tree, i.e. its parent is internal too (for corner balance:
//! every same-size neighbour, corners included). Going from the finest level up, the set
//! `I[m]` of internal nodes at level m is therefore
//!
//! ```text
//! I[m] = parents(leaves at level m+1) ∪ parents(I[m+1]) ∪ parents(neighbours(I[m+1]))
//! ```
//!
//! and every node this adds is forced in any balanced refinement, so the result is the coarsest
//! balanced refinement — the tree the book's BalanceQuadtree produces. For a child p of P, the
//! neighbours of p that are not its siblings lie in the neighbours of P on p's outer sides, so
//! each internal node adds at most two keys (three for corner balance). Each level is one
//! parallel generate, one parallel sort of those keys, and one merge; at the end the leaves are
//! streamed out in Morton order by a depth-first walk that splits exactly the internal nodes,
//! in parallel over subtrees.

use rayon::prelude::*;

use crate::key::{Dir, Key};
use crate::tree::LinearTree;

/// Which neighbours the 2:1 condition covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Balance {
    /// Leaves sharing a side differ by at most one level (the book's definition).
    #[default]
    Edge,
    /// Leaves sharing a side or a corner differ by at most one level.
    Corner,
}

/// Sizes of what a balance run kept in memory, for reporting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BalanceStats {
    /// Internal nodes of the balanced tree.
    pub internal_nodes: usize,
    /// Largest number of candidate keys generated for one level.
    pub peak_candidates: usize,
    /// Peak bytes of transient buffers (internal-node sets, candidates), excluding input and output.
    pub peak_transient_bytes: usize,
}

/// Parent-level neighbours of `p`'s parent on `p`'s outer sides: what `p`'s non-sibling
/// neighbours need to exist.
#[inline]
fn outward(p: Key, kind: Balance, out: &mut impl Extend<Key>) {
    let parent = p.parent_unchecked();
    let c = p.child_index();
    let xd = if c & 1 == 0 { Dir::W } else { Dir::E };
    let yd = if c & 2 == 0 { Dir::S } else { Dir::N };
    out.extend(parent.neighbour(xd));
    out.extend(parent.neighbour(yd));
    if kind == Balance::Corner {
        let dd = match (xd, yd) {
            (Dir::W, Dir::S) => Dir::SW,
            (Dir::E, Dir::S) => Dir::SE,
            (Dir::W, Dir::N) => Dir::NW,
            _ => Dir::NE,
        };
        out.extend(parent.neighbour(dd));
    }
}

/// Union of sorted, duplicate-free slices, sorted and duplicate-free.
fn merge_union(a: &[Key], b: &[Key], c: &[Key]) -> Vec<Key> {
    let mut out = Vec::with_capacity(a.len().max(b.len()).max(c.len()) + c.len() / 2);
    let (mut i, mut j, mut k) = (0, 0, 0);
    loop {
        let x = a.get(i).copied();
        let y = b.get(j).copied();
        let z = c.get(k).copied();
        let m = match [x, y, z].into_iter().flatten().min() {
            Some(m) => m,
            None => break,
        };
        out.push(m);
        i += (x == Some(m)) as usize;
        j += (y == Some(m)) as usize;
        k += (z == Some(m)) as usize;
    }
    out
}

/// Parents of a sorted key slice (all at one level ≥ 1), duplicates removed.
fn parents(keys: &[Key]) -> Vec<Key> {
    let mut out: Vec<Key> = Vec::with_capacity(keys.len() / 2 + 1);
    for k in keys {
        let p = k.parent_unchecked();
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// The internal-node sets of the balanced tree, `sets[m]` sorted, for levels `0..depth`.
fn internal_sets(tree: &LinearTree, kind: Balance, stats: &mut BalanceStats) -> Vec<Vec<Key>> {
    let depth = tree.depth() as usize;
    // parents of the leaves, bucketed by the parents' level (sorted: leaves are).
    let mut from_leaves: Vec<Vec<Key>> = vec![Vec::new(); depth];
    for &k in tree.leaves() {
        let l = k.level() as usize;
        if l > 0 {
            let p = k.parent_unchecked();
            let v = &mut from_leaves[l - 1];
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
    }
    let mut sets: Vec<Vec<Key>> = vec![Vec::new(); depth];
    // Keys held in from_leaves and sets, for the transient-memory report.
    let mut held = from_leaves.iter().map(|v| v.len()).sum::<usize>();
    for m in (0..depth).rev() {
        let set = if m + 1 == depth {
            std::mem::take(&mut from_leaves[m])
        } else {
            let below = &sets[m + 1];
            let mut cand: Vec<Key> = if m == 0 {
                Vec::new()
            } else {
                below
                    .par_iter()
                    .with_min_len(1 << 12)
                    .fold(Vec::new, |mut v, &p| {
                        outward(p, kind, &mut v);
                        v
                    })
                    .flatten_iter()
                    .collect()
            };
            cand.par_sort_unstable();
            cand.dedup();
            let ps = parents(below);
            let leaves = std::mem::take(&mut from_leaves[m]);
            let merged = merge_union(&leaves, &ps, &cand);
            // Peak: everything held, plus this level's candidates, parents and merge output.
            let transient = 8 * (held + cand.capacity() + ps.len() + merged.capacity());
            stats.peak_transient_bytes = stats.peak_transient_bytes.max(transient);
            stats.peak_candidates = stats.peak_candidates.max(cand.len());
            held -= leaves.len();
            merged
        };
        held += set.len();
        sets[m] = set;
    }
    stats.internal_nodes = sets.iter().map(|s| s.len()).sum();
    sets
}

/// Is `q` (at level `l`) in the sorted set, given a cursor that only moves forward?
#[inline]
fn take_if_internal(sets: &[Vec<Key>], cursors: &mut [usize], q: Key) -> bool {
    let l = q.level() as usize;
    match sets.get(l) {
        Some(s) if cursors[l] < s.len() && s[cursors[l]] == q => {
            cursors[l] += 1;
            true
        }
        _ => false,
    }
}

/// Writes the leaves of the subtree at `root` into `out`, depth-first in Morton order.
fn emit_subtree(sets: &[Vec<Key>], root: Key, out: &mut [Key]) {
    let mut cursors: Vec<usize> = sets
        .iter()
        .map(|s| s.partition_point(|&k| k < root))
        .collect();
    let mut stack: Vec<Key> = Vec::with_capacity(4 * sets.len() + 4);
    stack.push(root);
    let mut n = 0;
    while let Some(q) = stack.pop() {
        if take_if_internal(sets, &mut cursors, q) {
            for i in (0..4).rev() {
                stack.push(q.child_unchecked(i));
            }
        } else {
            out[n] = q;
            n += 1;
        }
    }
    debug_assert_eq!(n, out.len());
}

/// Number of leaves under `root`: each internal node turns one leaf into four.
fn count_leaves(sets: &[Vec<Key>], root: Key) -> usize {
    let (lo, hi) = (root, root.last_cell());
    let internal: usize = sets[root.level() as usize..]
        .iter()
        .map(|s| s.partition_point(|&k| k <= hi) - s.partition_point(|&k| k < lo))
        .sum();
    1 + 3 * internal
}

/// Streams out the leaves of the tree whose internal nodes are `sets`.
fn leaves_from_sets(sets: &[Vec<Key>]) -> Vec<Key> {
    // Cut the tree at a level with enough subtrees to keep both cores busy.
    const CUT: u32 = 5;
    let mut tasks = Vec::new();
    let mut stack = vec![Key::ROOT];
    while let Some(q) = stack.pop() {
        let l = q.level() as usize;
        let internal = l < sets.len() && sets[l].binary_search(&q).is_ok();
        if internal && q.level() < CUT {
            for i in (0..4).rev() {
                stack.push(q.child_unchecked(i));
            }
        } else {
            tasks.push(q);
        }
    }
    let counts: Vec<usize> = tasks.par_iter().map(|&t| count_leaves(sets, t)).collect();
    let mut out = vec![Key::ROOT; counts.iter().sum()];
    let mut slices = Vec::with_capacity(tasks.len());
    let mut rest: &mut [Key] = &mut out;
    for &c in &counts {
        let (a, b) = rest.split_at_mut(c);
        slices.push(a);
        rest = b;
    }
    tasks
        .par_iter()
        .zip(slices.into_par_iter())
        .for_each(|(&t, s)| emit_subtree(sets, t, s));
    out
}

impl LinearTree {
    /// The coarsest 2:1-balanced refinement of this tree (the book's BalanceQuadtree).
    ///
    /// Deterministic: the same leaves for any number of rayon threads.
    ///
    /// ```
    /// use mortonmesh::{Balance, Key, LinearTree};
    /// // Split the root, then its SW child down to level 3 at the centre corner.
    /// let c = Key::ROOT.children().unwrap();
    /// let g = c[0].children().unwrap();
    /// let mut leaves: Vec<Key> = g[..3].to_vec();
    /// leaves.extend(g[3].children().unwrap());
    /// leaves.extend(&c[1..]);
    /// let t = LinearTree::from_leaves(3, leaves).unwrap();
    /// let b = t.balance(Balance::Edge);
    /// assert!(b.is_balanced(Balance::Edge));
    /// assert_eq!(b.len(), 16); // SE and NW are split once; NE touches only a corner
    /// assert_eq!(t.balance(Balance::Corner).len(), 19);
    /// ```
    pub fn balance(&self, kind: Balance) -> LinearTree {
        self.balance_with_stats(kind).0
    }

    /// [`LinearTree::balance`], also returning the sizes of its transient buffers.
    pub fn balance_with_stats(&self, kind: Balance) -> (LinearTree, BalanceStats) {
        let mut stats = BalanceStats::default();
        if self.depth() <= 1 {
            return (self.clone(), stats);
        }
        let sets = internal_sets(self, kind, &mut stats);
        let leaves = leaves_from_sets(&sets);
        (
            LinearTree::from_sorted_unchecked(self.size_log2(), leaves),
            stats,
        )
    }

    /// True if every two leaves sharing a side (and for [`Balance::Corner`], a corner) differ
    /// by at most one level. Uses the neighbour search: O(n log n).
    pub fn is_balanced(&self, kind: Balance) -> bool {
        let dirs: &[Dir] = match kind {
            Balance::Edge => &Dir::SIDES,
            Balance::Corner => &Dir::ALL,
        };
        (0..self.len()).into_par_iter().all(|i| {
            let l = self.leaves()[i].level();
            dirs.iter().all(|&d| {
                self.neighbours(i, d)
                    .iter()
                    .all(|&j| self.leaves()[j].level().abs_diff(l) <= 1)
            })
        })
    }
}
