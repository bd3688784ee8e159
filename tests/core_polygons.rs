//! The polygon quadtree and its balance: linear against the pointer tree on random valid
//! layouts, and the structural properties of the build.

mod common;

use common::arb_layout;
use mortonmesh::pointer::PointerTree;
use mortonmesh::{Balance, Dir, Layout, LinearTree, MAX_LEVEL};
use proptest::prelude::*;

/// The build's rule, checked leaf by leaf against the geometry: a leaf touches the boundary only
/// if it is a unit square, and its parent touches it.
fn check_split_rule(l: &Layout, t: &LinearTree) {
    let shift = MAX_LEVEL - l.size_log2();
    let edges: Vec<_> = l.edges().collect();
    let meets = |k: mortonmesh::Key| {
        let (x0, y0, s) = (
            (k.x() >> shift) as i64,
            (k.y() >> shift) as i64,
            (k.side() >> shift) as i64,
        );
        edges.iter().any(|e| {
            // Exact closed segment / closed box test (octilinear: sample the lattice points).
            let (dx, dy) = ((e.b[0] - e.a[0]).signum(), (e.b[1] - e.a[1]).signum());
            let n = (e.b[0] - e.a[0]).abs().max((e.b[1] - e.a[1]).abs());
            (0..=n).any(|i| {
                let (x, y) = (e.a[0] + i * dx, e.a[1] + i * dy);
                x >= x0 && x <= x0 + s && y >= y0 && y <= y0 + s
            }) || (0..n).any(|i| {
                // Midpoints of diagonal steps (a step can cross a box corner region).
                let (x2, y2) = (2 * e.a[0] + (2 * i + 1) * dx, 2 * e.a[1] + (2 * i + 1) * dy);
                x2 >= 2 * x0 && x2 <= 2 * (x0 + s) && y2 >= 2 * y0 && y2 <= 2 * (y0 + s)
            })
        })
    };
    for &k in t.leaves() {
        if k.level() < l.size_log2() {
            assert!(!meets(k), "leaf {k:?} meets the boundary but was not split");
        }
        if let Some(p) = k.parent() {
            assert!(meets(p), "leaf {k:?}'s parent does not meet the boundary");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn polygon_tree_linear_equals_pointer(l in arb_layout(6, 12)) {
        let lin = LinearTree::from_layout(&l);
        lin.validate().unwrap();
        let ptr = PointerTree::from_layout(&l);
        // Whole trees: the leaves, and the deepest level kept beside them (scanned for the
        // pointer tree's).
        prop_assert_eq!(&lin, &ptr.to_linear());
        check_split_rule(&l, &lin);
        for kind in [Balance::Edge, Balance::Corner] {
            let lb = lin.balance(kind);
            let mut pb = ptr.clone();
            pb.balance(kind);
            prop_assert_eq!(&lb, &pb.to_linear());
            prop_assert!(lb.is_balanced(kind));
            prop_assert_eq!(&lb.balance(kind), &lb);
        }
    }

    #[test]
    fn polygon_tree_neighbours_linear_equals_pointer(l in arb_layout(5, 8)) {
        let t = LinearTree::from_layout(&l).balance(Balance::Edge);
        let p = PointerTree::from_leaves(t.size_log2(), t.leaves()).unwrap();
        let ids = p.leaf_ids();
        let pos: std::collections::HashMap<u32, usize> = ids.iter().enumerate().map(|(i, &v)| (v, i)).collect();
        for (i, &id) in ids.iter().enumerate() {
            for d in Dir::ALL {
                let lin = t.neighbours(i, d).to_vec();
                let ptr: Vec<usize> = p.neighbour_leaves(id, d).iter().map(|v| pos[v]).collect();
                prop_assert_eq!(lin, ptr);
            }
        }
    }

    #[test]
    fn tree_size_is_linear_in_perimeter(l in arb_layout(7, 16)) {
        // Theorem 4's counting: O(p(S) log U) leaves; here at most 4 per unit of perimeter per level, plus one.
        let t = LinearTree::from_layout(&l).balance(Balance::Edge);
        let bound = 1 + 16 * (l.perimeter_steps() as usize + 1) * (l.size_log2() as usize + 1);
        prop_assert!(t.len() <= bound, "{} leaves > {}", t.len(), bound);
    }
}

#[test]
fn generated_board_linear_equals_pointer_and_threads() {
    let l = mortonmesh::board(9, 60, 3);
    let lin = LinearTree::from_layout(&l);
    assert_eq!(
        lin.leaves(),
        PointerTree::from_layout(&l).leaves().as_slice()
    );
    let run = |n| {
        common::with_threads(n, || {
            let t = LinearTree::from_layout(&l);
            (t.balance(Balance::Edge), t.balance(Balance::Corner))
        })
    };
    let (a, b) = (run(1), run(4));
    assert_eq!(a, b);
    let mut p = PointerTree::from_layout(&l);
    p.balance(Balance::Edge);
    assert_eq!(a.0.leaves(), p.leaves().as_slice());
}

#[test]
fn large_board_parallel_paths_match_pointer() {
    // Big enough (~5e5 leaves) for every parallel step of build and balance to split its work.
    let l = mortonmesh::board(11, 300, 9);
    let run = |n| {
        common::with_threads(n, || {
            let t = LinearTree::from_layout(&l);
            (t.balance(Balance::Edge), t.balance(Balance::Corner))
        })
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a, b);
    assert!(a.0.len() > 300_000, "{} leaves", a.0.len());
    let mut p = PointerTree::from_layout(&l);
    assert_eq!(LinearTree::from_layout(&l).leaves(), p.leaves().as_slice());
    p.balance(Balance::Edge);
    assert_eq!(a.0.leaves(), p.leaves().as_slice());
}

#[test]
fn small_polygons_on_deep_grids_match_pointer() {
    // A few polygons on grids of 2^14 .. 2^29 units (the deepest): the split blocks are sparse in their
    // Morton buckets (or the buckets too wide for a bitmap), so the build sorts them.
    use mortonmesh::{Feature, Polygon};
    for d in [14, 20, MAX_LEVEL] {
        let at = (1i64 << (d - 1)) - 7;
        let octagon = Polygon::new(
            vec![
                [at + 3, at],
                [at + 7, at],
                [at + 10, at + 3],
                [at + 10, at + 7],
                [at + 7, at + 10],
                [at + 3, at + 10],
                [at, at + 7],
                [at, at + 3],
            ],
            vec![],
        );
        let pad = Polygon::rect(5, 9, 23, 12);
        let f = |name: &str, p| Feature {
            name: name.into(),
            material: 1,
            polygons: vec![p],
        };
        let l = Layout::new(d, vec![f("octagon", octagon), f("pad", pad)]).unwrap();
        let lin = LinearTree::from_layout(&l);
        let mut ptr = PointerTree::from_layout(&l);
        assert_eq!(lin, ptr.to_linear(), "d = {d}");
        ptr.balance(Balance::Edge);
        assert_eq!(lin.balance(Balance::Edge), ptr.to_linear(), "d = {d}");
    }
}

/// Octilinear rings that break the geometric rules as often as not: rectangles and diamonds
/// anywhere (overlapping, touching, nested), bow-ties (self-crossing), all inside Q.
fn arb_wild_ring(u: i64) -> impl Strategy<Value = Vec<[i64; 2]>> {
    let corner = (0..u, 0..u);
    prop_oneof![
        (corner.clone(), 1..u, 1..u).prop_map(move |((x, y), w, h)| {
            let (x1, y1) = ((x + w).min(u), (y + h).min(u));
            let x = x.min(x1 - 1);
            let y = y.min(y1 - 1);
            vec![[x, y], [x1, y], [x1, y1], [x, y1]]
        }),
        (corner.clone(), 1..u / 2).prop_map(move |((x, y), r)| {
            let r = r.min(x).min(y).min(u - x).min(u - y).max(1);
            let (x, y) = (x.clamp(r, u - r), y.clamp(r, u - r));
            vec![[x, y - r], [x + r, y], [x, y + r], [x - r, y]]
        }),
        (corner, 1..u).prop_map(move |((x, y), s)| {
            let s = s.min(u - x).min(u - y).max(1);
            let (x, y) = (x.min(u - s), y.min(u - s));
            vec![[x, y], [x + s, y + s], [x + s, y], [x, y + s]]
        }),
    ]
}

/// A layout of such rings at some size, with a domain of one such ring or none; `None` where
/// a ring came out degenerate (refused before any build, so of no interest here).
fn arb_wild_layout() -> impl Strategy<Value = Option<Layout>> {
    (3u32..8).prop_flat_map(|d| {
        let u = 1i64 << d;
        let rings = prop::collection::vec(prop::collection::vec(arb_wild_ring(u), 1..3), 1..5);
        (rings, prop::option::of(arb_wild_ring(u))).prop_map(move |(rings, domain)| {
            let features = rings
                .into_iter()
                .enumerate()
                .map(|(i, rs)| mortonmesh::Feature {
                    name: format!("f{i}"),
                    material: 1,
                    polygons: rs
                        .into_iter()
                        .map(|r| mortonmesh::Polygon::new(r, vec![]))
                        .collect(),
                })
                .collect();
            let layout = Layout::new(d, features).ok()?;
            match domain {
                Some(r) => layout
                    .with_domain(vec![mortonmesh::Polygon::new(r, vec![])])
                    .ok(),
                None => Some(layout),
            }
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The builds and the balance never panic on a layout that breaks the geometric rules
    /// (they describe what is there): the pipeline validates beside them and relies on it.
    /// What the validation refuses, the whole pipeline refuses with the same error; what it
    /// accepts meshes validly.
    #[test]
    fn invalid_layouts_build_and_balance_without_panicking(layout in arb_wild_layout()) {
        let Some(layout) = layout else { return Ok(()) };
        let lin = LinearTree::from_layout(&layout);
        let ptr = PointerTree::from_layout(&layout);
        // Whole trees: the leaves, and the deepest level kept beside them (scanned for the
        // pointer tree's).
        prop_assert_eq!(&lin, &ptr.to_linear());
        let _ = lin.balance(Balance::Edge);
        let mut pb = ptr.clone();
        pb.balance(Balance::Edge);
        let valid = mortonmesh::validate_layout(&layout);
        let mut text = Vec::new();
        mortonmesh::write_geojson(&layout, &mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        let mut mesher = mortonmesh::Mesher::default();
        match (valid, mesher.mesh_geojson(&text)) {
            (Err(e), Err(m)) => prop_assert_eq!(mortonmesh::MesherError::Input(e), m),
            (Ok(()), Ok((l, mesh))) => prop_assert!(mesh.validate(&l).is_ok()),
            (v, m) => prop_assert!(false, "validation {:?} but pipeline {:?}", v, m.map(|_| ())),
        }
    }
}
