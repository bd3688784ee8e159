//! The layout generators make valid layouts: a brute-force checker (exact integer arithmetic),
//! run on `common::arb_layout` and on `mortonmesh::board`.

mod common;

use common::{arb_layout, arb_points};
use mortonmesh::{board, board_for_leaves, Feature, Layout, Point, Polygon, MAX_LEVEL};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Exact predicates.

fn cross(o: Point, a: Point, b: Point) -> i128 {
    (a[0] - o[0]) as i128 * (b[1] - o[1]) as i128 - (a[1] - o[1]) as i128 * (b[0] - o[0]) as i128
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    cross(a, b, p) == 0
        && a[0].min(b[0]) <= p[0]
        && p[0] <= a[0].max(b[0])
        && a[1].min(b[1]) <= p[1]
        && p[1] <= a[1].max(b[1])
}

/// The closed segments a–b and c–d have a common point.
fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    if a[0].max(b[0]) < c[0].min(d[0])
        || c[0].max(d[0]) < a[0].min(b[0])
        || a[1].max(b[1]) < c[1].min(d[1])
        || c[1].max(d[1]) < a[1].min(b[1])
    {
        return false;
    }
    let (d1, d2) = (cross(a, b, c).signum(), cross(a, b, d).signum());
    let (d3, d4) = (cross(c, d, a).signum(), cross(c, d, b).signum());
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    on_segment(a, b, c) || on_segment(a, b, d) || on_segment(c, d, a) || on_segment(c, d, b)
}

fn edges(r: &[Point]) -> impl Iterator<Item = (Point, Point)> + '_ {
    (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()]))
}

/// Where a point is with respect to a ring.
#[derive(Debug, PartialEq)]
enum Side {
    Inside,
    On,
    Outside,
}

/// Exact point in ring (crossing number, half-open rule), after an exact on-boundary test.
fn locate(p: Point, r: &[Point]) -> Side {
    let mut inside = false;
    for (a, b) in edges(r) {
        if on_segment(a, b, p) {
            return Side::On;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            // The edge crosses the horizontal line through p; is the crossing right of p?
            let c = cross(a, b, p);
            if (c > 0) == (b[1] > a[1]) {
                inside = !inside;
            }
        }
    }
    if inside {
        Side::Inside
    } else {
        Side::Outside
    }
}

type BBox = [i64; 4];

fn bbox(r: &[Point]) -> BBox {
    let mut b = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
    for p in r {
        b = [
            b[0].min(p[0]),
            b[1].min(p[1]),
            b[2].max(p[0]),
            b[3].max(p[1]),
        ];
    }
    b
}

/// Closed boxes meet.
fn boxes_meet(a: &BBox, b: &BBox) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

fn rings_meet(r: &[Point], s: &[Point]) -> bool {
    if !boxes_meet(&bbox(r), &bbox(s)) {
        return false;
    }
    edges(r).any(|(a, b)| edges(s).any(|(c, d)| segments_meet(a, b, c, d)))
}

// ---------------------------------------------------------------------------------------------
// The checker.

/// A ring is simple: at least 3 vertices in [0,U], octilinear edges of non-zero length, no two
/// consecutive edges collinear (so no spikes and no straight-through vertices), no two other
/// edges meeting.
fn check_ring(r: &[Point], u: i64) -> Result<(), String> {
    let n = r.len();
    if n < 3 {
        return Err(format!("{n} vertices"));
    }
    for (i, v) in r.iter().enumerate() {
        if !(0..=u).contains(&v[0]) || !(0..=u).contains(&v[1]) {
            return Err(format!("vertex {i} {v:?} outside [0, {u}]"));
        }
    }
    for i in 0..n {
        let (a, b, c) = (r[i], r[(i + 1) % n], r[(i + 2) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        if dx == 0 && dy == 0 {
            return Err(format!("edge {i} {a:?} has zero length"));
        }
        if !(dx == 0 || dy == 0 || dx.abs() == dy.abs()) {
            return Err(format!("edge {i} {a:?}-{b:?} not octilinear"));
        }
        if cross(a, b, c) == 0 {
            return Err(format!("edges {i} and {} collinear at {b:?}", (i + 1) % n));
        }
    }
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (a, b, c, d) = (r[i], r[(i + 1) % n], r[j], r[(j + 1) % n]);
            if segments_meet(a, b, c, d) {
                return Err(format!("edges {i} {a:?}-{b:?} and {j} {c:?}-{d:?} meet"));
            }
        }
    }
    Ok(())
}

