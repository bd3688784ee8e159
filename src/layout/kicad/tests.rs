//! How closely the staircases hug the true shapes (SPEC: mean deviation at most 0.6 unit, 99 %
//! of the boundary within 1.5 units, both ways), measured shape by shape against the float
//! shapes of the real boards' pads, vias and tracks, and of circles.

use super::octilinear::{Groups, Raster};
use super::shapes::{self, P};
use super::{board, sexpr};

/// Intervals of row `y` inside rings (even-odd).
fn row<T: Copy + Into<f64>>(rings: &[Vec<[T; 2]>], y: f64) -> Vec<(f64, f64)> {
    let mut xs = Vec::new();
    for r in rings {
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            let (a, b) = ([a[0].into(), a[1].into()], [b[0].into(), b[1].into()]);
            let (lo, hi): (P, P) = if a[1] <= b[1] { (a, b) } else { (b, a) };
            if lo[1] <= y && y < hi[1] {
                xs.push(lo[0] + (y - lo[1]) * (hi[0] - lo[0]) / (hi[1] - lo[1]));
            }
        }
    }
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

fn xor_len(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let len = |v: &[(f64, f64)]| v.iter().map(|(x, y)| y - x).sum::<f64>();
    let (mut i, mut j, mut both) = (0, 0, 0.0);
    while i < a.len() && j < b.len() {
        let (lo, hi) = (a[i].0.max(b[j].0), a[i].1.min(b[j].1));
        if hi > lo {
            both += hi - lo;
        }
        if a[i].1 < b[j].1 {
            i += 1;
        } else {
            j += 1;
        }
    }
    len(a) + len(b) - 2.0 * both
}

fn segments<T: Copy + Into<f64>>(rings: &[Vec<[T; 2]>]) -> Vec<(P, P)> {
    let mut out = Vec::new();
    for r in rings {
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            out.push(([a[0].into(), a[1].into()], [b[0].into(), b[1].into()]));
        }
    }
    out
}

fn seg_dist(p: P, (a, b): (P, P)) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Distances from points every 0.1 unit along `from` to the nearest point of `to`.
fn distances(from: &[(P, P)], to: &[(P, P)], out: &mut Vec<f64>) {
    for &(a, b) in from {
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.1).ceil().max(1.0) as usize;
        for s in 0..n {
            let t = s as f64 / n as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            out.push(
                to.iter()
                    .map(|&e| seg_dist(p, e))
                    .fold(f64::INFINITY, f64::min),
            );
        }
    }
}

/// Totals over many shapes.
#[derive(Default)]
struct Quality {
    shapes: usize,
    true_area: f64,
    out_area: f64,
    xor: f64,
    perimeter: f64,
    out_to_true: Vec<f64>,
    true_to_out: Vec<f64>,
}

impl Quality {
    /// Imports one shape (unit coordinates) on its own and measures it.
    fn add(&mut self, shape: &[Vec<P>]) {
        let b = shapes::bbox_of(&shape.iter().flatten().copied().collect::<Vec<P>>());
        // Move by whole units so the lattice stays the lattice.
        let (ox, oy) = (b[0].floor() - 2.0, b[1].floor() - 2.0);
        let s: Vec<Vec<P>> = shape
            .iter()
            .map(|r| r.iter().map(|p| [p[0] - ox, p[1] - oy]).collect())
            .collect();
        let (w, h) = ((b[2] - ox + 3.0) as usize, (b[3] - oy + 3.0) as usize);
        let mut raster = Raster::new(w, h);
        let mut g = Groups::new(1);
        raster.paint(&s, 0, &mut g);
        let mut cells = raster.pieces(&mut g);
        cells.repair(&mut g, None);
        let comps = cells.trace(&mut g).expect("a clean lattice");
        let rings: Vec<Vec<[i64; 2]>> = comps.into_iter().flat_map(|(_, r)| r).collect();
        let rings_f: Vec<Vec<P>> = rings
            .iter()
            .map(|r| r.iter().map(|p| [p[0] as f64, p[1] as f64]).collect())
            .collect();
        let dy = 1.0 / 16.0;
        let mut y = dy / 2.0;
        while y < h as f64 {
            let (t, o) = (row(&s, y), row(&rings_f, y));
            self.true_area += t.iter().map(|(a, b)| b - a).sum::<f64>() * dy;
            self.out_area += o.iter().map(|(a, b)| b - a).sum::<f64>() * dy;
            self.xor += xor_len(&t, &o) * dy;
            y += dy;
        }
        let (ts, os) = (segments(&s), segments(&rings_f));
        self.perimeter += ts
            .iter()
            .map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]))
            .sum::<f64>();
        distances(&os, &ts, &mut self.out_to_true);
        distances(&ts, &os, &mut self.true_to_out);
        self.shapes += 1;
    }

    fn p99(v: &[f64]) -> f64 {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64) * 0.99) as usize)
            .copied()
            .unwrap_or(0.0)
    }

    /// Checks the SPEC's figures and returns a line saying them.
    fn check(&self, what: &str) -> String {
        let mean = self.xor / self.perimeter;
        let (a, b) = (Self::p99(&self.out_to_true), Self::p99(&self.true_to_out));
        let line = format!(
            "{what}: {} shapes, area ratio {:.4}, mean deviation {mean:.3} unit, 99th percentile \
             distance staircase→true {a:.3}, true→staircase {b:.3}",
            self.shapes,
            self.out_area / self.true_area
        );
        assert!(mean <= 0.6 && a <= 1.5 && b <= 1.5, "{line}");
        line
    }
}

#[test]
fn circles_of_every_size_and_position_hug() {
    for r in [1.5, 3.0, 7.3, 20.0, 55.5] {
        let mut q = Quality::default();
        for k in 0..8 {
            let c = [40.0 + 0.137 * k as f64, 40.0 + 0.071 * k as f64];
            q.add(&[shapes::circle(c, r, 0.01)]);
        }
        println!("{}", q.check(&format!("circle r = {r}")));
    }
}

#[test]
fn real_board_pads_vias_and_tracks_hug() {
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/boards/kicad/");
    for name in ["k1-aioc.kicad_pcb", "TinyFPGA-BX.kicad_pcb"] {
        let path = format!("{base}{name}");
        let Ok(text) = std::fs::read_to_string(&path) else {
            assert!(
                std::env::var("MORTONMESH_REQUIRE_SHARED").as_deref() != Ok("1"),
                "{path} is missing and MORTONMESH_REQUIRE_SHARED=1"
            );
            println!("SKIPPED: {path} is missing");
            continue;
        };
        let pitch = 0.025;
        let root = sexpr::parse(&text).expect("a KiCad file");
        let b = board::read(&root, 0.01 * pitch);
        let mut qs: Vec<(&str, Quality)> = vec![
            ("pads", Quality::default()),
            ("vias", Quality::default()),
            ("tracks", Quality::default()),
        ];
        for item in b.items.iter().filter(|i| i.layers.contains(&0)) {
            let k = if item.kind.starts_with("pad/") {
                0
            } else if item.kind == "via" {
                1
            } else if item.kind == "track segment" {
                2
            } else {
                continue;
            };
            if item.shapes.len() != 1 {
                continue;
            }
            // Millimetres to units (origin anywhere: whole units only shift the lattice).
            let s: Vec<Vec<P>> = item.shapes[0]
                .iter()
                .map(|r| r.iter().map(|p| [p[0] / pitch, -p[1] / pitch]).collect())
                .collect();
            qs[k].1.add(&s);
        }
        for (what, q) in &qs {
            println!("{}", q.check(&format!("{name} F.Cu {what} at 25 µm")));
        }
    }
}
