//! One board through parse, validate, build, balance, mesh and write, timed phase by phase.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use serde::Serialize;

use mortonmesh::pointer::PointerTree;
use mortonmesh::{
    check_import, import_kicad, import_kicad_unchecked, parse_geojson, parse_grid, validate_layout,
    write_mesh_file, Balance, Error, Format, InputError, Key, KicadOptions, Layout, LinearTree,
    Mesh, MeshRecords, MeshTimes, MAX_PERIMETER,
};

/// Which quadtree does the work.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The linear Morton-code quadtree (parallel).
    Linear,
    /// The textbook pointer quadtree (sequential), the baseline.
    Pointer,
}

/// Why a board failed, and so the exit status.
#[derive(Debug)]
pub enum Failure {
    /// The input file could not be read.
    Read(std::io::Error),
    /// The input is not a valid layout.
    Input(InputError),
    /// The layout is valid but its mesh would not fit in memory.
    TooLarge(u64),
    /// A bad argument (an output name without a known extension, say).
    Usage(Error),
    /// Writing an output failed.
    Io(Error),
    /// The library refused its own result (a bug).
    Internal(Error),
}

impl Failure {
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Input(_) | Failure::Usage(_) | Failure::TooLarge(_) => 2,
            Failure::Read(_) | Failure::Io(_) | Failure::Internal(_) => 1,
        }
    }

    /// A word for the batch table.
    pub fn short(&self) -> &'static str {
        match self {
            Failure::Read(_) => "read",
            Failure::Input(_) => "input",
            Failure::TooLarge(_) => "large",
            Failure::Usage(_) => "usage",
            Failure::Io(_) => "write",
            Failure::Internal(_) => "error",
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Read(e) => write!(f, "cannot read: {e}"),
            Failure::Input(e) => write!(f, "{e}"),
            Failure::TooLarge(p) => write!(
                f,
                "the layout's boundaries are {p} grid units long: its quadtree would have about \
                 {} leaves, more than this program meshes ({MAX_PERIMETER} units at most); use \
                 a coarser grid",
                6 * p
            ),
            Failure::Usage(e) => write!(f, "{e}"),
            Failure::Io(e) => write!(f, "{e}"),
            Failure::Internal(e) => write!(f, "internal error: {e}"),
        }
    }
}

/// Seconds per phase.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Phases {
    pub parse: f64,
    pub validate: f64,
    pub build: f64,
    pub balance: f64,
    pub mesh: f64,
    /// Parse through mesh (writing excluded), wall clock: less than the sum of the phases
    /// when the validation ran beside the build and the balance.
    pub total: f64,
    /// The validation ran on a thread of its own beside the build and the balance.
    pub validate_beside: bool,
    /// The linear mesh's boundary records were made beside the build and the balance (after
    /// the validation, where that ran there): their time (in `mesh_passes`) is not part of
    /// `mesh`.
    pub records_beside: bool,
    /// The input was a KiCad board: `parse` is its import (`validate` its check of each
    /// layout, [`check_import`], where that ran beside the build; else part of `parse`).
    pub kicad_import: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub write: Option<f64>,
    /// The linear engine's mesh phase, pass by pass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_passes: Option<MeshTimes>,
}

impl Phases {
    /// Sets the total from the phases; `tree`: the wall clock of the build and the balance
    /// and, beside them, of the records and (if `validated_here`) the validation; else the
    /// validation ran before (when the layout was read).
    fn finish(mut self, tree: f64, validated_here: bool) -> Phases {
        // On one thread the two sides of the join run one after the other.
        self.validate_beside = validated_here && rayon::current_num_threads() > 1;
        let before = if validated_here { 0.0 } else { self.validate };
        self.total = self.parse + before + tree + self.mesh;
        self
    }

    pub fn total_with_write(&self) -> f64 {
        self.total + self.write.unwrap_or(0.0)
    }

