//! Buffers that parallel passes fill: every chunk of work writes its own slice of one output,
//! sized in advance, so the result does not depend on the number of threads.

use std::mem::MaybeUninit;

use rayon::prelude::*;

use crate::pages::advise_huge;

/// Below this many elements a buffer is reset on the calling thread.
const PAR_MIN: usize = 1 << 16;

/// `v` as `n` copies of `value`, in the allocation it already has where that is large enough.
/// Large buffers are written in parallel: their first touch faults in fresh pages, which one
/// thread alone would do at a third of the pass's speed. A fresh large allocation is advised
/// onto huge pages first ([`advise_huge`]): a fault per 2 MiB instead of per 4 KiB.
pub(crate) fn reset<T: Copy + Send + Sync>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    if n < PAR_MIN {
        v.resize(n, value);
    } else {
        if v.capacity() < n {
            *v = Vec::with_capacity(n);
            advise_huge(v);
        }
        v.par_extend(rayon::iter::repeat_n(value, n));
    }
}

/// `n` copies of `value` in a fresh buffer, as [`reset`] writes them: the large lattices of
/// the KiCad import, whose passes read their cells before writing them (a zeroed allocation
/// not yet touched would fault twice a page, once to read the shared zero page, again to copy
/// it on the first write).
pub(crate) fn filled<T: Copy + Send + Sync>(n: usize, value: T) -> Vec<T> {
    let mut v = Vec::new();
    reset(&mut v, n, value);
    v
}

/// `v` emptied, with room for `n` elements, and the slots for them, not initialised: for a
/// pass that writes every element before anything reads it, chunk by chunk in parallel,
/// and then says so by [`set_written`]. A buffer with too little room gets a fresh
/// allocation, advised onto huge pages, whose pages the pass's writes touch first.
///
/// Not zeroed memory (`vec![0; n]`), whose clearing is free only on pages fresh from the
/// kernel: where the allocator recycles memory freed by an earlier stage (as the binary's
/// setting of it, or glibc's own rising mmap threshold, has it do), `calloc` clears it all
/// first, on one thread, out of cache (the 1e6 board: 72 M of the pipeline's 1006 M
/// instructions, see `docs/BENCHMARKS.md`).
pub(crate) fn slots<T>(v: &mut Vec<T>, n: usize) -> &mut [MaybeUninit<T>] {
    v.clear();
    if v.capacity() < n {
        *v = Vec::with_capacity(n);
        advise_huge(v);
    }
    &mut v.spare_capacity_mut()[..n]
}

/// `v` as the `n` elements [`slots`] handed out for it.
///
/// # Safety
/// Every one of those `n` slots has been written since.
#[allow(unsafe_code)]
pub(crate) unsafe fn set_written<T>(v: &mut Vec<T>, n: usize) {
    debug_assert!(n <= v.capacity());
    // SAFETY: the caller's promise: the first `n` elements are initialised, and `slots`
    // made room for them.
    unsafe { v.set_len(n) }
}

/// The slots `s` holding `value` each, as values: for a part of [`slots`] that its pass reads
/// as it writes it, filled while that part is in cache.
#[allow(unsafe_code)]
pub(crate) fn filled_slots<T: Copy>(s: &mut [MaybeUninit<T>], value: T) -> &mut [T] {
    s.fill(MaybeUninit::new(value));
    // SAFETY: every element was just written, and `MaybeUninit<T>` has `T`'s layout.
    unsafe { &mut *(s as *mut [MaybeUninit<T>] as *mut [T]) }
}

/// Slots of arrays as arrays of slots, which the compiler writes better: written as one
/// `MaybeUninit<[u32; 2]>`, a vertex's coordinates took the fill 34 more instructions a leaf
/// (1e6 board, callgrind).
#[allow(unsafe_code)]
pub(crate) fn transposed<T, const N: usize>(
    s: &mut [MaybeUninit<[T; N]>],
) -> &mut [[MaybeUninit<T>; N]] {
    // SAFETY: `MaybeUninit<[T; N]>` and `[MaybeUninit<T>; N]` have the same size, alignment
    // and (uninitialised) contents, and the result borrows `s` mutably for as long as it lives.
    unsafe { &mut *(s as *mut [MaybeUninit<[T; N]>] as *mut [[MaybeUninit<T>; N]]) }
}

