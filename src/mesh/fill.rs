//! The count and fill passes. **count**: each leaf's triangles, boundary edges and *owned*
//! vertices. A vertex is owned by the leaf that holds the unit cell to its north-east (clamped at
//! the border of Q), so a leaf owns its SW corner, the midpoints of its finer S and W sides, its
//! centre, and on the E / N border of Q its corners there (a bit each, [`own`]; with a mesh
//! domain only those inside); prefix sums give every leaf its slice of each output buffer. The
//! per-leaf counts run inside the labels walk (corrected by the domain's walk where a domain
//! changes them). **fill**: each leaf writes its vertices, triangles (counter-clockwise),
//! regions and boundary edges into its slices. Indices of vertices owned by a neighbour come
//! from that neighbour's slice base and the vertex's rank among the neighbour's (no searching).

use std::borrow::Cow;
use std::mem::MaybeUninit;
use std::ops::Range;

use rayon::prelude::*;

use crate::error::Error;
use crate::key::{Dir, Key, MAX_LEVEL};
use crate::layout::geom::Layout;
use crate::mesh::boundary::{CellInfo, E, N, S, W};
use crate::mesh::labels::label_of;
use crate::mesh::{
    emit_leaf, input_sides, offsets, prefetch, Ctx, LeafDomain, LeafVertices, Mesh, Sink, BORDER,
    CHUNK, FINER,
};
use crate::pages::release_front;
use crate::slices::{pairs, set_written, slots, split_slices, transposed, triples};

/// Chunks per wave of the fill (about a million leaves): a wave's pages are given back once it
/// is done, so the pages in flight are a few megabytes per buffer. Between two waves the
/// threads wait for each other and for the pages given back: on two threads, waves of a
/// quarter as many took the fill 1.16 of this one's time (1e7 board; peak RSS 24 MB lower).
const WAVE: usize = 256;

/// A leaf's owned vertices, one bit each, in the order they are numbered: SW, S-mid, W-mid,
/// centre, and on the border of Q the SE, NW and NE corners.
pub(super) mod own {
    pub const SW: u8 = 1;
    pub const S_MID: u8 = 2;
    pub const W_MID: u8 = 4;
    pub const CENTRE: u8 = 8;
    pub const SE: u8 = 16;
    pub const NW: u8 = 32;
    pub const NE: u8 = 64;
}

/// Every vertex a leaf with flag byte `f` owns (a mesh domain may leave some unused).
const fn owned_all(f: u8) -> u8 {
    let (e, n) = (f & BORDER[E] != 0, f & BORDER[N] != 0);
    let mut m = own::SW;
    if f & FINER[S] != 0 {
        m |= own::S_MID;
    }
    if f & FINER[W] != 0 {
        m |= own::W_MID;
    }
    if f & 15 != 0 {
        m |= own::CENTRE;
    }
    if e {
        m |= own::SE;
    }
    if n {
        m |= own::NW;
    }
    if e && n {
        m |= own::NE;
    }
    m
}

/// [`owned_all`] of every flag byte.
pub(super) const OWNED: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut f = 0;
    while f < 256 {
        t[f] = owned_all(f as u8);
        f += 1;
    }
    t
};

/// Per flag byte, the rank of each owned vertex (by bit position) among the leaf's owned
/// vertices when all are kept: the offset of its index from the leaf's first.
const RANK_ALL: [[u8; 8]; 256] = {
    let mut t = [[0u8; 8]; 256];
    let mut f = 0;
    while f < 256 {
        let m = OWNED[f];
        let mut b = 0;
        while b < 8 {
            t[f][b] = (m & ((1u8 << b) - 1)).count_ones() as u8;
            b += 1;
        }
        f += 1;
    }
    t
};

/// Bits set in `m` (a table: the default x86-64 target has no popcount instruction).
#[inline]
fn pop(m: u8) -> u32 {
    const POP: [u8; 128] = {
        let mut t = [0u8; 128];
        let mut i = 0;
        while i < 128 {
            t[i] = (i as u32).count_ones() as u8;
            i += 1;
        }
        t
    };
    POP[m as usize & 127] as u32
}

/// Where every leaf writes: its first owned vertex, and per chunk of leaves the totals
/// (owned vertices, triangles, boundary edges, leaves with triangles) and triangle offset.
pub(super) struct Plan {
    vbase: Vec<u32>,
    totals: Vec<[u32; 4]>,
    toff: Vec<usize>,
}

