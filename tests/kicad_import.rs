//! KiCad import of small hand-written boards (`tests/data/kicad/`): every primitive, KiCad 4
//! (`module`) and 6–10 (`footprint`) syntax, exact polygons where the shape is octilinear on the
//! grid, and measured deviation where it is curved.

use mortonmesh::{
    check_import, import_kicad, import_kicad_unchecked, parse_geojson, validate_layout, Balance,
    Feature, InputErrorKind, KicadImport, KicadOptions, Layout, LinearTree, Polygon,
};

fn data(name: &str) -> String {
    let p = format!("{}/tests/data/kicad/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn import(text: &str, grid_nm: u64, layers: &[&str]) -> KicadImport {
    let opts = KicadOptions {
        layers: layers.iter().map(|s| s.to_string()).collect(),
        grid_nm,
        nets: vec![],
    };
    let imp = import_kicad(text, &opts).unwrap_or_else(|e| panic!("{e}"));
    for (_, l) in &imp.layers {
        validate_layout(l).unwrap();
        assert!(l.domain().is_some());
    }
    imp
}

fn feature<'a>(l: &'a Layout, name: &str) -> &'a Feature {
    let names: Vec<&str> = l.features().iter().map(|f| f.name.as_str()).collect();
    l.features()
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("no feature {name:?} among {names:?}"))
}

