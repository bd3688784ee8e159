//! # mortonmesh
//!
//! Quadtree mesh generation for board layouts (de Berg et al., *Computational Geometry*,
//! ch. 14) on a **linear Morton-code quadtree**: the leaves are a sorted array of 64-bit keys,
//! neighbours come from key arithmetic plus binary search, and 2:1 balance is a parallel ripple
//! over the key array. The textbook pointer quadtree ([`pointer`](mod@pointer)) stands beside it as the test
//! oracle and the benchmark baseline.
//!
//! The whole pipeline, from a GeoJSON layout to a Gmsh file:
//!
//! ```
//! use mortonmesh::{parse_layout, write_mesh, Balance, Format, LinearTree, Mesh};
//!
//! // A 16 × 16 board with a pad and a chamfered trace end (SPEC's input format).
//! let layout = parse_layout(r#"{"type": "FeatureCollection", "size": 16, "features": [
//!   {"type": "Feature", "properties": {"name": "pad", "material": 1},
//!    "geometry": {"type": "Polygon", "coordinates": [[[3,3],[7,3],[7,5],[3,5],[3,3]]]}},
//!   {"type": "Feature", "properties": {"name": "trace", "material": 2},
//!    "geometry": {"type": "Polygon", "coordinates": [[[9,9],[13,9],[14,10],[14,12],[9,12],[9,9]]]}}]}"#)?;
//!
//! let tree = LinearTree::from_layout(&layout);      // split where the boundary is
//! let balanced = tree.balance(Balance::Edge);        // 2:1 across every side
//! assert!(balanced.is_balanced(Balance::Edge));
//!
//! let mesh = Mesh::from_tree(&layout, &balanced)?;   // flat buffers, counter-clockwise
//! mesh.validate(&layout)?;                           // conforming, 45°/90°, regions right
//! assert_eq!(mesh.regions.len(), mesh.triangles.len() / 3);
//!
//! let mut msh = Vec::new();
//! write_mesh(&mesh, &layout, Format::Msh, &mut msh)?;
//! assert!(msh.starts_with(b"$MeshFormat\n4.1 0 8\n"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The pieces: [`Key`] holds all the Morton arithmetic; [`LinearTree`] is the sorted leaf
//! array with lookup, [`LinearTree::neighbours`], [`LinearTree::side_neighbours`] and
//! [`LinearTree::balance`]; [`PointTree`] is the book's point quadtree with range queries;
//! [`Mesh`] is GenerateMesh and its checker; [`parse_layout`] / [`read_layout`] read and fully
//! validate input; [`write_mesh`] / [`write_mesh_file`] write Gmsh MSH 4.1, VTU and SVG;
//! [`board`] generates PCB-like layouts. See `docs/ALGORITHM.md` for how it works.
//!
//! For embedding: [`Mesher`] runs the whole pipeline with fixed options on a chosen thread
//! pool, keeping its working buffers from one board to the next ([`Mesher::mesh_into`] reuses
//! a [`Mesh`]'s too), [`LayoutBuilder`] makes layouts from integer rings without GeoJSON (validated exactly
//! as GeoJSON is), and [`Mesh::locate`] / [`Mesh::locator`] find the triangle under a point.
//! The C ABI (`src/capi/mortonmesh.h`, `libmortonmesh.a` / `.so`) and the Python package
//! (`pip install .`, feature `python`) are thin wrappers around these; see the README.
#![deny(missing_docs)]
#![deny(unsafe_code)]

// The C ABI needs raw pointers; each unsafe block there says why it is sound.
#[allow(unsafe_code)]
mod capi;
mod error;
mod io;
mod key;
mod layout;
mod mesh;
mod mesher;
// Huge pages for large buffers: one madvise call.
mod pages;
pub mod pointer;
// The Python extension (feature `python`); numpy views of the mesh need raw pointers.
#[cfg(feature = "python")]
#[allow(unsafe_code)]
mod python;
mod slices;
#[cfg(test)]
mod testing;
mod tree;

pub use error::Error;
pub use io::{
    physical_names, write_file_atomically, write_geojson, write_mesh, write_mesh_file, Format,
    SVG_MAX_TRIANGLES,
};
pub use key::{Dir, Key, MAX_LEVEL};
pub use layout::{
    board, board_for_leaves, check_import, import_kicad, import_kicad_unchecked, parse_geojson,
    parse_grid, parse_layout, read_layout, validate_layout, Edge, Feature, ImportReport,
    InputError, InputErrorKind, KicadImport, KicadOptions, LayerReport, Layout, LayoutBuilder,
    Point, Polygon, Rings, Site, MAX_CELLS, MAX_COMPONENTS,
};
pub use mesh::locate::Locator;
pub use mesh::{Mesh, MeshRecords, MeshStats, MeshTimes, BORDER_TAG};
pub use mesher::{output_format, Mesher, MesherError, MesherOptions, Threads, MAX_PERIMETER};
pub use tree::{Balance, BalanceStats, LinearTree, PointTree, SideNeighbours};
