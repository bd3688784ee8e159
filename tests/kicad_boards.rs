//! The real KiCad boards of `../shared/boards/kicad/` (AIOC K1, KiCad 6; TinyFPGA BX, KiCad 4)
//! through the import: it validates, meshes, and its copper matches the same boards converted
//! by another program (`../shared/boards/*_fcu.geojson`, octagon-circumscribed curves) by
//! intersection over union. Missing data skips the test with a note, or fails it where
//! `MORTONMESH_REQUIRE_SHARED=1` (CI).

use std::path::PathBuf;

use mortonmesh::{import_kicad, read_layout, validate_layout, KicadOptions, Layout, Mesh};

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/boards")).join(name);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("MORTONMESH_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("{} is missing and MORTONMESH_REQUIRE_SHARED=1", p.display());
    }
    println!("SKIPPED: {} is missing", p.display());
    None
}

/// Cells `[0, n)²` whose centre lies in the copper (even-odd over all rings), as a bitmap.
fn raster(layout: &Layout, n: usize) -> Vec<bool> {
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); n];
    for f in layout.features() {
        for p in &f.polygons {
            for r in &p.rings {
                for k in 0..r.len() {
                    let (a, b) = (r[k], r[(k + 1) % r.len()]);
                    let (lo, hi) = if a[1] <= b[1] { (a, b) } else { (b, a) };
                    for j in lo[1].max(0)..hi[1].min(n as i64) {
                        let y = j as f64 + 0.5;
                        let x = lo[0] as f64
                            + (y - lo[1] as f64) * (hi[0] - lo[0]) as f64 / (hi[1] - lo[1]) as f64;
                        rows[j as usize].push(x);
                    }
                }
            }
        }
    }
    let mut out = vec![false; n * n];
    for (j, xs) in rows.iter_mut().enumerate() {
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            let i0 = (pair[0] - 0.5).ceil().max(0.0) as usize;
            let i1 = ((pair[1] - 0.5).floor() as i64).min(n as i64 - 1);
            for i in i0 as i64..=i1 {
                out[j * n + i as usize] ^= true;
            }
        }
    }
    out
}

