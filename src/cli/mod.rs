//! The command line: argument parsing, the subcommands and their reports.

/// `println!` that does not panic when stdout is closed (`mortonmesh bench … | head -1`): a
/// report nobody reads is not an error, and what the command wrote to files stands.
macro_rules! stdout {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `eprintln!` that does not panic when stderr is closed (see `stdout!`).
macro_rules! stderr {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod pipeline;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use rayon::prelude::*;

use mortonmesh::{write_file_atomically, write_geojson, Balance, Error, Format};
use pipeline::{output_name, Engine, Failure, Job, KicadArgs, Loaded, Outcome, Phases, Validation};

/// The sample board meshed when no arguments are given (see docs/examples).
const SAMPLE: &str = include_str!("../../docs/examples/aioc_k1_fcu_100um.geojson");
const SAMPLE_NAME: &str = "docs/examples/aioc_k1_fcu_100um.geojson (bundled)";

#[derive(Parser)]
#[command(
    name = "mortonmesh",
    version,
    about = "Quadtree meshes of board layouts (octilinear polygons on an integer grid): \
             conforming, 45°/90° triangles, fine near copper and coarse far away.",
    long_about = "Quadtree meshes of board layouts (octilinear polygons on an integer grid): \
                  conforming, 45°/90° triangles, fine near copper and coarse far away.\n\n\
                  With no arguments, meshes the bundled sample board and writes board.msh and \
                  board.svg in the current directory."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum BalanceArg {
    /// Edge balance (the book's; the default).
    Edge,
    /// Edge and corner balance.
    Corner,
}

impl From<BalanceArg> for Balance {
    fn from(b: BalanceArg) -> Balance {
        match b {
            BalanceArg::Edge => Balance::Edge,
            BalanceArg::Corner => Balance::Corner,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum TreeBalanceArg {
    /// Edge balance (the book's; the default).
    Edge,
    /// Edge and corner balance.
    Corner,
    /// The unbalanced quadtree of the polygons.
    None,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum FormatArg {
    /// Gmsh MSH 4.1 (ASCII, or binary with --binary).
    Msh,
    /// VTK XML unstructured grid (raw binary appended data, or ASCII with --ascii-vtu).
    Vtu,
    /// SVG picture.
    Svg,
}

#[derive(Subcommand)]
enum Command {
    /// Mesh one board (-o, several allowed) or a batch (--out-dir).
    Mesh {
        /// Input boards: GeoJSON layouts, or KiCad .kicad_pcb files (see --layer, --grid, --net).
        #[arg(required = true, value_name = "INPUT")]
        inputs: Vec<PathBuf>,
        /// Output file; the format comes from the extension (.msh, .vtu, .svg). Default: the
        /// input with .msh. Only with a single input. With several KiCad layers, each layer's
        /// file is named FILE-LAYER.ext.
        #[arg(short, long = "output", value_name = "FILE")]
        outputs: Vec<PathBuf>,
        /// Write MSH files in binary.
        #[arg(long)]
        binary: bool,
        /// Write VTU files in ASCII instead of raw binary.
        #[arg(long)]
        ascii_vtu: bool,
        /// Batch mode: write each input's outputs into this directory.
        #[arg(long, value_name = "DIR")]
        out_dir: Option<PathBuf>,
        /// Formats to write in batch mode (repeatable; default msh).
        #[arg(long = "format", value_enum)]
        formats: Vec<FormatArg>,
        /// 2:1 balance of the quadtree before meshing.
        #[arg(long, value_enum, default_value = "edge")]
        balance: BalanceArg,
        /// Which quadtree does the work: the linear Morton-code tree, or the textbook pointer tree.
        #[arg(long, value_enum, default_value = "linear")]
        engine: Engine,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No summary lines, no progress.
        #[arg(long, short)]
        quiet: bool,
        #[command(flatten)]
        kicad: KicadArgs,
    },
    /// Convert a KiCad board's copper layers to GeoJSON layouts (the board outline as domain).
    Import {
        /// The KiCad board (.kicad_pcb, KiCad 4 to 10).
        #[arg(value_name = "BOARD")]
        input: PathBuf,
        /// Output GeoJSON file (default: the board with .geojson). With several layers, each
        /// layer's file is named FILE-LAYER.geojson.
        #[arg(short, long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
        /// No import summary.
        #[arg(long, short)]
        quiet: bool,
        #[command(flatten)]
        kicad: KicadArgs,
    },
    /// Validate inputs only: print OK with counts, or the errors.
    Check {
        /// Input boards: GeoJSON layouts, or KiCad .kicad_pcb files.
        #[arg(required = true, value_name = "INPUT")]
        inputs: Vec<PathBuf>,
        #[command(flatten)]
        kicad: KicadArgs,
    },
    /// Write the leaves, one `x y level` line each in Morton order (x, y: lower-left corner in
    /// grid units; side = size >> level).
    Tree {
        /// Input board: a GeoJSON layout, or a KiCad .kicad_pcb file.
        #[arg(value_name = "INPUT")]
        input: PathBuf,
        /// 2:1 balance of the tree written, or none.
        #[arg(long, value_enum, default_value = "edge")]
        balance: TreeBalanceArg,
        /// Which quadtree does the work.
        #[arg(long, value_enum, default_value = "linear")]
        engine: Engine,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output text file. With several KiCad layers, each layer's file is FILE-LAYER.ext.
        #[arg(short, long = "output", value_name = "FILE")]
        output: PathBuf,
        #[command(flatten)]
        kicad: KicadArgs,
    },
    /// Time parse, validate, build, balance and mesh (medians over --repeat runs).
    Bench {
        /// Input board: a GeoJSON layout, or a KiCad .kicad_pcb file (one --layer).
        #[arg(value_name = "INPUT")]
        input: PathBuf,
        /// Which quadtree does the work.
        #[arg(long, value_enum, default_value = "linear")]
        engine: Engine,
        /// 2:1 balance of the quadtree before meshing.
        #[arg(long, value_enum, default_value = "edge")]
        balance: BalanceArg,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Runs to take the medians over.
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also time writing binary MSH to this file (reported apart from the total).
        #[arg(long, value_name = "FILE")]
        write: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        kicad: KicadArgs,
    },
    /// Generate a PCB-like board (pads, vias, traces, pours with holes) as GeoJSON.
    GenBoard {
        /// D: the domain is [0, 2^D]².
        #[arg(long)]
        size_log2: u32,
        /// Number of components (pads, vias, traces, pours).
        #[arg(long)]
        components: usize,
        /// Random seed (the same seed gives the same board).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output GeoJSON file.
        #[arg(short, long = "output", value_name = "FILE")]
        output: PathBuf,
    },
}

/// Exit status: 0 success, 1 I/O or internal failure, 2 bad input or usage.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match cli.command {
        None => run_sample(),
        Some(Command::Mesh {
            inputs,
            outputs,
            binary,
            ascii_vtu,
            out_dir,
            formats,
            balance,
            engine,
            threads,
            quiet,
            kicad,
        }) => {
            if let Err(code) = set_threads(threads) {
                return code;
            }
            let style = OutputStyle { binary, ascii_vtu };
            match out_dir {
                Some(dir) => {
                    if !outputs.is_empty() {
                        return usage("--output and --out-dir cannot be combined");
                    }
                    let formats = if formats.is_empty() {
                        vec![FormatArg::Msh]
                    } else {
                        formats
                    };
                    run_batch(
                        &inputs,
                        &dir,
                        &formats,
                        style,
                        Job {
                            balance: balance.into(),
                            engine,
                        },
                        &kicad,
                        quiet,
                    )
                }
                None => {
                    if inputs.len() > 1 {
                        return usage("several inputs need --out-dir DIR");
                    }
                    if !formats.is_empty() {
                        return usage("--format is for batch mode (--out-dir); use -o FILE.ext");
                    }
                    let input = &inputs[0];
                    let outputs = if outputs.is_empty() {
                        vec![input.with_extension("msh")]
                    } else {
                        outputs
                    };
                    let job = Job {
                        balance: balance.into(),
                        engine,
                    };
                    run_single(input, &outputs, style, job, &kicad, quiet)
                }
            }
        }
        Some(Command::Import {
            input,
            output,
            quiet,
            kicad,
        }) => run_import(&input, output, &kicad, quiet),
        Some(Command::Check { inputs, kicad }) => run_check(&inputs, &kicad),
        Some(Command::Tree {
            input,
            balance,
            engine,
            threads,
            output,
            kicad,
        }) => {
            if let Err(code) = set_threads(threads) {
                return code;
            }
            run_tree(&input, balance, engine, &output, &kicad)
        }
        Some(Command::Bench {
            input,
            engine,
            balance,
            threads,
            repeat,
            write,
            json,
            kicad,
        }) => {
            if let Err(code) = set_threads(threads) {
                return code;
            }
            let job = Job {
                balance: balance.into(),
                engine,
            };
            run_bench(&input, job, repeat.max(1), write, json, &kicad)
        }
        Some(Command::GenBoard {
            size_log2,
            components,
            seed,
            output,
        }) => {
            let layout = mortonmesh::board(size_log2, components, seed);
            match write_file_atomically(&output, |w| write_geojson(&layout, w)) {
                Ok(()) => {
                    stderr!(
                        "{}: {} features, {} edges on [0, {}]²",
                        output.display(),
                        layout.features().len(),
                        layout.edge_count(),
                        layout.size()
                    );
                    0
                }
                Err(e) => report(&output, &Failure::Io(e)),
            }
        }
    }
}

fn usage(msg: &str) -> i32 {
    stderr!("mortonmesh: {msg}");
    2
}

fn set_threads(threads: Option<usize>) -> Result<(), i32> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(usage("--threads must be at least 1"));
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            stderr!("mortonmesh: cannot start {n} threads: {e}");
            return Err(1);
        }
    }
    Ok(())
}

/// Prints a failure, prefixed with the file, and returns its exit status.
fn report(file: &Path, f: &Failure) -> i32 {
    stderr!("{}: {}", file.display(), f);
    f.exit_code()
}

#[derive(Clone, Copy)]
struct OutputStyle {
    binary: bool,
    ascii_vtu: bool,
}

impl OutputStyle {
    fn format_of(self, path: &Path) -> Result<Format, Error> {
        Ok(match Format::from_path(path)? {
            Format::Msh if self.binary => Format::MshBinary,
            Format::Vtu if self.ascii_vtu => Format::VtuAscii,
            f => f,
        })
    }

    fn format(self, f: FormatArg) -> Format {
        match f {
            FormatArg::Msh if self.binary => Format::MshBinary,
            FormatArg::Msh => Format::Msh,
            FormatArg::Vtu if self.ascii_vtu => Format::VtuAscii,
            FormatArg::Vtu => Format::Vtu,
            FormatArg::Svg => Format::Svg,
        }
    }
}

/// A spinner on stderr for big jobs, only when stderr is a terminal.
fn spinner(show: bool) -> Option<indicatif::ProgressBar> {
    if !show || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new_spinner();
    pb.enable_steady_tick(std::time::Duration::from_millis(100));
    Some(pb)
}

/// Reads an input (GeoJSON or KiCad), printing the import summary unless `quiet`.
fn load(
    input: &Path,
    kicad: &KicadArgs,
    quiet: bool,
    when: Validation,
) -> Result<Vec<Loaded>, Failure> {
    let (loaded, summary) = pipeline::load_all(input, kicad, when)?;
    if let (Some(s), false) = (summary, quiet) {
        stderr!("{}: {s}", input.display());
    }
    Ok(loaded)
}

/// The name a board's layer is reported under: `board.kicad_pcb [F.Cu]`.
fn label(input: &Path, l: &Loaded) -> String {
    match &l.layer {
        Some(layer) => format!("{} [{layer}]", input.display()),
        None => input.display().to_string(),
    }
}

fn run_single(
    input: &Path,
    outputs: &[PathBuf],
    style: OutputStyle,
    job: Job,
    kicad: &KicadArgs,
    quiet: bool,
) -> i32 {
    let mut targets = Vec::new();
    for o in outputs {
        match style.format_of(o) {
            Ok(f) => targets.push((o.clone(), f)),
            Err(e) => return report(o, &Failure::Usage(e)),
        }
    }
    // A board of about a million leaves or more is a few hundred kilobytes of GeoJSON.
    let progress = spinner(!quiet && std::fs::metadata(input).is_ok_and(|m| m.len() > 256 << 10));
    let loaded = match load(input, kicad, quiet, Validation::BesideBuild) {
        Ok(l) => l,
        Err(f) => {
            if let Some(p) = progress {
                p.finish_and_clear();
            }
            return report(input, &f);
        }
    };
    let many = loaded.len() > 1;
    for l in &loaded {
        let t: Vec<(PathBuf, Format)> = targets
            .iter()
            .map(|(p, f)| (output_name(p, l.layer.as_deref(), many), *f))
            .collect();
        match job.run_loaded(l, &t, progress.as_ref()) {
            Ok(o) => {
                if let Some(p) = &progress {
                    p.finish_and_clear();
                }
                if !quiet {
                    stderr!("{}", o.summary(&label(input, l)));
                }
            }
            Err(f) => {
                if let Some(p) = &progress {
                    p.finish_and_clear();
                }
                return report(input, &f);
            }
        }
    }
    0
}

fn run_import(input: &Path, output: Option<PathBuf>, kicad: &KicadArgs, quiet: bool) -> i32 {
    if !pipeline::is_kicad(input) {
        return usage("import reads KiCad boards (.kicad_pcb)");
    }
    let loaded = match load(input, kicad, quiet, Validation::Now) {
        Ok(l) => l,
        Err(f) => return report(input, &f),
    };
    let base = output.unwrap_or_else(|| input.with_extension("geojson"));
    let many = loaded.len() > 1;
    for l in &loaded {
        let out = output_name(&base, l.layer.as_deref(), many);
        if let Err(e) = write_file_atomically(&out, |w| write_geojson(&l.layout, w)) {
            return report(&out, &Failure::Io(e));
        }
        if !quiet {
            stderr!(
                "{}: {} features, {} edges, U = {}",
                out.display(),
                l.layout.features().len(),
                l.layout.edge_count(),
                l.layout.size()
            );
        }
    }
    0
}

fn run_sample() -> i32 {
    let job = Job {
        balance: Balance::Edge,
        engine: Engine::Linear,
    };
    let targets = [
        (PathBuf::from("board.msh"), Format::Msh),
        (PathBuf::from("board.svg"), Format::Svg),
    ];
    match job.run_text(SAMPLE, &targets, None) {
        Ok(o) => {
            stdout!("meshed {SAMPLE_NAME}");
            stdout!("{}", o.summary("  board"));
            stdout!(
                "wrote board.msh (Gmsh MSH 4.1) and board.svg; see `mortonmesh --help` for more"
            );
            0
        }
        Err(f) => report(Path::new(SAMPLE_NAME), &f),
    }
}

#[allow(clippy::too_many_arguments)]
fn run_batch(
    inputs: &[PathBuf],
    dir: &Path,
    formats: &[FormatArg],
    style: OutputStyle,
    job: Job,
    kicad: &KicadArgs,
    quiet: bool,
) -> i32 {
    if let Err(e) = std::fs::create_dir_all(dir) {
        stderr!("{}: {e}", dir.display());
        return 1;
    }
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let pb = indicatif::ProgressBar::new(inputs.len() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} boards {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        pb
    });
    let started = Instant::now();
    // Per input: its rows (name, result) and the import summary.
    type Rows = (Vec<(String, Result<Outcome, Failure>)>, Option<String>);
    let results: Vec<Rows> = inputs
        .par_iter()
        .map(|input| {
            let stem = input.file_stem().unwrap_or(input.as_os_str());
            let r = match pipeline::load_all(input, kicad, Validation::BesideBuild) {
                Err(f) => (vec![(input.display().to_string(), Err(f))], None),
                Ok((loaded, summary)) => {
                    let many = loaded.len() > 1;
                    let rows = loaded
                        .iter()
                        .map(|l| {
                            let targets: Vec<(PathBuf, Format)> = formats
                                .iter()
                                .map(|&f| {
                                    let f = style.format(f);
                                    let base = dir.join(stem).with_extension(f.extension());
                                    (output_name(&base, l.layer.as_deref(), many), f)
                                })
                                .collect();
                            (label(input, l), job.run_loaded(l, &targets, None))
                        })
                        .collect();
                    (rows, summary)
                }
            };
            if let Some(b) = &bar {
                b.inc(1);
            }
            r
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut worst = 0;
    for (input, (rows, summary)) in inputs.iter().zip(&results) {
        if let (Some(s), false) = (summary, quiet) {
            stderr!("{}: {s}", input.display());
        }
        for (name, r) in rows {
            match r {
                Ok(o) if !quiet => stderr!("{}", o.summary(name)),
                Ok(_) => {}
                Err(f) => worst = worst.max(report(input, f)),
            }
        }
    }
    if !quiet {
        let rows: Vec<&(String, Result<Outcome, Failure>)> =
            results.iter().flat_map(|(r, _)| r.iter()).collect();
        let w = rows.iter().map(|(n, _)| n.len()).max().unwrap_or(4).max(4);
        stdout!(
            "{:w$}  {:>6}  {:>10}  {:>11}  {:>8}",
            "file",
            "status",
            "leaves",
            "triangles",
            "seconds"
        );
        for (name, r) in &rows {
            match r {
                Ok(o) => stdout!(
                    "{name:w$}  {:>6}  {:>10}  {:>11}  {:>8.3}",
                    "ok",
                    o.leaves,
                    o.triangles,
                    o.phases.total_with_write()
                ),
                Err(f) => stdout!("{name:w$}  {:>6}", f.short()),
            }
        }
        let ok = rows.iter().filter(|(_, r)| r.is_ok()).count();
        stdout!(
            "{ok} of {} boards meshed in {:.3} s",
            rows.len(),
            started.elapsed().as_secs_f64()
        );
    }
    worst
}

fn run_check(inputs: &[PathBuf], kicad: &KicadArgs) -> i32 {
    let mut worst = 0;
    for input in inputs {
        let t = Instant::now();
        match load(input, kicad, false, Validation::Now) {
            Ok(loaded) => {
                for l in &loaded {
                    let layout = &l.layout;
                    let polygons: usize = layout.features().iter().map(|f| f.polygons.len()).sum();
                    stdout!(
                        "{}: OK: {} features, {} polygons, {} edges, U = {} ({:.3} s)",
                        label(input, l),
                        layout.features().len(),
                        polygons,
                        layout.edge_count(),
                        layout.size(),
                        t.elapsed().as_secs_f64()
                    );
                }
            }
            Err(f) => worst = worst.max(report(input, &f)),
        }
    }
    worst
}

fn run_tree(
    input: &Path,
    balance: TreeBalanceArg,
    engine: Engine,
    output: &Path,
    kicad: &KicadArgs,
) -> i32 {
    let loaded = match load(input, kicad, false, Validation::Now) {
        Ok(l) => l,
        Err(f) => return report(input, &f),
    };
    let many = loaded.len() > 1;
    for l in &loaded {
        let out = output_name(output, l.layer.as_deref(), many);
        let code = write_tree(input, &l.layout, balance, engine, &out);
        if code != 0 {
            return code;
        }
    }
    0
}

fn write_tree(
    input: &Path,
    layout: &mortonmesh::Layout,
    balance: TreeBalanceArg,
    engine: Engine,
    output: &Path,
) -> i32 {
    let balance = match balance {
        TreeBalanceArg::Edge => Some(Balance::Edge),
        TreeBalanceArg::Corner => Some(Balance::Corner),
        TreeBalanceArg::None => None,
    };
    if let Err(f) = pipeline::check_size(layout) {
        return report(input, &f);
    }
    let leaves = pipeline::leaves(layout, engine, balance);
    let shift = mortonmesh::MAX_LEVEL - layout.size_log2();
    let written = write_file_atomically(output, |w| {
        let mut line = String::with_capacity(32);
        for k in &leaves {
            line.clear();
            use std::fmt::Write as _;
            let _ = writeln!(line, "{} {} {}", k.x() >> shift, k.y() >> shift, k.level());
            w.write_all(line.as_bytes()).map_err(|e| Error::Write {
                kind: e.kind(),
                message: e.to_string(),
            })?;
        }
        Ok(())
    });
    match written {
        Ok(()) => {
            stderr!("{}: {} leaves", output.display(), leaves.len());
            0
        }
        Err(e) => report(output, &Failure::Io(e)),
    }
}

fn run_bench(
    input: &Path,
    job: Job,
    repeat: usize,
    write: Option<PathBuf>,
    json: bool,
    kicad: &KicadArgs,
) -> i32 {
    let text = match pipeline::read_text(input) {
        Ok(t) => t,
        Err(f) => return report(input, &f),
    };
    let kicad_file = pipeline::is_kicad(input);
    if kicad_file && kicad.layers.len() > 1 {
        return usage("bench times one layer: give a single --layer");
    }
    let mut runs: Vec<Outcome> = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let targets: Vec<(PathBuf, Format)> = write
            .iter()
            .map(|p| (p.clone(), Format::MshBinary))
            .collect();
        let r = if kicad_file {
            pipeline::load_text_as(&text, true, kicad, Validation::BesideBuild, Instant::now())
                .and_then(|(l, _)| match l.first() {
                    Some(l) => job.run_loaded(l, &targets, None),
                    None => Err(Failure::Internal(Error::Write {
                        kind: std::io::ErrorKind::Other,
                        message: "the import gave no layer".into(),
                    })),
                })
        } else {
            job.run_text(&text, &targets, None)
        };
        match r {
            Ok(o) => runs.push(o),
            Err(f) => return report(input, &f),
        }
    }
    let med = Phases::median(runs.iter().map(|o| &o.phases));
    let last = &runs[runs.len() - 1];
    let report = pipeline::BenchReport::new(job.engine, repeat, last, &med, text.len());
    if json {
        match serde_json::to_string(&report) {
            Ok(s) => stdout!("{s}"),
            Err(e) => {
                stderr!("mortonmesh: {e}");
                return 1;
            }
        }
    } else {
        stdout!("{}", report.table());
    }
    0
}
