//! `mortonmesh`: mesh board layouts from the command line (see `mortonmesh --help`).

mod cli;

fn main() {
    std::process::exit(cli::main());
}
