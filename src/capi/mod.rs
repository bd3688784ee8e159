//! The C ABI: `mm_*` functions over an opaque `mm_mesh`, declared in `src/capi/mortonmesh.h`
//! (generated from this file by cbindgen; `tests/capi.rs` fails when it is stale).
//!
//! Thin on purpose: each entry converts its arguments, calls the Rust API ([`crate::Mesher`],
//! [`crate::LayoutBuilder`], [`crate::Mesh::locate`], [`crate::write_mesh_file`]) and converts
//! the result. Every entry runs inside `catch_unwind`, checks every pointer for NULL, and
//! reports errors as a code and a message, so that nothing a C caller passes makes it crash
//! (short of pointers to memory that is not there: those C cannot check either).
#![allow(non_camel_case_types)]
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{c_char, c_int, c_uint, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use crate::layout::{InputErrorKind, LayoutBuilder, Rings};
use crate::{
    output_format, write_mesh_file, Balance, Error, KicadOptions, Layout, Mesh, Mesher,
    MesherError, MesherOptions, Threads,
};

/// Success.
pub const MM_OK: c_int = 0;
/// A bug or an environment failure (a thread pool that cannot start); the message says which.
pub const MM_ERR_INTERNAL: c_int = 1;
/// The input is not a valid layout (the message is the command line's), or is too large.
pub const MM_ERR_INPUT: c_int = 2;
/// A bad argument: a NULL pointer, a bad option, offsets that do not fit, an unknown file
/// extension.
pub const MM_ERR_USAGE: c_int = 3;
/// A file could not be read or written.
pub const MM_ERR_IO: c_int = 4;

/// `mm_options.balance`: edge balance (the book's, the default).
pub const MM_BALANCE_EDGE: c_int = 0;
/// `mm_options.balance`: edge and corner balance.
pub const MM_BALANCE_CORNER: c_int = 1;

/// How to mesh. A NULL `const mm_options *` means `{MM_BALANCE_EDGE, 0}`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct mm_options {
    /// `MM_BALANCE_EDGE` or `MM_BALANCE_CORNER`.
    pub balance: c_int,
    /// Worker threads; 0 = all cores.
    pub threads: c_uint,
}

/// Polygons with holes as flat arrays (a feature's geometry, or the mesh domain).
///
/// Polygon `p` (`0 <= p < polygon_count`) has the rings `polygon_starts[p] .. polygon_starts[p + 1]`
/// (so `polygon_starts` has `polygon_count + 1` entries): its outer ring first, then its holes.
/// Ring `r` has the points `ring_starts[r] .. ring_starts[r + 1]`, and point `k` is
/// `(points[2k], points[2k + 1])`. Rings may be open or closed (last point equal to the first).
/// Offsets must not decrease; the arrays must be as long as the offsets say.
///
/// For example, one 10 × 10 square with a 2 × 2 square hole:
/// ```c
/// size_t polygon_starts[] = {0, 2};   // polygon 0: rings 0 and 1
/// size_t ring_starts[] = {0, 4, 8};   // ring 0: points 0..4, ring 1: points 4..8
/// int64_t points[] = {0, 0, 10, 0, 10, 10, 0, 10,  4, 4, 6, 4, 6, 6, 4, 6};
/// mm_rings square = {1, polygon_starts, ring_starts, points};
/// ```
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct mm_rings {
    /// Number of polygons.
    pub polygon_count: usize,
    /// `polygon_count + 1` indices into the rings.
    pub polygon_starts: *const usize,
    /// One more entry than there are rings: indices into the points.
    pub ring_starts: *const usize,
    /// x, y per point, in grid units.
    pub points: *const i64,
}

/// One feature of an `mm_layout`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct mm_feature {
    /// NUL-terminated UTF-8 name; NULL is the empty name.
    pub name: *const c_char,
    /// The material, >= 1; 0 means the feature's 1-based index (as a GeoJSON feature without
    /// `material`).
    pub material: u32,
    /// Its polygons.
    pub polygons: mm_rings,
}

