//! Analysing sweeps: merge the sweep files, find the critical points, fit the exponents with
//! bootstrap errors and draw the figures (method: docs/analysis.md); writes analysis.json,
//! merged.csv and figures/*.svg.

use crate::analysis::across_sizes::{across_sizes, bimodality_tests, AcrossSizes};
use crate::analysis::bimodality::Bimodality;
use crate::analysis::pseudo_critical::{PseudoCritical, POINT_KINDS};
use crate::analysis::size_figures::{histogram_figure, scaling_figure};
use crate::analysis::windows::{window_table, WindowRow};
use crate::analysis::{self, figures, Dataset, DatasetResult, Options};
use crate::error::StudyError;
use crate::sweep_file::read_runs;
use serde::Serialize;
use shellfrag_files::output::write_atomic;
use std::path::{Path, PathBuf};

/// What to analyse and where to write the results.
#[derive(Clone, Debug)]
pub struct AnalysisSpec {
    /// Sweep CSVs (shards are merged; `FILE.masses.jsonl` next to each is read too).
    pub inputs: Vec<PathBuf>,
    /// Output directory: analysis.json, merged.csv, figures/*.svg.
    pub out: PathBuf,
    pub options: Options,
}

/// What analysis.json holds.
#[derive(Serialize)]
pub struct AnalysisOutput {
    pub inputs: Vec<String>,
    pub n_runs: usize,
    pub duplicates_dropped: usize,
    /// Inputs whose settings could not be checked (sweep files without a record).
    pub warnings: Vec<String>,
    pub options: Options,
    pub datasets: Vec<DatasetResult>,
    /// Per dataset (same order): the exponents at each fit window end.
    pub window_tables: Vec<Vec<WindowRow>>,
    /// Per kind with more than one N: the finite-size scaling over the sizes.
    pub across_sizes: Vec<AcrossSizes>,
    /// M_max/M_tot at each load with enough realizations: one population or two.
    pub bimodality: Vec<Bimodality>,
    /// Figure files written (relative to the output directory).
    pub figures: Vec<String>,
}

impl AnalysisOutput {
    /// The qualitative checks that failed, as "name (N = n)".
    pub fn failed_checks(&self) -> Vec<String> {
        self.failed_checks_except(&[])
    }

    /// The failed checks of every dataset but those of the given (kind, N).
    pub fn failed_checks_except(&self, skip: &[(&str, usize)]) -> Vec<String> {
        self.datasets
            .iter()
            .filter(|d| !skip.contains(&(d.kind.as_str(), d.n_nodes)))
            .flat_map(|d| {
                d.checks
                    .iter()
                    .filter(|c| !c.passed)
                    .map(move |c| format!("{} (N = {})", c.name, d.n_nodes))
            })
            .collect()
    }
}

/// The primary dataset of a kind for the paper's figures: most runs, then the largest N.
pub fn primary(results: &[(Dataset, DatasetResult)], kind: &str) -> Option<usize> {
    (0..results.len())
        .filter(|&i| results[i].0.kind == kind)
        .max_by_key(|&i| (results[i].0.runs.len(), results[i].0.n_nodes))
}

/// Runs the analysis and writes its files; returns what analysis.json holds and the datasets
/// with their results.
pub fn run_analysis(
    spec: &AnalysisSpec,
) -> Result<(AnalysisOutput, Vec<(Dataset, DatasetResult)>), StudyError> {
    let opts = spec.options.clone();
    let read = read_runs(&spec.inputs).map_err(StudyError::Input)?;
    if read.runs.is_empty() {
        return Err(StudyError::Input("--input: no runs found".into()));
    }
    let figures_dir = spec.out.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|e| StudyError::io(&spec.out, e))?;
    let write = |p: &Path, bytes: &[u8]| write_atomic(p, bytes).map_err(|e| StudyError::io(p, e));
    // The merged, sorted sweep.
    let mut merged = read.header.clone();
    merged.push('\n');
    for r in &read.runs {
        merged.push_str(&r.line);
        merged.push('\n');
    }
    write(&spec.out.join("merged.csv"), merged.as_bytes())?;
    let results: Vec<(Dataset, DatasetResult)> = analysis::datasets(&read.runs, &opts)
        .into_iter()
        .map(|ds| {
            let r = analysis::analyze_dataset(&ds, &opts);
            (ds, r)
        })
        .collect();
    let mut figs = Vec::new();
    for (name, svg) in paper_figures(&results, &opts) {
        write(&figures_dir.join(&name), svg.as_bytes())?;
        figs.push(format!("figures/{name}"));
    }
    let all_pairs: Vec<(&Dataset, &DatasetResult)> = results.iter().map(|(d, r)| (d, r)).collect();
    let scaling: Vec<AcrossSizes> = ["impact", "pressure", "plate"]
        .iter()
        .filter_map(|kind| across_sizes(&all_pairs, kind, &opts))
        .collect();
    for a in &scaling {
        let name = format!("finite_size_scaling_{}.svg", a.kind);
        write(
            &figures_dir.join(&name),
            scaling_figure(a, &all_pairs).as_bytes(),
        )?;
        figs.push(format!("figures/{name}"));
    }
    let bimodality: Vec<Bimodality> = results
        .iter()
        .flat_map(|(d, _)| bimodality_tests(d, &opts))
        .collect();
    if let Some(svg) = histogram_figure(&bimodality) {
        let name = "m_max_histograms.svg";
        write(&figures_dir.join(name), svg.as_bytes())?;
        figs.push(format!("figures/{name}"));
    }
    let window_tables = results
        .iter()
        .map(|(d, _)| window_table(d, &opts, opts.bootstrap.min(50)))
        .collect();
    let out = AnalysisOutput {
        inputs: spec
            .inputs
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        n_runs: read.runs.len(),
        duplicates_dropped: read.duplicates,
        warnings: read.warnings.clone(),
        options: opts,
        datasets: results.iter().map(|(_, r)| r.clone()).collect(),
        window_tables,
        across_sizes: scaling,
        bimodality,
        figures: figs,
    };
    let json = serde_json::to_vec_pretty(&out).map_err(|e| StudyError::Failure(e.to_string()))?;
    write(&spec.out.join("analysis.json"), &json)?;
    Ok((out, results))
}

