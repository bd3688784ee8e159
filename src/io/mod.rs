//! Output writers: Gmsh MSH 4.1 (ASCII and binary), VTK XML unstructured grids (`.vtu`, raw
//! appended binary or ASCII) and SVG pictures.
//!
//! Every writer streams from the mesh's flat buffers through one large [`BufWriter`]: no
//! allocation per triangle (only a few index arrays per mesh, to group triangles by region and
//! edges by tag), integers formatted with [`itoa`]; MSH's nodes and elements are formatted in
//! parallel blocks (`blocks.rs`). The output is a pure function of the mesh and the layout:
//! writing the same mesh twice, on any number of threads, gives the same bytes.
//!
//! [`write_mesh_file`] never leaves a partial file behind: it writes a temporary file in the
//! target's directory and renames it over the target only once everything has been written and
//! synced.

mod atomic;
mod blocks;
mod geojson;
mod msh;
mod svg;
mod vtu;

use std::collections::{btree_map::Entry, BTreeMap, HashSet};
use std::io::{BufWriter, Write};

use rayon::prelude::*;
use std::path::Path;

use crate::error::Error;
use crate::key::MAX_LEVEL;
use crate::layout::geom::Layout;
use crate::mesh::{Mesh, BORDER_TAG};

pub use geojson::write_geojson;
pub use svg::SVG_MAX_TRIANGLES;

/// Size of the output buffer.
const BUF: usize = 1 << 20;

/// Longest physical / region name written, in bytes (Gmsh reads name lines of at most 256).
const MAX_NAME_BYTES: usize = 200;

/// An output file format.
///
/// | variant | file | what it holds |
/// | --- | --- | --- |
/// | [`Format::Msh`] | Gmsh MSH 4.1, ASCII | nodes, triangles per region, boundary lines per tag, physical names |
/// | [`Format::MshBinary`] | Gmsh MSH 4.1, binary (little-endian, `size_t` = 8 bytes) | the same |
/// | [`Format::Vtu`] | VTK XML `UnstructuredGrid`, raw appended binary, `header_type="UInt64"` | points, triangles, cell data `region` |
/// | [`Format::VtuAscii`] | VTK XML `UnstructuredGrid`, ASCII | the same |
/// | [`Format::Svg`] | SVG 1.1 picture | triangles filled by region, input boundaries, border of Q |
///
/// See [`write_mesh`] for the exact content of each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Gmsh MSH 4.1, ASCII.
    Msh,
    /// Gmsh MSH 4.1, binary.
    MshBinary,
    /// VTK XML unstructured grid with raw appended binary data.
    Vtu,
    /// VTK XML unstructured grid, ASCII.
    VtuAscii,
    /// SVG picture.
    Svg,
}

impl Format {
    /// The format a file name asks for, by its extension (ASCII case ignored): `.msh` is
    /// [`Format::Msh`] (ASCII), `.vtu` is [`Format::Vtu`] (raw appended binary), `.svg` is
    /// [`Format::Svg`]. Any other extension, or none, is [`Error::UnknownFormat`].
    ///
    /// ```
    /// use mortonmesh::Format;
    /// use std::path::Path;
    /// assert_eq!(Format::from_path(Path::new("out/board.MSH"))?, Format::Msh);
    /// assert_eq!(Format::from_path(Path::new("board.vtu"))?, Format::Vtu);
    /// assert!(Format::from_path(Path::new("board.txt")).is_err());
    /// # Ok::<(), mortonmesh::Error>(())
    /// ```
    pub fn from_path(path: &Path) -> Result<Format, Error> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext.eq_ignore_ascii_case("msh") {
            Ok(Format::Msh)
        } else if ext.eq_ignore_ascii_case("vtu") {
            Ok(Format::Vtu)
        } else if ext.eq_ignore_ascii_case("svg") {
            Ok(Format::Svg)
        } else {
            Err(Error::UnknownFormat {
                path: path.to_path_buf(),
            })
        }
    }

    /// The file extension of the format, without the dot (`"msh"`, `"vtu"` or `"svg"`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Msh | Format::MshBinary => "msh",
            Format::Vtu | Format::VtuAscii => "vtu",
            Format::Svg => "svg",
        }
    }

    /// A short name for command lines: `msh`, `msh-binary`, `vtu`, `vtu-ascii`, `svg`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Msh => "msh",
            Format::MshBinary => "msh-binary",
            Format::Vtu => "vtu",
            Format::VtuAscii => "vtu-ascii",
            Format::Svg => "svg",
        }
    }

    /// The format of a [`Format::name`], or `None`.
    pub fn from_name(name: &str) -> Option<Format> {
        [
            Format::Msh,
            Format::MshBinary,
            Format::Vtu,
            Format::VtuAscii,
            Format::Svg,
        ]
        .into_iter()
        .find(|f| f.name() == name)
    }
}

