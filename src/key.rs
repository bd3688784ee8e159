//! Morton keys: every bit trick of the crate lives here.
//!
//! A [`Key`] names one quadrant of Q = \[0,U\]² by its lower-left corner and its level. The
//! corner is stored at the finest resolution the type supports, [`MAX_LEVEL`], so that keys of
//! every level share one coordinate system (as in p4est): a quadrant at level `l` has side
//! `1 << (MAX_LEVEL - l)` key units, whatever U is.
//!
//! Layout of the `u64` (bit 63 is always zero):
//!
//! ```text
//!  62 ........................................... 5   4 ... 0
//! [ y28 x28 y27 x27 ...................... y0 x0 ] [ level  ]
//! ```
//!
//! x supplies the lower bit of each interleaved pair and y the upper, so integer order is Morton
//! (Z) order with children SW, SE, NW, NE, and an ancestor sorts just before its first descendant.
//! Neighbour keys come from dilated-integer arithmetic on the interleaved bits (Schrack 1992):
//! adding the dilated side to the x bits, with the y bits masked to ones so the carry jumps over
//! them, moves a quadrant one step east, without decoding it.

use std::fmt;

/// The deepest level a key can express: a level-29 quadrant is 1/2^29 of the domain's side.
///
/// 2 × 29 interleaved bits plus 5 level bits fill 63 bits of a `u64`.
pub const MAX_LEVEL: u32 = 29;

const LEVEL_BITS: u32 = 5;
const LEVEL_MASK: u64 = (1 << LEVEL_BITS) - 1;
/// The x bits of the interleaved part, in key position.
const X_MASK: u64 = dilate((1 << MAX_LEVEL) - 1) << LEVEL_BITS;
/// The y bits of the interleaved part, in key position.
const Y_MASK: u64 = X_MASK << 1;
const MORTON_MASK: u64 = X_MASK | Y_MASK;

/// One of the eight compass directions around a quadrant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dir {
    /// +y
    N,
    /// -y
    S,
    /// +x
    E,
    /// -x
    W,
    /// +x +y
    NE,
    /// -x +y
    NW,
    /// +x -y
    SE,
    /// -x -y
    SW,
}

impl Dir {
    /// All eight directions: the four sides first, then the four corners.
    pub const ALL: [Dir; 8] = [
        Dir::N,
        Dir::S,
        Dir::E,
        Dir::W,
        Dir::NE,
        Dir::NW,
        Dir::SE,
        Dir::SW,
    ];
    /// The four side directions.
    pub const SIDES: [Dir; 4] = [Dir::N, Dir::S, Dir::E, Dir::W];

    /// The step of this direction as `(dx, dy)`, each in -1..=1.
    pub const fn delta(self) -> (i32, i32) {
        match self {
            Dir::N => (0, 1),
            Dir::S => (0, -1),
            Dir::E => (1, 0),
            Dir::W => (-1, 0),
            Dir::NE => (1, 1),
            Dir::NW => (-1, 1),
            Dir::SE => (1, -1),
            Dir::SW => (-1, -1),
        }
    }

    /// The direction with step `(dx, dy)`; `None` for `(0, 0)` or steps outside -1..=1.
    pub const fn from_delta(dx: i32, dy: i32) -> Option<Dir> {
        Some(match (dx, dy) {
            (0, 1) => Dir::N,
            (0, -1) => Dir::S,
            (1, 0) => Dir::E,
            (-1, 0) => Dir::W,
            (1, 1) => Dir::NE,
            (-1, 1) => Dir::NW,
            (1, -1) => Dir::SE,
            (-1, -1) => Dir::SW,
            _ => return None,
        })
    }

    /// The opposite direction.
    pub const fn opposite(self) -> Dir {
        match self {
            Dir::N => Dir::S,
            Dir::S => Dir::N,
            Dir::E => Dir::W,
            Dir::W => Dir::E,
            Dir::NE => Dir::SW,
            Dir::NW => Dir::SE,
            Dir::SE => Dir::NW,
            Dir::SW => Dir::NE,
        }
    }

    /// True for N, S, E, W.
    pub const fn is_side(self) -> bool {
        matches!(self, Dir::N | Dir::S | Dir::E | Dir::W)
    }
}

