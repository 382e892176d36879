//! `shellfrag`: simulate, watch and analyse the fragmentation of brittle shells.
//!
//! Sub-commands: `serve` (the default: REST + WebSocket + the viewer page), `run`, `mesh`,
//! `bench`. See the README for every option.

mod analysis;
mod cmd_analyze;
mod cmd_bench;
mod cmd_mesh;
mod cmd_reproduce;
mod cmd_run;
mod cmd_sweep;
mod config_input;
mod output;
mod record;
mod refine;
mod serve;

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
    serve: serve::ServeArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the REST API, the WebSocket stream and the viewer page (the default).
    Serve(serve::ServeArgs),
    /// Run one simulation and write summary.json and series.csv.
    Run(cmd_run::RunArgs),
    /// Export a tessellation as JSON.
    Mesh(cmd_mesh::MeshArgs),
    /// Run a grid of loads x realizations (optionally one shard of it) into a CSV.
    Sweep(cmd_sweep::SweepArgs),
    /// Merge sweep shards, find critical points, fit exponents, draw figures.
    Analyze(cmd_analyze::AnalyzeArgs),
    /// Run the paper's sweeps and analysis and write a report.
    Reproduce(cmd_reproduce::ReproduceArgs),
    /// Benchmarks: throughput, scaling, run time against error.
    Bench(cmd_bench::BenchArgs),
}

/// Exit code for bad input (configuration or arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Serve(cli.serve)) {
        Command::Serve(a) => serve::main(a),
        Command::Run(a) => cmd_run::main(a),
        Command::Mesh(a) => cmd_mesh::main(a),
        Command::Sweep(a) => cmd_sweep::main(a),
        Command::Analyze(a) => cmd_analyze::main(a),
        Command::Reproduce(a) => cmd_reproduce::main(a),
        Command::Bench(a) => cmd_bench::main(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// A failure of a sub-command: a one-line message and the process exit code.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl CliError {
    pub fn bad_input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: EXIT_BAD_INPUT,
        }
    }
    pub fn failure(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 1,
        }
    }
}
