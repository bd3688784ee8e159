//! GenerateMesh: the balanced leaves streamed into a conforming 45°/90° triangle mesh.
//!
//! Per leaf, the book's three cases (SPEC, "The mesh"):
//! 1. a unit square cut by an input edge: split along that diagonal;
//! 2. only its four corners on its boundary: split along the SW–NE diagonal (the fixed rule);
//! 3. otherwise a Steiner vertex at the centre, joined to every boundary vertex (the corners
//!    and the midpoints of the sides whose neighbour is finer).
//!
//! The pass is a few parallel sweeps over the Morton-ordered leaves, one file each:
//! `boundary.rs` (the boundary records, sorted by cell), `links.rs` (east and north neighbours,
//! finer sides), `labels.rs` (regions along Morton order, and the counts in the same walk),
//! `inside.rs` (which pieces of each leaf lie inside the mesh domain), `domain.rs` (what the
//! domain keeps and where it changes the counts), `fill.rs` (counts, prefix sums, and every
//! leaf writing its slices through the per-leaf emitter of `emit.rs`).
//! [`Mesh::from_tree_timed`] times each.
//!
//! The output does not depend on the number of threads: every slot is fixed by the prefix sums.

pub(crate) mod boundary;
mod domain;
mod emit;
mod fill;
mod inside;
mod labels;
mod links;
pub(crate) mod locate;
mod validate;

use emit::input_sides;
pub(crate) use emit::{emit_leaf, seed_labels, LeafDomain, LeafVertices, Sink, BORDER, FINER};
use inside::domain_sides;
use links::{links, Links};

pub use validate::MeshStats;

use std::borrow::Cow;
use std::time::Instant;

use crate::error::Error;
use crate::key::{Dir, Key};
use crate::layout::geom::Layout;
use crate::mesh::boundary::{boundary_cells_into, CellInfo, E, N};
use crate::slices::{Sparse, SPARSE_BLOCK};
use crate::tree::LinearTree;
use crate::tree::{gallop, Balance};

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

/// Boundary records sorted by cell, merged with the Morton-ordered leaves.
#[derive(Clone, Copy)]
struct Records<'a> {
    cells: &'a [CellInfo],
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
        // Past a record once it is found, so that for the next leaf the loop above does not
        // iterate (its exit would be a branch mispredicted about once per record).
        let hit = r.key == leaf;
        *c += hit as usize;
        hit.then_some(r)
    }

    /// The record of a unit leaf cut by a diagonal.
    fn cut_at(&self, leaf: Key) -> Option<&'a CellInfo> {
        // Only unit cells have records: no search for a larger leaf.
        if self.cells.first()?.key.level() != leaf.level() {
            return None;
        }
        let at = self.cells.binary_search_by_key(&leaf, |c| c.key).ok()?;
        Some(&self.cells[at]).filter(|c| c.diag != 0)
    }
}

/// Everything the passes share.
struct Ctx<'a> {
    /// The tree's leaves: borrowed, or handed over (see [`Mesh::from_owned_tree_in`]), in
    /// which case the fill gives back their pages as it goes, like its other inputs'.
    leaves: Cow<'a, [Key]>,
    /// The features' boundary records (owned, so that the fill can give back the pages it has
    /// read for the last time; see [`Ctx::copper`]).
    cells: Vec<CellInfo>,
    /// Leaf holding the cell east of / north of the leaf's SW corner, or NONE at the border.
    east: Vec<u32>,
    north: Vec<u32>,
    flags: Vec<u8>,
    /// With a domain: what it does at each leaf ([`LeafDomain::pack`]: 0 where nothing).
    dleaf: Sparse<u16>,
    /// With a domain: the vertices each leaf owns that lie in it (see `fill::own`), where
    /// `dleaf` is not 0 (elsewhere the leaf keeps all it owns).
    vused: Sparse<u8>,
    /// With a domain: the leaves where `dleaf` is not 0, in order.
    dacted: Vec<u32>,
}

/// Leaves per chunk of the parallel passes: a block of the domain's [`Sparse`] values.
const CHUNK: usize = SPARSE_BLOCK;

/// How many leaves ahead the labels walk and the fill fetch what they will read of a later
/// leaf's north (and, for the fill, east) neighbour. That neighbour is far away in Morton
/// order for a leaf at the top (east side) of its quadrant, so its key, vertex base, flags and
/// links would be cache misses when read; fetched this far ahead they mostly are not (1e7
/// board, one thread: the fill took 0.80 of its time without the prefetches, the labels walk
/// 0.96; shorter distances gained less, see `docs/BENCHMARKS.md`).
const AHEAD: usize = 256;

