//! The board file model: the copper layers, the nets, and every copper item (pads, tracks,
//! vias, zone fills, graphics of the board and of footprints) as float shapes on the layers
//! it covers, plus the Edge.Cuts items that make the outline. KiCad 4/5 (`module`) and 6–10
//! (`footprint`) syntax.

use std::collections::{BTreeMap, HashMap};

use super::sexpr::Sexpr;
use super::shapes::{self, place, place_shape, Arc, Shape, P};

/// One copper item: its net's name, what it is, the copper layers it lies on (indices into
/// [`Board::copper`]) and its shapes (their union is the copper).
#[derive(Clone, Debug)]
pub(crate) struct Item {
    pub(crate) net: String,
    pub(crate) kind: &'static str,
    pub(crate) layers: Vec<usize>,
    pub(crate) shapes: Vec<Shape>,
}

/// A piece of the Edge.Cuts outline: an open path (a line or an arc) or a closed ring,
/// with its exact bounding box (arcs bounded exactly, centre lines).
#[derive(Clone, Debug)]
pub(crate) struct EdgePiece {
    pub(crate) pts: Vec<P>,
    pub(crate) closed: bool,
    pub(crate) bbox: [f64; 4],
}

/// What the file holds, as far as the import needs it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Board {
    /// `(version N)`.
    pub(crate) version: u64,
    /// Copper layer names in stack order (F.Cu, In1.Cu, ..., B.Cu).
    pub(crate) copper: Vec<String>,
    pub(crate) items: Vec<Item>,
    pub(crate) edges: Vec<EdgePiece>,
    /// Zones with no fill on a layer: (layer index, net name).
    pub(crate) unfilled: Vec<(usize, String)>,
    /// Copper items not converted, by kind (text, pads of unknown shape).
    pub(crate) skipped: BTreeMap<&'static str, usize>,
}

/// Where a footprint is: its position and rotation, and its reference.
#[derive(Clone, Copy)]
pub(super) struct Frame<'a> {
    pub(super) at: P,
    pub(super) angle: f64,
    pub(super) reference: &'a str,
}

const BOARD: Frame<'static> = Frame {
    at: [0.0, 0.0],
    angle: 0.0,
    reference: "",
};

pub(super) fn xy(node: Option<&Sexpr>) -> Option<P> {
    let n = node?;
    Some([n.num(0)?, n.num(1)?])
}

/// The stroke width: `(width w)` or `(stroke (width w))`.
fn width(node: &Sexpr) -> f64 {
    node.child("width")
        .and_then(|w| w.num(0))
        .or_else(|| node.child("stroke")?.child("width")?.num(0))
        .unwrap_or(0.0)
        .max(0.0)
}

/// `(fill solid|yes)` → Some(true), `(fill none|no)` → Some(false), absent → None.
fn fill(node: &Sexpr) -> Option<bool> {
    let f = node.child("fill")?;
    Some(matches!(f.str_arg(0), Some("solid" | "yes" | "true")))
}

