//! `shellfrag reproduce --preset quick|paper --out DIR`: runs the paper's two sweeps (impact and
//! pressure), the analysis and a few sensitivity sweeps, and writes DIR/report.md.
//!
//! Sweeps go to DIR/sweeps/*.csv and are resumable: running the same command again after an
//! interruption redoes only the missing runs.

use crate::analysis::{Dataset, DatasetResult, Estimate};
use crate::cmd_analyze::{run_analysis, summary_text, AnalysisOutput, AnalyzeArgs};
use crate::cmd_sweep::{run_sweep, LoadKind, SweepArgs};
use crate::output::write_atomic;
use crate::CliError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetName {
    /// Small and fast (< 3 minutes on 2 cores): the qualitative facts, asserted (CI).
    Quick,
    /// Large enough for exponents, with a finite-size check (target < 15 minutes on 2 cores).
    Paper,
}

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Which preset.
    #[arg(long, value_enum, default_value = "quick")]
    pub preset: PresetName,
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
}

/// One sweep of a preset.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    pub name: &'static str,
    pub kind: LoadKind,
    pub loads: &'static str,
    pub realizations: u64,
    pub nodes: usize,
    /// Loads added after the grid where M_max/M_tot drops most (`sweep --refine`).
    pub refine: usize,
    /// Extra `--set` overrides on top of the preset's base.
    pub sets: Vec<&'static str>,
}

/// A sensitivity sweep: what is changed, relative to which reference.
#[derive(Clone, Debug)]
pub struct Variant {
    pub label: &'static str,
    pub spec: SweepSpec,
}

#[derive(Clone, Debug)]
pub struct Preset {
    pub name: &'static str,
    /// Overrides common to every sweep.
    pub base: Vec<&'static str>,
    pub main: Vec<SweepSpec>,
    pub variants: Vec<Variant>,
    pub bootstrap: usize,
    pub window_above: &'static str,
    pub window_below: &'static str,
}

/// The common physics of both presets: damping so that a damaged shell relaxes, venting so
/// that a broken pressure vessel stops being pushed apart (see docs/reproduction.md). The time
/// step stays at dt_fraction 0.2 (the run default is 0.1): the presets' observables
/// M_max/M_tot and Mbar do not move with dt (bench accuracy, and the dt variant below), while
/// the paper preset's time budget would double.
const BASE: &[&str] = &["damping=0.1", "loading.vent=true", "dt_fraction=0.2"];

