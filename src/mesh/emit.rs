//! The per-leaf emitter: the book's three cases for one leaf and its boundary edges, shared by
//! the linear and the pointer mesh pipelines so that both triangulate a leaf the same way.

use crate::mesh::boundary::{CellInfo, E, N, S, W};
use crate::mesh::BORDER_TAG;

// Per-leaf flags: finer sides (S, E, N, W) in bits 0..4, sides on the border of Q in bits 4..8.
pub(crate) const FINER: [u8; 4] = [1, 2, 4, 8];
pub(crate) const BORDER: [u8; 4] = [16, 32, 64, 128];

/// Bits (S, E, N, W) of the boundary unit segments this cell emits: its S and W sides, and its
/// N / E sides only where no cell lies beyond (so each segment is emitted once).
#[inline]
pub(crate) fn input_sides(c: &CellInfo, flags: u8) -> u8 {
    let mut m = 0;
    let beyond = |side: usize| flags & BORDER[side] != 0;
    for (side, emit) in [(S, true), (E, beyond(E)), (N, beyond(N)), (W, true)] {
        if emit && c.sides[side] != 0 {
            m |= 1 << side;
        }
    }
    m
}

/// Per mask of finer sides (S, E, N, W in bits 0..4), the Steiner fan's ring: the boundary
/// vertices counter-clockwise from SW as positions in [SW, S-mid, SE, E-mid, NE, N-mid, NW,
/// W-mid] (each corner followed by the midpoint of the side after it, if that side is finer),
/// the first repeated at the end, and the ring's length. A table, so that the fan has no
/// modulo and no branch per vertex.
const FANS: [([u8; 9], u8); 16] = {
    let mut t = [([0u8; 9], 0u8); 16];
    let mut f = 0;
    while f < 16 {
        let mut m = 0;
        let mut side = 0;
        while side < 4 {
            t[f].0[m] = 2 * side as u8;
            m += 1;
            if f & (1 << side) != 0 {
                t[f].0[m] = 2 * side as u8 + 1;
                m += 1;
            }
            side += 1;
        }
        t[f].0[m] = 0;
        t[f].1 = m as u8;
        f += 1;
    }
    t
};

/// Where [`emit_leaf`] writes: triangles with their region, boundary edges with their tag.
pub(crate) trait Sink {
    fn tri(&mut self, a: u32, b: u32, c: u32, region: u32);
    fn edge(&mut self, a: u32, b: u32, tag: u32);
}

/// The mesh vertices of one leaf, by index (or by anything else that names a vertex): corners
/// SW, SE, NE, NW; the midpoints of its finer sides S, E, N, W; its Steiner centre.
pub(crate) struct LeafVertices<T = u32> {
    pub corners: [T; 4],
    pub mids: [Option<T>; 4],
    pub centre: Option<T>,
}

/// What the mesh domain does at one leaf (only for layouts with a domain).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LeafDomain {
    /// Bits (S, E, N, W) set where the piece of the leaf touching that side is inside the
    /// domain: all four alike unless the domain's boundary cuts the leaf.
    pub sides: u8,
    /// The domain's boundary cuts this unit cell along its SW–NE (true) or NW–SE diagonal.
    pub cut: Option<bool>,
    /// Whether the leaves across the E and N sides are inside the domain where they touch this
    /// leaf: bit 0 the E side (its lower half if finer), bit 1 the upper half of a finer E side
    /// (else as bit 0); bit 2 the N side (its east half if finer), bit 3 the west half of a
    /// finer N side (else as bit 2). Unused on the border of Q.
    pub across: u8,
}

impl LeafDomain {
    /// A leaf wholly inside whose neighbours across E and N are too.
    pub(crate) const INSIDE: LeafDomain = LeafDomain {
        sides: 15,
        cut: None,
        across: 15,
    };

    /// `across` cleared on the sides of a leaf (with flag byte `flags`) on the border of Q.
    const fn across_unless_border(mut self, flags: u8) -> LeafDomain {
        if flags & BORDER[E] != 0 {
            self.across &= !3;
        }
        if flags & BORDER[N] != 0 {
            self.across &= !12;
        }
        self
    }

