//! Core engine benchmarks: build, all-leaf side neighbours and 2:1 balance, linear vs pointer,
//! on generated PCB-like boards of about 1e4, 1e5 and 1e6 leaves (and 1e7 for the linear tree),
//! and a radix sort of as many u64 keys as each board's balanced leaves, the yardstick.
//!
//! `cargo bench --bench core` runs everything; `cargo bench --bench core -- balance/` one group.
//! Set `MM_BENCH_MAX=1e6` (or 1e5) to skip the larger boards.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mortonmesh::pointer::PointerTree;
use mortonmesh::{board_for_leaves, Balance, Dir, Layout, LinearTree};
use std::hint::black_box;
use std::time::Duration;

mod common;
use common::{pool, sizes};

fn boards() -> Vec<(usize, Layout, LinearTree)> {
    sizes()
        .into_iter()
        .map(|n| {
            let l = board_for_leaves(n, 1);
            let t = LinearTree::from_layout(&l);
            (n, l, t)
        })
        .collect()
}

/// The pointer tree's all-leaf side neighbours, into the same compressed rows as the linear one.
fn pointer_side_neighbours(p: &PointerTree, ids: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = Vec::with_capacity(4 * ids.len() + 1);
    let mut out = Vec::with_capacity(5 * ids.len());
    offsets.push(0);
    for &v in ids {
        for d in Dir::SIDES {
            p.for_each_neighbour_leaf(v, d, |n| out.push(n));
            offsets.push(out.len() as u32);
        }
    }
    (offsets, out)
}

fn bench(c: &mut Criterion) {
    let boards = boards();
    let one = pool(1);
    let two = pool(2);
    let pointer_max = 1_000_000;

    let mut g = c.benchmark_group("build");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (n, l, t) in &boards {
        g.throughput(Throughput::Elements(t.len() as u64));
        for (name, p) in [("linear/1t", &one), ("linear/2t", &two)] {
            g.bench_with_input(BenchmarkId::new(name, n), l, |b, l| {
                p.install(|| b.iter(|| black_box(LinearTree::from_layout(l))))
            });
        }
        if *n <= pointer_max {
            g.bench_with_input(BenchmarkId::new("pointer", n), l, |b, l| {
                b.iter(|| black_box(PointerTree::from_layout(l)))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("balance");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (n, _, t) in &boards {
        let leaves = t.balance(Balance::Edge).len();
        g.throughput(Throughput::Elements(leaves as u64));
        for (name, p) in [("linear/1t", &one), ("linear/2t", &two)] {
            g.bench_with_input(BenchmarkId::new(name, n), t, |b, t| {
                p.install(|| b.iter(|| black_box(t.balance(Balance::Edge))))
            });
        }
        if *n <= pointer_max {
            let p = PointerTree::from_leaves(t.size_log2(), t.leaves()).expect("valid tree");
            g.bench_with_input(BenchmarkId::new("pointer", n), &p, |b, p| {
                b.iter_batched(
                    || p.clone(),
                    |mut p| {
                        p.balance(Balance::Edge);
                        p
                    },
                    criterion::BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("neighbours");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (n, _, t) in &boards {
        let bt = t.balance(Balance::Edge);
        g.throughput(Throughput::Elements(bt.len() as u64));
        for (name, p) in [("linear/1t", &one), ("linear/2t", &two)] {
            g.bench_with_input(BenchmarkId::new(name, n), &bt, |b, t| {
                p.install(|| b.iter(|| black_box(t.side_neighbours())))
            });
        }
        if *n <= pointer_max {
            let p = PointerTree::from_leaves(bt.size_log2(), bt.leaves()).expect("valid tree");
            let ids = p.leaf_ids();
            g.bench_with_input(BenchmarkId::new("pointer", n), &p, |b, p| {
                b.iter(|| black_box(pointer_side_neighbours(p, &ids)))
            });
        }
    }
    g.finish();

    // The yardstick of issue 10: an LSD radix sort of as many random u64 keys as the board has
    // balanced leaves (one thread), against which the whole pipeline is compared.
    let mut g = c.benchmark_group("radix-sort");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (n, _, t) in &boards {
        let len = t.balance(Balance::Edge).len();
        let mut s = 0x9e37_79b9_7f4a_7c15_u64;
        let keys: Vec<u64> = (0..len)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                s
            })
            .collect();
        g.throughput(Throughput::Elements(len as u64));
        g.bench_with_input(BenchmarkId::new("radsort/1t", n), &keys, |b, k| {
            b.iter_batched(
                || k.clone(),
                |mut k| {
                    radsort::sort(&mut k);
                    k
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