impl Plan {
    /// The vertex bases' buffer, for reuse.
    pub(super) fn into_vbase(self) -> Vec<u32> {
        self.vbase
    }
}

/// Whether a leaf with flag byte `flags` and record `cell` is one [`Ctx::fill_plain`] writes
/// and [`Ctx::count_leaf`] counts directly: no finer side, no side on the border of Q, no
/// diagonal in its record.
#[inline]
fn plain(flags: u8, cell: Option<&CellInfo>) -> bool {
    cell.is_none_or(|c| c.diag == 0) && flags == 0
}

/// Where a chunk's vertex bases drop (see [`Ctx::number_vertices`]): runs `(end, less)`, each
/// from the previous one's end (or the chunk's start) to `end` (exclusive, within the chunk),
/// whose bases drop by `less`; empty where none does.
pub(super) type Drops = Vec<(usize, u32)>;

impl Ctx<'_> {
    /// The vertices leaf `i` owns and numbers: all of [`owned_all`], or with a mesh domain the
    /// ones inside it (see `domain.rs`). A leaf the domain leaves alone keeps all it owns, so
    /// its mask is not stored.
    #[inline]
    fn vmask_of<const DOMAIN: bool>(&self, i: usize) -> u8 {
        if DOMAIN && self.dleaf.get(i) != 0 {
            self.vused.get(i)
        } else {
            OWNED[self.flags[i] as usize]
        }
    }

    /// The index of the vertex with bit `bit` of leaf `o`: its owner's first vertex and its
    /// rank among the owner's.
    #[inline]
    fn index<const DOMAIN: bool>(&self, o: u32, bit: u8, vbase: &[u32]) -> u32 {
        let o = o as usize;
        vbase[o] + self.rank::<DOMAIN>(o, bit)
    }

    /// How many vertices leaf `i` numbers: all it owns, or with a mesh domain those inside.
    #[inline]
    fn owned_count<const DOMAIN: bool>(&self, i: usize) -> u32 {
        // The rank of an eighth vertex, past the last.
        self.rank::<DOMAIN>(i, 1 << 7)
    }

    /// The rank of the vertex with bit `bit` among those leaf `o` numbers.
    #[inline]
    fn rank<const DOMAIN: bool>(&self, o: usize, bit: u8) -> u32 {
        if bit == own::SW {
            // Numbered first by its owner (where numbered at all): no table needed.
            0
        } else if DOMAIN && self.dleaf.get(o) != 0 {
            pop(self.vused.get(o) & (bit - 1))
        } else {
            RANK_ALL[self.flags[o] as usize][bit.trailing_zeros() as usize] as u32
        }
    }

    /// (triangles, boundary edges) of leaf `i`, with what the domain does there if there is one.
    #[inline]
    pub(super) fn counts(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        dom: Option<&LeafDomain>,
    ) -> (u32, u32) {
        let f = self.flags[i];
        if dom.is_some_and(|d| d.emits_nothing(cell)) {
            return (0, 0); // most of the leaves the domain acts at
        }
        let copper_edges = cell.map_or(0, |c| pop(input_sides(c, f)) + (c.diag != 0) as u32);
        if let Some(d) = dom {
            return self.domain_counts(i, cell, d, copper_edges);
        }
        let tris = if self.steiner(i) { 4 + pop(f & 15) } else { 2 };
        (tris, pop(f >> 4) + copper_edges)
    }

    /// (triangles, boundary edges) of leaf `i` inside the domain, as the emitter writes them.
    #[inline]
    fn domain_counts(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        d: &LeafDomain,
        copper_edges: u32,
    ) -> (u32, u32) {
        let f = self.flags[i];
        let inside = |side: usize| (d.sides >> side & 1) as u32;
        let cut = d.cut.is_some() || cell.is_some_and(|c| c.diag != 0);
        let tris = if cut {
            inside(S) + inside(N)
        } else if inside(S) == 0 {
            0
        } else if self.steiner(i) {
            4 + pop(f & 15)
        } else {
            2
        };
        let mut edges = copper_edges + d.cut.is_some() as u32;
        for (side, bit) in [(E, 0), (N, 2)] {
            if f & BORDER[side] == 0 {
                let across = d.across >> bit;
                let halves = if f & FINER[side] != 0 { 3 } else { 1 };
                edges += ((across ^ (inside(side) as u8 * 3)) & halves).count_ones();
            }
        }
        for side in [S, E, N, W] {
            edges += (f & BORDER[side] != 0) as u32 * inside(side);
        }
        (tris, edges)
    }

    /// Counts leaf `i` (with its features' boundary record) into its chunk's totals `t`
    /// (owned vertices, triangles, boundary edges, whether it has triangles), its first vertex
    /// (within the chunk) into `slot`, as if there were no domain; `t` becomes all `u32::MAX`
    /// if the tree is not an edge-balanced refinement of the layout's.
    #[inline]
    pub(super) fn count_leaf(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        slot: &mut u32,
        t: &mut [u32; 4],
    ) {
        if t[0] == u32::MAX {
            return;
        }
        if plain(self.flags[i], cell) {
            // What `fill_plain` writes: its SW corner, two triangles, and the input edges its
            // record puts on its S or W side.
            let b = cell.map_or(0, |c| (c.sides[S] != 0) as u32 + (c.sides[W] != 0) as u32);
            *slot = t[0];
            *t = [t[0] + 1, t[1] + 2, t[2] + b, t[3] + 1];
            return;
        }
        if cell.is_some_and(|c| c.diag != 0) && self.steiner(i) || !self.side_balanced(i) {
            // Neither happens for a balanced tree of the layout: a cut cell is a unit square,
            // and a finer side has exactly two leaves.
            *t = [u32::MAX; 4];
        }
        if t[0] == u32::MAX {
            return;
        }
        let (tr, b) = self.counts(i, cell, None);
        *slot = t[0];
        t[0] += self.owned_count::<false>(i);
        t[1] += tr;
        t[2] += b;
        t[3] += (tr > 0) as u32;
    }

    /// With a domain, once every leaf's kept vertices are marked: the chunks' vertex counts in
    /// `totals[..][0]`, and per chunk where its vertex bases drop, and by how much
    /// ([`Drops`], applied by [`Ctx::plan_from`] as it adds the chunks' offsets). The labels
    /// walk numbered every leaf as keeping all it owns; only the leaves the domain acts at may
    /// keep fewer, so the bases after each of them drop by what it does not keep.
    pub(super) fn number_vertices(&self, totals: &mut [[u32; 4]]) -> Vec<Drops> {
        let n = self.leaves.len();
        totals
            .par_iter_mut()
            .enumerate()
            .map(|(ci, t)| {
                let mut drops = Vec::new();
                if t[0] == u32::MAX {
                    return drops;
                }
                let first = ci * CHUNK;
                let len = CHUNK.min(n - first);
                // Each acted leaf ends a run of bases that drop alike (itself included); the
                // chunk's end ends the last. Wrapping: the counts are exact modulo 2^32, and
                // the true ones fit.
                // A run that drops as the one before extends it.
                let push = |drops: &mut Drops, end: usize, less: u32| match drops.last_mut() {
                    Some(last) if last.1 == less => last.0 = end,
                    _ => drops.push((end, less)),
                };
                let mut less = 0u32;
                for &i in self.acted_in(first..first + len) {
                    let i = i as usize;
                    push(&mut drops, i + 1 - first, less);
                    less = less
                        .wrapping_add(self.owned_count::<false>(i))
                        .wrapping_sub(self.owned_count::<true>(i));
                }
                if !drops.is_empty() {
                    push(&mut drops, len, less);
                }
                t[0] = t[0].wrapping_sub(less);
                drops
            })
            .collect()
    }

    /// The plan from the per-leaf vertex bases within their chunks and the chunks' totals.
    pub(super) fn plan_from(
        &self,
        mut vbase: Vec<u32>,
        totals: Vec<[u32; 4]>,
        drops: &[Drops],
    ) -> Result<Plan, Error> {
        if totals.iter().any(|t| t[0] == u32::MAX) {
            return Err(Error::InvalidTree(
                "the tree is not edge-balanced, or not a refinement of the layout's".into(),
            ));
        }
        let col = |c: usize| totals.iter().map(|t| t[c]).collect::<Vec<u32>>();
        let (voff, nv) = offsets(&col(0));
        let toff = offsets(&col(1)).0;
        if nv >= u32::MAX as usize {
            return Err(Error::InvalidTree(
                "too many vertices for u32 indices".into(),
            ));
        }
        vbase
            .par_chunks_mut(CHUNK)
            .zip(voff.par_iter())
            .enumerate()
            .for_each(|(ci, (vb, &o))| {
                // Without drops, one run of the whole chunk.
                let whole = [(vb.len(), 0)];
                let runs = drops
                    .get(ci)
                    .filter(|d| !d.is_empty())
                    .map_or(&whole[..], |d| d);
                let mut from = 0;
                for &(end, less) in runs {
                    let add = (o as u32).wrapping_sub(less);
                    vb[from..end]
                        .iter_mut()
                        .for_each(|v| *v = v.wrapping_add(add));
                    from = end;
                }
            });
        Ok(Plan {
            vbase,
            totals,
            toff,
        })
    }

    /// The fill pass, into `mesh`'s buffers (their allocations reused where large enough).
    ///
    /// A leaf reads only its own and later leaves' keys, links, flags, labels, vertex bases
    /// and records (its E and N neighbours, and theirs, come after it in Morton order). So the
    /// fill runs in waves of chunks, and after each gives back the pages of those buffers (the
    /// keys' only if the tree was handed over) before the next wave's first leaf: the output
    /// grows into memory the inputs leave, and the peak is about the output, not the output
    /// plus everything the fill reads.
    pub(super) fn fill(
        &mut self,
        layout: &Layout,
        plan: &mut Plan,
        labels: &mut Vec<u32>,
        placeholders: &[Vec<u32>],
        mesh: &mut Mesh,
    ) {
        let n = self.leaves.len();
        let (totals, toff) = (&plan.totals, &plan.toff);
        // By label: 0 (no feature) first, then each feature's.
        let materials: Vec<u32> = std::iter::once(0)
            .chain(layout.features().iter().map(|f| f.material))
            .collect();
        mesh.size_log2 = layout.size_log2();
        // Per chunk its owned vertices, triangles, boundary edges and leaves with triangles;
        // the outputs' lengths are their sums, so the chunks' slices cover the outputs.
        let col = |t: usize| -> Vec<usize> { totals.iter().map(|x| x[t] as usize).collect() };
        let [lv, lt, lb, ll] = [0, 1, 2, 3].map(col);
        let [nv, nt, nb, nl]: [usize; 4] = [&lv, &lt, &lb, &ll].map(|l| l.iter().sum());
        // Each chunk writes its slices of the outputs front to back, once (see `Out::finish`).
        let vs = split_slices(transposed(slots(&mut mesh.vertices, nv)), &lv);
        let ts = split_slices(triples(slots(&mut mesh.triangles, 3 * nt)), &lt);
        let rs = split_slices(slots(&mut mesh.regions, nt), &lt);
        let bs = split_slices(pairs(slots(&mut mesh.boundary_edges, 2 * nb)), &lb);
        let bt = split_slices(slots(&mut mesh.boundary_tags, nb), &lb);
        let (ls, last) = slots(&mut mesh.leaf_offsets, nl + 1).split_at_mut(nl);
        last[0] = MaybeUninit::new(nt as u32);
        let ls = split_slices(ls, &ll);
        let shift = MAX_LEVEL - layout.size_log2();
        let mut parts: Vec<_> = vs
            .into_iter()
            .zip(ts)
            .zip(rs)
            .zip(bs)
            .zip(bt)
            .zip(ls)
            .collect();
        for (w, wave) in parts.chunks_mut(WAVE).enumerate() {
            let (this, labs) = (&*self, &labels[..]);
            let sh = Shared {
                vbase: &plan.vbase,
                materials: &materials,
                shift,
            };
            wave.par_iter_mut().enumerate().for_each(|(j, part)| {
                let (((((vs, ts), rs), bs), bt), ls) = part;
                let ci = w * WAVE + j;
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
                let leaves = first..(first + CHUNK).min(n);
                let mut firsts = Firsts {
                    ls,
                    start: toff[ci],
                    next: 0,
                };
                let labs = (&labs[first..], &placeholders[ci][..]);
                this.fill_chunk(leaves, labs, &sh, &mut out, &mut firsts);
                out.finish();
                firsts.finish();
            });
            let next = (w + 1) * WAVE * CHUNK;
            if next < n {
                let cells_read = self.cell_cursor(next);
                release_front(&mut self.cells, cells_read);
                release_front(&mut self.east, next);
                release_front(&mut self.north, next);
                release_front(&mut self.flags, next);
                release_front(&mut plan.vbase, next);
                release_front(labels, next);
                if let Cow::Owned(leaves) = &mut self.leaves {
                    release_front(leaves, next);
                }
            }
        }
        // SAFETY: the chunks' slices cover each output's slots but the last leaf offset's
        // (written above), and each chunk wrote all of its slices (`Out::finish`,
        // `Firsts::finish`).
        #[allow(unsafe_code)]
        unsafe {
            set_written(&mut mesh.vertices, nv);
            set_written(&mut mesh.triangles, 3 * nt);
            set_written(&mut mesh.regions, nt);
            set_written(&mut mesh.boundary_edges, 2 * nb);
            set_written(&mut mesh.boundary_tags, nb);
            set_written(&mut mesh.leaf_offsets, nl + 1);
        }
    }

    /// Fills the leaves `leaves` of one chunk (labels `labs`, from the chunk's first, with the
    /// labels of the chunk's placeholders; see [`label_of`]) into `out`, noting each one's
    /// first triangle in `firsts`. The leaves the domain acts at, few (they follow its
    /// boundary), are filled apart; the runs between them, and the whole chunk without a
    /// domain, as if there were none, so that such a run tests nothing.
    #[inline]
    fn fill_chunk(
        &self,
        leaves: Range<usize>,
        (labs, placeholders): (&[u32], &[u32]),
        sh: &Shared<'_>,
        out: &mut Out<'_>,
        firsts: &mut Firsts<'_>,
    ) {
        let mut c = self.cell_cursor(leaves.start);
        let mut from = leaves.start;
        // Each acted leaf ends a run; the chunk's end ends the last.
        let acted = self
            .acted_in(leaves.clone())
            .iter()
            .map(|&i| Some(i as usize));
        for stop in acted.chain([None]) {
            let end = stop.unwrap_or(leaves.end);
            let labs = &labs[from - leaves.start..];
            self.fill_run(from..end, (labs, placeholders), &mut c, sh, out, firsts);
            let Some(i) = stop else { break };
            let before = out.nt;
            let cell = self.cell(i, &mut c);
            let label = label_of(labs[i - from], placeholders);
            self.fill_domain_leaf(i, cell, label, sh, out);
            firsts.note(before, out.nt);
            from = i + 1;
        }
    }

    /// Fills the leaves `run` (labels `labs` from the run's first, as in [`Ctx::fill_chunk`]),
    /// which the domain, if any, leaves alone, as if there were none: with the domain's vertex
    /// bases the ranks are the same. Such a leaf keeps all it owns. Of another owner it takes
    /// the SW corner (rank 0 either way) or, where that owner is coarser, a midpoint of its S
    /// or W side; such an owner spans the leaf's N or E side, so it is the N or E neighbour,
    /// whose touching piece is inside; being larger than a unit square, which alone the
    /// domain's boundary cuts, it is wholly inside and keeps all it owns too.
    #[inline]
    fn fill_run(
        &self,
        run: Range<usize>,
        (labs, placeholders): (&[u32], &[u32]),
        c: &mut usize,
        sh: &Shared<'_>,
        out: &mut Out<'_>,
        firsts: &mut Firsts<'_>,
    ) {
        // The run's own values of each leaf, sliced once (no bounds check per leaf).
        let r = run.clone();
        let own = (self.leaves[r.clone()].iter())
            .zip(&self.east[r.clone()])
            .zip(&self.north[r.clone()])
            .zip(&self.flags[r.clone()])
            .zip(&sh.vbase[r]);
        for ((i, &label), ((((&key, &east), &north), &flags), &sw)) in run.zip(labs).zip(own) {
            if let Some((n, e)) = self.ahead(i) {
                prefetch(&self.leaves, n);
                prefetch(sh.vbase, n);
                prefetch(&self.flags, n);
                // And the east one's north link, for the owner of the NE corner.
                prefetch(&self.leaves, e);
                prefetch(sh.vbase, e);
                prefetch(&self.north, e);
            }
            let cell = self.copper().at(key, c);
            let label = label_of(label, placeholders);
            let before = out.nt;
            if plain(flags, cell) {
                let leaf = Own {
                    key,
                    east,
                    north,
                    sw,
                };
                self.fill_plain(leaf, cell, label, sh, out);
            } else {
                self.fill_leaf::<false>(i, cell, label, sh, out, None);
            }
            firsts.note(before, out.nt);
        }
    }

    /// [`Ctx::fill_leaf`] for a leaf the domain does something at: few (they follow the
    /// domain's boundary), so not inlined into the chunk's loop (inlined, it cost every leaf
    /// of the loop a few instructions).
    #[cold]
    #[inline(never)]
    fn fill_domain_leaf(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        label: u32,
        sh: &Shared<'_>,
        out: &mut Out<'_>,
    ) {
        let d = self.leaf_domain(i);
        if d.is_some_and(|d| d.emits_nothing(cell)) {
            // Outside, with its E and N neighbours: no triangle, no edge, only the vertices it
            // owns on the domain's boundary. Most of the leaves the domain acts at are such.
            self.own_vertices::<true>(i, sh.shift, out);
        } else {
            self.fill_leaf::<true>(i, cell, label, sh, out, d.as_ref());
        }
    }

    /// The owner `o` of leaf `k`'s NE corner, the leaf north of leaf `e` (the one holding the
    /// cell just east of `k`'s NE corner, below it), and the corner's bit among `o`'s
    /// vertices: `o`'s SW corner if `o` is no larger than `k` (the corner is on `o`'s grid),
    /// else its SW corner or the midpoint of its S or W side (compared on the Morton lanes
    /// with the same-size quadrant north-east of `k`, which exists: this is asked only where
    /// neither the E nor the N side of `k` is on the border of Q).
    #[inline]
    fn ne_owner(&self, e: u32, k: Key) -> (u32, u8) {
        let o = self.north[e as usize];
        let ko = self.leaves[o as usize];
        if ko.level() >= k.level() {
            return (o, own::SW);
        }
        let v = k.neighbour(Dir::NE).unwrap_or(k);
        let bit = if ko.same_y(v) {
            if ko.same_x(v) {
                own::SW
            } else {
                own::S_MID
            }
        } else {
            own::W_MID
        };
        (o, bit)
    }

    /// Leaf `i`'s vertices, each named by `mine(bit)` if the leaf owns it, else by
    /// `theirs(owner, bit)`, with its bit in [`own`]. The owners are found through the east
    /// and north links (no searching): the SW child of a finer east square links north to the
    /// NW child, which links north to the leaf at the NE corner.
    #[inline(always)]
    pub(super) fn vertices_by<T>(
        &self,
        i: usize,
        mine: impl Fn(u8) -> T,
        theirs: impl Fn(u32, u8) -> T,
    ) -> LeafVertices<T> {
        let k = self.leaves[i];
        let f = self.flags[i];
        let finer = |side: usize| f & FINER[side] != 0;
        let (east_b, north_b) = (f & BORDER[E] != 0, f & BORDER[N] != 0);
        let (east, north) = (self.east[i], self.north[i]);
        let level = |j: u32| self.leaves[j as usize].level();
        // A coarser neighbour across a side has this leaf's corner as its SW corner or as the
        // midpoint of its side; which one follows from this leaf's place in its parent.
        let (lx, ly) = (k.child_index() & 1 != 0, k.child_index() & 2 != 0);
        let se = if east_b {
            mine(own::SE)
        } else if level(east) < k.level() && ly {
            theirs(east, own::W_MID)
        } else {
            theirs(east, own::SW)
        };
        let nw = if north_b {
            mine(own::NW)
        } else if level(north) < k.level() && lx {
            theirs(north, own::S_MID)
        } else {
            theirs(north, own::SW)
        };
        let e_mid = || self.north[east as usize]; // owner of (x+s, y+h) when E is finer
        let n_mid = || north + 1; // the SE child of the finer north square
        let ne = match (east_b, north_b) {
            (true, true) => mine(own::NE),
            (true, false) => theirs(if finer(N) { n_mid() } else { north }, own::SE),
            (false, true) => theirs(if finer(E) { e_mid() } else { east }, own::NW),
            (false, false) => {
                if level(east) > k.level() {
                    let (o, bit) = self.ne_owner(e_mid(), k);
                    theirs(o, bit)
                } else if level(east) < k.level() && !ly {
                    // A coarser east leaf whose W midpoint is this corner.
                    theirs(east, own::W_MID)
                } else {
                    let (o, bit) = self.ne_owner(east, k);
                    theirs(o, bit)
                }
            }
        };
        LeafVertices {
            corners: [mine(own::SW), se, ne, nw],
            mids: [
                finer(S).then(|| mine(own::S_MID)),
                finer(E).then(|| theirs(e_mid(), own::SW)),
                finer(N).then(|| theirs(n_mid(), own::SW)),
                finer(W).then(|| mine(own::W_MID)),
            ],
            centre: self.steiner(i).then(|| mine(own::CENTRE)),
        }
    }

    /// [`Ctx::fill_leaf`] for the commonest leaves, three in four on a board: those
    /// [`plain`] picks (with a domain, among those it leaves alone). Such a leaf numbers
    /// its SW corner only, is two triangles, and has boundary edges only where its record puts
    /// them on its S or W side; its other corners are its E, N and NE owners' SW corners or
    /// side midpoints, picked as in [`Ctx::vertices_by`]. (On the 1e6 board, where 73 % of
    /// the leaves take it, it took the fill from 341 to 308 instructions per leaf.)
    #[inline]
    fn fill_plain(
        &self,
        leaf: Own,
        cell: Option<&CellInfo>,
        label: u32,
        sh: &Shared<'_>,
        out: &mut Out<'_>,
    ) {
        let (vbase, shift) = (sh.vbase, sh.shift);
        let Own {
            key: k,
            east,
            north,
            sw,
        } = leaf;
        // Every leaf owns its SW corner.
        out.vertex(k.x() >> shift, k.y() >> shift);
        let at = |o: u32, bit: u8| self.index::<false>(o, bit, vbase);
        let at_ne = || {
            let (o, bit) = self.ne_owner(east, k);
            at(o, bit)
        };
        let coarser = |j: u32| self.leaves[j as usize].level() < k.level();
        // A coarser east leaf has this leaf's SE corner (an upper child's) or NE corner (a
        // lower child's) as its W midpoint.
        let (se, ne) = match (coarser(east), k.child_index() & 2 != 0) {
            (true, false) => (at(east, own::SW), at(east, own::W_MID)),
            (true, true) => (at(east, own::W_MID), at_ne()),
            (false, _) => (at(east, own::SW), at_ne()),
        };
        let nw = if coarser(north) && k.child_index() & 1 != 0 {
            at(north, own::S_MID)
        } else {
            at(north, own::SW)
        };
        let region = sh.material(label);
        out.tris([[sw, se, ne], [sw, ne, nw]], region);
        if let Some(c) = cell {
            // As `emit_leaf` writes them: its N and E sides are another cell's S and W.
            if c.sides[S] != 0 {
                out.edge(sw, se, c.sides[S] >> 1);
            }
            if c.sides[W] != 0 {
                out.edge(nw, sw, c.sides[W] >> 1);
            }
        }
    }

    /// Leaf `i`'s vertices, triangles and boundary edges, with its vertex ranks among those
    /// kept by a domain if `DOMAIN`, and `dom`, what the domain does at the leaf (see
    /// [`Ctx::leaf_domain`]), if anything.
    #[inline]
    fn fill_leaf<const DOMAIN: bool>(
        &self,
        i: usize,
        cell: Option<&CellInfo>,
        label: u32,
        sh: &Shared<'_>,
        out: &mut Out<'_>,
        dom: Option<&LeafDomain>,
    ) {
        let vbase = sh.vbase;
        self.own_vertices::<DOMAIN>(i, sh.shift, out);
        let base = vbase[i];
        let vertices = self.vertices_by(
            i,
            |bit| base + self.rank::<DOMAIN>(i, bit),
            |o, bit| self.index::<DOMAIN>(o, bit, vbase),
        );
        let f = self.flags[i];
        emit_leaf(&vertices, f, cell, label, &|l| sh.material(l), dom, out);
    }

    /// Writes the vertices leaf `i` owns and numbers (see [`Ctx::vmask_of`]), in the order of
    /// `own`; `shift` turns key units into grid units.
    #[inline(always)]
    fn own_vertices<const DOMAIN: bool>(&self, i: usize, shift: u32, out: &mut Out<'_>) {
        let k = self.leaves[i];
        // In grid units (a leaf with a Steiner centre is at least two units wide).
        let (x, y, s) = (k.x() >> shift, k.y() >> shift, k.side() >> shift);
        let h = s / 2;
        let f = self.flags[i];
        let m = self.vmask_of::<DOMAIN>(i);
        let mut vertex = |bit: u8, dx: u32, dy: u32| {
            if m & bit != 0 {
                out.vertex(x + dx, y + dy);
            }
        };
        vertex(own::SW, 0, 0);
        if f & 15 != 0 {
            vertex(own::S_MID, h, 0);
            vertex(own::W_MID, 0, h);
            vertex(own::CENTRE, h, h);
        }
        if f & (BORDER[E] | BORDER[N]) != 0 {
            vertex(own::SE, s, 0);
            vertex(own::NW, 0, s);
            vertex(own::NE, s, s);
        }
    }
}

