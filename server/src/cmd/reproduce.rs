//! `shellfrag reproduce --preset quick|paper --out DIR`: the paper's two sweeps, the analysis,
//! a few sensitivity sweeps and DIR/report.md ([`shellfrag_study::reproduce`]).

use crate::error::CliError;
use shellfrag_study::reproduce::presets::PresetName;
use shellfrag_study::reproduce::{reproduce, ReproduceSpec};
use shellfrag_study::sweep::Shard;
use std::path::PathBuf;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetArg {
    /// Small and fast (< 3 minutes on 2 cores): the qualitative facts, asserted (CI).
    Quick,
    /// The crack-forming model of configs/paper-impact.json (beams) at N = 10^4 and 2 x 10^4:
    /// exponents with a finite-size check (hours on 2 cores); N = 4 x 10^4 through --shard.
    Paper,
}

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Which preset.
    #[arg(long, value_enum, default_value = "quick")]
    pub preset: PresetArg,
    /// Output directory (report.md, analysis.json, figures/, sweeps/).
    #[arg(long)]
    pub out: PathBuf,
    /// Runs executed at the same time (default: number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Skip the sensitivity sweeps (N, damping, placement, dt, venting).
    #[arg(long)]
    pub no_variants: bool,
    /// Do not fail when a qualitative check fails (the report still marks it).
    #[arg(long)]
    pub no_check: bool,
    /// Run only shard i of n (0 <= i < n) of the preset's sharded sweeps (paper: N = 4 x 10^4)
    /// into OUT/sweeps/NAME.shard-i-of-n.csv, and nothing else; a run without --shard
    /// analyses the shards present.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

pub fn main(args: ReproduceArgs) -> Result<(), CliError> {
    let shard = match &args.shard {
        None => None,
        Some(s) => Some(
            s.parse::<Shard>()
                .map_err(|e| CliError::bad_input(format!("--shard {e}")))?,
        ),
    };
    let spec = ReproduceSpec {
        preset: match args.preset {
            PresetArg::Quick => PresetName::Quick,
            PresetArg::Paper => PresetName::Paper,
        },
        out: args.out,
        jobs: args.jobs,
        variants: !args.no_variants,
        check: !args.no_check,
        shard,
    };
    Ok(reproduce(&spec)?)
}
