//! The mesh on random valid layouts: every property `validate` checks, the linear pipeline
//! against the pointer pipeline, the book's triangle count, and point-in-polygon region tags.

mod common;

use common::arb_layout;
use mortonmesh::pointer::PointerTree;
use mortonmesh::{Balance, Dir, Layout, LinearTree, Mesh};
use proptest::prelude::*;

/// Triangles the book's construction makes, from the tree alone: two per leaf without hanging
/// nodes (whichever diagonal), else one per boundary vertex around the Steiner point.
fn book_triangle_count(t: &LinearTree) -> usize {
    (0..t.len())
        .map(|i| {
            let l = t.leaves()[i].level();
            let finer = Dir::SIDES
                .iter()
                .filter(|&&d| {
                    t.neighbours(i, d)
                        .iter()
                        .any(|&j| t.leaves()[j].level() > l)
                })
                .count();
            if finer == 0 {
                2
            } else {
                4 + finer
            }
        })
        .sum()
}

/// Region of a point (given times 6, so triangle centroids are integers) by ray casting
/// against every ring: brute force, independent of the mesh code.
fn region_brute(l: &Layout, px6: i64, py6: i64) -> u32 {
    for f in l.features() {
        let mut inside_any = false;
        for p in &f.polygons {
            let mut inside = false;
            for r in &p.rings {
                let n = r.len();
                for i in 0..n {
                    let (a, b) = (r[i], r[(i + 1) % n]);
                    let (ax, ay, bx, by) = (6 * a[0], 6 * a[1], 6 * b[0], 6 * b[1]);
                    if (ay > py6) != (by > py6) {
                        // x of the crossing > px6 ?  (exact, scaled by (by - ay))
                        let lhs = (ax - px6) as i128 * (by - ay) as i128
                            + (py6 - ay) as i128 * (bx - ax) as i128;
                        if (lhs > 0) == (by > ay) {
                            inside = !inside;
                        }
                    }
                }
            }
            inside_any |= inside;
        }
        if inside_any {
            return f.material;
        }
    }
    0
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn mesh_is_valid_and_equals_pointer_pipeline(l in arb_layout(6, 12)) {
        let t = LinearTree::from_layout(&l).balance(Balance::Edge);
        let m = Mesh::from_tree(&l, &t).unwrap();
        if let Err(e) = m.validate(&l) {
            prop_assert!(false, "{}", e);
        }
        let mut p = PointerTree::from_layout(&l);
        p.balance(Balance::Edge);
        prop_assert_eq!(&p.mesh(&l), &m);
        prop_assert_eq!(m.triangle_count(), book_triangle_count(&t));
        // O(p(S) log U): at most 6 triangles per leaf, leaves bounded as for the tree.
        let bound = 2 + 96 * (l.perimeter_steps() as usize + 1) * (l.size_log2() as usize + 1);
        prop_assert!(m.triangle_count() <= bound);
        // Region tags against ray casting at every centroid.
        for (tri, &r) in m.triangles.chunks_exact(3).zip(&m.regions) {
            let c = |k: usize| -> i64 { tri.iter().map(|&v| m.vertices[v as usize][k] as i64).sum::<i64>() * 2 };
            prop_assert_eq!(region_brute(&l, c(0), c(1)), r);
        }
    }

    #[test]
    fn corner_balanced_trees_mesh_too(l in arb_layout(5, 8)) {
        let t = LinearTree::from_layout(&l).balance(Balance::Corner);
        let m = Mesh::from_tree(&l, &t).unwrap();
        if let Err(e) = m.validate(&l) {
            prop_assert!(false, "{}", e);
        }
    }
}

#[test]
fn unbalanced_or_foreign_trees_are_refused() {
    let l = mortonmesh::board(7, 10, 2);
    let t = LinearTree::from_layout(&l);
    if !t.is_balanced(Balance::Edge) {
        assert!(Mesh::from_tree(&l, &t).is_err());
    }
    let other = LinearTree::root(6).unwrap();
    assert!(Mesh::from_tree(&l, &other).is_err());
}

#[test]
fn generated_board_mesh_is_valid_and_thread_independent() {
    let l = mortonmesh::board(10, 80, 5);
    let t = LinearTree::from_layout(&l).balance(Balance::Edge);
    let run = |n| common::with_threads(n, || Mesh::from_tree(&l, &t).unwrap());
    let m1 = run(1);
    m1.validate(&l).unwrap();
    assert_eq!(m1, run(2));
    assert_eq!(m1, run(4));
    let mut p = PointerTree::from_layout(&l);
    p.balance(Balance::Edge);
    assert_eq!(p.mesh(&l), m1);
}

#[test]
fn imbalance_along_a_side_is_refused() {
    // SW quadrant a leaf; east of it, SE's SW child a leaf (one level finer: fine at the corner)
    // but SE's NW child split again: two levels finer higher up the same side. NE is split so
    // that this is the tree's only imbalance.
    use mortonmesh::Key;
    let q = Key::ROOT.children().unwrap();
    let se = q[1].children().unwrap();
    let mut leaves = vec![q[0], se[0], se[1]];
    leaves.extend(se[2].children().unwrap());
    leaves.push(se[3]);
    leaves.push(q[2]);
    leaves.extend(q[3].children().unwrap());
    let t = LinearTree::from_leaves(3, leaves).unwrap();
    assert!(!t.is_balanced(Balance::Edge));
    let l = Layout::empty(3).unwrap();
    assert!(Mesh::from_tree(&l, &t).is_err());
    assert!(Mesh::from_tree(&l, &t.balance(Balance::Edge)).is_ok());
}

#[test]
fn imbalance_at_either_end_of_a_link_is_refused() {
    use mortonmesh::Key;
    let q = Key::ROOT.children().unwrap();
    let (sw, se) = (q[0].children().unwrap(), q[1].children().unwrap());
    // The SE quadrant a leaf; west of it, SW's SE child split again: leaves two levels finer
    // than their east neighbour, which only their east links see (the coarse leaf's sides
    // checked on their own are its E and N).
    let mut west = vec![sw[0]];
    west.extend(sw[1].children().unwrap());
    west.extend([sw[2], sw[3], q[1], q[2], q[3]]);
    // The SW quadrant a leaf; east of it, SE's SW child split again: the first leaf along its
    // E side two levels finer.
    let mut east = vec![q[0]];
    east.extend(se[0].children().unwrap());
    east.extend([se[1], se[2], se[3], q[2], q[3]]);
    let l = Layout::empty(3).unwrap();
    for leaves in [west, east] {
        let t = LinearTree::from_leaves(3, leaves).unwrap();
        assert!(!t.is_balanced(Balance::Edge));
        assert!(Mesh::from_tree(&l, &t).is_err());
        assert!(Mesh::from_tree(&l, &t.balance(Balance::Edge)).is_ok());
    }
}
