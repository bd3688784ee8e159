//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in the library, each with what it concerns.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The domain is deeper than the key type can express.
    #[error("domain 2^{size_log2} is deeper than the deepest supported level {max}")]
    DomainTooDeep {
        /// Requested D (U = 2^D).
        size_log2: u32,
        /// [`crate::MAX_LEVEL`].
        max: u32,
    },
    /// A ring breaks a geometric rule checked when a layout is made.
    #[error("feature {feature}, polygon {polygon}, ring {ring}: {what}")]
    Geometry {
        /// Feature index (0-based).
        feature: usize,
        /// Polygon index within the feature.
        polygon: usize,
        /// Ring index within the polygon (0 = outer).
        ring: usize,
        /// The rule broken, with the position.
        what: String,
    },
    /// A ring of the mesh domain breaks a geometric rule checked when a layout is made.
    #[error("domain, polygon {polygon}, ring {ring}: {what}")]
    DomainGeometry {
        /// Polygon index within the domain.
        polygon: usize,
        /// Ring index within the polygon (0 = outer).
        ring: usize,
        /// The rule broken, with the position.
        what: String,
    },
    /// A point is not a finite number inside Q.
    #[error("point {index} ({x}, {y}) is not inside [0, {size}]²")]
    PointOutside {
        /// Index of the point.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
        /// U.
        size: f64,
    },
    /// Two points fall in the same finest quadrant, so no quadtree can separate them.
    #[error("points {a} and {b} are equal or closer than the deepest level can separate")]
    InseparablePoints {
        /// Index of one point.
        a: usize,
        /// Index of the other.
        b: usize,
    },
    /// A mesh breaks one of the properties [`crate::Mesh::validate`] checks.
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A key array is not a linear quadtree.
    #[error("not a linear quadtree: {0}")]
    InvalidTree(String),
    /// Writing a mesh to a stream failed.
    #[error("write failed: {message}")]
    Write {
        /// The kind of the underlying I/O error.
        kind: std::io::ErrorKind,
        /// Its message.
        message: String,
    },
    /// Creating, writing, syncing or renaming an output file failed; the target was left as
    /// it was and no temporary file remains.
    #[error("cannot write {}: {message}", .path.display())]
    WriteFile {
        /// The file that was to be written.
        path: std::path::PathBuf,
        /// The kind of the underlying I/O error.
        kind: std::io::ErrorKind,
        /// Its message.
        message: String,
    },
    /// A file name's extension names no output format.
    #[error("cannot tell the output format of {}: expected .msh, .vtu or .svg", .path.display())]
    UnknownFormat {
        /// The file name.
        path: std::path::PathBuf,
    },
    /// A value of the mesh does not fit the output format.
    #[error("{format}: {what}")]
    FormatLimit {
        /// The format.
        format: &'static str,
        /// What does not fit.
        what: String,
    },
}
