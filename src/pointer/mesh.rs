//! GenerateMesh on the pointer tree, written plainly: the book's neighbour recursion for the
//! hanging nodes, a hash map from points to vertex numbers, and labels walked from the west or
//! south neighbour. It numbers vertices by the same ownership rule as the linear pipeline
//! ([`crate::Mesh::from_tree`]), so the two meshes are identical, buffer for buffer.

use std::collections::HashMap;

use crate::key::{Dir, Key, MAX_LEVEL};
use crate::layout::geom::{Layout, Polygon};
use crate::mesh::boundary::{boundary_cells, CellInfo, E, N, S, W};
use crate::mesh::{emit_leaf, LeafDomain, LeafVertices, Mesh, BORDER, FINER};
use crate::pointer::{NodeId, PointerTree};

/// What the neighbour recursion says about one leaf's sides (S, E, N, W).
struct Sides {
    finer: [bool; 4],
    border: [bool; 4],
}

impl Sides {
    /// The same sides as the linear pipeline's flag byte.
    fn flags(&self) -> u8 {
        let mut f = 0;
        for i in 0..4 {
            if self.finer[i] {
                f |= FINER[i];
            }
            if self.border[i] {
                f |= BORDER[i];
            }
        }
        f
    }
}

impl PointerTree {
    fn sides(&self, v: NodeId) -> Sides {
        let l = self.key(v).level();
        let mut s = Sides {
            finer: [false; 4],
            border: [false; 4],
        };
        for (i, d) in [(S, Dir::S), (E, Dir::E), (N, Dir::N), (W, Dir::W)] {
            match self.neighbor(v, d) {
                None => s.border[i] = true,
                Some(mu) => s.finer[i] = self.key(mu).level() == l && !self.is_leaf(mu),
            }
        }
        s
    }

    /// The leaf under `v` that contains the finest cell `cell`.
    fn descend(&self, mut v: NodeId, cell: Key) -> NodeId {
        while let Some(c) = self.children(v) {
            let next = self.key(v).level() + 1;
            v = c[cell.ancestor(next).map_or(0, |a| a.child_index()) as usize];
        }
        v
    }

