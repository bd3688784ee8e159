//! The linear tree against the pointer tree and brute force, on point sets and random trees.

mod common;

use mortonmesh::pointer::PointerTree;
use mortonmesh::{Balance, Dir, Key, LinearTree, PointTree, MAX_LEVEL};
use proptest::prelude::*;

/// A random tree: split the root, then random leaves, `splits` times, at most `max_level` deep.
fn arb_tree(max_level: u32) -> impl Strategy<Value = LinearTree> {
    (
        prop::collection::vec(any::<u64>(), 0..60),
        0..=max_level.min(MAX_LEVEL),
    )
        .prop_map(move |(picks, d)| {
            let mut leaves = vec![Key::ROOT];
            for p in picks {
                let i = (p as usize) % leaves.len();
                let k = leaves[i];
                if k.level() < d {
                    leaves.splice(i..=i, k.children().unwrap());
                }
            }
            LinearTree::from_leaves(d, leaves).unwrap()
        })
}

/// The same tree as a pointer tree, split along the linear tree's leaves.
fn pointer_from(t: &LinearTree) -> PointerTree {
    PointerTree::from_leaves(t.size_log2(), t.leaves()).unwrap()
}

/// Integer geometry of a key at finest resolution.
fn rect(k: Key) -> (i64, i64, i64) {
    (k.x() as i64, k.y() as i64, k.side() as i64)
}

/// The book's neighbour answer by scanning every leaf.
fn brute_neighbours(t: &LinearTree, i: usize, d: Dir) -> Vec<usize> {
    let (x, y, s) = rect(t.leaves()[i]);
    let (dx, dy) = d.delta();
    let (nx, ny) = (x + dx as i64 * s, y + dy as i64 * s);
    let full = 1i64 << MAX_LEVEL;
    if nx < 0 || ny < 0 || nx >= full || ny >= full || t.leaves()[i].level() == 0 {
        return vec![];
    }
    let mut out = vec![];
    for (j, &k) in t.leaves().iter().enumerate() {
        let (kx, ky, ks) = rect(k);
        let contains = kx <= nx && ky <= ny && kx + ks >= nx + s && ky + ks >= ny + s;
        let inside = kx >= nx && ky >= ny && kx + ks <= nx + s && ky + ks <= ny + s;
        // Touching the side of n facing the query leaf.
        let touch_x = match -dx {
            -1 => kx == nx,
            1 => kx + ks == nx + s,
            _ => true,
        };
        let touch_y = match -dy {
            -1 => ky == ny,
            1 => ky + ks == ny + s,
            _ => true,
        };
        if contains || (inside && touch_x && touch_y) {
            out.push(j);
        }
    }
    out
}

/// Balanced by definition, comparing every pair of leaves.
fn brute_balanced(t: &LinearTree, kind: Balance) -> bool {
    let l = t.leaves();
    for a in 0..l.len() {
        for b in a + 1..l.len() {
            let (ax, ay, as_) = rect(l[a]);
            let (bx, by, bs) = rect(l[b]);
            let ox = (ax + as_).min(bx + bs) - ax.max(bx);
            let oy = (ay + as_).min(by + bs) - ay.max(by);
            let edge = (ox == 0 && oy > 0) || (oy == 0 && ox > 0);
            let corner = ox == 0 && oy == 0;
            let counts = edge || (corner && kind == Balance::Corner);
            if counts && l[a].level().abs_diff(l[b].level()) > 1 {
                return false;
            }
        }
    }
    true
}

fn is_refinement(fine: &LinearTree, coarse: &LinearTree) -> bool {
    fine.leaves()
        .iter()
        .all(|&k| coarse.leaves()[coarse.leaf_at(k)].contains(k))
}

fn arb_points() -> impl Strategy<Value = (u32, Vec<[f64; 2]>)> {
    (0u32..8).prop_flat_map(|d| {
        let u = (1u64 << d) as f64;
        // Mix grid-aligned coordinates (on split lines) with arbitrary ones.
        let coord = prop_oneof![
            (0u32..=64).prop_map(move |i| i as f64 * u / 64.0),
            (0.0..=u),
        ];
        (
            Just(d),
            prop::collection::vec([coord.clone(), coord], 0..40),
        )
    })
}

