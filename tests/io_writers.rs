//! The output writers, read back by small hand-written readers: Gmsh MSH 4.1 (ASCII and
//! binary), VTU (ASCII and raw appended), SVG; determinism, atomic file writes, dispatch.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

use mortonmesh::{
    write_mesh, write_mesh_file, Error, Feature, Format, Layout, Mesh, Polygon, BORDER_TAG,
    SVG_MAX_TRIANGLES,
};

// ---------------------------------------------------------------------------------------------
// Test meshes

fn feat(name: &str, material: u32, polygons: Vec<Polygon>) -> Feature {
    Feature {
        name: name.into(),
        material,
        polygons,
    }
}

/// A board with repeated names, an empty name, conflicting names for one material, a hole,
/// a feature on the border of Q and a name that needs sanitizing.
fn board() -> (Layout, Mesh) {
    let ring = Polygon::new(
        vec![[30, 30], [50, 30], [50, 50], [30, 50]],
        vec![vec![[36, 36], [36, 44], [44, 44], [44, 36]]],
    );
    let diamond = Polygon::new(vec![[20, 10], [24, 14], [20, 18], [16, 14]], vec![]);
    let features = vec![
        feat("pad", 1, vec![Polygon::rect(2, 2, 10, 6)]),
        feat("via", 2, vec![diamond]),
        feat("", 3, vec![Polygon::rect(40, 0, 64, 8)]),
        feat("pad", 1, vec![Polygon::rect(2, 40, 8, 48)]),
        feat("ring", 4, vec![ring]),
        feat("a", 5, vec![Polygon::rect(2, 56, 6, 60)]),
        feat("b", 5, vec![Polygon::rect(10, 56, 14, 60)]),
        feat("say \"hi\"\n<&>", 6, vec![Polygon::rect(56, 56, 60, 60)]),
    ];
    let layout = Layout::new(6, features).unwrap();
    let mesh = Mesh::from_layout(&layout).unwrap();
    mesh.validate(&layout).unwrap();
    (layout, mesh)
}

const BOARD_SURFACES: [(u32, &str); 7] = [
    (0, "outside"),
    (1, "pad"),
    (2, "via"),
    (3, "material_3"),
    (4, "ring"),
    (5, "material_5"),
    (6, "say _hi__<&>"),
];

// Curve names avoid the surface names too (meshio keys its field data by name).
const BOARD_CURVES: [(u32, &str); 9] = [
    (BORDER_TAG, "border"),
    (1, "pad_2"),
    (2, "via_3"),
    (3, "feature_2"),
    (4, "pad_5"),
    (5, "ring_6"),
    (6, "a"),
    (7, "b"),
    (8, "say _hi__<&>_9"),
];

fn small() -> (Layout, Mesh) {
    let l = Layout::new(2, vec![feat("pad", 7, vec![Polygon::rect(1, 1, 3, 2)])]).unwrap();
    let m = Mesh::from_layout(&l).unwrap();
    (l, m)
}

/// A plain grid of `n × n` unit squares on U = 2^d, two triangles each, with the boundary of
/// one square tagged as feature 0 and the border of Q tagged as the border.
fn grid(d: u32, n: u32) -> Mesh {
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let mut m = Mesh {
        size_log2: d,
        ..Mesh::default()
    };
    for y in 0..=n {
        for x in 0..=n {
            m.vertices.push([x, y]);
        }
    }
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, e) = (id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1));
            m.triangles.extend([a, b, c, a, c, e]);
            m.regions.extend([(x + y) % 3, (x + y) % 3]);
        }
    }
    for (a, b) in [
        ((1, 1), (2, 1)),
        ((2, 1), (2, 2)),
        ((2, 2), (1, 2)),
        ((1, 2), (1, 1)),
    ] {
        m.boundary_edges.extend([id(a.0, a.1), id(b.0, b.1)]);
        m.boundary_tags.push(1);
    }
    for i in 0..n {
        m.boundary_edges.extend([id(i, 0), id(i + 1, 0)]);
        m.boundary_tags.push(BORDER_TAG);
    }
    m
}

fn write(mesh: &Mesh, layout: &Layout, format: Format) -> Vec<u8> {
    let mut out = Vec::new();
    write_mesh(mesh, layout, format, &mut out).unwrap();
    out
}

// ---------------------------------------------------------------------------------------------
// A small MSH 4.1 reader (ASCII and binary)

#[derive(Debug, PartialEq)]
struct Entity {
    tag: i32,
    bbox: [f64; 6],
    physicals: Vec<i32>,
    bounding: Vec<i32>,
}

