//! GenerateMesh: the balanced leaves streamed into a conforming 45°/90° triangle mesh.
//!
//! Per leaf, the book's three cases (SPEC, "The mesh"):
//! 1. a unit square cut by an input edge: split along that diagonal;
//! 2. only its four corners on its boundary: split along the SW–NE diagonal (the fixed rule);
//! 3. otherwise a Steiner vertex at the centre, joined to every boundary vertex (the corners
//!    and the midpoints of the sides whose neighbour is finer).
//!
//! The pass is four parallel sweeps over the Morton-ordered leaves:
//!
//! * **neighbours**: each leaf finds the leaves holding the cells just east and just north of its
//!   lower-left corner (galloping search from its own index). That tells it whether its E and N
//!   sides are finer, and it tells a coarser neighbour that *its* W or S side is finer (an atomic
//!   flag), so no leaf searches west or south.
//! * **count**: each leaf's triangles, boundary edges and *owned* vertices. A vertex is owned by
//!   the leaf that holds the unit cell to its north-east (clamped at the border of Q), so a leaf
//!   owns its SW corner, the midpoints of its finer S and W sides, its centre, and on the E / N
//!   border of Q its corners there. Prefix sums give every leaf its slice of each output buffer.
//! * **labels**: regions propagate along Morton order. A unit cell beside the boundary is
//!   labelled from the edge's orientation; every other leaf gets the label of the leaf below or
//!   to the left of its corner — always an earlier leaf, which pushed it along its E or N link.
//!   Chunks of the order work in parallel, with placeholders for pushers in earlier chunks,
//!   resolved afterwards. No point-in-polygon test.
//! * **fill**: each leaf writes its vertices, triangles (counter-clockwise), regions and
//!   boundary edges into its slices. Indices of vertices owned by a neighbour come from that
//!   neighbour's slice base and a fixed order within it.
//!
//! The output does not depend on the number of threads: every slot is fixed by the prefix sums.

pub(crate) mod boundary;
mod domain;
mod emit;
mod labels;
pub(crate) mod locate;
mod validate;

use domain::Count;
use emit::input_sides;
pub(crate) use emit::{emit_leaf, seed_labels, LeafDomain, LeafVertices, Sink, BORDER, FINER};

pub use validate::MeshStats;

use std::sync::atomic::{AtomicU8, Ordering::Relaxed};

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{Dir, Key, MAX_LEVEL};
use crate::layout::geom::Layout;
use crate::mesh::boundary::{boundary_cells, CellInfo, E, N, S, W};
use crate::tree::Balance;
use crate::tree::{gallop, LinearTree};

/// The tag of boundary edges on the border of Q (input boundaries are tagged `feature + 1`).
pub const BORDER_TAG: u32 = 0;

/// A triangle mesh of Q in flat buffers.
///
/// Invariants (checked by [`Mesh::validate`]): vertices are distinct integer grid points;
/// triangles are counter-clockwise with angles of exactly 45° and 90°; the mesh is conforming;
/// every input edge is a chain of mesh edges.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Mesh {
    /// D, where U = 2^D.
    pub size_log2: u32,
    /// Vertex coordinates in grid units, `0..=U`.
    pub vertices: Vec<[u32; 2]>,
    /// Three vertex indices per triangle, counter-clockwise.
    pub triangles: Vec<u32>,
    /// Per triangle: the material of the feature whose interior holds it, 0 outside.
    pub regions: Vec<u32>,
    /// Two vertex indices per boundary edge.
    pub boundary_edges: Vec<u32>,
    /// Per boundary edge: `feature + 1` for an input edge, [`BORDER_TAG`] for the border of Q.
    /// An input edge on the border of Q appears twice, once with each tag.
    pub boundary_tags: Vec<u32>,
    /// The triangles leaf by leaf: the triangles of the `j`-th leaf with triangles (in Morton
    /// order) are `leaf_offsets[j]..leaf_offsets[j + 1]`, so there is one entry more than such
    /// leaves (a mesh without triangles has the single entry 0). A leaf's square is the bounding
    /// box of its triangles.
    pub leaf_offsets: Vec<u32>,
}

