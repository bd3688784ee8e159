//! The embedding API: `LayoutBuilder` validates exactly as the GeoJSON reader, `Mesher` gives
//! the same meshes as the plain pipeline on any pool, `Mesh::locate` agrees with brute force.

mod common;

use std::sync::Arc;

use common::{arb_domain_layout, arb_layout};
use mortonmesh::{
    parse_layout, read_layout, Balance, InputErrorKind as K, Layout, LayoutBuilder, LinearTree,
    Mesh, Mesher, MesherError, MesherOptions, Point, Rings, Threads,
};
use proptest::prelude::*;

/// A feature as the builder takes it.
type Spec = (String, Option<u32>, Rings);

fn ring_json(r: &[Point], close: bool) -> String {
    let mut pts: Vec<String> = r.iter().map(|p| format!("[{},{}]", p[0], p[1])).collect();
    if close && !r.is_empty() && (r.len() < 2 || r.first() != r.last()) {
        pts.push(format!("[{},{}]", r[0][0], r[0][1]));
    }
    format!("[{}]", pts.join(","))
}

fn multi_json(polygons: &Rings) -> String {
    let ps: Vec<String> = polygons
        .iter()
        .map(|p| {
            let rs: Vec<String> = p.iter().map(|r| ring_json(r, true)).collect();
            format!("[{}]", rs.join(","))
        })
        .collect();
    format!(
        "{{\"type\":\"MultiPolygon\",\"coordinates\":[{}]}}",
        ps.join(",")
    )
}

/// The GeoJSON document the builder's input stands for (rings closed, MultiPolygons).
fn geojson(size: u64, features: &[Spec], domain: Option<&Rings>) -> String {
    let fs: Vec<String> = features
        .iter()
        .map(|(name, material, polygons)| {
            let m = material.map_or(String::new(), |m| format!(",\"material\":{m}"));
            format!(
                "{{\"type\":\"Feature\",\"properties\":{{\"name\":{name:?}{m}}},\"geometry\":{}}}",
                multi_json(polygons)
            )
        })
        .collect();
    let d = domain.map_or(String::new(), |d| format!(",\"domain\":{}", multi_json(d)));
    format!(
        "{{\"type\":\"FeatureCollection\",\"size\":{size}{d},\"features\":[{}]}}",
        fs.join(",")
    )
}

fn builder(size: u64, features: &[Spec], domain: Option<&Rings>) -> LayoutBuilder {
    let mut b = LayoutBuilder::new(size);
    for (name, material, polygons) in features {
        b.push_feature(name.clone(), *material, polygons.clone());
    }
    match domain {
        Some(d) => b.domain(d.clone()),
        None => b,
    }
}

fn rect(x0: i64, y0: i64, x1: i64, y1: i64) -> Vec<Point> {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

fn f(name: &str, polygons: Rings) -> Spec {
    (name.to_string(), Some(1), polygons)
}

/// The same input through both doors: the same layout, or the same error kind and message.
fn same(size: u64, features: &[Spec], domain: Option<&Rings>) -> Result<Layout, K> {
    let text = geojson(size, features, domain);
    let via_json = parse_layout(&text);
    let via_builder = builder(size, features, domain).build();
    match (&via_json, &via_builder) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "{text}"),
        (Err(a), Err(b)) => {
            assert_eq!(a.kind(), b.kind(), "{text}");
            assert_eq!(a.message(), b.message(), "{text}");
            assert_eq!(a.site(), b.site(), "{text}");
        }
        _ => panic!("GeoJSON gives {via_json:?}, the builder {via_builder:?}, for {text}"),
    }
    via_builder.map_err(|e| e.kind())
}

