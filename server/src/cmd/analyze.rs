//! `shellfrag analyze`: merge sweep shards, find the critical points, fit the exponents with
//! bootstrap errors and draw the figures ([`shellfrag_study::analyze`], method:
//! docs/analysis.md).

use crate::error::CliError;
use shellfrag_study::analysis::Options;
use shellfrag_study::analyze::{run_analysis, summary_text, AnalysisSpec};
use std::path::PathBuf;

/// Options of this sub-command.
#[derive(clap::Args, Debug, Clone)]
pub struct AnalyzeArgs {
    /// Sweep CSVs (shards are merged; `FILE.masses.jsonl` next to each is read too).
    #[arg(long, num_args = 1.., required = true)]
    pub input: Vec<PathBuf>,
    /// Output directory: analysis.json, merged.csv, figures/*.svg.
    #[arg(long)]
    pub out: PathBuf,
    /// Fit window above x_c in t = |x - x_c| / x_c, `lo:hi`.
    #[arg(long, default_value = "0.02:0.3")]
    pub window_above: String,
    /// Fit window below x_c (impact), `lo:hi`.
    #[arg(long, default_value = "0.02:0.3")]
    pub window_below: String,
    /// Bootstrap resamples over realizations.
    #[arg(long, default_value_t = 200)]
    pub bootstrap: usize,
    /// Logarithmic bins per decade of F(m).
    #[arg(long, default_value_t = 5)]
    pub bins_per_decade: usize,
    /// Lower end of the F(m) fits, in mean node masses.
    #[arg(long, default_value_t = 2.0)]
    pub m_lo_nodes: f64,
    /// Exit with status 1 if a qualitative check fails.
    #[arg(long)]
    pub check: bool,
    /// No summary on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_window(s: &str, name: &str) -> Result<(f64, f64), CliError> {
    let bad = || CliError::bad_input(format!("--{name} `{s}`: expected lo:hi with 0 < lo < hi"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a > 0.0 && b > a) {
        return Err(bad());
    }
    Ok((a, b))
}

impl AnalyzeArgs {
    fn spec(&self) -> Result<AnalysisSpec, CliError> {
        Ok(AnalysisSpec {
            inputs: self.input.clone(),
            out: self.out.clone(),
            options: Options {
                window_above: parse_window(&self.window_above, "window-above")?,
                window_below: parse_window(&self.window_below, "window-below")?,
                bins_per_decade: self.bins_per_decade.clamp(1, 50),
                m_lo_nodes: self.m_lo_nodes,
                bootstrap: self.bootstrap,
                ..Options::default()
            },
        })
    }
}

pub fn main(args: AnalyzeArgs) -> Result<(), CliError> {
    let (out, _) = run_analysis(&args.spec()?)?;
    if !args.quiet {
        eprint!("{}", summary_text(&out));
        eprintln!("wrote {}", args.out.join("analysis.json").display());
    }
    let failed = out.failed_checks();
    if args.check && !failed.is_empty() {
        return Err(CliError::failure(format!(
            "qualitative checks failed: {}",
            failed.join("; ")
        )));
    }
    Ok(())
}