    /// The median of each phase over several runs.
    pub fn median<'a>(runs: impl Iterator<Item = &'a Phases>) -> Phases {
        let runs: Vec<&Phases> = runs.collect();
        let med = |f: &dyn Fn(&Phases) -> f64| {
            let mut v: Vec<f64> = runs.iter().map(|p| f(p)).collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(0.0)
        };
        let write = runs
            .iter()
            .any(|p| p.write.is_some())
            .then(|| med(&|p| p.write.unwrap_or(0.0)));
        let pass = |f: fn(&MeshTimes) -> f64| med(&|p| p.mesh_passes.as_ref().map_or(0.0, f));
        let mesh_passes = runs
            .iter()
            .any(|p| p.mesh_passes.is_some())
            .then(|| MeshTimes {
                records: pass(|m| m.records),
                links: pass(|m| m.links),
                labels: pass(|m| m.labels),
                domain: pass(|m| m.domain),
                counts: pass(|m| m.counts),
                fill: pass(|m| m.fill),
            });
        Phases {
            parse: med(&|p| p.parse),
            validate: med(&|p| p.validate),
            build: med(&|p| p.build),
            balance: med(&|p| p.balance),
            mesh: med(&|p| p.mesh),
            total: med(&|p| p.total),
            validate_beside: runs.iter().any(|p| p.validate_beside),
            records_beside: runs.iter().any(|p| p.records_beside),
            kicad_import: runs.iter().any(|p| p.kicad_import),
            write,
            mesh_passes,
        }
    }
}

/// What one board came to.
pub struct Outcome {
    pub leaves_unbalanced: usize,
    pub leaves: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub phases: Phases,
    pub bytes_written: u64,
}

fn ms(s: f64) -> String {
    format!("{:.1} ms", s * 1e3)
}

impl Outcome {
    /// The one-line summary printed after each board.
    pub fn summary(&self, name: &str) -> String {
        let p = &self.phases;
        let mut s = format!(
            "{name}: {} leaves ({} before balance), {} triangles, {} vertices; parse {}, validate {}, build {}, balance {}, mesh {}",
            self.leaves,
            self.leaves_unbalanced,
            self.triangles,
            self.vertices,
            ms(p.parse),
            ms(p.validate),
            ms(p.build),
            ms(p.balance),
            ms(p.mesh)
        );
        if let Some(w) = p.write {
            s += &format!(
                ", write {} ({:.1} MB)",
                ms(w),
                self.bytes_written as f64 / 1e6
            );
        }
        s
    }
}

/// How to read `.kicad_pcb` inputs (ignored for GeoJSON ones).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct KicadArgs {
    /// KiCad inputs: copper layer to import (repeatable: one output per layer, named
    /// BOARD-LAYER.ext when there are several). Default: F.Cu.
    #[arg(long = "layer", value_name = "LAYER")]
    pub layers: Vec<String>,
    /// KiCad inputs: grid pitch, one layout unit (25um, 0.025mm, 25µm).
    #[arg(long, value_name = "PITCH", default_value = "25um")]
    pub grid: String,
    /// KiCad inputs: keep only these nets' copper (repeatable; `*` matches any characters).
    /// The other copper is left out, and the summary says how much.
    #[arg(long = "net", value_name = "NAME")]
    pub nets: Vec<String>,
}

impl KicadArgs {
    /// The library's options, or a bad-grid failure.
    pub fn options(&self) -> Result<KicadOptions, Failure> {
        Ok(KicadOptions {
            layers: self.layers.clone(),
            grid_nm: parse_grid(&self.grid).map_err(Failure::Input)?,
            nets: self.nets.clone(),
        })
    }
}

/// True for `.kicad_pcb` files (by extension).
pub fn is_kicad(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("kicad_pcb"))
}

/// `dir/stem.ext`, or `dir/stem-LAYER.ext` when an input yields several layers.
pub fn output_name(base: &Path, layer: Option<&str>, many: bool) -> PathBuf {
    match layer {
        Some(l) if many => {
            let stem = base.file_stem().unwrap_or_default().to_string_lossy();
            let name = match base.extension() {
                Some(e) => format!("{stem}-{l}.{}", e.to_string_lossy()),
                None => format!("{stem}-{l}"),
            };
            base.with_file_name(name)
        }
        _ => base.to_path_buf(),
    }
}

