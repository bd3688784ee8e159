//! Buffers that parallel passes fill: every chunk of work writes its own slice of one output,
//! sized in advance, so the result does not depend on the number of threads.

/// `v` as `n` copies of `value`, in the allocation it already has where that is large enough.
pub(crate) fn reset<T: Copy>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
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
