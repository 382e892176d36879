//! report.md: the reproduction's results against the paper, its parameters, its checks and
//! its figures.

use crate::analysis::transition::largest_drop;
use crate::analysis::{Dataset, DatasetResult, Estimate, Side};
use crate::analyze::AnalysisOutput;
use crate::reproduce::presets::{Preset, Setting, Variant};
use crate::reproduce::referee;
use crate::reproduce::sharded::ShardedPart;
use std::fmt::Write as _;

fn joined(settings: &[Setting], sep: &str) -> String {
    settings
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(sep)
}

fn window((lo, hi): (f64, f64)) -> String {
    format!("{lo}:{hi}")
}

fn pm(e: &Estimate) -> String {
    if e.err.is_finite() {
        format!("{:.3} ± {:.3}", e.value, e.err)
    } else {
        format!("{:.3} (no error: too few realizations)", e.value)
    }
}

/// The paper's values (Wittel et al., PRL 93, 035504, 2004).
fn paper_value(name: &str) -> &'static str {
    match name {
        "alpha" => "0.66 ± 0.02",
        "beta" => "0.5 ± 0.02",
        "gamma_above" | "gamma_below" => "0.8 ± 0.02",
        "tau_impact" => "1.35 ± 0.03 (eggs: 1.35 ± 0.02)",
        "tau_pressure" => "1.55 ± 0.03",
        "delta" => "1.6 ± 0.03",
        _ => "—",
    }
}

fn exponent_rows(s: &mut String, d: &DatasetResult, main: bool) {
    let kind = &d.kind;
    let lbl = if kind == "impact" { "E" } else { "P" };
    if let (Some(x), Some(c)) = (&d.x_c, &d.critical) {
        let _ = writeln!(
            s,
            "| {kind}: critical point {lbl}_c / {lbl}* (N = {}) | {} | searched in [{}, {}]{}, score (mean R²) {:.3} | — (paper gives no value in these units) |",
            d.n_nodes,
            pm(x),
            c.search.0,
            c.search.1,
            if c.at_boundary { ", **at the interval end**" } else { "" },
            c.score
        );
    }
    let Some(c) = &d.critical else {
        let _ = writeln!(
            s,
            "| {kind} (N = {}): no critical point found | — | — | — |",
            d.n_nodes
        );
        return;
    };
    for b in &c.branches {
        let name = match (b.quantity, b.side) {
            ("m_max", Side::Above) => "alpha",
            ("m_max", _) => "beta",
            ("mbar", Side::Above) => "gamma_above",
            _ => "gamma_below",
        };
        let what = match name {
            "alpha" => format!("alpha: M_max/M_tot ~ ({lbl}0-{lbl}_c)^-alpha above"),
            "beta" => format!("beta: M_max/M_tot ~ ({lbl}_c-{lbl}0)^beta below"),
            "gamma_above" => "gamma (above): Mbar ~ abs(x-x_c)^-gamma".to_string(),
            _ => "gamma (below): Mbar ~ abs(x-x_c)^-gamma".to_string(),
        };
        let Some(e) = d.exponents.get(name) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {kind}: {what} (N = {}) | {} | t = {:.3} … {:.3} ({} loads), R² = {:.3} | {} |",
            d.n_nodes,
            pm(e),
            b.t_range.0,
            b.t_range.1,
            b.n_points,
            b.r2,
            if main { paper_value(name) } else { "" }
        );
    }
    for (t, e) in &d.tau {
        let _ = writeln!(
            s,
            "| {kind}: tau, F(m) ~ m^-tau at {lbl}0/{lbl}* = {} (N = {}) | {} | m/M_tot = {:.2e} … {:.2e} ({:.2} decades, {} bins), R² = {:.3} | {} |",
            t.load,
            d.n_nodes,
            pm(e),
            t.m_range.0,
            t.m_range.1,
            t.decades,
            t.n_bins,
            t.r2,
            if main { paper_value(if kind == "impact" { "tau_impact" } else { "tau_pressure" }) } else { "" }
        );
    }
    if let Some((c, e)) = &d.collapse {
        let _ =
            writeln!(
            s,
            "| {kind}: delta, collapse F(m) Mbar^delta vs m/Mbar (N = {}) | {} | loads {} | {} |",
            d.n_nodes,
            pm(e),
            c.loads.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(", "),
            if main { paper_value("delta") } else { "" }
        );
    }
}