/// What the fill of every leaf of a wave reads besides the passes' per-leaf buffers.
struct Shared<'a> {
    /// Each leaf's first vertex index.
    vbase: &'a [u32],
    /// By label: 0 (no feature) first, then each feature's material.
    materials: &'a [u32],
    /// Key units to grid units: a right shift.
    shift: u32,
}

impl Shared<'_> {
    /// The region of the triangles of a leaf with label `lab`.
    #[inline]
    fn material(&self, lab: u32) -> u32 {
        self.materials[lab as usize]
    }
}

/// A chunk's output slices and how far each is filled.
struct Out<'a> {
    vs: &'a mut [[MaybeUninit<u32>; 2]],
    ts: &'a mut [[MaybeUninit<u32>; 3]],
    rs: &'a mut [MaybeUninit<u32>],
    bs: &'a mut [[MaybeUninit<u32>; 2]],
    bt: &'a mut [MaybeUninit<u32>],
    nv: usize,
    nt: usize,
    nb: usize,
}

/// What the short path reads of a leaf itself: its key, east and north links, and first
/// vertex.
#[derive(Clone, Copy)]
struct Own {
    key: Key,
    east: u32,
    north: u32,
    sw: u32,
}

/// Where a chunk's leaves that have triangles start among the triangles, in order.
struct Firsts<'a> {
    ls: &'a mut [MaybeUninit<u32>],
    /// The chunk's first triangle.
    start: usize,
    /// The next slot of `ls`.
    next: usize,
}