/// Asks the CPU to fetch the cache line of `s[i]` into its caches. Any `i` will do: the
/// address of one out of range (such as [`NONE`]'s) is fetched or ignored, never read.
#[inline(always)]
#[allow(unsafe_code)]
fn prefetch<T>(s: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch is a hint: it reads nothing into the program and never faults,
        // whatever the address, and `wrapping_add` makes no claim about the pointer.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(s.as_ptr().wrapping_add(i).cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, i);
}

impl Ctx<'_> {
    /// The leaves north and east of leaf `i + AHEAD`, if it exists (see [`AHEAD`]).
    #[inline]
    fn ahead(&self, i: usize) -> Option<(usize, usize)> {
        let j = i + AHEAD;
        (j < self.north.len() && j < self.east.len())
            .then(|| (self.north[j] as usize, self.east[j] as usize))
    }

    #[inline]
    fn steiner(&self, i: usize) -> bool {
        self.flags[i] & 15 != 0
    }

    /// The leaf holding the unit cell across side `d` (W or S) of leaf `i`'s SW cell, `None`
    /// at the border of Q: an earlier leaf, found by galloping back from `i`.
    #[inline]
    fn across_sw_cell(&self, i: usize, d: Dir) -> Option<usize> {
        let cell = self.leaves[i].first_cell().neighbour(d)?;
        Some(gallop(&self.leaves, i, cell))
    }

    /// Where a side is finer, its second leaf is one level finer (then so is the first: were
    /// it finer still, so would be the leaf after it, in the same quadrant). With the links'
    /// check of coarser neighbours this makes the balance check complete: a leaf two or more
    /// levels finer than its neighbour lies across the neighbour's E or N side (seen here) or
    /// has the neighbour across its own E or N side (seen by the links).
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
        self.copper().at(self.leaves[i], c)
    }

    fn cell_cursor(&self, first_leaf: usize) -> usize {
        self.copper().cursor(self.leaves[first_leaf])
    }

    /// The features' boundary records.
    fn copper(&self) -> Records<'_> {
        Records { cells: &self.cells }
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
        Mesh::from_tree_timed(layout, tree).map(|(mesh, _)| mesh)
    }

    /// [`Mesh::from_tree`], also giving the time each pass took (for benchmarks).
    pub fn from_tree_timed(layout: &Layout, tree: &LinearTree) -> Result<(Mesh, MeshTimes), Error> {
        let mut mesh = Mesh::default();
        let times = Mesh::from_tree_in(layout, tree, &mut MeshScratch::default(), &mut mesh)?;
        Ok((mesh, times))
    }

    /// [`Mesh::from_tree_timed`] for a tree not needed afterwards: the mesh pass gives back
    /// the memory of its leaves as it reads them for the last time, so the peak memory is
    /// about the mesh's alone (a tenth less on a large board; a [`crate::Mesher`] does this
    /// too).
    pub fn from_owned_tree_timed(
        layout: &Layout,
        tree: LinearTree,
    ) -> Result<(Mesh, MeshTimes), Error> {
        let mut mesh = Mesh::default();
        let scratch = &mut MeshScratch::default();
        let times = Mesh::from_owned_tree_in(layout, tree, scratch, &mut mesh).0?;
        Ok((mesh, times))
    }

    /// [`Mesh::from_tree_timed`] with its working buffers taken from, and left in, `scratch`,
    /// writing into `out`'s buffers (left as they were on an error).
    pub(crate) fn from_tree_in(
        layout: &Layout,
        tree: &LinearTree,
        scratch: &mut MeshScratch,
        out: &mut Mesh,
    ) -> Result<MeshTimes, Error> {
        check_tree(layout, tree, scratch)?;
        Mesh::mesh_leaves(layout, Cow::Borrowed(tree.leaves()), scratch, out).0
    }

    /// [`Mesh::from_tree_in`] for a tree handed over: the fill gives back the pages of its
    /// leaves once it has read them for the last time, so the peak memory is about the mesh
    /// alone. Gives back the leaves' buffer too, for reuse: its contents are unspecified.
    pub(crate) fn from_owned_tree_in(
        layout: &Layout,
        tree: LinearTree,
        scratch: &mut MeshScratch,
        out: &mut Mesh,
    ) -> (Result<MeshTimes, Error>, Vec<Key>) {
        if let Err(e) = check_tree(layout, &tree, scratch) {
            return (Err(e), tree.into_leaves());
        }
        let (result, leaves) =
            Mesh::mesh_leaves(layout, Cow::Owned(tree.into_leaves()), scratch, out);
        (result, leaves.into_owned())
    }

    /// The mesh pass over leaves that [`check_tree`] has let through; gives the leaves back.
    fn mesh_leaves<'a>(
        layout: &Layout,
        leaves: Cow<'a, [Key]>,
        scratch: &mut MeshScratch,
        out: &mut Mesh,
    ) -> (Result<MeshTimes, Error>, Cow<'a, [Key]>) {
        let Links { east, north, flags } = std::mem::take(&mut scratch.links);
        let mut ctx = Ctx {
            leaves,
            cells: std::mem::take(&mut scratch.cells),
            east,
            north,
            flags,
            dleaf: std::mem::take(&mut scratch.dleaf),
            vused: std::mem::take(&mut scratch.vused),
            dacted: Vec::new(),
        };
        let result = ctx.passes(layout, scratch, out);
        // The buffers go back for the next call.
        scratch.dleaf = ctx.dleaf;
        scratch.vused = ctx.vused;
        scratch.links = Links {
            east: ctx.east,
            north: ctx.north,
            flags: ctx.flags,
        };
        scratch.cells = ctx.cells;
        (result, ctx.leaves)
    }
}

