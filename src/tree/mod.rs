//! The linear quadtree: a sorted array of leaf keys, with lookup and neighbour search.

mod balance;
mod build;

pub use balance::{Balance, BalanceStats};
pub use build::PointTree;

use rayon::prelude::*;
use smallvec::SmallVec;

use crate::error::Error;
use crate::key::{Dir, Key, MAX_LEVEL};

/// A linear (pointerless) quadtree: the Morton-sorted keys of its leaves.
///
/// Invariants (checked by [`LinearTree::validate`]): the keys are strictly increasing, their
/// quadrants have disjoint interiors and together tile Q. So the tree costs 8 bytes per leaf,
/// and every query is arithmetic on keys plus a binary search.
///
/// `size_log2` is D, where U = 2^D: it only fixes how grid coordinates map to keys (a grid unit
/// is `2^(MAX_LEVEL - D)` key units), so polygon trees have their unit squares at level D.
///
/// ```
/// use mortonmesh::{Key, LinearTree};
/// let t = LinearTree::root(3).unwrap();
/// assert_eq!(t.leaves(), &[Key::ROOT]);
/// assert!(t.validate().is_ok());
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinearTree {
    size_log2: u32,
    leaves: Vec<Key>,
    /// The deepest leaf level, kept beside the leaves: the balance and the mesh ask for it, and
    /// a scan of the keys for it cost three passes over them per pipeline run.
    depth: u32,
}

/// The deepest level among `leaves` (0 for none).
fn deepest(leaves: &[Key]) -> u32 {
    leaves.iter().map(|k| k.level()).max().unwrap_or(0)
}

/// Index of the last key `<= cell` in a sorted slice whose first key is `<= cell`, searching
/// outward from `hint` (galloping): neighbours are usually near in Morton order, so this costs
/// O(log distance) and stays in cache.
#[inline]
pub(crate) fn gallop(leaves: &[Key], hint: usize, cell: Key) -> usize {
    let n = leaves.len();
    let hint = hint.min(n - 1);
    if leaves[hint] <= cell {
        let mut lo = hint;
        let mut step = 1;
        while lo + step < n && leaves[lo + step] <= cell {
            lo += step;
            step *= 2;
        }
        let hi = (lo + step).min(n);
        lo + leaves[lo..hi].partition_point(|&k| k <= cell) - 1
    } else {
        let mut hi = hint; // leaves[hi] > cell
        let mut step = 1;
        while hi >= step && leaves[hi - step] > cell {
            hi -= step;
            step *= 2;
        }
        let lo = hi.saturating_sub(step);
        lo + leaves[lo..hi].partition_point(|&k| k <= cell) - 1
    }
}

/// [`gallop`] for a cell after `leaves[from]`, which is usually held by one of the next few
/// leaves: those are counted without a branch (the neighbours' links are mostly that short, and
/// a galloping search's branches are what costs there). Most of the rest lie within the next
/// few dozen, searched by a binary search of fixed length, whose loop has no branch to
/// mispredict but its end (1e7 board, one thread: the links pass 0.95 of its time with a
/// gallop past the first eight; windows of 16, 64 and 128 gained less). Further on, it
/// gallops over `samples` (those of `leaves`, see [`samples`], or none).
#[inline(always)]
pub(crate) fn gallop_forward(leaves: &[Key], samples: &[Key], from: usize, cell: Key) -> usize {
    const NEAR: usize = 8;
    const MID: usize = 32;
    match leaves.get(from + NEAR) {
        Some(&k) if k > cell => {
            let near = &leaves[from + 1..from + NEAR];
            from + near.iter().map(|&k| (k <= cell) as usize).sum::<usize>()
        }
        _ => match leaves.get(from + MID) {
            // leaves[from + NEAR] <= cell < leaves[from + MID]
            Some(&k) if k > cell => {
                let mid = &leaves[from + NEAR + 1..from + MID];
                from + NEAR + mid.partition_point(|&k| k <= cell)
            }
            _ if !samples.is_empty() && leaves[from] <= cell => {
                gallop_samples(leaves, samples, from, cell)
            }
            _ => gallop(leaves, from, cell),
        },
    }
}

