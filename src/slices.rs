//! Buffers that parallel passes fill: every chunk of work writes its own slice of one output,
//! sized in advance, so the result does not depend on the number of threads.

use rayon::prelude::*;

/// Below this many elements a buffer is reset on the calling thread.
const PAR_MIN: usize = 1 << 16;

/// `v` as `n` copies of `value`, in the allocation it already has where that is large enough.
/// Large buffers are written in parallel: their first touch faults in fresh pages, which one
/// thread alone would do at a third of the pass's speed.
pub(crate) fn reset<T: Copy + Send + Sync>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    if n < PAR_MIN {
        v.resize(n, value);
    } else {
        v.par_extend(rayon::iter::repeat_n(value, n));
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
