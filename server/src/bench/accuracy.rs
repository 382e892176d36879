//! `bench accuracy`: run time against error for the integrator and the time step.

use super::args::BenchArgs;
use super::report::Report;
use crate::error::CliError;
use shellfrag_study::stats::mean_err;
use shellfrag_study::svg::{render, Panel, Series, Style};
use sim_core::config::{Integrator, Loading, RunConfig};
use sim_core::observables::oscillation_period;
use sim_core::Simulation;
use std::time::Instant;

/// Mean and half-width of the 95 % interval (1.96 standard errors) of `x`.
fn mean_ci(x: &[f64]) -> (f64, f64) {
    let weighted: Vec<(f64, f64)> = x.iter().map(|&v| (v, 1.0)).collect();
    let (m, se) = mean_err(&weighted);
    (m, 1.96 * se)
}

/// One (integrator, dt) cell of `bench accuracy`.
struct AccuracyRow {
    integrator: Integrator,
    dt_fraction: f64,
    /// Breathing period against 2 pi R sqrt(rho / 2E), relative.
    period_error: f64,
    /// Largest |energy-ledger residual| / imparted energy of breathing at 0.05 E* over 5 R/c.
    smooth_residual: f64,
    /// The same for the fragmenting runs (largest over seeds).
    residual: f64,
    m_max: Vec<f64>,
    fragments: Vec<f64>,
    /// Mean wall time of one fragmenting run.
    wall: f64,
}

const DT_FRACTIONS: [f64; 5] = [0.05, 0.1, 0.2, 0.3, 0.4];

fn integrator_name(i: Integrator) -> &'static str {
    match i {
        Integrator::VelocityVerlet => "velocity_verlet",
        Integrator::Gear => "gear",
    }
}

/// The breathing run and the fragmenting runs over seeds of one cell.
fn accuracy_row(
    n: usize,
    seeds: u64,
    integrator: Integrator,
    dtf: f64,
) -> Result<AccuracyRow, CliError> {
    let base = RunConfig {
        nodes: n,
        dt_fraction: dtf,
        integrator,
        max_time: 20.0,
        ..RunConfig::default()
    };
    // Breathing period and the smooth-motion energy error: tiny impact, no breaking, zero
    // crossings of r - R.
    let cfg = RunConfig {
        quiet_time: 1e5,
        sample_interval: Some(0.01),
        loading: Loading::impact(1e-6),
        ..base.clone()
    };
    let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    sim.run(&mut [], &Default::default());
    let samples: Vec<(f64, f64)> = sim
        .series()
        .iter()
        .map(|r| (r.t, r.scalars.mean_radius - cfg.radius))
        .collect();
    let theory = cfg.natural_units().breathing_period;
    let period = oscillation_period(&samples).map_or(f64::NAN, |(p, _)| p);
    // The energy error of smooth motion, at an amplitude where round-off does not dominate
    // (a strain of 0.22 eps_c, far from breaking), over 5 R/c (later the compressed half of
    // the breathing buckles the membrane, which has no bending stiffness, and bonds break).
    let cfg = RunConfig {
        max_time: 5.0,
        loading: Loading::impact(0.05),
        ..cfg
    };
    let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    let s = sim.run(&mut [], &Default::default());
    let smooth_residual = sim
        .series()
        .iter()
        .map(|r| r.residual.abs())
        .fold(0.0, f64::max)
        / s.energy.imparted;
    let mut row = AccuracyRow {
        integrator,
        dt_fraction: dtf,
        period_error: (period - theory) / theory,
        smooth_residual,
        residual: 0.0,
        m_max: Vec::new(),
        fragments: Vec::new(),
        wall: 0.0,
    };
    for seed in 1..=seeds {
        let c = RunConfig {
            seed,
            loading: Loading::impact(1.0),
            ..base.clone()
        };
        let t0 = Instant::now();
        let s = Simulation::new(&c)
            .map_err(|e| CliError::bad_input(e.to_string()))?
            .run(&mut [], &Default::default());
        row.wall += t0.elapsed().as_secs_f64() / seeds as f64;
        row.m_max.push(s.m_max_over_m_tot);
        row.fragments.push(s.n_fragments as f64);
        row.residual = row.residual.max(s.energy.relative_residual);
    }
    Ok(row)
}

