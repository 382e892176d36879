//! `shellfrag analyze`: merge sweep shards, find the critical points, fit the exponents with
//! bootstrap errors and draw the figures (method: docs/analysis.md).

use crate::analysis::{self, figures, Dataset, DatasetResult, Options};
use crate::output::write_atomic;
use crate::CliError;
use serde::Serialize;
use std::path::{Path, PathBuf};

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
    #[arg(long, default_value = "0.02:1.0")]
    pub window_above: String,
    /// Fit window below x_c (impact), `lo:hi`.
    #[arg(long, default_value = "0.02:0.6")]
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

/// What analysis.json holds.
#[derive(Serialize)]
pub struct AnalysisOutput {
    pub inputs: Vec<String>,
    pub n_runs: usize,
    pub duplicates_dropped: usize,
    pub options: Options,
    pub datasets: Vec<DatasetResult>,
    /// Figure files written (relative to the output directory).
    pub figures: Vec<String>,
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

/// The primary dataset of a kind for the paper's figures: most runs, then the largest N.
pub fn primary(results: &[(Dataset, DatasetResult)], kind: &str) -> Option<usize> {
    (0..results.len())
        .filter(|&i| results[i].0.kind == kind)
        .max_by_key(|&i| (results[i].0.runs.len(), results[i].0.n_nodes))
}

/// Runs the analysis (also used by `reproduce`).
pub fn run_analysis(
    args: &AnalyzeArgs,
) -> Result<(AnalysisOutput, Vec<(Dataset, DatasetResult)>), CliError> {
    let opts = Options {
        window_above: parse_window(&args.window_above, "window-above")?,
        window_below: parse_window(&args.window_below, "window-below")?,
        bins_per_decade: args.bins_per_decade.clamp(1, 50),
        m_lo_nodes: args.m_lo_nodes,
        bootstrap: args.bootstrap,
        ..Options::default()
    };
    let (runs, header, dups) = analysis::read_runs(&args.input).map_err(CliError::bad_input)?;
    if runs.is_empty() {
        return Err(CliError::bad_input("--input: no runs found"));
    }
    std::fs::create_dir_all(args.out.join("figures"))
        .map_err(|e| CliError::failure(format!("{}: {e}", args.out.display())))?;
    let io = |p: &Path, e: std::io::Error| CliError::failure(format!("{}: {e}", p.display()));
    // The merged, sorted sweep.
    let mut merged = header.clone();
    merged.push('\n');
    for r in &runs {
        merged.push_str(&r.line);
        merged.push('\n');
    }
    let mp = args.out.join("merged.csv");
    write_atomic(&mp, merged.as_bytes()).map_err(|e| io(&mp, e))?;

    let sets = analysis::datasets(&runs, &opts);
    let results: Vec<(Dataset, DatasetResult)> = sets
        .into_iter()
        .map(|ds| {
            let r = analysis::analyze_dataset(&ds, &opts);
            (ds, r)
        })
        .collect();
    let mut figs = Vec::new();
    let pairs: Vec<(&Dataset, &DatasetResult)> = ["impact", "pressure"]
        .iter()
        .filter_map(|k| primary(&results, k))
        .map(|i| (&results[i].0, &results[i].1))
        .collect();
    let all_pairs: Vec<(&Dataset, &DatasetResult)> = results.iter().map(|(d, r)| (d, r)).collect();
    let mut write_fig = |name: &str, svg: String| -> Result<(), CliError> {
        let p = args.out.join("figures").join(name);
        write_atomic(&p, svg.as_bytes()).map_err(|e| io(&p, e))?;
        figs.push(format!("figures/{name}"));
        Ok(())
    };
    if !pairs.is_empty() {
        write_fig("fig2_mass_distribution.svg", figures::fig2(&pairs, &opts))?;
        write_fig("fig4_largest_fragment.svg", figures::fig4(&pairs))?;
        write_fig(
            "fig5_scaling_and_collapse.svg",
            figures::fig5(&pairs, &opts),
        )?;
    }
    for kind in ["impact", "pressure"] {
        if let Some(svg) = figures::fig_sizes(&all_pairs, kind) {
            write_fig(&format!("finite_size_{kind}.svg"), svg)?;
        }
    }
    let out = AnalysisOutput {
        inputs: args.input.iter().map(|p| p.display().to_string()).collect(),
        n_runs: runs.len(),
        duplicates_dropped: dups,
        options: opts,
        datasets: results.iter().map(|(_, r)| r.clone()).collect(),
        figures: figs,
    };
    let jp = args.out.join("analysis.json");
    let json = serde_json::to_vec_pretty(&out).map_err(|e| CliError::failure(e.to_string()))?;
    write_atomic(&jp, &json).map_err(|e| io(&jp, e))?;
    Ok((out, results))
}

/// A one-screen summary of the results.
pub fn summary_text(out: &AnalysisOutput) -> String {
    let mut s = String::new();
    for d in &out.datasets {
        s.push_str(&format!(
            "{} N={} ({} runs, {} seeds, {} diverged, {} time-limited)\n",
            d.kind, d.n_nodes, d.n_runs, d.n_seeds, d.diverged, d.time_limited
        ));
        if let Some(x) = &d.x_c {
            s.push_str(&format!("  x_c = {:.4} +- {:.4}\n", x.value, x.err));
        }
        for (k, e) in &d.exponents {
            s.push_str(&format!("  {k} = {:.3} +- {:.3}\n", e.value, e.err));
        }
        for (t, e) in &d.tau {
            s.push_str(&format!(
                "  tau(load {}) = {:.3} +- {:.3}\n",
                t.load, e.value, e.err
            ));
        }
        if let Some((_, e)) = &d.collapse {
            s.push_str(&format!("  delta = {:.3} +- {:.3}\n", e.value, e.err));
        }
        for c in &d.checks {
            s.push_str(&format!(
                "  [{}] {}: {}\n",
                if c.passed { "pass" } else { "FAIL" },
                c.name,
                c.detail
            ));
        }
    }
    s
}

pub fn main(args: AnalyzeArgs) -> Result<(), CliError> {
    let (out, _) = run_analysis(&args)?;
    if !args.quiet {
        eprint!("{}", summary_text(&out));
        eprintln!("wrote {}", args.out.join("analysis.json").display());
    }
    if args.check {
        let failed: Vec<&str> = out
            .datasets
            .iter()
            .flat_map(|d| d.checks.iter())
            .filter(|c| !c.passed)
            .map(|c| c.name.as_str())
            .collect();
        if !failed.is_empty() {
            return Err(CliError::failure(format!(
                "qualitative checks failed: {}",
                failed.join("; ")
            )));
        }
    }
    Ok(())
}
