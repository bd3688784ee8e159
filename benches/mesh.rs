//! Triangulation (vertex numbering, region tags, boundary edges included), linear vs pointer
//! pipeline, and the MSH writers, on generated boards of about 1e4 .. 1e7 balanced leaves.
//!
//! `cargo bench --bench mesh`; `MM_BENCH_MAX=1e6` skips the largest board.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mortonmesh::pointer::PointerTree;
use mortonmesh::{board_for_leaves, write_mesh, Balance, Format, LinearTree, Mesh, MeshTimes};
use std::hint::black_box;
use std::time::Duration;

mod common;
use common::{pool, sizes};

/// One pass's time, out of a run's [`MeshTimes`].
type Pass = fn(&MeshTimes) -> f64;

fn bench(c: &mut Criterion) {
    let one = pool(1);
    let two = pool(2);
    let mut g = c.benchmark_group("mesh");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for n in sizes() {
        let layout = board_for_leaves(n, 1);
        let tree = LinearTree::from_layout(&layout).balance(Balance::Edge);
        g.throughput(Throughput::Elements(tree.len() as u64));
        for (name, p) in [("linear/1t", &one), ("linear/2t", &two)] {
            g.bench_with_input(BenchmarkId::new(name, n), &tree, |b, t| {
                p.install(|| b.iter(|| black_box(Mesh::from_tree(&layout, t).expect("mesh"))))
            });
        }
        if n <= 1_000_000 {
            let p = PointerTree::from_leaves(tree.size_log2(), tree.leaves()).expect("tree");
            g.bench_with_input(BenchmarkId::new("pointer", n), &p, |b, p| {
                b.iter(|| black_box(p.mesh(&layout)))
            });
        }
    }
    g.finish();

    // The mesh pass's own passes (each line times one pass of a whole run).
    let mut g = c.benchmark_group("mesh-passes");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for n in sizes().into_iter().filter(|&n| n >= 1_000_000) {
        let layout = board_for_leaves(n, 1);
        let tree = LinearTree::from_layout(&layout).balance(Balance::Edge);
        g.throughput(Throughput::Elements(tree.len() as u64));
        let passes: [(&str, Pass); 5] = [
            ("records", |t| t.records),
            ("links", |t| t.links),
            ("labels", |t| t.labels),
            ("counts", |t| t.counts),
            ("fill", |t| t.fill),
        ];
        for (threads, p) in [("1t", &one), ("2t", &two)] {
            for (pass, get) in passes {
                let id = BenchmarkId::new(format!("{pass}/{threads}"), n);
                g.bench_with_input(id, &tree, |b, t| {
                    p.install(|| {
                        b.iter_custom(|iters| {
                            let mut s = 0.0;
                            for _ in 0..iters {
                                let (mesh, times) =
                                    Mesh::from_tree_timed(&layout, t).expect("mesh");
                                black_box(mesh);
                                s += get(&times);
                            }
                            Duration::from_secs_f64(s)
                        })
                    })
                });
            }
        }
    }
    g.finish();

    // Writers, into memory (the file system's speed is measured by `mortonmesh bench --write`).
    let mut g = c.benchmark_group("write");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    let layout = board_for_leaves(1_000_000, 1);
    let mesh = Mesh::from_layout(&layout).expect("mesh");
    for (name, f) in [
        ("msh-binary", Format::MshBinary),
        ("msh-ascii", Format::Msh),
        ("vtu", Format::Vtu),
        ("vtu-ascii", Format::VtuAscii),
    ] {
        let mut probe = Vec::new();
        write_mesh(&mesh, &layout, f, &mut probe).expect("write");
        g.throughput(Throughput::Bytes(probe.len() as u64));
        // Into one buffer, reused: the writer's own speed, not the first touch of fresh pages
        // (which this VM makes slow and erratic, docs/BENCHMARKS.md).
        let mut out = Vec::with_capacity(probe.len());
        g.bench_function(name, |b| {
            b.iter(|| {
                out.clear();
                write_mesh(&mesh, &layout, f, &mut out).expect("write");
                black_box(out.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