fn spec(
    name: &'static str,
    kind: LoadKind,
    loads: &'static str,
    realizations: u64,
    nodes: usize,
    sets: &[&'static str],
) -> SweepSpec {
    SweepSpec {
        name,
        kind,
        loads,
        realizations,
        nodes,
        refine: 0,
        sets: sets.to_vec(),
    }
}

/// A main sweep whose grid is refined by `refine` loads.
fn refined(s: SweepSpec, refine: usize) -> SweepSpec {
    SweepSpec { refine, ..s }
}

pub fn preset(p: PresetName) -> Preset {
    use LoadKind::{Impact, Pressure};
    match p {
        PresetName::Quick => Preset {
            name: "quick",
            base: BASE.to_vec(),
            main: vec![
                refined(
                    spec(
                        "impact_N2000",
                        Impact,
                        "0.9,1.0,1.1,1.2,1.3,1.4,1.5,1.6,1.8,2.0,2.2,2.4,2.6",
                        6,
                        2000,
                        &[],
                    ),
                    3,
                ),
                refined(
                    spec(
                        "pressure_N2000",
                        Pressure,
                        "0.40,0.44,0.46,0.48,0.50,0.52,0.55,0.60,0.65,0.70,0.80,0.90",
                        4,
                        2000,
                        &[],
                    ),
                    2,
                ),
            ],
            variants: Vec::new(),
            bootstrap: 100,
            window_above: "0.02:1.0",
            window_below: "0.02:0.6",
        },
        PresetName::Paper => Preset {
            name: "paper",
            base: BASE.to_vec(),
            main: vec![
                refined(
                    spec("impact_N10000", Impact, "1.0:3.4:13", 6, 10_000, &[]),
                    4,
                ),
                refined(
                    spec("impact_N20000", Impact, "1.2:3.3:8", 4, 20_000, &[]),
                    3,
                ),
                refined(
                    spec(
                        "pressure_N10000",
                        Pressure,
                        "0.44,0.46,0.48,0.49,0.50,0.51,0.52,0.55,0.60,0.70,0.85,1.00",
                        5,
                        10_000,
                        &[],
                    ),
                    2,
                ),
            ],
            variants: vec![
                Variant {
                    label: "impact, reference (N = 5000, damping 0.1)",
                    spec: spec("v_impact_ref", Impact, "0.8:3.5:10", 2, 5000, &[]),
                },
                Variant {
                    label: "impact, N = 5000, damping 0",
                    spec: spec(
                        "v_impact_d0",
                        Impact,
                        "0.80:1.16:10",
                        2,
                        5000,
                        &["damping=0"],
                    ),
                },
                Variant {
                    label: "impact, N = 5000, damping 0.3",
                    spec: spec(
                        "v_impact_d03",
                        Impact,
                        "1.0:4.6:10",
                        2,
                        5000,
                        &["damping=0.3"],
                    ),
                },
                Variant {
                    label: "impact, N = 5000, uniform (Poisson) placement",
                    // Pure Poisson points have very short bonds, so a much smaller stable
                    // step (up to 4.7x the steps per run): half the loads of the other
                    // variants, at their spacing, around where the transition moves to.
                    spec: spec(
                        "v_impact_uniform",
                        Impact,
                        "1.4:2.6:5",
                        2,
                        5000,
                        &["placement=uniform"],
                    ),
                },
                Variant {
                    label: "impact, N = 5000, dt_fraction 0.15 (presets: 0.2)",
                    spec: spec(
                        "v_impact_dt",
                        Impact,
                        "0.8:3.5:10",
                        2,
                        5000,
                        &["dt_fraction=0.15"],
                    ),
                },
                Variant {
                    label: "pressure, reference (N = 5000, vent)",
                    spec: spec("v_pressure_ref", Pressure, "0.40:0.85:10", 2, 5000, &[]),
                },
                Variant {
                    label: "pressure, N = 5000, no venting (the paper's model)",
                    spec: spec(
                        "v_pressure_novent",
                        Pressure,
                        "0.40:0.85:10",
                        2,
                        5000,
                        &["loading.vent=false"],
                    ),
                },
            ],
            bootstrap: 200,
            window_above: "0.02:1.0",
            window_below: "0.02:0.6",
        },
    }
}

fn sweep_args(p: &Preset, s: &SweepSpec, dir: &Path, jobs: Option<usize>) -> SweepArgs {
    let mut set: Vec<String> = p.base.iter().map(|x| x.to_string()).collect();
    set.push(format!("nodes={}", s.nodes));
    set.extend(s.sets.iter().map(|x| x.to_string()));
    SweepArgs {
        config: None,
        set,
        kind: s.kind,
        loads: s.loads.to_string(),
        raw: false,
        realizations: s.realizations,
        seed0: 1,
        shard: None,
        out: dir.join(format!("{}.csv", s.name)),
        jobs,
        refine: s.refine,
        refine_with: Vec::new(),
        quiet: false,
    }
}

fn analyze_args(p: &Preset, inputs: Vec<PathBuf>, out: PathBuf, bootstrap: usize) -> AnalyzeArgs {
    AnalyzeArgs {
        input: inputs,
        out,
        window_above: p.window_above.into(),
        window_below: p.window_below.into(),
        bootstrap,
        bins_per_decade: 5,
        m_lo_nodes: 2.0,
        check: false,
        quiet: true,
    }
}

fn pm(e: &Estimate) -> String {
    if e.err.is_finite() {
        format!("{:.3} ± {:.3}", e.value, e.err)
    } else {
        format!("{:.3} (no error: too few realizations)", e.value)
    }
}

/// The paper's values (DESIGN.md section 3).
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
            ("m_max", crate::analysis::Side::Above) => "alpha",
            ("m_max", _) => "beta",
            ("mbar", crate::analysis::Side::Above) => "gamma_above",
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
            if let Some((j, _)) = crate::analysis::transition::largest_drop(c) {
                let _ = writeln!(
                    s,
                    "| pressure: transition (N = {}) | M_max/M_tot jumps from {:.3} to {:.3} between P0/P* = {} and {} | | abrupt at P_c (finite jump of M_max/M_tot) |",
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

#[allow(clippy::too_many_arguments)]
fn report(
    p: &Preset,
    out: &AnalysisOutput,
    refined: &[Vec<f64>],
    variants: &[(Variant, AnalysisOutput)],
    (wall_s, cpu_main, cpu_all): (f64, f64, f64),
    (runs, ran, skipped): (usize, usize, usize),
    jobs: usize,
    failed: &[String],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Reproduction of \"Fragmentation of shells\" (Wittel et al., PRL 93, 035504, 2004): preset `{}`\n", p.name);
    let _ = writeln!(
        s,
        "Generated by `shellfrag reproduce --preset {}`. {} runs ({} simulated by this invocation, {} already present from an earlier, interrupted or complete one and skipped); wall time of this invocation {:.0} s ({:.1} min) with {} parallel runs; CPU time of all runs {:.0} s ({:.1} min), {:.0} s of it in the main sweeps. Method: docs/analysis.md. Loads are in natural units: E0/E* (impact) and P0/P* (pressure), DESIGN.md section 2.\n",
        p.name,
        runs,
        ran,
        skipped,
        wall_s,
        wall_s / 60.0,
        jobs,
        cpu_all,
        cpu_all / 60.0,
        cpu_main
    );
    let _ = writeln!(s, "## Parameters\n");
    let _ = writeln!(s, "Every sweep starts from the default run configuration (README: Run configuration) with `{}`; realization r uses seed 1 + r (the same tessellations at every load).\n", p.base.join("`, `"));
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
            m.sets.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\nAnalysis: fit windows t = abs(x - x_c)/x_c in {} (above) and {} (below), {} bootstrap resamples over realizations, F(m) in 5 log bins per decade fitted from 2 mean node masses up to max(Mbar, 10 × that).\n",
        p.window_above, p.window_below, p.bootstrap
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
    let _ = writeln!(s, "## Qualitative checks\n");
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

pub fn main(args: ReproduceArgs) -> Result<(), CliError> {
    let p = preset(args.preset);
    let t0 = Instant::now();
    let sweeps = args.out.join("sweeps");
    std::fs::create_dir_all(&sweeps)
        .map_err(|e| CliError::failure(format!("{}: {e}", sweeps.display())))?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut inputs = Vec::new();
    let mut refined = Vec::new();
    let (mut ran, mut skipped) = (0usize, 0usize);
    for m in &p.main {
        eprintln!(
            "reproduce: sweep {} ({} + {} refined × {} realizations, N = {})",
            m.name, m.loads, m.refine, m.realizations, m.nodes
        );
        let a = sweep_args(&p, m, &sweeps, Some(jobs));
        let o = run_sweep(&a)?;
        (ran, skipped) = (ran + o.ran, skipped + o.skipped);
        inputs.push(a.out);
        refined.push(o.refined);
    }
    let mut variant_inputs = Vec::new();
    if !args.no_variants {
        for v in &p.variants {
            eprintln!("reproduce: sensitivity sweep {} ({})", v.spec.name, v.label);
            let a = sweep_args(&p, &v.spec, &sweeps, Some(jobs));
            let o = run_sweep(&a)?;
            (ran, skipped) = (ran + o.ran, skipped + o.skipped);
            variant_inputs.push((v.clone(), a.out));
        }
    }
    // CPU seconds recorded in the rows (what the runs cost, whatever the machine's load).
    let cpu = |r: &[(Dataset, DatasetResult)]| -> f64 {
        r.iter()
            .flat_map(|(d, _)| d.runs.iter().map(|r| r.cpu_s))
            .filter(|x| x.is_finite())
            .sum()
    };
    let (out, results) = run_analysis(&analyze_args(&p, inputs, args.out.clone(), p.bootstrap))?;
    let cpu_main = cpu(&results);
    let mut cpu_all = cpu_main;
    let mut variants = Vec::new();
    for (v, csv) in variant_inputs {
        let dir = args.out.join("variants").join(v.spec.name);
        let (o, vr) = run_analysis(&analyze_args(&p, vec![csv], dir, 50))?;
        cpu_all += cpu(&vr);
        variants.push((v, o));
    }
    let runs: usize = results
        .iter()
        .map(|(d, _)| d.runs.len() + d.diverged)
        .sum::<usize>()
        + variants.iter().map(|(_, o)| o.n_runs).sum::<usize>();
    let failed: Vec<String> = out
        .datasets
        .iter()
        .flat_map(|d| {
            d.checks
                .iter()
                .filter(|c| !c.passed)
                .map(move |c| format!("{} (N = {})", c.name, d.n_nodes))
        })
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    let text = report(
        &p,
        &out,
        &refined,
        &variants,
        (wall, cpu_main, cpu_all),
        (runs, ran, skipped),
        jobs,
        &failed,
    );
    let rp = args.out.join("report.md");
    write_atomic(&rp, text.as_bytes())
        .map_err(|e| CliError::failure(format!("{}: {e}", rp.display())))?;
    eprint!("{}", summary_text(&out));
    eprintln!("reproduce: wrote {} in {:.0} s", rp.display(), wall);
    if !failed.is_empty() && !args.no_check {
        return Err(CliError::failure(format!(
            "qualitative checks failed: {}",
            failed.join("; ")
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse() {
        for name in [PresetName::Quick, PresetName::Paper] {
            let p = preset(name);
            for s in p.main.iter().chain(p.variants.iter().map(|v| &v.spec)) {
                let a = sweep_args(&p, s, Path::new("/tmp"), Some(1));
                crate::cmd_sweep::parse_loads(&a.loads).unwrap();
                let base = crate::cmd_sweep::base_value(None, &a.set).unwrap();
                crate::cmd_sweep::run_config(&base, s.kind, false, 1.0, 1).unwrap();
            }
        }
    }
}
