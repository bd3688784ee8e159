//! The KiCad import's output rules and errors: nets that touch after rounding are merged,
//! self-touching copper is repaired, copper outside the outline is clipped, `--net` filters,
//! several outlines make several domain polygons, and every bad input is a specific error.

use mortonmesh::{import_kicad, parse_grid, validate_layout, InputErrorKind as K, KicadOptions};

/// A 6.4 × 6.4 mm board (64 × 64 units of 100 µm) holding `body`.
fn board(body: &str) -> String {
    format!(
        r#"(kicad_pcb (version 20221018) (generator pcbnew)
  (layers (0 "F.Cu" signal) (31 "B.Cu" signal) (44 "Edge.Cuts" user))
  (net 0 "") (net 1 "NA") (net 2 "NB") (net 3 "GND")
  (gr_rect (start 100 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1))
  {body})"#
    )
}

/// A footprint at the origin with rect pads `(x0, y0, x1, y1, net)` in KiCad mm.
fn pads(list: &[(f64, f64, f64, f64, &str)]) -> String {
    let mut s =
        String::from(r#"(footprint "T" (layer "F.Cu") (at 0 0) (property "Reference" "P1")"#);
    for (k, &(x0, y0, x1, y1, net)) in list.iter().enumerate() {
        let id = match net {
            "NA" => 1,
            "NB" => 2,
            "GND" => 3,
            _ => 0,
        };
        s += &format!(
            "\n (pad \"{}\" smd rect (at {} {}) (size {} {}) (layers \"F.Cu\") (net {id} \"{net}\"))",
            k + 1,
            (x0 + x1) / 2.0,
            (y0 + y1) / 2.0,
            x1 - x0,
            y1 - y0
        );
    }
    s + ")"
}

fn opts(grid_nm: u64, nets: &[&str]) -> KicadOptions {
    KicadOptions {
        layers: vec![],
        grid_nm,
        nets: nets.iter().map(|s| s.to_string()).collect(),
    }
}

#[test]
fn nets_touching_after_rounding_are_merged_and_reported() {
    // 0.2 mm apart in the file, but both round to x = 30: they would touch.
    let text = board(&pads(&[
        (102.0, 102.0, 102.96, 103.0, "NA"),
        (102.98, 102.0, 104.0, 103.0, "NB"),
        (102.0, 105.0, 103.0, 106.0, "GND"),
    ]));
    let imp = import_kicad(&text, &opts(100_000, &[])).unwrap();
    let l = &imp.layers[0].1;
    validate_layout(l).unwrap();
    let names: Vec<&str> = l.features().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, vec!["GND", "NA+NB"]);
    assert_eq!(imp.report.layers[0].merged, vec!["NA+NB".to_string()]);
    assert!(imp.report.to_string().contains("NA+NB"));
    // On a grid fine enough to see the gap, they stay apart.
    let imp = import_kicad(&text, &opts(10_000, &[])).unwrap();
    assert_eq!(imp.layers[0].1.features().len(), 3);
    assert!(imp.report.layers[0].merged.is_empty());
}

#[test]
fn overlapping_copper_of_two_nets_is_one_feature() {
    let text = board(&pads(&[
        (102.0, 102.0, 103.0, 103.0, "NA"),
        (102.5, 102.5, 104.0, 104.0, "NB"),
    ]));
    let imp = import_kicad(&text, &opts(100_000, &[])).unwrap();
    let l = &imp.layers[0].1;
    assert_eq!(l.features().len(), 1);
    assert_eq!(l.features()[0].name, "NA+NB");
    assert_eq!(l.features()[0].polygons.len(), 1);
}