/// Writes `mesh` in `format` to `w` (buffered internally; `w` is flushed at the end).
///
/// `layout` is the layout the mesh was made from; only the feature names and materials are
/// read from it, to name regions and boundaries. The mesh must be structurally sound (buffer
/// lengths agree, indices in range, coordinates in `0..=U`, same domain as the layout), else
/// [`Error::InvalidMesh`]; nothing is written then.
///
/// # Gmsh MSH 4.1 ([`Format::Msh`], [`Format::MshBinary`])
///
/// Sections `$MeshFormat` (`4.1 0 8` or `4.1 1 8`; binary files are little-endian),
/// `$PhysicalNames`, `$Entities`, `$Nodes`, `$Elements`. Coordinates are the grid
/// coordinates, z = 0.
///
/// * **Surfaces** — region `r` (a material, 0 = outside every feature) present in the mesh is
///   the surface entity with tag `r + 1`, carrying exactly one physical tag, also `r + 1`,
///   named after the region: `outside` for region 0 (`substrate` when the layout has a mesh
///   domain: the board without copper); the name of the features of material `r`
///   when they all have the same non-empty name; `material_r` otherwise.
/// * **Curves** — boundary tag `t` present in the mesh is the curve entity with tag `t + 1`
///   and physical tag `t + 1`: the border of Q ([`BORDER_TAG`] = 0), or of the mesh domain
///   when the layout has one (the board's edge), is curve 1 named `border`; the boundary of feature `k` (0-based, tag `k + 1`) is curve `k + 2`, named after
///   the feature, or `feature_k` when the name is empty.
/// * Names have `"`, `\` and control characters replaced by `_` and are cut to 200 bytes; a
///   name already used in the same dimension gets `_<physical tag>` appended. Physical tags
///   above `i32::MAX` are [`Error::FormatLimit`].
/// * There are no point entities; every entity has exactly one physical tag and no bounding
///   entities; its bounding box is that of its elements' nodes.
/// * **Nodes** — one block holding every vertex, classified on the first surface entity
///   (the first curve entity if there are no triangles); vertex `i` is node `i + 1`.
/// * **Elements** — one block of 3-node triangles (type 2) per surface entity, in order of
///   region, then one block of 2-node lines (type 1) per curve entity, in order of tag.
///   Triangle `i` of the mesh is element `i + 1` and boundary edge `j` is element `T + j + 1`
///   (`T` triangles), so element tags give back the mesh's order; within a block elements
///   keep the mesh's order. Triangles are counter-clockwise.
///
/// # VTK XML unstructured grid ([`Format::Vtu`], [`Format::VtuAscii`])
///
/// `VTKFile` version 1.0, `byte_order="LittleEndian"`, `header_type="UInt64"`, one `Piece`:
/// points `Float64` × 3 (z = 0), cells `connectivity` `Int64`, `offsets` `Int64`, `types`
/// `UInt8` (all 5, `VTK_TRIANGLE`), cell data `region` `UInt32`. [`Format::Vtu`] puts every
/// array in `<AppendedData encoding="raw">` as a `UInt64` byte count followed by the
/// little-endian values; [`Format::VtuAscii`] writes them inline. Boundary edges are not
/// written.
///
/// # SVG ([`Format::Svg`])
///
/// Q with y pointing up (with a mesh domain: the domain's bounding box, region 0 drawn as the
/// board's substrate in light green and the domain's boundary in place of the border of Q),
/// `viewBox` in grid units with a margin of `max(1, side/64)`, 1024 px wide (1024 × 1024 for
/// Q). One `<path>` per region (attribute `data-region`, a `<title>` with its name) holding one
/// `M…L…L…Z` subpath per triangle, filled from a fixed palette (region 0 light grey), thin
/// edges; then the input boundary edges (tags other than [`BORDER_TAG`]) in one bold path, then
/// the border of Q. Strokes do not scale with zoom (`vector-effect="non-scaling-stroke"`, widths
/// in px; renderers that ignore it, such as librsvg, take them in grid units, which is about
/// right from U = 512 up and heavy below). Meshes with more than
/// [`SVG_MAX_TRIANGLES`] triangles are drawn as an outline only: no triangles, just the input
/// boundaries, the border and a note (an XML comment and a `<text>`) saying so.
///
/// # Threads
///
/// The large sections of an MSH file (nodes, elements) are formatted on the current rayon
/// pool (the global one when called outside any) while the calling thread writes; `w` stays
/// on the calling thread. The bytes are the same on any number of threads.
///
/// ```
/// use mortonmesh::{write_mesh, Feature, Format, Layout, Mesh, Polygon};
/// let pad = Feature { name: "pad".into(), material: 1, polygons: vec![Polygon::rect(1, 1, 3, 2)] };
/// let layout = Layout::new(2, vec![pad])?;
/// let mesh = Mesh::from_layout(&layout)?;
/// let mut out = Vec::new();
/// write_mesh(&mesh, &layout, Format::Msh, &mut out)?;
/// let text = String::from_utf8(out).unwrap();
/// assert!(text.starts_with("$MeshFormat\n4.1 0 8\n"));
/// assert!(text.contains("2 2 \"pad\"")); // region 1 is physical surface 2
/// # Ok::<(), mortonmesh::Error>(())
/// ```
pub fn write_mesh<W: Write>(
    mesh: &Mesh,
    layout: &Layout,
    format: Format,
    w: W,
) -> Result<(), Error> {
    check(mesh, layout)?;
    let mut out = BufWriter::with_capacity(BUF, w);
    write_checked(mesh, layout, format, &mut out)?;
    out.flush().map_err(stream_error)
}

