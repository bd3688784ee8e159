//! KiCad primitives as exact-enough float shapes: rings of points in millimetres, in the
//! file's coordinates (y down), curves tessellated finely (the chord error is a small fraction
//! of a grid unit, so the staircase that follows is the only approximation that matters).
//!
//! A [`Shape`] is a set of rings filled by the even-odd rule (a ring inside another is a hole);
//! an item made of several shapes (a thick arc: one stadium per chord) is their union.

use std::f64::consts::PI;

/// A point in millimetres, KiCad coordinates (y down).
pub(crate) type P = [f64; 2];

/// Rings filled by the even-odd rule.
pub(crate) type Shape = Vec<Vec<P>>;

/// At most this many chords per full turn (a safety bound; 25 µm grids need far fewer).
const MAX_CHORDS: f64 = 4096.0;

/// Chords for a sweep of `sweep` radians at radius `r` so the sagitta stays below `tol`.
pub(crate) fn chords(r: f64, sweep: f64, tol: f64) -> usize {
    let full = if r <= tol || !r.is_finite() {
        8.0
    } else {
        (PI / (1.0 - tol / r).clamp(-1.0, 1.0).acos()).clamp(8.0, MAX_CHORDS)
    };
    // A sweep of more than a full turn draws nothing more.
    let turns = (sweep.abs() / (2.0 * PI)).min(1.0);
    ((full * turns).ceil() as usize).max(1)
}

/// An arc: centre, radius, start angle and signed sweep (radians, in the file's axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Arc {
    pub(crate) c: P,
    pub(crate) r: f64,
    pub(crate) a0: f64,
    pub(crate) sweep: f64,
}

impl Arc {
    /// KiCad 6+: the arc through `start`, `mid` and `end`; `None` if they are collinear.
    pub(crate) fn three(start: P, mid: P, end: P) -> Option<Arc> {
        let (ax, ay) = (start[0], start[1]);
        let (bx, by) = (mid[0], mid[1]);
        let (cx, cy) = (end[0], end[1]);
        let d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
        if d.abs() < 1e-12 {
            return None;
        }
        let (a2, b2, c2) = (ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy);
        let ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d;
        let uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d;
        let c = [ux, uy];
        let ang = |p: P| (p[1] - uy).atan2(p[0] - ux);
        let a0 = ang(start);
        let norm = |a: f64| a.rem_euclid(2.0 * PI);
        let mut s = norm(ang(end) - a0);
        if s == 0.0 {
            s = 2.0 * PI;
        }
        let sweep = if norm(ang(mid) - a0) < s {
            s
        } else {
            s - 2.0 * PI
        };
        let r = ((ax - ux).powi(2) + (ay - uy).powi(2)).sqrt();
        Some(Arc { c, r, a0, sweep })
    }

    /// KiCad 4/5: centre, start point and sweep in degrees (positive turns from +x towards +y
    /// of the file's axes, i.e. clockwise on screen).
    pub(crate) fn centre_angle(c: P, start: P, degrees: f64) -> Arc {
        let (dx, dy) = (start[0] - c[0], start[1] - c[1]);
        Arc {
            c,
            r: (dx * dx + dy * dy).sqrt(),
            a0: dy.atan2(dx),
            sweep: degrees.to_radians().clamp(-2.0 * PI, 2.0 * PI),
        }
    }

    /// The point at parameter `t` in `[0, 1]`.
    pub(crate) fn at(&self, t: f64) -> P {
        let a = self.a0 + t * self.sweep;
        [self.c[0] + self.r * a.cos(), self.c[1] + self.r * a.sin()]
    }

    /// Points along the arc, both ends included, chord error below `tol`.
    pub(crate) fn points(&self, tol: f64) -> Vec<P> {
        let n = chords(self.r, self.sweep, tol);
        (0..=n).map(|k| self.at(k as f64 / n as f64)).collect()
    }

    /// The exact bounding box `[xmin, ymin, xmax, ymax]` (ends and axis extremes swept).
    pub(crate) fn bbox(&self) -> [f64; 4] {
        let mut b = bbox_of(&[self.at(0.0), self.at(1.0)]);
        let (lo, hi) = if self.sweep >= 0.0 {
            (self.a0, self.a0 + self.sweep)
        } else {
            (self.a0 + self.sweep, self.a0)
        };
        let mut k = (lo / (PI / 2.0)).ceil();
        while k * PI / 2.0 <= hi {
            let a = k * PI / 2.0;
            grow(
                &mut b,
                [self.c[0] + self.r * a.cos(), self.c[1] + self.r * a.sin()],
            );
            k += 1.0;
        }
        b
    }
}