fn ring_area2(r: &[[i64; 2]]) -> i64 {
    (0..r.len())
        .map(|k| {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

fn area(polygons: &[Polygon]) -> f64 {
    // Outer rings count positive, holes negative.
    polygons
        .iter()
        .flat_map(|p| p.rings.iter().enumerate())
        .map(|(k, r)| {
            let a = ring_area2(r).abs() as f64 / 2.0;
            if k == 0 {
                a
            } else {
                -a
            }
        })
        .sum()
}

fn bbox(polygons: &[Polygon]) -> [i64; 4] {
    let mut b = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
    for p in polygons.iter().flat_map(|p| p.rings[0].iter()) {
        b = [
            b[0].min(p[0]),
            b[1].min(p[1]),
            b[2].max(p[0]),
            b[3].max(p[1]),
        ];
    }
    b
}

#[test]
fn kicad6_rotated_rect_chamfer_and_octagon_are_exact() {
    let imp = import(&data("v6_primitives.kicad_pcb"), 100_000, &["F.Cu", "B.Cu"]);
    let f = &imp.layers[0].1;
    assert_eq!(f.size(), 64);
    assert_eq!(f.domain().unwrap(), &[Polygon::rect(0, 0, 64, 64)][..]);
    // Footprint at 90°, pad at (1, 0) with its absolute angle 90°: 0.6 wide, 2 tall.
    assert_eq!(
        feature(f, "GND").polygons,
        vec![Polygon::new(
            vec![[27, 34], [33, 34], [33, 54], [27, 54]],
            vec![]
        )]
    );
    // Chamfered top-left and bottom-right (KiCad's top is our high y).
    assert_eq!(
        feature(f, "SIG").polygons,
        vec![Polygon::new(
            vec![[5, 39], [20, 39], [25, 44], [25, 59], [10, 59], [5, 54]],
            vec![]
        )]
    );
    assert_eq!(
        feature(f, "(no net)").polygons,
        vec![Polygon::new(
            vec![
                [30, 10],
                [40, 10],
                [45, 15],
                [45, 25],
                [40, 30],
                [30, 30],
                [25, 25],
                [25, 15]
            ],
            vec![]
        )]
    );
    // A through-hole pad on no net is named REF-PAD and lies on every copper layer.
    let th = feature(f, "U1-2");
    assert_eq!(bbox(&th.polygons), [46, 10, 54, 18]);
    let b = &imp.layers[1].1;
    assert_eq!(b.features().len(), 1);
    assert_eq!(feature(b, "U1-2").polygons, th.polygons);
    let r = &imp.report.layers[0];
    assert_eq!(r.approximated, 1, "{r}");
    assert_eq!(r.shapes_by_kind.get("pad/chamfered rect"), Some(&1));
    assert!(
        r.merged.is_empty() && r.clipped == 0 && r.dropped == 0,
        "{r}"
    );
}

#[test]
fn kicad4_module_syntax_gives_the_same_pad_and_strokes_old_zone_fills() {
    let imp = import(&data("v4_module.kicad_pcb"), 100_000, &["F.Cu", "B.Cu"]);
    assert_eq!(imp.report.version, 4);
    let f = &imp.layers[0].1;
    assert_eq!(
        feature(f, "GND").polygons,
        vec![Polygon::new(
            vec![[27, 34], [33, 34], [33, 54], [27, 54]],
            vec![]
        )]
    );
    assert_eq!(
        feature(f, "R1-2").polygons,
        vec![Polygon::rect(27, 12, 33, 32)]
    );
    // The track and the via of SIG are one polygon.
    assert_eq!(feature(f, "SIG").polygons.len(), 1);
    // The legacy arc (centre, start, +90°) turns clockwise on screen: downwards, i.e. to
    // lower y in the layout's y-up axes.
    let arc = bbox(&feature(f, "(no net)").polygons);
    assert!(arc[1] >= 37 && arc[1] <= 39 && arc[3] <= 51, "{arc:?}");
    // KiCad 4 fills are stroked with min_thickness: the 18 × 18 fill grows by one unit.
    // (The via of SIG is on B.Cu too.)
    let sig = &feature(&imp.layers[1].1, "SIG").polygons;
    assert_eq!(sig.len(), 2);
    let zone: Vec<Polygon> = sig
        .iter()
        .filter(|p| p.rings[0][0][0] >= 30)
        .cloned()
        .collect();
    assert_eq!(bbox(&zone), [30, 4, 50, 24]);
    let zone = &zone;
    let a = area(zone);
    assert!((396.0..=400.0).contains(&a), "{a}");
}

#[test]
fn kicad8_curves_outline_with_arcs_and_a_hole_zones_and_vias() {
    let layers = ["F.Cu", "In1.Cu", "In2.Cu", "B.Cu"];
    let imp = import(&data("v8_curves.kicad_pcb"), 25_000, &layers);
    println!("{}", imp.report);
    let f = &imp.layers[0].1;
    assert_eq!(f.size(), 512);
    // The outline: a 10 mm square with 1 mm round corners and a 1 mm round cut-out.
    let dom = f.domain().unwrap();
    assert_eq!(dom.len(), 1);
    assert_eq!(dom[0].rings.len(), 2);
    assert_eq!(bbox(dom), [0, 0, 400, 400]);
    let true_area =
        400.0 * 400.0 - (4.0 - std::f64::consts::PI) * 1600.0 - std::f64::consts::PI * 400.0;
    let perimeter = 4.0 * 320.0 + 2.0 * std::f64::consts::PI * 60.0;
    let a = area(dom);
    assert!(
        (a - true_area).abs() <= 0.6 * perimeter,
        "{a} vs {true_area}"
    );
    // Pads rotated by 30°: their areas within the SPEC's deviation of the true ones.
    let mm2 = 1600.0;
    for (name, true_mm2, perim_mm) in [
        (
            "GND",
            0.36 + std::f64::consts::PI * 0.09 + std::f64::consts::PI * 0.2025,
            2.0 * 0.6 + std::f64::consts::PI * 0.6 + std::f64::consts::PI * 0.9,
        ),
        (
            "VCC",
            0.96 - (4.0 - std::f64::consts::PI) * 0.04,
            2.0 * (0.8 + 0.4) + std::f64::consts::PI * 0.4,
        ),
    ] {
        let a = area(&feature(f, name).polygons) / mm2;
        let tol = 0.6 * perim_mm * 40.0 / mm2;
        assert!(
            (a - true_mm2).abs() <= tol,
            "{name}: {a} mm² vs {true_mm2} mm²"
        );
    }
    assert!(
        feature(f, "D+").polygons.len() == 2,
        "the trapezoid pad, and track + arc + via"
    );
    assert!(feature(f, "J1-4").polygons.len() == 1);
    assert_eq!(feature(f, "(no net)").polygons.len(), 2);
    // The arc and the ring circle: the ring has a hole.
    assert!(feature(f, "(no net)")
        .polygons
        .iter()
        .any(|p| p.rings.len() == 2));
    // The blind via spans F.Cu and In1.Cu only.
    assert!(imp.layers[1].1.features().iter().any(|x| x.name == "D+"));
    assert!(!imp.layers[2].1.features().iter().any(|x| x.name == "D+"));
    // The fractured fill becomes a polygon with a hole (the TH pad of GND joins it).
    let gnd = &feature(&imp.layers[2].1, "GND").polygons;
    assert_eq!(gnd.len(), 1);
    assert_eq!(gnd[0].rings.len(), 2);
    assert_eq!(
        bbox(
            &gnd[0].rings[1..]
                .iter()
                .map(|r| Polygon::new(r.clone(), vec![]))
                .collect::<Vec<_>>()
        ),
        [80, 240, 160, 320]
    );
    // The unfilled zone is reported.
    assert_eq!(imp.report.layers[3].unfilled_zones, vec!["VCC".to_string()]);
    assert!(imp.report.to_string().contains("zones without a fill"));
}

#[test]
fn legacy_and_three_point_arcs_are_the_same_copper() {
    let board = |arc: &str| {
        format!(
            r#"(kicad_pcb (version 20211014)
  (layers (0 "F.Cu" signal) (31 "B.Cu" signal) (44 "Edge.Cuts" user))
  (gr_rect (start 100 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1))
  {arc})"#
        )
    };
    let old = board(
        r#"(gr_arc (start 104.5 101.5) (end 105.5 101.5) (angle 90) (layer "F.Cu") (width 0.2))"#,
    );
    let new = board(
        r#"(gr_arc (start 105.5 101.5) (mid 105.207107 102.207107) (end 104.5 102.5) (layer "F.Cu") (width 0.2))"#,
    );
    let a = import(&old, 100_000, &[]);
    let b = import(&new, 100_000, &[]);
    assert_eq!(a.layers[0].1, b.layers[0].1);
}

/// Measure of the symmetric difference of two sets of disjoint intervals.
fn xor_len(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let len = |v: &[(f64, f64)]| v.iter().map(|(x, y)| y - x).sum::<f64>();
    let (mut i, mut j, mut both) = (0, 0, 0.0);
    while i < a.len() && j < b.len() {
        let lo = a[i].0.max(b[j].0);
        let hi = a[i].1.min(b[j].1);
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

/// The intervals of row `y` inside the polygons (even-odd).
fn row(polygons: &[Polygon], y: f64) -> Vec<(f64, f64)> {
    let mut xs = Vec::new();
    for r in polygons.iter().flat_map(|p| p.rings.iter()) {
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            let (lo, hi) = if a[1] <= b[1] { (a, b) } else { (b, a) };
            if (lo[1] as f64) <= y && y < hi[1] as f64 {
                xs.push(
                    lo[0] as f64
                        + (y - lo[1] as f64) * (hi[0] - lo[0]) as f64 / (hi[1] - lo[1]) as f64,
                );
            }
        }
    }
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

fn p99(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 * 0.99) as usize).min(v.len() - 1)]
}

fn leaves(l: &Layout) -> usize {
    LinearTree::from_layout(l).balance(Balance::Edge).len()
}

#[test]
fn a_circle_of_radius_20_is_a_staircase_that_hugs_it() {
    // A 1 mm round pad on a 25 µm grid: radius 20 units, centred at (64, 64).
    let text = r#"(kicad_pcb (version 20211014)
  (layers (0 "F.Cu" signal) (44 "Edge.Cuts" user))
  (net 1 "N")
  (gr_rect (start 100 100) (end 103.2 103.2) (layer "Edge.Cuts") (width 0.1))
  (footprint "P" (layer "F.Cu") (at 101.6 101.6)
    (pad "1" smd circle (at 0 0) (size 1 1) (layers "F.Cu") (net 1 "N"))))"#;
    let imp = import(text, 25_000, &[]);
    let l = &imp.layers[0].1;
    let o = &feature(l, "N").polygons;
    assert_eq!(o.len(), 1);
    let (c, r) = (64.0_f64, 20.0_f64);
    // Symmetric difference by rows 1/16 unit apart.
    let dy = 1.0 / 16.0;
    let mut xor = 0.0;
    let mut y = c - r - 2.0 + dy / 2.0;
    while y < c + r + 2.0 {
        let t: Vec<(f64, f64)> = if (y - c).abs() < r {
            let h = (r * r - (y - c) * (y - c)).sqrt();
            vec![(c - h, c + h)]
        } else {
            vec![]
        };
        xor += xor_len(&row(o, y), &t) * dy;
        y += dy;
    }
    let perimeter = 2.0 * std::f64::consts::PI * r;
    let mean = xor / perimeter;
    // Distances: from the staircase to the circle, and from the circle to the staircase.
    let ring = &o[0].rings[0];
    let mut out_to_true = Vec::new();
    let mut edges = Vec::new();
    for k in 0..ring.len() {
        let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
        let (a, b) = ([a[0] as f64, a[1] as f64], [b[0] as f64, b[1] as f64]);
        edges.push((a, b));
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.05).ceil() as usize;
        for s in 0..n {
            let t = s as f64 / n as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            out_to_true.push(((p[0] - c).hypot(p[1] - c) - r).abs());
        }
    }
    let seg_dist = |p: [f64; 2], (a, b): ([f64; 2], [f64; 2])| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
    };
    let n = (perimeter / 0.05) as usize;
    let true_to_out: Vec<f64> = (0..n)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let p = [c + r * a.cos(), c + r * a.sin()];
            edges
                .iter()
                .map(|&e| seg_dist(p, e))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let area_ratio = area(o) / (std::f64::consts::PI * r * r);
    let (d1, d2) = (p99(out_to_true), p99(true_to_out));
    // The circumscribed octagon (apothem 20) on the same board, for the leaf count.
    let oct = Polygon::new(
        vec![
            [84, 55],
            [84, 73],
            [73, 84],
            [55, 84],
            [44, 73],
            [44, 55],
            [55, 44],
            [73, 44],
        ],
        vec![],
    );
    let octagon = Layout::new(
        l.size_log2(),
        vec![Feature {
            name: "N".into(),
            material: 1,
            polygons: vec![oct.clone()],
        }],
    )
    .unwrap();
    let octagon_mean = {
        let mut x = 0.0;
        let mut y = c - r - 2.0 + dy / 2.0;
        while y < c + r + 2.0 {
            let t: Vec<(f64, f64)> = if (y - c).abs() < r {
                let h = (r * r - (y - c) * (y - c)).sqrt();
                vec![(c - h, c + h)]
            } else {
                vec![]
            };
            x += xor_len(&row(std::slice::from_ref(&oct), y), &t) * dy;
            y += dy;
        }
        x / perimeter
    };
    let stair_layout = Layout::new(l.size_log2(), l.features().to_vec()).unwrap();
    println!(
        "circle r = 20: area ratio {area_ratio:.4}, mean deviation {mean:.3} (octagon {octagon_mean:.3}), \
         99th percentile distance staircase→circle {d1:.3}, circle→staircase {d2:.3}; \
         {} vertices; balanced leaves {} (circumscribed octagon: {})",
        ring.len(),
        leaves(&stair_layout),
        leaves(&octagon)
    );
    assert!(mean <= 0.6, "mean deviation {mean}");
    assert!(d1 <= 1.5 && d2 <= 1.5, "99th percentiles {d1}, {d2}");
    assert!((area_ratio - 1.0).abs() < 0.03, "{area_ratio}");
    // The octagon breaks the SPEC's figures; the staircase is far closer.
    assert!(octagon_mean > 2.0 * mean);
}

