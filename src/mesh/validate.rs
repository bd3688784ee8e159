//! Checking a mesh against its input, exactly and in O(n log n), and mesh statistics.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::error::Error;
use crate::layout::geom::{signed_area2, steps, Layout};
use crate::mesh::{Mesh, BORDER_TAG};

type P = [i64; 2];

fn bad<T>(what: String) -> Result<T, Error> {
    Err(Error::InvalidMesh(what))
}

/// Counts and shape of a mesh, for reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshStats {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Number of boundary edges (input boundaries and the border of Q).
    pub boundary_edges: usize,
    /// `histogram[k]`: triangles whose shortest side is `2^k` grid units long (axis-parallel
    /// legs) or `2^k·√2` (diagonal legs), by the length of the longest axis-parallel extent.
    pub size_histogram: Vec<usize>,
    /// p(S): total perimeter of the input in unit steps.
    pub perimeter: u64,
    /// triangles / (p(S) · log2 U); bounded by a constant for Theorem 4's O(p(S) log U).
    pub triangles_per_perimeter_log: f64,
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.regions.len()
    }

    fn point(&self, v: u32) -> P {
        let p = self.vertices[v as usize];
        [p[0] as i64, p[1] as i64]
    }

    /// Statistics of the mesh for the layout it was made from.
    pub fn stats(&self, layout: &Layout) -> MeshStats {
        let mut hist: Vec<usize> = Vec::new();
        for t in self.triangles.chunks_exact(3) {
            let ps = [self.point(t[0]), self.point(t[1]), self.point(t[2])];
            let ext = (0..3)
                .map(|i| {
                    let (a, b) = (ps[i], ps[(i + 1) % 3]);
                    (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
                })
                .min()
                .unwrap_or(1)
                .max(1);
            let k = 63 - ext.leading_zeros() as usize;
            if hist.len() <= k {
                hist.resize(k + 1, 0);
            }
            hist[k] += 1;
        }
        let perimeter = layout.perimeter_steps();
        let logu = layout.size_log2().max(1) as f64;
        MeshStats {
            vertices: self.vertices.len(),
            triangles: self.triangle_count(),
            boundary_edges: self.boundary_tags.len(),
            size_histogram: hist,
            perimeter,
            triangles_per_perimeter_log: if perimeter == 0 {
                0.0
            } else {
                self.triangle_count() as f64 / (perimeter as f64 * logu)
            },
        }
    }

    /// Checks every property the construction promises, with integer arithmetic:
    /// indices in range; no duplicate vertices; every triangle counter-clockwise, non-degenerate,
    /// with angles of exactly 45° and 90° and octilinear sides; areas summing to U²; conforming
    /// (each edge in one or two triangles, the once-used ones on the border of Q, no vertex
    /// inside an edge); every input edge a chain of mesh edges; every region tag right (each
    /// triangle beside an input edge on the correct side, equal tags across other edges); the
    /// boundary edges exactly the mesh edges on input edges and on the border of Q.
    pub fn validate(&self, layout: &Layout) -> Result<(), Error> {
        let u = layout.size() as i64;
        let nv = self.vertices.len() as u32;
        if self.size_log2 != layout.size_log2() {
            return bad("mesh and layout domains differ".into());
        }
        if self.triangles.len() != 3 * self.regions.len()
            || self.boundary_edges.len() != 2 * self.boundary_tags.len()
        {
            return bad("buffer lengths disagree".into());
        }
        if let Some(v) = self
            .triangles
            .iter()
            .chain(&self.boundary_edges)
            .find(|&&v| v >= nv)
        {
            return bad(format!("vertex index {v} out of range"));
        }
        if let Some(v) = self
            .vertices
            .iter()
            .find(|p| p[0] as i64 > u || p[1] as i64 > u)
        {
            return bad(format!("vertex {v:?} outside Q"));
        }
        let mut sorted = self.vertices.clone();
        sorted.par_sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return bad(format!("duplicate vertex {:?}", w[0]));
        }

        // Triangles: orientation, angles, octilinear sides, area.
        let area2: Result<i128, Error> = self
            .triangles
            .par_chunks_exact(3)
            .enumerate()
            .map(|(ti, t)| {
                let p = [self.point(t[0]), self.point(t[1]), self.point(t[2])];
                let cross = |a: P, b: P, c: P| {
                    (b[0] - a[0]) as i128 * (c[1] - a[1]) as i128
                        - (b[1] - a[1]) as i128 * (c[0] - a[0]) as i128
                };
                let c = cross(p[0], p[1], p[2]);
                if c <= 0 {
                    return bad(format!("triangle {ti} is not counter-clockwise"));
                }
                for i in 0..3 {
                    let (a, b, c) = (p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
                    let (ux, uy) = ((b[0] - a[0]) as i128, (b[1] - a[1]) as i128);
                    let (vx, vy) = ((c[0] - a[0]) as i128, (c[1] - a[1]) as i128);
                    if !(ux == 0 || uy == 0 || ux.abs() == uy.abs()) {
                        return bad(format!("triangle {ti} has a side that is not octilinear"));
                    }
                    let dot = ux * vx + uy * vy;
                    let nn = (ux * ux + uy * uy) * (vx * vx + vy * vy);
                    if !(dot == 0 || (dot > 0 && 2 * dot * dot == nn)) {
                        return bad(format!("triangle {ti} has an angle other than 45° or 90°"));
                    }
                }
                Ok(c)
            })
            .try_reduce(|| 0i128, |a, b| Ok(a + b));
        let area2 = area2?;
        let dom = layout.domain_layout();
        match &dom {
            None if area2 != 2 * (u as i128) * (u as i128) => {
                return bad(format!("areas sum to {}/2, not U² = {}", area2, u * u));
            }
            Some(d) => {
                let want: i128 = d.features()[0]
                    .polygons
                    .iter()
                    .flat_map(|p| p.rings.iter().enumerate())
                    .map(|(ri, r)| signed_area2(r).abs() * if ri == 0 { 1 } else { -1 })
                    .sum();
                if area2 != want {
                    return bad(format!(
                        "areas sum to {}/2, not the domain's {}/2",
                        area2, want
                    ));
                }
            }
            None => {}
        }

        // Edges and their triangles (each triangle lies left of its directed edges).
        let mut edges: Vec<(u32, u32, u32)> = self
            .triangles
            .chunks_exact(3)
            .enumerate()
            .flat_map(|(ti, t)| (0..3).map(move |i| (t[i], t[(i + 1) % 3], ti as u32)))
            .map(|(a, b, t)| (a.min(b), a.max(b), t))
            .collect();
        edges.par_sort_unstable();
        let on_border = |a: P, b: P| {
            (a[0] == b[0] && (a[0] == 0 || a[0] == u)) || (a[1] == b[1] && (a[1] == 0 || a[1] == u))
        };
        // Does triangle `t` run along `a` -> `b` (so that it lies left of it)?
        let runs = |t: u32, a: u32, b: u32| {
            let tv = &self.triangles[3 * t as usize..3 * t as usize + 3];
            (0..3).any(|j| tv[j] == a && tv[(j + 1) % 3] == b)
        };
        let mut i = 0;
        let mut distinct: Vec<(u32, u32)> = Vec::with_capacity(edges.len() / 2 + 1);
        // Edges with one triangle: (a, b, t).
        let mut single: Vec<(u32, u32, u32)> = Vec::new();
        while i < edges.len() {
            let (a, b, t) = edges[i];
            let mut j = i;
            while j < edges.len() && (edges[j].0, edges[j].1) == (a, b) {
                j += 1;
            }
            match j - i {
                1 => single.push((a, b, t)),
                // Two triangles on opposite sides: then the triangles tile what their boundary
                // (the once-used edges) encloses, without overlap.
                2 if runs(t, a, b) != runs(edges[i + 1].2, a, b) => {}
                2 => {
                    return bad(format!(
                        "triangles {t} and {} lie on the same side of edge {:?}-{:?}",
                        edges[i + 1].2,
                        self.point(a),
                        self.point(b)
                    ))
                }
                k => {
                    return bad(format!(
                        "edge {:?}-{:?} is in {k} triangles",
                        self.point(a),
                        self.point(b)
                    ))
                }
            }
            distinct.push((a, b));
            i = j;
        }

        // No vertex strictly inside an edge: group vertices by the four line families.
        let line = |p: P, fam: usize| -> (i64, i64) {
            match fam {
                0 => (p[1], p[0]),        // horizontal: y, then x
                1 => (p[0], p[1]),        // vertical
                2 => (p[1] - p[0], p[0]), // slope +1
                _ => (p[0] + p[1], p[0]), // slope -1
            }
        };
        let families: Vec<Vec<(i64, i64)>> = (0..4)
            .into_par_iter()
            .map(|fam| {
                let mut v: Vec<(i64, i64)> = (0..nv).map(|i| line(self.point(i), fam)).collect();
                v.sort_unstable();
                v
            })
            .collect();
        let hit = distinct.par_iter().find_any(|&&(a, b)| {
            let (pa, pb) = (self.point(a), self.point(b));
            let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
            let fam = if dy == 0 {
                0
            } else if dx == 0 {
                1
            } else if dx == dy {
                2
            } else {
                3
            };
            let (la, ta) = line(pa, fam);
            let (_, tb) = line(pb, fam);
            let (lo, hi) = (ta.min(tb), ta.max(tb));
            let f = &families[fam];
            let k = f.partition_point(|&q| q <= (la, lo));
            k < f.len() && f[k].0 == la && f[k].1 < hi
        });
        if let Some(&(a, b)) = hit {
            return bad(format!(
                "a vertex lies inside edge {:?}-{:?}",
                self.point(a),
                self.point(b)
            ));
        }

        // Input edges as chains of mesh edges; collect the mesh edges on input boundaries.
        let index: HashMap<[u32; 2], u32> = self
            .vertices
            .iter()
            .enumerate()
            .map(|(i, &p)| (p, i as u32))
            .collect();
        let edge_set: std::collections::HashSet<(u32, u32)> = distinct.iter().copied().collect();
        // (min, max) -> (feature, the vertex the interior is left of when walking from it)
        let chains = |layout: &Layout, what: &str| {
            let mut on: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
            let interior_left = layout.interior_left();
            for (ring_i, e) in layout.edges().enumerate() {
                let left = interior_left[ring_i];
                let (st, n) = steps(e.a, e.b);
                let mut t = 0;
                let at = |t: i64| [(e.a[0] + t * st[0]) as u32, (e.a[1] + t * st[1]) as u32];
                while t < n {
                    let Some(&va) = index.get(&at(t)) else {
                        return bad(format!("{what} vertex {:?} is not a mesh vertex", at(t)));
                    };
                    // The next vertex along the edge that is joined to this one.
                    let mut next = None;
                    for k in t + 1..=n {
                        if let Some(&vb) = index.get(&at(k)) {
                            if edge_set.contains(&(va.min(vb), va.max(vb))) {
                                next = Some((k, vb));
                            }
                            break;
                        }
                    }
                    let Some((k, vb)) = next else {
                        return bad(format!(
                            "{what} edge {:?}-{:?} of feature {} is not a chain of mesh edges",
                            e.a, e.b, e.feature
                        ));
                    };
                    let from = if left { va } else { vb };
                    on.insert((va.min(vb), va.max(vb)), (e.feature, from));
                    t = k;
                }
            }
            Ok(on)
        };
        let on_input = chains(layout, "input")?;
        // The outer boundary of the mesh: the border of Q, or the domain's boundary with the
        // domain on its left. Exactly its edges have one triangle, on that side.
        let outer: Vec<(u32, u32)> = match &dom {
            None => {
                if let Some(&(a, b, _)) = single
                    .iter()
                    .find(|&&(a, b, _)| !on_border(self.point(a), self.point(b)))
                {
                    return bad(format!(
                        "edge {:?}-{:?} has one triangle but is not on the border of Q",
                        self.point(a),
                        self.point(b)
                    ));
                }
                single.iter().map(|&(a, b, _)| (a, b)).collect()
            }
            Some(d) => {
                let on_domain = chains(d, "domain")?;
                let mut outer = Vec::with_capacity(on_domain.len());
                for &(a, b, t) in &single {
                    let Some(&(_, from)) = on_domain.get(&(a, b)) else {
                        return bad(format!(
                            "edge {:?}-{:?} has one triangle but is not on the domain's boundary",
                            self.point(a),
                            self.point(b)
                        ));
                    };
                    let to = if from == a { b } else { a };
                    if !runs(t, from, to) {
                        return bad(format!(
                            "triangle {t} lies outside the domain, beside its edge {:?}-{:?}",
                            self.point(a),
                            self.point(b)
                        ));
                    }
                    outer.push((a, b));
                }
                if outer.len() != on_domain.len() {
                    return bad(format!(
                        "{} of the domain boundary's {} mesh edges have two triangles",
                        on_domain.len() - outer.len(),
                        on_domain.len()
                    ));
                }
                outer
            }
        };

        // Region tags.
        let materials: Vec<u32> = layout.features().iter().map(|f| f.material).collect();
        if on_input.is_empty() {
            if let Some(t) = self.regions.iter().position(|&r| r != 0) {
                return bad(format!(
                    "triangle {t} has region {} with no input",
                    self.regions[t]
                ));
            }
        }
        let mut i = 0;
        while i < edges.len() {
            let (a, b, t0) = edges[i];
            let two = i + 1 < edges.len() && (edges[i + 1].0, edges[i + 1].1) == (a, b);
            let tris: &[u32] = if two { &[t0, edges[i + 1].2] } else { &[t0] };
            match on_input.get(&(a, b)) {
                Some(&(f, from)) => {
                    for &t in tris {
                        // Is the triangle left of from -> other?
                        let tv = &self.triangles[3 * t as usize..3 * t as usize + 3];
                        let other = if from == a { b } else { a };
                        let left = (0..3).any(|j| tv[j] == from && tv[(j + 1) % 3] == other);
                        let want = if left { materials[f as usize] } else { 0 };
                        if self.regions[t as usize] != want {
                            return bad(format!(
                                "triangle {t} beside feature {f}'s edge has region {}, expected {want}",
                                self.regions[t as usize]
                            ));
                        }
                    }
                }
                None if two => {
                    let (r0, r1) = (
                        self.regions[t0 as usize],
                        self.regions[edges[i + 1].2 as usize],
                    );
                    if r0 != r1 {
                        return bad(format!(
                            "triangles {t0} and {} share a non-input edge but have regions {r0} and {r1}",
                            edges[i + 1].2
                        ));
                    }
                }
                None => {}
            }
            i += if two { 2 } else { 1 };
        }

        // Boundary edges: exactly the input-boundary and outer mesh edges, tagged right; the
        // outer ones with the mesh on their left.
        let mut want: Vec<(u32, u32, u32)> = on_input
            .iter()
            .map(|(&(a, b), &(f, _))| (a, b, f + 1))
            .chain(outer.iter().map(|&(a, b)| (a, b, BORDER_TAG)))
            .collect();
        let tri_of: HashMap<(u32, u32), u32> =
            single.iter().map(|&(a, b, t)| ((a, b), t)).collect();
        for (e, &tag) in self.boundary_edges.chunks_exact(2).zip(&self.boundary_tags) {
            let key = (e[0].min(e[1]), e[0].max(e[1]));
            if tag == BORDER_TAG && tri_of.get(&key).is_some_and(|&t| !runs(t, e[0], e[1])) {
                return bad(format!(
                    "outer boundary edge {:?}-{:?} does not have the mesh on its left",
                    self.point(e[0]),
                    self.point(e[1])
                ));
            }
        }
        want.sort_unstable();
        let mut got: Vec<(u32, u32, u32)> = self
            .boundary_edges
            .chunks_exact(2)
            .zip(&self.boundary_tags)
            .map(|(e, &t)| (e[0].min(e[1]), e[0].max(e[1]), t))
            .collect();
        got.sort_unstable();
        if got != want {
            return bad(format!(
                "boundary edges differ from the mesh edges on input boundaries and the border ({} listed, {} expected)",
                got.len(),
                want.len()
            ));
        }
        Ok(())
    }
}
