//! The mesh domain (SPEC, "The mesh domain"): random layouts with a domain through both
//! engines and the checker, and the cases of issue 9 one by one.

mod common;

use common::{arb_domain_layout, arb_layout, domain_polygons, with_domain, with_threads};
use mortonmesh::pointer::PointerTree;
use mortonmesh::{parse_layout, Balance, Feature, Layout, LinearTree, Mesh, Polygon, BORDER_TAG};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

/// The mesh of `l` through the linear pipeline, checked, and equal to the pointer pipeline's.
fn mesh_both(l: &Layout) -> Mesh {
    let t = LinearTree::from_layout(l);
    let mut p = PointerTree::from_layout(l);
    // Whole trees: the leaves and the deepest level the build keeps beside them (the pointer
    // tree's found by a scan).
    assert_eq!(p.to_linear(), t, "unbalanced trees differ");
    let t = t.balance(Balance::Edge);
    p.balance(Balance::Edge);
    assert_eq!(p.to_linear(), t, "balanced trees differ");
    let m = Mesh::from_tree(l, &t).unwrap();
    if let Err(e) = m.validate(l) {
        panic!("{e}");
    }
    assert_eq!(p.mesh(l), m, "linear and pointer meshes differ");
    m
}

fn area2(m: &Mesh) -> i64 {
    m.triangles
        .chunks_exact(3)
        .map(|t| {
            let p = |i: usize| m.vertices[t[i] as usize].map(|c| c as i64);
            let (a, b, c) = (p(0), p(1), p(2));
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        })
        .sum()
}

/// A layout of Q = 2^size_log2 with no copper and `domain` as its mesh domain.
fn bare(size_log2: u32, domain: Polygon) -> Layout {
    Layout::empty(size_log2)
        .unwrap()
        .with_domain(vec![domain])
        .unwrap()
}

