//! The Python extension `mortonmesh._native` (cargo feature `python`, built by maturin; the
//! package `src/python/mortonmesh/` wraps it). Thin: arguments are converted, the Rust API is
//! called with the GIL released, results are handed over without copying the mesh: its arrays
//! are read-only numpy views of the `Mesh`'s own buffers, kept alive by the `Mesh` object.
#![deny(unsafe_op_in_unsafe_fn)]

use std::path::PathBuf;

use numpy::ndarray::{Array2, ArrayView1, ArrayView2};
use numpy::npyffi::flags::NPY_ARRAY_WRITEABLE;
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLike2, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::{
    board, output_format, parse_grid, physical_names, write_geojson, write_mesh_file, Balance,
    Error, InputErrorKind, KicadOptions, Layout, LayoutBuilder, Mesh, Mesher, MesherError,
    MesherOptions, Rings, Threads,
};

pyo3::create_exception!(
    mortonmesh,
    InputError,
    PyValueError,
    "A bad input layout. The message is the command line's (it names the feature, polygon, \
     ring, position or edge and the rule broken); `kind` is the rule's name, e.g. \
     \"NotOctilinear\" (see mortonmesh::InputErrorKind), or \"TooLarge\"."
);
pyo3::create_exception!(
    mortonmesh,
    MeshError,
    PyRuntimeError,
    "The mesh engine refused (a layout too large for 32-bit indices), or a mesh failed \
     Mesh.validate (a bug)."
);

fn input_error(py: Python<'_>, kind: String, message: String) -> PyErr {
    let e = InputError::new_err(message);
    // An attribute on the instance: the kind without parsing the message.
    if let Err(set) = e.value(py).setattr("kind", kind) {
        return set;
    }
    e
}

fn to_py(py: Python<'_>, e: MesherError) -> PyErr {
    match e {
        MesherError::Input(i) if i.kind() == InputErrorKind::Io => {
            PyOSError::new_err(i.to_string())
        }
        MesherError::Input(i) => input_error(py, format!("{:?}", i.kind()), i.to_string()),
        e @ MesherError::TooLarge { .. } => input_error(py, "TooLarge".into(), e.to_string()),
        e @ MesherError::Threads { .. } => PyRuntimeError::new_err(e.to_string()),
        e => MeshError::new_err(e.to_string()),
    }
}

fn engine_error(e: Error) -> PyErr {
    match e {
        Error::UnknownFormat { .. } | Error::FormatLimit { .. } => {
            PyValueError::new_err(e.to_string())
        }
        Error::Write { .. } | Error::WriteFile { .. } => PyOSError::new_err(e.to_string()),
        e => MeshError::new_err(e.to_string()),
    }
}

fn mesher(py: Python<'_>, balance: &str, threads: Option<usize>) -> PyResult<Mesher> {
    let balance = match balance {
        "edge" => Balance::Edge,
        "corner" => Balance::Corner,
        other => {
            return Err(PyValueError::new_err(format!(
                "balance is {other:?}: expected \"edge\" or \"corner\""
            )))
        }
    };
    let threads = match threads {
        None => Threads::All,
        Some(0) => return Err(PyValueError::new_err("threads must be None or at least 1")),
        Some(n) => Threads::Count(n),
    };
    Mesher::new(MesherOptions { balance, threads }).map_err(|e| to_py(py, e))
}

/// A triangle mesh of a board layout, with the layout it was made from.
///
/// The arrays are read-only numpy views of the mesh's own buffers (no copy; each keeps this
/// object alive): `vertices` (V, 2) uint32 grid coordinates; `triangles` (T, 3) uint32 vertex
/// indices, counter-clockwise; `regions` (T,) uint32, the material of the feature holding each
/// triangle (0: substrate); `boundary_edges` (B, 2) uint32 and `boundary_tags` (B,) uint32,
/// tag 0 on the border of Q (or of the board outline) and `feature + 1` on feature edges.
#[pyclass(frozen, module = "mortonmesh", name = "Mesh")]
pub struct PyMesh {
    layout: Layout,
    mesh: Mesh,
}

