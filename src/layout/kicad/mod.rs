//! KiCad boards (SPEC, "KiCad boards (import)"): a `.kicad_pcb` file (KiCad 4 to 10) and copper
//! layers become validated layouts, the board outline their mesh domain.
//!
//! The parts: [`sexpr`] reads the S-expression; [`board`] is the file model (copper items as
//! float shapes, [`pads`] the pads, [`shapes`] the primitives); [`outline`] chains Edge.Cuts
//! into rings; [`octilinear`] turns float shapes into octilinear integer pieces on a
//! quarter-cell lattice (exact integer booleans), [`repair`] makes every lattice point clean
//! (merging nets that touch, filling pinches) and [`trace`] turns the pieces into rings;
//! [`report`] is what the import tells.
//!
//! The outline's lattice (its pieces, repaired and traced into the domain) and the layers'
//! painting need nothing of each other, so they run side by side, and the layers in parallel;
//! each layer is then clipped to the outline, repaired, traced and validated. The result does
//! not depend on the number of threads: union-find joins only merge, so the groups they reach
//! are the same in any order, and every layer is painted in the file's order.

mod board;
mod octilinear;
mod outline;
mod pads;
mod repair;
mod report;
mod sexpr;
mod shapes;
#[cfg(test)]
mod tests;
mod trace;

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::error::{InputError, InputErrorKind as K};
use super::geom::{Feature, Layout, Polygon};
use crate::key::MAX_LEVEL;
use octilinear::{Cells, Groups, Raster};
pub use report::{ImportReport, LayerReport};

/// What to import.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KicadOptions {
    /// Copper layers, one layout each (`F.Cu`, `B.Cu`, `In1.Cu`, ...). Empty means `F.Cu`.
    pub layers: Vec<String>,
    /// The grid pitch in nanometres: one unit of the layout (default 25 000, 25 µm).
    pub grid_nm: u64,
    /// Nets to keep (`*` matches any run of characters); empty keeps all. Pads on no net are
    /// named `REF-PAD` and can be matched by that name.
    pub nets: Vec<String>,
}

impl Default for KicadOptions {
    fn default() -> KicadOptions {
        KicadOptions {
            layers: Vec::new(),
            grid_nm: 25_000,
            nets: Vec::new(),
        }
    }
}

/// The result of [`import_kicad`]: one validated layout per requested layer (each with the
/// board outline as its domain), and what the import did.
#[derive(Clone, Debug)]
pub struct KicadImport {
    /// `(layer name, layout)` in the order asked for.
    pub layers: Vec<(String, Layout)>,
    /// Counts and decisions, for the summary on stderr (`Display`).
    pub report: ImportReport,
}

/// The most lattice cells an import rasterises (the board's width × height in grid units):
/// a board of 400 mm square on the 25 µm grid. The import needs about 14 bytes a cell at its
/// peak, 4 GB here.
pub const MAX_CELLS: u64 = 1 << 28;

/// Reads a grid pitch: a number and a unit, `nm`, `um` / `µm`, `mm` or `mil`
/// (`"25um"`, `"0.025mm"`, `"25µm"`), into whole nanometres.
///
/// ```
/// use mortonmesh::parse_grid;
/// assert_eq!(parse_grid("25um").unwrap(), 25_000);
/// assert_eq!(parse_grid("0.025mm").unwrap(), 25_000);
/// assert_eq!(parse_grid("25µm").unwrap(), 25_000);
/// assert!(parse_grid("25").is_err() && parse_grid("0mm").is_err());
/// ```
pub fn parse_grid(s: &str) -> Result<u64, InputError> {
    let t = s.trim();
    let bad = |why: &str| InputError::new(K::BadGrid, format!("grid {s:?}: {why}"));
    let units: [(&str, f64); 6] = [
        ("nm", 1.0),
        ("um", 1e3),
        ("µm", 1e3),
        ("μm", 1e3),
        ("mm", 1e6),
        ("mil", 25_400.0),
    ];
    let Some((num, factor)) = units
        .iter()
        .find_map(|&(u, f)| t.strip_suffix(u).map(|n| (n.trim(), f)))
    else {
        return Err(bad(
            "give a unit: nm, um (µm), mm or mil, e.g. 25um or 0.025mm",
        ));
    };
    let v: f64 = num.parse().map_err(|_| bad("not a number"))?;
    let nm = v * factor;
    if !(nm.is_finite() && nm >= 1.0) {
        return Err(bad("the pitch must be at least 1 nm"));
    }
    if (nm - nm.round()).abs() > 1e-6 * nm.max(1.0) {
        return Err(bad("the pitch must be a whole number of nanometres"));
    }
    if nm > 1e9 {
        return Err(bad("the pitch must be at most 1 m"));
    }
    Ok(nm.round() as u64)
}