/// The last index at or after `from` whose key is `<= cell`, for `leaves[from] <= cell`: a
/// gallop over the samples from `from`'s, then a binary search between two samples. Not
/// inlined: it is rare, and inlined it made the links' loop 10 instructions a leaf longer.
#[inline(never)]
fn gallop_samples(leaves: &[Key], samples: &[Key], from: usize, cell: Key) -> usize {
    // samples[s] = leaves[s * SAMPLE] <= leaves[from] <= cell.
    let s = gallop(samples, from / SAMPLE, cell);
    let lo = (s * SAMPLE).max(from);
    let hi = ((s + 1) * SAMPLE).min(leaves.len());
    lo + leaves[lo..hi].partition_point(|&k| k <= cell) - 1
}

/// Every [`SAMPLE`]-th key of a sorted slice, for [`gallop_forward`].
pub(crate) fn samples(keys: &[Key]) -> Vec<Key> {
    let n = keys.len().div_ceil(SAMPLE);
    // In parallel where that pays: each sample is a cache line of its own.
    if n < 1 << 12 {
        return keys.iter().step_by(SAMPLE).copied().collect();
    }
    (0..n).into_par_iter().map(|s| keys[s * SAMPLE]).collect()
}

/// The spacing of [`samples`]. A search past the windows of [`gallop_forward`] gallops over
/// the samples (1.2 MB for ten million leaves, mostly in cache), then binary-searches the run
/// of keys between two: a gallop over the keys themselves probes about twice as often far from
/// `from`, each probe a cache miss (1e7 board, one thread: the links pass 0.85 of its time; 32
/// and 128 did no better).
pub(crate) const SAMPLE: usize = 64;

/// The first index at or after `from` whose key is not below `key`, in a sorted slice whose
/// keys before `from` all are: galloping forward from `from`, O(log distance).
#[inline]
pub(crate) fn lower_bound_from(keys: &[Key], from: usize, key: Key) -> usize {
    let n = keys.len();
    let (mut lo, mut step) = (from, 1);
    // keys[..lo] are below `key`.
    while lo + step <= n && keys[lo + step - 1] < key {
        lo += step;
        step *= 2;
    }
    let hi = (lo + step).min(n);
    lo + keys[lo..hi].partition_point(|&k| k < key)
}

/// Children of a quadrant touching the side (or corner) that faces direction `d`, in Morton
/// order: the W side holds children SW and NW, and so on.
const fn facing_children(d: Dir) -> &'static [u32] {
    match d {
        Dir::W => &[0, 2],
        Dir::E => &[1, 3],
        Dir::S => &[0, 1],
        Dir::N => &[2, 3],
        Dir::SW => &[0],
        Dir::SE => &[1],
        Dir::NW => &[2],
        Dir::NE => &[3],
    }
}

/// The side neighbours of every leaf, in compressed rows (see [`LinearTree::side_neighbours`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SideNeighbours {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

