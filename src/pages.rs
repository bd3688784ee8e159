//! Large fresh buffers on huge pages. A pass that writes a fresh buffer of hundreds of
//! megabytes spends much of its time in page faults, one per 4 KiB page; on Linux, where
//! transparent huge pages are usually enabled on request only (`madvise`), asking for them
//! makes it one fault per 2 MiB. (docs/BENCHMARKS.md: a fifth of the 1e7 board's pipeline.)
//! And a pass that is done with the front of a large buffer gives those pages back
//! ([`release_front`]), so that the next fresh pages come from them instead of raising the
//! peak memory.

/// Buffers smaller than this keep the allocator's pages: at most one aligned huge page fits in
/// them.
const MIN_BYTES: usize = 4 << 20;

/// Asks the kernel to back `v`'s allocation with huge pages where it is touched for the first
/// time from now on. Only advice: the contents and the allocation stay as they are, and where
/// the kernel says no (or the system is not Linux) nothing changes.
pub(crate) fn advise_huge<T>(v: &mut Vec<T>) {
    let bytes = v.capacity() * std::mem::size_of::<T>();
    if bytes < MIN_BYTES {
        return;
    }
    advise(v.as_mut_ptr() as usize, bytes, Advice::HugePages);
}

/// Types for which every bit pattern is a valid value (integers, and arrays and structs of
/// them), so that memory given back to the kernel, whatever it then reads as, still holds
/// values.
///
/// # Safety
/// Implement only for types whose fields are all of such types (padding holds no value, so it
/// may be anything): no references, `bool`, `char`, enums or `NonZero` fields.
#[allow(unsafe_code)]
pub(crate) unsafe trait AnyBits: Copy {}

// SAFETY: integers are valid at every bit pattern.
#[allow(unsafe_code)]
unsafe impl AnyBits for u8 {}
// SAFETY: as above.
#[allow(unsafe_code)]
unsafe impl AnyBits for u16 {}
// SAFETY: as above.
#[allow(unsafe_code)]
unsafe impl AnyBits for u32 {}
// SAFETY: an array of such values has no other bytes.
#[allow(unsafe_code)]
unsafe impl<T: AnyBits, const N: usize> AnyBits for [T; N] {}

/// Gives the whole huge pages of `v[..end]` back to the kernel, for a buffer of at least
/// [`MIN_BYTES`]: a pass that has read the front of a buffer for the last time lowers the
/// peak memory, and the freed pages serve the next fresh ones (the mesh's output, say).
/// Those elements hold unspecified values afterwards (zeros, on Linux), to be written before
/// they are read again; the buffer stays allocated, with its length.
pub(crate) fn release_front<T: AnyBits>(v: &mut Vec<T>, end: usize) {
    let bytes = std::mem::size_of_val(v.as_slice());
    if bytes < MIN_BYTES {
        return;
    }
    let end = end.min(v.len()) * std::mem::size_of::<T>();
    advise(v.as_mut_ptr() as usize, end, Advice::GiveBack);
}

/// What [`advise`] asks of the kernel.
#[derive(Clone, Copy)]
enum Advice {
    /// Back the range with huge pages where it is touched next (`MADV_HUGEPAGE`).
    HugePages,
    /// Take back the range's pages (`MADV_DONTNEED`): only for elements of an [`AnyBits`]
    /// type in a vector borrowed mutably.
    GiveBack,
}

/// `madvise` on the pages wholly inside `start..start + bytes`: 4 KiB pages for the huge-page
/// advice, huge pages for giving back (part of one would split it, and free little).
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn advise(start: usize, bytes: usize, advice: Advice) {
    let (page, flag) = match advice {
        Advice::HugePages => (4096, libc::MADV_HUGEPAGE),
        Advice::GiveBack => (2 << 20, libc::MADV_DONTNEED),
    };
    let first = start.next_multiple_of(page);
    let end = (start + bytes) / page * page;
    if end > first {
        // SAFETY: the range lies inside a vector's allocation borrowed mutably, so nothing
        // else reads or writes it meanwhile. MADV_HUGEPAGE changes neither the contents nor
        // the mapping, only how the kernel backs the pages; MADV_DONTNEED only what the bytes
        // read as (zeros for the allocator's anonymous memory), and it is asked only for
        // elements of which every bit pattern is a value (`AnyBits`). The result is ignored:
        // refused advice changes nothing.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, flag);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_start: usize, _bytes: usize, _advice: Advice) {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `VmFlags` of the mapping that holds `addr` (Linux's /proc/self/smaps).
    #[cfg(target_os = "linux")]
    fn vm_flags(addr: usize) -> Option<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            if let Some(flags) = line.strip_prefix("VmFlags:") {
                if inside {
                    return Some(flags.to_string());
                }
            } else if let Some((a, b)) = line
                .split_whitespace()
                .next()
                .and_then(|r| r.split_once('-'))
            {
                // A mapping's header line: `start-end perms ...`, in hexadecimal.
                if let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                {
                    inside = a <= addr && addr < b;
                }
            }
        }
        None
    }

    #[test]
    fn advice_keeps_the_contents_and_reaches_the_mapping() {
        let mut v: Vec<u64> = (0..(1u64 << 21)).collect(); // 16 MiB
        advise_huge(&mut v);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64));
        #[cfg(target_os = "linux")]
        {
            // Kernels built without transparent huge pages refuse the advice; CI's do not.
            let thp = std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists();
            if thp || std::env::var_os("MORTONMESH_REQUIRE_THP").is_some() {
                let middle = v.as_ptr() as usize + v.len() * 4;
                let flags = vm_flags(middle).expect("the buffer's mapping in /proc/self/smaps");
                assert!(
                    flags.split_whitespace().any(|f| f == "hg"),
                    "VmFlags:{flags}"
                );
            }
        }
        // Small buffers are left alone (and nothing breaks for an empty one).
        advise_huge(&mut Vec::<u8>::new());
        advise_huge(&mut vec![1u8; 100]);
    }

    #[test]
    fn release_gives_back_the_whole_huge_pages_in_front_only() {
        let mut v: Vec<u32> = (1..=(5u32 << 20)).collect(); // 20 MiB
        let end = 3 << 20; // 12 MiB in
        release_front(&mut v, end);
        // Everything from the last huge-page boundary before `end` on is untouched.
        let kept = (v.as_ptr() as usize + end * 4) / (2 << 20) * (2 << 20);
        let kept = (kept - v.as_ptr() as usize) / 4;
        assert!(v[kept..]
            .iter()
            .zip(kept as u32 + 1..)
            .all(|(&x, i)| x == i));
        #[cfg(target_os = "linux")]
        {
            // The huge pages wholly in front read as zeros: at least 8 MiB of them.
            let zeros = v[..kept].iter().filter(|&&x| x == 0).count();
            assert!(zeros >= 2 << 20, "{zeros} zeros");
            assert!(v[..kept].iter().zip(1u32..).all(|(&x, i)| x == 0 || x == i));
        }
        // Small buffers, and an end past the length, change nothing.
        let mut small = vec![7u32; 1000];
        release_front(&mut small, 5000);
        assert!(small.iter().all(|&x| x == 7));
        release_front(&mut Vec::<u8>::new(), 1);
    }
}