fn iou(a: &Layout, b: &Layout) -> f64 {
    let n = a.size().max(b.size()) as usize;
    let (ra, rb) = (raster(a, n), raster(b, n));
    let inter = ra.iter().zip(&rb).filter(|(x, y)| **x && **y).count();
    let union = ra.iter().zip(&rb).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

fn check_board(kicad: &str, reference: &str, min_iou: f64) {
    let (Some(k), Some(r)) = (shared(kicad), shared(reference)) else {
        return;
    };
    let text = std::fs::read_to_string(&k).unwrap();
    let import = import_kicad(&text, &KicadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    println!("{kicad}:\n{}", import.report);
    let (layer, layout) = &import.layers[0];
    assert_eq!(layer, "F.Cu");
    validate_layout(layout).unwrap();
    let reference = read_layout(&r).unwrap();
    assert_eq!(layout.size(), reference.size());
    let v = iou(layout, &reference);
    println!("{kicad}: IoU against {} = {v:.4}", r.display());
    assert!(v >= min_iou, "{kicad}: IoU {v:.4} < {min_iou}");
    let mesh = Mesh::from_layout(layout).unwrap();
    mesh.validate(layout).unwrap();
    assert!(mesh.regions.iter().any(|&g| g != 0));
}

#[test]
fn aioc_front_copper_matches_the_reference() {
    check_board("kicad/k1-aioc.kicad_pcb", "aioc_k1_fcu.geojson", 0.95);
}

#[test]
fn tinyfpga_front_copper_matches_the_reference() {
    check_board(
        "kicad/TinyFPGA-BX.kicad_pcb",
        "tinyfpga_bx_fcu.geojson",
        0.90,
    );
}

const SAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/docs/examples/aioc_k1_fcu_100um.geojson"
);

/// The AIOC board's F.Cu on the 100 µm grid, as the bundled sample holds it.
fn aioc_100um() -> Option<Layout> {
    let k = shared("kicad/k1-aioc.kicad_pcb")?;
    let text = std::fs::read_to_string(k).unwrap();
    let opts = KicadOptions {
        grid_nm: 100_000,
        ..KicadOptions::default()
    };
    let mut import = import_kicad(&text, &opts).unwrap();
    Some(import.layers.remove(0).1)
}

/// GeoJSON of a layout with its domain as the top-level `domain` member (written by
/// `write_geojson` where it already does, inserted here otherwise).
fn geojson_with_domain(layout: &Layout) -> String {
    let mut out = Vec::new();
    mortonmesh::write_geojson(layout, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let Some(domain) = layout.domain() else {
        return text;
    };
    if text.contains("\"domain\"") {
        return text;
    }
    let polygon = |p: &mortonmesh::Polygon| {
        let rings: Vec<Vec<[i64; 2]>> = p
            .rings
            .iter()
            .map(|r| r.iter().chain(r.first()).copied().collect())
            .collect();
        serde_json::to_string(&rings).unwrap()
    };
    let geometry = if domain.len() == 1 {
        format!(
            r#"{{"type":"Polygon","coordinates":{}}}"#,
            polygon(&domain[0])
        )
    } else {
        let parts: Vec<String> = domain.iter().map(polygon).collect();
        format!(
            r#"{{"type":"MultiPolygon","coordinates":[{}]}}"#,
            parts.join(",")
        )
    };
    text.replacen(
        ",\"features\":",
        &format!(",\"domain\":{geometry},\"features\":"),
        1,
    )
}

#[test]
fn the_outline_sample_is_the_import_of_the_aioc_board() {
    let Some(layout) = aioc_100um() else { return };
    let sample = std::fs::read_to_string(SAMPLE).unwrap();
    assert_eq!(
        sample,
        geojson_with_domain(&layout),
        "docs/examples/aioc_k1_fcu_100um.geojson is stale: regenerate it with \
         `cargo test --release --test kicad_boards -- --ignored regenerate`"
    );
    let read = mortonmesh::parse_layout(&sample).unwrap();
    assert_eq!(read.features(), layout.features());
    assert_eq!(read.domain(), layout.domain());
}

/// Writes the bundled sample anew (run by hand, see the message above).
#[test]
#[ignore]
fn regenerate_outline_sample() {
    let layout = aioc_100um().expect("the AIOC board in ../shared");
    std::fs::write(SAMPLE, geojson_with_domain(&layout)).unwrap();
}

#[test]
fn every_copper_layer_of_both_boards_imports_validly() {
    for (name, layers) in [
        ("kicad/k1-aioc.kicad_pcb", &["F.Cu", "B.Cu"][..]),
        (
            "kicad/TinyFPGA-BX.kicad_pcb",
            &["F.Cu", "In1.Cu", "In2.Cu", "B.Cu"][..],
        ),
    ] {
        let Some(k) = shared(name) else { continue };
        let text = std::fs::read_to_string(&k).unwrap();
        let opts = KicadOptions {
            layers: layers.iter().map(|s| s.to_string()).collect(),
            grid_nm: 50_000,
            nets: vec![],
        };
        let import = import_kicad(&text, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(import.layers.len(), layers.len());
        // The outline's lattice and the layers run in parallel: one thread gives the same.
        let alone = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| import_kicad(&text, &opts).unwrap());
        assert!(alone.layers == import.layers, "{name}: 1 thread differs");
        assert!(
            alone.report == import.report,
            "{name}: 1 thread reports differently"
        );
        for (layer, layout) in &import.layers {
            validate_layout(layout).unwrap_or_else(|e| panic!("{name} {layer}: {e}"));
            assert!(!layout.features().is_empty(), "{name} {layer}: no copper");
        }
        // The back layer meshes too, on the board outline.
        let (_, back) = import.layers.last().unwrap();
        let mesh = Mesh::from_layout(back).unwrap();
        mesh.validate(back).unwrap();
    }
}