fn pad(name: &str, material: u32, polygons: Vec<Polygon>) -> Feature {
    Feature {
        name: name.into(),
        material,
        polygons,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn domain_meshes_are_valid_and_engines_agree(l in arb_domain_layout(6, 10)) {
        let m = mesh_both(&l);
        // Every vertex is used, and the border tag runs exactly along the domain.
        let mut used = vec![false; m.vertices.len()];
        for &v in &m.triangles {
            used[v as usize] = true;
        }
        prop_assert!(used.iter().all(|&u| u));
    }

    #[test]
    fn domain_of_q_changes_nothing(l in arb_layout(6, 10)) {
        let u = l.size() as i64;
        let lq = l.clone().with_domain(vec![Polygon::rect(0, 0, u, u)]).unwrap();
        prop_assert_eq!(mesh_both(&lq), Mesh::from_layout(&l).unwrap());
    }
}

#[test]
fn one_by_k_rectangles_of_every_aspect_ratio() {
    // The seeds' exercise 1: a 1 × k rectangle, anywhere, in Q of side 16.
    for k in 1..=15 {
        for (x0, y0) in [(0, 0), (3, 5), (16 - k, 15), (7, 0)] {
            if x0 + k > 16 || y0 + 1 > 16 {
                continue;
            }
            for vertical in [false, true] {
                let r = if vertical {
                    Polygon::rect(y0, x0, y0 + 1, x0 + k)
                } else {
                    Polygon::rect(x0, y0, x0 + k, y0 + 1)
                };
                let l = bare(4, r);
                let m = mesh_both(&l);
                assert_eq!(area2(&m), 2 * k, "1 × {k} at ({x0}, {y0})");
                // Unit-wide: every leaf inside is a unit square, two triangles each.
                assert_eq!(m.triangle_count() as i64, 2 * k);
                assert_eq!(
                    m.boundary_tags.iter().filter(|&&t| t == BORDER_TAG).count() as i64,
                    2 * k + 2
                );
            }
        }
    }
    // Wider rectangles not aligned to coarse grid lines.
    for (x0, y0, x1, y1) in [
        (1, 1, 15, 14),
        (3, 2, 13, 7),
        (5, 9, 6, 16),
        (0, 0, 16, 9),
        (2, 0, 16, 16),
    ] {
        let l = bare(4, Polygon::rect(x0, y0, x1, y1));
        let m = mesh_both(&l);
        assert_eq!(area2(&m), 2 * (x1 - x0) * (y1 - y0));
    }
}

#[test]
fn aligned_domain_edges_refine_nothing() {
    // A domain whose edges lie on the grid lines of side-8 squares: the tree stays coarse.
    let l = bare(5, Polygon::rect(8, 8, 24, 32));
    let t = LinearTree::from_layout(&l);
    assert!(
        t.leaves().iter().all(|k| k.level() <= 2),
        "{:?}",
        t.leaves()
    );
    let m = mesh_both(&l);
    assert_eq!(area2(&m), 2 * 16 * 24);
}

#[test]
fn l_shape_chamfer_hole_and_parts() {
    let l_shape = Polygon::new(
        vec![[2, 2], [30, 2], [30, 12], [13, 12], [13, 29], [2, 29]],
        vec![],
    );
    let chamfered = Polygon::new(vec![[1, 1], [25, 1], [31, 7], [31, 31], [1, 31]], vec![]);
    let holed = Polygon::new(
        vec![[0, 0], [32, 0], [32, 32], [0, 32]],
        vec![vec![[10, 10], [10, 20], [21, 20], [21, 10]]],
    );
    let two = vec![Polygon::rect(1, 3, 12, 29), Polygon::rect(15, 0, 31, 17)];
    for dom in [vec![l_shape], vec![chamfered], vec![holed.clone()], two] {
        let l = Layout::empty(5).unwrap().with_domain(dom).unwrap();
        mesh_both(&l);
    }
    // Copper around the cut-out, touching it and running along it; copper along the outer edge.
    let ring = Polygon::new(
        vec![[8, 8], [23, 8], [23, 22], [8, 22]],
        vec![vec![[10, 10], [10, 20], [21, 20], [21, 10]]],
    );
    let edge_strip = Polygon::rect(0, 0, 32, 2);
    let corner = Polygon::new(vec![[28, 32], [32, 28], [32, 32]], vec![]);
    let l = Layout::new(
        5,
        vec![
            pad("ring", 1, vec![ring]),
            pad("strip", 2, vec![edge_strip]),
            pad("corner", 3, vec![corner]),
        ],
    )
    .unwrap()
    .with_domain(vec![holed])
    .unwrap();
    mortonmesh::validate_layout(&l).unwrap();
    let m = mesh_both(&l);
    // The strip's bottom edge is on the domain boundary: tagged twice.
    let tags = |a: [u32; 2], b: [u32; 2]| -> Vec<u32> {
        let ia = m.vertices.iter().position(|&v| v == a).unwrap() as u32;
        let ib = m.vertices.iter().position(|&v| v == b).unwrap() as u32;
        let mut t: Vec<u32> = m
            .boundary_edges
            .chunks_exact(2)
            .zip(&m.boundary_tags)
            .filter(|(e, _)| (e[0] == ia && e[1] == ib) || (e[0] == ib && e[1] == ia))
            .map(|(_, &t)| t)
            .collect();
        t.sort();
        t
    };
    assert_eq!(tags([4, 0], [5, 0]), [BORDER_TAG, 2]);
    // The ring's hole edge on the cut-out's boundary, too.
    assert_eq!(tags([10, 12], [10, 13]), [BORDER_TAG, 1]);
    // No triangle in the cut-out.
    assert_eq!(area2(&m), 2 * (32 * 32 - 11 * 10));
}

#[test]
fn chamfered_board_with_diagonal_copper_along_the_chamfer() {
    let dom = Polygon::new(vec![[0, 0], [20, 0], [27, 7], [27, 30], [0, 30]], vec![]);
    // Copper whose diagonal edge runs along the chamfer, and a diagonal trace touching it.
    let along = Polygon::new(vec![[10, 0], [20, 0], [24, 4], [14, 4]], vec![]);
    let touch = Polygon::new(vec![[20, 5], [22, 5], [22, 7], [20, 7]], vec![]);
    let l = Layout::new(
        5,
        vec![pad("along", 1, vec![along]), pad("touch", 2, vec![touch])],
    )
    .unwrap()
    .with_domain(vec![dom])
    .unwrap();
    mortonmesh::validate_layout(&l).unwrap();
    let m = mesh_both(&l);
    assert_eq!(area2(&m), 2 * (30 * 27) - 49);
}

#[test]
fn deterministic_across_threads_with_a_domain() {
    let l = mortonmesh::board(10, 300, 3);
    let dom = common::domain_in(10, 1, [0, 0, 0, 0, 40, 5], [17, 9, 1000, 900]);
    let l = with_domain(&l, dom);
    let m1 = with_threads(1, || Mesh::from_layout(&l).unwrap());
    let m2 = with_threads(3, || Mesh::from_layout(&l).unwrap());
    assert_eq!(m1, m2);
    // Thousands of leaves: the marks of used vertices cross the pass's chunks.
    let n = LinearTree::from_layout(&l).len();
    assert!(n > 3 * 4096, "{n} leaves");
    assert_eq!(mesh_both(&l), m1);
    m1.validate(&l).unwrap();
    assert!(m1.triangle_count() > 0);
}

#[test]
fn geojson_domain_round_trip() {
    let text = r#"{"type":"FeatureCollection","size":16,"features":[
      {"type":"Feature","properties":{"name":"pad","material":1},
       "geometry":{"type":"Polygon","coordinates":[[[3,3],[7,3],[7,5],[3,5],[3,3]]]}}],
      "domain":{"type":"Polygon","coordinates":[[[1,1],[14,1],[14,12],[1,12],[1,1]]]}}"#;
    let l = parse_layout(text).unwrap();
    assert_eq!(l.domain().unwrap()[0], Polygon::rect(1, 1, 14, 12));
    let mut out = Vec::new();
    mortonmesh::write_geojson(&l, &mut out).unwrap();
    assert_eq!(parse_layout(std::str::from_utf8(&out).unwrap()).unwrap(), l);
    mesh_both(&l);
}