#[test]
fn copper_touching_itself_at_a_corner_is_repaired() {
    // Two squares of one net meeting at one corner point: a pinch the validator rejects.
    for (a, b) in [
        ((102.0, 102.0, 103.0, 103.0), (103.0, 103.0, 104.0, 104.0)),
        ((102.0, 103.0, 103.0, 104.0), (103.0, 102.0, 104.0, 103.0)),
        // Not quite touching in the file; rounding makes them meet.
        (
            (102.0, 102.0, 102.99, 102.99),
            (103.005, 103.005, 104.0, 104.0),
        ),
    ] {
        let text = board(&pads(&[
            (a.0, a.1, a.2, a.3, "GND"),
            (b.0, b.1, b.2, b.3, "GND"),
        ]));
        let imp = import_kicad(&text, &opts(100_000, &[])).unwrap();
        let l = &imp.layers[0].1;
        validate_layout(l).unwrap();
        assert_eq!(l.features().len(), 1);
        assert_eq!(l.features()[0].polygons.len(), 1, "{:?}", l.features()[0]);
        assert!(imp.report.layers[0].pinches_filled >= 1);
    }
    // A ring of copper around a hole that touches the hole at one point.
    let text = board(&pads(&[
        (101.0, 101.0, 105.0, 102.0, "GND"),
        (101.0, 104.0, 105.0, 105.0, "GND"),
        (101.0, 102.0, 102.0, 104.0, "GND"),
        (104.0, 102.0, 105.0, 104.0, "GND"),
        (103.0, 103.0, 104.0, 104.0, "GND"),
        (102.0, 102.0, 103.0, 103.0, "GND"),
    ]));
    let imp = import_kicad(&text, &opts(100_000, &[])).unwrap();
    validate_layout(&imp.layers[0].1).unwrap();
}

#[test]
fn net_filter_keeps_only_the_nets_asked_for() {
    let text = board(&pads(&[
        (101.0, 101.0, 102.0, 102.0, "NA"),
        (103.0, 101.0, 104.0, 102.0, "NB"),
        (101.0, 104.0, 102.0, 105.0, "GND"),
        (103.0, 104.0, 104.0, 105.0, ""),
    ]));
    let imp = import_kicad(&text, &opts(100_000, &["N*"])).unwrap();
    let names: Vec<&str> = imp.layers[0]
        .1
        .features()
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    assert_eq!(names, vec!["NA", "NB"]);
    let r = &imp.report.layers[0];
    assert_eq!((r.left_out_shapes, r.left_out_nets), (2, 2));
    assert!(imp
        .report
        .to_string()
        .contains("left out by --net: 2 shapes of 2 nets"));
    // Pads on no net go by REF-PAD.
    let imp = import_kicad(&text, &opts(100_000, &["*-4", "GND"])).unwrap();
    let names: Vec<&str> = imp.layers[0]
        .1
        .features()
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    assert_eq!(names, vec!["GND", "P1-4"]);
}

#[test]
fn copper_outside_the_outline_is_clipped_and_reported() {
    let text = board(&pads(&[(105.0, 105.0, 107.0, 107.0, "GND")]));
    let imp = import_kicad(&text, &opts(100_000, &[])).unwrap();
    let l = &imp.layers[0].1;
    validate_layout(l).unwrap();
    assert_eq!(
        l.features()[0].polygons,
        vec![mortonmesh::Polygon::rect(50, 0, 64, 14)]
    );
    assert_eq!(imp.report.layers[0].clipped, 1);
}