/// `bench accuracy`: one row per integrator and dt_fraction; the fragment count is compared
/// seed by seed with the reference (Gear at the smallest dt). Returns the SVG figure.
pub fn accuracy(a: &BenchArgs, out: &mut Report) -> Result<String, CliError> {
    let n = a.nodes.first().copied().unwrap_or(5000);
    let seeds = a.repeat.max(2) as u64;
    let mut rows = Vec::new();
    for integrator in [Integrator::VelocityVerlet, Integrator::Gear] {
        for dtf in DT_FRACTIONS {
            rows.push(accuracy_row(n, seeds, integrator, dtf)?);
        }
    }
    let reference = rows
        .iter()
        .find(|r| r.integrator == Integrator::Gear && r.dt_fraction == DT_FRACTIONS[0])
        .map(|r| r.fragments.clone())
        .unwrap_or_default();
    out.md(&format!("Impact at E0/E* = 1, N = {n}, {seeds} seeds, mean +- 95 % interval; fragments against Gear at dt_fraction {} seed by seed.\n", DT_FRACTIONS[0]));
    out.md("| integrator | dt_fraction | breathing period error | energy error, no breaking | ledger residual, fragmenting | M_max/M_tot | fragments | fragments - reference | wall s per run |");
    out.md("|---|---|---|---|---|---|---|---|---|");
    out.csv("integrator,dt_fraction,period_error,smooth_residual,residual,m_max_mean,m_max_ci,fragments_mean,fragments_ci,fragments_minus_reference,fragments_minus_reference_ci,wall_s\n");
    let mut deltas = Vec::new();
    for r in &rows {
        let (mm, mc) = mean_ci(&r.m_max);
        let (fm, fc) = mean_ci(&r.fragments);
        let diff: Vec<f64> = r
            .fragments
            .iter()
            .zip(&reference)
            .map(|(f, g)| f - g)
            .collect();
        let (dm, dc) = mean_ci(&diff);
        deltas.push((dm, dc));
        let name = integrator_name(r.integrator);
        out.md(&format!(
            "| {name} | {} | {:+.2e} | {:.2e} | {:.2e} | {mm:.4} +- {mc:.4} | {fm:.0} +- {fc:.0} | {dm:+.0} +- {dc:.0} | {:.2} |",
            r.dt_fraction, r.period_error, r.smooth_residual, r.residual, r.wall
        ));
        out.csv(&format!(
            "{name},{},{:.4e},{:.4e},{:.4e},{mm:.6},{mc:.6},{fm:.2},{fc:.2},{dm:.2},{dc:.2},{:.4}\n",
            r.dt_fraction, r.period_error, r.smooth_residual, r.residual, r.wall
        ));
    }
    Ok(accuracy_figure(&rows, &deltas))
}

/// Wall time against error, one line per integrator (points: dt_fraction 0.05 .. 0.4).
fn accuracy_figure(rows: &[AccuracyRow], deltas: &[(f64, f64)]) -> String {
    let mut smooth = Panel {
        title: "Energy error of smooth motion (breathing)".into(),
        xlabel: "wall s per fragmenting run".into(),
        ylabel: "max |ledger residual| / imparted".into(),
        logx: true,
        logy: true,
        series: Vec::new(),
    };
    let mut frag = Panel {
        title: "Fragment count against the reference".into(),
        xlabel: "wall s per fragmenting run".into(),
        ylabel: "|fragments - reference| (95 % bars)".into(),
        logx: true,
        logy: false,
        series: Vec::new(),
    };
    for (c, integrator) in [Integrator::VelocityVerlet, Integrator::Gear]
        .into_iter()
        .enumerate()
    {
        let pick: Vec<(&AccuracyRow, &(f64, f64))> = rows
            .iter()
            .zip(deltas)
            .filter(|(r, _)| r.integrator == integrator)
            .collect();
        let name = integrator_name(integrator);
        smooth.series.push(Series::new(
            name,
            pick.iter()
                .map(|(r, _)| (r.wall, r.smooth_residual.max(1e-300)))
                .collect(),
            Style::LineMarkers,
            c,
        ));
        frag.series.push(
            Series::new(
                name,
                pick.iter().map(|(r, d)| (r.wall, d.0.abs())).collect(),
                Style::LineMarkers,
                c,
            )
            .with_err(pick.iter().map(|(_, d)| d.1).collect()),
        );
    }
    render(&[smooth, frag], 2)
}