const NONE: u32 = u32::MAX;

/// Offsets of a leaf's owned vertices: SW, S-mid, W-mid, centre, SE / NW / NE on the border.
#[derive(Clone, Copy)]
struct Owned {
    s_mid: u32,
    w_mid: u32,
    centre: u32,
    se: u32,
    nw: u32,
    ne: u32,
    count: u32,
}

const fn has(flags: u8, bit: u8) -> u32 {
    (flags & bit != 0) as u32
}

/// [`Owned`] for every flag byte, computed at compile time.
const OWNED: [Owned; 256] = {
    let mut t = [Owned {
        s_mid: 0,
        w_mid: 0,
        centre: 0,
        se: 0,
        nw: 0,
        ne: 0,
        count: 0,
    }; 256];
    let mut f = 0;
    while f < 256 {
        let flags = f as u8;
        let east_border = has(flags, BORDER[E]);
        let north_border = has(flags, BORDER[N]);
        let s_mid = 1;
        let w_mid = s_mid + has(flags, FINER[S]);
        let centre = w_mid + has(flags, FINER[W]);
        let se = centre + (flags & 15 != 0) as u32;
        let nw = se + east_border;
        let ne = nw + north_border;
        let count = ne + east_border * north_border;
        t[f] = Owned {
            s_mid,
            w_mid,
            centre,
            se,
            nw,
            ne,
            count,
        };
        f += 1;
    }
    t
};

/// Boundary records sorted by cell, merged with the Morton-ordered leaves.
#[derive(Clone, Copy)]
struct Records<'a> {
    cells: &'a [CellInfo],
    /// A record belongs to the leaf holding its unit cell, not only to a leaf equal to it (the
    /// domain's boundary runs along the sides of coarse leaves).
    containing: bool,
}

impl<'a> Records<'a> {
    fn cursor(&self, leaf: Key) -> usize {
        self.cells.partition_point(|c| c.key < leaf)
    }

    /// The record of `leaf`, advancing the merge cursor `c` (leaves in order).
    #[inline]
    fn at(&self, leaf: Key, c: &mut usize) -> Option<&'a CellInfo> {
        while *c < self.cells.len() && self.cells[*c].key < leaf {
            *c += 1;
        }
        let r = self.cells.get(*c)?;
        (r.key == leaf || self.containing && leaf.contains(r.key)).then_some(r)
    }

    /// The record of a unit leaf cut by a diagonal.
    fn cut_at(&self, leaf: Key) -> Option<&'a CellInfo> {
        let at = self.cells.binary_search_by_key(&leaf, |c| c.key).ok()?;
        Some(&self.cells[at]).filter(|c| c.diag != 0)
    }
}

/// Everything the passes share.
struct Ctx<'a> {
    leaves: &'a [Key],
    /// The features' boundary records.
    copper: Records<'a>,
    /// The mesh domain's, if the layout has one.
    domain: Option<Records<'a>>,
    /// Leaf holding the cell east of / north of the leaf's SW corner, or NONE at the border.
    east: Vec<u32>,
    north: Vec<u32>,
    flags: Vec<u8>,
    /// With a domain: per leaf, bits (S, E, N, W) set where the piece touching that side lies
    /// inside the domain (all four alike unless the domain's boundary cuts the leaf).
    dsides: Vec<u8>,
}

const CHUNK: usize = 1 << 12;

