//! `shellfrag sweep`: a grid of loads x realizations, sharded and resumable
//! ([`shellfrag_study::sweep`]).

use crate::error::CliError;
use shellfrag_files::config::{config_shape, config_value, read_config_file};
use shellfrag_study::loads::{parse_loads, LoadKind};
use shellfrag_study::sweep::{run_sweep, Shard, SweepSpec};
use std::path::PathBuf;

/// Options of this sub-command.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Base run configuration (JSON); without it the defaults are used.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a field of the base config: `--set nodes=20000` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The load that is swept.
    #[arg(long, value_parser = ["impact", "pressure", "plate"])]
    pub kind: String,
    /// Loads: `a:b:n` (n values from a to b, evenly spaced) or a list `a,b,c`. Natural units
    /// (E0/E*, P0/P*) unless --raw.
    #[arg(long)]
    pub loads: String,
    /// The loads are raw: impact or plate velocity v0 (m/s) or pressure P0 (Pa).
    #[arg(long)]
    pub raw: bool,
    /// Realizations (seeds) per load.
    #[arg(long, default_value_t = 4)]
    pub realizations: u64,
    /// Seed of the first realization; realization r uses seed0 + r.
    #[arg(long, default_value_t = 1)]
    pub seed0: u64,
    /// Run only shard i of n (0 <= i < n): the runs k with k mod n == i.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output CSV (one row per run); masses go to the same name with `.masses.jsonl`.
    #[arg(long)]
    pub out: PathBuf,
    /// Runs executed at the same time (default: number of cores). Each run is single-threaded.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// After the grid, add this many loads where the mean M_max/M_tot drops most.
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    /// With --refine and --shard: the CSVs of the other shards (read for the grid's results).
    #[arg(long, num_args = 1..)]
    pub refine_with: Vec<PathBuf>,
    /// No progress bar and no final line.
    #[arg(long, short)]
    pub quiet: bool,
}

impl SweepArgs {
    fn spec(self) -> Result<SweepSpec, CliError> {
        let text = read_config_file(self.config.as_deref())?;
        let base = config_shape(config_value(&text, &self.set)?)?;
        let kind: LoadKind = self.kind.parse().map_err(CliError::bad_input)?;
        let loads =
            parse_loads(&self.loads).map_err(|e| CliError::bad_input(format!("--loads {e}")))?;
        let shard = match &self.shard {
            Some(s) => s
                .parse::<Shard>()
                .map_err(|e| CliError::bad_input(format!("--shard {e}")))?,
            None => Shard::ALL,
        };
        if self.realizations == 0 {
            return Err(CliError::bad_input("--realizations must be >= 1"));
        }
        Ok(SweepSpec {
            base,
            kind,
            loads,
            raw: self.raw,
            realizations: self.realizations,
            seed0: self.seed0,
            shard,
            out: self.out,
            jobs: self.jobs,
            refine: self.refine,
            refine_with: self.refine_with,
            quiet: self.quiet,
        })
    }
}

pub fn main(args: SweepArgs) -> Result<(), CliError> {
    run_sweep(&args.spec()?)?;
    Ok(())
}