/// A cubic Bézier curve by its four control points, as a polyline within about `tol`.
pub(crate) fn bezier(c: [P; 4], tol: f64) -> Vec<P> {
    // The flattening error of n chords is about (control polygon)² / (8 n²) · curvature;
    // √(L / tol) chords keep it below tol for curves of a board's sizes.
    let len: f64 = c
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let n = (2.0 * (len / tol.max(1e-9)).sqrt())
        .ceil()
        .clamp(8.0, 1024.0) as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let u = 1.0 - t;
            let (w0, w1, w2, w3) = (u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
            [
                w0 * c[0][0] + w1 * c[1][0] + w2 * c[2][0] + w3 * c[3][0],
                w0 * c[0][1] + w1 * c[1][1] + w2 * c[2][1] + w3 * c[3][1],
            ]
        })
        .collect()
}

/// The bounding box of points (`[inf, inf, -inf, -inf]` if none).
pub(crate) fn bbox_of(pts: &[P]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for &p in pts {
        grow(&mut b, p);
    }
    b
}

/// Grows a bounding box to hold `p`.
pub(crate) fn grow(b: &mut [f64; 4], p: P) {
    b[0] = b[0].min(p[0]);
    b[1] = b[1].min(p[1]);
    b[2] = b[2].max(p[0]);
    b[3] = b[3].max(p[1]);
}

/// A circle of radius `r` about `c` (a polygon inscribed within `tol`).
pub(crate) fn circle(c: P, r: f64, tol: f64) -> Vec<P> {
    let n = chords(r, 2.0 * PI, tol).max(8);
    (0..n)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

/// The stadium of a segment `a`–`b` stroked with width `w` (a disc if `a == b`).
pub(crate) fn stadium(a: P, b: P, w: f64, tol: f64) -> Vec<P> {
    let r = w / 2.0;
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if len < 1e-9 {
        return circle(a, r, tol);
    }
    let base = dy.atan2(dx);
    let n = chords(r, PI, tol).max(4);
    let mut out = Vec::with_capacity(2 * n + 2);
    for (centre, start) in [(b, base - PI / 2.0), (a, base + PI / 2.0)] {
        for k in 0..=n {
            let t = start + PI * k as f64 / n as f64;
            out.push([centre[0] + r * t.cos(), centre[1] + r * t.sin()]);
        }
    }
    out
}

/// A polyline stroked with width `w`: one stadium per segment (their union is the stroke).
pub(crate) fn stroke(pts: &[P], closed: bool, w: f64, tol: f64) -> Vec<Shape> {
    if w <= 0.0 || pts.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<Shape> = pts
        .windows(2)
        .map(|s| vec![stadium(s[0], s[1], w, tol)])
        .collect();
    if closed && pts.len() > 2 {
        if let (Some(&f), Some(&l)) = (pts.first(), pts.last()) {
            out.push(vec![stadium(l, f, w, tol)]);
        }
    }
    if pts.len() == 1 {
        out.push(vec![circle(pts[0], w / 2.0, tol)]);
    }
    out
}

/// Which corners of a rectangle are chamfered, in the pad's own axes (y down as in the file).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Corners {
    pub(crate) top_left: bool,
    pub(crate) top_right: bool,
    pub(crate) bottom_left: bool,
    pub(crate) bottom_right: bool,
}

