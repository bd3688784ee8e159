//! The real boards of `../shared/boards` (copper layers of open-hardware PCBs) through the whole
//! pipeline, each mesh checked by `Mesh::validate`. Skipped, with a note, where the folder is
//! missing, unless `MORTONMESH_REQUIRE_SHARED=1` (CI), which makes that a failure.

use std::path::PathBuf;

use mortonmesh::pointer::PointerTree;
use mortonmesh::{read_layout, Balance, LinearTree, Mesh};

fn board(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/boards")).join(name);
    if p.exists() {
        Some(p)
    } else if std::env::var("MORTONMESH_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("{} is missing and MORTONMESH_REQUIRE_SHARED=1", p.display());
    } else {
        println!("SKIPPED {name}: {} is missing", p.display());
        None
    }
}

#[test]
fn every_real_board_meshes_validly() {
    for name in [
        "aioc_k1_fcu_100um.geojson",
        "aioc_k1_fcu.geojson",
        "tinyfpga_bx_fcu.geojson",
        "corne_cherry_bcu.geojson",
        "corne_cherry_fcu.geojson",
    ] {
        let Some(path) = board(name) else { continue };
        let layout = read_layout(&path).unwrap_or_else(|e| panic!("{e}"));
        let tree = LinearTree::from_layout(&layout).balance(Balance::Edge);
        let mesh = Mesh::from_tree(&layout, &tree).unwrap();
        mesh.validate(&layout)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(mesh.regions.iter().any(|&r| r != 0), "{name}: no copper");
    }
}

#[test]
fn the_bundled_sample_is_the_same_through_both_engines() {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/examples/aioc_k1_fcu_100um.geojson"
    ));
    let layout = read_layout(&path).unwrap();
    let tree = LinearTree::from_layout(&layout);
    let mut p = PointerTree::from_layout(&layout);
    assert_eq!(tree.leaves(), p.leaves().as_slice());
    let b = tree.balance(Balance::Edge);
    p.balance(Balance::Edge);
    assert_eq!(b.leaves(), p.leaves().as_slice());
    assert_eq!(Mesh::from_tree(&layout, &b).unwrap(), p.mesh(&layout));
}

/// The largest board (1.29 M balanced leaves): large enough that the fill gives back the pages
/// of its inputs as it goes (per-leaf buffers over 4 MiB, several waves of 2^18 leaves), so a
/// leaf that read what an earlier wave gave back would show here as a difference. A tree
/// handed over gives back its leaves too.
#[test]
fn the_largest_board_is_the_same_through_both_engines() {
    let Some(path) = board("corne_cherry_fcu.geojson") else {
        return;
    };
    let layout = read_layout(&path).unwrap_or_else(|e| panic!("{e}"));
    let tree = LinearTree::from_layout(&layout).balance(Balance::Edge);
    assert!(tree.len() > 1_100_000, "{} leaves", tree.len());
    let mut p = PointerTree::from_layout(&layout);
    p.balance(Balance::Edge);
    let mesh = Mesh::from_tree(&layout, &tree).unwrap();
    assert_eq!(mesh, p.mesh(&layout));
    let (owned, _) = Mesh::from_owned_tree_timed(&layout, tree).unwrap();
    assert!(owned == mesh, "a tree handed over meshes differently");
}
