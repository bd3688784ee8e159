//! The Edge.Cuts outline: lines and arcs chained into closed rings (end points closer than
//! [`JOIN_MM`] are joined), closed items (circles, rectangles, polygons) taken as they are,
//! and the exact bounding box of all of it (centre lines; arcs bounded exactly).

use std::collections::HashMap;

use super::board::EdgePiece;
use super::shapes::P;

/// End points closer than this (mm) are the same point.
pub(crate) const JOIN_MM: f64 = 0.02;

/// Why the outline cannot be closed: a dangling end and the nearest other free end.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Gap {
    pub(crate) at: P,
    pub(crate) nearest: Option<(P, f64)>,
}

fn dist(a: P, b: P) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The outline's rings (open: the first point is not repeated) and its bounding box
/// `[xmin, ymin, xmax, ymax]` in the file's coordinates.
pub(crate) fn assemble(pieces: &[EdgePiece]) -> Result<(Vec<Vec<P>>, [f64; 4]), Gap> {
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in pieces {
        bbox[0] = bbox[0].min(p.bbox[0]);
        bbox[1] = bbox[1].min(p.bbox[1]);
        bbox[2] = bbox[2].max(p.bbox[2]);
        bbox[3] = bbox[3].max(p.bbox[3]);
    }
    let mut rings: Vec<Vec<P>> = pieces
        .iter()
        .filter(|p| p.closed && p.pts.len() >= 3)
        .map(|p| p.pts.clone())
        .collect();
    let open: Vec<&EdgePiece> = pieces
        .iter()
        .filter(|p| !p.closed && p.pts.len() >= 2)
        .collect();
    // Free ends in buckets of JOIN_MM, so each look-up is O(1) and assembly O(n).
    let key = |p: P| {
        (
            (p[0] / JOIN_MM).floor() as i64,
            (p[1] / JOIN_MM).floor() as i64,
        )
    };
    let mut buckets: HashMap<(i64, i64), Vec<(usize, bool)>> = HashMap::new();
    for (k, p) in open.iter().enumerate() {
        buckets.entry(key(p.pts[0])).or_default().push((k, false));
        buckets
            .entry(key(p.pts[p.pts.len() - 1]))
            .or_default()
            .push((k, true));
    }
    let end_of = |k: usize, rev: bool| {
        let p = &open[k].pts;
        if rev {
            p[p.len() - 1]
        } else {
            p[0]
        }
    };
    let mut used = vec![false; open.len()];
    for s in 0..open.len() {
        if used[s] {
            continue;
        }
        used[s] = true;
        let mut chain: Vec<P> = open[s].pts.clone();
        loop {
            let (first, end) = (chain[0], chain[chain.len() - 1]);
            if chain.len() > 2 && dist(first, end) < JOIN_MM {
                chain.pop();
                break;
            }
            // The nearest free end of another piece within JOIN_MM.
            let (bx, by) = key(end);
            let mut best: Option<(usize, bool, f64)> = None;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for &(k, rev) in buckets.get(&(bx + dx, by + dy)).into_iter().flatten() {
                        let d = dist(end, end_of(k, rev));
                        if !used[k] && d < JOIN_MM && best.is_none_or(|b| d < b.2) {
                            best = Some((k, rev, d));
                        }
                    }
                }
            }
            match best {
                Some((k, rev, _)) => {
                    used[k] = true;
                    let mut more = open[k].pts.clone();
                    if rev {
                        more.reverse();
                    }
                    chain.extend(more.into_iter().skip(1));
                }
                None => {
                    // Say where the nearest free end is (one linear scan, on the way out).
                    let mut nearest: Option<(P, f64)> =
                        (chain.len() > 1).then(|| (first, dist(first, end)));
                    for (k, used) in used.iter().enumerate() {
                        if *used {
                            continue;
                        }
                        for rev in [false, true] {
                            let q = end_of(k, rev);
                            let d = dist(end, q);
                            if nearest.is_none_or(|n| d < n.1) {
                                nearest = Some((q, d));
                            }
                        }
                    }
                    return Err(Gap { at: end, nearest });
                }
            }
        }
        if chain.len() >= 3 {
            rings.push(chain);
        }
    }
    Ok((rings, bbox))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::kicad::shapes::bbox_of;

    fn line(a: P, b: P) -> EdgePiece {
        EdgePiece {
            pts: vec![a, b],
            closed: false,
            bbox: bbox_of(&[a, b]),
        }
    }

    #[test]
    fn lines_in_any_order_and_direction_close() {
        let pieces = [
            line([0.0, 0.0], [10.0, 0.0]),
            line([10.0, 5.0], [0.0, 5.0]),
            line([10.005, 0.0], [10.0, 5.0]),
            line([0.0, 0.0], [0.0, 5.0]),
        ];
        let (rings, bbox) = assemble(&pieces).unwrap();
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].len(), 4);
        assert_eq!(bbox, [0.0, 0.0, 10.005, 5.0]);
    }

    #[test]
    fn a_gap_is_reported_where_it_is() {
        let pieces = [line([0.0, 0.0], [10.0, 0.0]), line([10.0, 1.0], [0.0, 0.0])];
        let g = assemble(&pieces).unwrap_err();
        assert_eq!(g.at, [10.0, 0.0]);
        assert_eq!(g.nearest.map(|n| n.0), Some([10.0, 1.0]));
    }
}