/// A `w` × `h` rectangle centred on the origin, its corners rounded with radius `r` or, where
/// `chamfered` says, cut at 45° by `chamfer` (both clamped to half the shorter side).
pub(crate) fn rounded_rect(
    w: f64,
    h: f64,
    r: f64,
    chamfer: f64,
    chamfered: Corners,
    tol: f64,
) -> Vec<P> {
    let (hw, hh) = (w / 2.0, h / 2.0);
    let m = hw.min(hh);
    let r = r.clamp(0.0, m);
    let ch = chamfer.clamp(0.0, m);
    // Corners counter-clockwise in the file's axes (y down): bottom-right, ... with the angle
    // at which each corner's arc starts.
    let corners = [
        ([hw, hh], 0.0, chamfered.bottom_right),
        ([-hw, hh], PI / 2.0, chamfered.bottom_left),
        ([-hw, -hh], PI, chamfered.top_left),
        ([hw, -hh], 1.5 * PI, chamfered.top_right),
    ];
    let mut out = Vec::new();
    for (k, &(p, a0, cut)) in corners.iter().enumerate() {
        let (sx, sy) = (p[0].signum(), p[1].signum());
        if cut && ch > 0.0 {
            // The side arriving from the previous corner ends `ch` before this one.
            let (before, after) = if k % 2 == 0 {
                ([p[0], p[1] - sy * ch], [p[0] - sx * ch, p[1]])
            } else {
                ([p[0] - sx * ch, p[1]], [p[0], p[1] - sy * ch])
            };
            out.push(before);
            out.push(after);
        } else if r > 0.0 {
            let c = [p[0] - sx * r, p[1] - sy * r];
            let n = chords(r, PI / 2.0, tol);
            for i in 0..=n {
                let a = a0 + PI / 2.0 * i as f64 / n as f64;
                out.push([c[0] + r * a.cos(), c[1] + r * a.sin()]);
            }
        } else {
            out.push(p);
        }
    }
    out
}

/// KiCad's trapezoid pad: a `w` × `h` rectangle whose sides are tilted by `delta` (`rect_delta`).
pub(crate) fn trapezoid(w: f64, h: f64, delta: P) -> Vec<P> {
    let (hx, hy) = (w / 2.0, h / 2.0);
    // As KiCad does, a delta may not fold the trapezoid over.
    let (dx, dy) = (
        (delta[0] / 2.0).clamp(-hy, hy),
        (delta[1] / 2.0).clamp(-hx, hx),
    );
    vec![
        [-hx - dy, hy + dx],
        [hx + dy, hy - dx],
        [hx - dy, -hy + dx],
        [-hx + dy, -hy - dx],
    ]
}

/// KiCad's oval pad: a stadium along the longer side.
pub(crate) fn oval(w: f64, h: f64, tol: f64) -> Vec<P> {
    if w >= h {
        let d = (w - h) / 2.0;
        stadium([-d, 0.0], [d, 0.0], h, tol)
    } else {
        let d = (h - w) / 2.0;
        stadium([0.0, -d], [0.0, d], w, tol)
    }
}

/// Rotates by `degrees` counter-clockwise *on screen* (KiCad's convention: with y down,
/// +90° takes +x to −y) and then moves by `to`.
pub(crate) fn place(p: P, to: P, degrees: f64) -> P {
    let (s, c) = degrees.to_radians().sin_cos();
    [to[0] + p[0] * c + p[1] * s, to[1] - p[0] * s + p[1] * c]
}

/// [`place`] applied to every point of a shape.
pub(crate) fn place_shape(shape: &mut Shape, to: P, degrees: f64) {
    for ring in shape.iter_mut() {
        for p in ring.iter_mut() {
            *p = place(*p, to, degrees);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: P, b: P) -> bool {
        (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9
    }

    #[test]
    fn three_point_arcs_and_their_boxes() {
        let a = Arc::three([1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]).unwrap();
        assert!(close(a.c, [0.0, 0.0]) && (a.r - 1.0).abs() < 1e-12);
        assert!((a.sweep - PI).abs() < 1e-12);
        let b = a.bbox();
        assert!((b[3] - 1.0).abs() < 1e-12 && (b[1]).abs() < 1e-12);
        let a = Arc::three([1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]).unwrap();
        assert!((a.sweep + PI).abs() < 1e-12);
        assert!((a.bbox()[1] + 1.0).abs() < 1e-12);
        assert!(Arc::three([0.0, 0.0], [1.0, 1.0], [2.0, 2.0]).is_none());
    }

    #[test]
    fn rotation_is_counter_clockwise_on_screen() {
        assert!(close(place([1.0, 0.0], [0.0, 0.0], 90.0), [0.0, -1.0]));
        assert!(close(place([1.0, 0.0], [5.0, 5.0], 180.0), [4.0, 5.0]));
    }

    #[test]
    fn chamfers_cut_corners() {
        let all = Corners {
            top_left: true,
            top_right: true,
            bottom_left: true,
            bottom_right: true,
        };
        let r = rounded_rect(4.0, 2.0, 0.0, 0.5, all, 0.01);
        assert_eq!(r.len(), 8);
        assert!(r.iter().all(|p| p[0].abs() <= 2.0 && p[1].abs() <= 1.0));
    }
}