/// A layout as arrays, the input of `mm_mesh_polygons`: the same content as a GeoJSON input
/// file, checked by the same rules with the same messages.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct mm_layout {
    /// U, the side of the square Q = [0, U]², a power of two.
    pub size: u64,
    /// Number of features.
    pub feature_count: usize,
    /// `feature_count` features (may be NULL when there are none).
    pub features: *const mm_feature,
    /// The mesh domain (the board outline), or NULL to mesh all of Q.
    pub domain: *const mm_rings,
}

/// A mesh and the layout it was made from. Opaque; made by `mm_mesh_geojson`, `mm_mesh_file`,
/// `mm_mesh_kicad_file` or `mm_mesh_polygons`, freed by `mm_mesh_free`.
pub struct mm_mesh {
    layout: Layout,
    mesh: Mesh,
    /// NUL-terminated copies of the feature names, for `mm_mesh_feature_name`.
    names: Vec<CString>,
}

/// An error code and its message.
type Failure = (c_int, String);

fn usage(msg: impl Into<String>) -> Failure {
    (MM_ERR_USAGE, msg.into())
}

fn from_mesher(e: MesherError) -> Failure {
    let code = match &e {
        MesherError::Input(i) if i.kind() == InputErrorKind::Io => MM_ERR_IO,
        MesherError::Input(_) | MesherError::TooLarge { .. } => MM_ERR_INPUT,
        _ => MM_ERR_INTERNAL,
    };
    (code, e.to_string())
}

fn from_error(e: Error) -> Failure {
    let code = match &e {
        Error::UnknownFormat { .. } | Error::FormatLimit { .. } => MM_ERR_USAGE,
        Error::Write { .. } | Error::WriteFile { .. } => MM_ERR_IO,
        _ => MM_ERR_INTERNAL,
    };
    (code, e.to_string())
}

