//! `shellfrag`: simulate, watch and analyse the fragmentation of brittle shells.
//!
//! Sub-commands: `serve` (the default: REST + WebSocket + the viewer page), `run`, `mesh`,
//! `sweep`, `analyze`, `compare`, `reproduce`, `bench`. Each parses its options into the typed
//! input of the crate that does the work (shellfrag-serve, shellfrag-files, shellfrag-study)
//! and maps its error to an exit code ([`error::CliError`]).

mod bench;
mod cmd;
mod error;
mod logging;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shellfrag",
    version,
    about = "Fragmentation of brittle shells: simulate, watch, analyse",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Options of `serve`, accepted without the sub-command too (`shellfrag --addr ...`).
    #[command(flatten)]
    serve: cmd::serve::ServeArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the REST API, the WebSocket stream and the viewer page (the default).
    Serve(cmd::serve::ServeArgs),
    /// Run one simulation and write summary.json, series.csv, fragments.json, events.json and
    /// figure3.svg.
    Run(cmd::run::RunArgs),
    /// Export a tessellation as JSON.
    Mesh(cmd::mesh::MeshArgs),
    /// Run a grid of loads x realizations (optionally one shard of it) into a CSV.
    Sweep(cmd::sweep::SweepArgs),
    /// Merge sweep shards, find critical points, fit exponents, draw figures.
    Analyze(cmd::analyze::AnalyzeArgs),
    /// Check a sweep against a reference sweep of the same settings: permutation tests over
    /// the realizations, Holm-corrected (the acceptance check of a build that changes numbers).
    Compare(cmd::compare::CompareArgs),
    /// Run the paper's sweeps and analysis and write a report.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// The model-variant study: each variant swept by impact and pressure around its
    /// critical load, with crack diagnostics and Figure 3 pictures.
    Variants(cmd::variants::VariantsArgs),
    /// Benchmarks: throughput, scaling, run time against error.
    Bench(bench::BenchArgs),
    /// Print docs/config.md: every run config field with its default, range, unit and meaning,
    /// written from the fields' declaration.
    ConfigDoc,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    logging::init();
    let result = match cli.command.unwrap_or(Command::Serve(cli.serve)) {
        Command::Serve(a) => cmd::serve::main(a),
        Command::Run(a) => cmd::run::main(a),
        Command::Mesh(a) => cmd::mesh::main(a),
        Command::Sweep(a) => cmd::sweep::main(a),
        Command::Analyze(a) => cmd::analyze::main(a),
        Command::Compare(a) => cmd::compare::main(a),
        Command::Reproduce(a) => cmd::reproduce::main(a),
        Command::Variants(a) => cmd::variants::main(a),
        Command::Bench(a) => bench::main(a),
        Command::ConfigDoc => {
            print!("{}", sim_core::config::config_doc());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
