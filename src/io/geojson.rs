//! Writing a layout back as GeoJSON in the input format (SPEC, "Input file").

use std::io::Write;

use crate::error::Error;
use crate::layout::geom::{Layout, Polygon};

use super::{put_u64, stream_error};

/// Writes `layout` as a GeoJSON FeatureCollection with the foreign member `size`: one Feature
/// per feature (a Polygon if it has one polygon, else a MultiPolygon), rings closed by repeating
/// their first position, `properties` holding `name` and `material`, and the mesh domain, if
/// any, as the top-level member `domain` (SPEC, "The mesh domain"). Reading it back gives the
/// same layout.
///
/// ```
/// use mortonmesh::{write_geojson, Feature, Layout, Polygon};
/// let pad = Feature { name: "pad".into(), material: 1, polygons: vec![Polygon::rect(0, 0, 2, 1)] };
/// let mut out = Vec::new();
/// write_geojson(&Layout::new(2, vec![pad])?, &mut out)?;
/// let text = String::from_utf8(out).unwrap();
/// assert!(text.starts_with(r#"{"type":"FeatureCollection","size":4,"#));
/// assert!(text.contains("[[0,0],[2,0],[2,1],[0,1],[0,0]]"));
/// # Ok::<(), mortonmesh::Error>(())
/// ```
pub fn write_geojson<W: Write>(layout: &Layout, w: W) -> Result<(), Error> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, w);
    emit(layout, &mut w)
        .and_then(|_| w.flush())
        .map_err(stream_error)
}

fn emit<W: Write>(layout: &Layout, w: &mut W) -> std::io::Result<()> {
    w.write_all(br#"{"type":"FeatureCollection","size":"#)?;
    put_u64(w, layout.size())?;
    w.write_all(br#","features":["#)?;
    for (fi, f) in layout.features().iter().enumerate() {
        if fi > 0 {
            w.write_all(b",\n")?;
        }
        let name = serde_json::to_string(&f.name).map_err(std::io::Error::other)?;
        write!(
            w,
            r#"{{"type":"Feature","properties":{{"name":{name},"material":{}}},"geometry":{{"type":"{}","coordinates":"#,
            f.material,
            if f.polygons.len() == 1 {
                "Polygon"
            } else {
                "MultiPolygon"
            }
        )?;
        coordinates(w, &f.polygons)?;
        w.write_all(b"}}")?;
    }
    w.write_all(b"]")?;
    if let Some(domain) = layout.domain() {
        let kind = if domain.len() == 1 {
            "Polygon"
        } else {
            "MultiPolygon"
        };
        write!(w, r#","domain":{{"type":"{kind}","coordinates":"#)?;
        coordinates(w, domain)?;
        w.write_all(b"}")?;
    }
    w.write_all(b"}\n")
}

/// The `coordinates` of a Polygon (one polygon) or MultiPolygon, rings closed.
fn coordinates<W: Write>(w: &mut W, polygons: &[Polygon]) -> std::io::Result<()> {
    let multi = polygons.len() != 1;
    if multi {
        w.write_all(b"[")?;
    }
    for (pi, p) in polygons.iter().enumerate() {
        if pi > 0 {
            w.write_all(b",")?;
        }
        w.write_all(b"[")?;
        for (ri, r) in p.rings.iter().enumerate() {
            if ri > 0 {
                w.write_all(b",")?;
            }
            w.write_all(b"[")?;
            for (vi, v) in r.iter().chain(r.first()).enumerate() {
                if vi > 0 {
                    w.write_all(b",")?;
                }
                w.write_all(b"[")?;
                put_u64(w, v[0] as u64)?;
                w.write_all(b",")?;
                put_u64(w, v[1] as u64)?;
                w.write_all(b"]")?;
            }
            w.write_all(b"]")?;
        }
        w.write_all(b"]")?;
    }
    if multi {
        w.write_all(b"]")?;
    }
    Ok(())
}