impl Ctx<'_> {
    /// The mesh pass's passes in order, each timed, into `out`.
    fn passes(
        &mut self,
        layout: &Layout,
        scratch: &mut MeshScratch,
        out: &mut Mesh,
    ) -> Result<MeshTimes, Error> {
        let mut times = MeshTimes::default();
        let mut clock = Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = Instant::now();
            *slot = (now - clock).as_secs_f64();
            clock = now;
        };

        if !std::mem::take(&mut scratch.ready) {
            boundary_cells_into(layout, &mut self.cells);
        }
        lap(&mut times.records);

        let mut found = Links {
            east: std::mem::take(&mut self.east),
            north: std::mem::take(&mut self.north),
            flags: std::mem::take(&mut self.flags),
        };
        let linked = links(&self.leaves, &mut found);
        (self.east, self.north, self.flags) = (found.east, found.north, found.flags);
        linked?;
        lap(&mut times.links);

        // Region labels along Morton order; the count pass runs in the same walk, as if there
        // were no domain. With a domain, which pieces of each leaf lie inside it is found
        // beside them: a descent of its own, serial, that needs only the links.
        let mut vbase = std::mem::take(&mut scratch.vbase);
        let this = &*self;
        let ((mut totals, placeholders), sides) = if layout.domain().is_some() {
            let (labelled, sides) = rayon::join(
                || this.labels(&mut scratch.labels, &mut vbase),
                || domain_sides(this, layout, &mut scratch.dsides),
            );
            (labelled, Some(sides))
        } else {
            (this.labels(&mut scratch.labels, &mut vbase), None)
        };
        lap(&mut times.labels);
        let mut drops = Vec::new();
        if let Some(slow) = sides {
            // The counts corrected where the domain changes them, and the vertices of the
            // chunks near its boundary numbered again.
            let slow = slow?;
            let (mut dleaf, mut vused) = (
                std::mem::take(&mut self.dleaf),
                std::mem::take(&mut self.vused),
            );
            self.dacted =
                self.domain_leaves(&scratch.dsides, &slow, &mut dleaf, &mut vused, &mut totals);
            (self.dleaf, self.vused) = (dleaf, vused);
            lap(&mut times.domain);
            drops = self.number_vertices(&mut totals);
        }
        let mut plan = self.plan_from(vbase, totals, &drops)?;
        lap(&mut times.counts);
        self.fill(layout, &mut plan, &mut scratch.labels, &placeholders, out);
        lap(&mut times.fill);
        scratch.vbase = plan.into_vbase();
        Ok(times)
    }
}

/// Errors unless `tree` can be meshed for `layout`: the same domain, no leaf finer than a grid
/// unit, and few enough leaves for `u32` indices. On an error the records made ahead in
/// `scratch` (for this call only) are dropped.
fn check_tree(layout: &Layout, tree: &LinearTree, scratch: &mut MeshScratch) -> Result<(), Error> {
    tree_fits(layout, tree).inspect_err(|_| scratch.ready = false)
}

fn tree_fits(layout: &Layout, tree: &LinearTree) -> Result<(), Error> {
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
    if tree.len() >= (u32::MAX / 8) as usize {
        return Err(Error::InvalidTree("too many leaves for u32 indices".into()));
    }
    Ok(())
}