struct Poly<'a> {
    feature: usize,
    index: usize,
    p: &'a Polygon,
    bbox: BBox,
    hole_boxes: Vec<BBox>,
}

impl Poly<'_> {
    /// p (not on any ring of self) lies in the closed region of self.
    fn holds(&self, p: Point) -> bool {
        let [x0, y0, x1, y1] = self.bbox;
        if p[0] < x0 || p[0] > x1 || p[1] < y0 || p[1] > y1 {
            return false;
        }
        if locate(p, &self.p.rings[0]) == Side::Outside {
            return false;
        }
        !self.p.rings[1..]
            .iter()
            .zip(&self.hole_boxes)
            .any(|(h, b)| boxes_meet(b, &[p[0], p[1], p[0], p[1]]) && locate(p, h) == Side::Inside)
    }
}

fn check_polygon(p: &Polygon, u: i64) -> Result<(), String> {
    if p.rings.is_empty() {
        return Err("no rings".into());
    }
    for (ri, r) in p.rings.iter().enumerate() {
        check_ring(r, u).map_err(|e| format!("ring {ri}: {e}"))?;
    }
    let outer = &p.rings[0];
    let holes = &p.rings[1..];
    let boxes: Vec<BBox> = holes.iter().map(|h| bbox(h)).collect();
    for (hi, h) in holes.iter().enumerate() {
        if rings_meet(outer, h) {
            return Err(format!("hole {} meets the outer ring", hi + 1));
        }
        if locate(h[0], outer) != Side::Inside {
            return Err(format!("hole {} is not inside the outer ring", hi + 1));
        }
        for hj in hi + 1..holes.len() {
            if !boxes_meet(&boxes[hi], &boxes[hj]) {
                continue;
            }
            let g = &holes[hj];
            if rings_meet(h, g) {
                return Err(format!("holes {} and {} meet", hi + 1, hj + 1));
            }
            if locate(h[0], g) != Side::Outside || locate(g[0], h) != Side::Outside {
                return Err(format!("holes {} and {} are nested", hi + 1, hj + 1));
            }
        }
    }
    Ok(())
}

/// Every rule of the SPEC's input, checked by brute force (pruned by bounding boxes).
fn check_layout(l: &Layout) -> Result<(), String> {
    let u = l.size() as i64;
    let mut polys: Vec<Poly> = Vec::new();
    for (fi, f) in l.features().iter().enumerate() {
        if f.material < 1 {
            return Err(format!("feature {fi} ({}) has material 0", f.name));
        }
        if f.polygons.is_empty() {
            return Err(format!("feature {fi} ({}) has no polygons", f.name));
        }
        for (pi, p) in f.polygons.iter().enumerate() {
            check_polygon(p, u)
                .map_err(|e| format!("feature {fi} ({}) polygon {pi}: {e}", f.name))?;
            polys.push(Poly {
                feature: fi,
                index: pi,
                p,
                bbox: bbox(&p.rings[0]),
                hole_boxes: p.rings[1..].iter().map(|h| bbox(h)).collect(),
            });
        }
    }
    // Pairs whose closed bounding boxes meet, by a sweep in x.
    let mut order: Vec<usize> = (0..polys.len()).collect();
    order.sort_by_key(|&i| polys[i].bbox[0]);
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            let (a, b) = (&polys[i], &polys[j]);
            if b.bbox[0] > a.bbox[2] {
                break;
            }
            if !boxes_meet(&a.bbox, &b.bbox) {
                continue;
            }
            let name = |q: &Poly| format!("feature {} polygon {}", q.feature, q.index);
            for r in &a.p.rings {
                for s in &b.p.rings {
                    if rings_meet(r, s) {
                        return Err(format!("{} and {} touch", name(a), name(b)));
                    }
                }
            }
            if a.holds(b.p.rings[0][0]) || b.holds(a.p.rings[0][0]) {
                return Err(format!("{} and {} overlap", name(a), name(b)));
            }
        }
    }
    Ok(())
}

fn polygon_count(l: &Layout) -> usize {
    l.features().iter().map(|f| f.polygons.len()).sum()
}

// ---------------------------------------------------------------------------------------------
// The checker itself.

fn layout(d: u32, polys: Vec<Vec<Vec<Point>>>) -> Layout {
    let features = polys
        .into_iter()
        .enumerate()
        .map(|(i, rings)| Feature {
            name: format!("f{i}"),
            material: 1,
            polygons: vec![Polygon { rings }],
        })
        .collect();
    Layout::new(d, features).unwrap()
}

