//! The whole pipeline behind one reusable object: parse and validate (for GeoJSON), build,
//! balance and mesh, on a thread pool of the caller's choice. The C ABI and the Python package
//! are thin wrappers around [`Mesher`].

use std::io::Read;
use std::path::Path;
use std::sync::Arc;

use rayon::ThreadPool;

use crate::error::Error;
use crate::io::Format;
use crate::key::Key;
use crate::layout::geom::Layout;
use crate::layout::{
    check_import, import_kicad_unchecked, parse_geojson, parse_layout, validate_layout, InputError,
    InputErrorKind, KicadImport, KicadOptions,
};
use crate::mesh::{Mesh, MeshScratch};
use crate::tree::{Balance, LinearTree};

/// The longest total perimeter (grid units, as [`Layout::perimeter_steps`] counts it) that
/// [`Mesher::check_size`] lets through: the quadtree has about six leaves per unit of perimeter
/// and the pipeline needs about 70 bytes per leaf at its peak, so this is about 17 GB. The
/// command line uses the same limit.
pub const MAX_PERIMETER: u64 = 40_000_000;

/// Which threads a [`Mesher`] works on.
#[derive(Clone, Debug, Default)]
pub enum Threads {
    /// Rayon's global pool: all cores, unless the program configured that pool otherwise.
    #[default]
    All,
    /// A pool of its own with this many threads, made by [`Mesher::new`] (0 means all cores).
    Count(usize),
    /// The caller's pool, shared.
    Pool(Arc<ThreadPool>),
}

/// How a [`Mesher`] meshes.
#[derive(Clone, Debug, Default)]
pub struct MesherOptions {
    /// Edge balance (the book's, the default) or corner balance.
    pub balance: Balance,
    /// Where the work runs.
    pub threads: Threads,
}

/// What can go wrong between an input and its mesh: a bad input (the same errors, kinds and
/// messages as [`parse_layout`] / [`crate::read_layout`]), a layout too large to mesh, a thread pool
/// that cannot be started, or an engine error (see [`Error`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MesherError {
    /// The input is not a valid layout.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The layout's boundaries are longer than [`MAX_PERIMETER`] (the command line's message,
    /// after the file name when the layout came from a file).
    #[error(
        "{}the layout's boundaries are {perimeter} grid units long: its quadtree would have \
         about {} leaves, more than this program meshes ({MAX_PERIMETER} units at most); use a \
         coarser grid", .file.as_ref().map_or(String::new(), |f| format!("{}: ", f.display())),
         6 * .perimeter
    )]
    TooLarge {
        /// [`Layout::perimeter_steps`].
        perimeter: u64,
        /// The input file, if the layout came from one ([`Mesher::mesh_file`]).
        file: Option<std::path::PathBuf>,
    },
    /// The thread pool could not be started.
    #[error("cannot start {threads} threads: {message}")]
    Threads {
        /// The number asked for.
        threads: usize,
        /// Rayon's message.
        message: String,
    },
    /// The engine refused (a layout too large for `u32` indices, or a bug).
    #[error(transparent)]
    Mesh(#[from] Error),
}

/// Buffers kept from one call to the next: the text of the last input file (so a batch of
/// files reads into one allocation), the leaves of the balanced tree, and the mesh pass's
/// working buffers. Only what the mesh pass holds anyway is kept, so that keeping it does not
/// raise the peak memory: the unbalanced tree, the build's block list, the balance's per-level
/// sets and the unsorted boundary records are made afresh (the allocator recycles them).
#[derive(Debug, Default)]
struct Scratch {
    text: String,
    balanced: Vec<Key>,
    mesh: MeshScratch,
}

/// Meshes layouts one after another with fixed options, on a fixed thread pool.
///
/// ```
/// use mortonmesh::{Balance, LayoutBuilder, Mesher, MesherOptions, Threads};
/// let mut mesher = Mesher::new(MesherOptions { balance: Balance::Edge, threads: Threads::Count(2) })?;
/// for size in [8, 16, 32] {
///     let layout = LayoutBuilder::new(size)
///         .feature("pad", Some(1), vec![vec![vec![[1, 1], [5, 1], [5, 3], [1, 3]]]])
///         .build()?;
///     let mesh = mesher.mesh(&layout)?;
///     mesh.validate(&layout)?;
/// }
/// # Ok::<(), mortonmesh::MesherError>(())
/// ```
#[derive(Debug)]
pub struct Mesher {
    balance: Balance,
    pool: Option<Arc<ThreadPool>>,
    scratch: Scratch,
}