/// Copies `msg` into `err` (at most `err_len - 1` bytes, cut at a character boundary, then a
/// NUL). Nothing if `err` is NULL or `err_len` is 0.
fn put_message(err: *mut c_char, err_len: usize, msg: &str) {
    if err.is_null() || err_len == 0 {
        return;
    }
    let mut n = msg.len().min(err_len - 1);
    while !msg.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: the caller gives `err_len` writable bytes at `err` (the header says so), and
    // n + 1 <= err_len.
    unsafe {
        std::ptr::copy_nonoverlapping(msg.as_ptr(), err.cast::<u8>(), n);
        *err.add(n) = 0;
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> &str {
    p.downcast_ref::<&str>()
        .copied()
        .or_else(|| p.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("unknown panic")
}

/// Runs an entry: its error (or a caught panic) becomes a code and a message in `err`; on
/// success `err` gets the empty string.
fn guard(err: *mut c_char, err_len: usize, f: impl FnOnce() -> Result<(), Failure>) -> c_int {
    let (code, msg) = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => (MM_OK, String::new()),
        Ok(Err(failure)) => failure,
        Err(p) => (
            MM_ERR_INTERNAL,
            format!("internal error: panic: {}", panic_message(p.as_ref())),
        ),
    };
    put_message(err, err_len, &msg);
    code
}

/// Like [`guard`] for entries that return a value, with `fallback` after a panic.
fn guard_value<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// The mesher for `opts` (NULL: defaults).
///
/// # Safety
/// `opts` is NULL or points to an `mm_options`.
unsafe fn mesher(opts: *const mm_options) -> Result<Mesher, Failure> {
    // SAFETY: NULL or a valid mm_options, by the contract.
    let o = unsafe { opts.as_ref() }.copied().unwrap_or(mm_options {
        balance: MM_BALANCE_EDGE,
        threads: 0,
    });
    let balance = match o.balance {
        MM_BALANCE_EDGE => Balance::Edge,
        MM_BALANCE_CORNER => Balance::Corner,
        b => {
            return Err(usage(format!(
                "mm_options.balance is {b}: expected MM_BALANCE_EDGE (0) or MM_BALANCE_CORNER (1)"
            )))
        }
    };
    let threads = match o.threads {
        0 => Threads::All,
        n => Threads::Count(n as usize),
    };
    Mesher::new(MesherOptions { balance, threads }).map_err(from_mesher)
}

/// Hands a mesh to the caller through `out`.
///
/// # Safety
/// `out` is a valid, writable `mm_mesh **` (checked non-NULL by the caller of this).
unsafe fn hand_out(out: *mut *mut mm_mesh, layout: Layout, mesh: Mesh) {
    let names = layout
        .features()
        .iter()
        .map(|f| CString::new(f.name.replace('\0', "\u{fffd}")).unwrap_or_default())
        .collect();
    let m = Box::new(mm_mesh {
        layout,
        mesh,
        names,
    });
    // SAFETY: `out` is valid and writable, by the contract.
    unsafe { *out = Box::into_raw(m) };
}

/// Checks `out` and sets `*out` to NULL.
///
/// # Safety
/// `out` is NULL or a valid, writable `mm_mesh **`.
unsafe fn clear_out(out: *mut *mut mm_mesh) -> Result<(), Failure> {
    if out.is_null() {
        return Err(usage("out is NULL"));
    }
    // SAFETY: non-NULL and writable, by the contract.
    unsafe { *out = std::ptr::null_mut() };
    Ok(())
}

/// The frame of the entry points that make a mesh: panics and failures reported through
/// `err`, `*out` cleared first and set to the mesh `f` makes.
///
/// # Safety
/// `out` is NULL or a writable `mm_mesh **`; `err` is NULL or has `err_len` writable bytes.
unsafe fn make_mesh(
    out: *mut *mut mm_mesh,
    err: *mut c_char,
    err_len: usize,
    f: impl FnOnce() -> Result<(Layout, Mesh), Failure>,
) -> c_int {
    guard(err, err_len, || {
        // SAFETY: by this function's contract.
        unsafe { clear_out(out) }?;
        let (layout, mesh) = f()?;
        // SAFETY: checked non-NULL by clear_out.
        unsafe { hand_out(out, layout, mesh) };
        Ok(())
    })
}

/// A slice from a C pointer and length; `None` for NULL with a non-zero length, or for a
/// length no array can have.
///
/// # Safety
/// `p` is NULL or points to `n` initialised `T`s that stay unchanged while the slice lives.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        None
    } else {
        // SAFETY: non-NULL and `n` elements long, by the contract; the length fits isize.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A NUL-terminated C string as a path (any bytes, as Unix paths are).
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn c_path<'a>(s: *const c_char, what: &str) -> Result<&'a Path, Failure> {
    if s.is_null() {
        return Err(usage(format!("{what} is NULL")));
    }
    // SAFETY: non-NULL and NUL-terminated, by the contract.
    let bytes = unsafe { CStr::from_ptr(s) }.to_bytes();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(Path::new(std::ffi::OsStr::from_bytes(bytes)))
    }
    #[cfg(not(unix))]
    {
        std::str::from_utf8(bytes)
            .map(Path::new)
            .map_err(|e| usage(format!("{what} is not valid UTF-8: {e}")))
    }
}

/// The polygons of an `mm_rings`, as the builder takes them; `what` names it in messages.
///
/// # Safety
/// The arrays of `r` are as long as its counts and offsets say.
unsafe fn rings(r: &mm_rings, what: &str) -> Result<Rings, Failure> {
    if r.polygon_count == 0 {
        return Ok(Vec::new());
    }
    let null = |field: &str| usage(format!("{what}.{field} is NULL (or absurdly long)"));
    let too_many = |field: &str| usage(format!("{what}.{field}: counts overflow"));
    let bad_offsets = |field: &str, i: usize| {
        usage(format!(
            "{what}.{field}[{}] is less than {what}.{field}[{i}]: offsets must not decrease",
            i + 1
        ))
    };
    let np = r
        .polygon_count
        .checked_add(1)
        .ok_or_else(|| too_many("polygon_count"))?;
    // SAFETY: `polygon_count + 1` offsets, by the contract.
    let ps = unsafe { slice(r.polygon_starts, np) }.ok_or_else(|| null("polygon_starts"))?;
    if let Some(i) = ps.windows(2).position(|w| w[1] < w[0]) {
        return Err(bad_offsets("polygon_starts", i));
    }
    let (first_ring, end_ring) = (ps[0], ps[r.polygon_count]);
    let nr = end_ring
        .checked_add(1)
        .ok_or_else(|| too_many("polygon_starts"))?;
    // SAFETY: offsets up to the last ring's end, by the contract.
    let rs = unsafe { slice(r.ring_starts, nr) }.ok_or_else(|| null("ring_starts"))?;
    if let Some(i) = rs[first_ring..].windows(2).position(|w| w[1] < w[0]) {
        return Err(bad_offsets("ring_starts", first_ring + i));
    }
    let np = rs[end_ring]
        .checked_mul(2)
        .ok_or_else(|| too_many("ring_starts"))?;
    // SAFETY: two coordinates per point up to the last ring's end, by the contract.
    let pts = unsafe { slice(r.points, np) }.ok_or_else(|| null("points"))?;
    // Offsets do not decrease from first_ring on, so every range below lies inside the slices.
    Ok(ps
        .windows(2)
        .map(|p| {
            (p[0]..p[1])
                .map(|ring| {
                    pts[2 * rs[ring]..2 * rs[ring + 1]]
                        .chunks_exact(2)
                        .map(|c| [c[0], c[1]])
                        .collect()
                })
                .collect()
        })
        .collect())
}

/// The version of the library, e.g. `"0.1.0"` (a static string; do not free).
#[no_mangle]
pub extern "C" fn mm_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// Parses and validates a GeoJSON layout (the command line's input format, `len` bytes of
/// UTF-8 at `text`, no NUL needed) and meshes it. On success `*out` is a new mesh (free it
/// with `mm_mesh_free`); on failure `*out` is NULL and the code says why: `MM_ERR_INPUT` for
/// a bad layout, with the message the command line prints after the file name.
///
/// # Safety
/// `text` points to `len` readable bytes (or is NULL with `len` 0); `opts` is NULL or valid;
/// `out` is a writable `mm_mesh **`; `err` is NULL or has `err_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_geojson(
    text: *const c_char,
    len: usize,
    opts: *const mm_options,
    out: *mut *mut mm_mesh,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    let make = || {
        // SAFETY: `len` bytes at `text`, by the contract.
        let bytes =
            unsafe { slice(text.cast::<u8>(), len) }.ok_or_else(|| usage("text is NULL"))?;
        // SAFETY: by the contract.
        let mut mesher = unsafe { mesher(opts) }?;
        mesher.mesh_geojson_bytes(bytes).map_err(from_mesher)
    };
    // SAFETY: `out` and `err` by this function's contract.
    unsafe { make_mesh(out, err, err_len, make) }
}

