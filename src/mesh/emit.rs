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

/// Where [`emit_leaf`] writes: triangles with their region, boundary edges with their tag.
pub(crate) trait Sink {
    fn tri(&mut self, a: u32, b: u32, c: u32, region: u32);
    fn edge(&mut self, a: u32, b: u32, tag: u32);
}

/// The mesh vertices of one leaf, by index: corners SW, SE, NE, NW; the midpoints of its finer
/// sides S, E, N, W; its Steiner centre.
pub(crate) struct LeafVertices {
    pub corners: [u32; 4],
    pub mids: [Option<u32>; 4],
    pub centre: Option<u32>,
}

/// The book's three cases for one leaf, then its boundary edges (the input segments this cell
/// emits, then its sides on the border of Q), in the order both pipelines write them. `flags`
/// is the leaf's flag byte; `label` its region (feature + 1, or 0) unless it is a cut cell.
pub(crate) fn emit_leaf(
    v: &LeafVertices,
    flags: u8,
    cell: Option<&CellInfo>,
    label: u32,
    material: &impl Fn(u32) -> u32,
    out: &mut impl Sink,
) {
    let [sw, se, ne, nw] = v.corners;
    if let Some((slash, feat, upper_inside)) = cell.and_then(CellInfo::cut) {
        let inner = material(feat + 1);
        let (upper, lower) = if upper_inside { (inner, 0) } else { (0, inner) };
        if slash {
            out.tri(sw, se, ne, lower);
            out.tri(sw, ne, nw, upper);
            out.edge(sw, ne, feat + 1);
        } else {
            out.tri(sw, se, nw, lower);
            out.tri(se, ne, nw, upper);
            out.edge(se, nw, feat + 1);
        }
    } else if let Some(c) = v.centre {
        // The boundary vertices counter-clockwise from SW, each corner followed by the
        // midpoint of the side after it, if that side is finer.
        let r = material(label);
        let mut ring = [0u32; 8];
        let mut m = 0;
        for (corner, mid) in v.corners.iter().zip(&v.mids) {
            for x in std::iter::once(corner).chain(mid) {
                ring[m] = *x;
                m += 1;
            }
        }
        for t in 0..m {
            out.tri(c, ring[t], ring[(t + 1) % m], r);
        }
    } else {
        let r = material(label);
        out.tri(sw, se, ne, r);
        out.tri(sw, ne, nw, r);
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
    for side in [S, E, N, W] {
        if flags & BORDER[side] != 0 {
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