    /// The book's GenerateMesh on this tree, which must be the edge-balanced quadtree of
    /// `layout` (as [`PointerTree::from_layout`] then [`PointerTree::balance`] give). Gives
    /// exactly the mesh [`Mesh::from_tree`] gives for the same leaves.
    ///
    /// ```
    /// use mortonmesh::{pointer::PointerTree, Balance, Feature, Layout, Mesh, Polygon};
    /// let pad = Feature { name: "pad".into(), material: 1, polygons: vec![Polygon::rect(1, 1, 4, 3)] };
    /// let layout = Layout::new(3, vec![pad])?;
    /// let mut p = PointerTree::from_layout(&layout);
    /// p.balance(Balance::Edge);
    /// assert_eq!(p.mesh(&layout), Mesh::from_layout(&layout)?);
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn mesh(&self, layout: &Layout) -> Mesh {
        let shift = MAX_LEVEL - layout.size_log2();
        let leaves = self.leaf_ids();
        let cells = boundary_cells(layout);
        let cell_of = |k: Key| -> Option<&CellInfo> {
            cells
                .binary_search_by_key(&k, |c| c.key)
                .ok()
                .map(|i| &cells[i])
        };
        let sides: Vec<Sides> = leaves.iter().map(|&v| self.sides(v)).collect();
        let mut mesh = Mesh {
            size_log2: layout.size_log2(),
            ..Mesh::default()
        };

        // Vertices: each leaf adds the points it owns (the unit cell north-east of the point is
        // in it), in a fixed order; the map finds them again by coordinates.
        let mut index: HashMap<[u32; 2], u32> = HashMap::new();
        for (i, &v) in leaves.iter().enumerate() {
            let k = self.key(v);
            let (x, y, s) = (k.x() >> shift, k.y() >> shift, k.side() >> shift);
            let h = s / 2;
            let sd = &sides[i];
            let steiner = sd.finer.iter().any(|&f| f);
            let mut own = vec![[x, y]];
            if sd.finer[S] {
                own.push([x + h, y]);
            }
            if sd.finer[W] {
                own.push([x, y + h]);
            }
            if steiner {
                own.push([x + h, y + h]);
            }
            if sd.border[E] {
                own.push([x + s, y]);
            }
            if sd.border[N] {
                own.push([x, y + s]);
            }
            if sd.border[E] && sd.border[N] {
                own.push([x + s, y + s]);
            }
            for p in own {
                index.insert(p, mesh.vertices.len() as u32);
                mesh.vertices.push(p);
            }
        }

        // Labels (feature + 1, or 0) of the piece of each leaf touching its E and its N side.
        let mut labels: HashMap<NodeId, [u32; 2]> = HashMap::new();
        for &v in &leaves {
            let k = self.key(v);
            let seed = if k.level() == layout.size_log2() {
                cell_of(k).and_then(crate::mesh::seed_labels)
            } else {
                None
            };
            let lab = seed.unwrap_or_else(|| {
                // Take the label across the west side at the bottom row, or the south side.
                let from = |d: Dir, cell: Option<Key>, piece: usize| {
                    let mu = self.neighbor(v, d)?;
                    let w = self.descend(mu, cell?);
                    labels.get(&w).map(|l| [l[piece]; 2])
                };
                let west = k.neighbour(Dir::W).map(|n| n.last_cell());
                let west_cell = west.map(|c| {
                    Key::new(c.x(), k.y(), MAX_LEVEL).expect("a finest cell is always valid")
                });
                from(Dir::W, west_cell, 0)
                    .or_else(|| {
                        let south = k.neighbour(Dir::S).map(|n| {
                            let c = n.last_cell();
                            Key::new(k.x(), c.y(), MAX_LEVEL)
                                .expect("a finest cell is always valid")
                        });
                        from(Dir::S, south, 1)
                    })
                    .unwrap_or([0, 0])
            });
            labels.insert(v, lab);
        }

        // The domain, if any: which pieces of each leaf lie inside it, by point-in-polygon tests
        // (a leaf's centre, or the middle of each half of a cut cell), and its cut cells.
        let domain = layout.domain();
        let dcells = layout.domain_layout().map(|d| boundary_cells(&d));
        let dcut = |k: Key| -> Option<bool> {
            let cells = dcells.as_ref()?;
            let at = cells.binary_search_by_key(&k, |c| c.key).ok()?;
            cells[at].cut().map(|(slash, _, _)| slash)
        };
        let mut dsides: HashMap<NodeId, u8> = HashMap::new();
        if let Some(domain) = domain {
            for &v in &leaves {
                let k = self.key(v);
                let (x, y, s) = (k.x() >> shift, k.y() >> shift, k.side() >> shift);
                let at = |dx: u32, dy: u32| {
                    let p = [4 * x as i64 + dx as i64, 4 * y as i64 + dy as i64];
                    in_polygons(domain, p) as u8
                };
                let bits = match dcut(k) {
                    // Lower piece (SE half) touches S and E; upper (NW half) N and W.
                    Some(true) => {
                        let (lo, up) = (at(3, 1), at(1, 3));
                        lo << S | lo << E | up << N | up << W
                    }
                    // Lower piece (SW half) touches S and W; upper (NE half) N and E.
                    Some(false) => {
                        let (lo, up) = (at(1, 1), at(3, 3));
                        lo << S | up << E | up << N | lo << W
                    }
                    None => 15 * at(2 * s, 2 * s),
                };
                dsides.insert(v, bits);
            }
        }
        let leaf_domain = |v: NodeId, sd: &Sides| -> LeafDomain {
            let bit = |w: NodeId, side: usize| dsides[&w] >> side & 1;
            // The leaves across a side, in the emitter's order: whole, or both halves.
            let across = |d: Dir, finer: bool, facing: [usize; 2], side: usize| -> u8 {
                let Some(mu) = self.neighbor(v, d) else {
                    return 0;
                };
                match self.children(mu).filter(|_| finer) {
                    Some(c) => bit(c[facing[0]], side) | bit(c[facing[1]], side) << 1,
                    None => bit(mu, side) * 3,
                }
            };
            // E: lower (SW child) then upper (NW child); N: east (SE child) then west (SW child).
            LeafDomain {
                sides: dsides[&v],
                cut: dcut(self.key(v)),
                across: across(Dir::E, sd.finer[E], [0, 2], W)
                    | across(Dir::N, sd.finer[N], [1, 0], S) << 2,
            }
        };

        // Triangles and boundary edges, by the book's cases as the linear pipeline applies them.
        let materials: Vec<u32> = layout.features().iter().map(|f| f.material).collect();
        let material = |lab: u32| {
            if lab == 0 {
                0
            } else {
                materials[lab as usize - 1]
            }
        };
        for (i, &v) in leaves.iter().enumerate() {
            let k = self.key(v);
            let (x, y, s) = (k.x() >> shift, k.y() >> shift, k.side() >> shift);
            let h = s / 2;
            let sd = &sides[i];
            let at = |p: [u32; 2]| index[&p];
            let (sw, se, ne, nw) = (
                at([x, y]),
                at([x + s, y]),
                at([x + s, y + s]),
                at([x, y + s]),
            );
            let cell = if k.level() == layout.size_log2() {
                cell_of(k)
            } else {
                None
            };
            let mid = |side: usize, p: [u32; 2]| sd.finer[side].then(|| at(p));
            let vertices = LeafVertices {
                corners: [sw, se, ne, nw],
                mids: [
                    mid(S, [x + h, y]),
                    mid(E, [x + s, y + h]),
                    mid(N, [x + h, y + s]),
                    mid(W, [x, y + h]),
                ],
                centre: sd.finer.iter().any(|&f| f).then(|| at([x + h, y + h])),
            };
            let dom = domain.map(|_| leaf_domain(v, sd));
            let before = mesh.regions.len() as u32;
            emit_leaf(
                &vertices,
                sd.flags(),
                cell,
                labels[&v][0],
                &material,
                dom.as_ref(),
                &mut mesh,
            );
            if mesh.regions.len() as u32 > before {
                mesh.leaf_offsets.push(before);
            }
        }
        mesh.leaf_offsets.push(mesh.regions.len() as u32);
        if domain.is_some() {
            // Only the vertices the kept triangles and edges use, in their order.
            let mut used = vec![false; mesh.vertices.len()];
            for &v in mesh.triangles.iter().chain(&mesh.boundary_edges) {
                used[v as usize] = true;
            }
            let mut new_index = vec![u32::MAX; used.len()];
            let mut kept = Vec::new();
            for (v, p) in mesh.vertices.iter().enumerate() {
                if used[v] {
                    new_index[v] = kept.len() as u32;
                    kept.push(*p);
                }
            }
            mesh.vertices = kept;
            for v in mesh.triangles.iter_mut().chain(&mut mesh.boundary_edges) {
                *v = new_index[*v as usize];
            }
        }
        mesh
    }
}

/// Even-odd test of a point given times 4 against the rings of `polygons`; the point must not
/// lie on a ring.
fn in_polygons(polygons: &[Polygon], p: [i64; 2]) -> bool {
    let mut inside = false;
    for r in polygons.iter().flat_map(|p| &p.rings) {
        for i in 0..r.len() {
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            let (ax, ay, bx, by) = (4 * a[0], 4 * a[1], 4 * b[0], 4 * b[1]);
            if (ay > p[1]) != (by > p[1]) {
                // Is the crossing right of p? (exact, scaled by by - ay)
                let lhs = (ax - p[0]) * (by - ay) + (p[1] - ay) * (bx - ax);
                if (lhs > 0) == (by > ay) {
                    inside = !inside;
                }
            }
        }
    }
    inside
}