#[test]
fn builder_errors_equal_the_geojson_readers() {
    let pad = f("pad", vec![vec![rect(1, 1, 5, 3)]]);
    let cases: Vec<(u64, Vec<Spec>, Option<Rings>, K)> = vec![
        (12, vec![pad.clone()], None, K::SizeNotPowerOfTwo),
        (0, vec![], None, K::SizeNotPowerOfTwo),
        (1 << 30, vec![], None, K::SizeTooDeep),
        (
            8,
            vec![f("neg", vec![vec![vec![[0, 0], [-2, 0], [0, 2]]]])],
            None,
            K::CoordinateNegative,
        ),
        (
            8,
            vec![f("big", vec![vec![rect(1, 1, 9, 3)]])],
            None,
            K::CoordinateTooLarge,
        ),
        (
            8,
            vec![f("short", vec![vec![vec![[1, 1], [3, 1]]]])],
            None,
            K::RingTooShort,
        ),
        (
            8,
            vec![f("dot", vec![vec![vec![[1, 1]]]])],
            None,
            K::RingTooShort,
        ),
        (
            8,
            vec![f("empty", vec![vec![vec![]]])],
            None,
            K::RingTooShort,
        ),
        (
            8,
            vec![f("zero", vec![vec![vec![[1, 1], [1, 1], [3, 1], [3, 3]]]])],
            None,
            K::ZeroLengthEdge,
        ),
        (
            8,
            vec![f("skew", vec![vec![vec![[0, 0], [3, 1], [0, 4]]]])],
            None,
            K::NotOctilinear,
        ),
        (
            8,
            vec![f("bow", vec![vec![vec![[0, 0], [4, 4], [4, 0], [0, 4]]]])],
            None,
            K::SelfIntersection,
        ),
        (
            16,
            vec![f("hole", vec![vec![rect(1, 1, 5, 5), rect(4, 4, 8, 8)]])],
            None,
            K::HoleNotInside,
        ),
        (
            16,
            vec![f(
                "holes",
                vec![vec![rect(1, 1, 9, 9), rect(2, 2, 5, 5), rect(4, 4, 7, 7)]],
            )],
            None,
            K::HolesOverlap,
        ),
        (
            16,
            vec![pad.clone(), f("over", vec![vec![rect(4, 2, 8, 6)]])],
            None,
            K::ComponentsIntersect,
        ),
        (
            16,
            vec![
                f("big", vec![vec![rect(0, 0, 10, 10)]]),
                f("in", vec![vec![rect(2, 2, 4, 4)]]),
            ],
            None,
            K::ComponentInside,
        ),
        (
            8,
            vec![("m0".into(), Some(0), vec![vec![rect(1, 1, 3, 3)]])],
            None,
            K::BadMaterial,
        ),
        (8, vec![f("nopoly", vec![])], None, K::CoordinatesMalformed),
        (
            8,
            vec![f("norings", vec![vec![]])],
            None,
            K::CoordinatesMalformed,
        ),
        // The same rules in the domain.
        (
            8,
            vec![pad.clone()],
            Some(vec![vec![vec![[0, 0], [3, 1], [0, 4]]]]),
            K::NotOctilinear,
        ),
        (
            8,
            vec![pad.clone()],
            Some(vec![vec![rect(0, 0, 9, 8)]]),
            K::CoordinateTooLarge,
        ),
        (8, vec![pad.clone()], Some(vec![]), K::CoordinatesMalformed),
        (
            8,
            vec![pad.clone()],
            Some(vec![vec![vec![[0, 0], [4, 4], [4, 0], [0, 4]]]]),
            K::SelfIntersection,
        ),
        (
            16,
            vec![pad.clone()],
            Some(vec![vec![rect(4, 0, 16, 16)]]),
            K::CrossesDomain,
        ),
        (
            16,
            vec![pad.clone()],
            Some(vec![vec![rect(8, 8, 16, 16)]]),
            K::OutsideDomain,
        ),
    ];
    for (size, features, domain, kind) in cases {
        assert_eq!(
            same(size, &features, domain.as_ref()),
            Err(kind),
            "{features:?}"
        );
    }
}

