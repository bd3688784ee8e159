//! Reading and checking input layouts (SPEC, "Input file" and "Bad input").
//!
//! [`parse_layout`] and [`read_layout`] turn a GeoJSON document into a [`crate::Layout`] and
//! check every rule of the specification; [`validate_layout`] runs the geometric rules (simple
//! rings, holes inside their outer ring and apart, components pairwise disjoint) on a layout
//! built some other way. Every violation is an [`InputError`] whose [`InputErrorKind`] says
//! which rule was broken and whose message says where.

mod check;
mod error;
mod lean;
mod parse;

pub use check::validate_layout;
pub use error::{InputError, InputErrorKind, Site};
pub use parse::{parse_geojson, parse_layout, read_layout};
