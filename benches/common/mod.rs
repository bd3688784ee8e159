//! What the benchmark targets share: board sizes and thread pools.

/// Target leaf counts: 1e4 .. 1e7, capped by `MM_BENCH_MAX` (e.g. `MM_BENCH_MAX=1e6`).
pub fn sizes() -> Vec<usize> {
    let max = std::env::var("MM_BENCH_MAX")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(1e7) as usize;
    [10_000, 100_000, 1_000_000, 10_000_000]
        .into_iter()
        .filter(|&n| n <= max)
        .collect()
}

/// A rayon pool of `threads` threads (the linear engine's "1t" / "2t" runs).
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}