/// What `each` hands out for every item, item after item, into `out` (in the allocation it
/// has where that is large enough): each item counts its elements, then writes them into its
/// own slice (both in parallel, so the order does not depend on the threads). `blank` only
/// initialises the buffer.
pub(crate) fn gather<I: Sync, T: Copy + Send + Sync>(
    out: &mut Vec<T>,
    items: &[I],
    blank: T,
    each: impl Fn(&I, &mut Emit<'_, T>) + Sync,
) {
    let lens: Vec<usize> = items
        .par_iter()
        .map(|item| {
            let mut e = Emit { out: &mut [], n: 0 };
            each(item, &mut e);
            e.n
        })
        .collect();
    reset(out, lens.iter().sum(), blank);
    items
        .par_iter()
        .zip(split_slices(out, &lens))
        .for_each(|(item, slice)| each(item, &mut Emit { out: slice, n: 0 }));
}

/// Where an item of [`gather`] hands out its elements: counted on the first pass (no slice
/// yet), written into the item's slice on the second. A type, not a `dyn FnMut`, so that
/// handing out an element is never an indirect call (whether the compiler saw through the
/// `dyn` changed with how it split the crate into codegen units: 17 M instructions of the
/// build on the 1e6 board, callgrind).
pub(crate) struct Emit<'a, T> {
    out: &'a mut [T],
    n: usize,
}

impl<T> Emit<'_, T> {
    /// Hands out `t`.
    #[inline]
    pub(crate) fn push(&mut self, t: T) {
        if let Some(s) = self.out.get_mut(self.n) {
            *s = t;
        }
        self.n += 1;
    }
}

/// How many top bits to bucket about `n` elements by, for [`gather_buckets`]: at most 10
/// (1024 buckets, each sorted on its own in cache on a large board), and few enough that a
/// bucket holds some hundreds (a small board would otherwise pay mostly for empty buckets).
pub(crate) fn bucket_bits(n: usize) -> u32 {
    (n / 256).max(1).ilog2().min(10)
}

/// [`gather`] with the elements grouped by bucket: each goes to bucket `bucket(&t)` (< `nb`),
/// the buckets follow each other in order, and within a bucket the elements keep the order of
/// the groups and items that handed them out. Returns the buckets' lengths. Each group (a run
/// of items; in parallel) counts its elements per bucket, then writes each straight into its
/// own slice of its bucket: a radix step with no second buffer.
pub(crate) fn gather_buckets<I: Sync, T: Copy + Send + Sync, B: Fn(&T) -> usize + Sync>(
    out: &mut Vec<T>,
    groups: &[&[I]],
    blank: T,
    nb: usize,
    bucket: B,
    each: impl Fn(&I, &mut BucketEmit<'_, '_, T, B>) + Sync,
) -> Vec<usize> {
    if groups.is_empty() {
        out.clear();
        return vec![0; nb];
    }
    let counts: Vec<Vec<usize>> = groups
        .par_iter()
        .map(|g| {
            let mut c = vec![0; nb];
            let mut e = BucketEmit {
                bucket: &bucket,
                at: &mut c,
                out: &mut [],
            };
            g.iter().for_each(|item| each(item, &mut e));
            c
        })
        .collect();
    // Bucket by bucket, each group's slice.
    let slice_lens: Vec<usize> = (0..nb)
        .flat_map(|b| counts.iter().map(move |c| c[b]))
        .collect();
    reset(out, slice_lens.iter().sum(), blank);
    let mut outs: Vec<Vec<&mut [T]>> = groups.iter().map(|_| Vec::with_capacity(nb)).collect();
    for (i, s) in split_slices(out, &slice_lens).into_iter().enumerate() {
        outs[i % groups.len()].push(s);
    }
    groups.par_iter().zip(outs).for_each(|(g, mut out)| {
        let mut at = vec![0; nb];
        let mut e = BucketEmit {
            bucket: &bucket,
            at: &mut at,
            out: &mut out,
        };
        g.iter().for_each(|item| each(item, &mut e));
    });
    (0..nb).map(|b| counts.iter().map(|c| c[b]).sum()).collect()
}

/// Where an item of [`gather_buckets`] hands out its elements, as [`Emit`] for [`gather`]:
/// counted per bucket on the first pass (no slices yet), written into the group's slice of
/// each bucket on the second.
pub(crate) struct BucketEmit<'a, 'b, T, B> {
    bucket: &'a B,
    at: &'a mut [usize],
    out: &'a mut [&'b mut [T]],
}

impl<T, B: Fn(&T) -> usize> BucketEmit<'_, '_, T, B> {
    /// Hands out `t`.
    #[inline]
    pub(crate) fn push(&mut self, t: T) {
        let b = (self.bucket)(&t);
        if let Some(s) = self.out.get_mut(b) {
            s[self.at[b]] = t;
        }
        self.at[b] += 1;
    }
}

