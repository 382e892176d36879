//! `shellfrag variants --spec FILE --out DIR [--report DOC]`: the model-variant study
//! ([`shellfrag_study::variants`]).

use crate::error::CliError;
use shellfrag_study::variants::{run_variants, VariantFile, VariantSpec};
use std::path::PathBuf;

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct VariantsArgs {
    /// The study file (JSON: base config, nodes, realizations, variants with their loads).
    #[arg(long, default_value = "configs/variants.json")]
    pub spec: PathBuf,
    /// Output directory: one sweep CSV and one Figure 3 picture per variant and loading,
    /// report.md. Resumable.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the report into this document between its `<!-- variants:begin -->` and
    /// `<!-- variants:end -->` lines (for example docs/model-variants.md).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Runs executed at the same time (default: number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override the file's node count.
    #[arg(long)]
    pub nodes: Option<usize>,
    /// Override the file's realizations per load.
    #[arg(long)]
    pub realizations: Option<u64>,
    /// Only these variants (comma-separated names).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
}

pub fn main(args: VariantsArgs) -> Result<(), CliError> {
    let text = std::fs::read_to_string(&args.spec)
        .map_err(|e| CliError::bad_input(format!("--spec {}: {e}", args.spec.display())))?;
    let mut file = VariantFile::parse(&text)?;
    if let Some(n) = args.nodes {
        file.nodes = n;
    }
    if let Some(r) = args.realizations {
        file.realizations = r;
    }
    file.check()?;
    Ok(run_variants(&VariantSpec {
        file,
        out: args.out,
        report: args.report,
        jobs: args.jobs,
        only: args.only,
    })?)
}
