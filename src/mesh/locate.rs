//! Point location: which triangle holds a point, in O(log n) through the leaf array.
//!
//! The mesh's triangles come leaf by leaf in Morton order ([`Mesh::leaf_offsets`]). The centroid
//! of any triangle of a leaf lies strictly inside the leaf's square, so the Morton codes of the
//! unit cells holding the first triangles' centroids increase with the leaf index, and each
//! lies within its leaf's range of cell codes. A binary search on them for the code of the
//! point's cell stops next to the leaf holding that cell: it is the leaf found or the one
//! before. Only those two leaves' triangles (at most 8 each) are tested.

use rayon::prelude::*;

use crate::key::dilate;
use crate::mesh::Mesh;

impl Mesh {
    /// The index of the triangle holding the point `(x, y)` (grid units), or `None` if the
    /// point lies in no triangle: outside Q, outside the mesh domain, or not a number.
    ///
    /// Triangles are closed: a point on an edge or a vertex shared by several triangles gets
    /// the **lowest-indexed** of them. The tests are exact for coordinates with at most 23
    /// fractional bits (integers, halves, … , every `k / 2^23`), which covers every mesh vertex
    /// and edge midpoint; a point within about 10⁻⁷ units of an edge but not on it may
    /// otherwise be counted on it. O(log n) per point, no allocation.
    ///
    /// ```
    /// use mortonmesh::{Layout, Mesh};
    /// let layout = Layout::empty(2)?;                 // Q = [0, 4]², one leaf, two triangles
    /// let mesh = Mesh::from_layout(&layout)?;
    /// let t = mesh.locate(3.0, 1.0).unwrap();
    /// assert!(t < 2);
    /// assert_eq!(mesh.locate(2.0, 2.0), Some(0));     // on the diagonal: the lower index
    /// assert_eq!(mesh.locate(4.5, 1.0), None);        // outside Q
    /// assert_eq!(mesh.locate(f64::NAN, 1.0), None);
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn locate(&self, x: f64, y: f64) -> Option<u32> {
        self.locate_by(x, y, |j| self.leaf_code(j))
    }

    /// A point locator over this mesh that keeps the leaves' search keys in one array (8 bytes
    /// per leaf, made in one parallel pass), so that each query's binary search reads a compact
    /// array instead of triangles and vertices: worth it for many queries.
    ///
    /// ```
    /// use mortonmesh::{Layout, Mesh};
    /// let mesh = Mesh::from_layout(&Layout::empty(3)?)?;
    /// let locator = mesh.locator();
    /// assert_eq!(locator.locate(2.5, 1.5), mesh.locate(2.5, 1.5));
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn locator(&self) -> Locator<'_> {
        let codes = (0..self.leaf_count())
            .into_par_iter()
            .with_min_len(4096)
            .map(|j| self.leaf_code(j))
            .collect();
        Locator { mesh: self, codes }
    }

    /// [`Mesh::locate`] for each point, in parallel (on the current rayon pool), through a
    /// [`Mesh::locator`] when there are enough points to pay for it.
    ///
    /// ```
    /// use mortonmesh::{Layout, Mesh};
    /// let mesh = Mesh::from_layout(&Layout::empty(2)?)?;
    /// let found = mesh.locate_many(&[[1.0, 3.0], [-1.0, 0.0]]);
    /// assert!(found[0].is_some());
    /// assert_eq!(found[1], None);
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn locate_many(&self, points: &[[f64; 2]]) -> Vec<Option<u32>> {
        let one = |f: &(dyn Fn(f64, f64) -> Option<u32> + Sync)| -> Vec<Option<u32>> {
            points
                .par_iter()
                .with_min_len(1024)
                .map(|p| f(p[0], p[1]))
                .collect()
        };
        // The keys cost one pass over the leaves; a query without them about 20 scattered
        // reads of triangles and vertices.
        if points.len() >= 64 && points.len() * 64 >= self.leaf_count() {
            let l = self.locator();
            one(&|x, y| l.locate(x, y))
        } else {
            one(&|x, y| self.locate(x, y))
        }
    }

    /// [`Mesh::locate`] with the leaf search keys given by `code`.
    fn locate_by(&self, x: f64, y: f64, code: impl Fn(usize) -> u64) -> Option<u32> {
        let u = (1u64 << self.size_log2.min(32)) as f64;
        // Written so that NaN fails.
        if !((0.0..=u).contains(&x) && (0.0..=u).contains(&y)) {
            return None;
        }
        let last = (u as u64).saturating_sub(1);
        let mut best: Option<u32> = None;
        for cx in cells(x, last) {
            for cy in cells(y, last) {
                let cell = dilate(cx) | (dilate(cy) << 1);
                let p = partition(self.leaf_count(), |j| code(j) <= cell);
                for j in [p.checked_sub(1), Some(p)].into_iter().flatten() {
                    if let Some(t) = self.locate_in_leaf(j, x, y) {
                        best = Some(best.map_or(t, |b| b.min(t)));
                    }
                }
            }
        }
        best
    }

    /// Number of leaves with triangles.
    fn leaf_count(&self) -> usize {
        self.leaf_offsets.len().saturating_sub(1)
    }

    /// The cell code of the centroid of leaf `j`'s first triangle (`u64::MAX` for a leaf
    /// without triangles, or for buffers that do not fit together: no panic on a bad mesh).
    fn leaf_code(&self, j: usize) -> u64 {
        let centroid = || {
            let t = *self.leaf_offsets.get(j)? as usize;
            let mut sum = [0u64; 2];
            for k in 0..3 {
                let v = *self.triangles.get(3 * t + k)? as usize;
                let p = self.vertices.get(v)?;
                sum[0] += u64::from(p[0]);
                sum[1] += u64::from(p[1]);
            }
            Some(dilate((sum[0] / 3) as u32) | (dilate((sum[1] / 3) as u32) << 1))
        };
        centroid().unwrap_or(u64::MAX)
    }

    /// The lowest-indexed triangle of leaf `j` holding the point.
    fn locate_in_leaf(&self, j: usize, x: f64, y: f64) -> Option<u32> {
        let start = *self.leaf_offsets.get(j)?;
        let end = *self.leaf_offsets.get(j + 1)?;
        (start..end).find(|&t| self.triangle_holds(t as usize, x, y))
    }

    /// True if the closed triangle `t` holds the point.
    fn triangle_holds(&self, t: usize, x: f64, y: f64) -> bool {
        let v = |k: usize| -> Option<[u32; 2]> {
            let i = *self.triangles.get(3 * t + k)? as usize;
            self.vertices.get(i).copied()
        };
        let (Some(a), Some(b), Some(c)) = (v(0), v(1), v(2)) else {
            return false;
        };
        [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(p, q)| left_or_on(p, q, x, y))
    }
}