#[test]
fn several_outlines_and_cut_outs_make_the_domain() {
    let text = r#"(kicad_pcb (version 20221018)
  (layers (0 "F.Cu" signal) (44 "Edge.Cuts" user))
  (net 1 "A")
  (gr_rect (start 100 100) (end 103 106.4) (layer "Edge.Cuts") (width 0.1))
  (gr_rect (start 104 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1))
  (gr_poly (pts (xy 101 101) (xy 102 101) (xy 102 102) (xy 101 102)) (layer "Edge.Cuts") (width 0.1))
  (segment (start 100.5 105) (end 105.5 105) (width 0.4) (layer "F.Cu") (net 1))
  (footprint "Slot" (layer "F.Cu") (at 105.2 103 90)
    (fp_rect (start -0.5 -0.2) (end 0.5 0.2) (layer "Edge.Cuts") (width 0.05)))
  (footprint "D" (layer "F.Cu") (at 101.5 103 90)
    (fp_line (start -0.5 0) (end 0.5 0) (layer "Edge.Cuts") (width 0.05))
    (fp_arc (start 0.5 0) (mid 0 -0.5) (end -0.5 0) (layer "Edge.Cuts") (width 0.05))))"#;
    let imp = import_kicad(text, &opts(100_000, &[])).unwrap();
    let l = &imp.layers[0].1;
    validate_layout(l).unwrap();
    let dom = l.domain().unwrap();
    assert_eq!(dom.len(), 2);
    assert_eq!(dom.iter().map(|p| p.rings.len()).sum::<usize>(), 5);
    let hole_box = |r: &Vec<[i64; 2]>| {
        let xs = r.iter().map(|p| p[0]);
        let ys = r.iter().map(|p| p[1]);
        [
            xs.clone().min().unwrap(),
            ys.clone().min().unwrap(),
            xs.max().unwrap(),
            ys.max().unwrap(),
        ]
    };
    let holes: Vec<[i64; 4]> = dom
        .iter()
        .flat_map(|p| p.rings[1..].iter().map(hole_box))
        .collect();
    // A footprint's slot, turned by 90°: 0.4 mm wide, 1 mm tall.
    assert!(holes.contains(&[50, 29, 54, 39]), "{holes:?}");
    // A footprint's D-shaped cut-out (a line and an arc bulging up in the footprint): turned by
    // 90° counter-clockwise on screen it bulges to the left.
    assert!(
        holes
            .iter()
            .any(|h| (h[0] == 10 || h[0] == 11) && h[1..] == [29, 15, 39]),
        "{holes:?}"
    );
    // The track crosses the gap between the two boards: clipped into two pieces.
    assert_eq!(l.features()[0].polygons.len(), 2);
    assert_eq!(imp.report.layers[0].clipped, 1);
}

#[test]
fn bad_inputs_are_specific_errors() {
    let o = opts(100_000, &[]);
    let e = import_kicad(r#"{"type": "FeatureCollection"}"#, &o).unwrap_err();
    assert_eq!(e.kind(), K::NotKicad);
    let e = import_kicad("(kicad_pcb (version 4) (layers (0 F.Cu signal)", &o).unwrap_err();
    assert_eq!(e.kind(), K::SexprMalformed);
    assert!(e.message().contains("byte 23"), "{e}");
    let e = import_kicad("(kicad_pcb (a \"b)", &o).unwrap_err();
    assert_eq!(e.kind(), K::SexprMalformed);
    let e = import_kicad("(module x)", &o).unwrap_err();
    assert_eq!(e.kind(), K::NotKicad);
    let with = |layers: &[&str]| KicadOptions {
        layers: layers.iter().map(|s| s.to_string()).collect(),
        ..o.clone()
    };
    let e = import_kicad(&board(""), &with(&["In1.Cu"])).unwrap_err();
    assert_eq!(e.kind(), K::UnknownLayer);
    assert!(e.message().contains("F.Cu, B.Cu"), "{e}");
    let e = import_kicad(&board(""), &with(&["Edge.Cuts"])).unwrap_err();
    assert_eq!(e.kind(), K::UnknownLayer);
    let no_outline = board("").replace("(layer \"Edge.Cuts\")", "(layer \"F.SilkS\")");
    assert_eq!(
        import_kicad(&no_outline, &o).unwrap_err().kind(),
        K::NoOutline
    );
    let open = r#"(kicad_pcb (version 20221018) (layers (0 "F.Cu" signal) (44 "Edge.Cuts" user))
  (gr_line (start 100 100) (end 110 100) (layer "Edge.Cuts") (width 0.1))
  (gr_line (start 110 100) (end 110 105) (layer "Edge.Cuts") (width 0.1))
  (gr_line (start 110 105) (end 100 105) (layer "Edge.Cuts") (width 0.1))
  (gr_line (start 100 105) (end 100 100.5) (layer "Edge.Cuts") (width 0.1)))"#;
    let e = import_kicad(open, &o).unwrap_err();
    assert_eq!(e.kind(), K::OutlineNotClosed);
    assert!(e.message().contains("(100.0000, 100.5000) mm"), "{e}");
    assert!(e.message().contains("0.5000 mm away"), "{e}");
    let e = import_kicad(&board(""), &opts(100, &[])).unwrap_err();
    assert_eq!(e.kind(), K::BoardTooLarge);
    assert_eq!(
        import_kicad(&board(""), &opts(0, &[])).unwrap_err().kind(),
        K::BadGrid
    );
    for bad in ["25", "abc", "-5um", "0.0001nm", "25 furlongs"] {
        assert_eq!(parse_grid(bad).unwrap_err().kind(), K::BadGrid, "{bad}");
    }
    assert_eq!(parse_grid("1mil").unwrap(), 25_400);
    assert_eq!(parse_grid(" 50 µm ").unwrap(), 50_000);
}

