/* Touches 2 GiB of transparent huge pages and frees them, so that the next process's fresh
 * pages are ones the host already backs. On a VM whose balloon hands free 2 MiB blocks back to
 * the host (free page reporting, after about 2 s), a huge page otherwise costs a host fault on
 * first touch: 0.5-2 s per GiB instead of 0.1 s (docs/BENCHMARKS.md, round of 2026-12-21).
 * run.sh runs it before every timed run, p4est's and mortonmesh's alike. */
#include <stddef.h>
#include <sys/mman.h>

int main(void) {
    size_t n = (size_t)2 << 30;
    char *p = mmap(NULL, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED)
        return 1;
    madvise(p, n, MADV_HUGEPAGE);
    for (size_t i = 0; i < n; i += 4096)
        p[i] = 1;
    munmap(p, n);
    return 0;
}
