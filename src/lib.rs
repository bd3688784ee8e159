//! # mortonmesh
//!
//! Quadtree mesh generation for board layouts (de Berg et al., *Computational Geometry*,
//! ch. 14) on a **linear Morton-code quadtree**: the leaves are a sorted array of 64-bit keys,
//! neighbours come from key arithmetic plus binary search, and 2:1 balance is a parallel ripple
//! over the key array. The textbook pointer quadtree ([`pointer`]) stands beside it as the test
//! oracle and the benchmark baseline.
//!
//! ```
//! use mortonmesh::{Balance, Feature, Layout, LinearTree, Polygon};
//!
//! // A 16 × 16 board with one pad.
//! let pad = Feature { name: "pad".into(), material: 1, polygons: vec![Polygon::rect(3, 3, 7, 5)] };
//! let layout = Layout::new(4, vec![pad])?;
//!
//! let tree = LinearTree::from_layout(&layout);   // split where the boundary is
//! let balanced = tree.balance(Balance::Edge);     // 2:1 across every side
//! assert!(balanced.is_balanced(Balance::Edge));
//! assert!(balanced.len() >= tree.len());
//! # Ok::<(), mortonmesh::Error>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod balance;
mod boundary;
mod build;
mod error;
mod generate;
mod geom;
mod input;
mod io;
mod key;
mod mesh;
pub mod pointer;
mod pointer_mesh;
mod tree;
mod validate;

pub use balance::{Balance, BalanceStats};
pub use build::PointTree;
pub use error::Error;
pub use generate::{board, board_for_leaves, MAX_COMPONENTS};
pub use geom::{Edge, Feature, Layout, Point, Polygon};
pub use input::{
    parse_geojson, parse_layout, read_layout, validate_layout, InputError, InputErrorKind, Site,
};
pub use io::{
    physical_names, write_file_atomically, write_geojson, write_mesh, write_mesh_file, Format,
    SVG_MAX_TRIANGLES,
};
pub use key::{Dir, Key, MAX_LEVEL};
pub use mesh::{Mesh, BORDER_TAG};
pub use tree::{LinearTree, SideNeighbours};
pub use validate::MeshStats;