/// Writes `mesh` in `format` to the file `path`, atomically: the data goes to a new temporary
/// file in the same directory (a hidden `.mortonmesh-<pid>-<n>.tmp`), which is synced and then renamed
/// over `path`. On any error the temporary file is removed and `path` is left as it was
/// (absent, or the old file). Errors while creating, writing or renaming are
/// [`Error::WriteFile`]. A replaced file gets the permissions of a newly created one.
///
/// Use [`Format::from_path`] to choose the format by extension. See [`write_mesh`] for what
/// each format holds.
pub fn write_mesh_file(
    path: &Path,
    mesh: &Mesh,
    layout: &Layout,
    format: Format,
) -> Result<(), Error> {
    check(mesh, layout)?;
    atomic::write_atomically(path, |file| {
        let mut out = BufWriter::with_capacity(BUF, file);
        write_checked(mesh, layout, format, &mut out)?;
        out.flush().map_err(stream_error)
    })
}

/// Writes a file whole or not at all: `fill` writes into a buffered temporary file beside
/// `path`, which is synced and renamed to `path` only if `fill` succeeds.
pub fn write_file_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), Error>,
) -> Result<(), Error> {
    atomic::write_atomically(path, |file| {
        let mut out = BufWriter::with_capacity(BUF, file);
        fill(&mut out)?;
        out.flush().map_err(stream_error)
    })
}

