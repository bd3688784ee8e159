//! Gmsh MSH 4.1, ASCII and binary (see [`super::write_mesh`] for the entity and tag scheme).

use std::io::{self, Write};

use rayon::prelude::*;

use super::blocks::{dec_line, Blocks};
use super::{put_u64, stream_error, Groups};
use crate::error::Error;
use crate::layout::geom::Layout;
use crate::mesh::Mesh;

/// Element type codes.
const TRIANGLE: i32 = 2;
const LINE: i32 = 1;

/// Writes the mesh (already checked) as MSH 4.1.
pub(super) fn write<W: Write>(
    mesh: &Mesh,
    layout: &Layout,
    binary: bool,
    w: &mut W,
) -> Result<(), Error> {
    let surfaces = Groups::new(&mesh.regions);
    let curves = Groups::new(&mesh.boundary_tags);
    // Entity and physical tags are key + 1 and must be positive C ints.
    let tag = |what: &str, k: u32| -> Result<i32, Error> {
        i32::try_from(k as u64 + 1).map_err(|_| Error::FormatLimit {
            format: "Gmsh MSH",
            what: format!(
                "{what} {k} needs tag {}, above the largest int",
                k as u64 + 1
            ),
        })
    };
    let surface_tags = surfaces
        .keys
        .iter()
        .map(|&r| tag("region", r))
        .collect::<Result<Vec<_>, _>>()?;
    let curve_tags = curves
        .keys
        .iter()
        .map(|&t| tag("boundary tag", t))
        .collect::<Result<Vec<_>, _>>()?;
    let node_entity = match (surface_tags.first(), curve_tags.first()) {
        (Some(&s), _) => Some((2, s)),
        (None, Some(&c)) => Some((1, c)),
        (None, None) if mesh.vertices.is_empty() => None,
        (None, None) => {
            return Err(Error::InvalidMesh(
                "vertices but no triangles or boundary edges: no MSH entity can hold the nodes"
                    .into(),
            ))
        }
    };
    let (surface_names, curve_names) =
        super::physical_group_names(layout, &surfaces.keys, &curves.keys);
    let plan = Plan {
        mesh,
        surfaces: &surfaces,
        curves: &curves,
        surface_tags: &surface_tags,
        curve_tags: &curve_tags,
        surface_names,
        curve_names,
        node_entity,
    };
    let mut e = Enc {
        w,
        binary,
        blocks: Blocks::default(),
    };
    plan.emit(&mut e).map_err(stream_error)
}

/// Everything decided before the first byte is written.
struct Plan<'a> {
    mesh: &'a Mesh,
    surfaces: &'a Groups,
    curves: &'a Groups,
    surface_tags: &'a [i32],
    curve_tags: &'a [i32],
    surface_names: Vec<String>,
    curve_names: Vec<String>,
    /// (dimension, tag) of the entity the nodes are classified on.
    node_entity: Option<(i32, i32)>,
}

/// Token encoder: ASCII (decimal, space / newline separated) or binary (little-endian, no
/// separators). `size_t` is 8 bytes.
struct Enc<'w, W: Write> {
    w: &'w mut W,
    binary: bool,
    /// For the large sections.
    blocks: Blocks,
}

impl<W: Write> Enc<'_, W> {
    #[inline]
    fn raw(&mut self, s: &[u8]) -> io::Result<()> {
        self.w.write_all(s)
    }

    #[inline]
    fn size(&mut self, v: u64) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&v.to_le_bytes())
        } else {
            put_u64(self.w, v)
        }
    }

    #[inline]
    fn int(&mut self, v: i32) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&v.to_le_bytes())
        } else {
            let mut b = itoa::Buffer::new();
            self.w.write_all(b.format(v).as_bytes())
        }
    }

    /// A double whose value is the integer `v` (all coordinates are grid points).
    #[inline]
    fn coord(&mut self, v: u32) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&f64::from(v).to_le_bytes())
        } else {
            put_u64(self.w, v as u64)
        }
    }

    #[inline]
    fn sp(&mut self) -> io::Result<()> {
        if self.binary {
            Ok(())
        } else {
            self.w.write_all(b" ")
        }
    }

    #[inline]
    fn nl(&mut self) -> io::Result<()> {
        if self.binary {
            Ok(())
        } else {
            self.w.write_all(b"\n")
        }
    }

    /// Closes a section whose body may be binary.
    fn end(&mut self, section: &str) -> io::Result<()> {
        if self.binary {
            self.w.write_all(b"\n")?;
        }
        self.w.write_all(b"$End")?;
        self.w.write_all(section.as_bytes())?;
        self.w.write_all(b"\n")
    }
}

