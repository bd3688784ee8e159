//! The `mortonmesh` binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mortonmesh"))
}

/// A fresh, empty directory for one test.
/// A fresh directory for one test, removed when the test is done with it.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("mortonmesh-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

fn run(cmd: &mut Command) -> (i32, String, String) {
    let o: Output = cmd.output().expect("the binary runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn files_in(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const GOOD: &str = r#"{"type":"FeatureCollection","size":64,"features":[
 {"type":"Feature","properties":{"name":"pad","material":1},
  "geometry":{"type":"Polygon","coordinates":[[[4,4],[20,4],[20,12],[4,12],[4,4]]]}},
 {"type":"Feature","properties":{"name":"via","material":2},
  "geometry":{"type":"Polygon","coordinates":[[[30,30],[34,30],[36,32],[36,36],[34,38],[30,38],[28,36],[28,32],[30,30]]]}}]}"#;

#[test]
fn no_arguments_meshes_the_bundled_board() {
    let d = scratch("noargs");
    let (code, out, _) = run(bin().current_dir(&d));
    assert_eq!(code, 0);
    assert!(out.contains("meshed") && out.contains("triangles"), "{out}");
    assert_eq!(files_in(&d), vec!["board.msh", "board.svg"]);
    let msh = std::fs::read_to_string(d.join("board.msh")).unwrap();
    assert!(msh.starts_with("$MeshFormat\n4.1 0 8\n"));
}

#[test]
fn mesh_one_board_to_several_formats() {
    let d = scratch("single");
    std::fs::write(d.join("b.geojson"), GOOD).unwrap();
    let (code, _, err) = run(bin().current_dir(&d).args([
        "mesh",
        "b.geojson",
        "-o",
        "x.msh",
        "-o",
        "x.vtu",
        "-o",
        "x.svg",
        "--binary",
    ]));
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("b.geojson:") && err.contains("leaves"),
        "{err}"
    );
    assert_eq!(files_in(&d), vec!["b.geojson", "x.msh", "x.svg", "x.vtu"]);
    assert!(std::fs::read(d.join("x.msh"))
        .unwrap()
        .starts_with(b"$MeshFormat\n4.1 1 8\n"));
    // Default output name, and --quiet.
    let (code, _, err) = run(bin().current_dir(&d).args(["mesh", "b.geojson", "--quiet"]));
    assert_eq!((code, err.as_str()), (0, ""));
    assert!(d.join("b.msh").exists());
    // An unknown extension is a usage error and writes nothing.
    let (code, _, err) = run(bin()
        .current_dir(&d)
        .args(["mesh", "b.geojson", "-o", "x.obj"]));
    assert_eq!(code, 2, "{err}");
    assert!(!d.join("x.obj").exists());
}

/// Bad inputs, each with a fragment its message must contain.
fn bad_inputs() -> Vec<(&'static str, String, &'static str)> {
    let fc = |features: &str| {
        format!(r#"{{"type":"FeatureCollection","size":16,"features":[{features}]}}"#)
    };
    let poly = |name: &str, rings: &str| {
        format!(
            r#"{{"type":"Feature","properties":{{"name":"{name}"}},"geometry":{{"type":"Polygon","coordinates":{rings}}}}}"#
        )
    };
    let square = |name: &str, x: i64, y: i64, s: i64| {
        poly(
            name,
            &format!(
                "[[[{x},{y}],[{},{y}],[{},{}],[{x},{}],[{x},{y}]]]",
                x + s,
                x + s,
                y + s,
                y + s
            ),
        )
    };
    vec![
        (
            "malformed json",
            r#"{"type": "FeatureCollection", "size": 16, "features": [}"#.to_string(),
            "line 1",
        ),
        (
            "not a feature collection",
            r#"{"type":"Feature","size":16}"#.to_string(),
            "FeatureCollection",
        ),
        (
            "size missing",
            r#"{"type":"FeatureCollection","features":[]}"#.to_string(),
            "size",
        ),
        (
            "size not a power of two",
            r#"{"type":"FeatureCollection","size":12,"features":[]}"#.to_string(),
            "power of two",
        ),
        (
            "size too deep",
            r#"{"type":"FeatureCollection","size":1073741824,"features":[]}"#.to_string(),
            "deepest",
        ),
        (
            "size absurd",
            r#"{"type":"FeatureCollection","size":1e30,"features":[]}"#.to_string(),
            "size",
        ),
        (
            "not a polygon",
            fc(
                r#"{"type":"Feature","properties":{"name":"line"},"geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]}}"#,
            ),
            "\"line\"",
        ),
        (
            "ring too short",
            fc(&poly("short", "[[[0,0],[1,0],[0,0]]]")),
            "\"short\"",
        ),
        (
            "ring not closed",
            fc(&poly("open", "[[[0,0],[2,0],[2,2],[0,2]]]")),
            "\"open\"",
        ),
        (
            "coordinate not integer",
            fc(&poly("frac", "[[[0,0],[2.5,0],[2.5,2],[0,2],[0,0]]]")),
            "\"frac\"",
        ),
        (
            "coordinate negative",
            fc(&poly("neg", "[[[-1,0],[2,0],[2,2],[-1,2],[-1,0]]]")),
            "\"neg\"",
        ),
        (
            "coordinate beyond size",
            fc(&poly("far", "[[[0,0],[20,0],[20,2],[0,2],[0,0]]]")),
            "\"far\"",
        ),
        (
            "coordinate absurd",
            fc(&poly("huge", "[[[0,0],[1e30,0],[1e30,2],[0,2],[0,0]]]")),
            "\"huge\"",
        ),
        (
            "third coordinate",
            fc(&poly("z", "[[[0,0,1],[2,0,1],[2,2,1],[0,2,1],[0,0,1]]]")),
            "\"z\"",
        ),
        (
            "not octilinear",
            fc(&poly("skew", "[[[0,0],[4,0],[3,2],[0,2],[0,0]]]")),
            "\"skew\"",
        ),
        (
            "zero-length edge",
            fc(&poly("zero", "[[[0,0],[4,0],[4,0],[4,2],[0,2],[0,0]]]")),
            "\"zero\"",
        ),
        (
            "self-intersecting",
            fc(&poly("bow", "[[[0,0],[2,2],[2,0],[0,2],[0,0]]]")),
            "\"bow\"",
        ),
        (
            "hole outside",
            fc(&poly(
                "holey",
                "[[[0,0],[4,0],[4,4],[0,4],[0,0]],[[6,6],[8,6],[8,8],[6,8],[6,6]]]",
            )),
            "\"holey\"",
        ),
        (
            "components overlap",
            fc(&format!(
                "{},{}",
                square("a", 0, 0, 4),
                square("b", 2, 2, 4)
            )),
            "\"b\"",
        ),
        (
            "components share an edge",
            fc(&format!(
                "{},{}",
                square("a", 0, 0, 4),
                square("b", 4, 0, 4)
            )),
            "\"a\"",
        ),
        (
            "components touch at a point",
            fc(&format!(
                "{},{}",
                square("a", 0, 0, 4),
                square("b", 4, 4, 4)
            )),
            "\"b\"",
        ),
        (
            "component inside another",
            fc(&format!(
                "{},{}",
                square("big", 0, 0, 10),
                square("small", 2, 2, 2)
            )),
            "\"big\"",
        ),
        (
            "bad material",
            fc(
                r#"{"type":"Feature","properties":{"name":"m","material":0},"geometry":{"type":"Polygon","coordinates":[[[0,0],[2,0],[2,2],[0,2],[0,0]]]}}"#,
            ),
            "\"m\"",
        ),
    ]
}

#[test]
fn every_bad_input_exits_2_names_the_feature_and_writes_nothing() {
    let d = scratch("bad");
    for (what, text, fragment) in bad_inputs() {
        std::fs::write(d.join("in.geojson"), &text).unwrap();
        let (code, _, err) = run(bin().current_dir(&d).args([
            "mesh",
            "in.geojson",
            "-o",
            "out.msh",
            "-o",
            "out.svg",
        ]));
        assert_eq!(code, 2, "{what}: exit {code}, {err}");
        assert!(err.starts_with("in.geojson: "), "{what}: {err}");
        assert!(err.contains(fragment), "{what}: {err:?} lacks {fragment:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line: {err}");
        assert_eq!(
            files_in(&d),
            vec!["in.geojson"],
            "{what}: something was written"
        );
        if what != "too large to mesh" {
            let (code, out, err) = run(bin().current_dir(&d).args(["check", "in.geojson"]));
            assert_eq!(code, 2, "check {what}: {out}{err}");
        }
    }
}

#[test]
fn batch_with_one_bad_file() {
    let d = scratch("batch");
    std::fs::write(d.join("a.geojson"), GOOD).unwrap();
    std::fs::write(d.join("b.geojson"), "{ not json").unwrap();
    std::fs::write(
        d.join("c.geojson"),
        GOOD.replace("\"size\":64", "\"size\":128"),
    )
    .unwrap();
    let (code, out, err) = run(bin().current_dir(&d).args([
        "mesh",
        "a.geojson",
        "b.geojson",
        "c.geojson",
        "--out-dir",
        "out",
        "--format",
        "msh",
        "--format",
        "vtu",
    ]));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("b.geojson: "), "{err}");
    assert_eq!(
        files_in(&d.join("out")),
        vec!["a.msh", "a.vtu", "c.msh", "c.vtu"]
    );
    assert!(out.contains("2 of 3 boards meshed"), "{out}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("b.geojson") && l.contains("input")),
        "{out}"
    );
}

#[test]
fn tree_output_equals_the_pointer_engines() {
    let d = scratch("tree");
    std::fs::write(d.join("b.geojson"), GOOD).unwrap();
    for balance in ["none", "edge", "corner"] {
        let mut outs = Vec::new();
        for engine in ["linear", "pointer"] {
            let name = format!("{engine}-{balance}.txt");
            let (code, _, err) = run(bin().current_dir(&d).args([
                "tree",
                "b.geojson",
                "--balance",
                balance,
                "--engine",
                engine,
                "-o",
                &name,
            ]));
            assert_eq!(code, 0, "{err}");
            outs.push(std::fs::read_to_string(d.join(&name)).unwrap());
        }
        assert_eq!(outs[0], outs[1], "balance {balance}");
        let first = outs[0].lines().next().unwrap();
        assert_eq!(first.split(' ').count(), 3);
    }
}

#[test]
fn threads_1_and_2_write_identical_files() {
    let d = scratch("threads");
    let (code, _, err) = run(bin().current_dir(&d).args([
        "gen-board",
        "--size-log2",
        "10",
        "--components",
        "120",
        "--seed",
        "4",
        "-o",
        "g.geojson",
    ]));
    assert_eq!(code, 0, "{err}");
    for t in ["1", "2"] {
        let (code, _, err) = run(bin().current_dir(&d).args([
            "mesh",
            "g.geojson",
            "--threads",
            t,
            "-o",
            &format!("t{t}.msh"),
            "-o",
            &format!("t{t}.vtu"),
            "-o",
            &format!("t{t}.svg"),
        ]));
        assert_eq!(code, 0, "{err}");
    }
    for ext in ["msh", "vtu", "svg"] {
        let a = std::fs::read(d.join(format!("t1.{ext}"))).unwrap();
        let b = std::fs::read(d.join(format!("t2.{ext}"))).unwrap();
        assert!(a == b, "{ext} differs between 1 and 2 threads");
    }
    // The pointer engine gives the same mesh, byte for byte.
    let (code, _, err) = run(bin().current_dir(&d).args([
        "mesh",
        "g.geojson",
        "--engine",
        "pointer",
        "-o",
        "p.msh",
    ]));
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read(d.join("p.msh")).unwrap() == std::fs::read(d.join("t1.msh")).unwrap());
}