/// A read-only numpy array over `data`, shaped (len / cols, cols) or (len,), owned by `owner`.
fn view_u32<'py>(
    owner: &Bound<'py, PyMesh>,
    data: &[u32],
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let arr = if cols == 1 {
        let v = ArrayView1::from(data);
        // SAFETY: `data` is a buffer of the frozen `PyMesh` behind `owner`, never mutated or
        // moved while that object lives; the array keeps `owner` alive as its base.
        unsafe { PyArray1::borrow_from_array(&v, owner.clone().into_any()) }.into_any()
    } else {
        let v = ArrayView2::from_shape((data.len() / cols, cols), data)
            .map_err(|e| MeshError::new_err(e.to_string()))?;
        // SAFETY: as above.
        unsafe { PyArray2::borrow_from_array(&v, owner.clone().into_any()) }.into_any()
    };
    // SAFETY: `arr` is a live numpy array object just made; clearing WRITEABLE is what
    // numpy's own `setflags(write=False)` does.
    unsafe {
        let raw = arr.as_ptr().cast::<numpy::npyffi::PyArrayObject>();
        (*raw).flags &= !NPY_ARRAY_WRITEABLE;
    }
    Ok(arr)
}

fn flat_vertices(m: &Mesh) -> &[u32] {
    m.vertices.as_flattened()
}

#[pymethods]
impl PyMesh {
    /// (V, 2) uint32: x, y of each vertex in grid units. Read-only, no copy.
    #[getter]
    fn vertices<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, flat_vertices(&slf.get().mesh), 2)
    }

    /// (T, 3) uint32: vertex indices, counter-clockwise. Read-only, no copy.
    #[getter]
    fn triangles<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, &slf.get().mesh.triangles, 3)
    }

    /// (T,) uint32: per triangle, the material of the feature holding it, 0 outside all.
    #[getter]
    fn regions<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, &slf.get().mesh.regions, 1)
    }

    /// (B, 2) uint32: vertex indices of each boundary edge.
    #[getter]
    fn boundary_edges<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, &slf.get().mesh.boundary_edges, 2)
    }

    /// (B,) uint32: 0 (BORDER_TAG) on the border of Q or of the board outline, `feature + 1`
    /// on the edges of feature `feature`.
    #[getter]
    fn boundary_tags<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, &slf.get().mesh.boundary_tags, 1)
    }

    /// (L + 1,) uint32: the triangles of the j-th leaf (Morton order) are
    /// `leaf_offsets[j]:leaf_offsets[j + 1]`.
    #[getter]
    fn leaf_offsets<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        view_u32(slf, &slf.get().mesh.leaf_offsets, 1)
    }

    /// U, the side of the square Q = [0, U]² (grid units).
    #[getter]
    fn size(&self) -> u64 {
        self.layout.size()
    }

    /// The feature names, in input order (feature `i` has boundary tag `i + 1`).
    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.layout
            .features()
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// The feature materials, in input order (the region tag of their triangles).
    #[getter]
    fn feature_materials(&self) -> Vec<u32> {
        self.layout.features().iter().map(|f| f.material).collect()
    }

    /// The physical groups the MSH writer declares, as (dimension, tag, name) tuples: curves
    /// (dimension 1, tag = boundary tag + 1: "border" and the feature names) and surfaces
    /// (dimension 2, tag = region + 1: "substrate" and the materials).
    fn physical_names(&self) -> Vec<(u32, u32, String)> {
        physical_names(&self.mesh, &self.layout)
    }

    /// The triangle holding each point: `points` is array-like (N, 2) (converted to float64
    /// if needed), the result (N,) int64, -1 where no triangle holds the point (outside Q or
    /// the board outline, NaN). Triangles are closed: a point on an edge or vertex shared by
    /// several triangles gets the lowest index. O(log n) per point, in parallel, GIL released.
    fn locate<'py>(
        &self,
        py: Python<'py>,
        points: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let shape = points.shape();
        if shape[1] != 2 {
            return Err(PyValueError::new_err(format!(
                "points must have shape (N, 2), not ({}, {})",
                shape[0], shape[1]
            )));
        }
        // One copy of the points into pairs (16 bytes each), then the Rust batch call.
        let xy: Vec<[f64; 2]> = match points.as_slice() {
            Ok(flat) if points.is_c_contiguous() => {
                flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
            }
            _ => points
                .as_array()
                .rows()
                .into_iter()
                .map(|r| [r[0], r[1]])
                .collect(),
        };
        let mesh = &self.mesh;
        let found: Vec<i64> = py.detach(|| {
            mesh.locate_many(&xy)
                .into_iter()
                .map(|t| t.map_or(-1, i64::from))
                .collect()
        });
        Ok(PyArray1::from_vec(py, found))
    }

    /// Writes the mesh to `path`, the format by extension: .msh (Gmsh 4.1; binary if
    /// `binary`), .vtu (VTK XML, raw binary), .svg. Atomic. ValueError for an unknown
    /// extension, OSError if writing fails.
    #[pyo3(signature = (path, binary = false))]
    fn write(&self, py: Python<'_>, path: PathBuf, binary: bool) -> PyResult<()> {
        py.detach(|| {
            let format = output_format(&path, binary)?;
            write_mesh_file(&path, &self.mesh, &self.layout, format)
        })
        .map_err(engine_error)
    }

    /// Checks the mesh exactly (conforming, 45°/90° angles, regions, boundaries); raises
    /// MeshError on failure.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.mesh.validate(&self.layout))
            .map_err(|e| MeshError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "<mortonmesh.Mesh U={} vertices={} triangles={} boundary_edges={}>",
            self.layout.size(),
            self.mesh.vertices.len(),
            self.mesh.triangle_count(),
            self.mesh.boundary_tags.len()
        )
    }
}