#[derive(Debug, PartialEq)]
struct NodeBlock {
    dim: i32,
    tag: i32,
    tags: Vec<u64>,
    coords: Vec<[f64; 3]>,
}

#[derive(Debug, PartialEq)]
struct ElementBlock {
    dim: i32,
    tag: i32,
    kind: i32,
    elements: Vec<(u64, Vec<u64>)>,
}

#[derive(Debug, PartialEq)]
struct Msh {
    names: Vec<(i32, i32, String)>,
    points: usize,
    curves: Vec<Entity>,
    surfaces: Vec<Entity>,
    volumes: usize,
    nodes_header: [u64; 4],
    nodes: Vec<NodeBlock>,
    elements_header: [u64; 4],
    elements: Vec<ElementBlock>,
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    binary: bool,
}

impl Reader<'_> {
    fn line(&mut self) -> &str {
        let rest = &self.b[self.at..];
        let end = rest.iter().position(|&c| c == b'\n').expect("a newline");
        self.at += end + 1;
        std::str::from_utf8(&rest[..end]).expect("an ASCII line")
    }

    fn expect(&mut self, line: &str) {
        assert_eq!(self.line(), line);
    }

    fn token(&mut self) -> &str {
        while self.b[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        let start = self.at;
        while !self.b[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        std::str::from_utf8(&self.b[start..self.at]).unwrap()
    }

    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let v: [u8; N] = self.b[self.at..self.at + N].try_into().unwrap();
        self.at += N;
        v
    }

    fn size(&mut self) -> u64 {
        if self.binary {
            u64::from_le_bytes(self.bytes())
        } else {
            self.token().parse().unwrap()
        }
    }

    fn int(&mut self) -> i32 {
        if self.binary {
            i32::from_le_bytes(self.bytes())
        } else {
            self.token().parse().unwrap()
        }
    }

    fn double(&mut self) -> f64 {
        if self.binary {
            f64::from_le_bytes(self.bytes())
        } else {
            self.token().parse().unwrap()
        }
    }

    /// The end of a section with a (possibly binary) body.
    fn end(&mut self, section: &str) {
        if self.binary {
            assert_eq!(self.line(), "", "a newline after the binary data");
        } else {
            assert_eq!(self.line().trim(), "", "the end of the last line");
        }
        self.expect(&format!("$End{section}"));
    }
}

fn read_msh(bytes: &[u8]) -> Msh {
    let mut r = Reader {
        b: bytes,
        at: 0,
        binary: false,
    };
    r.expect("$MeshFormat");
    let head = r.line().to_string();
    match head.as_str() {
        "4.1 0 8" => {}
        "4.1 1 8" => {
            r.binary = true;
            assert_eq!(i32::from_le_bytes(r.bytes()), 1, "endianness check");
            r.expect("");
        }
        other => panic!("bad $MeshFormat line {other:?}"),
    }
    r.expect("$EndMeshFormat");
    let mut names = Vec::new();
    let mut section = r.line().to_string();
    if section == "$PhysicalNames" {
        let n: usize = r.line().parse().unwrap();
        for _ in 0..n {
            let l = r.line();
            let mut it = l.splitn(3, ' ');
            let dim: i32 = it.next().unwrap().parse().unwrap();
            let tag: i32 = it.next().unwrap().parse().unwrap();
            let q = it.next().unwrap();
            assert!(
                q.len() >= 2 && q.starts_with('"') && q.ends_with('"'),
                "{q}"
            );
            let name = &q[1..q.len() - 1];
            assert!(!name.contains('"'));
            names.push((dim, tag, name.to_string()));
        }
        r.expect("$EndPhysicalNames");
        section = r.line().to_string();
    }
    assert_eq!(section, "$Entities");
    let counts = [r.size(), r.size(), r.size(), r.size()];
    assert_eq!(counts[0], 0, "no point entities");
    assert_eq!(counts[3], 0, "no volumes");
    let entity = |r: &mut Reader| {
        let tag = r.int();
        let mut bbox = [0.0; 6];
        for b in &mut bbox {
            *b = r.double();
        }
        let np = r.size();
        let physicals = (0..np).map(|_| r.int()).collect();
        let nb = r.size();
        let bounding = (0..nb).map(|_| r.int()).collect();
        Entity {
            tag,
            bbox,
            physicals,
            bounding,
        }
    };
    let curves: Vec<Entity> = (0..counts[1]).map(|_| entity(&mut r)).collect();
    let surfaces: Vec<Entity> = (0..counts[2]).map(|_| entity(&mut r)).collect();
    r.end("Entities");

    r.expect("$Nodes");
    let nodes_header = [r.size(), r.size(), r.size(), r.size()];
    let mut nodes = Vec::new();
    for _ in 0..nodes_header[0] {
        let (dim, tag, parametric) = (r.int(), r.int(), r.int());
        assert_eq!(parametric, 0);
        let n = r.size();
        let tags = (0..n).map(|_| r.size()).collect();
        let coords = (0..n)
            .map(|_| [r.double(), r.double(), r.double()])
            .collect();
        nodes.push(NodeBlock {
            dim,
            tag,
            tags,
            coords,
        });
    }
    r.end("Nodes");

    r.expect("$Elements");
    let elements_header = [r.size(), r.size(), r.size(), r.size()];
    let mut elements = Vec::new();
    for _ in 0..elements_header[0] {
        let (dim, tag, kind) = (r.int(), r.int(), r.int());
        let per = match kind {
            1 => 2,
            2 => 3,
            k => panic!("element type {k}"),
        };
        let n = r.size();
        let elems = (0..n)
            .map(|_| (r.size(), (0..per).map(|_| r.size()).collect()))
            .collect();
        elements.push(ElementBlock {
            dim,
            tag,
            kind,
            elements: elems,
        });
    }
    r.end("Elements");
    assert_eq!(r.at, bytes.len(), "nothing after $EndElements");
    Msh {
        names,
        points: counts[0] as usize,
        curves,
        surfaces,
        volumes: counts[3] as usize,
        nodes_header,
        nodes,
        elements_header,
        elements,
    }
}

