//! SVG pictures of a mesh (see [`super::write_mesh`]).

use std::io::{self, Write};

use super::{put_u64, region_names, Groups};
use crate::layout::geom::Layout;
use crate::mesh::{Mesh, BORDER_TAG};

/// The largest mesh [`Format::Svg`](super::Format::Svg) draws triangle by triangle; larger
/// meshes are drawn as an outline (input boundaries and the border of Q) with a note.
pub const SVG_MAX_TRIANGLES: usize = 200_000;

/// Fill of region 0 (outside every feature).
const OUTSIDE: &str = "#f2f2f2";

/// Fill of region 0 inside a mesh domain (the board's substrate).
const SUBSTRATE: &str = "#e4ecd4";

/// Fills of regions 1, 2, …, repeating.
const PALETTE: [&str; 12] = [
    "#8fb8de", "#f4a261", "#90c978", "#e76f7a", "#b49bd6", "#c8a27a", "#f2a7cf", "#a8a8a8",
    "#d4d46a", "#6cc5c9", "#ffd27f", "#9fd4a3",
];

/// Subpaths per line of path data.
const PER_LINE: usize = 8;

/// Writes the mesh (already checked) as SVG.
pub(super) fn write<W: Write>(mesh: &Mesh, layout: &Layout, w: &mut W) -> io::Result<()> {
    let u = 1u64 << mesh.size_log2;
    let t = mesh.regions.len();
    let outline = t > SVG_MAX_TRIANGLES;
    // The picture shows Q, or only the domain's bounding box (y pointing up).
    let [x0, y0, x1, y1] = match layout.domain() {
        None => [0, 0, u, u],
        Some(d) => {
            let vs = || d.iter().flat_map(|p| &p.rings).flatten();
            let lo = |c: usize| vs().map(|v| v[c]).min().unwrap_or(0) as u64;
            let hi = |c: usize| vs().map(|v| v[c]).max().unwrap_or(u as i64) as u64;
            [lo(0), lo(1), hi(0), hi(1)]
        }
    };
    let (wide, high) = ((x1 - x0).max(1), (y1 - y0).max(1));
    let margin = (wide.max(high) >> 6).max(1);
    let (vw, vh) = (wide + 2 * margin, high + 2 * margin);
    let (top, left) = (u - y1, x0);
    let height_px = (1024 * vh).div_ceil(vw).max(1);

    // The header is written once: plain formatting, no need for the streaming helpers.
    write!(
        w,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"1024\" height=\"{height_px}\" \
         viewBox=\"{} {} {vw} {vh}\">\n\
         <!-- mortonmesh: U = {u}, {t} triangles, {} boundary edges; y points up -->\n",
        left as i64 - margin as i64,
        top as i64 - margin as i64,
        mesh.boundary_tags.len()
    )?;
    if outline {
        writeln!(
            w,
            "<!-- mesh too large to draw: {t} triangles (limit {SVG_MAX_TRIANGLES}); outline only -->"
        )?;
    }
    // Background.
    writeln!(
        w,
        "<rect x=\"{}\" y=\"{}\" width=\"{vw}\" height=\"{vh}\" fill=\"#ffffff\"/>",
        left as i64 - margin as i64,
        top as i64 - margin as i64,
    )?;

    let y = |v: u32| u - v as u64;
    let point = |w: &mut W, c: u8, i: u32| -> io::Result<()> {
        let p = mesh.vertices[i as usize];
        w.write_all(&[c])?;
        put_u64(w, p[0] as u64)?;
        w.write_all(b" ")?;
        put_u64(w, y(p[1]))
    };

    if !outline {
        let groups = Groups::new(&mesh.regions);
        let names = region_names(layout, &groups.keys);
        w.write_all(b"<g stroke=\"#505050\" stroke-width=\"0.3\" stroke-linejoin=\"round\">\n")?;
        for g in 0..groups.len() {
            let (r, items) = groups.group(g);
            let fill = if r == 0 && layout.domain().is_some() {
                SUBSTRATE
            } else if r == 0 {
                OUTSIDE
            } else {
                PALETTE[(r as usize - 1) % PALETTE.len()]
            };
            w.write_all(b"<path data-region=\"")?;
            put_u64(w, r as u64)?;
            w.write_all(b"\" fill=\"")?;
            w.write_all(fill.as_bytes())?;
            w.write_all(b"\" vector-effect=\"non-scaling-stroke\" d=\"")?;
            for (j, &i) in items.iter().enumerate() {
                if j > 0 && j % PER_LINE == 0 {
                    w.write_all(b"\n")?;
                }
                let at = i as usize * 3;
                let tri = &mesh.triangles[at..at + 3];
                point(w, b'M', tri[0])?;
                point(w, b'L', tri[1])?;
                point(w, b'L', tri[2])?;
                w.write_all(b"Z")?;
            }
            w.write_all(b"\"><title>")?;
            escape(w, names.get(g).map(String::as_str).unwrap_or(""))?;
            w.write_all(b" (region ")?;
            put_u64(w, r as u64)?;
            w.write_all(b")</title></path>\n")?;
        }
        w.write_all(b"</g>\n")?;
    }

    // Input boundaries, bold, on top.
    if mesh.boundary_tags.iter().any(|&t| t != BORDER_TAG) {
        boundaries(mesh, w, &point, false)?;
    }

    // The border of Q, or the domain's boundary.
    if layout.domain().is_some() {
        boundaries(mesh, w, &point, true)?;
    } else {
        w.write_all(b"<rect x=\"0\" y=\"0\" width=\"")?;
        put_u64(w, u)?;
        w.write_all(b"\" height=\"")?;
        put_u64(w, u)?;
        w.write_all(b"\" fill=\"none\" stroke=\"#000000\" stroke-width=\"2\" vector-effect=\"non-scaling-stroke\"/>\n")?;
    }

    if outline {
        let size = (u / 64).max(1);
        w.write_all(b"<text x=\"")?;
        put_u64(w, u / 64)?;
        w.write_all(b"\" y=\"")?;
        put_u64(w, u / 64 + size)?;
        w.write_all(b"\" font-family=\"sans-serif\" font-size=\"")?;
        put_u64(w, size)?;
        w.write_all(b"\" fill=\"#b00000\">mesh too large to draw: ")?;
        put_u64(w, t as u64)?;
        w.write_all(b" triangles (limit ")?;
        put_u64(w, SVG_MAX_TRIANGLES as u64)?;
        w.write_all(b"); input boundaries and the border of Q only</text>\n")?;
    }
    w.write_all(b"</svg>\n")
}

