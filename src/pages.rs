//! Large fresh buffers on huge pages. A pass that writes a fresh buffer of hundreds of
//! megabytes spends much of its time in page faults, one per 4 KiB page; on Linux, where
//! transparent huge pages are usually enabled on request only (`madvise`), asking for them
//! makes it one fault per 2 MiB. (docs/BENCHMARKS.md: a fifth of the 1e7 board's pipeline.)

/// Buffers smaller than this keep the allocator's pages: one huge page would hold them.
const MIN_BYTES: usize = 4 << 20;

/// Asks the kernel to back `v`'s allocation with huge pages where it is touched for the first
/// time from now on. Only advice: the contents and the allocation stay as they are, and where
/// the kernel says no (or the system is not Linux) nothing changes.
pub(crate) fn advise_huge<T>(v: &mut Vec<T>) {
    let bytes = v.capacity() * std::mem::size_of::<T>();
    if bytes < MIN_BYTES {
        return;
    }
    advise(v.as_mut_ptr() as usize, bytes);
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn advise(start: usize, bytes: usize) {
    // madvise takes whole pages: the ones wholly inside the allocation.
    const PAGE: usize = 4096;
    let first = start.next_multiple_of(PAGE);
    let end = (start + bytes) / PAGE * PAGE;
    if end > first {
        // SAFETY: MADV_HUGEPAGE changes neither the contents nor the mapping of the range, only
        // how the kernel backs its pages, and the range lies inside an allocation `v` owns.
        // Its result is ignored: refused advice leaves the buffer on small pages.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_start: usize, _bytes: usize) {}
