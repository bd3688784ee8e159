//! Pads: every shape KiCad has (rect, roundrect, chamfered rect, trapezoid, oval, circle,
//! custom with its primitives), placed by the footprint and turned by the pad's own absolute
//! angle, on the copper layers the pad names.

use super::board::{graphic, layers_of, xy, Frame, Reader};
use super::sexpr::Sexpr;
use super::shapes::{self, place, place_shape, Corners, Shape};

impl Reader<'_> {
    pub(super) fn pad(&mut self, node: &Sexpr, frame: Frame) {
        let number = node.str_arg(0).unwrap_or_default();
        let kind_word = node.str_arg(1).unwrap_or_default();
        let shape = node.str_arg(2).unwrap_or_default();
        let layers = layers_of(node, &self.board.copper);
        if layers.is_empty() {
            return;
        }
        let at = node.child("at");
        let local = xy(at).unwrap_or([0.0, 0.0]);
        // The pad's angle is absolute (it includes the footprint's rotation).
        let angle = at.and_then(|a| a.num(2)).unwrap_or(0.0);
        let size = xy(node.child("size")).unwrap_or([0.0, 0.0]);
        let (w, h) = (size[0].max(0.0), size[1].max(0.0));
        let drill = node.child("drill");
        if kind_word == "np_thru_hole" {
            // A non-plated hole is copper only where the pad is larger than the hole.
            let hole = drill
                .and_then(|d| d.args().iter().find_map(|a| a.atom()?.parse::<f64>().ok()))
                .unwrap_or(0.0);
            if w.min(h) <= hole + 1e-9 {
                return;
            }
        }
        let offset = drill
            .and_then(|d| xy(d.child("offset")))
            .unwrap_or([0.0, 0.0]);
        let pos = place(local, frame.at, frame.angle);
        let centre = place(offset, pos, angle);
        let tol = self.tol;
        let m = w.min(h);
        let (kind, mut shapes): (&'static str, Vec<Shape>) = match shape {
            "circle" => (
                "pad/circle",
                vec![vec![shapes::circle([0.0, 0.0], w / 2.0, tol)]],
            ),
            "oval" => ("pad/oval", vec![vec![shapes::oval(w, h, tol)]]),
            "trapezoid" | "trapeze" => {
                let d = xy(node.child("rect_delta")).unwrap_or([0.0, 0.0]);
                ("pad/trapezoid", vec![vec![shapes::trapezoid(w, h, d)]])
            }
            "rect" | "roundrect" => {
                let r = if shape == "roundrect" {
                    node.child("roundrect_rratio")
                        .and_then(|r| r.num(0))
                        .unwrap_or(0.25)
                        * m
                } else {
                    0.0
                };
                let ratio = node
                    .child("chamfer_ratio")
                    .and_then(|r| r.num(0))
                    .unwrap_or(0.0);
                let mut corners = Corners::default();
                if let Some(c) = node.child("chamfer") {
                    corners.top_left = c.has_flag("top_left");
                    corners.top_right = c.has_flag("top_right");
                    corners.bottom_left = c.has_flag("bottom_left");
                    corners.bottom_right = c.has_flag("bottom_right");
                }
                let chamfered = ratio > 0.0 && corners != Corners::default();
                let kind = if chamfered {
                    "pad/chamfered rect"
                } else if r > 0.0 {
                    "pad/roundrect"
                } else {
                    "pad/rect"
                };
                let ring = shapes::rounded_rect(w, h, r, ratio * m, corners, tol);
                (kind, vec![vec![ring]])
            }
            "custom" => {
                let anchor = node
                    .child("options")
                    .and_then(|o| o.child("anchor"))
                    .and_then(|a| a.str_arg(0))
                    .unwrap_or("circle");
                let mut s: Vec<Shape> = vec![vec![if anchor == "rect" {
                    shapes::rounded_rect(w, h, 0.0, 0.0, Corners::default(), tol)
                } else {
                    shapes::circle([0.0, 0.0], w / 2.0, tol)
                }]];
                if let Some(prims) = node.child("primitives") {
                    for p in prims.args() {
                        if let Some((_, more)) = graphic(p, tol, true) {
                            s.extend(more);
                        }
                    }
                }
                ("pad/custom", s)
            }
            _ => {
                self.skip("pad of unknown shape");
                return;
            }
        };
        for s in &mut shapes {
            place_shape(s, centre, angle);
        }
        let net = self
            .net(node)
            .unwrap_or_else(|| format!("{}-{}", frame.reference, number));
        self.push(net, kind, layers, shapes);
    }
}