/// One layout read from an input: its KiCad layer (if any), parse / validate seconds, and
/// whether it is validated yet (a GeoJSON layout read to be meshed is validated beside its
/// build, see [`Job::run_loaded`]).
pub struct Loaded {
    pub layer: Option<String>,
    pub layout: Layout,
    pub secs: [f64; 2],
    pub validated: bool,
}

impl Loaded {
    /// Validates the layout: a KiCad layer by the import's check (a failure is the import's
    /// bug), GeoJSON by the rules of the input.
    fn validate(&self) -> Result<(), InputError> {
        match self.layer {
            Some(_) => check_import(&self.layout),
            None => validate_layout(&self.layout),
        }
    }
}

/// When a GeoJSON layout is validated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// As it is read.
    Now,
    /// Beside the build and the balance, by [`Job::run_loaded`].
    BesideBuild,
}

/// Reads a file as UTF-8 text: not UTF-8 is bad input (with the byte offset), not an I/O
/// failure.
pub fn read_text(path: &Path) -> Result<String, Failure> {
    let bytes = std::fs::read(path).map_err(Failure::Read)?;
    String::from_utf8(bytes).map_err(|e| Failure::Input(InputError::from_utf8(&e)))
}

/// Reads an input file, GeoJSON or KiCad (by extension), validated now or later: one layout
/// per layer, and the KiCad import summary (`None` for GeoJSON).
pub fn load_all(
    path: &Path,
    kicad: &KicadArgs,
    when: Validation,
) -> Result<(Vec<Loaded>, Option<String>), Failure> {
    let t = Instant::now();
    let text = read_text(path)?;
    load_text_as(&text, is_kicad(path), kicad, when, t)
}

/// [`load_all`] on text already read (`t`: when reading started).
pub fn load_text_as(
    text: &str,
    kicad_file: bool,
    kicad: &KicadArgs,
    when: Validation,
    t: Instant,
) -> Result<(Vec<Loaded>, Option<String>), Failure> {
    if kicad_file {
        let opts = kicad.options()?;
        // The import's own check of each layout (`check_import`) is its validation: run
        // beside the build like GeoJSON's, or as part of the import (then counted as parsing).
        let import = match when {
            Validation::Now => import_kicad(text, &opts),
            Validation::BesideBuild => import_kicad_unchecked(text, &opts),
        }
        .map_err(Failure::Input)?;
        let secs = [t.elapsed().as_secs_f64(), 0.0];
        let summary = import.report.to_string();
        let loaded = import
            .layers
            .into_iter()
            .map(|(l, layout)| Loaded {
                layer: Some(l),
                layout,
                secs,
                validated: when == Validation::Now,
            })
            .collect();
        return Ok((loaded, Some(summary)));
    }
    let mut loaded = load_text(text, when)?;
    loaded.secs[0] = t.elapsed().as_secs_f64() - loaded.secs[1]; // reading counts as parsing
    Ok((vec![loaded], None))
}

fn load_text(text: &str, when: Validation) -> Result<Loaded, Failure> {
    let t = Instant::now();
    let layout = parse_geojson(text).map_err(Failure::Input)?;
    let parse = t.elapsed().as_secs_f64();
    let mut validate = 0.0;
    if when == Validation::Now {
        let t = Instant::now();
        validate_layout(&layout).map_err(Failure::Input)?;
        validate = t.elapsed().as_secs_f64();
    }
    Ok(Loaded {
        layer: None,
        layout,
        secs: [parse, validate],
        validated: when == Validation::Now,
    })
}

/// Refuses layouts whose quadtree would exhaust memory, before building anything.
pub fn check_size(layout: &Layout) -> Result<(), Failure> {
    let p = layout.perimeter_steps();
    if p > MAX_PERIMETER {
        return Err(Failure::TooLarge(p));
    }
    Ok(())
}

/// The leaves of the layout's quadtree, balanced or not, from either engine.
pub fn leaves(layout: &Layout, engine: Engine, balance: Option<Balance>) -> Vec<Key> {
    match engine {
        Engine::Linear => {
            let t = LinearTree::from_layout(layout);
            match balance {
                Some(b) => t.balance(b).into_leaves(),
                None => t.into_leaves(),
            }
        }
        Engine::Pointer => {
            let mut p = PointerTree::from_layout(layout);
            if let Some(b) = balance {
                p.balance(b);
            }
            p.leaves()
        }
    }
}