impl Ctx<'_> {
    #[inline]
    fn steiner(&self, i: usize) -> bool {
        self.flags[i] & 15 != 0
    }

    #[inline]
    fn owned(&self, i: usize) -> Owned {
        OWNED[self.flags[i] as usize]
    }

    /// Where a side is finer, its second leaf is one level finer too. (The links already saw
    /// the first leaf of every side; together these make the balance check complete: every
    /// side is seen from its coarser or equal leaf.)
    #[inline]
    fn side_balanced(&self, i: usize) -> bool {
        let f = self.flags[i];
        let want = self.leaves[i].level() + 1;
        let level = |j: u32| self.leaves[j as usize].level();
        (f & FINER[E] == 0 || level(self.north[self.east[i] as usize]) == want)
            && (f & FINER[N] == 0 || level(self.east[self.north[i] as usize]) == want)
    }

    /// The features' boundary record of leaf `i`, advancing the merge cursor `c`.
    #[inline]
    fn cell<'c>(&'c self, i: usize, c: &mut usize) -> Option<&'c CellInfo> {
        self.copper.at(self.leaves[i], c)
    }

    fn cell_cursor(&self, first_leaf: usize) -> usize {
        self.copper.cursor(self.leaves[first_leaf])
    }

    /// (triangles, boundary edges) of leaf `i`.
    #[inline]
    fn counts(&self, i: usize, cell: Option<&CellInfo>) -> (u32, u32) {
        if self.domain.is_some() {
            // Which triangles and edges a leaf keeps depends on the domain around it: count
            // what the emitter writes.
            let mut count = Count::default();
            let v = LeafVertices {
                corners: [0; 4],
                mids: [0, 1, 2, 3].map(|side| (self.flags[i] & FINER[side] != 0).then_some(0)),
                centre: self.steiner(i).then_some(0),
            };
            let dom = self.leaf_domain(i);
            emit_leaf(&v, self.flags[i], cell, 0, &|_| 0, Some(&dom), &mut count);
            return (count.triangles, count.edges);
        }
        let f = self.flags[i];
        let tris = if self.steiner(i) {
            4 + (f & 15).count_ones()
        } else {
            2
        };
        let mut b = (f >> 4).count_ones();
        if let Some(c) = cell {
            b += input_sides(c, f).count_ones() + (c.diag != 0) as u32;
        }
        (tris, b)
    }
}

/// Exclusive prefix sums of per-chunk totals.
fn offsets(totals: &[u32]) -> (Vec<usize>, usize) {
    let mut acc = 0usize;
    let v = totals
        .iter()
        .map(|&t| {
            let o = acc;
            acc += t as usize;
            o
        })
        .collect();
    (v, acc)
}

/// Splits `buf` into consecutive mutable slices of the given lengths.
fn split_slices<'a, T>(mut buf: &'a mut [T], lens: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(lens.len());
    for &l in lens {
        let (a, b) = buf.split_at_mut(l);
        out.push(a);
        buf = b;
    }
    out
}

impl Mesh {
    /// Meshes a layout: builds its quadtree, balances it (edge balance) and triangulates.
    ///
    /// ```
    /// use mortonmesh::{Feature, Layout, Mesh, Polygon};
    /// let pad = Feature { name: "pad".into(), material: 7, polygons: vec![Polygon::rect(1, 1, 3, 2)] };
    /// let layout = Layout::new(2, vec![pad])?;
    /// let mesh = Mesh::from_layout(&layout)?;
    /// mesh.validate(&layout)?;
    /// assert_eq!(mesh.regions.iter().filter(|&&r| r == 7).count(), 4); // 2 unit squares
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    ///
    /// Errors only where the mesh would not fit the `u32` indices of its buffers (more than
    /// about 5 · 10^8 leaves).
    pub fn from_layout(layout: &Layout) -> Result<Mesh, Error> {
        let tree = LinearTree::from_layout(layout).balance(Balance::Edge);
        Mesh::from_tree(layout, &tree)
    }