fn write_checked<W: Write>(
    mesh: &Mesh,
    layout: &Layout,
    format: Format,
    w: &mut W,
) -> Result<(), Error> {
    match format {
        Format::Msh => msh::write(mesh, layout, false, w),
        Format::MshBinary => msh::write(mesh, layout, true, w),
        Format::Vtu => vtu::write(mesh, true, w).map_err(stream_error),
        Format::VtuAscii => vtu::write(mesh, false, w).map_err(stream_error),
        Format::Svg => svg::write(mesh, layout, w).map_err(stream_error),
    }
}

/// An I/O error on the output stream.
fn stream_error(e: std::io::Error) -> Error {
    Error::Write {
        kind: e.kind(),
        message: e.to_string(),
    }
}

/// The structural checks every writer relies on (cheap, O(n), no geometry).
fn check(mesh: &Mesh, layout: &Layout) -> Result<(), Error> {
    let bad = |what: String| Err(Error::InvalidMesh(what));
    if mesh.size_log2 > MAX_LEVEL {
        return Err(Error::DomainTooDeep {
            size_log2: mesh.size_log2,
            max: MAX_LEVEL,
        });
    }
    if mesh.size_log2 != layout.size_log2() {
        return bad(format!(
            "mesh domain 2^{} differs from layout domain 2^{}",
            mesh.size_log2,
            layout.size_log2()
        ));
    }
    if mesh.triangles.len() % 3 != 0 {
        return bad(format!(
            "triangle buffer has {} indices, not a multiple of 3",
            mesh.triangles.len()
        ));
    }
    if mesh.regions.len() != mesh.triangles.len() / 3 {
        return bad(format!(
            "{} region tags for {} triangles",
            mesh.regions.len(),
            mesh.triangles.len() / 3
        ));
    }
    if mesh.boundary_edges.len() != 2 * mesh.boundary_tags.len() {
        return bad(format!(
            "{} boundary edge indices for {} boundary tags",
            mesh.boundary_edges.len(),
            mesh.boundary_tags.len()
        ));
    }
    let n = mesh.vertices.len();
    if n > u32::MAX as usize {
        return bad(format!("{n} vertices do not fit u32 indices"));
    }
    if let Some(i) = mesh.triangles.iter().position(|&v| v as usize >= n) {
        return bad(format!(
            "triangle {} refers to vertex {}, but there are {n} vertices",
            i / 3,
            mesh.triangles[i]
        ));
    }
    if let Some(i) = mesh.boundary_edges.iter().position(|&v| v as usize >= n) {
        return bad(format!(
            "boundary edge {} refers to vertex {}, but there are {n} vertices",
            i / 2,
            mesh.boundary_edges[i]
        ));
    }
    let u = 1u32 << mesh.size_log2;
    if let Some(i) = mesh.vertices.iter().position(|v| v[0] > u || v[1] > u) {
        let v = mesh.vertices[i];
        return bad(format!(
            "vertex {i} ({}, {}) lies outside [0, {u}]",
            v[0], v[1]
        ));
    }
    Ok(())
}

/// Items grouped by a `u32` key: `keys` sorted and distinct, the items of group `g` are
/// `order[starts[g]..starts[g + 1]]`, each group in increasing item order.
struct Groups {
    keys: Vec<u32>,
    starts: Vec<usize>,
    order: Vec<u32>,
}