fn dedup_points(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let mut seen = std::collections::HashSet::new();
    pts.retain(|p| seen.insert((p[0].to_bits(), p[1].to_bits())));
    pts
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn point_tree_linear_equals_pointer((d, pts) in arb_points()) {
        let pts = dedup_points(pts);
        let lin = PointTree::new(d, &pts);
        let ptr = PointerTree::from_points(d, &pts);
        match (lin, ptr) {
            (Ok(lin), Ok(mut ptr)) => {
                let pl = ptr.leaves();
                prop_assert_eq!(lin.tree().leaves(), pl.as_slice());
                lin.tree().validate().unwrap();
                // Leaves know their points.
                for (i, v) in ptr.leaf_ids().into_iter().enumerate() {
                    prop_assert_eq!(lin.point_of_leaf(i), ptr.point(v));
                }
                for kind in [Balance::Edge, Balance::Corner] {
                    let lb = lin.tree().balance(kind);
                    let mut pb = ptr.clone();
                    pb.balance(kind);
                    let pl = pb.leaves();
                    prop_assert_eq!(lb.leaves(), pl.as_slice());
                }
                ptr.balance(Balance::Edge);
                // Lemma 1: depth <= log2(s / c) + 3/2, c the closest pair distance.
                if pts.len() >= 2 {
                    let mut c = f64::INFINITY;
                    for a in 0..pts.len() { for b in a + 1..pts.len() {
                        c = c.min(((pts[a][0]-pts[b][0]).powi(2) + (pts[a][1]-pts[b][1]).powi(2)).sqrt());
                    }}
                    let s = (1u64 << d) as f64;
                    prop_assert!(lin.tree().depth() as f64 <= (s / c).log2() + 1.5 + 1e-9);
                    // Theorem 1: O((d+1) n) nodes; here leaves <= 3 (depth) n + 1.
                    prop_assert!(lin.tree().len() <= 3 * lin.tree().depth() as usize * pts.len() + 1);
                }
            }
            (Err(a), Err(_)) => {
                let ok = matches!(a, mortonmesh::Error::InseparablePoints { .. });
                prop_assert!(ok);
            }
            (a, b) => prop_assert!(false, "linear {:?} vs pointer {:?}", a.is_ok(), b.is_ok()),
        }
    }

    #[test]
    fn range_query_matches_scan((d, pts) in arb_points(), r in [0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0]) {
        let pts = dedup_points(pts);
        if let Ok(t) = PointTree::new(d, &pts) {
            let u = (1u64 << d) as f64;
            let (x0, x1) = ((r[0].min(r[1])) * u, (r[0].max(r[1])) * u);
            let (y0, y1) = ((r[2].min(r[3])) * u, (r[2].max(r[3])) * u);
            let expect: Vec<usize> = (0..pts.len())
                .filter(|&i| pts[i][0] >= x0 && pts[i][0] <= x1 && pts[i][1] >= y0 && pts[i][1] <= y1)
                .collect();
            prop_assert_eq!(t.range(x0, y0, x1, y1), expect);
        }
    }

    #[test]
    fn neighbours_linear_pointer_brute(t in arb_tree(6)) {
        let p = pointer_from(&t);
        let ids = p.leaf_ids();
        for i in 0..t.len() {
            for d in Dir::ALL {
                let lin: Vec<usize> = t.neighbours(i, d).to_vec();
                let ptr: Vec<usize> = p.neighbour_leaves(ids[i], d).iter()
                    .map(|v| ids.iter().position(|w| w == v).unwrap()).collect();
                prop_assert_eq!(&lin, &ptr, "leaf {} dir {:?}", i, d);
                prop_assert_eq!(&lin, &brute_neighbours(&t, i, d), "leaf {} dir {:?}", i, d);
            }
        }
        let sn = t.side_neighbours();
        for i in 0..t.len() {
            for d in Dir::SIDES {
                let bulk: Vec<usize> = sn.get(i, d).iter().map(|&j| j as usize).collect();
                prop_assert_eq!(bulk, t.neighbours(i, d).to_vec());
            }
        }
    }

    #[test]
    fn balance_properties(t in arb_tree(7)) {
        for kind in [Balance::Edge, Balance::Corner] {
            let b = t.balance(kind);
            b.validate().unwrap();
            prop_assert!(brute_balanced(&b, kind));
            prop_assert_eq!(b.is_balanced(kind), true);
            prop_assert_eq!(t.is_balanced(kind), brute_balanced(&t, kind));
            prop_assert!(is_refinement(&b, &t));
            prop_assert_eq!(&b.balance(kind), &b, "idempotent");
            let mut p = pointer_from(&t);
            p.balance(kind);
            let pl = p.leaves();
            prop_assert_eq!(b.leaves(), pl.as_slice());
        }
    }
}