#[test]
fn check_and_bench_report() {
    let d = scratch("bench");
    std::fs::write(d.join("b.geojson"), GOOD).unwrap();
    let (code, out, _) = run(bin().current_dir(&d).args(["check", "b.geojson"]));
    assert_eq!(code, 0);
    assert!(out.contains("b.geojson: OK: 2 features"), "{out}");
    let (code, out, err) =
        run(bin()
            .current_dir(&d)
            .args(["bench", "b.geojson", "--repeat", "2", "--json"]));
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for k in [
        "engine",
        "threads",
        "repeat",
        "leaves_unbalanced",
        "leaves",
        "vertices",
        "triangles",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {out}");
    }
    for k in ["parse", "validate", "build", "balance", "mesh", "total"] {
        assert!(
            v["seconds"][k].as_f64().is_some(),
            "missing seconds.{k}: {out}"
        );
    }
    assert_eq!(v["engine"], "linear");
    assert_eq!(v["repeat"], 2);
    // The linear mesh phase, pass by pass; the passes add up to (about) the phase, but for the
    // boundary records, which a GeoJSON layout's run makes beside the build (after its
    // validation).
    assert_eq!(v["seconds"]["records_beside"], true, "{out}");
    assert!(v["seconds"]["mesh_passes"]["records"].as_f64().unwrap() > 0.0);
    let passes = ["links", "labels", "domain", "counts", "fill"];
    let sum: f64 = passes
        .iter()
        .map(|k| v["seconds"]["mesh_passes"][k].as_f64().unwrap_or(f64::NAN))
        .sum();
    let mesh = v["seconds"]["mesh"].as_f64().unwrap();
    assert!(sum <= mesh * 1.5 + 1e-4 && sum.is_finite(), "{out}");
    let (code, out, _) =
        run(bin()
            .current_dir(&d)
            .args(["bench", "b.geojson", "--engine", "pointer"]));
    assert_eq!(code, 0);
    assert!(out.contains("total"), "{out}");
    assert!(
        !out.contains("records"),
        "the pointer engine has no passes: {out}"
    );
    let (_, out, _) = run(bin().current_dir(&d).args(["bench", "b.geojson"]));
    assert!(out.contains("    fill"), "{out}");
}