#[test]
fn layer_wildcards_put_pads_on_every_layer_they_name() {
    let four = r#"(kicad_pcb (version 20221018)
  (layers (0 "F.Cu" signal) (1 "In1.Cu" signal) (2 "In2.Cu" signal) (31 "B.Cu" signal) (44 "Edge.Cuts" user))
  (gr_rect (start 100 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1))
  (footprint "T" (layer "F.Cu") (at 102 102) (fp_text reference "J9" (at 0 0) (layer "F.SilkS"))
    (pad "1" thru_hole rect (at 0 0) (size 1 1) (drill 0.5) (layers "*.Cu" "*.Mask"))
    (pad "2" smd rect (at 2 0) (size 1 1) (layers "F&B.Cu"))
    (pad "3" np_thru_hole circle (at 2 2) (size 1 1) (drill 1) (layers "*.Cu" "*.Mask"))))"#;
    let o = KicadOptions {
        layers: ["F.Cu", "In1.Cu", "In2.Cu", "B.Cu"]
            .map(String::from)
            .to_vec(),
        ..opts(100_000, &[])
    };
    let imp = import_kicad(four, &o).unwrap();
    let names = |k: usize| -> Vec<String> {
        imp.layers[k]
            .1
            .features()
            .iter()
            .map(|f| f.name.clone())
            .collect()
    };
    assert_eq!(names(0), vec!["J9-1", "J9-2"]);
    assert_eq!(names(1), vec!["J9-1"]);
    assert_eq!(names(2), vec!["J9-1"]);
    assert_eq!(names(3), vec!["J9-1", "J9-2"]);
}

#[test]
fn bezier_curves_close_outlines_and_text_on_copper_is_reported() {
    let text = r#"(kicad_pcb (version 20221018)
  (layers (0 "F.Cu" signal) (44 "Edge.Cuts" user))
  (gr_line (start 100 100) (end 106 100) (layer "Edge.Cuts") (width 0.1))
  (gr_line (start 106 100) (end 106 106) (layer "Edge.Cuts") (width 0.1))
  (gr_line (start 100 106) (end 100 100) (layer "Edge.Cuts") (width 0.1))
  (gr_curve (pts (xy 106 106) (xy 105 107) (xy 101 107) (xy 100 106)) (layer "Edge.Cuts") (width 0.1))
  (gr_curve (pts (xy 101 101) (xy 102 103) (xy 104 99) (xy 105 101)) (layer "F.Cu") (width 0.3))
  (gr_text "HELLO" (at 103 104) (layer "F.Cu") (effects (font (size 1 1)))))"#;
    let imp = import_kicad(text, &opts(100_000, &[])).unwrap();
    let l = &imp.layers[0].1;
    validate_layout(l).unwrap();
    // The curve bulges below y = 106 in the file (y down): 0.75 mm at its middle.
    assert_eq!(imp.report.board_units, [60, 68]);
    assert_eq!(l.features()[0].name, "(no net)");
    let r = &imp.report.layers[0];
    assert_eq!(r.shapes_by_kind.get("graphic curve"), Some(&1));
    assert_eq!(r.skipped.get("text on copper"), Some(&1));
}
