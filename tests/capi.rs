//! The C ABI from C: the committed header is what cbindgen makes of `src/capi/mod.rs`, the
//! example `docs/examples/mesh_sample.c` builds against the static library and runs, and
//! `tests/capi/errors.c` walks every error path, with input messages equal to the CLI's.
//!
//! The static library is the one cargo built for this very test run (the crate types include
//! `staticlib`: `cargo test --release` leaves it in `target/release/deps/`, `cargo build
//! --release` in `target/release/`); it is found beside the test binary, so no cargo is run
//! from here.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn header_path() -> PathBuf {
    Path::new(ROOT).join("src/capi/mortonmesh.h")
}

fn generate_header() -> String {
    let preamble = std::fs::read_to_string(Path::new(ROOT).join("tests/capi/header_preamble.h"))
        .expect("tests/capi/header_preamble.h");
    let config = cbindgen::Config {
        language: cbindgen::Language::C,
        header: Some(preamble.trim_end().to_string()),
        include_guard: Some("MORTONMESH_H".into()),
        cpp_compat: true,
        documentation: true,
        style: cbindgen::Style::Both,
        usize_is_size_t: true,
        autogen_warning: None,
        sys_includes: vec!["stddef.h".into(), "stdint.h".into()],
        no_includes: true,
        ..cbindgen::Config::default()
    };
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(Path::new(ROOT).join("src/capi/mod.rs"))
        .generate()
        .expect("cbindgen parses src/capi/mod.rs")
        .write(&mut out);
    String::from_utf8(out).expect("UTF-8 header")
}

#[test]
fn header_is_current() {
    let fresh = generate_header();
    let path = header_path();
    if std::env::var_os("MORTONMESH_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write the header");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != fresh {
        let diff: Vec<String> = committed
            .lines()
            .zip(fresh.lines())
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .take(5)
            .map(|(i, (a, b))| format!("line {}:\n  committed: {a}\n  generated: {b}", i + 1))
            .collect();
        panic!(
            "src/capi/mortonmesh.h is stale ({} vs {} lines); first differences:\n{}\n\
             regenerate with: MORTONMESH_BLESS=1 cargo test --release --test capi header",
            committed.lines().count(),
            fresh.lines().count(),
            diff.join("\n")
        );
    }
}

/// target/<profile>, from this test binary at target/<profile>/deps/capi-<hash>.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps")
        .to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mm-capi-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Compiles C sources against the static library; `None` (and a note) if there is no `cc`.
fn compile(sources: &[&Path], out: &Path) -> Option<PathBuf> {
    // `cargo build` puts the library in target/<profile>; `cargo test` leaves it in deps/.
    let dir = profile_dir();
    let lib = [dir.join("libmortonmesh.a"), dir.join("deps/libmortonmesh.a")]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| {
            panic!(
                "libmortonmesh.a is in neither {} nor its deps/: the crate types must include staticlib",
                dir.display()
            )
        });
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1"])
        .arg(format!("-I{ROOT}/src/capi"))
        .args(sources)
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(out)
        .status();
    match status {
        Ok(s) => {
            assert!(s.success(), "{cc} failed on {sources:?}");
            Some(out.to_path_buf())
        }
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("no C compiler ({cc}: {e}); C tests skipped");
            None
        }
        Err(e) => panic!("no C compiler in CI ({cc}: {e})"),
    }
}