impl Firsts<'_> {
    /// Notes a leaf that took the triangles `before..after` of the chunk, if any.
    #[inline]
    fn note(&mut self, before: usize, after: usize) {
        if after > before {
            self.ls[self.next] = MaybeUninit::new((self.start + before) as u32);
            self.next += 1;
        }
    }

    /// Writes zeros into the slots the chunk's leaves left, as [`Out::finish`] does.
    fn finish(&mut self) {
        self.ls[self.next..].fill(MaybeUninit::new(0));
    }
}

impl Sink for Out<'_> {
    #[inline]
    fn tri(&mut self, a: u32, b: u32, c: u32, region: u32) {
        self.ts[self.nt] = [
            MaybeUninit::new(a),
            MaybeUninit::new(b),
            MaybeUninit::new(c),
        ];
        self.rs[self.nt] = MaybeUninit::new(region);
        self.nt += 1;
    }
    #[inline]
    fn edge(&mut self, a: u32, b: u32, tag: u32) {
        self.bs[self.nb] = [MaybeUninit::new(a), MaybeUninit::new(b)];
        self.bt[self.nb] = MaybeUninit::new(tag);
        self.nb += 1;
    }
}

impl Out<'_> {
    /// `K` triangles of one region, the slices' bounds checked once for all.
    #[inline]
    fn tris<const K: usize>(&mut self, t: [[u32; 3]; K], region: u32) {
        let at = self.nt..self.nt + K;
        for (d, [a, b, c]) in self.ts[at.clone()].iter_mut().zip(t) {
            *d = [
                MaybeUninit::new(a),
                MaybeUninit::new(b),
                MaybeUninit::new(c),
            ];
        }
        self.rs[at].fill(MaybeUninit::new(region));
        self.nt += K;
    }

    #[inline]
    fn vertex(&mut self, x: u32, y: u32) {
        self.vs[self.nv] = [MaybeUninit::new(x), MaybeUninit::new(y)];
        self.nv += 1;
    }

    /// Writes zeros into what the chunk's leaves left of its slices: nothing, as the counts
    /// are exact, but so every slot of the outputs is written whatever the counts say.
    fn finish(&mut self) {
        self.vs[self.nv..].fill([MaybeUninit::new(0); 2]);
        self.ts[self.nt..].fill([MaybeUninit::new(0); 3]);
        self.rs[self.nt..].fill(MaybeUninit::new(0));
        self.bs[self.nb..].fill([MaybeUninit::new(0); 2]);
        self.bt[self.nb..].fill(MaybeUninit::new(0));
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