impl Plan<'_> {
    fn emit<W: Write>(&self, e: &mut Enc<'_, W>) -> io::Result<()> {
        // $MeshFormat
        if e.binary {
            e.raw(b"$MeshFormat\n4.1 1 8\n")?;
            e.raw(&1i32.to_le_bytes())?;
            e.raw(b"\n$EndMeshFormat\n")?;
        } else {
            e.raw(b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n")?;
        }
        self.physical_names(e)?;
        self.entities(e)?;
        self.nodes(e)?;
        self.elements(e)
    }

    /// `$PhysicalNames` is ASCII in binary files too.
    fn physical_names<W: Write>(&self, e: &mut Enc<'_, W>) -> io::Result<()> {
        let n = self.curve_tags.len() + self.surface_tags.len();
        if n == 0 {
            return Ok(());
        }
        e.raw(b"$PhysicalNames\n")?;
        put_u64(e.w, n as u64)?;
        e.raw(b"\n")?;
        let dims = [
            (b"1 ", self.curve_tags, &self.curve_names),
            (b"2 ", self.surface_tags, &self.surface_names),
        ];
        for (dim, tags, names) in dims {
            for (&t, name) in tags.iter().zip(names.iter()) {
                e.raw(dim)?;
                put_u64(e.w, t as u64)?;
                e.raw(b" \"")?;
                e.raw(name.as_bytes())?;
                e.raw(b"\"\n")?;
            }
        }
        e.raw(b"$EndPhysicalNames\n")
    }

    fn entities<W: Write>(&self, e: &mut Enc<'_, W>) -> io::Result<()> {
        e.raw(b"$Entities\n")?;
        e.size(0)?;
        e.sp()?;
        e.size(self.curve_tags.len() as u64)?;
        e.sp()?;
        e.size(self.surface_tags.len() as u64)?;
        e.sp()?;
        e.size(0)?;
        e.nl()?;
        let m = self.mesh;
        for (g, &t) in self.curve_tags.iter().enumerate() {
            let (_, items) = self.curves.group(g);
            let b = bbox(&m.vertices, &m.boundary_edges, 2, items);
            self.entity(e, t, b)?;
        }
        for (g, &t) in self.surface_tags.iter().enumerate() {
            let (_, items) = self.surfaces.group(g);
            let b = bbox(&m.vertices, &m.triangles, 3, items);
            self.entity(e, t, b)?;
        }
        e.end("Entities")
    }

    /// One curve or surface: tag, bounding box, one physical tag (= the entity tag), no
    /// bounding entities.
    fn entity<W: Write>(&self, e: &mut Enc<'_, W>, tag: i32, b: [u32; 4]) -> io::Result<()> {
        e.int(tag)?;
        for v in [b[0], b[1], 0, b[2], b[3], 0] {
            e.sp()?;
            e.coord(v)?;
        }
        e.sp()?;
        e.size(1)?;
        e.sp()?;
        e.int(tag)?;
        e.sp()?;
        e.size(0)?;
        e.nl()
    }

    fn nodes<W: Write>(&self, e: &mut Enc<'_, W>) -> io::Result<()> {
        let n = self.mesh.vertices.len() as u64;
        e.raw(b"$Nodes\n")?;
        match self.node_entity {
            None => {
                e.size(0)?;
                for _ in 0..3 {
                    e.sp()?;
                    e.size(0)?;
                }
                e.nl()?;
            }
            Some((dim, tag)) => {
                e.size(1)?;
                e.sp()?;
                e.size(n)?;
                e.sp()?;
                e.size(1)?;
                e.sp()?;
                e.size(n)?;
                e.nl()?;
                e.int(dim)?;
                e.sp()?;
                e.int(tag)?;
                e.sp()?;
                e.int(0)?;
                e.sp()?;
                e.size(n)?;
                e.nl()?;
                let binary = e.binary;
                e.blocks.write(e.w, n as usize, 8, |r, buf| {
                    r.for_each(|i| sizes_line(buf, binary, &[i as u64 + 1]));
                })?;
                let vertices = &self.mesh.vertices;
                e.blocks.write(
                    e.w,
                    vertices.len(),
                    if binary { 24 } else { 16 },
                    |r, buf| {
                        for v in &vertices[r] {
                            if binary {
                                for c in [v[0], v[1], 0] {
                                    buf.extend_from_slice(&f64::from(c).to_le_bytes());
                                }
                            } else {
                                dec_line(buf, &[v[0] as u64, v[1] as u64, 0]);
                            }
                        }
                    },
                )?;
            }
        }
        e.end("Nodes")
    }

    fn elements<W: Write>(&self, e: &mut Enc<'_, W>) -> io::Result<()> {
        let m = self.mesh;
        let t = m.regions.len() as u64;
        let total = t + m.boundary_tags.len() as u64;
        e.raw(b"$Elements\n")?;
        e.size((self.surfaces.len() + self.curves.len()) as u64)?;
        e.sp()?;
        e.size(total)?;
        e.sp()?;
        e.size(u64::from(total > 0))?;
        e.sp()?;
        e.size(total)?;
        e.nl()?;
        let blocks = [
            (
                2,
                TRIANGLE,
                3,
                1,
                self.surfaces,
                self.surface_tags,
                &m.triangles,
            ),
            (
                1,
                LINE,
                2,
                t + 1,
                self.curves,
                self.curve_tags,
                &m.boundary_edges,
            ),
        ];
        for (dim, kind, k, first, groups, tags, nodes) in blocks {
            for (g, &tag) in tags.iter().enumerate() {
                let (_, items) = groups.group(g);
                e.int(dim)?;
                e.sp()?;
                e.int(tag)?;
                e.sp()?;
                e.int(kind)?;
                e.sp()?;
                e.size(items.len() as u64)?;
                e.nl()?;
                let binary = e.binary;
                e.blocks.write(e.w, items.len(), 8 * (k + 1), |r, buf| {
                    for &i in &items[r] {
                        let at = i as usize * k;
                        let mut row = [first + i as u64, 0, 0, 0];
                        for (slot, &v) in row[1..].iter_mut().zip(&nodes[at..at + k]) {
                            *slot = v as u64 + 1;
                        }
                        sizes_line(buf, binary, &row[..=k]);
                    }
                })?;
            }
        }
        e.end("Elements")
    }
}

