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
//! each internal node adds at most two keys (three for corner balance). Where a level is dense
//! (its 4^m places take at most two bitmap words per node, as at every level of a board's
//! tree) its nodes are a bitmap: each neighbour is looked up with one load, added with one
//! store, and the level's sorted set is read off the bitmap in parallel. On a sparse level
//! (deep trees with few nodes) the neighbours are looked up by galloping searches in the sorted
//! set, then sorted and merged in. At the end the leaves are streamed out in Morton order by a
//! depth-first walk that splits exactly the internal nodes, in parallel over subtrees.

use rayon::prelude::*;

use crate::key::{Dir, Key};
use crate::slices::{gather, reset, split_slices};
use crate::tree::{gallop, LinearTree};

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
    /// Largest number of internal nodes one level added beyond the input tree's own.
    pub peak_candidates: usize,
    /// Peak bytes of transient buffers (internal-node sets, candidates), excluding input and output.
    pub peak_transient_bytes: usize,
}

/// Directions (as bits of a mask) in which the parent of a child at Morton position `c` must
/// have its neighbours exist: the sides (and corner) of the parent that the child touches.
#[inline]
const fn outward_mask(c: u32, kind: Balance) -> u8 {
    let x = if c & 1 == 0 { 0 } else { 1 }; // W or E
    let y = if c & 2 == 0 { 2 } else { 3 }; // S or N
    let corner = match kind {
        Balance::Edge => 0,
        Balance::Corner => 1 << (4 + c), // SW, SE, NW, NE
    };
    (1 << x) | (1 << y) | corner
}

/// The directions of the bits of [`outward_mask`].
const MASK_DIRS: [Dir; 8] = [
    Dir::W,
    Dir::E,
    Dir::S,
    Dir::N,
    Dir::SW,
    Dir::SE,
    Dir::NW,
    Dir::NE,
];

