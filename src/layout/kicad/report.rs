//! What an import did: the numbers behind the summary on stderr.

use std::collections::BTreeMap;
use std::fmt;

/// What [`crate::import_kicad`] did, board-wide and per layer. `Display` gives the summary
/// the command line prints on stderr.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct ImportReport {
    /// The file's `(version N)` (4 for KiCad 4, 2021xxxx and later for KiCad 6+).
    pub version: u64,
    /// The grid pitch in nanometres (one unit).
    pub grid_nm: u64,
    /// The Edge.Cuts bounding box's width and height in millimetres.
    pub board_mm: [f64; 2],
    /// The same in grid units (rounded up).
    pub board_units: [u64; 2],
    /// U, the side of the square the layouts live in.
    pub size: u64,
    /// Polygons of the domain (separate outlines).
    pub outline_parts: usize,
    /// One report per imported layer.
    pub layers: Vec<LayerReport>,
}

/// What the import did on one copper layer.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct LayerReport {
    /// The layer's name.
    pub layer: String,
    /// Features written (one per net, or per group of merged nets).
    pub features: usize,
    /// Their polygons.
    pub polygons: usize,
    /// Their edges.
    pub edges: usize,
    /// Copper shapes converted, by kind (`pad/roundrect`, `track segment`, `via`, ...).
    pub shapes_by_kind: BTreeMap<String, usize>,
    /// Shapes with curves or edges at other angles than multiples of 45°: these became
    /// staircases that hug them.
    pub approximated: usize,
    /// Octilinear shapes whose corners lie off the grid: rounded to it.
    pub rounded: usize,
    /// Shapes too small for the grid: nothing of them is left.
    pub dropped: usize,
    /// Shapes reaching outside the outline, clipped to it.
    pub clipped: usize,
    /// Merged features (names `A+B`): nets whose copper overlaps, or touches after rounding.
    pub merged: Vec<String>,
    /// Shapes left out by the net filter.
    pub left_out_shapes: usize,
    /// Nets left out by the net filter.
    pub left_out_nets: usize,
    /// Nets of zones with no fill on this layer.
    pub unfilled_zones: Vec<String>,
    /// Points where a net touched itself after rounding (a pinch), filled.
    pub pinches_filled: usize,
    /// Pinches at the outline, resolved by removing the smaller side.
    pub pinches_removed: usize,
    /// Items not converted, by kind (text on copper, pads of unknown shape).
    pub skipped: BTreeMap<String, usize>,
}

impl fmt::Display for ImportReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "KiCad board (version {}): {:.3} × {:.3} mm = {} × {} units of {} µm, U = {}, outline of {} part{}",
            self.version,
            self.board_mm[0],
            self.board_mm[1],
            self.board_units[0],
            self.board_units[1],
            self.grid_nm as f64 / 1000.0,
            self.size,
            self.outline_parts,
            if self.outline_parts == 1 { "" } else { "s" }
        )?;
        for l in &self.layers {
            write!(f, "\n{l}")?;
        }
        Ok(())
    }
}

impl fmt::Display for LayerReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let shapes: usize = self.shapes_by_kind.values().sum();
        write!(
            f,
            "  {}: {} features, {} polygons, {} edges from {} shapes",
            self.layer, self.features, self.polygons, self.edges, shapes
        )?;
        if !self.shapes_by_kind.is_empty() {
            let kinds: Vec<String> = self
                .shapes_by_kind
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            write!(f, " ({})", kinds.join(", "))?;
        }
        write!(
            f,
            "\n    approximated by staircases (curves, other angles): {}; octilinear but rounded to the grid: {}; too small for the grid, dropped: {}; clipped to the outline: {}",
            self.approximated, self.rounded, self.dropped, self.clipped
        )?;
        if self.merged.is_empty() {
            write!(f, "\n    nets merged: none")?;
        } else {
            write!(
                f,
                "\n    nets merged (copper overlapping or touching after rounding): {}",
                self.merged.join(", ")
            )?;
        }
        if self.pinches_filled + self.pinches_removed > 0 {
            write!(
                f,
                "\n    self-touching points repaired: {} filled, {} cut at the outline",
                self.pinches_filled, self.pinches_removed
            )?;
        }
        if self.left_out_shapes > 0 {
            write!(
                f,
                "\n    left out by --net: {} shapes of {} nets (not meshed as copper)",
                self.left_out_shapes, self.left_out_nets
            )?;
        }
        if !self.unfilled_zones.is_empty() {
            write!(
                f,
                "\n    zones without a fill (no copper imported; refill them in KiCad): {}",
                self.unfilled_zones.join(", ")
            )?;
        }
        if !self.skipped.is_empty() {
            let kinds: Vec<String> = self
                .skipped
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            write!(f, "\n    not converted: {}", kinds.join(", "))?;
        }
        Ok(())
    }
}
