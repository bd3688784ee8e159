//! The textbook pointer quadtree, written plainly: the oracle for tests and the baseline for
//! benchmarks.
//!
//! Nodes live in an arena and link to their parent and four children. The builds are the
//! book's recursive CreateQuadtree, the neighbour search is its NorthNeighbor recursion
//! (generalised to all eight directions), and [`PointerTree::balance`] is BalanceQuadtree with
//! its worklist L. Keys appear only to name quadrants and to convert to a linear tree.
//!
//! ```
//! use mortonmesh::{pointer::PointerTree, Balance, LinearTree};
//! let pts = [[1.0, 1.0], [1.5, 1.5], [7.0, 7.0]];
//! let mut p = PointerTree::from_points(3, &pts).unwrap();
//! p.balance(Balance::Edge);
//! let l = mortonmesh::PointTree::new(3, &pts).unwrap().tree().balance(Balance::Edge);
//! assert_eq!(p.leaves(), l.leaves());
//! ```

mod mesh;

use crate::error::Error;
use crate::key::{Dir, Key, MAX_LEVEL};
use crate::layout::geom::{segment_meets_box, segment_meets_open_box, Edge, Layout, Point};
use crate::tree::Balance;
use crate::tree::LinearTree;

/// Index of a node in a [`PointerTree`].
pub type NodeId = u32;

const NIL: u32 = u32::MAX;

/// The book's child names, with their index in [`PointerTree::children`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrant {
    /// South-west child (index 0).
    SW = 0,
    /// South-east child (index 1).
    SE = 1,
    /// North-west child (index 2).
    NW = 2,
    /// North-east child (index 3).
    NE = 3,
}

#[derive(Clone, Debug)]
struct Node {
    parent: u32,
    /// SW, SE, NW, NE, or all NIL for a leaf.
    children: [u32; 4],
    /// Which child of the parent this is (0..4, in the order above).
    pos: u8,
    key: Key,
    /// The point a leaf of a point tree holds, or NIL.
    point: u32,
}

/// A quadtree of linked nodes in an arena.
#[derive(Clone, Debug)]
pub struct PointerTree {
    nodes: Vec<Node>,
    size_log2: u32,
    points: Vec<[f64; 2]>,
}

impl PointerTree {
    fn with_root(size_log2: u32) -> Result<PointerTree, Error> {
        LinearTree::root(size_log2)?;
        Ok(PointerTree {
            nodes: vec![Node {
                parent: NIL,
                children: [NIL; 4],
                pos: 0,
                key: Key::ROOT,
                point: NIL,
            }],
            size_log2,
            points: Vec::new(),
        })
    }

    /// The root node.
    pub fn root(&self) -> NodeId {
        0
    }

    /// Number of nodes, internal and leaves.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The quadrant of a node.
    pub fn key(&self, v: NodeId) -> Key {
        self.nodes[v as usize].key
    }

    /// The parent, `None` for the root.
    pub fn parent(&self, v: NodeId) -> Option<NodeId> {
        let p = self.nodes[v as usize].parent;
        (p != NIL).then_some(p)
    }

    /// The four children (SW, SE, NW, NE), `None` for a leaf.
    pub fn children(&self, v: NodeId) -> Option<[NodeId; 4]> {
        let c = self.nodes[v as usize].children;
        (c[0] != NIL).then_some(c)
    }

    /// True if `v` has no children.
    pub fn is_leaf(&self, v: NodeId) -> bool {
        self.nodes[v as usize].children[0] == NIL
    }

    /// The point a leaf holds (input index), for trees built from points.
    pub fn point(&self, v: NodeId) -> Option<usize> {
        let p = self.nodes[v as usize].point;
        (p != NIL).then_some(p as usize)
    }

    /// Makes leaf `v` internal with four new leaf children; a point it holds moves down.
    fn split(&mut self, v: NodeId) -> [NodeId; 4] {
        let key = self.nodes[v as usize].key;
        let base = self.nodes.len() as u32;
        let ids = [base, base + 1, base + 2, base + 3];
        let kids = key.children().expect("split above the deepest level");
        for (i, k) in kids.into_iter().enumerate() {
            self.nodes.push(Node {
                parent: v,
                children: [NIL; 4],
                pos: i as u8,
                key: k,
                point: NIL,
            });
        }
        self.nodes[v as usize].children = ids;
        let p = std::mem::replace(&mut self.nodes[v as usize].point, NIL);
        if p != NIL {
            let c = self.child_for_point(key, self.points[p as usize]);
            self.nodes[ids[c] as usize].point = p;
        }
        ids
    }