/// `*` globs: `*` matches any run of characters, everything else itself.
pub(crate) fn glob(pattern: &str, s: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let t: Vec<char> = s.chars().collect();
    let (mut pi, mut ti) = (0, 0);
    let (mut star, mut mark) = (None, 0);
    while ti < t.len() {
        if pi < p.len() && p[pi] != '*' && p[pi] == t[ti] {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ti;
            pi += 1;
        } else if let Some(sp) = star {
            pi = sp + 1;
            mark += 1;
            ti = mark;
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == '*')
}

/// The name of copper on no net that is not a pad.
pub(crate) const NO_NET: &str = "(no net)";

/// Imports the copper `opts.layers` of a KiCad board file (its text) as layouts on the grid
/// `opts.grid_nm` (SPEC, "KiCad boards (import)"): origin at the lower-left corner of the
/// Edge.Cuts bounding box, y up, U the smallest power of two not below the board's width and
/// height, the outline as the domain, one feature per net, every layout validated.
///
/// Errors: [`InputErrorKind::NotKicad`](crate::InputErrorKind::NotKicad),
/// `SexprMalformed` (with the byte offset), `UnknownLayer` (listing the copper layers),
/// `NoOutline`, `OutlineNotClosed` (where, in mm), `BadGrid`, `BoardTooLarge`. Never panics.
///
/// ```
/// use mortonmesh::{import_kicad, validate_layout, KicadOptions};
///
/// // A 2 × 1 mm board with one 0.6 mm square pad on net "GND", on a 100 µm grid.
/// let board = r#"(kicad_pcb (version 20221018)
///   (layers (0 "F.Cu" signal) (31 "B.Cu" signal) (44 "Edge.Cuts" user))
///   (net 0 "") (net 1 "GND")
///   (gr_rect (start 100 100) (end 102 101) (layer "Edge.Cuts") (width 0.1))
///   (footprint "R" (layer "F.Cu") (at 100.5 100.5)
///     (pad "1" smd rect (at 0 0) (size 0.6 0.6) (layers "F.Cu") (net 1 "GND"))))"#;
/// let opts = KicadOptions { grid_nm: 100_000, ..KicadOptions::default() };
/// let import = import_kicad(board, &opts)?;
/// let (layer, layout) = &import.layers[0];
/// assert_eq!(layer, "F.Cu");
/// assert_eq!(layout.size(), 32); // 20 × 10 units
/// assert_eq!(layout.features()[0].name, "GND");
/// assert_eq!(layout.features()[0].polygons[0].rings[0], vec![[2, 2], [8, 2], [8, 8], [2, 8]]);
/// assert_eq!(layout.domain().map(|d| d.len()), Some(1));
/// validate_layout(layout)?;
/// println!("{}", import.report);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn import_kicad(text: &str, opts: &KicadOptions) -> Result<KicadImport, InputError> {
    let import = import_kicad_unchecked(text, opts)?;
    import
        .layers
        .par_iter()
        .try_for_each(|(_, layout)| check_import(layout))?;
    Ok(import)
}