    /// Triangulates `tree`, which must be an edge-balanced refinement of the layout's quadtree
    /// (as [`LinearTree::from_layout`] followed by [`LinearTree::balance`] gives, with either
    /// balance). Errors if it is not edge-balanced or its domain differs from the layout's.
    pub fn from_tree(layout: &Layout, tree: &LinearTree) -> Result<Mesh, Error> {
        if tree.size_log2() != layout.size_log2() {
            return Err(Error::InvalidTree(format!(
                "tree domain 2^{} differs from layout domain 2^{}",
                tree.size_log2(),
                layout.size_log2()
            )));
        }
        if tree.depth() > layout.size_log2() {
            return Err(Error::InvalidTree(
                "leaves finer than a grid unit cannot be meshed".into(),
            ));
        }
        let cells = boundary_cells(layout);
        let leaves = tree.leaves();
        if leaves.len() >= (u32::MAX / 8) as usize {
            return Err(Error::InvalidTree("too many leaves for u32 indices".into()));
        }
        let n = leaves.len();

        // Pass 1: east and north links, finer flags (the W / S flags set by the finer side).
        let flags: Vec<AtomicU8> = (0..n).map(|_| AtomicU8::new(0)).collect();
        let mut east = vec![NONE; n];
        let mut north = vec![NONE; n];
        let unbalanced = std::sync::atomic::AtomicBool::new(false);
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
        let dom_layout = layout.domain_layout();
        let dcells = dom_layout.as_ref().map(boundary_cells);
        let mut ctx = Ctx {
            leaves,
            copper: Records {
                cells: &cells,
                containing: false,
            },
            domain: dcells.as_deref().map(|cells| Records {
                cells,
                containing: true,
            }),
            east,
            north,
            flags,
            dsides: Vec::new(),
        };

        // Labels along Morton order: [piece touching E side, piece touching N side]. With a
        // domain, which pieces of each leaf lie inside it, from the domain's own labels.
        let labels = ctx.labels(ctx.copper);
        if let Some(recs) = ctx.domain {
            let inside = ctx.labels(recs);
            ctx.dsides = ctx.domain_sides(recs, &inside);
        }

        // Counts per chunk: owned vertices, triangles, boundary edges, leaves with triangles.
        let mut vbase = vec![0u32; n];
        let totals: Vec<[u32; 4]> = vbase
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(ci, vb)| {
                let first = ci * CHUNK;
                let mut c = ctx.cell_cursor(first);
                let mut t = [0u32; 4];
                for (j, slot) in vb.iter_mut().enumerate() {
                    let i = first + j;
                    let cell = ctx.cell(i, &mut c);
                    if cell.is_some_and(|c| c.diag != 0) && ctx.steiner(i) || !ctx.side_balanced(i)
                    {
                        // Neither happens for a balanced tree of the layout: a cut cell is a
                        // unit square, and a finer side has exactly two leaves.
                        return [u32::MAX; 4];
                    }
                    *slot = t[0];
                    t[0] += ctx.owned(i).count;
                    let (tr, b) = ctx.counts(i, cell);
                    t[1] += tr;
                    t[2] += b;
                    t[3] += (tr > 0) as u32;
                }
                t
            })
            .collect();
        if totals.iter().any(|t| t[0] == u32::MAX) {
            return Err(Error::InvalidTree(
                "the tree is not edge-balanced, or not a refinement of the layout's".into(),
            ));
        }
        let col = |c: usize| totals.iter().map(|t| t[c]).collect::<Vec<u32>>();
        let (voff, nv) = offsets(&col(0));
        let (toff, nt) = offsets(&col(1));
        let nb = offsets(&col(2)).1;
        let nl = offsets(&col(3)).1;
        if nv >= u32::MAX as usize {
            return Err(Error::InvalidTree(
                "too many vertices for u32 indices".into(),
            ));
        }
        vbase
            .par_chunks_mut(CHUNK)
            .zip(voff.par_iter())
            .for_each(|(vb, &o)| vb.iter_mut().for_each(|v| *v += o as u32));