    /// The book's rule: NE if px > xmid and py > ymid, and so on (ties go west / south).
    fn child_for_point(&self, key: Key, p: [f64; 2]) -> usize {
        let h = (1u64 << self.size_log2) as f64 / (1u64 << MAX_LEVEL) as f64;
        let half = key.side() as f64 / 2.0;
        let xmid = (key.x() as f64 + half) * h;
        let ymid = (key.y() as f64 + half) * h;
        (p[0] > xmid) as usize + 2 * (p[1] > ymid) as usize
    }

    /// CreateQuadtree for a point set in Q = [0, 2^size_log2]²: split while a node holds more
    /// than one point. Errors like [`crate::PointTree::new`].
    pub fn from_points(size_log2: u32, points: &[[f64; 2]]) -> Result<PointerTree, Error> {
        let mut t = PointerTree::with_root(size_log2)?;
        let u = (1u64 << size_log2) as f64;
        for (i, p) in points.iter().enumerate() {
            if !(p[0] >= 0.0 && p[0] <= u && p[1] >= 0.0 && p[1] <= u) {
                return Err(Error::PointOutside {
                    index: i,
                    x: p[0],
                    y: p[1],
                    size: u,
                });
            }
        }
        t.points = points.to_vec();
        let all: Vec<u32> = (0..points.len() as u32).collect();
        t.build_points(0, all)?;
        Ok(t)
    }

    fn build_points(&mut self, v: NodeId, pts: Vec<u32>) -> Result<(), Error> {
        if pts.len() <= 1 {
            self.nodes[v as usize].point = pts.first().copied().unwrap_or(NIL);
            return Ok(());
        }
        let key = self.key(v);
        if key.level() == MAX_LEVEL {
            return Err(Error::InseparablePoints {
                a: pts[0] as usize,
                b: pts[1] as usize,
            });
        }
        let kids = self.split(v);
        let mut parts: [Vec<u32>; 4] = Default::default();
        for p in pts {
            parts[self.child_for_point(key, self.points[p as usize])].push(p);
        }
        for (c, part) in kids.into_iter().zip(parts) {
            self.build_points(c, part)?;
        }
        Ok(())
    }

    /// CreateQuadtree for a polygon set: split while a square is larger than a grid unit and
    /// its closed square meets a polygon boundary, or its open interior meets the boundary of
    /// the mesh domain. Each node passes down the edges that meet it.
    pub fn from_layout(layout: &Layout) -> PointerTree {
        let mut t = PointerTree::with_root(layout.size_log2()).expect("layout depth is valid");
        let edges: Vec<Edge> = layout.edges().collect();
        let u = layout.size() as i64;
        let domain: Vec<(Point, Point)> = layout
            .domain_edges()
            .filter(|&(a, b)| segment_meets_open_box(a, b, 0, 0, u, u))
            .collect();
        t.build_layout(0, &edges, &domain);
        t
    }

    fn build_layout(&mut self, v: NodeId, edges: &[Edge], domain: &[(Point, Point)]) {
        let key = self.key(v);
        if edges.is_empty() && domain.is_empty() || key.level() >= self.size_log2 {
            return;
        }
        let kids = self.split(v);
        let shift = MAX_LEVEL - self.size_log2;
        for c in kids {
            let k = self.key(c);
            let (x0, y0) = ((k.x() >> shift) as i64, (k.y() >> shift) as i64);
            let s = (k.side() >> shift) as i64;
            let mine: Vec<Edge> = edges
                .iter()
                .filter(|e| segment_meets_box(e.a, e.b, x0, y0, x0 + s, y0 + s))
                .copied()
                .collect();
            let mine_domain: Vec<(Point, Point)> = domain
                .iter()
                .filter(|&&(a, b)| segment_meets_open_box(a, b, x0, y0, x0 + s, y0 + s))
                .copied()
                .collect();
            self.build_layout(c, &mine, &mine_domain);
        }
    }

