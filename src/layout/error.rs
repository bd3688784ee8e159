//! The input error: which rule was broken, and where.

use std::fmt;
use std::path::{Path, PathBuf};

/// Which rule an input breaks. Every kind is distinct, so callers and tests can match on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum InputErrorKind {
    /// The file could not be read.
    Io,
    /// The text is not JSON (the error has a line and column).
    Json,
    /// The top level is not a JSON object.
    NotAnObject,
    /// The top level's `type` is missing or is not `"FeatureCollection"`.
    NotAFeatureCollection,
    /// The top level has no `size`.
    SizeMissing,
    /// `size` is not a number, or not an integer.
    SizeNotInteger,
    /// `size` is an integer but not a power of two (at least 1).
    SizeNotPowerOfTwo,
    /// `size` is a power of two deeper than [`crate::MAX_LEVEL`] allows.
    SizeTooDeep,
    /// The top level has no `features`.
    FeaturesMissing,
    /// `features` is not an array.
    FeaturesNotArray,
    /// A feature is not a JSON object.
    FeatureNotObject,
    /// A feature's `type` is missing or is not `"Feature"`.
    NotAFeature,
    /// A feature's `properties` is neither an object nor null.
    PropertiesNotObject,
    /// `properties.name` is neither a string nor null.
    NameNotString,
    /// `properties.material` is not an integer in `1..=u32::MAX` (nor null).
    BadMaterial,
    /// A feature has no geometry (or a null one).
    GeometryMissing,
    /// The geometry is not an object of type `Polygon` or `MultiPolygon`.
    UnsupportedGeometry,
    /// `coordinates` is missing, empty or wrongly nested, or holds something not a number.
    CoordinatesMalformed,
    /// A ring has fewer than 4 positions (3 distinct vertices and the closing one).
    RingTooShort,
    /// A ring's last position differs from its first.
    RingNotClosed,
    /// A position has fewer than 2 numbers.
    PositionTooShort,
    /// A position has a third (or further) number: only 2D positions are accepted.
    ExtraCoordinate,
    /// A coordinate is not an integer.
    CoordinateNotInteger,
    /// A coordinate is negative.
    CoordinateNegative,
    /// A coordinate exceeds `size` (however large it is).
    CoordinateTooLarge,
    /// Two consecutive positions of a ring are equal.
    ZeroLengthEdge,
    /// An edge is neither horizontal, vertical nor at 45 degrees.
    NotOctilinear,
    /// A ring is not simple: two of its edges cross, overlap or touch (other than consecutive
    /// edges at their common vertex), or a vertex repeats.
    SelfIntersection,
    /// A hole is not strictly inside its polygon's outer ring (outside it, or touching it).
    HoleNotInside,
    /// Two holes of one polygon overlap, touch, or one lies inside the other.
    HolesOverlap,
    /// The boundaries of two components (polygons, of one feature or of two) cross, overlap
    /// or touch, even at a single point.
    ComponentsIntersect,
    /// One component lies inside another one, not in a hole of it.
    ComponentInside,
    /// The boundary of the mesh domain passes through the interior of a feature: the feature
    /// crosses the board outline (touching it, or running along it, is allowed).
    CrossesDomain,
    /// A feature lies outside the mesh domain (outside the outline, or in a cut-out).
    OutsideDomain,
    /// The file is not UTF-8 text (the message has the byte offset of the first bad byte).
    NotUtf8,
    /// The text is not a KiCad board file (it does not start with `(kicad_pcb`).
    NotKicad,
    /// A KiCad file whose S-expression syntax is broken (the message has the byte offset).
    SexprMalformed,
    /// A KiCad layer asked for is not a copper layer of the board (the message lists them).
    UnknownLayer,
    /// The board has no Edge.Cuts outline.
    NoOutline,
    /// The Edge.Cuts outline is not closed (the message says where the gap is, in mm).
    OutlineNotClosed,
    /// A grid pitch that cannot be read (`25um`, `0.025mm`, `25µm` are good).
    BadGrid,
    /// The board is too large for the grid (too many cells, or deeper than
    /// [`crate::MAX_LEVEL`]): use a coarser grid.
    BoardTooLarge,
    /// The KiCad import produced a layout that breaks an input rule: a bug in the importer.
    ImportInvariant,
}

/// Where in the input something is: a feature, and as far as known its polygon, ring, position
/// and edge. Indices are 0-based as in the file; position `k` of a ring is its `k`-th
/// coordinate pair, edge `k` runs from position `k` to position `k + 1`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Site {
    /// True if the site is in the layout's mesh domain (the top-level `domain` member) rather
    /// than in a feature; `feature` and `name` are then 0 and `None`.
    pub domain: bool,
    /// Index of the feature in `features`.
    pub feature: usize,
    /// Its `properties.name` (empty if it has none), or `None` if not known (not yet read, or
    /// not a string).
    pub name: Option<String>,
    /// Index of the polygon within a MultiPolygon (0 for a Polygon).
    pub polygon: Option<usize>,
    /// Index of the ring within the polygon: 0 is the outer ring, the others are holes.
    pub ring: Option<usize>,
    /// Index of the position within the ring.
    pub position: Option<usize>,
    /// Index of the edge within the ring.
    pub edge: Option<usize>,
}

/// Names longer than this many characters are shortened in messages.
const NAME_CHARS: usize = 60;

impl Site {
    pub(crate) fn feature(feature: usize, name: Option<&str>) -> Site {
        Site {
            feature,
            name: name.map(str::to_owned),
            ..Site::default()
        }
    }