impl SideNeighbours {
    /// The leaves across `side` (one of [`Dir::SIDES`]) of leaf `leaf`, in Morton order.
    pub fn get(&self, leaf: usize, side: Dir) -> &[u32] {
        let s = match side {
            Dir::N => 0,
            Dir::S => 1,
            Dir::E => 2,
            Dir::W => 3,
            _ => return &[],
        };
        let r = 4 * leaf + s;
        &self.indices[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// Total number of (leaf, neighbour) pairs.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// True if no leaf has a side neighbour (a single-leaf tree).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

impl LinearTree {
    /// The one-leaf tree of Q = [0, 2^size_log2]².
    pub fn root(size_log2: u32) -> Result<LinearTree, Error> {
        if size_log2 > MAX_LEVEL {
            return Err(Error::DomainTooDeep {
                size_log2,
                max: MAX_LEVEL,
            });
        }
        Ok(LinearTree {
            size_log2,
            leaves: vec![Key::ROOT],
            depth: 0,
        })
    }

    /// A tree from leaf keys, checked with [`LinearTree::validate`].
    pub fn from_leaves(size_log2: u32, leaves: Vec<Key>) -> Result<LinearTree, Error> {
        let t = LinearTree::root(size_log2)?;
        let depth = deepest(&leaves);
        let t = LinearTree { leaves, depth, ..t };
        t.validate()?;
        Ok(t)
    }

    /// A tree from leaves the caller knows to be valid, whose deepest level it knows too.
    pub(crate) fn from_sorted_unchecked(
        size_log2: u32,
        leaves: Vec<Key>,
        depth: u32,
    ) -> LinearTree {
        debug_assert_eq!(depth, deepest(&leaves));
        let t = LinearTree {
            size_log2,
            leaves,
            depth,
        };
        debug_assert!(t.validate().is_ok());
        t
    }

    /// [`LinearTree::from_sorted_unchecked`], its deepest level found by a scan.
    pub(crate) fn from_sorted_scanned(size_log2: u32, leaves: Vec<Key>) -> LinearTree {
        let depth = deepest(&leaves);
        LinearTree::from_sorted_unchecked(size_log2, leaves, depth)
    }

    /// D, where U = 2^D.
    pub fn size_log2(&self) -> u32 {
        self.size_log2
    }

    /// The leaves in Morton order.
    pub fn leaves(&self) -> &[Key] {
        &self.leaves
    }

    /// The leaves, by value.
    pub fn into_leaves(self) -> Vec<Key> {
        self.leaves
    }

    /// Number of leaves.
    pub fn len(&self) -> usize {
        self.leaves.len()
    }

    /// Always false: a tree has at least one leaf.
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }

    /// The deepest leaf level.
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Checks the invariants: sorted, disjoint, complete.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |s: String| Err(Error::InvalidTree(s));
        if self.leaves.is_empty() {
            return bad("no leaves".into());
        }
        let mut next = 0u64; // Morton index of the first cell not yet covered
        for (i, k) in self.leaves.iter().enumerate() {
            if Key::from_raw(k.raw()).is_none() {
                return bad(format!("leaf {i} is not a valid key"));
            }
            let first = k.first_cell().morton();
            if first != next {
                return bad(format!(
                    "leaf {i} {k:?} starts at cell {first}, expected {next} (overlap, gap or disorder)"
                ));
            }
            next = k.last_cell().morton() + 1;
        }
        if next != 1u64 << (2 * MAX_LEVEL) {
            return bad("the leaves do not reach the end of Q".into());
        }
        Ok(())
    }

    /// Index of the leaf whose quadrant contains the first cell of `k` (so, the leaf containing
    /// `k` if there is one; otherwise the first leaf inside `k`).
    #[inline]
    pub fn leaf_at(&self, k: Key) -> usize {
        self.leaves.partition_point(|&l| l <= k.first_cell()) - 1
    }

    /// Like [`LinearTree::leaf_at`], searching outward from leaf `hint` (galloping), which is
    /// fast when the answer is near the hint in Morton order.
    #[inline]
    pub fn leaf_at_from(&self, hint: usize, k: Key) -> usize {
        gallop(&self.leaves, hint, k.first_cell())
    }

    /// Index of the leaf equal to `k`, if `k` is a leaf.
    pub fn find(&self, k: Key) -> Option<usize> {
        self.leaves.binary_search(&k).ok()
    }

    /// Index of the leaf that contains quadrant `k`, if one does (`k` itself or an ancestor).
    pub fn leaf_containing(&self, k: Key) -> Option<usize> {
        let i = self.leaf_at(k);
        (self.leaves[i].level() <= k.level()).then_some(i)
    }

    /// The leaf holding the point `(x, y)` of Q (real coordinates, `0..=U`), with the book's tie
    /// rule: a point on a splitting line belongs to the west / south side.
    pub fn locate_point(&self, x: f64, y: f64) -> Option<usize> {
        let c = point_cell(x, y, self.size_log2)?;
        Some(self.leaf_at(c))
    }

    /// The book's neighbour query in linear form, for leaf `leaf` and direction `d`:
    /// empty at the border of Q; the single leaf covering the same-size neighbour square if
    /// that leaf is as large or larger; otherwise the leaves inside that square that touch the
    /// shared side (or corner), in Morton order.
    pub fn neighbours(&self, leaf: usize, d: Dir) -> SmallVec<[usize; 4]> {
        let mut out = SmallVec::new();
        self.neighbours_into(leaf, d, |j| out.push(j));
        out
    }

    #[inline]
    fn neighbours_into(&self, leaf: usize, d: Dir, mut emit: impl FnMut(usize)) {
        let q = self.leaves[leaf];
        let Some(n) = q.neighbour(d) else { return };
        let j = self.leaf_at_from(leaf, n);
        if self.leaves[j].level() <= n.level() {
            emit(j);
            return;
        }
        // n is subdivided: descend into the children facing q, with an explicit stack.
        let facing = facing_children(d.opposite());
        let mut stack: SmallVec<[Key; 32]> = SmallVec::new();
        stack.extend(facing.iter().rev().map(|&c| n.child_unchecked(c)));
        let mut hint = j;
        while let Some(c) = stack.pop() {
            let i = self.leaf_at_from(hint, c);
            hint = i;
            if self.leaves[i].level() <= c.level() {
                emit(i);
            } else {
                stack.extend(facing.iter().rev().map(|&cc| c.child_unchecked(cc)));
            }
        }
    }

    /// All side neighbours of all leaves in one parallel pass, as compressed rows: for leaf `i`
    /// and side `s`, [`SideNeighbours::get`] gives what [`LinearTree::neighbours`] gives.
    pub fn side_neighbours(&self) -> SideNeighbours {
        const CHUNK: usize = 1 << 12;
        let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..self.leaves.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(self.leaves.len());
                let mut counts = Vec::with_capacity(4 * range.len());
                let mut idx = Vec::with_capacity(4 * range.len());
                for i in range {
                    for d in Dir::SIDES {
                        let before = idx.len();
                        self.neighbours_into(i, d, |j| idx.push(j as u32));
                        counts.push((idx.len() - before) as u32);
                    }
                }
                (counts, idx)
            })
            .collect();
        let total: usize = parts.iter().map(|p| p.1.len()).sum();
        let mut offsets = Vec::with_capacity(4 * self.leaves.len() + 1);
        let mut indices = Vec::with_capacity(total);
        offsets.push(0u32);
        for (counts, idx) in parts {
            let mut acc = *offsets.last().unwrap_or(&0);
            for c in counts {
                acc += c;
                offsets.push(acc);
            }
            indices.extend_from_slice(&idx);
        }
        SideNeighbours { offsets, indices }
    }
}