/// Checks that `f` describes `mesh` exactly, with the documented tag scheme and these names.
fn check_msh(f: &Msh, mesh: &Mesh, surfaces: &[(u32, &str)], curves: &[(u32, &str)]) {
    let n = mesh.vertices.len() as u64;
    let t = mesh.triangle_count() as u64;
    let e = mesh.boundary_tags.len() as u64;
    assert_eq!((f.points, f.volumes), (0, 0));

    // Physical names: dimension 1 then 2, tag = key + 1.
    let expected: Vec<(i32, i32, String)> = curves
        .iter()
        .map(|&(k, s)| (1, k as i32 + 1, s.to_string()))
        .chain(
            surfaces
                .iter()
                .map(|&(k, s)| (2, k as i32 + 1, s.to_string())),
        )
        .collect();
    assert_eq!(f.names, expected);

    // Entities: one per key, entity tag = physical tag = key + 1, exactly one physical tag.
    let ctags: Vec<i32> = f.curves.iter().map(|c| c.tag).collect();
    let stags: Vec<i32> = f.surfaces.iter().map(|c| c.tag).collect();
    assert_eq!(
        ctags,
        curves.iter().map(|c| c.0 as i32 + 1).collect::<Vec<_>>()
    );
    assert_eq!(
        stags,
        surfaces.iter().map(|c| c.0 as i32 + 1).collect::<Vec<_>>()
    );
    for en in f.curves.iter().chain(&f.surfaces) {
        assert_eq!(en.physicals, vec![en.tag]);
        assert!(en.bounding.is_empty());
    }

    // Nodes: one block, tags 1..=N, coordinates exact, z = 0, on an existing entity.
    assert_eq!(f.nodes_header, [1, n, 1, n]);
    assert_eq!(f.nodes.len(), 1);
    let nb = &f.nodes[0];
    assert_eq!(nb.dim, 2);
    assert_eq!(nb.tag, stags[0]);
    assert_eq!(nb.tags, (1..=n).collect::<Vec<_>>());
    for (c, v) in nb.coords.iter().zip(&mesh.vertices) {
        assert_eq!(*c, [v[0] as f64, v[1] as f64, 0.0]);
    }
    assert_eq!(nb.coords.len(), mesh.vertices.len());

    // Elements: triangle i is element i + 1, edge j is element T + j + 1.
    assert_eq!(
        f.elements_header,
        [(surfaces.len() + curves.len()) as u64, t + e, 1, t + e]
    );
    let mut seen = vec![false; (t + e) as usize];
    let ent_bbox: HashMap<(i32, i32), [f64; 6]> = f
        .curves
        .iter()
        .map(|c| ((1, c.tag), c.bbox))
        .chain(f.surfaces.iter().map(|s| ((2, s.tag), s.bbox)))
        .collect();
    let mut last_dim = 2;
    for b in &f.elements {
        assert!(b.dim <= last_dim, "surface blocks come first");
        last_dim = b.dim;
        assert_eq!(b.kind, if b.dim == 2 { 2 } else { 1 });
        let mut bbox = [f64::MAX, f64::MAX, 0.0, f64::MIN, f64::MIN, 0.0];
        let mut prev = 0;
        for (tag, nodes) in &b.elements {
            assert!(*tag > prev, "mesh order within a block");
            prev = *tag;
            let i = (*tag - 1) as usize;
            assert!(!seen[i], "element {tag} twice");
            seen[i] = true;
            let (want, key): (Vec<u64>, u32) = if b.dim == 2 {
                assert!((i as u64) < t);
                (
                    mesh.triangles[3 * i..3 * i + 3]
                        .iter()
                        .map(|&v| v as u64 + 1)
                        .collect(),
                    mesh.regions[i],
                )
            } else {
                let j = i - t as usize;
                (
                    mesh.boundary_edges[2 * j..2 * j + 2]
                        .iter()
                        .map(|&v| v as u64 + 1)
                        .collect(),
                    mesh.boundary_tags[j],
                )
            };
            assert_eq!(*nodes, want);
            assert_eq!(b.tag, key as i32 + 1);
            for &v in nodes {
                let c = nb.coords[(v - 1) as usize];
                bbox[0] = bbox[0].min(c[0]);
                bbox[1] = bbox[1].min(c[1]);
                bbox[3] = bbox[3].max(c[0]);
                bbox[4] = bbox[4].max(c[1]);
            }
        }
        assert_eq!(ent_bbox[&(b.dim, b.tag)], bbox, "bounding box of {}", b.tag);
    }
    assert!(seen.iter().all(|&s| s), "every element once");
}