/// Reads, validates and meshes a GeoJSON file (`path` NUL-terminated). Errors as
/// `mm_mesh_geojson`, messages prefixed with the file name as the command line prints them;
/// `MM_ERR_IO` if the file cannot be read.
///
/// # Safety
/// `path` is NULL or NUL-terminated; otherwise as `mm_mesh_geojson`.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_file(
    path: *const c_char,
    opts: *const mm_options,
    out: *mut *mut mm_mesh,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    let make = || {
        // SAFETY: by the contract.
        let path = unsafe { c_path(path, "path") }?;
        // SAFETY: by the contract.
        let mut mesher = unsafe { mesher(opts) }?;
        mesher.mesh_file(path).map_err(from_mesher)
    };
    // SAFETY: `out` and `err` by this function's contract.
    unsafe { make_mesh(out, err, err_len, make) }
}

/// A NUL-terminated UTF-8 string from C; `what` names it in messages.
///
/// # Safety
/// `s` is NULL or NUL-terminated.
unsafe fn c_str<'a>(s: *const c_char, what: &str) -> Result<&'a str, Failure> {
    if s.is_null() {
        return Err(usage(format!("{what} is NULL")));
    }
    // SAFETY: non-NULL and NUL-terminated, by the contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|e| usage(format!("{what} is not valid UTF-8: {e}")))
}