/// The mesh pass's working buffers (the boundary records; per leaf: links, flags, labels,
/// vertex bases, what the domain does), kept from one call to the next by a [`crate::Mesher`] so that a batch of
/// boards reuses their allocations instead of faulting in fresh memory for each.
#[derive(Debug, Default)]
pub(crate) struct MeshScratch {
    /// Whether `cells` holds the next call's records already, made ahead by
    /// [`MeshScratch::prepare_records`].
    ready: bool,
    cells: Vec<CellInfo>,
    links: Links,
    labels: Vec<u32>,
    vbase: Vec<u32>,
    dsides: Sparse<u8>,
    dleaf: Sparse<u16>,
    vused: Sparse<u8>,
}

impl MeshScratch {
    /// Makes the boundary records of `layout` (a valid one), for the next mesh pass, which
    /// then skips its first pass: a pipeline makes them beside the build and the balance,
    /// which need nothing of them.
    pub(crate) fn prepare_records(&mut self, layout: &Layout) {
        boundary_cells_into(layout, &mut self.cells);
        self.ready = true;
    }
}

/// The mesh pass's first pass, made ahead: the boundary records of a layout (every unit cell
/// its features' boundaries pass through, sorted by cell). They need no tree, so a
/// pipeline can make them beside the build and the balance, as the command line and
/// [`crate::Mesher`] do; [`Mesh::from_records_timed`] then meshes the tree with them.
///
/// ```
/// use mortonmesh::{Balance, LayoutBuilder, LinearTree, Mesh, MeshRecords};
/// let layout = LayoutBuilder::new(16)
///     .feature("pad", Some(1), vec![vec![vec![[1, 1], [5, 1], [5, 3], [1, 3]]]])
///     .build()?;
/// let (records, tree) = rayon::join(
///     || MeshRecords::new(&layout),
///     || LinearTree::from_layout(&layout).balance(Balance::Edge),
/// );
/// let (mesh, _times) = Mesh::from_records_timed(records, tree)?;
/// assert_eq!(mesh, Mesh::from_layout(&layout)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct MeshRecords<'a> {
    layout: &'a Layout,
    scratch: MeshScratch,
    seconds: f64,
}

impl<'a> MeshRecords<'a> {
    /// The records of `layout`, a valid layout.
    pub fn new(layout: &'a Layout) -> MeshRecords<'a> {
        let t = Instant::now();
        let mut scratch = MeshScratch::default();
        scratch.prepare_records(layout);
        MeshRecords {
            layout,
            scratch,
            seconds: t.elapsed().as_secs_f64(),
        }
    }
}

impl Mesh {
    /// [`Mesh::from_owned_tree_timed`] for the layout of `records`, whose first pass they are:
    /// its time in [`MeshTimes::records`] is the time they took.
    pub fn from_records_timed(
        records: MeshRecords<'_>,
        tree: LinearTree,
    ) -> Result<(Mesh, MeshTimes), Error> {
        let MeshRecords {
            layout,
            mut scratch,
            seconds,
        } = records;
        let mut mesh = Mesh::default();
        let mut times = Mesh::from_owned_tree_in(layout, tree, &mut scratch, &mut mesh).0?;
        times.records = seconds;
        Ok((mesh, times))
    }
}

/// Seconds each pass of [`Mesh::from_tree_timed`] took (serialized as an object of them).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct MeshTimes {
    /// Boundary records of the features, sorted by cell (made ahead by
    /// [`MeshRecords`] where they were: then the time that took, not part of the pass's).
    pub records: f64,
    /// East and north links, finer and border flags.
    pub links: f64,
    /// Region labels along Morton order, and the per-leaf counts too (they need nothing the
    /// labels walk does not have); with a domain, beside them, which pieces of each leaf lie
    /// inside it.
    pub labels: f64,
    /// With a domain: which vertices are inside it, and the counts corrected where it changes
    /// them.
    pub domain: f64,
    /// The prefix sums of the counts (and with a domain the numbering of the kept vertices).
    pub counts: f64,
    /// Writing vertices, triangles, regions and boundary edges.
    pub fill: f64,
}

impl MeshTimes {
    /// Each pass with its name, in the order they run.
    pub fn passes(&self) -> [(&'static str, f64); 6] {
        [
            ("records", self.records),
            ("links", self.links),
            ("labels", self.labels),
            ("domain", self.domain),
            ("counts", self.counts),
            ("fill", self.fill),
        ]
    }

    /// The whole mesh pass.
    pub fn total(&self) -> f64 {
        self.records + self.links + self.labels + self.domain + self.counts + self.fill
    }
}