/// Reports to a reader that has gone (`mortonmesh bench b.geojson | head -1`) are dropped, not
/// a panic (exit 101): the command's own result stands.
#[test]
fn closed_stdout_and_stderr_are_not_a_panic() {
    let d = scratch("closed");
    std::fs::write(d.join("b.geojson"), GOOD).unwrap();
    for args in [
        &["bench", "b.geojson", "--repeat", "1"][..],
        &["check", "b.geojson"],
        &["mesh", "b.geojson", "-o", "b.msh"],
        &["mesh", "b.geojson", "--out-dir", "out"],
        &[],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader); // every write to the pipe now fails (EPIPE)
        let status = bin()
            .current_dir(&d)
            .args(args)
            .stdout(writer.try_clone().unwrap())
            .stderr(writer)
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(0), "{args:?}");
    }
    assert!(d.join("b.msh").is_file() && d.join("board.msh").is_file());
}

#[test]
fn usage_errors_exit_2_and_missing_files_exit_1() {
    let (code, _, _) = run(bin().args(["mesh"]));
    assert_eq!(code, 2);
    let (code, _, _) = run(bin().args(["frobnicate"]));
    assert_eq!(code, 2);
    let (code, _, err) = run(bin().args(["mesh", "/nonexistent/x.geojson"]));
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("/nonexistent/x.geojson: "), "{err}");
    let (code, out, _) = run(bin().args(["--help"]));
    assert_eq!(code, 0);
    assert!(out.contains("mesh") && out.contains("gen-board"));
}