#[test]
fn open_and_closed_rings_and_default_materials() {
    let open = vec![
        f("a", vec![vec![rect(1, 1, 3, 3)]]),
        ("b".into(), None, vec![vec![rect(5, 5, 7, 7)]]),
    ];
    let mut closed = open.clone();
    closed[0].2[0][0].push([1, 1]);
    let a = same(8, &open, None).unwrap();
    let b = same(8, &closed, None).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.features()[1].material, 2);
    let d = vec![vec![rect(0, 0, 8, 8)]];
    assert!(same(8, &open, Some(&d)).is_ok());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn builder_accepts_every_valid_layout(l in arb_layout(6, 10)) {
        let specs: Vec<Spec> = l.features().iter().map(|f| {
            (f.name.clone(), Some(f.material), f.polygons.iter().map(|p| p.rings.clone()).collect())
        }).collect();
        let built = builder(l.size(), &specs, None).build().unwrap();
        prop_assert_eq!(&built, &l);
    }

    #[test]
    fn builder_accepts_every_valid_domain_layout(l in arb_domain_layout(6, 10)) {
        let specs: Vec<Spec> = l.features().iter().map(|f| {
            (f.name.clone(), Some(f.material), f.polygons.iter().map(|p| p.rings.clone()).collect())
        }).collect();
        let domain: Option<Rings> = l.domain().map(|d| d.iter().map(|p| p.rings.clone()).collect());
        let built = builder(l.size(), &specs, domain.as_ref()).build().unwrap();
        prop_assert_eq!(&built, &l);
    }

    #[test]
    fn locate_agrees_with_brute_force_with_a_domain(l in arb_domain_layout(5, 8), seed in any::<u64>()) {
        let mesh = Mesh::from_layout(&l).unwrap();
        check_locate(&mesh, l.size() as i64, seed)?;
    }

    #[test]
    fn locate_agrees_with_brute_force(l in arb_layout(5, 8), seed in any::<u64>(), drop in 0u32..4) {
        let mut mesh = Mesh::from_layout(&l).unwrap();
        if drop > 0 {
            // Leaves without triangles, as outside a mesh domain.
            mesh = drop_leaves(&mesh, seed, drop);
        }
        check_locate(&mesh, l.size() as i64, seed)?;
    }
}

/// `locate` and `locate_many` against brute force on vertices, edge midpoints and random
/// quarter-unit points in and around Q.
fn check_locate(mesh: &Mesh, u: i64, seed: u64) -> Result<(), TestCaseError> {
    let mut rng = seed | 1;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut pts: Vec<[i64; 2]> = Vec::new(); // in quarter units
    for v in mesh.vertices.iter().take(50) {
        pts.push([4 * v[0] as i64, 4 * v[1] as i64]);
    }
    for t in mesh.triangles.chunks(3).take(30) {
        let (a, b) = (mesh.vertices[t[0] as usize], mesh.vertices[t[1] as usize]);
        pts.push([2 * (a[0] + b[0]) as i64, 2 * (a[1] + b[1]) as i64]);
    }
    for _ in 0..150 {
        let r = (4 * u + 9) as u64;
        pts.push([(next() % r) as i64 - 4, (next() % r) as i64 - 4]);
    }
    let queries: Vec<[f64; 2]> = pts
        .iter()
        .map(|p| [p[0] as f64 / 4.0, p[1] as f64 / 4.0])
        .collect();
    let many = mesh.locate_many(&queries);
    let locator = mesh.locator();
    for (p, got) in pts.iter().zip(many) {
        let want = brute(mesh, *p);
        let (x, y) = (p[0] as f64 / 4.0, p[1] as f64 / 4.0);
        prop_assert_eq!(got, want, "point {:?} / 4", p);
        prop_assert_eq!(mesh.locate(x, y), want);
        prop_assert_eq!(locator.locate(x, y), want);
    }
    Ok(())
}

/// The lowest-indexed closed triangle holding the point `p / 4`, exactly.
fn brute(m: &Mesh, p: [i64; 2]) -> Option<u32> {
    (0..m.triangle_count())
        .find(|&t| {
            let v = |k: usize| {
                let q = m.vertices[m.triangles[3 * t + k] as usize];
                [4 * q[0] as i64, 4 * q[1] as i64]
            };
            let (a, b, c) = (v(0), v(1), v(2));
            let cross = |o: [i64; 2], q: [i64; 2]| {
                (q[0] - o[0]) * (p[1] - o[1]) - (q[1] - o[1]) * (p[0] - o[0])
            };
            cross(a, b) >= 0 && cross(b, c) >= 0 && cross(c, a) >= 0
        })
        .map(|t| t as u32)
}