    /// The pointer tree with the given leaves (checked as a linear tree first).
    pub fn from_leaves(size_log2: u32, leaves: &[Key]) -> Result<PointerTree, Error> {
        LinearTree::from_leaves(size_log2, leaves.to_vec())?;
        let mut t = PointerTree::with_root(size_log2)?;
        for &k in leaves {
            let mut v = 0;
            while t.key(v) != k {
                let c = match t.children(v) {
                    Some(c) => c,
                    None => t.split(v),
                };
                let next = k
                    .ancestor(t.key(v).level() + 1)
                    .map_or(0, |a| a.child_index());
                v = c[next as usize];
            }
        }
        Ok(t)
    }

    /// NorthNeighbor(v): the deepest node not deeper than `v` whose square lies north of `v`'s
    /// and shares its north side; `None` at the border of Q.
    pub fn north_neighbor(&self, v: NodeId) -> Option<NodeId> {
        self.neighbor(v, Dir::N)
    }

    /// SouthNeighbor(v), as [`PointerTree::north_neighbor`].
    pub fn south_neighbor(&self, v: NodeId) -> Option<NodeId> {
        self.neighbor(v, Dir::S)
    }

    /// EastNeighbor(v), as [`PointerTree::north_neighbor`].
    pub fn east_neighbor(&self, v: NodeId) -> Option<NodeId> {
        self.neighbor(v, Dir::E)
    }

    /// WestNeighbor(v), as [`PointerTree::north_neighbor`].
    pub fn west_neighbor(&self, v: NodeId) -> Option<NodeId> {
        self.neighbor(v, Dir::W)
    }

    /// The book's recursion for any of the eight directions: if the same-size square in
    /// direction `d` is a sibling, return it; otherwise ask the parent for its neighbour in
    /// the direction(s) that leave the parent, and step into its child if it has children.
    /// O(depth + 1).
    pub fn neighbor(&self, v: NodeId, d: Dir) -> Option<NodeId> {
        let node = &self.nodes[v as usize];
        if node.parent == NIL {
            return None;
        }
        let (dx, dy) = d.delta();
        let (cx, cy) = ((node.pos & 1) as i32, (node.pos >> 1) as i32);
        let (tx, ty) = (cx + dx, cy + dy);
        let inside = |t: i32| (0..2).contains(&t);
        let pos_of = |x: i32, y: i32| (x.rem_euclid(2) + 2 * y.rem_euclid(2)) as usize;
        if inside(tx) && inside(ty) {
            return Some(self.nodes[node.parent as usize].children[pos_of(tx, ty)]);
        }
        let up = Dir::from_delta(
            if inside(tx) { 0 } else { dx },
            if inside(ty) { 0 } else { dy },
        )?;
        let mu = self.neighbor(node.parent, up)?;
        if self.is_leaf(mu) {
            Some(mu)
        } else {
            Some(self.nodes[mu as usize].children[pos_of(tx, ty)])
        }
    }

    /// The leaves across side or corner `d` of leaf `v`, as [`LinearTree::neighbours`] gives
    /// them: the neighbour node if it is a leaf, else its leaves touching the shared side.
    pub fn neighbour_leaves(&self, v: NodeId, d: Dir) -> Vec<NodeId> {
        let mut out = vec![];
        self.for_each_neighbour_leaf(v, d, |n| out.push(n));
        out
    }

    /// [`PointerTree::neighbour_leaves`] without allocating: calls `f` for each, in Morton order.
    pub fn for_each_neighbour_leaf(&self, v: NodeId, d: Dir, mut f: impl FnMut(NodeId)) {
        let Some(mu) = self.neighbor(v, d) else {
            return;
        };
        let (dx, dy) = d.opposite().delta();
        let mut stack: smallvec::SmallVec<[NodeId; 32]> = smallvec::smallvec![mu];
        while let Some(n) = stack.pop() {
            match self.children(n) {
                None => f(n),
                Some(c) => {
                    // Children touching the side facing v, pushed so they pop in Morton order.
                    for i in (0..4).rev() {
                        if facing(i, dx, dy) {
                            stack.push(c[i]);
                        }
                    }
                }
            }
        }
    }

