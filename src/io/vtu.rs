//! VTK XML unstructured grid (`.vtu`): raw appended binary or ASCII.

use std::io::{self, Write};

use super::put_u64;
use crate::mesh::Mesh;

/// `VTK_TRIANGLE`.
const VTK_TRIANGLE: u8 = 5;

/// Values per line in ASCII scalar arrays.
const PER_LINE: usize = 16;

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
    match k {
        0 => {
            for v in &mesh.vertices {
                w.write_all(&f64::from(v[0]).to_le_bytes())?;
                w.write_all(&f64::from(v[1]).to_le_bytes())?;
                w.write_all(&0f64.to_le_bytes())?;
            }
        }
        1 => {
            for &v in &mesh.triangles {
                w.write_all(&i64::from(v).to_le_bytes())?;
            }
        }
        2 => {
            for i in 1..=mesh.regions.len() as i64 {
                w.write_all(&(3 * i).to_le_bytes())?;
            }
        }
        3 => {
            // In chunks: one write per block of cells rather than per cell.
            let block = [VTK_TRIANGLE; 4096];
            let mut left = mesh.regions.len();
            while left > 0 {
                let m = left.min(block.len());
                w.write_all(&block[..m])?;
                left -= m;
            }
        }
        _ => {
            for &r in &mesh.regions {
                w.write_all(&r.to_le_bytes())?;
            }
        }
    }
    Ok(())
}

/// Array `k` in ASCII.
fn ascii_array<W: Write>(mesh: &Mesh, k: usize, w: &mut W) -> io::Result<()> {
    match k {
        0 => {
            for v in &mesh.vertices {
                put_u64(w, v[0] as u64)?;
                w.write_all(b" ")?;
                put_u64(w, v[1] as u64)?;
                w.write_all(b" 0\n")?;
            }
            Ok(())
        }
        1 => {
            for t in mesh.triangles.chunks_exact(3) {
                put_u64(w, t[0] as u64)?;
                w.write_all(b" ")?;
                put_u64(w, t[1] as u64)?;
                w.write_all(b" ")?;
                put_u64(w, t[2] as u64)?;
                w.write_all(b"\n")?;
            }
            Ok(())
        }
        2 => rows(w, (1..=mesh.regions.len() as u64).map(|i| 3 * i)),
        3 => rows(w, mesh.regions.iter().map(|_| VTK_TRIANGLE as u64)),
        _ => rows(w, mesh.regions.iter().map(|&r| r as u64)),
    }
}

/// Scalars, [`PER_LINE`] to a line.
fn rows<W: Write>(w: &mut W, values: impl Iterator<Item = u64>) -> io::Result<()> {
    let mut col = 0;
    for v in values {
        if col > 0 {
            w.write_all(b" ")?;
        }
        put_u64(w, v)?;
        col += 1;
        if col == PER_LINE {
            w.write_all(b"\n")?;
            col = 0;
        }
    }
    if col > 0 {
        w.write_all(b"\n")?;
    }
    Ok(())
}