/// One line of `size_t` values into a block, as [`Enc::size`], [`Enc::sp`] and [`Enc::nl`]
/// write them: little-endian in binary, else decimal.
fn sizes_line(buf: &mut Vec<u8>, binary: bool, values: &[u64]) {
    if binary {
        values
            .iter()
            .for_each(|v| buf.extend_from_slice(&v.to_le_bytes()));
    } else {
        dec_line(buf, values);
    }
}

/// `[min x, min y, max x, max y]` over the nodes of the elements `items` (`k` nodes each), in
/// parallel over blocks of items (min and max do not depend on the order).
fn bbox(vertices: &[[u32; 2]], nodes: &[u32], k: usize, items: &[u32]) -> [u32; 4] {
    let part = |items: &[u32]| {
        let mut b = [u32::MAX, u32::MAX, 0, 0];
        for &i in items {
            let at = i as usize * k;
            for &v in &nodes[at..at + k] {
                let p = vertices[v as usize];
                b[0] = b[0].min(p[0]);
                b[1] = b[1].min(p[1]);
                b[2] = b[2].max(p[0]);
                b[3] = b[3].max(p[1]);
            }
        }
        b
    };
    let b = items.par_chunks(1 << 14).map(part).reduce(
        || [u32::MAX, u32::MAX, 0, 0],
        |a, b| {
            [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ]
        },
    );
    if b[0] > b[2] {
        [0; 4]
    } else {
        b
    }
}