/// The finest cell holding the real point `(x, y)` of Q = [0, 2^size_log2]² under the book's
/// tie rule (closed on the west / south: a cell spans `(a, b]`, the first one `[0, b]`).
pub(crate) fn point_cell(x: f64, y: f64, size_log2: u32) -> Option<Key> {
    let u = (1u64 << size_log2) as f64;
    if !(x >= 0.0 && x <= u && y >= 0.0 && y <= u) {
        return None;
    }
    // Scaling by a power of two is exact; so are ceil and the conversion.
    let scale = (1u64 << (MAX_LEVEL - size_log2)) as f64;
    let idx = |v: f64| ((v * scale).ceil() as u64).saturating_sub(1) as u32;
    Some(Key::from_xy(idx(x), idx(y), MAX_LEVEL))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(level: u32) -> LinearTree {
        let mut v = vec![Key::ROOT];
        for _ in 0..level {
            v = v.iter().flat_map(|k| k.children().unwrap()).collect();
        }
        LinearTree::from_leaves(level, v).unwrap()
    }

    #[test]
    fn validate_catches_gap_overlap_order() {
        let t = uniform(1);
        assert!(t.validate().is_ok());
        let mut l = t.leaves().to_vec();
        l.swap(0, 1);
        assert!(LinearTree::from_leaves(1, l).is_err());
        let mut l = t.leaves().to_vec();
        l.pop();
        assert!(LinearTree::from_leaves(1, l).is_err());
        let mut l = t.leaves().to_vec();
        l.insert(0, Key::ROOT);
        assert!(LinearTree::from_leaves(1, l).is_err());
        assert!(LinearTree::from_leaves(1, vec![]).is_err());
    }

    #[test]
    fn point_tie_rule_goes_west_south() {
        let t = uniform(1); // U = 2, split at 1
        assert_eq!(t.locate_point(1.0, 1.0), Some(0)); // SW
        assert_eq!(t.locate_point(1.5, 1.0), Some(1)); // SE
        assert_eq!(t.locate_point(1.0, 1.5), Some(2)); // NW
        assert_eq!(t.locate_point(0.0, 0.0), Some(0));
        assert_eq!(t.locate_point(2.0, 2.0), Some(3));
        assert_eq!(t.locate_point(2.5, 2.0), None);
        assert_eq!(t.locate_point(f64::NAN, 0.0), None);
    }

    #[test]
    fn neighbours_uniform() {
        let t = uniform(2);
        // Leaf at grid (1,1): Morton index 3.
        let i = t
            .find(Key::new(1 << (MAX_LEVEL - 2), 1 << (MAX_LEVEL - 2), 2).unwrap())
            .unwrap();
        assert_eq!(i, 3);
        assert_eq!(t.neighbours(i, Dir::E).as_slice(), &[6]);
        assert_eq!(t.neighbours(i, Dir::N).as_slice(), &[9]);
        assert_eq!(t.neighbours(i, Dir::NE).as_slice(), &[12]);
        assert_eq!(t.neighbours(0, Dir::W).as_slice(), &[] as &[usize]);
        let sn = t.side_neighbours();
        assert_eq!(sn.get(i, Dir::E), &[6]);
        assert_eq!(sn.len(), 2 * 2 * 4 * 3);
    }

    #[test]
    fn neighbours_into_subdivided_square() {
        // Root split once, then the SE quadrant split twice more near its west side.
        let q = Key::ROOT.children().unwrap();
        let se = q[1].children().unwrap();
        let mut leaves = vec![q[0]];
        leaves.extend(se[0].children().unwrap());
        leaves.extend(&se[1..]);
        leaves.extend(&q[2..]);
        let t = LinearTree::from_leaves(3, leaves).unwrap();
        // East of the SW quadrant: the leaves of SE touching its west side, in Morton order.
        let got: Vec<Key> = t
            .neighbours(0, Dir::E)
            .iter()
            .map(|&j| t.leaves()[j])
            .collect();
        let c = se[0].children().unwrap();
        assert_eq!(got, vec![c[0], c[2], se[2]]);
        // North-east corner of SW: the single child of SE touching it.
        let got: Vec<Key> = t
            .neighbours(0, Dir::SE)
            .iter()
            .map(|&j| t.leaves()[j])
            .collect();
        assert!(got.is_empty());
        let ne: Vec<Key> = t
            .neighbours(0, Dir::NE)
            .iter()
            .map(|&j| t.leaves()[j])
            .collect();
        assert_eq!(ne, vec![q[3]]);
        // From a small leaf, west: the larger leaf.
        let i = t.find(c[0]).unwrap();
        assert_eq!(t.neighbours(i, Dir::W).as_slice(), &[0]);
    }

    #[test]
    fn the_sampled_search_agrees_with_a_plain_binary_search() {
        // 1024 leaves, 16 samples: holders up to 15 samples on, and at either end of a run.
        let t = uniform(5);
        let leaves = t.leaves();
        let samples = samples(leaves);
        assert_eq!(samples.len(), leaves.len() / SAMPLE);
        for from in (0..leaves.len()).step_by(7) {
            for &cell in leaves[from..].iter().step_by(3) {
                let cell = cell.first_cell();
                let want = leaves.partition_point(|&k| k <= cell) - 1;
                assert_eq!(gallop_forward(leaves, &samples, from, cell), want);
            }
        }
    }

    #[test]
    fn the_searches_agree_with_a_plain_binary_search() {
        // Leaves of a uniform tree of level 3, with every cell of level 3 as target: holders
        // from the next leaf to the last (63 on), so each of gallop_forward's three windows.
        let t = uniform(3);
        let leaves = t.leaves();
        for from in 0..leaves.len() {
            for &cell in &leaves[from..] {
                let cell = cell.first_cell();
                let want = leaves.partition_point(|&k| k <= cell) - 1;
                assert_eq!(gallop(leaves, from, cell), want);
                assert_eq!(gallop_forward(leaves, &[], from, cell), want);
                let lower = leaves.partition_point(|&k| k < cell);
                assert_eq!(lower_bound_from(leaves, from.min(lower), cell), lower);
            }
        }
    }
}