#[test]
fn validate_checks_the_domain() {
    let dom = vec![Polygon::new(
        vec![[1, 1], [13, 1], [15, 3], [15, 14], [1, 14]],
        vec![],
    )];
    let f = pad("p", 1, vec![Polygon::rect(4, 4, 9, 6)]);
    let plain = Layout::new(4, vec![f]).unwrap();
    let l = plain.clone().with_domain(dom).unwrap();
    let m = mesh_both(&l);
    // The mesh of the whole square is not a mesh of the domain, nor the other way round.
    let whole = Mesh::from_layout(&plain).unwrap();
    assert!(whole.validate(&l).is_err());
    assert!(m.validate(&plain).is_err());
    // A missing triangle, a reversed outer edge, a lost border tag: all caught.
    let mut a = m.clone();
    a.triangles.truncate(a.triangles.len() - 3);
    a.regions.pop();
    assert!(a.validate(&l).is_err());
    let mut b = m.clone();
    let k = b
        .boundary_tags
        .iter()
        .position(|&t| t == BORDER_TAG)
        .unwrap();
    b.boundary_edges.swap(2 * k, 2 * k + 1);
    assert!(b.validate(&l).is_err());
    let mut c = m.clone();
    c.boundary_tags[k] = 1;
    assert!(c.validate(&l).is_err());
}

#[test]
fn random_domain_layouts_keep_copper() {
    // The generator is not degenerate: most layouts keep copper inside their domain.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strat = arb_domain_layout(6, 10);
    let mut with = 0;
    for _ in 0..200 {
        let l = strat.new_tree(&mut runner).unwrap().current();
        with += (!l.features().is_empty()) as usize;
    }
    assert!(with > 120, "{with} of 200 layouts have copper");
}