    /// True if leaf `mu` must be split: a same-size neighbour has a child facing `mu` that is
    /// itself subdivided.
    fn too_large(&self, mu: NodeId, dirs: &[Dir]) -> bool {
        let level = self.key(mu).level();
        dirs.iter().any(|&d| match self.neighbor(mu, d) {
            Some(n) if self.key(n).level() == level && !self.is_leaf(n) => {
                let (dx, dy) = d.opposite().delta();
                let kids = self.nodes[n as usize].children;
                (0..4).any(|i| facing(i, dx, dy) && !self.is_leaf(kids[i]))
            }
            _ => false,
        })
    }

    /// BalanceQuadtree: take leaves from the list L, split those that are too large, add the
    /// new leaves and the neighbours that may now be too large, until L is empty.
    pub fn balance(&mut self, kind: Balance) {
        let dirs: &[Dir] = match kind {
            Balance::Edge => &Dir::SIDES,
            Balance::Corner => &Dir::ALL,
        };
        let mut list: Vec<NodeId> = self.leaf_ids();
        while let Some(mu) = list.pop() {
            if !self.is_leaf(mu) || !self.too_large(mu, dirs) {
                continue;
            }
            let level = self.key(mu).level();
            let kids = self.split(mu);
            list.extend(kids);
            for &d in dirs {
                if let Some(n) = self.neighbor(mu, d) {
                    if self.is_leaf(n) && self.key(n).level() < level {
                        list.push(n);
                    }
                }
            }
        }
    }

    /// The leaves' node ids in Morton order.
    pub fn leaf_ids(&self) -> Vec<NodeId> {
        let mut out = Vec::new();
        let mut stack = vec![0u32];
        while let Some(v) = stack.pop() {
            match self.children(v) {
                None => out.push(v),
                Some(c) => stack.extend(c.iter().rev()),
            }
        }
        out
    }

    /// The leaves' keys in Morton order (the linear tree's array).
    pub fn leaves(&self) -> Vec<Key> {
        self.leaf_ids().into_iter().map(|v| self.key(v)).collect()
    }

    /// The equivalent linear tree.
    pub fn to_linear(&self) -> LinearTree {
        LinearTree::from_sorted_scanned(self.size_log2, self.leaves())
    }
}

/// True if child `i` (Morton position) touches the side or corner of its parent in direction
/// `(dx, dy)`.
#[inline]
fn facing(i: usize, dx: i32, dy: i32) -> bool {
    let (cx, cy) = ((i & 1) as i32, (i >> 1) as i32);
    (dx == 0 || (dx < 0) == (cx == 0)) && (dy == 0 || (dy < 0) == (cy == 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn book_north_neighbor() {
        // Split root, then SW child: north of SW's NW grandchild is the root's NW child (a leaf).
        let mut t = PointerTree::with_root(2).unwrap();
        let c = t.split(0);
        let g = t.split(c[Quadrant::SW as usize]);
        assert_eq!(
            t.north_neighbor(g[Quadrant::NW as usize]),
            Some(c[Quadrant::NW as usize])
        );
        assert_eq!(
            t.north_neighbor(g[Quadrant::SW as usize]),
            Some(g[Quadrant::NW as usize])
        );
        assert_eq!(t.north_neighbor(c[Quadrant::NW as usize]), None);
        // South of NW: SW child, internal, same level.
        assert_eq!(
            t.south_neighbor(c[Quadrant::NW as usize]),
            Some(c[Quadrant::SW as usize])
        );
        assert_eq!(
            t.neighbour_leaves(c[Quadrant::NW as usize], Dir::S),
            vec![g[Quadrant::NW as usize], g[Quadrant::NE as usize]]
        );
        assert_eq!(
            t.neighbor(c[Quadrant::SE as usize], Dir::NW),
            Some(c[Quadrant::NW as usize])
        );
        assert_eq!(
            t.neighbor(g[Quadrant::NE as usize], Dir::NE),
            Some(c[Quadrant::NE as usize])
        );
        assert_eq!(t.neighbor(g[Quadrant::NE as usize], Dir::SE), Some(c[1]));
        assert_eq!(t.west_neighbor(g[Quadrant::SW as usize]), None);
        assert_eq!(t.east_neighbor(g[Quadrant::SE as usize]), Some(c[1]));
    }
}