/// Splits `buf` into consecutive mutable slices of the given lengths.
pub(crate) fn split_slices<'a, T>(mut buf: &'a mut [T], lens: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(lens.len());
    for &l in lens {
        let (a, b) = buf.split_at_mut(l);
        out.push(a);
        buf = b;
    }
    out
}

/// A flat buffer of index triples (triangles, say) as triples: one bounds check per triple
/// written instead of one per index plus the index arithmetic (the fill writes a hundred
/// million of them; on the 1e6 board this saved 24 M of its 360 M instructions, callgrind).
/// (`<[T]>::as_chunks_mut` does this safely from Rust 1.88, above the crate's minimum.)
pub(crate) fn triples<T>(v: &mut [T]) -> &mut [[T; 3]] {
    grouped(v)
}

/// A flat buffer of index pairs (edges) as pairs, as [`triples`].
pub(crate) fn pairs<T>(v: &mut [T]) -> &mut [[T; 2]] {
    grouped(v)
}

/// `v` as groups of `N`, the last incomplete group (if any) left out.
#[allow(unsafe_code)]
fn grouped<T, const N: usize>(v: &mut [T]) -> &mut [[T; N]] {
    let len = v.len() / N;
    // SAFETY: `[T; N]` has the size of `N` `T`s and their alignment, the `len` groups lie
    // within `v`, and the result borrows `v` mutably for as long as it lives.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<[T; N]>(), len) }
}

/// Values per leaf in blocks of [`SPARSE_BLOCK`].
pub(crate) const SPARSE_BLOCK: usize = 1 << 12;

/// `n` values per leaf that are zero (`T::default()`) almost everywhere, as what a mesh domain
/// does at each leaf (not zero only near its boundary): stored in blocks of [`SPARSE_BLOCK`],
/// each allocated where one of its values is first written. A zeroed allocation of all of
/// them would be written in full after all: by then the allocator recycles freed memory,
/// which `calloc` clears.
#[derive(Debug, Default)]
pub(crate) struct Sparse<T> {
    /// Empty where all its values are zero.
    blocks: Vec<Vec<T>>,
    len: usize,
}

impl<T: Copy + Default + Send> Sparse<T> {
    /// All `n` values zero; the blocks' allocations are kept for the next writes.
    pub(crate) fn reset(&mut self, n: usize) {
        let count = n.div_ceil(SPARSE_BLOCK);
        self.blocks.truncate(count);
        self.blocks.iter_mut().for_each(Vec::clear);
        self.blocks.resize_with(count, Vec::new);
        self.len = n;
    }

    /// Value `i`.
    #[inline]
    pub(crate) fn get(&self, i: usize) -> T {
        let block = &self.blocks[i / SPARSE_BLOCK];
        block.get(i % SPARSE_BLOCK).copied().unwrap_or_default()
    }

    /// Block `b`'s values, for writing.
    pub(crate) fn block_mut(&mut self, b: usize) -> &mut [T] {
        SparseBlock {
            len: block_len(self.len, b),
            values: &mut self.blocks[b],
        }
        .into_slice()
    }

    /// Value `i`, for writing.
    pub(crate) fn get_mut(&mut self, i: usize) -> &mut T {
        &mut self.block_mut(i / SPARSE_BLOCK)[i % SPARSE_BLOCK]
    }

    /// `value` for the values in `range`.
    pub(crate) fn fill(&mut self, range: std::ops::Range<usize>, value: T) {
        let mut at = range.start;
        while at < range.end {
            let (b, from) = (at / SPARSE_BLOCK, at % SPARSE_BLOCK);
            let to = (range.end - b * SPARSE_BLOCK).min(SPARSE_BLOCK);
            self.block_mut(b)[from..to].fill(value);
            at = b * SPARSE_BLOCK + to;
        }
    }

    /// The blocks in order, each written to in parallel.
    pub(crate) fn par_blocks_mut(
        &mut self,
    ) -> impl IndexedParallelIterator<Item = SparseBlock<'_, T>> {
        let len = self.len;
        self.blocks
            .par_iter_mut()
            .enumerate()
            .map(move |(b, values)| SparseBlock {
                values,
                len: block_len(len, b),
            })
    }
}

/// The length of block `b` of `len` values (the last may be short).
fn block_len(len: usize, b: usize) -> usize {
    (len - b * SPARSE_BLOCK).min(SPARSE_BLOCK)
}

/// One block of a [`Sparse`], allocated when its values are first asked for.
pub(crate) struct SparseBlock<'a, T> {
    values: &'a mut Vec<T>,
    len: usize,
}