fn kicad_board(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/kicad")).join(name)
}

#[test]
fn import_writes_one_geojson_per_layer() {
    let d = scratch("import");
    std::fs::copy(
        kicad_board("v6_primitives.kicad_pcb"),
        d.join("b.kicad_pcb"),
    )
    .unwrap();
    let (code, _, err) = run(bin().current_dir(&d).args([
        "import",
        "b.kicad_pcb",
        "--grid",
        "0.1mm",
        "--layer",
        "F.Cu",
        "--layer",
        "B.Cu",
    ]));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("64 × 64 units of 100 µm, U = 64"), "{err}");
    assert!(
        err.contains("F.Cu: 4 features") && err.contains("nets merged: none"),
        "{err}"
    );
    assert_eq!(
        files_in(&d),
        vec!["b-B.Cu.geojson", "b-F.Cu.geojson", "b.kicad_pcb"]
    );
    let (code, out, err) = run(bin().current_dir(&d).args(["check", "b-F.Cu.geojson"]));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("OK: 4 features"), "{out}");
    // One layer, -o, --quiet.
    let (code, _, err) = run(bin().current_dir(&d).args([
        "import",
        "b.kicad_pcb",
        "--grid",
        "100um",
        "-o",
        "one.geojson",
        "--quiet",
    ]));
    assert_eq!((code, err.as_str()), (0, ""));
    assert!(d.join("one.geojson").exists());
}