/// A [`Mesh::locate`] with the leaves' search keys precomputed ([`Mesh::locator`]): the same
/// answers, faster for many queries.
#[derive(Clone, Debug)]
pub struct Locator<'a> {
    mesh: &'a Mesh,
    codes: Vec<u64>,
}

impl Locator<'_> {
    /// Exactly [`Mesh::locate`].
    pub fn locate(&self, x: f64, y: f64) -> Option<u32> {
        self.mesh
            .locate_by(x, y, |j| self.codes.get(j).copied().unwrap_or(u64::MAX))
    }
}

/// The number of indices `j < n` for which `below(j)` holds (it holds for a prefix).
fn partition(n: usize, below: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if below(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The unit cells (along one axis) whose closed extent holds coordinate `v` of `0..=last + 1`:
/// one, or two when `v` is an integer between cells.
fn cells(v: f64, last: u64) -> impl Iterator<Item = u32> {
    let f = (v.floor() as u64).min(last);
    let below = (v.fract() == 0.0 && v >= 1.0 && f == v as u64).then(|| f - 1);
    std::iter::once(f as u32).chain(below.map(|b| b as u32))
}

/// True if `(x, y)` lies left of or on the directed line p → q.
///
/// For octilinear edges the sign of the cross product is a comparison of `x - p.x` with
/// `y - p.y` (or a sign of one), which f64 gets exactly whenever those differences are exact;
/// other edges (only in a mesh not made by this crate) use the plain cross product.
#[inline]
fn left_or_on(p: [u32; 2], q: [u32; 2], x: f64, y: f64) -> bool {
    let (dx, dy) = (
        i64::from(q[0]) - i64::from(p[0]),
        i64::from(q[1]) - i64::from(p[1]),
    );
    let (ex, ey) = (x - f64::from(p[0]), y - f64::from(p[1]));
    let (sx, sy) = (dx.signum() as f64, dy.signum() as f64);
    if dx == 0 || dy == 0 || dx.abs() == dy.abs() {
        // cross / |step| = sx·ey − sy·ex ≥ 0.
        sx * ey >= sy * ex
    } else {
        dx as f64 * ey - dy as f64 * ex >= 0.0
    }
}
