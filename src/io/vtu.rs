//! VTK XML unstructured grid (`.vtu`): raw appended binary or ASCII.

use std::io::{self, Write};

use super::blocks::{dec, dec_line, write_blocks, BLOCK};
use super::put_u64;
use crate::mesh::Mesh;

/// `VTK_TRIANGLE`.
const VTK_TRIANGLE: u8 = 5;

/// Values per line in ASCII scalar arrays.
const PER_LINE: usize = 16;
// Each block of `write_blocks` starts a line.
const _: () = assert!(BLOCK % PER_LINE == 0);

/// One data array: XML attributes and its size in bytes when binary.
struct Array {
    head: &'static str,
    bytes: u64,
}

/// Writes the mesh (already checked) as a `.vtu` file.
pub(super) fn write<W: Write>(mesh: &Mesh, binary: bool, w: &mut W) -> io::Result<()> {
    let n = mesh.vertices.len() as u64;
    let t = mesh.regions.len() as u64;
    let arrays = [
        Array {
            head: r#"type="Float64" Name="Points" NumberOfComponents="3""#,
            bytes: n * 24,
        },
        Array {
            head: r#"type="Int64" Name="connectivity""#,
            bytes: t * 24,
        },
        Array {
            head: r#"type="Int64" Name="offsets""#,
            bytes: t * 8,
        },
        Array {
            head: r#"type="UInt8" Name="types""#,
            bytes: t,
        },
        Array {
            head: r#"type="UInt32" Name="region""#,
            bytes: t * 4,
        },
    ];
    w.write_all(
        b"<?xml version=\"1.0\"?>\n\
          <VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
          <UnstructuredGrid>\n<Piece NumberOfPoints=\"",
    )?;
    put_u64(w, n)?;
    w.write_all(b"\" NumberOfCells=\"")?;
    put_u64(w, t)?;
    w.write_all(b"\">\n")?;
    let mut offset = 0u64;
    for (k, a) in arrays.iter().enumerate() {
        w.write_all(match k {
            0 => b"<Points>\n" as &[u8],
            1 => b"<Cells>\n",
            4 => b"<CellData Scalars=\"region\">\n",
            _ => b"",
        })?;
        w.write_all(b"<DataArray ")?;
        w.write_all(a.head.as_bytes())?;
        if binary {
            w.write_all(b" format=\"appended\" offset=\"")?;
            put_u64(w, offset)?;
            w.write_all(b"\"/>\n")?;
            offset += 8 + a.bytes;
        } else {
            w.write_all(b" format=\"ascii\">\n")?;
            ascii_array(mesh, k, w)?;
            w.write_all(b"</DataArray>\n")?;
        }
        w.write_all(match k {
            0 => b"</Points>\n" as &[u8],
            3 => b"</Cells>\n",
            4 => b"</CellData>\n",
            _ => b"",
        })?;
    }
    w.write_all(b"</Piece>\n</UnstructuredGrid>\n")?;
    if binary {
        w.write_all(b"<AppendedData encoding=\"raw\">\n_")?;
        for (k, a) in arrays.iter().enumerate() {
            w.write_all(&a.bytes.to_le_bytes())?;
            raw_array(mesh, k, w)?;
        }
        w.write_all(b"\n</AppendedData>\n")?;
    }
    w.write_all(b"</VTKFile>\n")
}

/// Array `k` in little-endian binary.
fn raw_array<W: Write>(mesh: &Mesh, k: usize, w: &mut W) -> io::Result<()> {
    let (vs, ts, rs) = (&mesh.vertices, &mesh.triangles, &mesh.regions);
    let le = |buf: &mut Vec<u8>, b: &[u8]| buf.extend_from_slice(b);
    match k {
        0 => write_blocks(w, vs.len(), |r, buf| {
            for v in &vs[r] {
                for c in [f64::from(v[0]), f64::from(v[1]), 0.0] {
                    le(buf, &c.to_le_bytes());
                }
            }
        }),
        1 => write_blocks(w, ts.len(), |r, buf| {
            ts[r]
                .iter()
                .for_each(|&v| le(buf, &i64::from(v).to_le_bytes()))
        }),
        2 => write_blocks(w, rs.len(), |r, buf| {
            r.for_each(|i| le(buf, &(3 * (i as i64 + 1)).to_le_bytes()))
        }),
        3 => write_blocks(w, rs.len(), |r, buf| {
            buf.resize(buf.len() + r.len(), VTK_TRIANGLE)
        }),
        _ => write_blocks(w, rs.len(), |r, buf| {
            rs[r].iter().for_each(|&v| le(buf, &v.to_le_bytes()))
        }),
    }
}

/// Array `k` in ASCII.
fn ascii_array<W: Write>(mesh: &Mesh, k: usize, w: &mut W) -> io::Result<()> {
    let (vs, ts, rs) = (&mesh.vertices, &mesh.triangles, &mesh.regions);
    match k {
        0 => write_blocks(w, vs.len(), |r, buf| {
            vs[r]
                .iter()
                .for_each(|v| dec_line(buf, &[v[0] as u64, v[1] as u64, 0]))
        }),
        1 => write_blocks(w, ts.len() / 3, |r, buf| {
            for t in ts[3 * r.start..3 * r.end].chunks_exact(3) {
                dec_line(buf, &[t[0] as u64, t[1] as u64, t[2] as u64]);
            }
        }),
        2 => rows(w, rs.len(), |i| 3 * (i as u64 + 1)),
        3 => rows(w, rs.len(), |_| VTK_TRIANGLE as u64),
        _ => rows(w, rs.len(), |i| rs[i] as u64),
    }
}

/// Scalars `value(0..n)`, [`PER_LINE`] to a line (the blocks start at multiples of it).
fn rows<W: Write>(w: &mut W, n: usize, value: impl Fn(usize) -> u64 + Sync) -> io::Result<()> {
    write_blocks(w, n, |r, buf| {
        for i in r {
            if i % PER_LINE > 0 {
                buf.push(b' ');
            }
            dec(buf, value(i));
            if i % PER_LINE == PER_LINE - 1 || i + 1 == n {
                buf.push(b'\n');
            }
        }
    })
}