    /// [`LeafDomain::INSIDE`] for a leaf with flag byte `flags`, in [`LeafDomain::bits`].
    const fn inside_bits(flags: u8) -> u16 {
        const BY_BORDER: [u16; 4] = [
            LeafDomain::INSIDE.bits(),
            LeafDomain::INSIDE.across_unless_border(BORDER[E]).bits(),
            LeafDomain::INSIDE.across_unless_border(BORDER[N]).bits(),
            LeafDomain::INSIDE
                .across_unless_border(BORDER[E] | BORDER[N])
                .bits(),
        ];
        BY_BORDER[((flags & (BORDER[E] | BORDER[N])) >> 5) as usize]
    }

    fn inside(&self, side: usize) -> bool {
        self.sides & (1 << side) != 0
    }

    /// Whether the leaf, with its boundary record `cell`, writes no triangle and no edge: it
    /// has no record, and it and the leaves across its E and N sides are outside where they
    /// touch it.
    pub(crate) fn emits_nothing(&self, cell: Option<&CellInfo>) -> bool {
        cell.is_none() && self.sides == 0 && self.across == 0
    }

    /// Sixteen bits: sides in 0..4, cut in 4, slash in 5, across in 8..12.
    const fn bits(self) -> u16 {
        let cut = match self.cut {
            None => 0,
            Some(slash) => 16 | (slash as u16) << 5,
        };
        self.sides as u16 | cut | (self.across as u16) << 8
    }

    /// Packed for a leaf with flag byte `flags`: its bits where they differ from a leaf's the
    /// domain leaves alone ([`LeafDomain::INSIDE`] there), so 0 for such a leaf, the commonest,
    /// which the fill then tells by one comparison.
    #[inline]
    pub(crate) const fn pack(self, flags: u8) -> u16 {
        self.bits() ^ LeafDomain::inside_bits(flags)
    }

    /// The inverse of [`LeafDomain::pack`].
    #[inline]
    pub(crate) fn unpack(v: u16, flags: u8) -> LeafDomain {
        let v = v ^ LeafDomain::inside_bits(flags);
        LeafDomain {
            sides: (v & 15) as u8,
            cut: (v & 16 != 0).then_some(v & 32 != 0),
            across: (v >> 8) as u8,
        }
    }
}