impl<'a, T: Copy + Default> SparseBlock<'a, T> {
    /// The block's values.
    pub(crate) fn into_slice(self) -> &'a mut [T] {
        if self.values.is_empty() {
            self.values.resize(self.len, T::default());
        }
        self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sparse array reads as the plain one it stands for, across blocks and after a reset
    /// to a shorter length that reuses its blocks.
    #[test]
    fn sparse_reads_as_written_and_resets_to_zero() {
        let mut s = Sparse::<u16>::default();
        for (n, writes) in [
            (3 * SPARSE_BLOCK + 5, [(10, 20), (4090, 8200)]),
            (SPARSE_BLOCK + 1, [(4095, 4097), (0, 1)]),
        ] {
            s.reset(n);
            let mut want = vec![0u16; n];
            for (k, (a, b)) in writes.into_iter().enumerate() {
                s.fill(a..b, k as u16 + 1);
                want[a..b].fill(k as u16 + 1);
            }
            *s.get_mut(n - 1) += 7;
            want[n - 1] += 7;
            assert_eq!((0..n).map(|i| s.get(i)).collect::<Vec<_>>(), want);
        }
    }

    /// Both gathers hand out every item's elements in the items' order (within a bucket, for
    /// `gather_buckets`), into a reused buffer, on any number of threads.
    #[test]
    fn gathers_keep_the_items_order() {
        let items: Vec<u32> = (0..500).collect();
        let elements = |&i: &u32| (0..i % 7).map(move |j| i * 10 + j);
        let want: Vec<u32> = items.iter().flat_map(elements).collect();
        let mut by_bucket = want.clone();
        by_bucket.sort_by_key(|t| t % 5);
        let lens_want: Vec<usize> = (0..5)
            .map(|b| want.iter().filter(|&&t| t % 5 == b).count())
            .collect();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut got = vec![7; 3];
                gather(&mut got, &items, 0, |i, e| {
                    elements(i).for_each(|t| e.push(t))
                });
                assert_eq!(got, want);
                let groups: Vec<&[u32]> = items.chunks(37).collect();
                let lens = gather_buckets(
                    &mut got,
                    &groups,
                    0,
                    5,
                    |t: &u32| (t % 5) as usize,
                    |i, e| elements(i).for_each(|t| e.push(t)),
                );
                assert_eq!(got, by_bucket);
                assert_eq!(lens, lens_want);
            });
        }
    }

    #[test]
    fn groups_view_the_flat_buffer_in_place() {
        let mut v: Vec<u32> = (0..8).collect();
        let t = triples(&mut v);
        assert_eq!(t, &[[0, 1, 2], [3, 4, 5]]);
        t[1] = [30, 40, 50];
        assert_eq!(v, [0, 1, 2, 30, 40, 50, 6, 7]);
        let p = pairs(&mut v[1..]);
        assert_eq!(p, &[[1, 2], [30, 40], [50, 6]]);
        p[0][1] = 20;
        assert_eq!(v[2], 20);
        assert!(triples::<u32>(&mut []).is_empty());
        assert!(pairs(&mut v[..1]).is_empty());
    }

    /// The slots are the first `n` of the allocation, fresh or kept (whatever it held), and
    /// written they are the buffer; filled ones read as written.
    #[test]
    fn slots_written_become_the_buffer() {
        for (mut v, n) in [
            (Vec::new(), 5),
            (vec![9u32; 8], 5),
            (vec![9; 3], 6),
            (vec![9; 4], 0),
        ] {
            let kept = v.capacity() >= n;
            let ptr = v.as_ptr();
            let s = slots(&mut v, n);
            assert_eq!(s.len(), n);
            let (a, b) = s.split_at_mut(n / 2);
            for (i, x) in a.iter_mut().enumerate() {
                x.write(i as u32);
            }
            assert!(filled_slots(b, 7).iter().all(|&x| x == 7));
            // SAFETY: every slot was written, `a`'s one by one, `b`'s filled.
            #[allow(unsafe_code)]
            unsafe {
                set_written(&mut v, n)
            };
            let want: Vec<u32> = (0..n as u32)
                .map(|i| if i < n as u32 / 2 { i } else { 7 })
                .collect();
            assert_eq!(v, want);
            if kept {
                assert_eq!(v.as_ptr(), ptr, "the allocation it had");
            }
        }
        let mut v = vec![[1u32, 2]; 2];
        let s = transposed(slots(&mut v, 2));
        s[0] = [MaybeUninit::new(3), MaybeUninit::new(4)];
        s[1] = [MaybeUninit::new(5), MaybeUninit::new(6)];
        // SAFETY: both slots were written.
        #[allow(unsafe_code)]
        unsafe {
            set_written(&mut v, 2)
        };
        assert_eq!(v, [[3, 4], [5, 6]]);
    }
}