fn hand_over(py: Python<'_>, r: Result<(Layout, Mesh), MesherError>) -> PyResult<PyMesh> {
    r.map(|(layout, mesh)| PyMesh { layout, mesh })
        .map_err(|e| to_py(py, e))
}

/// Reads, validates and meshes a GeoJSON file.
#[pyfunction]
#[pyo3(signature = (path, balance = "edge", threads = None))]
fn mesh(py: Python<'_>, path: PathBuf, balance: &str, threads: Option<usize>) -> PyResult<PyMesh> {
    let mut m = mesher(py, balance, threads)?;
    hand_over(py, py.detach(|| m.mesh_file(&path)))
}

/// Parses, validates and meshes GeoJSON text (str: one UTF-8 copy; bytes: none).
#[pyfunction]
#[pyo3(signature = (text, balance = "edge", threads = None))]
fn mesh_geojson(
    py: Python<'_>,
    text: &Bound<'_, PyAny>,
    balance: &str,
    threads: Option<usize>,
) -> PyResult<PyMesh> {
    let mut m = mesher(py, balance, threads)?;
    if let Ok(b) = text.cast::<PyBytes>() {
        let bytes = b.as_bytes();
        return hand_over(py, py.detach(|| m.mesh_geojson_bytes(bytes)));
    }
    let text: String = text.extract()?;
    hand_over(py, py.detach(|| m.mesh_geojson(&text)))
}

/// Imports a KiCad board's copper layers (the board outline as each one's mesh domain) and
/// meshes each: `([(layer, Mesh)], summary)`, the summary the command line prints.
#[pyfunction]
#[pyo3(signature = (path, layers, grid, nets, balance, threads))]
fn _mesh_kicad(
    py: Python<'_>,
    path: PathBuf,
    layers: Vec<String>,
    grid: &str,
    nets: Vec<String>,
    balance: &str,
    threads: Option<usize>,
) -> PyResult<(Vec<(String, PyMesh)>, String)> {
    let mut m = mesher(py, balance, threads)?;
    let grid_nm = parse_grid(grid).map_err(|e| to_py(py, e.into()))?;
    let opts = KicadOptions {
        layers,
        grid_nm,
        nets,
    };
    let (import, meshes) = py
        .detach(|| m.mesh_kicad_file(&path, &opts))
        .map_err(|e| to_py(py, e))?;
    let summary = import.report.to_string();
    let layers = import
        .layers
        .into_iter()
        .zip(meshes)
        .map(|((name, layout), mesh)| (name, PyMesh { layout, mesh }))
        .collect();
    Ok((layers, summary))
}