#[test]
fn a_trapezoid_with_45_degree_sides_is_exact() {
    // 2 × 1 mm, rect_delta (0, 1): corners (±1.5, 0.5) and (±0.5, −0.5), so each slanted side
    // moves 1 mm across over 1 mm of height: 45°. KiCad's wide side is its bottom (y down),
    // which is also ours (y up).
    let text = r#"(kicad_pcb (version 20221018)
  (layers (0 "F.Cu" signal) (44 "Edge.Cuts" user))
  (net 1 "T")
  (gr_rect (start 100 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1))
  (footprint "P" (layer "F.Cu") (at 103 103)
    (pad "1" smd trapezoid (at 0 0) (size 2 1) (rect_delta 0 1) (layers "F.Cu") (net 1 "T"))))"#;
    let imp = import(text, 100_000, &[]);
    assert_eq!(
        feature(&imp.layers[0].1, "T").polygons,
        vec![Polygon::new(
            vec![[15, 29], [45, 29], [35, 39], [25, 39]],
            vec![]
        )]
    );
    assert_eq!(imp.report.layers[0].approximated, 0);
}

#[test]
fn kicad9_layer_numbers_are_read_by_name() {
    // KiCad 9 numbers its layers anew (B.Cu 2, Edge.Cuts 25) and writes strokes, fills and
    // uuids everywhere: layers are matched by name. A 2 × 1 mm pad at 90° (absolute) on B.Cu
    // is 1 mm wide, 2 mm tall.
    let text = r#"(kicad_pcb (version 20241229) (generator "pcbnew") (generator_version "9.0")
  (layers (0 "F.Cu" signal) (2 "B.Cu" signal) (25 "Edge.Cuts" user))
  (net 0 "") (net 1 "A")
  (gr_rect (start 100 100) (end 106.4 106.4) (stroke (width 0.1) (type default)) (fill no)
    (layer "Edge.Cuts") (uuid "5c0f3a52-6e1b-4d3e-9a0e-000000000001"))
  (footprint "P" (layer "B.Cu") (uuid "5c0f3a52-6e1b-4d3e-9a0e-000000000002") (at 103 103 90)
    (pad "1" smd rect (at 0 0 90) (size 2 1) (layers "B.Cu") (net 1 "A")
      (uuid "5c0f3a52-6e1b-4d3e-9a0e-000000000003")))
  (segment (start 100.5 100.5) (end 101.5 100.5) (width 0.2) (layer "B.Cu") (net 1)
    (uuid "5c0f3a52-6e1b-4d3e-9a0e-000000000004")))"#;
    let imp = import(text, 100_000, &["F.Cu", "B.Cu"]);
    assert!(imp.layers[0].1.features().is_empty());
    let a = feature(&imp.layers[1].1, "A");
    assert_eq!(a.polygons.len(), 2);
    assert!(a.polygons.contains(&Polygon::new(
        vec![[25, 24], [35, 24], [35, 44], [25, 44]],
        vec![]
    )));
}