impl Groups {
    /// Groups the indices of `values` by value (a stable counting sort), in parallel over
    /// parts of the values: each part counts its runs, and writes its items of each group into
    /// its own piece of the group (the pieces of one group in the parts' order).
    fn new(values: &[u32]) -> Groups {
        const PART: usize = 1 << 16;
        // Per part, (key, count) by key.
        let counts: Vec<Vec<(u32, usize)>> = values
            .par_chunks(PART)
            .map(|part| {
                let mut c = BTreeMap::new();
                for run in part.chunk_by(|a, b| a == b) {
                    *c.entry(run[0]).or_insert(0) += run.len();
                }
                c.into_iter().collect()
            })
            .collect();
        let mut total: BTreeMap<u32, usize> = BTreeMap::new();
        for c in &counts {
            for &(k, n) in c {
                *total.entry(k).or_insert(0) += n;
            }
        }
        let keys: Vec<u32> = total.keys().copied().collect();
        let mut starts = Vec::with_capacity(keys.len() + 1);
        starts.push(0);
        for n in total.values() {
            starts.push(starts[starts.len() - 1] + n);
        }
        // Every part's piece of every group it has: (start, length, part), then cut out of
        // `order` in the order of their starts.
        let mut cursor = starts[..keys.len()].to_vec();
        let mut at: Vec<(usize, usize, usize)> = Vec::new();
        for (p, c) in counts.iter().enumerate() {
            for &(k, n) in c {
                // Every part's key is a key.
                let g = keys.binary_search(&k).unwrap_or(0);
                at.push((cursor[g], n, p));
                cursor[g] += n;
            }
        }
        at.sort_unstable();
        let mut order = vec![0u32; values.len()];
        let mut pieces: Vec<Vec<&mut [u32]>> = counts.iter().map(|_| Vec::new()).collect();
        let mut rest = order.as_mut_slice();
        for &(_, n, p) in &at {
            let (piece, tail) = std::mem::take(&mut rest).split_at_mut(n);
            pieces[p].push(piece);
            rest = tail;
        }
        // A part's pieces came out in the order of its keys (the groups' order is the keys').
        pieces
            .into_par_iter()
            .zip(values.par_chunks(PART))
            .zip(counts.par_iter())
            .enumerate()
            .for_each(|(p, ((mut pieces, part), c))| {
                let mut i = p * PART;
                for run in part.chunk_by(|a, b| a == b) {
                    // Every run's key is one of the part's; its piece shrinks as it fills.
                    let s = c.binary_search_by_key(&run[0], |&(k, _)| k).unwrap_or(0);
                    let (head, tail) = std::mem::take(&mut pieces[s]).split_at_mut(run.len());
                    for (d, i) in head.iter_mut().zip(i..) {
                        *d = i as u32;
                    }
                    pieces[s] = tail;
                    i += run.len();
                }
            });
        Groups {
            keys,
            starts,
            order,
        }
    }

    fn len(&self) -> usize {
        self.keys.len()
    }

    /// The key and the items of group `g`.
    fn group(&self, g: usize) -> (u32, &[u32]) {
        (
            self.keys[g],
            &self.order[self.starts[g]..self.starts[g + 1]],
        )
    }
}

/// The physical groups the MSH writers declare, as `(dimension, physical tag, name)`: one
/// surface (dimension 2, tag `region + 1`) per region present and one curve (dimension 1, tag
/// `boundary tag + 1`) per boundary tag present, in increasing tag order.
pub fn physical_names(mesh: &Mesh, layout: &Layout) -> Vec<(u32, u32, String)> {
    let distinct = |v: &[u32]| {
        let mut d = v.to_vec();
        d.sort_unstable();
        d.dedup();
        d
    };
    let regions = distinct(&mesh.regions);
    let tags = distinct(&mesh.boundary_tags);
    let (surfaces, curves) = physical_group_names(layout, &regions, &tags);
    let mut out: Vec<(u32, u32, String)> = Vec::new();
    for (t, n) in tags.iter().zip(curves) {
        out.push((1, t + 1, n));
    }
    for (r, n) in regions.iter().zip(surfaces) {
        out.push((2, r + 1, n));
    }
    out
}

/// Replaces characters that would break a quoted name (in MSH or XML) and cuts it short.
fn sanitize(name: &str) -> String {
    let mut out = String::with_capacity(name.len().min(MAX_NAME_BYTES));
    for c in name.chars() {
        let c = if c == '"' || c == '\\' || c.is_control() || c == '\u{FFFE}' || c == '\u{FFFF}' {
            '_'
        } else {
            c
        };
        if out.len() + c.len_utf8() > MAX_NAME_BYTES {
            break;
        }
        out.push(c);
    }
    out
}