/// [`import_kicad`] without its last step, [`check_import`] on each layout, for a caller that
/// runs that check itself beside other work (the command line runs it beside the build, as it
/// validates GeoJSON). The layouts are valid by construction; the check is there to catch a
/// bug of the import, so do not mesh a layout before it has passed.
///
/// ```
/// use mortonmesh::{check_import, import_kicad_unchecked, KicadOptions};
///
/// let board = std::fs::read_to_string("tests/data/kicad/v10_voltage_divider.kicad_pcb")?;
/// let import = import_kicad_unchecked(&board, &KicadOptions::default())?;
/// let (_, layout) = &import.layers[0];
/// let (checked, tree) = rayon::join(
///     || check_import(layout),
///     || mortonmesh::LinearTree::from_layout(layout),
/// );
/// checked?;
/// assert!(tree.len() > 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn import_kicad_unchecked(text: &str, opts: &KicadOptions) -> Result<KicadImport, InputError> {
    let root = match sexpr::parse(text) {
        Ok(r) => r,
        Err(e) if text.trim_start().starts_with("(kicad_pcb") => {
            return Err(InputError::new(
                K::SexprMalformed,
                format!("malformed KiCad file at byte {}: {}", e.offset, e.what),
            ))
        }
        Err(_) => return Err(not_kicad()),
    };
    if root.head() != Some("kicad_pcb") {
        return Err(not_kicad());
    }
    if opts.grid_nm == 0 {
        return Err(InputError::new(
            K::BadGrid,
            "the grid pitch must be at least 1 nm".into(),
        ));
    }
    let pitch = opts.grid_nm as f64 / 1e6;
    // Chords stay within 1 % of a unit of the true curves.
    let board = board::read(&root, 0.01 * pitch);
    let layers: Vec<String> = if opts.layers.is_empty() {
        vec!["F.Cu".into()]
    } else {
        opts.layers.clone()
    };
    let mut layer_ids = Vec::new();
    for l in &layers {
        match board.copper.iter().position(|c| c == l) {
            Some(i) => layer_ids.push(i),
            None => {
                return Err(InputError::new(
                    K::UnknownLayer,
                    format!(
                    "layer {l:?} is not a copper layer of this board; its copper layers are: {}",
                    board.copper.join(", ")
                ),
                ))
            }
        }
    }
    if board.edges.is_empty() {
        return Err(InputError::new(
            K::NoOutline,
            "the board has no Edge.Cuts outline (lines, arcs, circles, rectangles or polygons \
             on layer Edge.Cuts)"
                .into(),
        ));
    }
    let (rings, bbox) = outline::assemble(&board.edges).map_err(|g| {
        let near = match g.nearest {
            Some((p, d)) => format!(
                "; the nearest free end is at ({:.4}, {:.4}) mm, {:.4} mm away",
                p[0], p[1], d
            ),
            None => String::new(),
        };
        InputError::new(
            K::OutlineNotClosed,
            format!(
                "the Edge.Cuts outline is not closed: a line or arc ends at ({:.4}, {:.4}) mm \
                 and no other one starts within {} mm{near}",
                g.at[0],
                g.at[1],
                outline::JOIN_MM
            ),
        )
    })?;
    let (xmin, ymax) = (bbox[0], bbox[3]);
    let width = (bbox[2] - bbox[0]) / pitch;
    let height = (bbox[3] - bbox[1]) / pitch;
    let cells_w = (width - 1e-6).ceil().max(1.0);
    let cells_h = (height - 1e-6).ceil().max(1.0);
    let cells = cells_w * cells_h;
    if cells.is_nan() || cells > MAX_CELLS as f64 {
        return Err(InputError::new(
            K::BoardTooLarge,
            format!(
                "the board is {width:.0} × {height:.0} grid units, more than {MAX_CELLS} cells: \
                 use a coarser grid"
            ),
        ));
    }
    let (w, h) = (cells_w as usize, cells_h as usize);
    let u = (w.max(h) as u64).next_power_of_two();
    let size_log2 = u.trailing_zeros();
    if size_log2 > MAX_LEVEL {
        return Err(InputError::new(
            K::BoardTooLarge,
            format!("the board needs U = {u}, deeper than the deepest level {MAX_LEVEL}"),
        ));
    }
    let to_units = Units { xmin, ymax, pitch };

    // The domain: the outline's rings filled even-odd (cut-outs are holes).
    let unit_rings = to_units.rings(&rings);
    // The outline's lattice and the layers' painting need nothing of each other: side by side.
    let (outline, painted) = rayon::join(
        || {
            let mut dgroups = Groups::new(1);
            let mut dcells = octilinear::single_net_pieces(&unit_rings, w, h);
            dcells.repair(&mut dgroups, None);
            let traced = dcells.trace(&mut dgroups).map_err(invariant)?;
            let domain: Vec<Polygon> = traced
                .into_iter()
                .map(|(_, rings)| Polygon { rings })
                .collect();
            if domain.is_empty() {
                return Err(InputError::new(
                    K::NoOutline,
                    "the Edge.Cuts outline encloses no cell of the grid: use a finer grid".into(),
                ));
            }
            Ok((dcells.mask, domain))
        },
        || {
            layers
                .par_iter()
                .zip(&layer_ids)
                .map(|(name, &li)| paint_layer(&board, li, name, opts, w, h, to_units))
                .collect::<Vec<_>>()
        },
    );
    let (limit, domain) = outline?;
    let partial = PartialRows::new(&limit, w, h);

    let mut report = ImportReport {
        version: board.version,
        grid_nm: opts.grid_nm,
        board_mm: [bbox[2] - bbox[0], bbox[3] - bbox[1]],
        board_units: [w as u64, h as u64],
        size: u,
        outline_parts: domain.len(),
        layers: Vec::new(),
    };
    let finished: Vec<_> = painted
        .into_par_iter()
        .map(|p| finish_layer(p, &board, &limit, &partial, size_log2, &domain, to_units))
        .collect();
    let mut out = Vec::new();
    for (name, f) in layers.iter().zip(finished) {
        let (layout, lr) = f?;
        report.layers.push(lr);
        out.push((name.clone(), layout));
    }
    Ok(KicadImport {
        layers: out,
        report,
    })
}