/// Union of two sorted, duplicate-free slices, sequentially.
fn union_seq(a: &[Key], b: &[Key], out: &mut Vec<Key>) {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        out.push(x.min(y));
        i += (x <= y) as usize;
        j += (y <= x) as usize;
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// Below this many keys, the parallel steps run sequentially.
const PAR_MIN: usize = 1 << 15;

/// Union of two sorted, duplicate-free slices: merged in parallel pieces cut at keys of the
/// longer slice (equal keys of the other slice go to the same piece, so no duplicate survives).
fn union(a: &[Key], b: &[Key]) -> Vec<Key> {
    let (a, b) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    if a.len() + b.len() < PAR_MIN {
        let mut out = Vec::with_capacity(a.len() + b.len());
        union_seq(a, b, &mut out);
        return out;
    }
    let pieces = 4 * rayon::current_num_threads();
    let cuts: Vec<(usize, usize)> = (0..=pieces)
        .map(|p| {
            let i = a.len() * p / pieces;
            let j = match p {
                0 => 0,
                _ if i == a.len() => b.len(),
                _ => b.partition_point(|&k| k < a[i]),
            };
            (i, j)
        })
        .collect();
    let parts: Vec<Vec<Key>> = cuts
        .par_windows(2)
        .map(|w| {
            let ((i0, j0), (i1, j1)) = (w[0], w[1]);
            let mut out = Vec::with_capacity(i1 - i0 + j1 - j0);
            union_seq(&a[i0..i1], &b[j0..j1], &mut out);
            out
        })
        .collect();
    parts.concat()
}

/// The distinct parents of a sorted key slice (all at one level ≥ 1), each with the mask of
/// directions its present children need. Parallel over chunks; a parent cut by a chunk border
/// is merged back.
fn parents_with_masks(keys: &[Key], kind: Balance) -> (Vec<Key>, Vec<u8>) {
    let chunk = |keys: &[Key]| {
        let mut ps: Vec<Key> = Vec::with_capacity(keys.len() / 2 + 1);
        let mut masks: Vec<u8> = Vec::with_capacity(keys.len() / 2 + 1);
        for k in keys {
            let p = k.parent_unchecked();
            let m = outward_mask(k.child_index(), kind);
            match (ps.last(), masks.last_mut()) {
                (Some(&last), Some(lm)) if last == p => *lm |= m,
                _ => {
                    ps.push(p);
                    masks.push(m);
                }
            }
        }
        (ps, masks)
    };
    if keys.len() < PAR_MIN {
        return chunk(keys);
    }
    let parts: Vec<(Vec<Key>, Vec<u8>)> = keys.par_chunks(PAR_MIN).map(chunk).collect();
    let mut ps = Vec::with_capacity(keys.len() / 2 + 1);
    let mut masks: Vec<u8> = Vec::with_capacity(keys.len() / 2 + 1);
    for (p, m) in parts {
        let skip = match (ps.last(), p.first()) {
            (Some(a), Some(b)) if a == b => {
                if let (Some(lm), Some(&fm)) = (masks.last_mut(), m.first()) {
                    *lm |= fm;
                }
                1
            }
            _ => 0,
        };
        ps.extend_from_slice(&p[skip..]);
        masks.extend_from_slice(&m[skip..]);
    }
    (ps, masks)
}

/// The input leaves' parents at one level.
enum Parents {
    /// A bit per place of the level in Morton order.
    Bits(Vec<u64>),
    /// Sorted and distinct.
    Sorted(Vec<Key>),
}

/// Sets bit `ix` of a bitmap.
#[inline]
fn set_bit(bits: &mut [u64], ix: u64) {
    bits[(ix >> 6) as usize] |= 1 << (ix & 63);
}

/// Bit `ix` of a bitmap.
#[inline]
fn has_bit(bits: &[u64], ix: u64) -> bool {
    bits[(ix >> 6) as usize] >> (ix & 63) & 1 != 0
}

/// Words of a bitmap over the 4^level places of a level.
fn level_words(level: u32) -> usize {
    (1u64 << (2 * level)).div_ceil(64) as usize
}

/// The level of the quadrants that split the leaves into parallel tasks: their parents at
/// levels ≥ `CUT + 3` fill whole words of a bitmap, apart from the other tasks'.
const CUT: u32 = 3;

/// What one task of [`leaf_parents_by_level`] hands back: (level, place) of the parents on
/// the dense levels below `CUT + 3`, and the parents on the sparse levels.
type TaskParents = (Vec<(usize, u64)>, Vec<Vec<Key>>);

/// Parents of the leaves, by the parents' level: a bitmap where it is small next to the
/// tree (at most two bytes per leaf, as every level of a board's tree), else sorted and
/// distinct. In parallel over the leaves of each level-`CUT` quadrant.
fn leaf_parents_by_level(leaves: &[Key], depth: usize) -> Vec<Parents> {
    let budget = leaves.len() / 4 + 1024;
    let mut bits: Vec<Option<Vec<u64>>> = (0..depth as u32)
        .map(|l| {
            (level_words(l) <= budget).then(|| {
                let mut b = Vec::new();
                reset(&mut b, level_words(l), 0u64);
                b
            })
        })
        .collect();
    // Task q takes the leaves from quadrant q's key to quadrant q + 1's (a coarser leaf sorts
    // just before the first quadrant it covers, so the first task starts at the first leaf).
    let quadrants = 1usize << (2 * CUT);
    let bounds: Vec<usize> = (0..=quadrants)
        .map(|q| match q {
            0 => 0,
            _ if q == quadrants => leaves.len(),
            _ => leaves.partition_point(|&k| k < Key::from_index_in_level(q as u64, CUT)),
        })
        .collect();
    let dense: Vec<bool> = bits.iter().map(Option::is_some).collect();
    // Each task's slice of every split bitmap (levels ≥ CUT + 3).
    let mut slices: Vec<Vec<Option<&mut [u64]>>> = (0..quadrants)
        .map(|_| (0..depth).map(|_| None).collect())
        .collect();
    for (l, b) in bits.iter_mut().enumerate() {
        if let Some(b) = b.as_mut().filter(|_| l as u32 >= CUT + 3) {
            for (q, part) in b.chunks_mut(level_words(l as u32) / quadrants).enumerate() {
                slices[q][l] = Some(part);
            }
        }
    }
    // Per task: the bits of the coarse dense levels, and the sparse levels' parents.
    let parts: Vec<TaskParents> = slices
        .into_par_iter()
        .enumerate()
        .map(|(q, mut slices)| {
            let (mut coarse, mut sorted) = (Vec::new(), vec![Vec::new(); depth]);
            for &k in &leaves[bounds[q]..bounds[q + 1]] {
                let l = k.level() as usize;
                if l == 0 {
                    continue;
                }
                let p = k.parent_unchecked();
                let ix = p.index_in_level();
                match &mut slices[l - 1] {
                    Some(part) => {
                        let local = ix - ((q * part.len() * 64) as u64);
                        set_bit(part, local);
                    }
                    None if dense[l - 1] => coarse.push((l - 1, ix)),
                    None => {
                        let v: &mut Vec<Key> = &mut sorted[l - 1];
                        if v.last() != Some(&p) {
                            v.push(p);
                        }
                    }
                }
            }
            (coarse, sorted)
        })
        .collect();
    let mut sorted: Vec<Vec<Key>> = vec![Vec::new(); depth];
    for (coarse, lists) in parts {
        for (l, ix) in coarse {
            if let Some(b) = &mut bits[l] {
                set_bit(b, ix);
            }
        }
        for (v, part) in sorted.iter_mut().zip(lists) {
            let skip = (v.last().is_some() && v.last() == part.first()) as usize;
            v.extend_from_slice(&part[skip..]);
        }
    }
    bits.into_iter()
        .zip(sorted)
        .map(|(b, v)| match b {
            Some(b) => Parents::Bits(b),
            None => Parents::Sorted(v),
        })
        .collect()
}

/// Where a level's nodes are looked up.
#[derive(Clone, Copy)]
enum Members<'a> {
    /// A bit per place of the level in Morton order.
    Bits(&'a [u64]),
    /// The sorted nodes.
    Sorted(&'a [Key]),
}

/// Words of a level's bitmap per parallel task.
const TASK: usize = 1 << 12;

/// Marks the places of `keys` (sorted, of one level) in `bits`, in parallel over word ranges.
fn mark_sorted(bits: &mut [u64], keys: &[Key]) {
    bits.par_chunks_mut(TASK).enumerate().for_each(|(t, part)| {
        let (lo, hi) = (
            (t * TASK * 64) as u64,
            ((t * TASK + part.len()) * 64) as u64,
        );
        let start = keys.partition_point(|k| k.index_in_level() < lo);
        for k in &keys[start..] {
            let ix = k.index_in_level();
            if ix >= hi {
                break;
            }
            set_bit(part, ix - lo);
        }
    });
}

/// The neighbours that `ps` (with their direction masks) need and that `members` lacks, in
/// the order found (duplicates possible). `ps` ⊆ `members`, sorted.
fn missing_neighbours(ps: &[Key], masks: &[u8], members: Members<'_>) -> Vec<Key> {
    const CHUNK: usize = 1 << 12;
    ps.par_chunks(CHUNK)
        .zip(masks.par_chunks(CHUNK))
        .flat_map_iter(|(ps, masks)| {
            let mut out = Vec::new();
            // With sorted nodes, one search cursor per direction: the neighbours of
            // consecutive parents in one direction are close in Morton order, so each gallop
            // is short.
            let mut hints = [0; 8];
            if let Members::Sorted(existing) = members {
                hints = [existing.partition_point(|&k| k < ps[0]); 8];
            }
            for (&p, &mask) in ps.iter().zip(masks) {
                for (bit, &d) in MASK_DIRS.iter().enumerate() {
                    if mask & (1 << bit) == 0 {
                        continue;
                    }
                    let Some(n) = p.neighbour(d) else { continue };
                    let found = match members {
                        Members::Bits(b) => has_bit(b, n.index_in_level()),
                        Members::Sorted(existing) => {
                            n >= existing[0] && {
                                hints[bit] = gallop(existing, hints[bit], n);
                                existing[hints[bit]] == n
                            }
                        }
                    };
                    if !found {
                        out.push(n);
                    }
                }
            }
            out
        })
        .collect()
}

/// Level `level`'s internal nodes, sorted: the parents of its leaf children (`leaves`), the
/// parents of the next level's internal nodes (`ps`, with the masks of the directions their
/// children need) and, below the root, the same-size neighbours those parents need. Returns
/// them with the count of the neighbours added and the peak bytes of transient buffers.
fn level_set(leaves: Parents, ps: &[Key], masks: &[u8], level: u32) -> (Vec<Key>, usize, usize) {
    match leaves {
        Parents::Bits(bits) => dense_level_set(bits, ps, masks, level),
        // A bitmap over the level's places where it takes at most two words per node (or is
        // tiny anyway): a lookup is then one load, and the union a scan.
        Parents::Sorted(leaves) if level_words(level) <= 2 * (leaves.len() + ps.len()) + 1024 => {
            let mut bits = Vec::new();
            reset(&mut bits, level_words(level), 0u64);
            mark_sorted(&mut bits, &leaves);
            dense_level_set(bits, ps, masks, level)
        }
        Parents::Sorted(leaves) => sparse_level_set(leaves, ps, masks, level),
    }
}

/// [`level_set`] on a bitmap, `bits`, that holds the leaves' parents already.
fn dense_level_set(
    mut bits: Vec<u64>,
    ps: &[Key],
    masks: &[u8],
    level: u32,
) -> (Vec<Key>, usize, usize) {
    mark_sorted(&mut bits, ps);
    let new = if level == 0 {
        Vec::new()
    } else {
        missing_neighbours(ps, masks, Members::Bits(&bits))
    };
    let mut added = 0;
    for n in &new {
        let ix = n.index_in_level();
        added += !has_bit(&bits, ix) as usize;
        set_bit(&mut bits, ix);
    }
    let set = keys_of(&bits, level);
    let transient = 8 * (bits.len() + new.capacity() + set.len()) + 9 * ps.len();
    (set, added, transient)
}

/// The nodes of a level's bitmap, in Morton order (in parallel: count, then write).
fn keys_of(bits: &[u64], level: u32) -> Vec<Key> {
    let items: Vec<(usize, &[u64])> = bits.chunks(TASK).enumerate().collect();
    let mut set = Vec::new();
    gather(&mut set, &items, Key::ROOT, |&(t, part), emit| {
        for (i, &w) in part.iter().enumerate() {
            let mut w = w;
            while w != 0 {
                let ix = ((t * TASK + i) * 64) as u64 + w.trailing_zeros() as u64;
                emit.push(Key::from_index_in_level(ix, level));
                w &= w - 1;
            }
        }
    });
    set
}

/// [`level_set`] by galloping searches in the sorted union, then a sort of the added nodes.
fn sparse_level_set(
    leaves: Vec<Key>,
    ps: &[Key],
    masks: &[u8],
    level: u32,
) -> (Vec<Key>, usize, usize) {
    let existing = union(&leaves, ps);
    let mut new = if level == 0 {
        Vec::new()
    } else {
        missing_neighbours(ps, masks, Members::Sorted(&existing))
    };
    new.par_sort_unstable();
    new.dedup();
    let transient = 8 * (leaves.len() + existing.capacity() + 2 * new.capacity()) + 9 * ps.len();
    let added = new.len();
    let set = if new.is_empty() {
        existing
    } else {
        union(&existing, &new)
    };
    (set, added, transient)
}

/// The internal-node sets of the balanced tree, `sets[m]` sorted, for levels `0..depth`.
fn internal_sets(tree: &LinearTree, kind: Balance, stats: &mut BalanceStats) -> Vec<Vec<Key>> {
    let depth = tree.depth() as usize;
    let mut from_leaves = leaf_parents_by_level(tree.leaves(), depth);
    let bytes = |p: &Parents| match p {
        Parents::Bits(b) => 8 * b.len(),
        Parents::Sorted(v) => 8 * v.len(),
    };
    let mut sets: Vec<Vec<Key>> = vec![Vec::new(); depth];
    // Bytes held in from_leaves and sets, for the transient-memory report.
    let mut held: usize = from_leaves.iter().map(bytes).sum();
    for m in (0..depth).rev() {
        let leaves = std::mem::replace(&mut from_leaves[m], Parents::Sorted(Vec::new()));
        held -= bytes(&leaves);
        let set = if m + 1 == depth {
            match leaves {
                Parents::Bits(bits) => keys_of(&bits, m as u32),
                Parents::Sorted(v) => v,
            }
        } else {
            let (ps, masks) = parents_with_masks(&sets[m + 1], kind);
            let (set, added, transient) = level_set(leaves, &ps, &masks, m as u32);
            stats.peak_transient_bytes = stats.peak_transient_bytes.max(held + transient);
            stats.peak_candidates = stats.peak_candidates.max(added);
            set
        };
        held += 8 * set.len();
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
            // The next internal node of the children's level not taken yet is the first at or
            // after q's first child: when it lies beyond q (or there is none, as below the
            // deepest set), the four children are leaves, written at once (most internal
            // nodes are such).
            let l = q.level() as usize + 1;
            let leaves = sets
                .get(l)
                .is_none_or(|s| s.get(cursors[l]).is_none_or(|&k| k > q.last_cell()));
            if leaves {
                for (i, o) in out[n..n + 4].iter_mut().enumerate() {
                    *o = q.child_unchecked(i as u32);
                }
                n += 4;
            } else {
                for i in (0..4).rev() {
                    stack.push(q.child_unchecked(i));
                }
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

/// Streams out the leaves of the tree whose internal nodes are `sets` into `out`.
fn leaves_from_sets(sets: &[Vec<Key>], out: &mut Vec<Key>) {
    // Cut the tree at a level with enough subtrees to keep both cores busy: one per thousand
    // leaves or so, at most 4^5 (each costs a few searches per level, which on a small board
    // were most of the walk).
    let cut = ((count_leaves(sets, Key::ROOT) / 1024).max(1).ilog2() / 2).min(5);
    let mut tasks = Vec::new();
    let mut stack = vec![Key::ROOT];
    while let Some(q) = stack.pop() {
        let l = q.level() as usize;
        let internal = l < sets.len() && sets[l].binary_search(&q).is_ok();
        if internal && q.level() < cut {
            for i in (0..4).rev() {
                stack.push(q.child_unchecked(i));
            }
        } else {
            tasks.push(q);
        }
    }
    let counts: Vec<usize> = tasks.par_iter().map(|&t| count_leaves(sets, t)).collect();
    reset(out, counts.iter().sum(), Key::ROOT);
    tasks
        .par_iter()
        .zip(split_slices(out, &counts))
        .for_each(|(&t, s)| emit_subtree(sets, t, s));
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
        self.balance_into(kind, Vec::new())
    }

    /// [`LinearTree::balance_with_stats`], the leaves written into `buf` (cleared first),
    /// whose allocation is reused where it is large enough.
    pub(crate) fn balance_into(
        &self,
        kind: Balance,
        mut buf: Vec<Key>,
    ) -> (LinearTree, BalanceStats) {
        let mut stats = BalanceStats::default();
        if self.depth() <= 1 {
            buf.clear();
            buf.extend_from_slice(self.leaves());
        } else {
            let sets = internal_sets(self, kind, &mut stats);
            leaves_from_sets(&sets, &mut buf);
        }
        (
            // Balance splits a leaf only for a neighbour two levels finer: none gets deeper.
            LinearTree::from_sorted_unchecked(self.size_log2(), buf, self.depth()),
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