impl Default for Mesher {
    /// Edge balance on all cores.
    fn default() -> Mesher {
        Mesher {
            balance: Balance::Edge,
            pool: None,
            scratch: Scratch::default(),
        }
    }
}

impl Mesher {
    /// A mesher with these options; [`Threads::Count`] starts its pool here (once).
    pub fn new(options: MesherOptions) -> Result<Mesher, MesherError> {
        let pool = match options.threads {
            Threads::All => None,
            Threads::Pool(p) => Some(p),
            Threads::Count(n) => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| MesherError::Threads {
                        threads: n,
                        message: e.to_string(),
                    })?,
            )),
        };
        Ok(Mesher {
            balance: options.balance,
            pool,
            scratch: Scratch::default(),
        })
    }

    /// The balance this mesher applies.
    pub fn balance(&self) -> Balance {
        self.balance
    }

    /// The number of threads the work runs on.
    pub fn threads(&self) -> usize {
        match &self.pool {
            Some(p) => p.current_num_threads(),
            None => rayon::current_num_threads(),
        }
    }

    fn run<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// Builds the layout's quadtree, balances it and triangulates it. The layout should be
    /// valid ([`crate::LayoutBuilder::build`], [`parse_layout`] and [`crate::read_layout`] make only
    /// valid ones); there is no size limit here, see [`Mesher::check_size`].
    pub fn mesh(&mut self, layout: &Layout) -> Result<Mesh, Error> {
        let mut mesh = Mesh::default();
        self.mesh_into(layout, &mut mesh)?;
        Ok(mesh)
    }

    /// [`Mesher::mesh`] into the buffers of `mesh`, replacing what it held (on an error it is
    /// left as it was). Meshing a batch of boards into one [`Mesh`] reuses its allocations, so
    /// that a large board's output does not fault in fresh memory each time.
    ///
    /// ```
    /// use mortonmesh::{LayoutBuilder, Mesh, Mesher};
    /// let mut mesher = Mesher::default();
    /// let mut mesh = Mesh::default();
    /// for x in 1..4 {
    ///     let layout = LayoutBuilder::new(16)
    ///         .feature("pad", Some(1), vec![vec![vec![[x, 1], [x + 4, 1], [x + 4, 3], [x, 3]]]])
    ///         .build()?;
    ///     mesher.mesh_into(&layout, &mut mesh)?;
    ///     assert_eq!(mesh, mesher.mesh(&layout)?);
    /// }
    /// # Ok::<(), mortonmesh::MesherError>(())
    /// ```
    pub fn mesh_into(&mut self, layout: &Layout, mesh: &mut Mesh) -> Result<(), Error> {
        self.pipeline(layout, mesh, || Ok(()))
    }

    /// Build, balance and mesh into `mesh`, with `check` on a thread of its own beside the
    /// build and the balance (the validation: those never panic on an invalid layout, they
    /// describe what is there), and then the mesh's boundary records, which need no tree;
    /// if `check` fails, its error and no mesh.
    fn pipeline<E: From<Error> + Send>(
        &mut self,
        layout: &Layout,
        mesh: &mut Mesh,
        check: impl FnOnce() -> Result<(), E> + Send,
    ) -> Result<(), E> {
        let balance = self.balance;
        let mut s = std::mem::take(&mut self.scratch);
        let buffer = std::mem::take(&mut s.balanced);
        let result = self.run(|| {
            let records = &mut s.mesh;
            let beside = || {
                let valid = check();
                if valid.is_ok() {
                    records.prepare_records(layout);
                }
                valid
            };
            let (valid, tree) = rayon::join(beside, || {
                let built = LinearTree::from_layout(layout);
                built.balance_into(balance, buffer).0
            });
            if let Err(e) = valid {
                s.balanced = tree.into_leaves();
                return Err(e);
            }
            let (result, leaves) = Mesh::from_owned_tree_in(layout, tree, &mut s.mesh, mesh);
            s.balanced = leaves;
            result.map(|_| ()).map_err(E::from)
        });
        self.scratch = s;
        result
    }

    /// Validates a parsed layout (with [`validate_layout`], or [`check_import`] for a KiCad
    /// import's) and meshes it, the validation beside the build and balance; the errors of
    /// the validation then [`Mesher::mesh_checked`], in that order.
    fn mesh_validating(
        &mut self,
        layout: &Layout,
        validate: fn(&Layout) -> Result<(), InputError>,
    ) -> Result<Mesh, MesherError> {
        if let Err(e) = Mesher::check_size(layout) {
            // An invalid layout is reported as such even when it is also too large.
            self.run(|| validate(layout))?;
            return Err(e);
        }
        let mut mesh = Mesh::default();
        self.pipeline(layout, &mut mesh, || {
            validate(layout).map_err(MesherError::from)
        })?;
        Ok(mesh)
    }

    /// Refuses a layout whose boundaries are longer than [`MAX_PERIMETER`] (its mesh would not
    /// fit in memory), before any work sized by it.
    pub fn check_size(layout: &Layout) -> Result<(), MesherError> {
        let perimeter = layout.perimeter_steps();
        if perimeter > MAX_PERIMETER {
            return Err(MesherError::TooLarge {
                perimeter,
                file: None,
            });
        }
        Ok(())
    }

    /// [`Mesher::check_size`], then [`Mesher::mesh`].
    pub fn mesh_checked(&mut self, layout: &Layout) -> Result<Mesh, MesherError> {
        Mesher::check_size(layout)?;
        Ok(self.mesh(layout)?)
    }

    /// Parses and validates a GeoJSON layout ([`parse_layout`]) and meshes it
    /// ([`Mesher::mesh_checked`]); returns the layout too (writers and [`Mesh::validate`]
    /// need it). The validation runs beside the build and the balance, on a thread of its own:
    /// the errors are those of [`parse_layout`] then [`Mesher::mesh_checked`], in that order.
    ///
    /// ```
    /// let mut mesher = mortonmesh::Mesher::default();
    /// let text = r#"{"type": "FeatureCollection", "size": 8, "features": [
    ///   {"type": "Feature", "properties": {"name": "pad"},
    ///    "geometry": {"type": "Polygon", "coordinates": [[[1,1],[3,1],[3,2],[1,2],[1,1]]]}}]}"#;
    /// let (layout, mesh) = mesher.mesh_geojson(text)?;
    /// assert_eq!(layout.features()[0].name, "pad");
    /// assert!(mesh.triangle_count() > 0);
    /// # Ok::<(), mortonmesh::MesherError>(())
    /// ```
    pub fn mesh_geojson(&mut self, text: &str) -> Result<(Layout, Mesh), MesherError> {
        let layout = self.run(|| parse_geojson(text))?;
        let mesh = self.mesh_validating(&layout, validate_layout)?;
        Ok((layout, mesh))
    }

    /// [`Mesher::mesh_geojson`] on UTF-8 bytes; bytes that are not UTF-8 are an
    /// [`InputErrorKind::NotUtf8`] error (with the offset of
    /// the first bad byte), as the command line reports such a file.
    pub fn mesh_geojson_bytes(&mut self, bytes: &[u8]) -> Result<(Layout, Mesh), MesherError> {
        let text = utf8(bytes)?;
        self.mesh_geojson(text)
    }

    /// Reads and validates a GeoJSON layout file as the command line does: errors name the
    /// file (`FILE: message`); a file that cannot be read is an
    /// [`InputErrorKind::Io`] error with the command line's
    /// `cannot read: ...` message, one that is not UTF-8 an
    /// [`InputErrorKind::NotUtf8`] error.
    pub fn read_file(&mut self, path: &Path) -> Result<Layout, MesherError> {
        self.read_parsed(path, parse_layout)
    }

    /// Reads a board file with `parse` ([`parse_layout`], [`parse_geojson`] or the KiCad
    /// import), errors naming the file.
    fn read_parsed<T: Send>(
        &mut self,
        path: &Path,
        parse: impl FnOnce(&str) -> Result<T, InputError> + Send,
    ) -> Result<T, MesherError> {
        let mut bytes = std::mem::take(&mut self.scratch.text).into_bytes();
        bytes.clear();
        let read = std::fs::File::open(path).and_then(|mut f| f.read_to_end(&mut bytes));
        let result = match read {
            Err(e) => Err(InputError::new(
                InputErrorKind::Io,
                format!("cannot read: {e}"),
            )),
            Ok(_) => match utf8(&bytes) {
                Err(e) => Err(e),
                Ok(text) => {
                    let parse = || parse(text);
                    match &self.pool {
                        Some(p) => p.install(parse),
                        None => parse(),
                    }
                }
            },
        };
        // Keep the buffer for the next file (cleared, so it is valid UTF-8 whatever it held).
        bytes.clear();
        self.scratch.text = String::from_utf8(bytes).unwrap_or_default();
        Ok(result.map_err(|e| e.with_file(path))?)
    }

    /// [`Mesher::read_file`], then [`Mesher::mesh_checked`] (a layout too large names the
    /// file); the validation runs beside the build and the balance, as in
    /// [`Mesher::mesh_geojson`].
    pub fn mesh_file(&mut self, path: &Path) -> Result<(Layout, Mesh), MesherError> {
        let layout = self.read_parsed(path, parse_geojson)?;
        let mesh = self
            .mesh_validating(&layout, validate_layout)
            .map_err(|e| in_file(e, path))?;
        Ok((layout, mesh))
    }

    /// Imports a KiCad board file's copper layers as the command line does
    /// ([`import_kicad`](crate::import_kicad): each layer a validated layout with the board
    /// outline as its mesh domain; errors name the file) and meshes each
    /// ([`Mesher::mesh_checked`]), each layout's check ([`check_import`]) beside its build.
    /// The meshes are in the order of [`KicadImport::layers`], that is of `opts.layers`.
    ///
    /// ```
    /// let mut mesher = mortonmesh::Mesher::default();
    /// let opts = mortonmesh::KicadOptions {
    ///     layers: vec!["F.Cu".into(), "B.Cu".into()],
    ///     ..Default::default()
    /// };
    /// let path = std::path::Path::new("tests/data/kicad/v10_voltage_divider.kicad_pcb");
    /// let (import, meshes) = mesher.mesh_kicad_file(path, &opts)?;
    /// for ((name, layout), mesh) in import.layers.iter().zip(&meshes) {
    ///     assert!(layout.domain().is_some(), "{name}: the board outline is the domain");
    ///     mesh.validate(layout)?;
    /// }
    /// println!("{}", import.report); // the summary the command line prints
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn mesh_kicad_file(
        &mut self,
        path: &Path,
        opts: &KicadOptions,
    ) -> Result<(KicadImport, Vec<Mesh>), MesherError> {
        // Each layout's check (the import's last step) runs beside its build.
        let import = self.read_parsed(path, |text| import_kicad_unchecked(text, opts))?;
        let meshes = import
            .layers
            .iter()
            .map(|(_, layout)| {
                self.mesh_validating(layout, check_import)
                    .map_err(|e| in_file(e, path))
            })
            .collect::<Result<_, _>>()?;
        Ok((import, meshes))
    }

    /// The layout's quadtree, balanced with this mesher's balance if `balanced`, on this
    /// mesher's pool.
    pub fn tree(&mut self, layout: &Layout, balanced: bool) -> LinearTree {
        let balance = self.balance;
        self.run(|| {
            let tree = LinearTree::from_layout(layout);
            if balanced {
                tree.balance(balance)
            } else {
                tree
            }
        })
    }
}