fn not_kicad() -> InputError {
    InputError::new(
        K::NotKicad,
        "not a KiCad board file: it does not start with `(kicad_pcb`".into(),
    )
}

/// The last step of [`import_kicad`], for a layout of [`import_kicad_unchecked`]:
/// [`validate_layout`], a failure reported as a bug of the import
/// ([`InputErrorKind::ImportInvariant`](crate::InputErrorKind::ImportInvariant)).
///
/// [`validate_layout`]: crate::validate_layout
pub fn check_import(layout: &Layout) -> Result<(), InputError> {
    super::check::validate_layout(layout).map_err(|e| invariant(e.to_string()))
}

fn invariant(what: String) -> InputError {
    InputError::new(
        K::ImportInvariant,
        format!("KiCad import produced an invalid layout (a bug): {what}"),
    )
}

/// How a shape comes through: exactly (octilinear with integer corners), rounded
/// (octilinear, corners off the grid) or as a staircase (curves, other angles).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Fidelity {
    Exact,
    Rounded,
    Staircase,
}

fn fidelity(shape: &[Vec<[f64; 2]>]) -> Fidelity {
    let eps = 1e-6;
    let mut f = Fidelity::Exact;
    for r in shape {
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            let (dx, dy) = ((b[0] - a[0]).abs(), (b[1] - a[1]).abs());
            if !(dx < eps || dy < eps || (dx - dy).abs() < eps) {
                return Fidelity::Staircase;
            }
            if (a[0] - a[0].round()).abs() > eps || (a[1] - a[1].round()).abs() > eps {
                f = Fidelity::Rounded;
            }
        }
    }
    f
}