/// Imports one copper layer of a KiCad board file (`.kicad_pcb`, KiCad 4 to 10) and meshes it
/// on the board outline, as `mortonmesh mesh BOARD --layer LAYER` does: `layer` as `"F.Cu"`,
/// `grid_nm` the grid pitch in nanometres (one layout unit; 0 = 25 000, i.e. 25 µm), `nets`
/// NULL (all copper) or a NULL-terminated array of net names to keep (`*` matches any
/// characters). The mesh's border edges (tag 0) are the board's edge. Errors as
/// `mm_mesh_file`, with the command line's messages (an unknown layer names the board's
/// copper layers). On success the import summary the command line prints (nets merged,
/// shapes approximated, copper left out) goes to `summary` as `err` gets messages (cut to
/// `summary_len - 1` bytes; nothing if NULL); on failure it is left as it is.
///
/// # Safety
/// `path` and `layer` are NULL or NUL-terminated; `nets` is NULL or a NULL-terminated array
/// of NUL-terminated strings; `summary` is NULL or has `summary_len` writable bytes;
/// otherwise as `mm_mesh_geojson`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn mm_mesh_kicad_file(
    path: *const c_char,
    layer: *const c_char,
    grid_nm: u64,
    nets: *const *const c_char,
    opts: *const mm_options,
    out: *mut *mut mm_mesh,
    summary: *mut c_char,
    summary_len: usize,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    let make = || {
        // SAFETY: by the contract.
        let path = unsafe { c_path(path, "path") }?;
        // SAFETY: by the contract.
        let layer = unsafe { c_str(layer, "layer") }?;
        let mut keep = Vec::new();
        if !nets.is_null() {
            for i in 0.. {
                // SAFETY: a NULL-terminated array, by the contract: entries up to the NULL
                // are readable.
                let p = unsafe { *nets.add(i) };
                if p.is_null() {
                    break;
                }
                // SAFETY: NUL-terminated, by the contract.
                keep.push(unsafe { c_str(p, "a net name") }?.to_owned());
            }
        }
        let defaults = KicadOptions::default();
        let opts_k = KicadOptions {
            layers: vec![layer.to_owned()],
            grid_nm: if grid_nm == 0 {
                defaults.grid_nm
            } else {
                grid_nm
            },
            nets: keep,
        };
        // SAFETY: by the contract.
        let mut mesher = unsafe { mesher(opts) }?;
        let (mut import, meshes) = mesher.mesh_kicad_file(path, &opts_k).map_err(from_mesher)?;
        match (import.layers.pop(), meshes.into_iter().next()) {
            (Some((_, layout)), Some(mesh)) => {
                put_message(summary, summary_len, &import.report.to_string());
                Ok((layout, mesh))
            }
            _ => Err((MM_ERR_INTERNAL, "the import made no layer".into())),
        }
    };
    // SAFETY: `out` and `err` by this function's contract.
    unsafe { make_mesh(out, err, err_len, make) }
}

/// Validates and meshes a layout given as arrays (no JSON). The rules, error codes and
/// messages are those of `mm_mesh_geojson` for the same layout written as GeoJSON (each
/// feature a MultiPolygon, rings closed); `MM_ERR_USAGE` for NULL arrays or decreasing
/// offsets.
///
/// # Safety
/// `layout` is NULL or points to an `mm_layout` whose arrays are as long as its counts and
/// offsets say, names NULL or NUL-terminated; otherwise as `mm_mesh_geojson`.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_polygons(
    layout: *const mm_layout,
    opts: *const mm_options,
    out: *mut *mut mm_mesh,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    let make = || {
        // SAFETY: NULL or valid, by the contract.
        let l = unsafe { layout.as_ref() }.ok_or_else(|| usage("layout is NULL"))?;
        // SAFETY: `feature_count` features, by the contract.
        let features = unsafe { slice(l.features, l.feature_count) }
            .ok_or_else(|| usage("layout.features is NULL"))?;
        let mut b = LayoutBuilder::new(l.size);
        for (i, f) in features.iter().enumerate() {
            let name = if f.name.is_null() {
                ""
            } else {
                // SAFETY: NUL-terminated, by the contract.
                unsafe { CStr::from_ptr(f.name) }.to_str().map_err(|e| {
                    (
                        MM_ERR_INPUT,
                        format!("feature {i}: the name is not valid UTF-8: {e}"),
                    )
                })?
            };
            let material = (f.material != 0).then_some(f.material);
            // SAFETY: by the contract.
            let polygons = unsafe { rings(&f.polygons, &format!("features[{i}].polygons")) }?;
            b.push_feature(name, material, polygons);
        }
        // SAFETY: NULL or valid, by the contract.
        if let Some(d) = unsafe { l.domain.as_ref() } {
            // SAFETY: by the contract.
            b = b.domain(unsafe { rings(d, "domain") }?);
        }
        let layout = b.build().map_err(|e| from_mesher(e.into()))?;
        // SAFETY: by the contract.
        let mut mesher = unsafe { mesher(opts) }?;
        let mesh = mesher.mesh_checked(&layout).map_err(from_mesher)?;
        Ok((layout, mesh))
    };
    // SAFETY: `out` and `err` by this function's contract.
    unsafe { make_mesh(out, err, err_len, make) }
}