/// A quadrant of Q: lower-left corner and level, packed so that `u64` order is Morton order.
///
/// Invariants: `level() <= MAX_LEVEL`, and the corner is a multiple of the side
/// (`x() % side() == 0`, likewise y), so every key names a real quadrant of the quadtree.
/// Keys of disjoint quadrants sort in Z order; an ancestor sorts before all its descendants.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Key(u64);

// SAFETY: a key is one `u64`. (A given-back key reads as some other key, or none a tree
// holds: it is written again before it is read.)
#[allow(unsafe_code)]
unsafe impl crate::pages::AnyBits for Key {}

/// Spreads the low 32 bits of `v` to the even bit positions of a `u64`.
#[inline]
pub(crate) const fn dilate(v: u32) -> u64 {
    let mut x = v as u64;
    x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

/// A grid coordinate with its bits spread as [`dilate`] spreads them, stepped by one without
/// spreading it again: the records of a ring's edges take a cell a unit step on each time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dilated(u64);

impl Dilated {
    const EVEN: u64 = 0x5555_5555_5555_5555;

    /// `v`, spread.
    #[inline]
    pub(crate) const fn new(v: u32) -> Dilated {
        Dilated(dilate(v))
    }

    /// v + 1: the odd bits set, so that the carry runs through them.
    #[inline]
    pub(crate) const fn inc(self) -> Dilated {
        Dilated((self.0 | !Self::EVEN).wrapping_add(1) & Self::EVEN)
    }

    /// v - 1, for v > 0: the borrow runs through the odd bits, which are clear.
    #[inline]
    pub(crate) const fn dec(self) -> Dilated {
        Dilated(self.0.wrapping_sub(1) & Self::EVEN)
    }

    /// v + s for a unit step `s` (-1, 0 or 1).
    #[inline]
    pub(crate) const fn step(self, s: i64) -> Dilated {
        match s {
            1 => self.inc(),
            -1 => self.dec(),
            _ => self,
        }
    }
}

/// Gathers the even bit positions of `v` into a `u32` (the inverse of [`dilate`]).
#[inline]
pub(crate) const fn undilate(v: u64) -> u32 {
    let mut x = v & 0x5555_5555_5555_5555;
    x = (x | (x >> 1)) & 0x3333_3333_3333_3333;
    x = (x | (x >> 2)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x >> 4)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x >> 8)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x >> 16)) & 0x0000_0000_FFFF_FFFF;
    x as u32
}

/// The number of key units along the side of a quadrant at `level`.
#[inline]
pub const fn side_at(level: u32) -> u32 {
    1 << (MAX_LEVEL - level)
}

impl Key {
    /// The root quadrant, Q itself.
    pub const ROOT: Key = Key(0);

    /// The quadrant with lower-left corner `(x, y)` (key units) at `level`.
    ///
    /// Returns `None` if `level > MAX_LEVEL`, a coordinate is outside `0..2^MAX_LEVEL`, or the
    /// corner is not aligned to the quadrant's side.
    pub fn new(x: u32, y: u32, level: u32) -> Option<Key> {
        if level > MAX_LEVEL || x >= 1 << MAX_LEVEL || y >= 1 << MAX_LEVEL {
            return None;
        }
        let s = side_at(level) - 1;
        if x & s != 0 || y & s != 0 {
            return None;
        }
        Some(Key::from_xy(x, y, level))
    }

    /// Like [`Key::new`] without the checks; the caller guarantees the invariants.
    #[inline]
    pub(crate) const fn from_xy(x: u32, y: u32, level: u32) -> Key {
        Key(((dilate(x) | (dilate(y) << 1)) << LEVEL_BITS) | level as u64)
    }

    /// [`Key::from_xy`] of the grid point `(x, y)` (spread) scaled to key units by `shift`
    /// bits; the caller guarantees the invariants.
    #[inline]
    pub(crate) const fn from_dilated(x: Dilated, y: Dilated, shift: u32, level: u32) -> Key {
        Key(((x.0 | y.0 << 1) << (2 * shift + LEVEL_BITS)) | level as u64)
    }

    /// The key whose raw `u64` is `raw`, if it satisfies the type's invariants.
    pub fn from_raw(raw: u64) -> Option<Key> {
        let k = Key(raw);
        if raw & !(MORTON_MASK | LEVEL_MASK) != 0 || k.level() > MAX_LEVEL {
            return None;
        }
        if k.morton() & (k.subtree_span() - 1) != 0 {
            return None;
        }
        Some(k)
    }