/// The book's three cases for one leaf, then its boundary edges (the input segments this cell
/// emits, then its sides on the border of Q), in the order both pipelines write them. `flags`
/// is the leaf's flag byte; `label` its region (feature + 1, or 0) unless it is a cut cell.
///
/// With a mesh domain (`domain` given), only the triangles inside it are written, a unit cell
/// cut by the domain's boundary is split along it, and the boundary edges on the domain's
/// boundary take the place of those on the border of Q: after the input segments come the
/// domain's diagonal, the E side's and the N side's pieces where the domain ends there, then
/// the sides on the border of Q that are inside. Each is oriented with the domain on its left.
#[inline(always)]
pub(crate) fn emit_leaf(
    v: &LeafVertices,
    flags: u8,
    cell: Option<&CellInfo>,
    label: u32,
    material: &impl Fn(u32) -> u32,
    domain: Option<&LeafDomain>,
    out: &mut impl Sink,
) {
    let [sw, se, ne, nw] = v.corners;
    // Which triangles to keep: those below / above a diagonal, or all of an uncut leaf.
    let (keep_lower, keep_upper) = match domain {
        None => (true, true),
        Some(d) => (d.inside(S), d.inside(N)),
    };
    let copper_cut = cell.and_then(CellInfo::cut);
    let domain_cut = domain.and_then(|d| d.cut);
    if copper_cut.is_some() || domain_cut.is_some() {
        let (slash, lower, upper) = match copper_cut {
            Some((slash, feat, upper_inside)) => {
                let inner = material(feat + 1);
                let (upper, lower) = if upper_inside { (inner, 0) } else { (0, inner) };
                (slash, lower, upper)
            }
            None => {
                let r = material(label);
                (domain_cut == Some(true), r, r)
            }
        };
        let (lo, hi) = if slash {
            ([sw, se, ne], [sw, ne, nw])
        } else {
            ([sw, se, nw], [se, ne, nw])
        };
        if keep_lower {
            out.tri(lo[0], lo[1], lo[2], lower);
        }
        if keep_upper {
            out.tri(hi[0], hi[1], hi[2], upper);
        }
        if let Some((slash, feat, _)) = copper_cut {
            if slash {
                out.edge(sw, ne, feat + 1);
            } else {
                out.edge(se, nw, feat + 1);
            }
        }
    } else if keep_lower {
        if let Some(c) = v.centre {
            let r = material(label);
            let [ms, me, mn, mw] = v.mids;
            let finer = ms.is_some() as usize
                | (me.is_some() as usize) << 1
                | (mn.is_some() as usize) << 2
                | (mw.is_some() as usize) << 3;
            let at = [
                sw,
                ms.unwrap_or(0),
                se,
                me.unwrap_or(0),
                ne,
                mn.unwrap_or(0),
                nw,
                mw.unwrap_or(0),
            ];
            let (ring, m) = &FANS[finer];
            for t in 0..*m as usize {
                out.tri(c, at[ring[t] as usize], at[ring[t + 1] as usize], r);
            }
        } else {
            let r = material(label);
            out.tri(sw, se, ne, r);
            out.tri(sw, ne, nw, r);
        }
    }
    let sides = [(sw, se), (se, ne), (ne, nw), (nw, sw)];
    if let Some(ci) = cell {
        let m = input_sides(ci, flags);
        for side in [S, E, N, W] {
            if m & (1 << side) != 0 {
                let (a, b) = sides[side];
                out.edge(a, b, ci.sides[side] >> 1);
            }
        }
    }
    let Some(d) = domain else {
        if flags & (BORDER[S] | BORDER[E] | BORDER[N] | BORDER[W]) == 0 {
            return;
        }
        for side in [S, E, N, W] {
            if flags & BORDER[side] != 0 {
                let (a, b) = sides[side];
                out.edge(a, b, BORDER_TAG);
            }
        }
        return;
    };
    // The domain's boundary, with the domain on the left of each edge.
    let mut directed = |a: u32, b: u32, left_inside: bool| {
        if left_inside {
            out.edge(a, b, BORDER_TAG);
        } else {
            out.edge(b, a, BORDER_TAG);
        }
    };
    match d.cut {
        Some(true) => directed(sw, ne, d.inside(N)),
        Some(false) => directed(se, nw, d.inside(S)),
        None => {}
    }
    for (side, bit, end) in [(E, 0, ne), (N, 2, nw)] {
        if flags & BORDER[side] != 0 {
            continue;
        }
        let start = sides[side].0;
        let here = d.inside(side);
        let whole = [(start, end, bit)];
        let halves = v.mids[side].map(|m| [(start, m, bit), (m, end, bit + 1)]);
        for &(a, b, bit) in halves.as_ref().map_or(&whole[..], |h| &h[..]) {
            if here != (d.across & (1 << bit) != 0) {
                directed(a, b, here);
            }
        }
    }
    for side in [S, E, N, W] {
        if flags & BORDER[side] != 0 && d.inside(side) {
            let (a, b) = sides[side];
            out.edge(a, b, BORDER_TAG);
        }
    }
}

/// Seed labels of a boundary cell: [E piece, N piece], if the record decides them.
pub(crate) fn seed_labels(c: &CellInfo) -> Option<[u32; 2]> {
    if let Some((slash, feat, upper_inside)) = c.cut() {
        let inner = feat + 1;
        let (upper, lower) = if upper_inside { (inner, 0) } else { (0, inner) };
        // A slash cell's E side is on its lower triangle, its N side on the upper one; both
        // sides of a backslash cell are on the upper (NE) triangle.
        return Some(if slash {
            [lower, upper]
        } else {
            [upper, upper]
        });
    }
    c.sides.iter().find(|&&v| v != 0).map(|&v| {
        let l = if v & 1 != 0 { v >> 1 } else { 0 };
        [l, l]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packing is lossless for every value and flag byte, and gives 0 exactly for a leaf the
    /// domain leaves alone, which is how the fill tells those apart.
    #[test]
    fn pack_is_relative_to_a_leaf_left_alone() {
        for flags in 0..=255u8 {
            let alone = LeafDomain::INSIDE.across_unless_border(flags);
            for sides in 0..16 {
                for cut in [None, Some(false), Some(true)] {
                    for across in 0..16 {
                        let d = LeafDomain { sides, cut, across };
                        let p = d.pack(flags);
                        assert_eq!(LeafDomain::unpack(p, flags), d);
                        assert_eq!(p == 0, d == alone, "{d:?}, flags {flags}");
                    }
                }
            }
        }
    }
}