/// How to mesh a board.
pub struct Job {
    pub balance: Balance,
    pub engine: Engine,
}

impl Job {
    /// Meshes a layout read by [`load_all`]; one not validated yet is validated on a thread of
    /// its own beside the build and the balance (the builds never panic on an invalid layout,
    /// they describe what is there), and an invalid one is reported once both are done, as if
    /// it had been validated first.
    pub fn run_loaded(
        &self,
        loaded: &Loaded,
        targets: &[(PathBuf, Format)],
        spinner: Option<&indicatif::ProgressBar>,
    ) -> Result<Outcome, Failure> {
        let layout = &loaded.layout;
        let say = |m: &'static str| {
            if let Some(s) = spinner {
                s.set_message(m);
            }
        };
        if !loaded.validated && check_size(layout).is_err() {
            // An invalid layout is reported as such even when it is also too large.
            loaded.validate().map_err(Failure::Input)?;
        }
        check_size(layout)?;
        let mut p = Phases {
            parse: loaded.secs[0],
            kicad_import: loaded.layer.is_some(),
            validate: loaded.secs[1],
            ..Phases::default()
        };
        let make_tree = || self.build_tree(layout, &say);
        let linear = matches!(self.engine, Engine::Linear);
        // Beside the build and the balance: the validation (of a layout not validated yet),
        // and then the linear mesh's first pass, which needs no tree.
        let mut records = None;
        let t = Instant::now();
        let ((valid, secs), (tree, unbalanced, [build, balance])) = rayon::join(
            || {
                let valid = if loaded.validated {
                    (Ok(()), p.validate)
                } else {
                    timed(|| loaded.validate())
                };
                if valid.0.is_ok() && linear {
                    records = Some(MeshRecords::new(layout));
                }
                valid
            },
            make_tree,
        );
        let wall = t.elapsed().as_secs_f64();
        p.validate = secs;
        valid.map_err(Failure::Input)?;
        (p.build, p.balance) = (build, balance);
        say("meshing");
        let (leaves, mesh) = match tree {
            Tree::Linear(tree) => {
                let n = tree.len();
                p.records_beside = records.is_some();
                let records = records.unwrap_or_else(|| MeshRecords::new(layout));
                let (mesh, secs) = timed(|| Mesh::from_records_timed(records, tree));
                let (mesh, times) = mesh.map_err(Failure::Internal)?;
                (p.mesh, p.mesh_passes) = (secs, Some(times));
                (n, mesh)
            }
            Tree::Pointer(tree) => {
                let (mesh, secs) = timed(|| tree.mesh(layout));
                p.mesh = secs;
                (tree.leaf_ids().len(), mesh)
            }
        };
        let mut bytes = 0;
        if !targets.is_empty() {
            say("writing");
            let t = Instant::now();
            for (path, f) in targets {
                write_mesh_file(path, &mesh, layout, *f).map_err(|e| match e {
                    Error::UnknownFormat { .. } | Error::FormatLimit { .. } => Failure::Usage(e),
                    e => Failure::Io(e),
                })?;
                bytes += std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            }
            p.write = Some(t.elapsed().as_secs_f64());
        }
        Ok(Outcome {
            leaves_unbalanced: unbalanced,
            leaves,
            vertices: mesh.vertices.len(),
            triangles: mesh.triangle_count(),
            phases: p.finish(wall, !loaded.validated),
            bytes_written: bytes,
        })
    }

    /// The layout's tree, built and balanced with this job's engine and balance; its number of
    /// leaves before the balance, and the seconds of build and balance.
    fn build_tree(
        &self,
        layout: &Layout,
        say: &(impl Fn(&'static str) + Sync),
    ) -> (Tree, usize, [f64; 2]) {
        say("building the quadtree");
        match self.engine {
            Engine::Linear => {
                let (tree, build) = timed(|| LinearTree::from_layout(layout));
                let unbalanced = tree.len();
                say("balancing");
                let (tree, balance) = timed(|| tree.balance(self.balance));
                (Tree::Linear(tree), unbalanced, [build, balance])
            }
            Engine::Pointer => {
                let (mut tree, build) = timed(|| PointerTree::from_layout(layout));
                let unbalanced = tree.leaf_ids().len();
                say("balancing");
                let ((), balance) = timed(|| tree.balance(self.balance));
                (Tree::Pointer(tree), unbalanced, [build, balance])
            }
        }
    }

    /// Reads a GeoJSON layout and meshes it ([`Job::run_loaded`], validating beside the build).
    pub fn run_text(
        &self,
        text: &str,
        targets: &[(PathBuf, Format)],
        spinner: Option<&indicatif::ProgressBar>,
    ) -> Result<Outcome, Failure> {
        if let Some(s) = spinner {
            s.set_message("parsing");
        }
        let loaded = load_text(text, Validation::BesideBuild)?;
        self.run_loaded(&loaded, targets, spinner)
    }
}

/// `f`'s result and how many seconds it took.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

/// A built and balanced tree of either engine.
enum Tree {
    Linear(LinearTree),
    Pointer(PointerTree),
}

/// The `bench` report (`--json` prints it as one object).
#[derive(Serialize)]
pub struct BenchReport {
    pub engine: Engine,
    pub threads: usize,
    pub repeat: usize,
    pub leaves_unbalanced: usize,
    pub leaves: usize,
    pub vertices: usize,
    pub triangles: usize,
    /// Medians per phase.
    pub seconds: Phases,
    /// Balanced leaves per second through the whole pipeline (parse through mesh).
    pub leaves_per_second: f64,
    pub input_bytes: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub write_mb_per_second: Option<f64>,
}

impl BenchReport {
    pub fn new(
        engine: Engine,
        repeat: usize,
        last: &Outcome,
        median: &Phases,
        input_bytes: usize,
    ) -> Self {
        BenchReport {
            engine,
            threads: rayon::current_num_threads(),
            repeat,
            leaves_unbalanced: last.leaves_unbalanced,
            leaves: last.leaves,
            vertices: last.vertices,
            triangles: last.triangles,
            seconds: *median,
            leaves_per_second: last.leaves as f64 / median.total.max(1e-12),
            input_bytes,
            write_mb_per_second: median
                .write
                .map(|w| last.bytes_written as f64 / 1e6 / w.max(1e-12)),
        }
    }

    pub fn table(&self) -> String {
        let s = &self.seconds;
        let mut out = format!(
            "engine {:?}, {} threads, median of {}: {} leaves ({} before balance), {} vertices, {} triangles\n",
            self.engine, self.threads, self.repeat, self.leaves, self.leaves_unbalanced, self.vertices, self.triangles
        );
        let total = s.total.max(1e-12);
        for (name, v) in [
            ("parse", s.parse),
            ("validate", s.validate),
            ("build", s.build),
            ("balance", s.balance),
            ("mesh", s.mesh),
            ("total", s.total),
        ] {
            let beside = match name {
                "validate" if s.validate_beside => {
                    "  (on its own thread, beside build and balance)"
                }
                "parse" if s.kicad_import => "  (the KiCad import)",
                _ => "",
            };
            out += &format!(
                "  {name:9} {:>10.4} s  {:>5.1}%{beside}\n",
                v,
                100.0 * v / total
            );
            if let Some(m) = s.mesh_passes.filter(|_| name == "mesh") {
                for (pass, v) in m.passes() {
                    let beside = if pass == "records" && s.records_beside {
                        "  (beside build and balance)"
                    } else {
                        ""
                    };
                    out += &format!(
                        "    {pass:7} {:>10.4} s  {:>5.1}%{beside}\n",
                        v,
                        100.0 * v / total
                    );
                }
            }
        }
        out += &format!(
            "  {:.2} M leaves/s through parse..mesh",
            self.leaves_per_second / 1e6
        );
        if let (Some(w), Some(r)) = (s.write, self.write_mb_per_second) {
            out += &format!("\n  write     {w:>10.4} s  ({r:.0} MB/s, binary MSH)");
        }
        out
    }
}