/// Reads `m` (NULL gives `None`).
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
unsafe fn get<'a>(m: *const mm_mesh) -> Option<&'a mm_mesh> {
    // SAFETY: by the contract.
    unsafe { m.as_ref() }
}

/// U, the side of the square Q = [0, U]² (grid units).
/// NULL `m` gives 0.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_size(m: *const mm_mesh) -> u64 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(0, |m| m.layout.size())
}

/// Number of vertices.
/// NULL `m` gives 0.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_vertex_count(m: *const mm_mesh) -> usize {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(0, |m| m.mesh.vertices.len())
}

/// `2 * mm_mesh_vertex_count` coordinates: x, y per vertex (grid units). Valid until
/// `mm_mesh_free`.
/// NULL `m` gives NULL.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_vertices(m: *const mm_mesh) -> *const u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(std::ptr::null(), |m| m.mesh.vertices.as_ptr().cast())
}

/// Number of triangles.
/// NULL `m` gives 0.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_triangle_count(m: *const mm_mesh) -> usize {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(0, |m| m.mesh.triangle_count())
}

/// `3 * mm_mesh_triangle_count` vertex indices, counter-clockwise per triangle.
/// NULL `m` gives NULL.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_triangles(m: *const mm_mesh) -> *const u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(std::ptr::null(), |m| m.mesh.triangles.as_ptr())
}

/// `mm_mesh_triangle_count` region tags: the material of the feature holding the
/// triangle, 0 outside every feature.
/// NULL `m` gives NULL.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_regions(m: *const mm_mesh) -> *const u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(std::ptr::null(), |m| m.mesh.regions.as_ptr())
}

/// Number of boundary edges.
/// NULL `m` gives 0.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_boundary_edge_count(m: *const mm_mesh) -> usize {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(0, |m| m.mesh.boundary_tags.len())
}

/// `2 * mm_mesh_boundary_edge_count` vertex indices.
/// NULL `m` gives NULL.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_boundary_edges(m: *const mm_mesh) -> *const u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(std::ptr::null(), |m| m.mesh.boundary_edges.as_ptr())
}

/// `mm_mesh_boundary_edge_count` tags: 0 for the border (of Q, or of the mesh domain), and
/// `feature + 1` for an edge of feature `feature` (0-based, as in `mm_mesh_feature_name`).
/// NULL `m` gives NULL.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_boundary_tags(m: *const mm_mesh) -> *const u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(std::ptr::null(), |m| m.mesh.boundary_tags.as_ptr())
}

/// Number of features of the layout.
/// NULL `m` gives 0.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_feature_count(m: *const mm_mesh) -> usize {
    // SAFETY: by the contract.
    unsafe { get(m) }.map_or(0, |m| m.names.len())
}

/// The name of feature `i` (NUL-terminated UTF-8, valid until `mm_mesh_free`), or NULL if `m`
/// is NULL or `i` is out of range.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_feature_name(m: *const mm_mesh, i: usize) -> *const c_char {
    // SAFETY: by the contract.
    match unsafe { get(m) }.and_then(|m| m.names.get(i)) {
        Some(n) => n.as_ptr(),
        None => std::ptr::null(),
    }
}

/// The material of feature `i` (its region tag), or 0 if `m` is NULL or `i` is out of range.
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_feature_material(m: *const mm_mesh, i: usize) -> u32 {
    // SAFETY: by the contract.
    unsafe { get(m) }
        .and_then(|m| m.layout.features().get(i))
        .map_or(0, |f| f.material)
}

