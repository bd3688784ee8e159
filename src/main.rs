//! `mortonmesh`: mesh board layouts from the command line (see `mortonmesh --help`).

#![deny(unsafe_code)]

mod cli;

fn main() {
    reuse_freed_memory();
    std::process::exit(cli::main());
}

/// glibc's malloc gives a buffer above 128 KiB a mapping of its own (the bound rises with the
/// largest one freed, up to 32 MiB) and unmaps it when it is freed, and it hands the heap's
/// free top back to the kernel beyond twice that bound. So each stage of the pipeline faults in
/// fresh pages, even where the stage before has just freed as much. Serving buffers up to
/// 32 MiB from the heap, and keeping up to 64 MiB of it free, lets a stage reuse what the one
/// before freed. Measured in single runs (docs/BENCHMARKS.md, "Sixteenth sitting"): the 1e6
/// board's pipeline took 0.94 of its time on two threads, TinyFPGA's 0.95 on one; the 1e7
/// board's peak memory rose 6 %. The library leaves its host's allocator alone.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[allow(unsafe_code)]
fn reuse_freed_memory() {
    // SAFETY: `mallopt` only sets two of malloc's parameters, before this program has
    // allocated anything large or started a thread; a refused setting changes nothing.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn reuse_freed_memory() {}