    /// The raw `u64`; its order is Morton order.
    #[inline]
    pub const fn raw(self) -> u64 {
        self.0
    }

    /// The level: 0 for Q, [`MAX_LEVEL`] for the finest quadrants.
    #[inline]
    pub const fn level(self) -> u32 {
        (self.0 & LEVEL_MASK) as u32
    }

    /// x of the lower-left corner, in key units.
    #[inline]
    pub const fn x(self) -> u32 {
        undilate(self.0 >> LEVEL_BITS)
    }

    /// y of the lower-left corner, in key units.
    #[inline]
    pub const fn y(self) -> u32 {
        undilate(self.0 >> (LEVEL_BITS + 1))
    }

    /// Side length in key units.
    #[inline]
    pub const fn side(self) -> u32 {
        side_at(self.level())
    }

    /// The interleaved coordinate bits, right-aligned (the Morton index of the corner cell).
    #[inline]
    pub const fn morton(self) -> u64 {
        self.0 >> LEVEL_BITS
    }

    /// The quadrant's place among the 4^level quadrants of its level, in Morton order.
    #[inline]
    pub(crate) const fn index_in_level(self) -> u64 {
        self.morton() >> (2 * (MAX_LEVEL - self.level()))
    }

    /// The quadrant at place `index` (< 4^level) of `level` in Morton order: the inverse of
    /// [`Key::index_in_level`].
    #[inline]
    pub(crate) const fn from_index_in_level(index: u64, level: u32) -> Key {
        Key((index << (2 * (MAX_LEVEL - level) + LEVEL_BITS)) | level as u64)
    }

    /// The key as an integer with its level bits replaced by `tag` (< 32): for keys of one
    /// level, the order of these integers is that of (key, tag).
    #[inline]
    pub(crate) const fn tagged(self, tag: u8) -> u64 {
        (self.0 & !LEVEL_MASK) | tag as u64
    }

    /// The key and the tag of [`Key::tagged`], for a key at `level`.
    #[inline]
    pub(crate) const fn untagged(t: u64, level: u32) -> (Key, u8) {
        (
            Key((t & !LEVEL_MASK) | level as u64),
            (t & LEVEL_MASK) as u8,
        )
    }

    /// Whether two integers of [`Key::tagged`] hold the same key (their tags aside).
    #[inline]
    pub(crate) const fn same_untagged(a: u64, b: u64) -> bool {
        (a ^ b) & !LEVEL_MASK == 0
    }

    /// How many finest-level cells the quadrant spans (4^(MAX_LEVEL - level)).
    #[inline]
    const fn subtree_span(self) -> u64 {
        1u64 << (2 * (MAX_LEVEL - self.level()))
    }

    /// The child digit's bit position for a quadrant at `level`, in key position.
    #[inline]
    const fn digit_shift(level: u32) -> u32 {
        LEVEL_BITS + 2 * (MAX_LEVEL - level)
    }

    /// The parent; `None` for the root.
    #[inline]
    pub const fn parent(self) -> Option<Key> {
        let l = self.level();
        if l == 0 {
            return None;
        }
        Some(self.parent_unchecked())
    }

    /// The parent of a non-root key.
    #[inline]
    pub(crate) const fn parent_unchecked(self) -> Key {
        let l = self.level();
        let cleared = self.0 & !(3u64 << Self::digit_shift(l)) & !LEVEL_MASK;
        Key(cleared | (l as u64 - 1))
    }

    /// Which child of its parent this is, in Morton order: 0 = SW, 1 = SE, 2 = NW, 3 = NE.
    /// The root answers 0.
    #[inline]
    pub const fn child_index(self) -> u32 {
        let l = self.level();
        if l == 0 {
            return 0;
        }
        ((self.0 >> Self::digit_shift(l)) & 3) as u32
    }

    /// Child `i` in Morton order (0 = SW, 1 = SE, 2 = NW, 3 = NE); `None` at [`MAX_LEVEL`].
    #[inline]
    pub const fn child(self, i: u32) -> Option<Key> {
        let l = self.level();
        if l >= MAX_LEVEL {
            return None;
        }
        Some(self.child_unchecked(i))
    }