/// The input boundary edges (tags other than [`BORDER_TAG`]), or with `border` the
/// [`BORDER_TAG`] ones (the domain's boundary), in one bold path.
fn boundaries<W: Write>(
    mesh: &Mesh,
    w: &mut W,
    point: &impl Fn(&mut W, u8, u32) -> io::Result<()>,
    border: bool,
) -> io::Result<()> {
    let width: &[u8] = if border { b"2" } else { b"1.6" };
    w.write_all(b"<path fill=\"none\" stroke=\"#000000\" stroke-width=\"")?;
    w.write_all(width)?;
    w.write_all(b"\" stroke-linecap=\"round\" vector-effect=\"non-scaling-stroke\" d=\"")?;
    let mut j = 0usize;
    for (e, &tag) in mesh.boundary_edges.chunks_exact(2).zip(&mesh.boundary_tags) {
        if (tag == BORDER_TAG) != border {
            continue;
        }
        if j > 0 && j % PER_LINE == 0 {
            w.write_all(b"\n")?;
        }
        point(w, b'M', e[0])?;
        point(w, b'L', e[1])?;
        j += 1;
    }
    let title: &[u8] = if border {
        b"domain boundary"
    } else {
        b"input boundaries"
    };
    w.write_all(b"\"><title>")?;
    w.write_all(title)?;
    w.write_all(b"</title></path>\n")?;

    Ok(())
}

/// Writes `s` as XML character data.
fn escape<W: Write>(w: &mut W, s: &str) -> io::Result<()> {
    let mut from = 0;
    for (i, c) in s.char_indices() {
        let rep: &[u8] = match c {
            '&' => b"&amp;",
            '<' => b"&lt;",
            '>' => b"&gt;",
            _ => continue,
        };
        w.write_all(&s.as_bytes()[from..i])?;
        w.write_all(rep)?;
        from = i + 1;
    }
    w.write_all(&s.as_bytes()[from..])
}