#[test]
fn checker_accepts_and_rejects() {
    let sq = |x0: i64, y0: i64, x1: i64, y1: i64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    // Valid: one unit apart; a triangle; Q itself; a hole with an island.
    assert_eq!(
        check_layout(&layout(3, vec![vec![sq(0, 0, 2, 2)], vec![sq(3, 0, 8, 2)]])),
        Ok(())
    );
    assert_eq!(
        check_layout(&layout(1, vec![vec![vec![[0, 0], [2, 0], [0, 2]]]])),
        Ok(())
    );
    assert_eq!(check_layout(&layout(0, vec![vec![sq(0, 0, 1, 1)]])), Ok(()));
    let holed = vec![sq(0, 0, 8, 8), sq(1, 1, 7, 7)];
    assert_eq!(
        check_layout(&layout(3, vec![holed.clone(), vec![sq(2, 2, 6, 6)]])),
        Ok(())
    );
    // Diagonal gap of 1/√2 is fine.
    let t1 = vec![[0, 0], [3, 0], [0, 3]];
    let t2 = vec![[4, 0], [4, 4], [0, 4]];
    assert_eq!(check_layout(&layout(2, vec![vec![t1], vec![t2]])), Ok(()));

    let bad = |l: Layout| assert!(check_layout(&l).is_err(), "{l:?}");
    // Touching at a corner, along a side, overlapping, nested.
    bad(layout(3, vec![vec![sq(0, 0, 2, 2)], vec![sq(2, 2, 4, 4)]]));
    bad(layout(3, vec![vec![sq(0, 0, 2, 2)], vec![sq(2, 0, 4, 1)]]));
    bad(layout(3, vec![vec![sq(0, 0, 3, 3)], vec![sq(2, 2, 4, 4)]]));
    bad(layout(3, vec![vec![sq(0, 0, 8, 8)], vec![sq(2, 2, 4, 4)]]));
    bad(layout(3, vec![vec![sq(2, 2, 4, 4)], vec![sq(0, 0, 8, 8)]]));
    // A polygon inside the solid part of a holed one, or one touching a hole's ring.
    bad(layout(
        4,
        vec![
            vec![sq(0, 0, 16, 16), sq(8, 8, 12, 12)],
            vec![sq(2, 2, 4, 4)],
        ],
    ));
    bad(layout(3, vec![holed.clone(), vec![sq(1, 2, 6, 6)]]));
    // A vertex of a triangle on another's hypotenuse.
    bad(layout(
        2,
        vec![
            vec![vec![[0, 0], [2, 0], [0, 2]]],
            vec![vec![[1, 1], [3, 1], [3, 3]]],
        ],
    ));
    // Bow tie, spike, straight-through vertex, repeated vertex.
    bad(layout(2, vec![vec![vec![[0, 0], [2, 2], [2, 0], [0, 2]]]]));
    bad(layout(
        2,
        vec![vec![vec![[0, 0], [3, 0], [3, 3], [3, 2], [0, 2]]]],
    ));
    bad(layout(2, vec![vec![vec![[0, 0], [1, 0], [2, 0], [2, 2]]]]));
    bad(layout(
        3,
        vec![vec![vec![
            [0, 0],
            [2, 0],
            [2, 2],
            [4, 2],
            [4, 4],
            [2, 4],
            [2, 2],
            [0, 2],
        ]]],
    ));
    // Holes touching the outer ring, touching each other, nested, outside.
    bad(layout(3, vec![vec![sq(0, 0, 8, 8), sq(0, 1, 2, 2)]]));
    bad(layout(
        3,
        vec![vec![sq(0, 0, 8, 8), sq(1, 1, 3, 3), sq(3, 3, 5, 5)]],
    ));
    bad(layout(
        3,
        vec![vec![sq(0, 0, 8, 8), sq(1, 1, 7, 7), sq(2, 2, 3, 3)]],
    ));
    bad(layout(4, vec![vec![sq(0, 0, 8, 8), sq(9, 9, 10, 10)]]));
}