/// The index of the triangle holding the point (x, y) (grid units), or -1 if it lies in none
/// (outside Q or the mesh domain, NaN, or `m` NULL). A point on an edge or vertex shared by
/// several triangles gets the lowest-indexed one. O(log n).
///
/// # Safety
/// `m` is NULL or a live mesh from this library.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_locate(m: *const mm_mesh, x: f64, y: f64) -> i64 {
    // SAFETY: by the contract.
    let Some(m) = (unsafe { get(m) }) else {
        return -1;
    };
    guard_value(-1, || m.mesh.locate(x, y).map_or(-1, i64::from))
}

/// `mm_mesh_locate` for `n` points (`xy`: x, y per point) into `out` (`n` entries), in
/// parallel on all cores. `MM_ERR_USAGE` for NULL pointers (when `n` > 0).
///
/// # Safety
/// `m` is NULL or live; `xy` has `2 n` readable doubles; `out` has `n` writable entries.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_locate_many(
    m: *const mm_mesh,
    xy: *const f64,
    n: usize,
    out: *mut i64,
) -> c_int {
    guard(std::ptr::null_mut(), 0, || {
        // SAFETY: by the contract.
        let m = unsafe { get(m) }.ok_or_else(|| usage("m is NULL"))?;
        // SAFETY: `2 n` doubles at `xy`, by the contract; `[f64; 2]` has the layout and
        // alignment of two consecutive doubles.
        let points =
            unsafe { slice(xy.cast::<[f64; 2]>(), n) }.ok_or_else(|| usage("xy is NULL"))?;
        if n > 0 && out.is_null() {
            return Err(usage("out is NULL"));
        }
        for (k, t) in m.mesh.locate_many(points).into_iter().enumerate() {
            // SAFETY: k < n, and `out` has `n` writable entries, by the contract.
            unsafe { *out.add(k) = t.map_or(-1, i64::from) };
        }
        Ok(())
    })
}

/// Writes the mesh to `path` (NUL-terminated), the format chosen by the extension: `.msh`
/// (Gmsh MSH 4.1; binary if `binary` is non-zero), `.vtu` (VTK XML, raw appended binary) or
/// `.svg`. Atomic: the file is complete or untouched. `MM_ERR_USAGE` for an unknown
/// extension, `MM_ERR_IO` if writing fails.
///
/// # Safety
/// `m` is NULL or live; `path` NULL or NUL-terminated; `err` NULL or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_write(
    m: *const mm_mesh,
    path: *const c_char,
    binary: c_int,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    guard(err, err_len, || {
        // SAFETY: by the contract.
        let m = unsafe { get(m) }.ok_or_else(|| usage("m is NULL"))?;
        // SAFETY: by the contract.
        let path = unsafe { c_path(path, "path") }?;
        let format = output_format(path, binary != 0).map_err(from_error)?;
        write_mesh_file(path, &m.mesh, &m.layout, format).map_err(from_error)
    })
}

/// Checks the mesh exactly (conforming, 45°/90°, regions and boundaries right): `MM_OK`, or
/// `MM_ERR_INTERNAL` with what is wrong (a bug).
///
/// # Safety
/// `m` is NULL or live; `err` NULL or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_validate(
    m: *const mm_mesh,
    err: *mut c_char,
    err_len: usize,
) -> c_int {
    guard(err, err_len, || {
        // SAFETY: by the contract.
        let m = unsafe { get(m) }.ok_or_else(|| usage("m is NULL"))?;
        m.mesh
            .validate(&m.layout)
            .map_err(|e| (MM_ERR_INTERNAL, e.to_string()))
    })
}

/// Frees a mesh (NULL is ignored). Its arrays and names are invalid afterwards.
///
/// # Safety
/// `m` is NULL or a mesh from this library not freed yet, and no other thread uses it.
#[no_mangle]
pub unsafe extern "C" fn mm_mesh_free(m: *mut mm_mesh) {
    if !m.is_null() {
        // SAFETY: made by Box::into_raw in hand_out and not freed yet, by the contract.
        let b = unsafe { Box::from_raw(m) };
        // Dropping frees memory only; a panic there is not possible, but never let one out.
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}
