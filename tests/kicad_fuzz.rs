//! No input makes the KiCad import panic: random S-expressions, and the hand-written and real
//! boards truncated and mutated at random places. Whatever the import returns (a layout or an
//! error), a layout it returns is valid.

use mortonmesh::{import_kicad, validate_layout, KicadOptions};
use proptest::prelude::*;

fn opts(grid_nm: u64) -> KicadOptions {
    KicadOptions {
        grid_nm,
        ..KicadOptions::default()
    }
}

fn try_import(text: &str, grid_nm: u64) {
    if let Ok(imp) = import_kicad(text, &opts(grid_nm)) {
        for (_, l) in &imp.layers {
            validate_layout(l).unwrap();
        }
    }
}

fn data(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/tests/data/kicad/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The largest char boundary not above `k`.
fn floor_char(s: &str, mut k: usize) -> usize {
    k = k.min(s.len());
    while !s.is_char_boundary(k) {
        k -= 1;
    }
    k
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn random_s_expressions(s in r#"\(kicad_pcb( |\(|\)|"|\\|[a-z_.*&]{1,6}|-?[0-9]{1,4}(\.[0-9]{1,3})?|F\.Cu|Edge\.Cuts|gr_rect|start|end|layer|pad|segment){0,60}"#) {
        try_import(&s, 100_000);
    }

    #[test]
    fn truncated_boards(which in 0usize..3, at in 0.0f64..1.0) {
        let text = data(["v4_module.kicad_pcb", "v6_primitives.kicad_pcb", "v8_curves.kicad_pcb"][which]);
        let k = floor_char(&text, (at * text.len() as f64) as usize);
        try_import(&text[..k], 100_000);
    }

    #[test]
    fn mutated_boards(
        which in 0usize..3,
        at in 0.0f64..1.0,
        len in 0usize..12,
        with in r#"( |\(|\)|"|-|1e9|0|-0.5|999999|nan|inf|F\.Cu|\*\.Cu|Edge\.Cuts|arc|mid|angle 720){0,3}"#,
    ) {
        let text = data(["v4_module.kicad_pcb", "v6_primitives.kicad_pcb", "v8_curves.kicad_pcb"][which]);
        let a = floor_char(&text, (at * text.len() as f64) as usize);
        let b = floor_char(&text, a + len);
        let mutated = format!("{}{with}{}", &text[..a], &text[b..]);
        try_import(&mutated, 50_000);
    }
}

/// The real AIOC board cut short at a few places, and with a few numbers replaced.
#[test]
fn truncated_and_mutated_real_board() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/boards/kicad/k1-aioc.kicad_pcb"
    );
    let Ok(text) = std::fs::read_to_string(p) else {
        assert!(
            std::env::var("MORTONMESH_REQUIRE_SHARED").as_deref() != Ok("1"),
            "{p} is missing and MORTONMESH_REQUIRE_SHARED=1"
        );
        println!("SKIPPED: {p} is missing");
        return;
    };
    for k in 1..8 {
        let at = floor_char(&text, text.len() * k / 8);
        assert!(import_kicad(&text[..at], &opts(200_000)).is_err());
        // Replace the number after the k-th "(xy " with something wild.
        let mut mutated = text.clone();
        if let Some(pos) = text.match_indices("(xy ").nth(k * 997).map(|(i, _)| i + 4) {
            mutated.replace_range(pos..pos + 1, ["-", "9e9", "(", ")", "\"", "0", "x"][k - 1]);
        }
        try_import(&mutated, 200_000);
    }
}

/// A board of random pads and tracks on four nets, crowded so that rounding makes them touch.
fn crowded(items: &[(u8, f64, f64, f64, f64, f64, u8)]) -> String {
    let mut s = String::from(
        r#"(kicad_pcb (version 20221018)
  (layers (0 "F.Cu" signal) (31 "B.Cu" signal) (44 "Edge.Cuts" user))
  (net 0 "") (net 1 "A") (net 2 "B") (net 3 "C")
  (gr_rect (start 100 100) (end 104 103) (layer "Edge.Cuts") (width 0.1))
  (gr_circle (center 102.5 101.5) (end 102.9 101.5) (layer "Edge.Cuts") (width 0.1))
  (footprint "F" (layer "F.Cu") (at 100 100 17) (property "Reference" "U1")
"#,
    );
    let shapes = ["rect", "circle", "oval", "roundrect", "trapezoid"];
    for (k, &(kind, x, y, w, h, angle, net)) in items.iter().enumerate() {
        let net = format!("(net {net} \"{}\")", ["", "A", "B", "C"][net as usize]);
        if kind < 5 {
            s += &format!(
                "    (pad \"{k}\" smd {} (at {x:.3} {y:.3} {angle:.1}) (size {w:.3} {h:.3}) (layers \"F.Cu\") (roundrect_rratio 0.3) (rect_delta 0 {:.3}) {net})\n",
                shapes[kind as usize],
                w / 3.0
            );
        }
    }
    s += "  )\n";
    for &(kind, x, y, w, h, angle, net) in items {
        if kind >= 5 {
            let (x1, y1) = (
                x + 3.0 * angle.to_radians().cos(),
                y + 3.0 * angle.to_radians().sin(),
            );
            s += &format!(
                "  (segment (start {:.3} {:.3}) (end {:.3} {:.3}) (width {:.3}) (layer \"F.Cu\") (net {net}))\n",
                100.0 + x, 100.0 + y, 100.0 + x1, 100.0 + y1, w.min(h) / 2.0
            );
        }
    }
    s + ")"
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Whatever rounding does, the output obeys every input rule.
    #[test]
    fn crowded_boards_always_validate(
        items in prop::collection::vec(
            (0u8..7, 0.0f64..4.0, 0.0f64..3.0, 0.05f64..0.8, 0.05f64..0.8, 0.0f64..360.0, 0u8..4),
            1..40,
        ),
        grid in prop::sample::select(vec![50_000u64, 100_000, 130_000, 250_000]),
    ) {
        let text = crowded(&items);
        let imp = import_kicad(&text, &opts(grid)).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        for (_, l) in &imp.layers {
            validate_layout(l).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }
}