/// Board millimetres to lattice units: x from the board's left edge, y up from its bottom
/// edge (KiCad's y points down).
#[derive(Clone, Copy)]
struct Units {
    xmin: f64,
    ymax: f64,
    pitch: f64,
}

impl Units {
    fn rings(&self, rings: &[Vec<[f64; 2]>]) -> Vec<Vec<[f64; 2]>> {
        let unit = |p: &[f64; 2]| {
            [
                (p[0] - self.xmin) / self.pitch,
                (self.ymax - p[1]) / self.pitch,
            ]
        };
        rings.iter().map(|r| r.iter().map(unit).collect()).collect()
    }
}

/// One layer's copper painted and made into pieces, before the outline is known (it runs
/// beside the outline's own lattice).
struct PaintedLayer {
    li: usize,
    lr: LayerReport,
    names: Vec<String>,
    groups: Groups,
    cells: Cells,
    /// Per converted item: its index in the board's items, what painting its shapes did (the
    /// outline comes in [`finish_layer`]), and how it came through.
    items: Vec<(usize, octilinear::Painted, Fidelity)>,
}

/// Paints layer `li`'s copper (the nets `opts` keeps) on a `w` × `h` lattice and makes its
/// pieces; `to_units` maps board millimetres to lattice units.
fn paint_layer(
    board: &board::Board,
    li: usize,
    name: &str,
    opts: &KicadOptions,
    w: usize,
    h: usize,
    to_units: Units,
) -> PaintedLayer {
    let mut lr = LayerReport {
        layer: name.to_owned(),
        ..LayerReport::default()
    };
    for (k, n) in &board.skipped {
        lr.skipped.insert((*k).to_owned(), *n);
    }
    let mut ids: BTreeMap<String, u32> = BTreeMap::new();
    let mut names: Vec<String> = Vec::new();
    let mut left_out: BTreeMap<&str, ()> = BTreeMap::new();
    let mut raster = Raster::new(w, h);
    let mut groups = Groups::new(0);
    let mut items = Vec::new();
    for (ii, item) in board.items.iter().enumerate() {
        if !item.layers.contains(&li) {
            continue;
        }
        let net = if item.net.is_empty() {
            NO_NET
        } else {
            item.net.as_str()
        };
        if !opts.nets.is_empty() && !opts.nets.iter().any(|p| glob(p, net)) {
            lr.left_out_shapes += 1;
            left_out.insert(net, ());
            continue;
        }
        let id = *ids.entry(net.to_owned()).or_insert_with(|| {
            names.push(net.to_owned());
            groups.add()
        });
        let mut total = octilinear::Painted::default();
        let mut how = Fidelity::Exact;
        for s in &item.shapes {
            let us = to_units.rings(s);
            how = how.max(fidelity(&us));
            total.add(raster.paint(&us, id, &mut groups));
        }
        items.push((ii, total, how));
    }
    lr.left_out_nets = left_out.len();
    let cells = raster.pieces(&mut groups);
    PaintedLayer {
        li,
        lr,
        names,
        groups,
        cells,
        items,
    }
}

/// Per lattice row, the runs of cells not wholly inside the outline: an item whose cells miss
/// them has no quarter outside it.
struct PartialRows {
    start: Vec<usize>,
    runs: Vec<(usize, usize)>,
}

impl PartialRows {
    fn new(limit: &[u8], w: usize, h: usize) -> PartialRows {
        let mut start = Vec::with_capacity(h + 1);
        let mut runs = Vec::new();
        for row in limit.chunks(w.max(1)).take(h) {
            start.push(runs.len());
            let mut i = octilinear::skip_bytes(row, 0, octilinear::FULL);
            while i < row.len() {
                let a = i;
                while i < row.len() && row[i] != octilinear::FULL {
                    i += 1;
                }
                runs.push((a, i));
                i = octilinear::skip_bytes(row, i, octilinear::FULL);
            }
        }
        start.push(runs.len());
        PartialRows { start, runs }
    }