#[test]
fn a_kicad10_board_from_another_project_meshes_on_its_outline() {
    // A routed two-layer board written by KiCad 10 (version 20260206) for kicad-tools' own
    // tests (MIT, notice beside it): pads, tracks, vias and a zone fill on each layer.
    let imp = import(
        &data("v10_voltage_divider.kicad_pcb"),
        25_000,
        &["F.Cu", "B.Cu"],
    );
    assert_eq!(imp.report.board_units, [1200, 1000]);
    for (name, l) in &imp.layers {
        let names: Vec<&str> = l.features().iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["GND", "VIN", "VOUT"], "{name}");
        assert_eq!(area(l.domain().unwrap()), 1200.0 * 1000.0);
        let tree = LinearTree::from_layout(l).balance(Balance::Edge);
        let mesh = mortonmesh::Mesh::from_tree(l, &tree).unwrap();
        mesh.validate(l).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let zone_fills = |k: usize| {
        imp.report.layers[k]
            .shapes_by_kind
            .get("zone fill")
            .copied()
    };
    assert_eq!((zone_fills(0), zone_fills(1)), (Some(1), Some(1)));
}

/// The import in two steps (as the command line runs it: the check beside the build) makes
/// the same layouts, and its check reports a layout that breaks the rules as the import's bug.
#[test]
fn unchecked_import_then_check_is_the_import() {
    let text = data("v10_voltage_divider.kicad_pcb");
    let opts = KicadOptions {
        layers: vec!["F.Cu".into(), "B.Cu".into()],
        ..KicadOptions::default()
    };
    let checked = import_kicad(&text, &opts).unwrap();
    let unchecked = import_kicad_unchecked(&text, &opts).unwrap();
    assert_eq!(checked.layers.len(), 2);
    for ((a, la), (b, lb)) in checked.layers.iter().zip(&unchecked.layers) {
        assert_eq!(a, b);
        assert_eq!(la.features(), lb.features());
        assert_eq!(la.domain(), lb.domain());
        check_import(lb).unwrap();
    }
    assert_eq!(checked.report.to_string(), unchecked.report.to_string());
    // Two squares that overlap: not something the import makes, so a bug if it did.
    let bad = parse_geojson(
        r#"{"type": "FeatureCollection", "size": 16, "features": [
            {"type": "Feature", "properties": {"name": "a"}, "geometry": {"type": "Polygon",
             "coordinates": [[[1, 1], [5, 1], [5, 5], [1, 5], [1, 1]]]}},
            {"type": "Feature", "properties": {"name": "b"}, "geometry": {"type": "Polygon",
             "coordinates": [[[3, 3], [7, 3], [7, 7], [3, 7], [3, 3]]]}}]}"#,
    )
    .unwrap();
    let e = check_import(&bad).unwrap_err();
    assert_eq!(e.kind(), InputErrorKind::ImportInvariant);
    assert!(e.message().contains("a bug"), "{e}");
    assert!(validate_layout(&bad).is_err());
}