#[test]
fn balance_is_thread_count_independent() {
    // A deep, lopsided tree: big enough to use several tasks in the parallel steps.
    let mut leaves = vec![Key::ROOT];
    let mut seed = 7u64;
    for _ in 0..3000 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let i = (seed >> 33) as usize % leaves.len();
        if leaves[i].level() < 14 {
            let k = leaves[i];
            leaves.splice(i..=i, k.children().unwrap());
        }
    }
    let t = LinearTree::from_leaves(14, leaves).unwrap();
    let run = |n| {
        common::with_threads(n, || {
            (
                t.balance(Balance::Edge),
                t.balance(Balance::Corner),
                t.side_neighbours(),
            )
        })
    };
    assert_eq!(run(1), run(4));
}

#[test]
fn deepest_level_points() {
    // Two points one finest cell apart at the deepest level of a unit domain.
    let h = 1.0 / (1u64 << MAX_LEVEL) as f64;
    let pts = [[0.5 * h, 0.5 * h], [1.5 * h, 0.5 * h]];
    let t = PointTree::new(0, &pts).unwrap();
    assert_eq!(t.tree().depth(), MAX_LEVEL);
    let p = PointerTree::from_points(0, &pts).unwrap();
    assert_eq!(t.tree().leaves(), p.leaves().as_slice());
    let b = t.tree().balance(Balance::Edge);
    assert!(b.is_balanced(Balance::Edge));
}

#[test]
fn deep_sparse_levels_balance_as_pointer() {
    // Clusters of points a few finest cells apart, deep in a large domain: the deep levels
    // hold far fewer nodes than places (the balance then searches sorted nodes instead of
    // using a bitmap), the coarse ones are dense. Both must give the pointer tree's leaves.
    let h = 1.0 / (1u64 << (MAX_LEVEL - 4)) as f64;
    let mut pts = Vec::new();
    for (cx, cy) in [(0.3, 0.7), (0.71, 0.2), (0.5, 0.5)] {
        for i in 0..6 {
            pts.push([
                cx + (i as f64 * 2.5 + 0.5) * h,
                cy + ((i * i) as f64 + 0.5) * h,
            ]);
        }
    }
    let t = PointTree::new(0, &pts).unwrap();
    assert!(t.tree().depth() >= 20);
    let p = PointerTree::from_points(0, &pts).unwrap();
    for kind in [Balance::Edge, Balance::Corner] {
        let b = t.tree().balance(kind);
        let mut pb = p.clone();
        pb.balance(kind);
        assert_eq!(b.leaves(), pb.leaves().as_slice());
        assert!(b.is_balanced(kind));
    }
}

#[test]
fn coarse_leaves_at_the_origin_keep_their_parents() {
    // The SW quadrant split once, the rest whole: its four leaves sort before every finer
    // quadrant's key, and their parent must stay internal.
    let c = Key::ROOT.children().unwrap();
    let mut leaves: Vec<Key> = c[0].children().unwrap().to_vec();
    leaves.extend(&c[1..]);
    let t = LinearTree::from_leaves(3, leaves).unwrap();
    let p = PointerTree::from_leaves(3, t.leaves()).unwrap();
    for kind in [Balance::Edge, Balance::Corner] {
        let b = t.balance(kind);
        let mut pb = p.clone();
        pb.balance(kind);
        assert_eq!(b.leaves(), pb.leaves().as_slice());
        assert_eq!(b.len(), 7);
    }
}