    /// True if a cell of `[x0, x1, y0, y1]` (inclusive) is not wholly inside the outline.
    fn any_in(&self, b: [usize; 4]) -> bool {
        (b[2]..=b[3]).any(|j| {
            let rs = &self.runs[self.start[j]..self.start[j + 1]];
            let k = rs.partition_point(|r| r.1 <= b[0]);
            k < rs.len() && rs[k].0 <= b[1]
        })
    }
}

/// The rest of a layer once the outline is known: what reaches outside it is counted and
/// clipped, the lattice repaired and traced, the layout made (validated by [`check_import`]).
fn finish_layer(
    p: PaintedLayer,
    board: &board::Board,
    limit: &[u8],
    partial: &PartialRows,
    size_log2: u32,
    domain: &[Polygon],
    to_units: Units,
) -> Result<(Layout, LayerReport), InputError> {
    let PaintedLayer {
        li,
        mut lr,
        names,
        mut groups,
        mut cells,
        items,
    } = p;
    let (w, h) = (cells.w, cells.h);
    for &(ii, painted, how) in &items {
        let item = &board.items[ii];
        *lr.shapes_by_kind.entry(item.kind.to_owned()).or_default() += 1;
        match how {
            Fidelity::Exact => {}
            Fidelity::Rounded => lr.rounded += 1,
            Fidelity::Staircase => lr.approximated += 1,
        }
        // Only an item near the outline's boundary can have quarters outside it.
        let outside = painted.past
            || painted.cells.is_some_and(|b| partial.any_in(b))
                && item
                    .shapes
                    .iter()
                    .any(|s| octilinear::reaches_outside(&to_units.rings(s), w, h, limit));
        if outside {
            lr.clipped += 1;
        } else if painted.quarters == 0 {
            lr.dropped += 1;
        }
    }
    for (l, net) in &board.unfilled {
        if *l == li {
            lr.unfilled_zones.push(if net.is_empty() {
                NO_NET.into()
            } else {
                net.clone()
            });
        }
    }
    cells.clip(limit);
    let rep = cells.repair(&mut groups, Some(limit));
    lr.pinches_filled = rep.filled;
    lr.pinches_removed = rep.removed;
    let comps = cells.trace(&mut groups).map_err(invariant)?;
    // One feature per group of nets; a group of several is a merge, named by its members.
    let mut members: BTreeMap<u32, Vec<&str>> = BTreeMap::new();
    for (i, n) in names.iter().enumerate() {
        members.entry(groups.find(i as u32)).or_default().push(n);
    }
    let mut by_group: BTreeMap<u32, Vec<Polygon>> = BTreeMap::new();
    for (g, rings) in comps {
        by_group.entry(g).or_default().push(Polygon { rings });
    }
    let mut features: Vec<Feature> = Vec::new();
    for (g, polygons) in by_group {
        let mut m = members.get(&g).cloned().unwrap_or_default();
        m.sort_unstable();
        let fname = m.join("+");
        if m.len() > 1 {
            lr.merged.push(fname.clone());
        }
        features.push(Feature {
            name: fname,
            material: 1,
            polygons,
        });
    }
    features.sort_by(|a, b| a.name.cmp(&b.name));
    lr.features = features.len();
    lr.polygons = features.iter().map(|f| f.polygons.len()).sum();
    let layout = Layout::new(size_log2, features)
        .and_then(|l| l.with_domain(domain.to_vec()))
        .map_err(|e| invariant(e.to_string()))?;
    lr.edges = layout.edge_count();
    Ok((layout, lr))
}