/// A feature for `_mesh_polygons`: name, material (None: its index), rings as (n, 2) int64.
type PyFeature<'py> = (String, Option<u32>, Vec<Vec<PyReadonlyArray2<'py, i64>>>);

fn rings(polygons: &[Vec<PyReadonlyArray2<'_, i64>>]) -> Rings {
    polygons
        .iter()
        .map(|p| {
            p.iter()
                .map(|r| {
                    r.as_array()
                        .rows()
                        .into_iter()
                        .map(|c| [c[0], c[1]])
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// Validates and meshes a layout given as rings (the Python wrapper normalises the input).
#[pyfunction]
#[pyo3(signature = (size, features, domain, balance, threads))]
fn _mesh_polygons(
    py: Python<'_>,
    size: u64,
    features: Vec<PyFeature<'_>>,
    domain: Option<Vec<Vec<PyReadonlyArray2<'_, i64>>>>,
    balance: &str,
    threads: Option<usize>,
) -> PyResult<PyMesh> {
    let mut m = mesher(py, balance, threads)?;
    let mut b = LayoutBuilder::new(size);
    for (name, material, polygons) in &features {
        b.push_feature(name.clone(), *material, rings(polygons));
    }
    if let Some(d) = &domain {
        b = b.domain(rings(d));
    }
    let r = py.detach(|| {
        let layout = b.build()?;
        let mesh = m.mesh_checked(&layout)?;
        Ok((layout, mesh))
    });
    hand_over(py, r)
}

/// The leaves of a GeoJSON file's quadtree, balanced ("edge", "corner") or not ("none"):
/// (N, 3) uint32 rows x, y, level (lower-left corner in grid units; side = U >> level), in
/// Morton order.
#[pyfunction]
#[pyo3(signature = (path, balance = "edge"))]
fn tree<'py>(py: Python<'py>, path: PathBuf, balance: &str) -> PyResult<Bound<'py, PyArray2<u32>>> {
    let balanced = balance != "none";
    let mut m = mesher(py, if balanced { balance } else { "edge" }, None)?;
    let r: Result<Vec<u32>, MesherError> = py.detach(|| {
        let layout = m.read_file(&path)?;
        let t = m.tree(&layout, balanced);
        let shift = crate::MAX_LEVEL - layout.size_log2();
        Ok(t.leaves()
            .iter()
            .flat_map(|k| [k.x() >> shift, k.y() >> shift, k.level()])
            .collect())
    });
    let flat = r.map_err(|e| to_py(py, e))?;
    let n = flat.len() / 3;
    let arr =
        Array2::from_shape_vec((n, 3), flat).map_err(|e| MeshError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, arr))
}

/// A PCB-like board (pads, vias, traces, pours with holes) on [0, 2^size_log2]², as GeoJSON.
#[pyfunction]
fn gen_board(py: Python<'_>, size_log2: u32, components: usize, seed: u64) -> PyResult<String> {
    if size_log2 > crate::MAX_LEVEL || components > crate::MAX_COMPONENTS {
        return Err(PyValueError::new_err(format!(
            "size_log2 must be at most {} and components at most {}",
            crate::MAX_LEVEL,
            crate::MAX_COMPONENTS
        )));
    }
    let text = py.detach(|| {
        let mut out = Vec::new();
        write_geojson(&board(size_log2, components, seed), &mut out).map(|()| out)
    });
    let text = text.map_err(engine_error)?;
    String::from_utf8(text).map_err(|e| MeshError::new_err(e.to_string()))
}

/// The native module; `mortonmesh/__init__.py` is the public face.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyMesh>()?;
    m.add_function(wrap_pyfunction!(mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_geojson, m)?)?;
    m.add_function(wrap_pyfunction!(_mesh_polygons, m)?)?;
    m.add_function(wrap_pyfunction!(_mesh_kicad, m)?)?;
    m.add_function(wrap_pyfunction!(tree, m)?)?;
    m.add_function(wrap_pyfunction!(gen_board, m)?)?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("MeshError", py.get_type::<MeshError>())?;
    m.add("BORDER_TAG", crate::BORDER_TAG)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