/// The mesh without the triangles of some leaves (one in `1 + drop`, pseudo-randomly).
fn drop_leaves(m: &Mesh, seed: u64, drop: u32) -> Mesh {
    let mut out = Mesh {
        leaf_offsets: vec![0],
        triangles: vec![],
        regions: vec![],
        ..m.clone()
    };
    for j in 0..m.leaf_offsets.len() - 1 {
        let h = (j as u64 ^ seed).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 60;
        if h % (1 + drop as u64) == 0 {
            continue;
        }
        for t in m.leaf_offsets[j]..m.leaf_offsets[j + 1] {
            let t = t as usize;
            out.triangles
                .extend_from_slice(&m.triangles[3 * t..3 * t + 3]);
            out.regions.push(m.regions[t]);
        }
        out.leaf_offsets.push(out.regions.len() as u32);
    }
    out
}

#[test]
fn locate_edges_vertices_and_outside() {
    let l = LayoutBuilder::new(16)
        .feature(
            "pad",
            Some(1),
            vec![vec![vec![[3, 3], [7, 3], [8, 4], [8, 6], [3, 6]]]],
        )
        .build()
        .unwrap();
    let m = Mesh::from_layout(&l).unwrap();
    for (x, y) in [
        (-0.1, 1.0),
        (16.01, 3.0),
        (f64::NAN, 2.0),
        (2.0, f64::INFINITY),
    ] {
        assert_eq!(m.locate(x, y), None);
    }
    for (i, v) in m.vertices.iter().enumerate() {
        let t = m
            .locate(v[0] as f64, v[1] as f64)
            .expect("a vertex is in a triangle");
        assert!(m.triangles[3 * t as usize..3 * t as usize + 3].contains(&(i as u32)));
    }
    assert!(m.locate(16.0, 16.0).is_some());
    let empty = Mesh::default();
    assert_eq!(empty.locate(0.0, 0.0), None);
}

#[test]
fn mesher_matches_the_pipeline_on_any_pool() {
    let l = mortonmesh::board(9, 40, 3);
    let want = Mesh::from_layout(&l).unwrap();
    let pool = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap(),
    );
    for threads in [
        Threads::All,
        Threads::Count(1),
        Threads::Count(0),
        Threads::Pool(pool),
    ] {
        let mut mesher = Mesher::new(MesherOptions {
            balance: Balance::Edge,
            threads,
        })
        .unwrap();
        for _ in 0..2 {
            assert_eq!(mesher.mesh(&l).unwrap(), want);
        }
    }
    let mut corner = Mesher::new(MesherOptions {
        balance: Balance::Corner,
        ..Default::default()
    })
    .unwrap();
    let tree = LinearTree::from_layout(&l).balance(Balance::Corner);
    assert_eq!(
        corner.mesh(&l).unwrap(),
        Mesh::from_tree(&l, &tree).unwrap()
    );
    assert_eq!(corner.tree(&l, true), tree);
    assert_eq!(corner.tree(&l, false), LinearTree::from_layout(&l));
}