    pub(crate) fn domain() -> Site {
        Site {
            domain: true,
            ..Site::default()
        }
    }

    /// The same site without ring, position and edge: its polygon.
    pub(crate) fn polygon_only(&self) -> Site {
        Site {
            ring: None,
            position: None,
            edge: None,
            ..self.clone()
        }
    }

    pub(crate) fn polygon(&self, polygon: usize) -> Site {
        Site {
            polygon: Some(polygon),
            ..self.clone()
        }
    }

    pub(crate) fn ring(&self, ring: usize) -> Site {
        Site {
            ring: Some(ring),
            ..self.clone()
        }
    }

    pub(crate) fn edge(&self, edge: usize) -> Site {
        Site {
            edge: Some(edge),
            ..self.clone()
        }
    }
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.domain {
            f.write_str("domain")?;
        } else {
            write!(f, "feature {}", self.feature)?;
        }
        if let Some(name) = self.name.as_ref().filter(|_| !self.domain) {
            // Debug quoting escapes control characters, so the message stays on one line.
            if name.chars().count() > NAME_CHARS {
                let short: String = name.chars().take(NAME_CHARS).collect();
                write!(f, " {short:?}...")?;
            } else {
                write!(f, " {name:?}")?;
            }
        }
        if let Some(p) = self.polygon {
            write!(f, ", polygon {p}")?;
        }
        if let Some(r) = self.ring {
            let what = if r == 0 { "outer" } else { "hole" };
            write!(f, ", ring {r} ({what})")?;
        }
        if let Some(p) = self.position {
            write!(f, ", position {p}")?;
        }
        if let Some(e) = self.edge {
            write!(f, ", edge {e}")?;
        }
        Ok(())
    }
}

/// A bad input: the rule broken ([`InputError::kind`]) and a one-line message naming the
/// feature (index and name), polygon, ring, position or edge, and the rule.
///
/// `Display` prints the message, prefixed with `FILE: ` when [`InputError::file`] is set
/// ([`crate::read_layout`] sets it; otherwise see [`InputError::with_file`]). The error is one
/// pointer wide, so results that carry it stay small.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    pub(crate) inner: Box<Inner>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Inner {
    pub(crate) kind: InputErrorKind,
    pub(crate) file: Option<PathBuf>,
    pub(crate) site: Option<Site>,
    pub(crate) other: Option<Site>,
    pub(crate) line_column: Option<(usize, usize)>,
    pub(crate) message: String,
}

impl InputError {
    /// An error not tied to a feature.
    pub(crate) fn new(kind: InputErrorKind, message: String) -> InputError {
        InputError {
            inner: Box::new(Inner {
                kind,
                file: None,
                site: None,
                other: None,
                line_column: None,
                message,
            }),
        }
    }

    /// An error at `site`: the message is `"{site}: {detail}"`.
    pub(crate) fn at(kind: InputErrorKind, site: &Site, detail: impl fmt::Display) -> InputError {
        let mut e = InputError::new(kind, format!("{site}: {detail}"));
        e.inner.site = Some(site.clone());
        e
    }

    /// An error about two sites; `message` should name both.
    pub(crate) fn pair(
        kind: InputErrorKind,
        site: &Site,
        other: &Site,
        message: String,
    ) -> InputError {
        let mut e = InputError::new(kind, message);
        e.inner.site = Some(site.clone());
        e.inner.other = Some(other.clone());
        e
    }

    /// The error for bytes that are not UTF-8: [`InputErrorKind::NotUtf8`], with the byte
    /// offset of the first bad byte.
    ///
    /// ```
    /// let bytes = b"{\"a\": \xff}".to_vec();
    /// let e = mortonmesh::InputError::from_utf8(&String::from_utf8(bytes).unwrap_err());
    /// assert_eq!(e.kind(), mortonmesh::InputErrorKind::NotUtf8);
    /// assert!(e.message().contains("byte 6"));
    /// ```
    pub fn from_utf8(e: &std::string::FromUtf8Error) -> InputError {
        let at = e.utf8_error().valid_up_to();
        InputError::new(
            InputErrorKind::NotUtf8,
            format!("the file is not UTF-8 text: invalid byte at byte {at} (0-based)"),
        )
    }

    /// The same error, said to come from `path` (printed as a prefix by `Display`).
    pub fn with_file(mut self, path: impl Into<PathBuf>) -> InputError {
        self.inner.file = Some(path.into());
        self
    }

    /// The rule broken.
    pub fn kind(&self) -> InputErrorKind {
        self.inner.kind
    }

    /// The file the input came from, if known.
    pub fn file(&self) -> Option<&Path> {
        self.inner.file.as_deref()
    }

    /// Where the problem is, if it concerns a feature. For errors about two edges, rings or
    /// components, the first of them in input order.
    pub fn site(&self) -> Option<&Site> {
        self.inner.site.as_ref()
    }

    /// The other party, for errors that concern two edges, rings or components.
    pub fn other(&self) -> Option<&Site> {
        self.inner.other.as_ref()
    }

    /// For JSON syntax errors: the 1-based line and column.
    pub fn line_column(&self) -> Option<(usize, usize)> {
        self.inner.line_column
    }

    /// The message, without the file name.
    pub fn message(&self) -> &str {
        &self.inner.message
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.inner.file {
            write!(f, "{}: ", file.display())?;
        }
        f.write_str(&self.inner.message)
    }
}

impl std::error::Error for InputError {}