fn qualitative_rows(s: &mut String, out: &AnalysisOutput) {
    for d in &out.datasets {
        let c = &d.curves;
        if d.kind == "impact" {
            let p = (0..c.loads.len())
                .max_by(|&a, &b| c.mbar[a].0.total_cmp(&c.mbar[b].0))
                .unwrap_or(0);
            let _ = writeln!(
                s,
                "| impact: transition (N = {}) | M_max/M_tot falls from {:.2} to {:.2} over E0/E* = {} … {}; Mbar/M_tot peaks ({:.3}) at E0/E* = {} | | continuous at E_c; Mbar peaks at E_c |",
                d.n_nodes,
                c.m_max.first().map_or(f64::NAN, |v| v.0),
                c.m_max.last().map_or(f64::NAN, |v| v.0),
                c.loads.first().copied().unwrap_or(f64::NAN),
                c.loads.last().copied().unwrap_or(f64::NAN),
                c.mbar[p].0,
                c.loads[p]
            );
        } else {
            if let Some((j, _)) = largest_drop(c) {
                let _ = writeln!(
                    s,
                    "| pressure: transition (N = {}) | the mean M_max/M_tot drops most, from {:.3} to {:.3}, between P0/P* = {} and {} (how each realization jumps: the checks below) | | abrupt at P_c (finite jump of M_max/M_tot) |",
                    d.n_nodes, c.m_max[j - 1].0, c.m_max[j].0, c.loads[j - 1], c.loads[j]
                );
            }
        }
    }
}

fn variant_table(s: &mut String, rows: &[(Variant, AnalysisOutput)]) {
    let _ = writeln!(
        s,
        "| variant | loads × realizations | x_c | M_max/M_tot at the load just above x_c | Mbar/M_tot peak (at load) | time-limited / diverged runs |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (v, out) in rows {
        for d in &out.datasets {
            let c = &d.curves;
            let xc = d.x_c.as_ref().map_or("none".to_string(), pm);
            let above = d
                .x_c
                .as_ref()
                .and_then(|x| (0..c.loads.len()).find(|&i| c.loads[i] > x.value))
                .map_or("—".to_string(), |i| {
                    format!(
                        "{:.3} ± {:.3} (at {})",
                        c.m_max[i].0, c.m_max[i].1, c.loads[i]
                    )
                });
            let p = (0..c.loads.len())
                .max_by(|&a, &b| c.mbar[a].0.total_cmp(&c.mbar[b].0))
                .unwrap_or(0);
            let _ = writeln!(
                s,
                "| {} | {} × {} | {} | {} | {:.4} ({}) | {} / {} of {} |",
                v.label,
                v.spec.loads,
                v.spec.realizations,
                xc,
                above,
                c.mbar.get(p).map_or(f64::NAN, |m| m.0),
                c.loads.get(p).copied().unwrap_or(f64::NAN),
                d.time_limited,
                d.diverged,
                d.n_runs + d.diverged
            );
        }
    }
}

/// The sharded sweeps: what is present, what it cost, and how to run the rest.
fn sharded_table(s: &mut String, p: &Preset, sharded: &[ShardedPart]) {
    if sharded.is_empty() {
        return;
    }
    let _ = writeln!(s, "\nSharded sweeps (too large for one invocation): each shard runs with `shellfrag reproduce --preset {} --out DIR --shard I/N`, I = 0 … N−1, any N, on one machine after another or on several (copy the shard files into DIR/sweeps); a shard resumes like every sweep. This report analyses the runs present; the checks of a sweep with runs missing are shown but do not fail the command.\n", p.name);
    let _ = writeln!(
        s,
        "| sweep | kind | N | loads | realizations | runs present | CPU time of those (s) | files |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for part in sharded {
        let m = &part.sweep;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} of {} | {:.0} | {} |",
            m.name,
            m.kind.name(),
            m.nodes,
            m.loads,
            m.realizations,
            part.runs,
            part.expected,
            part.cpu_s,
            part.files.len()
        );
    }
}

/// The runs of each dataset: how many, and how many stopped early or diverged.
fn runs_table(s: &mut String, out: &AnalysisOutput) {
    let _ = writeln!(s, "\n## Runs\n");
    let _ = writeln!(s, "| dataset | runs | seeds | time-limited (did not relax within max_time) | diverged (left out) |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for d in &out.datasets {
        let _ = writeln!(
            s,
            "| {} N = {} | {} | {} | {} | {} |",
            d.kind, d.n_nodes, d.n_runs, d.n_seeds, d.time_limited, d.diverged
        );
    }
}