    /// Child `i & 3` of a key above the finest level.
    #[inline]
    pub(crate) const fn child_unchecked(self, i: u32) -> Key {
        let l = self.level() + 1;
        Key((self.0 & !LEVEL_MASK) | (((i & 3) as u64) << Self::digit_shift(l)) | l as u64)
    }

    /// Sibling `i` in Morton order (0 = SW, 1 = SE, 2 = NW, 3 = NE) of a non-root key.
    #[inline]
    pub(crate) const fn sibling_unchecked(self, i: u32) -> Key {
        let shift = Self::digit_shift(self.level());
        Key((self.0 & !(3 << shift)) | (((i & 3) as u64) << shift))
    }

    /// The four children in Morton order (SW, SE, NW, NE); `None` at [`MAX_LEVEL`].
    pub fn children(self) -> Option<[Key; 4]> {
        if self.level() >= MAX_LEVEL {
            return None;
        }
        Some([0, 1, 2, 3].map(|i| self.child_unchecked(i)))
    }

    /// The ancestor at `level` (the key itself if `level == self.level()`); `None` if deeper.
    #[inline]
    pub const fn ancestor(self, level: u32) -> Option<Key> {
        if level > self.level() {
            return None;
        }
        Some(self.ancestor_unchecked(level))
    }

    /// The level of the deepest quadrant holding both keys' corner cells (at most the
    /// shallower key's level when one holds the other).
    #[inline]
    pub(crate) const fn common_level(self, other: Key) -> u32 {
        let same = (self.morton() ^ other.morton()).leading_zeros() - (64 - 2 * MAX_LEVEL);
        let l = same / 2;
        let (a, b) = (self.level(), other.level());
        let min = if a < b { a } else { b };
        if l < min {
            l
        } else {
            min
        }
    }

    #[inline]
    pub(crate) const fn ancestor_unchecked(self, level: u32) -> Key {
        let keep = MORTON_MASK & !((1u64 << Self::digit_shift(level)) - 1);
        Key((self.0 & keep) | level as u64)
    }

    /// Whether the lower-left corners of `self` and `other` have the same x: their x lanes of
    /// interleaved bits are equal (no undilating).
    #[inline]
    pub(crate) const fn same_x(self, other: Key) -> bool {
        (self.0 ^ other.0) & X_MASK == 0
    }

    /// Whether the lower-left corners of `self` and `other` have the same y.
    #[inline]
    pub(crate) const fn same_y(self, other: Key) -> bool {
        (self.0 ^ other.0) & Y_MASK == 0
    }

    /// True if `other` lies in this quadrant (a quadrant contains itself).
    #[inline]
    pub const fn contains(self, other: Key) -> bool {
        self.level() <= other.level() && other.ancestor_unchecked(self.level()).0 == self.0
    }

    /// True if this is a strict ancestor of `other`.
    #[inline]
    pub const fn is_ancestor_of(self, other: Key) -> bool {
        self.level() < other.level() && self.contains(other)
    }

    /// The first (south-west-most) descendant at `level`; `None` if `level` is coarser.
    #[inline]
    pub const fn first_descendant(self, level: u32) -> Option<Key> {
        if level < self.level() || level > MAX_LEVEL {
            return None;
        }
        Some(Key((self.0 & !LEVEL_MASK) | level as u64))
    }

    /// The last (north-east-most) descendant at `level`; `None` if `level` is coarser.
    #[inline]
    pub const fn last_descendant(self, level: u32) -> Option<Key> {
        if level < self.level() || level > MAX_LEVEL {
            return None;
        }
        let fill = (1u64 << Self::digit_shift(self.level())) - (1u64 << Self::digit_shift(level));
        Some(Key((self.0 & !LEVEL_MASK) | fill | level as u64))
    }

    /// The first descendant at [`MAX_LEVEL`] (the lower bound of the quadrant's key range).
    #[inline]
    pub const fn first_cell(self) -> Key {
        Key((self.0 & !LEVEL_MASK) | MAX_LEVEL as u64)
    }

    /// The last descendant at [`MAX_LEVEL`] (the upper bound of the quadrant's key range).
    #[inline]
    pub const fn last_cell(self) -> Key {
        let below = ((1u64 << Self::digit_shift(self.level())) - 1) & !LEVEL_MASK;
        Key(((self.0 | below) & !LEVEL_MASK) | MAX_LEVEL as u64)
    }