// ---------------------------------------------------------------------------------------------
// arb_layout and arb_points.

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arb_layout_is_valid(l in arb_layout(6, 12)) {
        prop_assert!(polygon_count(&l) <= 12);
        if let Err(e) = check_layout(&l) {
            return Err(TestCaseError::fail(format!("{e}\n{l:?}")));
        }
    }

    #[test]
    fn arb_layout_tiny_is_valid(l in arb_layout(2, 4)) {
        prop_assert!(polygon_count(&l) <= 4);
        if let Err(e) = check_layout(&l) {
            return Err(TestCaseError::fail(format!("{e}\n{l:?}")));
        }
    }

    #[test]
    fn arb_points_are_distinct_and_inside((d, pts) in arb_points(40)) {
        let u = (1u64 << d) as f64;
        let mut seen = std::collections::HashSet::new();
        for p in &pts {
            prop_assert!(p[0] >= 0.0 && p[0] <= u && p[1] >= 0.0 && p[1] <= u, "{p:?}");
            prop_assert!(seen.insert((p[0].to_bits(), p[1].to_bits())));
        }
    }
}

/// arb_layout covers what it promises, over a fixed sample.
#[test]
fn arb_layout_covers_cases() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strat = arb_layout(5, 10);
    let (
        mut empty,
        mut whole,
        mut holes,
        mut islands,
        mut diag,
        mut unit_tri,
        mut border,
        mut gap1,
    ) = (0, 0, 0, 0, 0, 0, 0, 0);
    let mut sizes = std::collections::HashSet::new();
    for _ in 0..600 {
        let l = strat.new_tree(&mut runner).unwrap().current();
        let u = l.size() as i64;
        sizes.insert(l.size_log2());
        if l.features().is_empty() {
            empty += 1;
        }
        let polys: Vec<&Polygon> = l.features().iter().flat_map(|f| &f.polygons).collect();
        for p in &polys {
            if p.rings[0] == vec![[0, 0], [u, 0], [u, u], [0, u]] {
                whole += 1;
            }
            if p.rings.len() > 1 {
                holes += 1;
                let hb: Vec<BBox> = p.rings[1..].iter().map(|h| bbox(h)).collect();
                if polys.iter().any(|q| {
                    let b = bbox(&q.rings[0]);
                    hb.iter()
                        .any(|h| h[0] < b[0] && b[2] < h[2] && h[1] < b[1] && b[3] < h[3])
                }) {
                    islands += 1;
                }
            }
            let r = &p.rings[0];
            if edges(r).any(|(a, b)| a[0] != b[0] && a[1] != b[1]) {
                diag += 1;
            }
            if r.len() == 3 && bbox(r)[2] - bbox(r)[0] == 1 {
                unit_tri += 1;
            }
            if r.iter()
                .any(|v| v[0] == 0 || v[1] == 0 || v[0] == u || v[1] == u)
            {
                border += 1;
            }
        }
        // Two vertices of different polygons one unit apart.
        'pairs: for (i, p) in polys.iter().enumerate() {
            for q in &polys[i + 1..] {
                for a in &p.rings[0] {
                    for b in &q.rings[0] {
                        if (a[0] - b[0]).abs() + (a[1] - b[1]).abs() == 1 {
                            gap1 += 1;
                            break 'pairs;
                        }
                    }
                }
            }
        }
    }
    let counts = [empty, whole, holes, islands, diag, unit_tri, border, gap1];
    assert!(
        counts.iter().all(|&c| c > 0),
        "empty, Q, holes, islands, diagonal, unit triangle, border, gap 1: {counts:?}"
    );
    assert_eq!(sizes.len(), 6, "{sizes:?}");
}

// ---------------------------------------------------------------------------------------------
// board().

fn check_board(d: u32, n: usize, seed: u64) -> Layout {
    let l = board(d, n, seed);
    assert_eq!(l.size_log2(), d.min(MAX_LEVEL));
    if let Err(e) = check_layout(&l) {
        panic!("board({d}, {n}, {seed}): {e}");
    }
    l
}

#[test]
fn board_edge_cases_are_valid() {
    for seed in 0..4 {
        for (d, n) in [
            (0, 0),
            (0, 1),
            (0, 5),
            (1, 1),
            (1, 10),
            (2, 1),
            (2, 3),
            (2, 100),
            (3, 1_000_000),
            (4, 17),
            (5, usize::MAX),
            (10, 0),
            (29, 1),
            (29, 7),
            (29, 60),
            (40, 3),
            (u32::MAX, 2),
        ] {
            let l = check_board(d, n, seed);
            let c = polygon_count(&l);
            if n == 0 {
                assert_eq!(c, 0);
            } else {
                assert!(c >= 1 && c <= n, "board({d}, {n}): {c} polygons");
            }
        }
    }
    // U = 1 holds exactly Q, a unit square, or a unit triangle.
    for seed in 0..20 {
        let l = board(0, 3, seed);
        assert_eq!(polygon_count(&l), 1);
    }
}