#[test]
fn mesh_check_tree_bench_and_batch_read_kicad_boards() {
    let d = scratch("kicad-mesh");
    std::fs::copy(kicad_board("v8_curves.kicad_pcb"), d.join("k.kicad_pcb")).unwrap();
    std::fs::write(d.join("g.geojson"), GOOD).unwrap();
    // Every command on the board's 50 µm grid.
    let on_grid = |args: &[&str]| run(bin().current_dir(&d).args(args).args(["--grid", "50um"]));
    let (code, _, err) = on_grid(&["mesh", "k.kicad_pcb", "-o", "k.msh"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("KiCad board (version 20240108)"), "{err}");
    assert!(
        err.contains("k.kicad_pcb [F.Cu]:") && err.contains("triangles"),
        "{err}"
    );
    assert!(d.join("k.msh").exists());
    let (code, _, err) = on_grid(&[
        "mesh",
        "k.kicad_pcb",
        "-o",
        "two.msh",
        "--layer",
        "F.Cu",
        "--layer",
        "In2.Cu",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(d.join("two-F.Cu.msh").exists() && d.join("two-In2.Cu.msh").exists());
    // --net keeps one net and says what it left out.
    let (code, _, err) = on_grid(&["mesh", "k.kicad_pcb", "-o", "gnd.msh", "--net", "GND"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("left out by --net"), "{err}");
    let (code, out, _) = on_grid(&["check", "k.kicad_pcb", "g.geojson", "--layer", "B.Cu"]);
    assert_eq!(code, 0);
    assert!(out.contains("k.kicad_pcb [B.Cu]: OK: 1 features"), "{out}");
    assert!(out.contains("g.geojson: OK"), "{out}");
    let (code, _, err) = on_grid(&["tree", "k.kicad_pcb", "-o", "k.tree", "--threads", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(d.join("k.tree"))
            .unwrap()
            .lines()
            .count()
            > 100
    );
    let (code, out, err) = on_grid(&[
        "bench",
        "k.kicad_pcb",
        "--repeat",
        "1",
        "--json",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"leaves\""), "{out}");
    assert!(out.contains("\"kicad_import\":true"), "{out}");
    // The import's check of its layout ran beside the build, as GeoJSON's validation does.
    assert!(out.contains("\"validate_beside\":true"), "{out}");
    // The table says what its parse line is.
    let (code, out, err) = on_grid(&["bench", "k.kicad_pcb", "--repeat", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(the KiCad import"), "{out}");
    let (code, out, err) = on_grid(&["mesh", "k.kicad_pcb", "g.geojson", "--out-dir", "out"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 of 2 boards meshed"), "{out}");
    assert_eq!(files_in(&d.join("out")), vec!["g.msh", "k.msh"]);
}

#[test]
fn bad_kicad_input_exits_2_and_writes_nothing() {
    let d = scratch("kicad-bad");
    std::fs::copy(
        kicad_board("v6_primitives.kicad_pcb"),
        d.join("b.kicad_pcb"),
    )
    .unwrap();
    let text = std::fs::read_to_string(d.join("b.kicad_pcb")).unwrap();
    std::fs::write(d.join("cut.kicad_pcb"), &text[..text.len() / 2]).unwrap();
    std::fs::write(
        d.join("open.kicad_pcb"),
        text.replace(
            r#"(gr_rect (start 100 100) (end 106.4 106.4) (layer "Edge.Cuts") (width 0.1) (fill none))"#,
            r#"(gr_line (start 100 100) (end 106.4 100) (layer "Edge.Cuts") (width 0.1))"#,
        ),
    )
    .unwrap();
    std::fs::write(d.join("nokicad.kicad_pcb"), GOOD).unwrap();
    for (args, says) in [
        (
            vec!["mesh", "b.kicad_pcb", "--layer", "In1.Cu"],
            "copper layers are: F.Cu, B.Cu",
        ),
        (vec!["mesh", "b.kicad_pcb", "--grid", "25"], "give a unit"),
        (
            vec!["mesh", "cut.kicad_pcb"],
            "malformed KiCad file at byte",
        ),
        (vec!["mesh", "open.kicad_pcb"], "not closed"),
        (
            vec!["import", "nokicad.kicad_pcb"],
            "not a KiCad board file",
        ),
        (vec!["check", "open.kicad_pcb"], "(106.4000, 100.0000) mm"),
    ] {
        let (code, _, err) = run(bin().current_dir(&d).args(&args));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let mut files = files_in(&d);
    files.retain(|f| !f.ends_with(".kicad_pcb"));
    assert!(files.is_empty(), "{files:?}");
}

#[test]
fn a_file_that_is_not_utf8_is_bad_input_with_its_byte_offset() {
    let d = scratch("utf8");
    let mut bytes = GOOD.as_bytes().to_vec();
    bytes[40] = 0xff;
    std::fs::write(d.join("b.geojson"), &bytes).unwrap();
    std::fs::write(d.join("b.kicad_pcb"), b"(kicad_pcb \xfe)").unwrap();
    for (cmd, file, at) in [
        ("mesh", "b.geojson", "byte 40"),
        ("check", "b.geojson", "byte 40"),
        ("mesh", "b.kicad_pcb", "byte 11"),
    ] {
        let (code, _, err) = run(bin().current_dir(&d).args([cmd, file]));
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("not UTF-8") && err.contains(at), "{err}");
    }
}

#[test]
fn every_argument_has_a_description() {
    for sub in ["mesh", "import", "check", "tree", "bench", "gen-board"] {
        let (code, out, _) = run(bin().args([sub, "-h"]));
        assert_eq!(code, 0);
        let mut in_list = false;
        for line in out.lines() {
            if line.ends_with(':') && !line.starts_with(' ') {
                in_list = line == "Arguments:" || line == "Options:";
                continue;
            }
            if !in_list || line.trim().is_empty() {
                continue;
            }
            // "  -o, --output <FILE>  Output file ...": a name, two spaces, a description.
            let body = line.trim_start();
            let described = body
                .split_once("  ")
                .is_some_and(|(_, rest)| !rest.trim().is_empty());
            assert!(described, "{sub}: {line:?} has no description");
        }
    }
}