        // Fill.
        let materials: Vec<u32> = layout.features().iter().map(|f| f.material).collect();
        let material = |lab: u32| {
            if lab == 0 {
                0
            } else {
                materials[lab as usize - 1]
            }
        };
        let mut mesh = Mesh {
            size_log2: layout.size_log2(),
            vertices: vec![[0, 0]; nv],
            triangles: vec![0; 3 * nt],
            regions: vec![0; nt],
            boundary_edges: vec![0; 2 * nb],
            boundary_tags: vec![0; nb],
            leaf_offsets: vec![0; nl + 1],
        };
        mesh.leaf_offsets[nl] = nt as u32;
        let lens = |t: usize, scale: usize| -> Vec<usize> {
            totals.iter().map(|x| x[t] as usize * scale).collect()
        };
        let vs = split_slices(&mut mesh.vertices, &lens(0, 1));
        let ts = split_slices(&mut mesh.triangles, &lens(1, 3));
        let rs = split_slices(&mut mesh.regions, &lens(1, 1));
        let bs = split_slices(&mut mesh.boundary_edges, &lens(2, 2));
        let bt = split_slices(&mut mesh.boundary_tags, &lens(2, 1));
        let ls = split_slices(&mut mesh.leaf_offsets[..nl], &lens(3, 1));
        let shift = MAX_LEVEL - layout.size_log2();
        vs.into_par_iter()
            .zip(ts)
            .zip(rs)
            .zip(bs)
            .zip(bt)
            .zip(ls)
            .enumerate()
            .for_each(|(ci, (((((vs, ts), rs), bs), bt), ls))| {
                let mut out = Out {
                    vs,
                    ts,
                    rs,
                    bs,
                    bt,
                    nv: 0,
                    nt: 0,
                    nb: 0,
                };
                let first = ci * CHUNK;
                let mut c = ctx.cell_cursor(first);
                let mut leaf = 0;
                for i in first..(first + CHUNK).min(n) {
                    let cell = ctx.cell(i, &mut c);
                    let before = out.nt;
                    ctx.fill_leaf(i, cell, &vbase, &labels, &material, shift, &mut out);
                    if out.nt > before {
                        ls[leaf] = (toff[ci] + before) as u32;
                        leaf += 1;
                    }
                }
            });
        if ctx.domain.is_some() {
            mesh.drop_unused_vertices();
        }
        Ok(mesh)
    }
}

/// A chunk's output slices and how far each is filled.
struct Out<'a> {
    vs: &'a mut [[u32; 2]],
    ts: &'a mut [u32],
    rs: &'a mut [u32],
    bs: &'a mut [u32],
    bt: &'a mut [u32],
    nv: usize,
    nt: usize,
    nb: usize,
}

impl Sink for Out<'_> {
    #[inline]
    fn tri(&mut self, a: u32, b: u32, c: u32, region: u32) {
        self.ts[3 * self.nt..3 * self.nt + 3].copy_from_slice(&[a, b, c]);
        self.rs[self.nt] = region;
        self.nt += 1;
    }
    #[inline]
    fn edge(&mut self, a: u32, b: u32, tag: u32) {
        self.bs[2 * self.nb..2 * self.nb + 2].copy_from_slice(&[a, b]);
        self.bt[self.nb] = tag;
        self.nb += 1;
    }
}

impl Out<'_> {
    #[inline]
    fn vertex(&mut self, x: u32, y: u32, shift: u32) {
        self.vs[self.nv] = [x >> shift, y >> shift];
        self.nv += 1;
    }
}

/// The pointer pipeline appends to the mesh's buffers.
impl Sink for Mesh {
    fn tri(&mut self, a: u32, b: u32, c: u32, region: u32) {
        self.triangles.extend([a, b, c]);
        self.regions.push(region);
    }
    fn edge(&mut self, a: u32, b: u32, tag: u32) {
        self.boundary_edges.extend([a, b]);
        self.boundary_tags.push(tag);
    }
}