#[test]
fn board_has_exactly_the_polygons_that_fit() {
    for d in 0..=9u32 {
        let cap = ((1usize << d) / 2).max(1).pow(2);
        for n in [1, 2, 3, 5, 8, 13, 40, 99, 250, 1000, 5000] {
            let l = board(d, n, d as u64 * 1000 + n as u64);
            assert_eq!(polygon_count(&l), n.min(cap), "board({d}, {n})");
        }
    }
}

#[test]
fn board_for_leaves_is_close() {
    use mortonmesh::{Balance, LinearTree};
    for (t, seed) in [(10_000, 1), (30_000, 2), (100_000, 3)] {
        let l = board_for_leaves(t, seed);
        let leaves = LinearTree::from_layout(&l).balance(Balance::Edge).len();
        assert!(
            leaves * 10 >= t * 7 && leaves * 10 <= t * 14,
            "target {t}: {leaves} leaves"
        );
    }
}

#[test]
fn board_small_and_medium_are_valid() {
    for seed in 0..3 {
        for (d, n) in [
            (3, 4),
            (4, 20),
            (5, 30),
            (6, 50),
            (7, 100),
            (8, 100),
            (9, 60),
            (10, 300),
            (12, 600),
        ] {
            let l = check_board(d, n, seed);
            assert_eq!(polygon_count(&l), n, "board({d}, {n}, {seed})");
        }
    }
}

#[test]
fn board_has_the_promised_mix() {
    let l = check_board(11, 900, 5);
    let u = l.size() as i64;
    let names = |stem: &str| {
        l.features()
            .iter()
            .filter(|f| f.name.starts_with(stem))
            .count()
    };
    assert!(names("pad") > 100 && names("via") > 100 && names("trace") > 100);
    let pours: Vec<&Feature> = l
        .features()
        .iter()
        .filter(|f| f.name.starts_with("pour"))
        .collect();
    assert!(!pours.is_empty());
    let max_holes = pours
        .iter()
        .flat_map(|f| &f.polygons)
        .map(|p| p.rings.len() - 1)
        .max()
        .unwrap();
    assert!(max_holes >= 10, "{max_holes}");
    let materials: std::collections::HashSet<u32> =
        l.features().iter().map(|f| f.material).collect();
    assert!(materials.len() >= 3, "{materials:?}");
    let edges: Vec<(Point, Point)> = l.edges().map(|e| (e.a, e.b)).collect();
    assert!(
        edges.iter().any(|(a, b)| a[0] != b[0] && a[1] != b[1]),
        "no diagonal edges"
    );
    for side in 0..4 {
        let on = |p: &Point| match side {
            0 => p[0] == 0,
            1 => p[1] == 0,
            2 => p[0] == u,
            _ => p[1] == u,
        };
        assert!(
            edges.iter().any(|(a, b)| on(a) && on(b)),
            "no edge on side {side}"
        );
    }
    // Some components exactly one unit apart: vertices of different features at distance 1.
    let mut verts: Vec<(Point, usize)> = Vec::new();
    for (fi, f) in l.features().iter().enumerate() {
        for p in &f.polygons {
            for r in &p.rings {
                verts.extend(r.iter().map(|&v| (v, fi)));
            }
        }
    }
    verts.sort();
    let set: std::collections::HashMap<Point, usize> = verts.iter().copied().collect();
    let close = verts
        .iter()
        .filter(|(v, fi)| set.get(&[v[0] + 1, v[1]]).is_some_and(|g| g != fi))
        .count();
    assert!(close >= 10, "{close}");
}

#[test]
fn board_is_deterministic() {
    let a = board(12, 2000, 7);
    assert_eq!(a, board(12, 2000, 7));
    assert_ne!(a, board(12, 2000, 8));
    assert_eq!(polygon_count(&a), 2000);
    // A large one: determinism and the layout's own checks only.
    let big = board(16, 14_000, 1);
    assert_eq!(big, board(16, 14_000, 1));
    assert_eq!(polygon_count(&big), 14_000);
    assert!(Layout::new(big.size_log2(), big.features().to_vec()).is_ok());
    let small = board_for_leaves(10_000, 3);
    assert_eq!(small, board_for_leaves(10_000, 3));
    check_layout(&small).unwrap();
}