#[test]
fn sample_program_meshes_the_bundled_board() {
    let dir = scratch("sample");
    let Some(exe) = compile(
        &[&Path::new(ROOT).join("docs/examples/mesh_sample.c")],
        &dir.join("mesh_sample"),
    ) else {
        return;
    };
    let out = Command::new(&exe)
        .arg(Path::new(ROOT).join("docs/examples/aioc_k1_fcu_100um.geojson"))
        .output()
        .expect("run mesh_sample");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // The same numbers from the Rust API.
    let mut mesher = mortonmesh::Mesher::default();
    let (_, mesh) = mesher
        .mesh_file(&Path::new(ROOT).join("docs/examples/aioc_k1_fcu_100um.geojson"))
        .unwrap();
    let counts = format!(
        "{} vertices, {} triangles, {} boundary edges",
        mesh.vertices.len(),
        mesh.triangle_count(),
        mesh.boundary_tags.len()
    );
    assert!(stdout.contains(&counts), "{stdout}\nwanted {counts}");
    let (lo, hi) = mesh
        .vertices
        .iter()
        .fold(([u32::MAX; 2], [0; 2]), |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1])],
                [hi[0].max(v[0]), hi[1].max(v[1])],
            )
        });
    let x = f64::from(lo[0] + hi[0]) / 2.0 + 0.5;
    let y = f64::from(lo[1] + hi[1]) / 2.0 + 0.25;
    let t = mesh
        .locate(x, y)
        .expect("the middle of the sample board is on it");
    assert!(
        stdout.contains(&format!(
            "= triangle {t}, region {}",
            mesh.regions[t as usize]
        )),
        "{stdout}"
    );
    assert!(stdout.contains("locate(-1, -1) = -1"), "{stdout}");
    assert!(stdout.contains("validate: ok"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_error_path_from_c() {
    let dir = scratch("errors");
    let Some(exe) = compile(
        &[&Path::new(ROOT).join("tests/capi/errors.c")],
        &dir.join("errors"),
    ) else {
        return;
    };
    let bad_size = r#"{"type":"FeatureCollection","size":12,"features":[]}"#;
    let skew = r#"{"type":"FeatureCollection","size":16,"features":[{"type":"Feature","properties":{"name":"skew","material":1},"geometry":{"type":"MultiPolygon","coordinates":[[[[0,0],[3,1],[0,4],[0,0]]]]}}]}"#;
    std::fs::write(dir.join("bad_size.geojson"), bad_size).unwrap();
    std::fs::write(dir.join("skew.geojson"), skew).unwrap();
    let kicad = Path::new(ROOT).join("tests/data/kicad/v10_voltage_divider.kicad_pcb");
    let out = Command::new(&exe)
        .arg(&dir)
        .arg(&kicad)
        .current_dir(&dir)
        .output()
        .expect("run errors");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.lines().any(|l| l.starts_with("ok ")), "{stdout}");

    let line = |prefix: &str, name: &str| -> String {
        let p = format!("{prefix} {name}: ");
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(&p))
            .unwrap_or_else(|| panic!("no {p} line in {stdout}"))
            .to_string()
    };
    for name in ["bad_size.geojson", "skew.geojson"] {
        let path = dir.join(name);
        let cli = Command::new(env!("CARGO_BIN_EXE_mortonmesh"))
            .arg("mesh")
            .arg(&path)
            .arg("-o")
            .arg(dir.join("never.msh"))
            .output()
            .expect("run the CLI");
        assert_eq!(cli.status.code(), Some(2));
        let cli_line = String::from_utf8_lossy(&cli.stderr).trim_end().to_string();
        assert_eq!(line("FILE", name), cli_line, "mm_mesh_file vs the CLI");
        let without_file = cli_line
            .strip_prefix(&format!("{}: ", path.display()))
            .expect("the CLI names the file");
        assert_eq!(
            line("TEXT", name),
            without_file,
            "mm_mesh_geojson vs the CLI"
        );
    }
    assert_eq!(
        line("POLY", "skew.geojson"),
        line("TEXT", "skew.geojson"),
        "mm_mesh_polygons vs mm_mesh_geojson"
    );

    // KiCad: the unknown layer's message is the command line's (without the file), and the
    // meshes are the Rust API's.
    let cli = Command::new(env!("CARGO_BIN_EXE_mortonmesh"))
        .args(["mesh", "--layer", "In7.Cu", "-o"])
        .arg(dir.join("never.msh"))
        .arg(&kicad)
        .output()
        .expect("run the CLI");
    assert_eq!(cli.status.code(), Some(2));
    let cli_line = String::from_utf8_lossy(&cli.stderr).trim_end().to_string();
    assert_eq!(
        line("KICAD", "In7.Cu"),
        cli_line,
        "mm_mesh_kicad_file vs the CLI"
    );
    let mut mesher = mortonmesh::Mesher::default();
    for layer in ["F.Cu", "B.Cu"] {
        for nets in [vec![], vec!["GND".to_string()]] {
            let opts = mortonmesh::KicadOptions {
                layers: vec![layer.into()],
                grid_nm: 50_000,
                nets: nets.clone(),
            };
            let (_, meshes) = mesher.mesh_kicad_file(&kicad, &opts).unwrap();
            let m = &meshes[0];
            let want = format!(
                "{} {} {}",
                m.vertices.len(),
                m.triangle_count(),
                m.boundary_tags.len()
            );
            let which = if nets.is_empty() { "all" } else { "GND" };
            assert_eq!(line("KICAD", &format!("{layer} {which}")), want);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
