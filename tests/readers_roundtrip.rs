//! Real readers on our files: meshio and gmsh (Python) read the ASCII and binary MSH and both
//! VTU encodings back (`tests/readers_roundtrip.py`).
//!
//! Needs `python3 -m pip install meshio gmsh`; `.ci/run` installs them and sets
//! `MORTONMESH_REQUIRE_READERS=1`, under which a missing reader is a failure. Elsewhere a missing
//! reader makes this test print why it did nothing and pass.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

use mortonmesh::{
    validate_layout, write_mesh_file, Balance, Feature, Format, Layout, LinearTree, Mesh, Polygon,
};

fn python() -> String {
    std::env::var("MORTONMESH_PYTHON").unwrap_or_else(|_| "python3".into())
}

#[test]
fn meshio_and_gmsh_read_our_files() {
    let have = Command::new(python())
        .args(["-c", "import meshio, gmsh"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !have {
        let msg = "meshio and gmsh are not importable by python3: pip install meshio gmsh";
        if std::env::var("MORTONMESH_REQUIRE_READERS").is_ok_and(|v| v == "1") {
            panic!("{msg}");
        }
        println!("SKIPPED reader round trip: {msg}");
        return;
    }
    let board = mortonmesh::board(9, 40, 11);
    // The same board with a chamfered outline as its mesh domain (what fits inside it).
    let outline = vec![Polygon::new(
        vec![[3, 5], [400, 5], [470, 75], [470, 500], [3, 500]],
        vec![],
    )];
    let inside: Vec<Feature> = board
        .features()
        .iter()
        .filter(|f| {
            Layout::new(9, vec![(*f).clone()])
                .and_then(|l| l.with_domain(outline.clone()))
                .is_ok_and(|l| validate_layout(&l).is_ok())
        })
        .cloned()
        .collect();
    let domain = Layout::new(9, inside)
        .unwrap()
        .with_domain(outline)
        .unwrap();
    assert!(domain.features().len() > 20);
    for (i, layout) in [board, domain].iter().enumerate() {
        round_trip(layout, i);
    }
}

fn round_trip(layout: &Layout, case: usize) {
    let layout = layout.clone();
    let tree = LinearTree::from_layout(&layout).balance(Balance::Edge);
    let mesh = Mesh::from_tree(&layout, &tree).unwrap();
    let dir: PathBuf =
        std::env::temp_dir().join(format!("mortonmesh-rt-{}-{case}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, f) in [
        ("mesh.msh", Format::Msh),
        ("mesh_bin.msh", Format::MshBinary),
        ("mesh.vtu", Format::Vtu),
        ("mesh_ascii.vtu", Format::VtuAscii),
    ] {
        write_mesh_file(&dir.join(name), &mesh, &layout, f).unwrap();
    }
    let mut regions: BTreeMap<u32, usize> = BTreeMap::new();
    for &r in &mesh.regions {
        *regions.entry(r).or_default() += 1;
    }
    let mut expected = format!(
        "nodes {}\ntriangles {}\nlines {}\n",
        mesh.vertices.len(),
        mesh.triangle_count(),
        mesh.boundary_tags.len()
    );
    for (r, n) in &regions {
        expected += &format!("region {r} {n}\n");
    }
    // Names as the MSH writer documents them: region r -> surface r + 1, tag t -> curve t + 1.
    let names = mortonmesh::physical_names(&mesh, &layout);
    for (dim, tag, name) in names {
        expected += &format!("name {dim} {tag} {name}\n");
    }
    std::fs::write(dir.join("expected.txt"), expected).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/readers_roundtrip.py");
    let out = Command::new(python())
        .arg(script)
        .arg(&dir)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("readers_roundtrip: OK"), "{text}");
}