/// `e` naming the file `path`, as the command line's messages do.
fn in_file(e: MesherError, path: &Path) -> MesherError {
    match e {
        MesherError::TooLarge { perimeter, .. } => MesherError::TooLarge {
            perimeter,
            file: Some(path.to_path_buf()),
        },
        MesherError::Input(e) => MesherError::Input(e.with_file(path)),
        e => e,
    }
}

/// `bytes` as text, or the reader's [`InputErrorKind::NotUtf8`] error.
fn utf8(bytes: &[u8]) -> Result<&str, InputError> {
    std::str::from_utf8(bytes).map_err(|_| match String::from_utf8(bytes.to_vec()) {
        Err(e) => InputError::from_utf8(&e),
        // Unreachable: the same bytes were just refused.
        Ok(_) => InputError::new(InputErrorKind::NotUtf8, "not UTF-8".into()),
    })
}

/// The output format for a file name, as the bindings choose it: by extension (`.msh`, `.vtu`,
/// `.svg`, see [`Format::from_path`]), and for `.msh` binary MSH when `binary` is set (VTU is
/// always raw appended binary, SVG text, as on the command line).
///
/// ```
/// use mortonmesh::{output_format, Format};
/// use std::path::Path;
/// assert_eq!(output_format(Path::new("a.msh"), true)?, Format::MshBinary);
/// assert_eq!(output_format(Path::new("a.vtu"), true)?, Format::Vtu);
/// # Ok::<(), mortonmesh::Error>(())
/// ```
pub fn output_format(path: &Path, binary: bool) -> Result<Format, Error> {
    Ok(match Format::from_path(path)? {
        Format::Msh if binary => Format::MshBinary,
        f => f,
    })
}