impl Ctx<'_> {
    /// The index of the vertex at grid point `v` (key units) owned by leaf `o`, which holds the
    /// cell north-east of `v`: `v` is its SW corner, or the midpoint of its S or W side.
    #[inline]
    fn at_owner(&self, o: u32, vx: u32, vy: u32, vbase: &[u32]) -> u32 {
        let k = self.leaves[o as usize];
        let (ox, oy) = (k.x(), k.y());
        let b = vbase[o as usize];
        if ox == vx && oy == vy {
            b
        } else if oy == vy {
            b + self.owned(o as usize).s_mid
        } else {
            b + self.owned(o as usize).w_mid
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn fill_leaf(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        vbase: &[u32],
        labels: &[u32],
        material: &impl Fn(u32) -> u32,
        shift: u32,
        out: &mut Out<'_>,
    ) {
        let k = self.leaves[i];
        let (x, y, s) = (k.x(), k.y(), k.side());
        let h = s / 2;
        let f = self.flags[i];
        let own = self.owned(i);
        let base = vbase[i];
        let finer = |side: usize| f & FINER[side] != 0;
        let (east_b, north_b) = (f & BORDER[E] != 0, f & BORDER[N] != 0);
        let steiner = self.steiner(i);

        // Owned vertices, in the fixed order of `Owned`.
        out.vertex(x, y, shift);
        if finer(S) {
            out.vertex(x + h, y, shift);
        }
        if finer(W) {
            out.vertex(x, y + h, shift);
        }
        if steiner {
            out.vertex(x + h, y + h, shift);
        }
        if east_b {
            out.vertex(x + s, y, shift);
        }
        if north_b {
            out.vertex(x, y + s, shift);
        }
        if east_b && north_b {
            out.vertex(x + s, y + s, shift);
        }

        // The others, through the east and north links (no searching): the SW child of a finer
        // east square links north to the NW child, which links north to the leaf at the NE corner.
        let (east, north) = (self.east[i], self.north[i]);
        let level = |j: u32| self.leaves[j as usize].level();
        let sw = base;
        // A coarser neighbour across a side has this leaf's corner as its SW corner or as the
        // midpoint of its side; which one follows from this leaf's place in its parent.
        let (lx, ly) = (k.child_index() & 1 != 0, k.child_index() & 2 != 0);
        let se = if east_b {
            base + own.se
        } else if level(east) < k.level() && ly {
            vbase[east as usize] + self.owned(east as usize).w_mid
        } else {
            vbase[east as usize]
        };
        let nw = if north_b {
            base + own.nw
        } else if level(north) < k.level() && lx {
            vbase[north as usize] + self.owned(north as usize).s_mid
        } else {
            vbase[north as usize]
        };
        let e_mid = || self.north[east as usize]; // owner of (x+s, y+h) when E is finer
        let n_mid = || north + 1; // the SE child of the finer north square
        let ne = match (east_b, north_b) {
            (true, true) => base + own.ne,
            (true, false) => {
                let p = if finer(N) { n_mid() } else { north };
                vbase[p as usize] + self.owned(p as usize).se
            }
            (false, true) => {
                let p = if finer(E) { e_mid() } else { east };
                vbase[p as usize] + self.owned(p as usize).nw
            }
            (false, false) => {
                if level(east) > k.level() {
                    self.at_owner(self.north[e_mid() as usize], x + s, y + s, vbase)
                } else if level(east) < k.level() && !ly {
                    // A coarser east leaf whose W midpoint is this corner.
                    vbase[east as usize] + self.owned(east as usize).w_mid
                } else {
                    self.at_owner(self.north[east as usize], x + s, y + s, vbase)
                }
            }
        };

        let vertices = LeafVertices {
            corners: [sw, se, ne, nw],
            mids: [
                finer(S).then(|| base + own.s_mid),
                finer(E).then(|| vbase[e_mid() as usize]),
                finer(N).then(|| vbase[n_mid() as usize]),
                finer(W).then(|| base + own.w_mid),
            ],
            centre: steiner.then(|| base + own.centre),
        };
        let dom = self.domain.is_some().then(|| self.leaf_domain(i));
        emit_leaf(&vertices, f, cell, labels[i], material, dom.as_ref(), out);
    }
}