#[test]
fn mesher_errors() {
    let mut mesher = Mesher::default();
    let bad = r#"{"type": "FeatureCollection", "size": 12, "features": []}"#;
    let e = mesher.mesh_geojson(bad).unwrap_err();
    assert_eq!(e, MesherError::Input(parse_layout(bad).unwrap_err()));
    assert_eq!(e.to_string(), "\"size\" is 12, not a power of two >= 1");
    let dir = std::env::temp_dir().join(format!("mm-embed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.geojson");
    std::fs::write(&path, bad).unwrap();
    let e = mesher.mesh_file(&path).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!("{}: ", path.display())),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Too long a perimeter: refused before any work.
    let ring = vec![[0, 0], [1 << 25, 0], [1 << 25, 1 << 25], [0, 1 << 25]];
    let huge = LayoutBuilder::new(1 << 26)
        .feature("q", Some(1), vec![vec![ring]])
        .build()
        .unwrap();
    let e = mesher.mesh_checked(&huge).unwrap_err();
    assert!(matches!(
        e,
        MesherError::TooLarge {
            perimeter: 134_217_728,
            file: None
        }
    ));
    assert!(e.to_string().contains("use a coarser grid"));

    // From files, the messages are the command line's, file name first.
    let dir = std::env::temp_dir().join(format!("mm-embed-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("huge.geojson");
    std::fs::write(&big, r#"{"type":"FeatureCollection","size":67108864,"features":[{"type":"Feature",
      "geometry":{"type":"Polygon","coordinates":[[[0,0],[33554432,0],[33554432,33554432],[0,33554432],[0,0]]]}}]}"#).unwrap();
    // Both too large and invalid (two squares overlapping): the validation's error, as when
    // the validation ran before anything else; and an invalid layout of ordinary size, whose
    // validation runs beside the build.
    let big_bad = dir.join("huge_bad.geojson");
    let square = |name: &str, x: u32| {
        format!(
            r#"{{"type":"Feature","properties":{{"name":"{name}"}},"geometry":{{"type":"Polygon",
            "coordinates":[[[{x},0],[{e},0],[{e},33554432],[{x},33554432],[{x},0]]]}}}}"#,
            e = x + 33554432
        )
    };
    std::fs::write(
        &big_bad,
        format!(
            r#"{{"type":"FeatureCollection","size":67108864,"features":[{},{}]}}"#,
            square("a", 0),
            square("b", 1 << 20)
        ),
    )
    .unwrap();
    let crossing = dir.join("crossing.geojson");
    let small = r#"{"type":"FeatureCollection","size":16,"features":[
      {"type":"Feature","properties":{"name":"a"},"geometry":{"type":"Polygon","coordinates":[[[1,1],[6,1],[6,6],[1,6],[1,1]]]}},
      {"type":"Feature","properties":{"name":"b"},"geometry":{"type":"Polygon","coordinates":[[[4,4],[9,4],[9,9],[4,9],[4,4]]]}}]}"#;
    std::fs::write(&crossing, small).unwrap();
    let e = mesher.mesh_geojson(small).unwrap_err();
    assert_eq!(e, MesherError::Input(parse_layout(small).unwrap_err()));
    for bad in [&big_bad, &crossing] {
        let e = mesher.mesh_file(bad).unwrap_err();
        let MesherError::Input(e) = e else {
            panic!("{} is invalid: {e}", bad.display())
        };
        assert_eq!(e, read_layout(bad).unwrap_err());
        assert!(e.to_string().contains("\"b\""), "{e}");
    }
    for path in [
        big.clone(),
        big_bad,
        crossing,
        dir.join("missing.geojson"),
        path.clone(),
    ] {
        let cli = std::process::Command::new(env!("CARGO_BIN_EXE_mortonmesh"))
            .arg("mesh")
            .arg(&path)
            .arg("-o")
            .arg(dir.join("never.msh"))
            .output()
            .unwrap();
        let line = String::from_utf8_lossy(&cli.stderr).trim_end().to_string();
        let e = mesher.mesh_file(&path).unwrap_err();
        assert_eq!(e.to_string(), line);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    /// One mesher, reusing its buffers across boards of every size, with and without a domain,
    /// gives each board the mesh a fresh pipeline gives it.
    #[test]
    fn a_reused_mesher_meshes_each_board_as_new(
        ls in prop::collection::vec(prop_oneof![arb_layout(6, 10), arb_domain_layout(6, 10)], 1..6)
    ) {
        let mut mesher = Mesher::default();
        let mut big = mortonmesh::board(9, 40, 3);
        for l in ls.iter().chain([&big]).chain(ls.iter().rev()) {
            prop_assert_eq!(mesher.mesh(l).unwrap(), Mesh::from_layout(l).unwrap());
        }
        big = mortonmesh::Layout::empty(0).unwrap();
        prop_assert_eq!(mesher.mesh(&big).unwrap(), Mesh::from_layout(&big).unwrap());
    }
}