#[test]
fn writers_name_the_substrate_and_draw_only_the_domain() {
    let dom = vec![Polygon::rect(3, 2, 27, 20)];
    let l = Layout::new(5, vec![pad("VCC", 1, vec![Polygon::rect(5, 5, 9, 8)])])
        .unwrap()
        .with_domain(dom)
        .unwrap();
    let m = mesh_both(&l);
    let names = mortonmesh::physical_names(&m, &l);
    assert!(
        names.contains(&(2, 1, "substrate".to_string())),
        "{names:?}"
    );
    assert!(names.contains(&(1, 1, "border".to_string())), "{names:?}");
    let mut svg = Vec::new();
    mortonmesh::write_mesh(&m, &l, mortonmesh::Format::Svg, &mut svg).unwrap();
    let svg = String::from_utf8(svg).unwrap();
    // The domain's box (24 × 18, margin 1), y flipped: top = 32 - 20 = 12.
    assert!(svg.contains("viewBox=\"2 11 26 20\""), "{}", &svg[..300]);
    assert!(svg.contains("<title>domain boundary</title>"));
    assert!(!svg.contains("<rect x=\"0\" y=\"0\""));
    let mut msh = Vec::new();
    mortonmesh::write_mesh(&m, &l, mortonmesh::Format::Msh, &mut msh).unwrap();
    assert!(String::from_utf8(msh)
        .unwrap()
        .contains("2 1 \"substrate\""));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    /// Layouts whose copper crosses or leaves the domain are refused by the validator; the
    /// engines, given them anyway, neither panic nor loop (whatever they make of them).
    #[test]
    fn invalid_domain_layouts_never_panic(
        l in arb_layout(6, 10),
        kind in 0u8..8,
        p in prop::array::uniform6(any::<u16>()),
    ) {
        prop_assume!(l.size_log2() >= 1);
        let dom = domain_polygons(l.size_log2(), kind, p);
        let l = l.with_domain(dom).unwrap();
        let _ = mortonmesh::validate_layout(&l);
        let t = LinearTree::from_layout(&l).balance(Balance::Edge);
        if let Ok(m) = Mesh::from_tree(&l, &t) {
            let _ = m.validate(&l);
        }
        let mut pt = PointerTree::from_layout(&l);
        pt.balance(Balance::Edge);
        let _ = pt.mesh(&l);
    }
}

#[test]
fn unit_square_domain() {
    let l = bare(0, Polygon::rect(0, 0, 1, 1));
    let m = mesh_both(&l);
    assert_eq!(m.triangle_count(), 2);
    let tri = bare(1, Polygon::new(vec![[0, 0], [2, 0], [0, 2]], vec![]));
    let m = mesh_both(&tri);
    assert_eq!(area2(&m), 4);
}

#[test]
fn a_tree_coarser_than_the_domain_is_refused() {
    // The domain's boundary crosses the open interior of all four quadrants: a tree of just
    // those is balanced but does not refine the layout's.
    let l = bare(2, Polygon::rect(1, 1, 3, 3));
    let quadrants = mortonmesh::Key::ROOT.children().unwrap().to_vec();
    let t = LinearTree::from_leaves(2, quadrants).unwrap();
    assert!(t.is_balanced(Balance::Edge));
    assert!(matches!(
        Mesh::from_tree(&l, &t),
        Err(mortonmesh::Error::InvalidTree(_))
    ));
    let fine = LinearTree::from_layout(&l).balance(Balance::Edge);
    Mesh::from_tree(&l, &fine).unwrap().validate(&l).unwrap();
}

#[test]
fn records_made_ahead_and_a_mesher_batch_give_each_board_its_own_mesh() {
    // The records of a layout and its domain, made beside the build, mesh as those made in the
    // mesh pass; a Mesher (which makes them beside the build) alternating boards with and
    // without a domain, or with two domains, leaves nothing of one board's records or
    // per-leaf domain buffers to the next.
    let plain = mortonmesh::board(10, 300, 3);
    let dom = common::domain_in(10, 1, [0, 0, 0, 0, 40, 5], [17, 9, 1000, 900]);
    let framed = with_domain(&plain, dom);
    let dom = common::domain_in(10, 1, [0, 0, 0, 0, 40, 5], [10, 4, 1010, 950]);
    let wider = with_domain(&plain, dom);
    let mut mesher = mortonmesh::Mesher::default();
    for l in [&framed, &plain, &framed, &wider, &framed, &plain] {
        let want = Mesh::from_layout(l).unwrap();
        let (records, tree) = rayon::join(
            || mortonmesh::MeshRecords::new(l),
            || LinearTree::from_layout(l).balance(Balance::Edge),
        );
        let (ahead, times) = Mesh::from_records_timed(records, tree).unwrap();
        assert_eq!(ahead, want);
        assert!(times.records > 0.0);
        assert_eq!(mesher.mesh(l).unwrap(), want);
    }
}