/// The points of a `(pts (xy ..) (arc (start) (mid) (end)) ..)` list.
fn pts(node: Option<&Sexpr>, tol: f64) -> Vec<P> {
    let mut out = Vec::new();
    let Some(n) = node else { return out };
    for c in n.args() {
        match c.head() {
            Some("xy") => {
                if let Some(p) = xy(Some(c)) {
                    out.push(p);
                }
            }
            Some("arc") => {
                let (s, m, e) = (xy(c.child("start")), xy(c.child("mid")), xy(c.child("end")));
                if let (Some(s), Some(m), Some(e)) = (s, m, e) {
                    match Arc::three(s, m, e) {
                        Some(a) => out.extend(a.points(tol)),
                        None => out.extend([s, e]),
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// The arc of a `gr_arc` / `fp_arc`: start/mid/end (KiCad 6+) or centre/start/angle (4/5:
/// `(start centre) (end start-point) (angle a)`). A straight "arc" is a line.
fn arc_of(node: &Sexpr) -> Option<Result<Arc, [P; 2]>> {
    let start = xy(node.child("start"))?;
    let end = xy(node.child("end"))?;
    if let Some(mid) = xy(node.child("mid")) {
        return Some(Arc::three(start, mid, end).ok_or([start, end]));
    }
    let angle = node.child("angle")?.num(0)?;
    Some(Ok(Arc::centre_angle(start, end, angle)))
}

/// A graphic primitive (`gr_*`, `fp_*`, or a custom pad's primitive) in its local frame:
/// its kind and copper shapes. `filled_default` is whether a shape with no `(fill)` is filled
/// (pad primitives are; board graphics are not, except polygons).
pub(super) fn graphic(
    node: &Sexpr,
    tol: f64,
    primitive: bool,
) -> Option<(&'static str, Vec<Shape>)> {
    let head = node.head()?;
    let kind = head.trim_start_matches("gr_").trim_start_matches("fp_");
    let w = width(node);
    Some(match kind {
        "line" => {
            let (a, b) = (xy(node.child("start"))?, xy(node.child("end"))?);
            ("graphic line", vec![vec![shapes::stadium(a, b, w, tol)]])
        }
        "arc" => match arc_of(node)? {
            Ok(a) => ("graphic arc", shapes::stroke(&a.points(tol), false, w, tol)),
            Err([a, b]) => ("graphic arc", vec![vec![shapes::stadium(a, b, w, tol)]]),
        },
        "circle" => {
            let c = xy(node.child("center"))?;
            let e = xy(node.child("end"))?;
            let r = ((e[0] - c[0]).powi(2) + (e[1] - c[1]).powi(2)).sqrt();
            let filled = fill(node).unwrap_or(primitive && w == 0.0);
            let shapes = if filled {
                vec![vec![shapes::circle(c, r + w / 2.0, tol)]]
            } else if r > w / 2.0 {
                vec![vec![
                    shapes::circle(c, r + w / 2.0, tol),
                    shapes::circle(c, r - w / 2.0, tol),
                ]]
            } else {
                vec![vec![shapes::circle(c, r + w / 2.0, tol)]]
            };
            ("graphic circle", shapes)
        }
        "rect" => {
            let (a, b) = (xy(node.child("start"))?, xy(node.child("end"))?);
            let ring = vec![a, [b[0], a[1]], b, [a[0], b[1]]];
            let mut s = shapes::stroke(&ring, true, w, tol);
            if fill(node).unwrap_or(primitive) {
                s.push(vec![ring]);
            }
            ("graphic rect", s)
        }
        "curve" => {
            let p = bezier_of(node, tol)?;
            ("graphic curve", shapes::stroke(&p, false, w, tol))
        }
        "poly" => {
            let ring = pts(node.child("pts"), tol);
            if ring.len() < 2 {
                return None;
            }
            let mut s = shapes::stroke(&ring, true, w, tol);
            if fill(node).unwrap_or(true) && ring.len() > 2 {
                s.push(vec![ring]);
            }
            ("graphic poly", s)
        }
        _ => return None,
    })
}

/// A `gr_curve` / `fp_curve`: the cubic Bézier of its four `pts`, tessellated.
fn bezier_of(node: &Sexpr, tol: f64) -> Option<Vec<P>> {
    let p = pts(node.child("pts"), tol);
    let [a, b, c, d] = p.as_slice() else {
        return None;
    };
    Some(shapes::bezier([*a, *b, *c, *d], tol))
}

/// The copper layer indices a layer name or wildcard (`*.Cu`, `F&B.Cu`) stands for.
fn resolve(name: &str, copper: &[String]) -> Vec<usize> {
    match name {
        "*.Cu" => (0..copper.len()).collect(),
        "F&B.Cu" => copper
            .iter()
            .enumerate()
            .filter(|(_, n)| *n == "F.Cu" || *n == "B.Cu")
            .map(|(i, _)| i)
            .collect(),
        _ => copper.iter().position(|n| n == name).into_iter().collect(),
    }
}

/// The copper layers of `(layer X)` or `(layers X Y ..)`.
pub(super) fn layers_of(node: &Sexpr, copper: &[String]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for key in ["layer", "layers"] {
        for l in node.children(key) {
            for a in l.args() {
                if let Some(n) = a.atom() {
                    out.extend(resolve(n, copper));
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Stack order of a copper layer name: F.Cu, In1.Cu .. InN.Cu, B.Cu.
fn stack_rank(name: &str) -> u64 {
    match name {
        "F.Cu" => 0,
        "B.Cu" => u64::MAX,
        n => n
            .strip_prefix("In")
            .and_then(|r| r.strip_suffix(".Cu"))
            .and_then(|d| d.parse::<u64>().ok())
            .map_or(u64::MAX - 1, |d| d.saturating_add(1).min(u64::MAX - 2)),
    }
}

/// The first file version whose zone fills are exact without saying so (KiCad 6's file
/// versions date from 2020; KiCad 5's from 2017–2019, KiCad 4's is 4).
const FIRST_EXACT_FILLS: u64 = 20_200_000;

pub(super) struct Reader<'a> {
    pub(super) board: Board,
    nets: HashMap<i64, String>,
    pub(super) tol: f64,
    _root: &'a Sexpr,
}

impl Reader<'_> {
    /// A net reference: `(net 3)`, `(net 3 "name")` or `(net "name")`.
    pub(super) fn net(&self, node: &Sexpr) -> Option<String> {
        let n = node.child("net")?;
        if let Some(name) = n.str_arg(1) {
            return Some(name.to_owned()).filter(|s| !s.is_empty());
        }
        let a = n.str_arg(0)?;
        match a.parse::<i64>() {
            Ok(id) => self.nets.get(&id).cloned(),
            Err(_) => Some(a.to_owned()),
        }
        .filter(|s| !s.is_empty())
    }

    pub(super) fn push(
        &mut self,
        net: String,
        kind: &'static str,
        layers: Vec<usize>,
        shapes: Vec<Shape>,
    ) {
        if !layers.is_empty() && !shapes.is_empty() {
            self.board.items.push(Item {
                net,
                kind,
                layers,
                shapes,
            });
        }
    }

    pub(super) fn skip(&mut self, kind: &'static str) {
        *self.board.skipped.entry(kind).or_default() += 1;
    }

    /// Text is not imported (SPEC allows it); text on copper is counted as not converted.
    fn text(&mut self, node: &Sexpr) {
        if !layers_of(node, &self.board.copper).is_empty() {
            self.skip("text on copper");
        }
    }

    /// A `gr_*` / `fp_*` item: copper if on a copper layer, outline if on Edge.Cuts.
    fn graphic_item(&mut self, node: &Sexpr, frame: Frame) {
        let on_edge = node
            .child("layer")
            .and_then(|l| l.str_arg(0))
            .is_some_and(|l| l == "Edge.Cuts");
        if on_edge {
            self.edge_item(node, frame);
            return;
        }
        let layers = layers_of(node, &self.board.copper);
        if layers.is_empty() {
            return;
        }
        let Some((kind, mut shapes)) = graphic(node, self.tol, false) else {
            return;
        };
        for s in &mut shapes {
            place_shape(s, frame.at, frame.angle);
        }
        let net = self.net(node).unwrap_or_default();
        self.push(net, kind, layers, shapes);
    }

    /// An Edge.Cuts item, placed on the board.
    fn edge_item(&mut self, node: &Sexpr, frame: Frame) {
        let pl = |p: P| place(p, frame.at, frame.angle);
        let head = node.head().unwrap_or_default();
        let kind = head.trim_start_matches("gr_").trim_start_matches("fp_");
        let piece = match kind {
            "line" => {
                let (Some(a), Some(b)) = (xy(node.child("start")), xy(node.child("end"))) else {
                    return;
                };
                let pts = vec![pl(a), pl(b)];
                EdgePiece {
                    bbox: shapes::bbox_of(&pts),
                    pts,
                    closed: false,
                }
            }
            "arc" => match arc_of(node) {
                Some(Ok(a)) => {
                    let mut a = a;
                    a.c = pl(a.c);
                    // Rotating on screen by +θ turns angles of the file's axes by −θ.
                    a.a0 -= frame.angle.to_radians();
                    EdgePiece {
                        bbox: a.bbox(),
                        pts: a.points(self.tol),
                        closed: false,
                    }
                }
                Some(Err([a, b])) => {
                    let pts = vec![pl(a), pl(b)];
                    EdgePiece {
                        bbox: shapes::bbox_of(&pts),
                        pts,
                        closed: false,
                    }
                }
                None => return,
            },
            "circle" => {
                let (Some(c), Some(e)) = (xy(node.child("center")), xy(node.child("end"))) else {
                    return;
                };
                // The radius in the footprint's frame; placing keeps distances.
                let r = (e[0] - c[0]).hypot(e[1] - c[1]);
                let c = pl(c);
                if r <= 0.0 {
                    return;
                }
                EdgePiece {
                    pts: shapes::circle(c, r, self.tol),
                    closed: true,
                    bbox: [c[0] - r, c[1] - r, c[0] + r, c[1] + r],
                }
            }
            "rect" => {
                let (Some(a), Some(b)) = (xy(node.child("start")), xy(node.child("end"))) else {
                    return;
                };
                let pts: Vec<P> = [a, [b[0], a[1]], b, [a[0], b[1]]]
                    .into_iter()
                    .map(pl)
                    .collect();
                EdgePiece {
                    bbox: shapes::bbox_of(&pts),
                    pts,
                    closed: true,
                }
            }
            "poly" => {
                let pts: Vec<P> = pts(node.child("pts"), self.tol)
                    .into_iter()
                    .map(pl)
                    .collect();
                if pts.len() < 3 {
                    return;
                }
                EdgePiece {
                    bbox: shapes::bbox_of(&pts),
                    pts,
                    closed: true,
                }
            }
            "curve" => {
                let Some(p) = bezier_of(node, self.tol) else {
                    return;
                };
                let pts: Vec<P> = p.into_iter().map(pl).collect();
                EdgePiece {
                    bbox: shapes::bbox_of(&pts),
                    pts,
                    closed: false,
                }
            }
            _ => return,
        };
        self.board.edges.push(piece);
    }

    fn track(&mut self, node: &Sexpr) {
        let layers = layers_of(node, &self.board.copper);
        if layers.is_empty() {
            return;
        }
        let w = width(node);
        let (Some(a), Some(b)) = (xy(node.child("start")), xy(node.child("end"))) else {
            return;
        };
        let net = self.net(node).unwrap_or_default();
        let (kind, shapes) = match (node.head(), xy(node.child("mid"))) {
            (Some("arc"), Some(m)) => match Arc::three(a, m, b) {
                Some(arc) => (
                    "track arc",
                    shapes::stroke(&arc.points(self.tol), false, w, self.tol),
                ),
                None => ("track arc", vec![vec![shapes::stadium(a, b, w, self.tol)]]),
            },
            _ => (
                "track segment",
                vec![vec![shapes::stadium(a, b, w, self.tol)]],
            ),
        };
        self.push(net, kind, layers, shapes);
    }

    fn via(&mut self, node: &Sexpr) {
        let Some(at) = xy(node.child("at")) else {
            return;
        };
        let d = node.child("size").and_then(|s| s.num(0)).unwrap_or(0.0);
        if d <= 0.0 {
            return;
        }
        // A via spans every copper layer between its two end layers.
        let ends = layers_of(node, &self.board.copper);
        let layers: Vec<usize> = match (ends.first(), ends.last()) {
            (Some(&lo), Some(&hi)) => (lo..=hi).collect(),
            _ => return,
        };
        let net = self.net(node).unwrap_or_default();
        let shapes = vec![vec![shapes::circle(at, d / 2.0, self.tol)]];
        self.push(net, "via", layers, shapes);
    }

    fn zone(&mut self, node: &Sexpr) {
        if node.child("keepout").is_some() {
            return;
        }
        let layers = layers_of(node, &self.board.copper);
        let net = self
            .net(node)
            .or_else(|| node.child("net_name")?.str_arg(0).map(str::to_owned))
            .unwrap_or_default();
        // KiCad 5 and older stroke the fill's outline with a pen of min_thickness; KiCad 6
        // says `(filled_areas_thickness no)`, and KiCad 7+ (versions from 2022 on) no longer
        // write the flag because their fills are exact.
        let exact = match node
            .child("filled_areas_thickness")
            .and_then(|t| t.str_arg(0))
        {
            Some(flag) => flag == "no",
            None => self.board.version >= FIRST_EXACT_FILLS,
        };
        let pen = if exact {
            0.0
        } else {
            node.child("min_thickness")
                .and_then(|t| t.num(0))
                .unwrap_or(0.0)
        };
        let mut filled = vec![false; self.board.copper.len()];
        for fp in node.children("filled_polygon") {
            let on = match fp.child("layer") {
                Some(_) => layers_of(fp, &self.board.copper),
                None => layers.clone(),
            };
            let ring = pts(fp.child("pts"), self.tol);
            if ring.len() < 3 || on.is_empty() {
                continue;
            }
            for &l in &on {
                filled[l] = true;
            }
            let mut s = shapes::stroke(&ring, true, pen, self.tol);
            s.push(vec![ring]);
            self.push(net.clone(), "zone fill", on, s);
        }
        for l in layers {
            if !filled[l] {
                self.board.unfilled.push((l, net.clone()));
            }
        }
    }

    fn footprint(&mut self, node: &Sexpr) {
        let at = node.child("at");
        let frame_at = xy(at).unwrap_or([0.0, 0.0]);
        let angle = at.and_then(|a| a.num(2)).unwrap_or(0.0);
        let reference = node
            .children("fp_text")
            .find(|t| t.str_arg(0) == Some("reference"))
            .and_then(|t| t.str_arg(1))
            .or_else(|| {
                node.children("property")
                    .find(|p| p.str_arg(0) == Some("Reference"))
                    .and_then(|p| p.str_arg(1))
            })
            .unwrap_or("?")
            .to_owned();
        let frame = Frame {
            at: frame_at,
            angle,
            reference: &reference,
        };
        for c in node.args() {
            match c.head() {
                Some("pad") => self.pad(c, frame),
                Some("zone") => self.zone(c),
                Some("fp_text" | "fp_text_box") => self.text(c),
                Some(h) if h.starts_with("fp_") => self.graphic_item(c, frame),
                _ => {}
            }
        }
    }
}

/// Reads the board from its S-expression (whose head is already known to be `kicad_pcb`).
/// `tol` is the chord tolerance for curves, in millimetres.
pub(crate) fn read(root: &Sexpr, tol: f64) -> Board {
    let mut board = Board {
        version: root
            .child("version")
            .and_then(|v| v.num(0))
            .map_or(0, |v| v.max(0.0) as u64),
        ..Board::default()
    };
    if let Some(layers) = root.child("layers") {
        for l in layers.args() {
            if let Some(name) = l.str_arg(0) {
                if name.ends_with(".Cu") && name != "*.Cu" {
                    board.copper.push(name.to_owned());
                }
            }
        }
    }
    board.copper.sort_by_key(|n| stack_rank(n));
    board.copper.dedup();
    let mut nets = HashMap::new();
    for n in root.children("net") {
        if let (Some(id), Some(name)) = (n.num(0), n.str_arg(1)) {
            nets.insert(id as i64, name.to_owned());
        }
    }
    let mut r = Reader {
        board,
        nets,
        tol,
        _root: root,
    };
    for c in root.args() {
        match c.head() {
            Some("footprint" | "module") => r.footprint(c),
            Some("segment" | "arc") => r.track(c),
            Some("via") => r.via(c),
            Some("zone") => r.zone(c),
            Some("gr_text" | "gr_text_box") => r.text(c),
            Some(h) if h.starts_with("gr_") => r.graphic_item(c, BOARD),
            _ => {}
        }
    }
    r.board
}