/// The referee's sections: the paper table with the 2-SE check, the window table, the cracks
/// and Figure 3 at the critical points, the CPU time per part.
fn referee_sections(
    s: &mut String,
    out: &AnalysisOutput,
    results: &[(Dataset, DatasetResult)],
    pictures: &[String],
) {
    let _ = writeln!(s, "\n## Every exponent against the paper\n");
    let _ = writeln!(s, "tau two ways: `tau_collapse` from the collapse F(m) Mbar^delta against m/Mbar with tau and delta fitted together (per fragment normalisation), `tau_cutoff` from a power law times an exponential of F(m) in mean node masses (at the first load of F(m)); delta from the collapse spread (`delta`) and from the joint fit under both normalisations. The check: |value − paper| ≤ 2 √(SE² + SE_paper²); the distance is given in combined SE.\n");
    referee::paper_table(s, out);
    let _ = writeln!(s, "\n## How the exponents move with the fit window\n");
    let _ = writeln!(s, "The whole analysis (x_c included) repeated with both windows t = abs(x − x_c)/x_c from the lower end up to the given t (50 bootstrap resamples each):\n");
    referee::window_table(s, out);
    let _ = writeln!(s, "\n## Cracks at the critical points\n");
    referee::crack_table(s, results);
    let _ = writeln!(s, "\n## CPU time per part\n");
    referee::cpu_table(s, results);
    if !pictures.is_empty() {
        let _ = writeln!(s, "\n## Figure 3 at the critical points\n");
        for f in pictures {
            let _ = writeln!(s, "![{f}]({f})\n");
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub fn report(
    p: &Preset,
    out: &AnalysisOutput,
    (results, pictures): (&[(Dataset, DatasetResult)], &[String]),
    (refined, sharded): (&[Vec<f64>], &[ShardedPart]),
    variants: &[(Variant, AnalysisOutput)],
    (wall_s, cpu_main, cpu_all, cpu_sharded): (f64, f64, f64, f64),
    (runs, ran, skipped): (usize, usize, usize),
    jobs: usize,
    failed: &[String],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Reproduction of \"Fragmentation of shells\" (Wittel et al., PRL 93, 035504, 2004): preset `{}`\n", p.name);
    let _ = writeln!(
        s,
        "Generated by `shellfrag reproduce --preset {}`. {} runs ({} simulated by this invocation, {} already present from an earlier, interrupted or complete one and skipped); wall time of this invocation (its sweeps, the analysis and the Figure 3 runs) {:.0} s ({:.1} min) with {} parallel runs; CPU time of all runs {:.0} s ({:.1} min), {:.0} s of it in the main sweeps and {:.0} s in the sharded ones. Method: docs/analysis.md. Loads are in natural units: E0/E* (impact) and P0/P* (pressure), docs/model.md.\n",
        p.name,
        runs,
        ran,
        skipped,
        wall_s,
        wall_s / 60.0,
        jobs,
        cpu_all,
        cpu_all / 60.0,
        cpu_main,
        cpu_sharded
    );
    let _ = writeln!(s, "## Parameters\n");
    let settings = if p.base.is_empty() {
        String::new()
    } else {
        format!(" with `{}`", joined(&p.base, "`, `"))
    };
    let _ = writeln!(s, "Every sweep starts from {}{settings}; realization r uses seed 1 + r (the same tessellations at every load).\n", p.start);
    let _ = writeln!(
        s,
        "| sweep | kind | N | loads | refined: loads added where M_max/M_tot drops most | realizations | extra settings |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (m, extra) in p.main.iter().zip(refined) {
        let extra: Vec<String> = extra.iter().map(|x| format!("{x:.4}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            m.name,
            m.kind.name(),
            m.nodes,
            m.loads,
            if extra.is_empty() {
                "—".to_string()
            } else {
                extra.join(", ")
            },
            m.realizations,
            joined(&m.settings, ", ")
        );
    }
    sharded_table(&mut s, p, sharded);
    let _ = writeln!(
        s,
        "\nAnalysis: fit windows t = abs(x - x_c)/x_c in {} (above) and {} (below), {} bootstrap resamples over realizations, F(m) in 5 log bins per decade fitted from 2 mean node masses up to max(Mbar, 10 × that).\n",
        window(p.window_above),
        window(p.window_below),
        p.bootstrap
    );
    let _ = writeln!(s, "## Results against the paper\n");
    let _ = writeln!(
        s,
        "| quantity | this run ± error | fit range / detail | paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    qualitative_rows(&mut s, out);
    for d in &out.datasets {
        exponent_rows(&mut s, d, true);
    }
    let _ = writeln!(s, "\nErrors are the standard deviation over bootstrap resamples of the realizations (the whole analysis, including the search for x_c, is repeated per resample); they do not include the systematic dependence on the fit window or on N. The pressure jump is only bracketed by the load grid (the search interval): there every resample can find the same optimum and the bootstrap error of P_c can be 0, the real uncertainty is the bracket. An x_c marked \"at the interval end\" means the straightest fit wanted x_c outside the bracket around the Mbar peak (impact) or the jump (pressure).\n");
    referee_sections(&mut s, out, results, pictures);
    let _ = writeln!(s, "\n## Qualitative checks\n");
    for d in &out.datasets {
        for c in &d.checks {
            let _ = writeln!(
                s,
                "- [{}] N = {}: {} — {}",
                if c.passed { "x" } else { " " },
                d.n_nodes,
                c.name,
                c.detail
            );
        }
    }
    if !failed.is_empty() {
        let _ = writeln!(s, "\n**Failed checks:** {}\n", failed.join("; "));
    }
    runs_table(&mut s, out);
    if !variants.is_empty() {
        let _ = writeln!(s, "\n## What the results depend on\n");
        let _ = writeln!(s, "Coarse sweeps at N = 5000, 2 realizations each, analysed the same way (x_c and its error from 2 realizations are rough; compare them with the reference row of the same kind):\n");
        variant_table(&mut s, variants);
    }
    let _ = writeln!(s, "\n## Figures\n");
    for f in &out.figures {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}