#[test]
fn msh_ascii_reconstructs_the_mesh() {
    let (l, m) = board();
    let f = read_msh(&write(&m, &l, Format::Msh));
    check_msh(&f, &m, &BOARD_SURFACES, &BOARD_CURVES);
    // The feature on the border of Q: its border edges appear under both tags.
    let on_border = m.boundary_tags.iter().filter(|&&t| t == 3).count();
    assert!(on_border > 0);
}

#[test]
fn msh_binary_matches_ascii() {
    let (l, m) = board();
    let ascii = read_msh(&write(&m, &l, Format::Msh));
    let bin_bytes = write(&m, &l, Format::MshBinary);
    assert!(bin_bytes.starts_with(b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n"));
    let binary = read_msh(&bin_bytes);
    assert_eq!(ascii, binary);
    check_msh(&binary, &m, &BOARD_SURFACES, &BOARD_CURVES);

    let (l, m) = small();
    assert_eq!(
        read_msh(&write(&m, &l, Format::Msh)),
        read_msh(&write(&m, &l, Format::MshBinary))
    );
}

#[test]
fn msh_small_and_edge_cases() {
    let (l, m) = small();
    let f = read_msh(&write(&m, &l, Format::Msh));
    check_msh(
        &f,
        &m,
        &[(0, "outside"), (7, "pad")],
        &[(0, "border"), (1, "pad_2")],
    );

    // U = 1, no features: two triangles, four border edges.
    let l = Layout::empty(0).unwrap();
    let m = Mesh::from_layout(&l).unwrap();
    let f = read_msh(&write(&m, &l, Format::MshBinary));
    check_msh(&f, &m, &[(0, "outside")], &[(0, "border")]);

    // An empty mesh writes an empty but well-formed file.
    let m = Mesh::default();
    for format in [Format::Msh, Format::MshBinary] {
        let f = read_msh(&write(&m, &l, format));
        assert!(f.names.is_empty() && f.curves.is_empty() && f.surfaces.is_empty());
        assert_eq!(f.nodes_header, [0; 4]);
        assert_eq!(f.elements_header, [0; 4]);
    }

    // A feature named "outside" does not take region 0's name.
    let l = Layout::new(3, vec![feat("outside", 1, vec![Polygon::rect(1, 1, 3, 3)])]).unwrap();
    let m = Mesh::from_layout(&l).unwrap();
    let f = read_msh(&write(&m, &l, Format::Msh));
    check_msh(
        &f,
        &m,
        &[(0, "outside"), (1, "outside_2")],
        &[(0, "border"), (1, "outside_2_")],
    );
}

#[test]
fn msh_rejects_tags_beyond_int() {
    let (l, mut m) = small();
    m.regions[0] = i32::MAX as u32;
    let mut out = Vec::new();
    let e = write_mesh(&m, &l, Format::Msh, &mut out).unwrap_err();
    assert!(matches!(e, Error::FormatLimit { .. }), "{e}");
    assert!(out.is_empty(), "nothing written");
    m.regions[0] = i32::MAX as u32 - 1;
    let f = read_msh(&write(&m, &l, Format::MshBinary));
    assert_eq!(f.surfaces.last().unwrap().tag, i32::MAX);
    // VTU has no such limit.
    m.regions[0] = u32::MAX;
    let v = read_vtu(&write(&m, &l, Format::Vtu));
    assert_eq!(v.region[0], u32::MAX as f64);
}

// ---------------------------------------------------------------------------------------------
// A small VTU reader (ASCII inline and raw appended)

#[derive(Debug, PartialEq)]
struct Vtu {
    points: usize,
    cells: usize,
    xyz: Vec<f64>,
    connectivity: Vec<f64>,
    offsets: Vec<f64>,
    types: Vec<f64>,
    region: Vec<f64>,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')?;
    Some(&tag[i..i + j])
}

fn read_vtu(bytes: &[u8]) -> Vtu {
    // The XML part ends where the raw data begins.
    let marker = b"<AppendedData encoding=\"raw\">";
    let split = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .map(|i| i + marker.len());
    let xml_end = split.unwrap_or(bytes.len());
    let xml = std::str::from_utf8(&bytes[..xml_end]).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
    let root = &xml[xml.find("<VTKFile").unwrap()..];
    let root = &root[..root.find('>').unwrap()];
    assert_eq!(attr(root, "byte_order"), Some("LittleEndian"));
    assert_eq!(attr(root, "header_type"), Some("UInt64"));
    assert_eq!(attr(root, "version"), Some("1.0"));
    let piece = &xml[xml.find("<Piece ").unwrap()..];
    let piece = &piece[..piece.find('>').unwrap()];
    let points: usize = attr(piece, "NumberOfPoints").unwrap().parse().unwrap();
    let cells: usize = attr(piece, "NumberOfCells").unwrap().parse().unwrap();

    // Raw appended data: after '_', each array is a u64 byte count then the values.
    let data = split.map(|i| {
        let rest = &bytes[i..];
        let u = rest.iter().position(|&c| c == b'_').unwrap();
        assert!(rest[..u].iter().all(|c| c.is_ascii_whitespace()));
        let tail = b"\n</AppendedData>\n</VTKFile>\n";
        assert!(rest.ends_with(tail));
        &rest[u + 1..rest.len() - tail.len()]
    });
    let mut arrays: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut raw_end = 0;
    let mut s = xml;
    while let Some(i) = s.find("<DataArray ") {
        s = &s[i..];
        let end = s.find('>').unwrap();
        let tag = &s[..end];
        let name = attr(tag, "Name").unwrap().to_string();
        let ty = attr(tag, "type").unwrap();
        let values: Vec<f64> = match attr(tag, "format").unwrap() {
            "ascii" => {
                let close = s.find("</DataArray>").unwrap();
                s[end + 1..close]
                    .split_ascii_whitespace()
                    .map(|t| t.parse::<f64>().unwrap())
                    .collect()
            }
            "appended" => {
                assert!(tag.ends_with('/'));
                let d = data.expect("appended data");
                let off: usize = attr(tag, "offset").unwrap().parse().unwrap();
                assert_eq!(off, raw_end, "arrays are contiguous");
                let len = u64::from_le_bytes(d[off..off + 8].try_into().unwrap()) as usize;
                let body = &d[off + 8..off + 8 + len];
                raw_end = off + 8 + len;
                let (w, f): (usize, fn(&[u8]) -> f64) = match ty {
                    "Float64" => (8, |b| f64::from_le_bytes(b.try_into().unwrap())),
                    "Int64" => (8, |b| i64::from_le_bytes(b.try_into().unwrap()) as f64),
                    "UInt32" => (4, |b| u32::from_le_bytes(b.try_into().unwrap()) as f64),
                    "UInt8" => (1, |b| b[0] as f64),
                    t => panic!("type {t}"),
                };
                assert_eq!(len % w, 0);
                body.chunks_exact(w).map(f).collect()
            }
            other => panic!("format {other}"),
        };
        let expected_type = match name.as_str() {
            "Points" => "Float64",
            "connectivity" | "offsets" => "Int64",
            "types" => "UInt8",
            "region" => "UInt32",
            n => panic!("array {n}"),
        };
        assert_eq!(ty, expected_type);
        if name == "Points" {
            assert_eq!(attr(tag, "NumberOfComponents"), Some("3"));
        }
        arrays.insert(name, values);
        s = &s[end..];
    }
    if let Some(d) = data {
        assert_eq!(raw_end, d.len(), "no bytes after the last array");
    }
    let mut take = |n: &str| arrays.remove(n).unwrap_or_else(|| panic!("array {n}"));
    Vtu {
        points,
        cells,
        xyz: take("Points"),
        connectivity: take("connectivity"),
        offsets: take("offsets"),
        types: take("types"),
        region: take("region"),
    }
}

fn check_vtu(v: &Vtu, m: &Mesh) {
    let t = m.triangle_count();
    assert_eq!(v.points, m.vertices.len());
    assert_eq!(v.cells, t);
    let xyz: Vec<f64> = m
        .vertices
        .iter()
        .flat_map(|p| [p[0] as f64, p[1] as f64, 0.0])
        .collect();
    assert_eq!(v.xyz, xyz);
    let conn: Vec<f64> = m.triangles.iter().map(|&i| i as f64).collect();
    assert_eq!(v.connectivity, conn);
    assert_eq!(
        v.offsets,
        (1..=t).map(|i| (3 * i) as f64).collect::<Vec<_>>()
    );
    assert_eq!(v.types, vec![5.0; t]);
    assert_eq!(
        v.region,
        m.regions.iter().map(|&r| r as f64).collect::<Vec<_>>()
    );
}

#[test]
fn vtu_ascii_and_raw_reconstruct_the_mesh() {
    for (l, m) in [board(), small()] {
        let ascii = read_vtu(&write(&m, &l, Format::VtuAscii));
        let raw_bytes = write(&m, &l, Format::Vtu);
        let raw = read_vtu(&raw_bytes);
        check_vtu(&ascii, &m);
        check_vtu(&raw, &m);
        assert_eq!(ascii, raw);
        // A raw file holds NUL bytes, so no XML parser mistakes it for plain XML.
        assert!(raw_bytes.contains(&0));
    }
    let l = Layout::empty(0).unwrap();
    let m = Mesh::default();
    check_vtu(&read_vtu(&write(&m, &l, Format::Vtu)), &m);
    check_vtu(&read_vtu(&write(&m, &l, Format::VtuAscii)), &m);
}

// ---------------------------------------------------------------------------------------------
// SVG

/// Checks that tags nest and returns the element names in document order.
fn svg_elements(s: &str) -> Vec<String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find('<') {
        let text = &rest[..i];
        assert!(!text.contains('>'), "stray '>' in {text:?}");
        assert!(
            !text.contains('&') || text.contains("&amp;") || text.contains("&lt;"),
            "unescaped &"
        );
        rest = &rest[i..];
        if let Some(body) = rest.strip_prefix("<!--") {
            let end = body.find("-->").expect("closed comment");
            assert!(!body[..end].contains("--"));
            rest = &body[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("closed tag");
        let tag = &rest[1..end];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "nesting");
        } else {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            assert_eq!(tag.matches('"').count() % 2, 0, "quotes in <{tag}>");
            names.push(name.clone());
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        rest = &rest[end + 1..];
    }
    assert!(rest.trim().is_empty());
    assert!(stack.is_empty(), "unclosed {stack:?}");
    names
}

#[test]
fn svg_is_well_formed_with_region_paths() {
    let (l, m) = board();
    let s = String::from_utf8(write(&m, &l, Format::Svg)).unwrap();
    assert!(s.starts_with("<svg "));
    assert!(s.trim_end().ends_with("</svg>"));
    assert!(s.contains("viewBox=\"-1 -1 66 66\""));
    let names = svg_elements(&s);
    assert_eq!(names[0], "svg");
    let regions: HashSet<u32> = m.regions.iter().copied().collect();
    let paths: Vec<&str> = s.split("<path data-region=\"").skip(1).collect();
    assert_eq!(paths.len(), regions.len(), "one path per region");
    let mut triangles = 0;
    for p in &paths {
        let r: u32 = p[..p.find('"').unwrap()].parse().unwrap();
        assert!(regions.contains(&r));
        let d = attr(&p[p.find(" d=\"").unwrap()..], "d").unwrap();
        triangles += d.matches('Z').count();
        assert_eq!(d.matches('M').count(), d.matches('Z').count());
        // Integer coordinates inside Q, y flipped.
        for num in d
            .split(|c: char| !c.is_ascii_digit())
            .filter(|t| !t.is_empty())
        {
            assert!(num.parse::<u32>().unwrap() <= 64);
        }
    }
    assert_eq!(triangles, m.triangle_count());
    // The escaped name of region 6.
    assert!(s.contains("<title>say _hi__&lt;&amp;&gt; (region 6)</title>"));
    // Input boundaries: one subpath per non-border edge; the border of Q.
    let inputs = m.boundary_tags.iter().filter(|&&t| t != BORDER_TAG).count();
    let b = &s[s.find("<path fill=\"none\"").unwrap()..];
    let d = attr(b, "d").unwrap();
    assert_eq!(d.matches('M').count(), inputs);
    assert!(s.contains("<rect x=\"0\" y=\"0\" width=\"64\" height=\"64\" fill=\"none\""));
    assert!(!s.contains("too large"));

    // y points up: the vertex (0, 0) is drawn at (0, U).
    let (l, m) = small();
    let s = String::from_utf8(write(&m, &l, Format::Svg)).unwrap();
    assert!(s.contains("0 4") && !s.contains("M0 0L"));
    svg_elements(&s);
}

#[test]
fn svg_large_mesh_is_an_outline() {
    let n = 320; // 204 800 triangles
    let m = grid(9, n);
    assert!(m.triangle_count() > SVG_MAX_TRIANGLES);
    let l = Layout::empty(9).unwrap();
    let s = String::from_utf8(write(&m, &l, Format::Svg)).unwrap();
    svg_elements(&s);
    assert!(s.starts_with("<svg ") && s.trim_end().ends_with("</svg>"));
    assert!(!s.contains("data-region"));
    assert!(s.contains("mesh too large to draw: 204800 triangles"));
    assert!(s.contains("<text "));
    let b = &s[s.find("<path fill=\"none\"").unwrap()..];
    assert_eq!(attr(b, "d").unwrap().matches('M').count(), 4);
    assert!(s.len() < 10_000);

    // Just under the cap it draws every triangle.
    let m = grid(9, 316); // 199 712 triangles
    assert!(m.triangle_count() <= SVG_MAX_TRIANGLES);
    let s = String::from_utf8(write(&m, &l, Format::Svg)).unwrap();
    assert_eq!(s.matches("<path data-region").count(), 3);
    assert_eq!(s.matches('Z').count(), m.triangle_count());
    assert!(!s.contains("too large"));
}

// ---------------------------------------------------------------------------------------------
// Determinism, dispatch, errors, atomic files

const ALL: [Format; 5] = [
    Format::Msh,
    Format::MshBinary,
    Format::Vtu,
    Format::VtuAscii,
    Format::Svg,
];

#[test]
fn output_is_deterministic() {
    let (l, m) = board();
    for f in ALL {
        let a = write(&m, &l, f);
        let b = write(&m, &l, f);
        assert_eq!(a, b, "{f:?}");
        // Also across a fresh mesh build.
        let m2 = Mesh::from_layout(&l).unwrap();
        assert_eq!(a, write(&m2, &l, f), "{f:?}");
    }
}

#[test]
fn formats_by_extension_and_name() {
    let p = |s: &str| Format::from_path(Path::new(s));
    assert_eq!(p("a.msh").unwrap(), Format::Msh);
    assert_eq!(p("dir.x/a.MSH").unwrap(), Format::Msh);
    assert_eq!(p("a.vtu").unwrap(), Format::Vtu);
    assert_eq!(p("a.Vtu").unwrap(), Format::Vtu);
    assert_eq!(p("/tmp/a.b.svg").unwrap(), Format::Svg);
    for bad in ["a.txt", "a", "msh", ".msh", "a.msh.gz", ""] {
        assert!(
            matches!(p(bad), Err(Error::UnknownFormat { .. })),
            "{bad:?}"
        );
    }
    for f in ALL {
        assert_eq!(Format::from_name(f.name()), Some(f));
        assert_eq!(
            Format::from_path(Path::new(&format!("x.{}", f.extension()))).unwrap() == f,
            matches!(f, Format::Msh | Format::Vtu | Format::Svg)
        );
    }
    assert_eq!(Format::from_name("stl"), None);
}

#[test]
fn broken_meshes_are_rejected_before_writing() {
    let (l, m) = small();
    type Mutation = Box<dyn Fn(&mut Mesh)>;
    let cases: Vec<Mutation> = vec![
        Box::new(|b| b.triangles[4] = 1000),
        Box::new(|b| {
            b.triangles.pop();
        }),
        Box::new(|b| {
            b.regions.pop();
        }),
        Box::new(|b| {
            b.boundary_tags.pop();
        }),
        Box::new(|b| b.boundary_edges[1] = 99),
        Box::new(|b| b.vertices[0] = [5, 0]),
        Box::new(|b| b.size_log2 = 3),
        Box::new(|b| b.size_log2 = 40),
    ];
    for (i, f) in cases.iter().enumerate() {
        let mut b = m.clone();
        f(&mut b);
        for format in ALL {
            let mut out = Vec::new();
            let e = write_mesh(&b, &l, format, &mut out).unwrap_err();
            assert!(
                matches!(e, Error::InvalidMesh(_) | Error::DomainTooDeep { .. }),
                "case {i}: {e}"
            );
            assert!(out.is_empty());
        }
    }
    // Vertices without any element cannot go into an MSH entity.
    let mut b = Mesh {
        size_log2: l.size_log2(),
        ..Mesh::default()
    };
    b.vertices.push([1, 1]);
    assert!(matches!(
        write_mesh(&b, &l, Format::Msh, Vec::new()),
        Err(Error::InvalidMesh(_))
    ));
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mortonmesh-io-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn listing(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn file_writes_are_atomic() {
    let d = scratch("atomic");
    let (l, m) = board();

    // Every format to a file equals the stream output.
    for f in ALL {
        let p = d.join(format!("out-{}.{}", f.name(), f.extension()));
        write_mesh_file(&p, &m, &l, f).unwrap();
        assert_eq!(fs::read(&p).unwrap(), write(&m, &l, f), "{f:?}");
    }
    assert_eq!(listing(&d).len(), ALL.len(), "no temporary files left");

    // Replacing an existing file.
    let p = d.join("board.msh");
    fs::write(&p, b"old contents").unwrap();
    let format = Format::from_path(&p).unwrap();
    write_mesh_file(&p, &m, &l, format).unwrap();
    assert_eq!(fs::read(&p).unwrap(), write(&m, &l, Format::Msh));

    // A directory that does not exist: an error, and nothing is created.
    let missing = d.join("no/such/dir/out.vtu");
    let e = write_mesh_file(&missing, &m, &l, Format::Vtu).unwrap_err();
    match &e {
        Error::WriteFile { path, kind, .. } => {
            assert_eq!(path, &missing);
            assert_eq!(*kind, std::io::ErrorKind::NotFound);
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("out.vtu"));
    assert!(!d.join("no").exists());

    // The target is a directory: the rename fails, the temporary file is removed.
    let dir_target = d.join("taken.svg");
    fs::create_dir(&dir_target).unwrap();
    let e = write_mesh_file(&dir_target, &m, &l, Format::Svg).unwrap_err();
    assert!(matches!(e, Error::WriteFile { .. }), "{e}");
    assert!(dir_target.is_dir());
    assert!(fs::read_dir(&dir_target).unwrap().next().is_none());

    // A broken mesh: no file at all, the old file untouched.
    let mut b = m.clone();
    b.regions.pop();
    let e = write_mesh_file(&p, &b, &l, Format::Msh).unwrap_err();
    assert!(matches!(e, Error::InvalidMesh(_)));
    assert_eq!(fs::read(&p).unwrap(), write(&m, &l, Format::Msh));

    // A format limit found after the temporary file exists: it is removed, old file kept.
    let mut b = m.clone();
    b.regions[0] = u32::MAX;
    let e = write_mesh_file(&p, &b, &l, Format::MshBinary).unwrap_err();
    assert!(matches!(e, Error::FormatLimit { .. }));
    assert_eq!(fs::read(&p).unwrap(), write(&m, &l, Format::Msh));

    // A path with no file name.
    assert!(matches!(
        write_mesh_file(Path::new("/"), &m, &l, Format::Svg),
        Err(Error::WriteFile { .. })
    ));

    let names = listing(&d);
    assert!(
        names.iter().all(|n| !n.ends_with(".tmp")),
        "temporary files left: {names:?}"
    );
    assert_eq!(names.len(), ALL.len() + 2);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn stream_errors_are_typed() {
    struct Full(usize);
    impl std::io::Write for Full {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            if self.0 == 0 {
                return Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "full"));
            }
            let n = b.len().min(self.0);
            self.0 -= n;
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let (l, m) = board();
    for f in ALL {
        let e = write_mesh(&m, &l, f, Full(100)).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Write {
                    kind: std::io::ErrorKind::StorageFull,
                    ..
                }
            ),
            "{f:?}: {e}"
        );
    }
}