    /// The same-size neighbour in direction `d`; `None` where it would leave Q.
    ///
    /// Pure dilated-integer arithmetic: the x (or y) bits are incremented or decremented by the
    /// dilated side, with the other coordinate's bits held fixed.
    #[inline]
    pub const fn neighbour(self, d: Dir) -> Option<Key> {
        let (dx, dy) = d.delta();
        let l = self.level();
        if l == 0 {
            return None;
        }
        let step = 1u64 << Self::digit_shift(l); // dilated side, x position
        let lvl = self.0 & LEVEL_MASK;
        let mut x = self.0 & X_MASK;
        let mut y = self.0 & Y_MASK;
        // The bits at and above the digit: all ones means the quadrant touches the far side.
        let hi_x = X_MASK & !(step - 1);
        let hi_y = Y_MASK & !((step << 1) - 1);
        if dx > 0 {
            if x & hi_x == hi_x {
                return None;
            }
            x = ((x | !X_MASK).wrapping_add(step)) & X_MASK;
        } else if dx < 0 {
            if x == 0 {
                return None;
            }
            x = x.wrapping_sub(step) & X_MASK;
        }
        if dy > 0 {
            if y & hi_y == hi_y {
                return None;
            }
            y = ((y | !Y_MASK).wrapping_add(step << 1)) & Y_MASK;
        } else if dy < 0 {
            if y == 0 {
                return None;
            }
            y = y.wrapping_sub(step << 1) & Y_MASK;
        }
        Some(Key(x | y | lvl))
    }

    /// The quadrant's range in Morton order at the finest level, as raw keys: every key of a
    /// quadrant it contains lies in `first_cell().raw()..=last_cell().raw()`.
    #[inline]
    pub const fn range(self) -> (Key, Key) {
        (self.first_cell(), self.last_cell())
    }
}

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Key(x={}, y={}, l={})", self.x(), self.y(), self.level())
    }
}

/// Appends to `out`, in Morton order, the coarsest quadrants that tile the cells strictly
/// between `after` and `before` (both finest-level cell keys; `None` means the start or the end
/// of Q). This is the "complete" step of linear quadtrees: each emitted quadrant is the
/// largest aligned one that starts at the current cell and ends before `before`.
pub(crate) fn fill_gap(after: Option<Key>, before: Option<Key>, out: &mut Vec<Key>) {
    fill_gap_with(after, before, |k| out.push(k));
}

/// [`fill_gap`], handing each quadrant to `emit`.
#[inline]
pub(crate) fn fill_gap_with(after: Option<Key>, before: Option<Key>, emit: impl FnMut(Key)) {
    // Work in Morton indices of finest cells: [lo, hi) is the gap.
    let lo = match after {
        Some(a) => a.morton() + 1,
        None => 0,
    };
    let hi = match before {
        Some(b) => b.morton(),
        None => 1u64 << (2 * MAX_LEVEL),
    };
    fill_morton_range(lo, hi, emit);
}