/// The figures (file name, SVG): Fig. 2, 4 and 5 of the paper from each kind's primary
/// dataset, and the finite-size comparison of each kind with more than one N.
fn paper_figures(results: &[(Dataset, DatasetResult)], opts: &Options) -> Vec<(String, String)> {
    let pairs: Vec<(&Dataset, &DatasetResult)> = ["impact", "pressure", "plate"]
        .iter()
        .filter_map(|k| primary(results, k))
        .map(|i| (&results[i].0, &results[i].1))
        .collect();
    let all_pairs: Vec<(&Dataset, &DatasetResult)> = results.iter().map(|(d, r)| (d, r)).collect();
    let mut out = Vec::new();
    if !pairs.is_empty() {
        out.push((
            "fig2_mass_distribution.svg".into(),
            figures::fig2(&pairs, opts),
        ));
        out.push(("fig4_largest_fragment.svg".into(), figures::fig4(&pairs)));
        out.push((
            "fig5_scaling_and_collapse.svg".into(),
            figures::fig5(&pairs, opts),
        ));
    }
    for kind in ["impact", "pressure", "plate"] {
        if let Some(svg) = figures::fig_sizes(&all_pairs, kind) {
            out.push((format!("finite_size_{kind}.svg"), svg));
        }
    }
    out
}

/// A one-screen summary of the results.
pub fn summary_text(out: &AnalysisOutput) -> String {
    let mut s = String::new();
    for w in &out.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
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
        for b in out
            .bimodality
            .iter()
            .filter(|b| b.kind == d.kind && b.n_nodes == d.n_nodes)
        {
            s.push_str(&format!(
                "  M_max/M_tot at {} ({} runs): {:.0} % at {:.2}, {:.0} % at {:.2}; LR {:.1}, p = {:.3}\n",
                b.load,
                b.realizations,
                100.0 * b.lower.weight,
                b.lower.mean,
                100.0 * b.upper.weight,
                b.upper.mean,
                b.likelihood_ratio,
                b.p_value
            ));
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
    for a in &out.across_sizes {
        s.push_str(&format!("{} over N = {:?}\n", a.kind, a.sizes));
        if a.order_collapse.as_ref().is_some_and(|c| c.on_grid_edge) {
            s.push_str(
                "  the M_max collapse's optimum is on its grid's edge: not fixed by the data\n",
            );
        }
        if a.mass_collapse.as_ref().is_some_and(|c| c.on_grid_edge) {
            s.push_str(
                "  the F(s) collapse's optimum is on its grid's edge: not fixed by the data\n",
            );
        }
        let show = |name: &str, e: &Option<crate::analysis::Estimate>| {
            e.as_ref()
                .map(|e| format!("  {name} = {:.3} +- {:.3}\n", e.value, e.err))
                .unwrap_or_default()
        };
        s.push_str(&show("x_c (collapse)", &a.x_c));
        s.push_str(&show("nu", &a.nu));
        s.push_str(&show("beta/nu", &a.beta_over_nu));
        s.push_str(&show("gamma/nu", &a.gamma_over_nu));
        s.push_str(&show("tau (F collapse)", &a.tau));
        s.push_str(&show("D", &a.d));
        s.push_str(&pseudo_critical_text(&a.pseudo_critical));
        for l in &a.local_slopes {
            if let Some((t, e)) = l.plateau_tau {
                s.push_str(&format!(
                    "  N = {} at {}: local-slope tau {:.3} +- {:.3}, drift {:.3} per decade\n",
                    l.n_nodes,
                    l.load,
                    t,
                    e,
                    l.drift_per_decade.unwrap_or(f64::NAN)
                ));
            }
        }
    }
    s
}

/// The pseudo-critical points per size and the fits of their drift, for the summary.
fn pseudo_critical_text(pc: &PseudoCritical) -> String {
    let show = |e: Option<&crate::analysis::Estimate>| {
        e.map_or("none".into(), |e| format!("{:.4} +- {:.4}", e.value, e.err))
    };
    let mut s = String::new();
    for p in &pc.points {
        s.push_str(&format!("  N = {}:", p.n_nodes));
        for kind in POINT_KINDS {
            s.push_str(&format!(" {} {},", kind.name(), show(p.point(kind))));
        }
        s.push_str(&format!(" width {}\n", show(p.width.as_ref())));
    }
    for f in &pc.shift_fits {
        s.push_str(&format!(
            "  {} = x_inf + a L^(-1/nu): x_inf {}, a {}, 1/nu {}, chi2 {:.2} on {} dof{}\n",
            f.point.name(),
            show(Some(&f.x_inf)),
            show(Some(&f.amplitude)),
            show(Some(&f.inverse_nu)),
            f.chi2,
            f.dof,
            if f.on_grid_edge {
                " (1/nu on the scan's edge: not fixed by the data)"
            } else {
                ""
            }
        ));
    }
    if let Some(w) = &pc.width_fit {
        s.push_str(&format!(
            "  width = b L^(-1/nu): 1/nu {}, chi2 {:.2} on {} dof\n",
            show(Some(&w.inverse_nu)),
            w.chi2,
            w.dof
        ));
    }
    s
}

#[cfg(test)]
#[path = "analyze_sizes_tests.rs"]
mod sizes_tests;
