//! What a board layout is, how it is read and how it is checked (SPEC, "Input file" and "Bad
//! input"), and the PCB-like generator that makes layouts for tests and benchmarks.
//!
//! [`parse_layout`] and [`read_layout`] turn a GeoJSON document into a [`Layout`] and
//! check every rule of the specification; [`validate_layout`] runs the geometric rules (simple
//! rings, holes inside their outer ring and apart, components pairwise disjoint) on a layout
//! built some other way. Every violation is an [`InputError`] whose [`InputErrorKind`] says
//! which rule was broken and whose message says where.

mod builder;
mod check;
mod domain;
mod error;
mod generate;
mod geojson;
pub(crate) mod geom;
mod kicad;

pub use builder::{LayoutBuilder, Rings};
pub use check::validate_layout;
pub use error::{InputError, InputErrorKind, Site};
pub use generate::{board, board_for_leaves, MAX_COMPONENTS};
pub use geojson::{parse_geojson, parse_layout, read_layout};
pub use geom::{Edge, Feature, Layout, Point, Polygon};
pub use kicad::{
    check_import, import_kicad, import_kicad_unchecked, parse_grid, ImportReport, KicadImport,
    KicadOptions, LayerReport, MAX_CELLS,
};