/// Hands `emit` the coarsest quadrants tiling finest cells `lo..hi` (Morton indices) in order.
#[inline]
fn fill_morton_range(mut lo: u64, hi: u64, mut emit: impl FnMut(Key)) {
    while lo < hi {
        // Largest power of 4 dividing lo (alignment) that also fits in the remaining span.
        let align = if lo == 0 {
            2 * MAX_LEVEL
        } else {
            lo.trailing_zeros() & !1
        };
        let span = 63 - (hi - lo).leading_zeros(); // floor(log2(hi - lo))
        let e = align.min(span & !1); // exponent of the block: 4^(e/2) cells
        let level = MAX_LEVEL - e / 2;
        emit(Key((lo << LEVEL_BITS) | level as u64));
        lo += 1u64 << e;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Decode-compute-encode reference for every key operation.
    fn refkey(x: u32, y: u32, l: u32) -> Key {
        Key::new(x, y, l).expect("valid")
    }

    fn arb_key() -> impl Strategy<Value = Key> {
        (0..=MAX_LEVEL, any::<u32>(), any::<u32>()).prop_map(|(l, x, y)| {
            let s = side_at(l);
            let m = (1u32 << MAX_LEVEL) - 1;
            refkey((x & m) / s * s, (y & m) / s * s, l)
        })
    }

    #[test]
    fn dilated_steps_and_keys() {
        for v in [
            1u32,
            2,
            3,
            4,
            7,
            8,
            0x1555_5555,
            0x2aaa_aaaa,
            12345,
            (1 << 31) - 1,
        ] {
            let d = Dilated::new(v);
            assert_eq!(d.dec(), Dilated::new(v - 1), "{v}");
            assert_eq!(d.inc(), Dilated::new(v + 1), "{v}");
            assert_eq!(Dilated::new(v - 1).inc(), d);
            assert_eq!((d.step(-1), d.step(0), d.step(1)), (d.dec(), d, d.inc()));
        }
        assert_eq!(Dilated::new(0).inc(), Dilated::new(1));
        for (x, y, d) in [
            (0u32, 0u32, 0u32),
            (3, 5, 3),
            (1023, 17, 10),
            (1 << 20, 7, 21),
        ] {
            let shift = MAX_LEVEL - d;
            let k = Key::from_dilated(Dilated::new(x), Dilated::new(y), shift, d);
            assert_eq!(k, Key::from_xy(x << shift, y << shift, d));
        }
    }

    #[test]
    fn dilate_roundtrip_and_layout() {
        for v in [0u32, 1, 2, 3, 0x1fff_ffff, 0x1555_5555, 12345] {
            assert_eq!(undilate(dilate(v)), v);
        }
        // x is the lower bit of each pair.
        assert_eq!(Key::from_xy(1 << 28, 0, MAX_LEVEL).morton(), 1 << 56);
        assert_eq!(Key::from_xy(0, 1 << 28, MAX_LEVEL).morton(), 1 << 57);
        assert_eq!(X_MASK.count_ones(), MAX_LEVEL);
        assert_eq!(Y_MASK >> 63, 0);
    }

    #[test]
    fn children_order_is_sw_se_nw_ne() {
        let c = Key::ROOT.children().unwrap();
        let h = 1 << (MAX_LEVEL - 1);
        assert_eq!(c[0], refkey(0, 0, 1));
        assert_eq!(c[1], refkey(h, 0, 1));
        assert_eq!(c[2], refkey(0, h, 1));
        assert_eq!(c[3], refkey(h, h, 1));
        assert!(c.windows(2).all(|w| w[0] < w[1]));
        assert!(Key::ROOT < c[0]);
    }

    #[test]
    fn deepest_level_and_root_edges() {
        let top = (1u32 << MAX_LEVEL) - 1;
        let k = refkey(top, top, MAX_LEVEL);
        assert_eq!(k.neighbour(Dir::E), None);
        assert_eq!(k.neighbour(Dir::N), None);
        assert_eq!(k.neighbour(Dir::NE), None);
        assert_eq!(k.neighbour(Dir::W), Some(refkey(top - 1, top, MAX_LEVEL)));
        assert_eq!(k.child(0), None);
        assert_eq!(k.children(), None);
        assert_eq!(Key::ROOT.parent(), None);
        for d in Dir::ALL {
            assert_eq!(Key::ROOT.neighbour(d), None);
        }
        assert_eq!(Key::ROOT.last_cell(), k);
        assert_eq!(Key::ROOT.first_cell(), refkey(0, 0, MAX_LEVEL));
        assert!(Key::new(1, 0, MAX_LEVEL - 1).is_none());
        assert!(Key::new(0, 0, MAX_LEVEL + 1).is_none());
        assert!(Key::new(1 << MAX_LEVEL, 0, MAX_LEVEL).is_none());
    }

    #[test]
    fn fill_gap_whole_domain_is_root() {
        let mut out = vec![];
        fill_gap(None, None, &mut out);
        assert_eq!(out, vec![Key::ROOT]);
    }

    proptest! {
        #[test]
        fn encode_decode(k in arb_key()) {
            prop_assert_eq!(refkey(k.x(), k.y(), k.level()), k);
            prop_assert_eq!(Key::from_raw(k.raw()), Some(k));
        }

        #[test]
        fn parent_children_ancestor(k in arb_key(), a in 0..=MAX_LEVEL) {
            if let Some(p) = k.parent() {
                let s = p.side();
                prop_assert_eq!(p, refkey(k.x() / s * s, k.y() / s * s, k.level() - 1));
                let i = k.child_index();
                let (cx, cy) = (i & 1, i >> 1);
                prop_assert_eq!(k.x(), p.x() + cx * k.side());
                prop_assert_eq!(k.y(), p.y() + cy * k.side());
                prop_assert_eq!(p.child(i), Some(k));
                prop_assert!(p.is_ancestor_of(k) && p.contains(k) && !k.contains(p));
                for j in 0..4 {
                    prop_assert_eq!(Some(k.sibling_unchecked(j)), p.child(j));
                }
            }
            if let Some(cs) = k.children() {
                for (i, c) in cs.iter().enumerate() {
                    let h = c.side();
                    let (cx, cy) = (i as u32 & 1, i as u32 >> 1);
                    prop_assert_eq!(*c, refkey(k.x() + cx * h, k.y() + cy * h, k.level() + 1));
                    prop_assert_eq!(c.parent(), Some(k));
                }
            }
            match k.ancestor(a) {
                None => prop_assert!(a > k.level()),
                Some(an) => {
                    let s = side_at(a);
                    prop_assert_eq!(an, refkey(k.x() / s * s, k.y() / s * s, a));
                    prop_assert!(an.contains(k));
                }
            }
        }

        #[test]
        fn descendants(k in arb_key(), l in 0..=MAX_LEVEL) {
            match (k.first_descendant(l), k.last_descendant(l)) {
                (Some(f), Some(la)) => {
                    prop_assert!(l >= k.level());
                    prop_assert_eq!(f, refkey(k.x(), k.y(), l));
                    let e = k.side() - side_at(l);
                    prop_assert_eq!(la, refkey(k.x() + e, k.y() + e, l));
                    prop_assert!(k <= f && f <= la);
                }
                (None, None) => prop_assert!(l < k.level()),
                _ => prop_assert!(false),
            }
            let (lo, hi) = k.range();
            prop_assert_eq!(Some(lo), k.first_descendant(MAX_LEVEL));
            prop_assert_eq!(Some(hi), k.last_descendant(MAX_LEVEL));
        }

        #[test]
        fn neighbours_match_reference(k in arb_key()) {
            let n = 1i64 << MAX_LEVEL;
            for d in Dir::ALL {
                let (dx, dy) = d.delta();
                let s = k.side() as i64;
                let (x, y) = (k.x() as i64 + dx as i64 * s, k.y() as i64 + dy as i64 * s);
                let expect = if k.level() == 0 || x < 0 || y < 0 || x >= n || y >= n {
                    None
                } else {
                    Some(refkey(x as u32, y as u32, k.level()))
                };
                prop_assert_eq!(k.neighbour(d), expect, "dir {:?}", d);
            }
        }

        #[test]
        fn morton_order_matches_z_order(a in arb_key(), b in arb_key()) {
            // Disjoint quadrants compare like their corner cells' interleaved coordinates.
            if !a.contains(b) && !b.contains(a) {
                let za = (dilate(a.x()) | dilate(a.y()) << 1, a.level());
                let zb = (dilate(b.x()) | dilate(b.y()) << 1, b.level());
                prop_assert_eq!(a < b, za < zb);
                prop_assert_eq!(a < b, a.last_cell() < b.first_cell());
            } else if a.is_ancestor_of(b) {
                prop_assert!(a < b && b <= a.last_cell());
            }
        }

        #[test]
        fn fill_gap_tiles_exactly(a in arb_key(), b in arb_key()) {
            let (a, b) = if a.last_cell() < b.first_cell() { (a, b) } else if b.last_cell() < a.first_cell() { (b, a) } else { return Ok(()) };
            let mut out = vec![];
            fill_gap(Some(a.last_cell()), Some(b.first_cell()), &mut out);
            let mut next = a.last_cell().morton() + 1;
            for q in &out {
                prop_assert_eq!(q.first_cell().morton(), next);
                next = q.last_cell().morton() + 1;
                // Coarsest: the parent would reach outside the gap.
                if let Some(p) = q.parent() {
                    prop_assert!(p.first_cell() <= a.last_cell() || p.last_cell() >= b.first_cell());
                }
            }
            prop_assert_eq!(next, b.first_cell().morton());
        }
    }
}