/// The name of each region in `regions` (sorted, distinct), made unique.
fn region_names(layout: &Layout, regions: &[u32]) -> Vec<String> {
    // material -> the one name all its features share, or None if they differ or are empty.
    let mut by_material: BTreeMap<u32, Option<&str>> = BTreeMap::new();
    for f in layout.features() {
        match by_material.entry(f.material) {
            Entry::Vacant(e) => {
                e.insert(Some(f.name.as_str()).filter(|n| !n.is_empty()));
            }
            Entry::Occupied(mut e) => {
                if *e.get() != Some(f.name.as_str()) {
                    e.insert(None);
                }
            }
        }
    }
    let names = regions.iter().map(|&r| {
        if r == 0 {
            let name = if layout.domain().is_some() {
                "substrate"
            } else {
                "outside"
            };
            return name.to_string();
        }
        let given = by_material
            .get(&r)
            .copied()
            .flatten()
            .map(sanitize)
            .filter(|n| !n.is_empty());
        given.unwrap_or_else(|| format!("material_{r}"))
    });
    unique(names.collect(), regions)
}

/// The names of the physical surfaces (regions, sorted and distinct) and curves (boundary tags,
/// sorted and distinct), unique across both dimensions (meshio keys its field data by name), so
/// a curve whose feature name is also a region's name gets `_<physical tag>` appended.
fn physical_group_names(
    layout: &Layout,
    regions: &[u32],
    tags: &[u32],
) -> (Vec<String>, Vec<String>) {
    let surfaces = region_names(layout, regions);
    let mut used: HashSet<String> = surfaces.iter().cloned().collect();
    let curves = unique_among(curve_names(layout, tags), tags, &mut used);
    (surfaces, curves)
}

/// The name of each boundary tag in `tags` (sorted, distinct), before cross-dimension checks.
fn curve_names(layout: &Layout, tags: &[u32]) -> Vec<String> {
    let names = tags.iter().map(|&t| {
        if t == BORDER_TAG {
            return "border".to_string();
        }
        let k = t - 1;
        let given = layout
            .features()
            .get(k as usize)
            .map(|f| sanitize(&f.name))
            .filter(|n| !n.is_empty());
        given.unwrap_or_else(|| format!("feature_{k}"))
    });
    names.collect()
}

/// Makes names unique: a name already taken gets `_<key + 1>` (its physical tag) appended,
/// and then `_` until it is free.
fn unique(names: Vec<String>, keys: &[u32]) -> Vec<String> {
    unique_among(names, keys, &mut HashSet::new())
}

/// [`unique`], also avoiding (and then adding to) the names in `used`.
fn unique_among(mut names: Vec<String>, keys: &[u32], used: &mut HashSet<String>) -> Vec<String> {
    for (name, &k) in names.iter_mut().zip(keys) {
        if used.contains(name.as_str()) {
            let mut candidate = format!("{name}_{}", k as u64 + 1);
            while used.contains(candidate.as_str()) {
                candidate.push('_');
            }
            *name = candidate;
        }
        used.insert(name.clone());
    }
    names
}

/// Writes an unsigned integer in decimal.
#[inline]
fn put_u64<W: Write>(w: &mut W, v: u64) -> std::io::Result<()> {
    let mut b = itoa::Buffer::new();
    w.write_all(b.format(v).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::Groups;
    use proptest::prelude::*;

    proptest! {
        /// The groups are a stable sort of the indices by value, over parts of the values
        /// (runs and keys spanning parts, keys in some parts only).
        #[test]
        fn groups_are_a_stable_sort(
            runs in prop::collection::vec((0u32..6, 1usize..40_000), 0..12),
        ) {
            let values: Vec<u32> = runs
                .iter()
                .flat_map(|&(v, n)| std::iter::repeat_n(v * 7919, n))
                .collect();
            let g = Groups::new(&values);
            let mut want: Vec<u32> = (0..values.len() as u32).collect();
            want.sort_by_key(|&i| values[i as usize]);
            let mut keys = values.clone();
            keys.sort_unstable();
            keys.dedup();
            prop_assert_eq!(&g.keys, &keys);
            prop_assert_eq!(&g.order, &want);
            for k in 0..g.len() {
                let (key, items) = g.group(k);
                prop_assert!(items.iter().all(|&i| values[i as usize] == key));
            }
        }
    }
}
