//! `shellfrag bench`: throughput of the time step and of mesh generation.
//!
//! Bond-updates per second = (intact bonds, summed over the steps) / wall time of the whole
//! steps, breaking and labelling included. Figures are printed as a markdown table and written
//! as CSV; on a shared machine compare ratios measured in one run, not absolute numbers.

use crate::analysis::stats::{fit_line, mean_err};
use crate::analysis::svg::{render, Panel, Series, Style};
use crate::output::write_atomic;
use crate::CliError;
use sim_core::config::{Integrator, Loading, RunConfig};
use sim_core::fragments::{fragment_stats, label_fragments_into};
use sim_core::geometry::Mesh;
use sim_core::observables::oscillation_period;
use sim_core::{Frame, FrameNeed, RunSummary, Simulation, Sink, Skips};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `shellfrag bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum, default_value_t = BenchWhat::Throughput)]
    pub what: BenchWhat,
    /// Node counts (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec![100_000usize])]
    pub nodes: Vec<usize>,
    /// Thread counts to compare (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
    pub threads: Vec<usize>,
    /// Time steps per measurement.
    #[arg(long, default_value_t = 400)]
    pub steps: usize,
    /// Repetitions; the best is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Write the table as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write WHAT.md, WHAT.csv (and WHAT.svg where there is a figure) into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum BenchWhat {
    /// Bond-updates per second of the time step, intact and fragmenting, impact and pressure.
    Throughput,
    /// Wall time of mesh generation (placement, Hilbert sort, triangulation, Voronoi), 1 thread.
    Mesh,
    /// Wall time of a whole run (impact at E0/E* = 1.2 over a fixed 5 R/c) against N, with the
    /// fitted exponent of wall ~ N^x (steps grow like sqrt N, work per step like N: expect 1.5).
    Scaling,
    /// What each skipped piece of work is worth: wall time of a run with the skip against the
    /// same run without it (broken bonds out of the force loop, labelling only after breaks,
    /// no frames without a listener, only the fields asked for, early stops).
    Skips,
    /// Cost of one live-stream frame at a fragmenting state: the simulation thread's copy of
    /// the positions, each wire encoding of positions and fragment ids, a whole frame message.
    Frames,
    /// Run time against error for the integrator (velocity Verlet, Gear) and the time step
    /// (dt_fraction 0.05 .. 0.4): breathing period against 2 pi R sqrt(rho/2E), energy error
    /// of smooth motion and of fragmenting runs, M_max/M_tot and the fragment count over seeds
    /// (mean, 95 % interval) against Gear at the smallest dt; with a figure (--out).
    Accuracy,
}

/// The scenes measured by `bench throughput`.
fn scenes(nodes: usize) -> Vec<(&'static str, RunConfig)> {
    let base = RunConfig {
        nodes,
        ..RunConfig::default()
    };
    vec![
        ("impact, intact", impact_run(nodes, 0.1)),
        ("impact, fragmenting", impact_run(nodes, 1.0)),
        (
            "pressure, intact",
            RunConfig {
                loading: Loading::pressure(0.1),
                ..base.clone()
            },
        ),
        (
            "pressure + damping, fragmenting",
            RunConfig {
                loading: Loading::pressure(0.6),
                damping: 0.1,
                ..base
            },
        ),
    ]
}

/// Wall time of one fragment labelling (union-find over the intact bonds and the statistics)
/// of the simulation's current state, best of 3.
fn labelling_time(sim: &Simulation) -> f64 {
    let mesh = sim.mesh();
    let (mut labels, mut scratch) = (Vec::new(), Vec::new());
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        label_fragments_into(&mut labels, mesh.n_nodes(), &mesh.bonds, sim.intact());
        std::hint::black_box(fragment_stats(&labels, &sim.model.mass, &mut scratch));
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best
}

/// Steps `steps` times after skipping to the interesting part; returns bond-updates per second
/// and the time of one fragment labelling at the state reached.
fn measure(cfg: &RunConfig, steps: usize, threads: usize) -> Result<(f64, f64), CliError> {
    pool(threads)?.install(|| {
        let mut sim = Simulation::new(cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
        // Fragmenting scenes: start measuring when bonds begin to break.
        let fragmenting = cfg.impact_velocity() > 0.5 * cfg.natural_units().v_star
            || cfg.pressure() > 0.3 * cfg.natural_units().p_star;
        if fragmenting {
            let mut guard = 0;
            while sim.broken_log().is_empty() && guard < 200_000 {
                sim.advance(false);
                guard += 1;
            }
        }
        let t0 = Instant::now();
        let mut bond_steps = 0u64;
        for _ in 0..steps {
            bond_steps += sim.intact_bonds() as u64;
            sim.advance(false);
        }
        let rate = bond_steps as f64 / t0.elapsed().as_secs_f64();
        Ok((rate, labelling_time(&sim)))
    })
}

pub fn main(a: BenchArgs) -> Result<(), CliError> {
    let mut out = Report::default();
    let mut svg = None;
    match a.what {
        BenchWhat::Throughput => throughput(&a, &mut out)?,
        BenchWhat::Mesh => mesh(&a, &mut out)?,
        BenchWhat::Scaling => scaling(&a, &mut out)?,
        BenchWhat::Accuracy => svg = Some(accuracy(&a, &mut out)?),
        BenchWhat::Skips => skips(&a, &mut out)?,
        BenchWhat::Frames => frames(&a, &mut out)?,
    }
    if let Some(p) = &a.csv {
        write_atomic(p, out.csv.as_bytes())
            .map_err(|e| CliError::failure(format!("--csv {}: {e}", p.display())))?;
    }
    if let Some(dir) = &a.out {
        let name = format!("{:?}", a.what).to_lowercase();
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::failure(format!("--out {}: {e}", dir.display())))?;
        let mut files = vec![
            (format!("{name}.md"), out.md),
            (format!("{name}.csv"), out.csv),
        ];
        if let Some(svg) = svg {
            files.push((format!("{name}.svg"), svg));
        }
        for (f, text) in files {
            let p = dir.join(f);
            write_atomic(&p, text.as_bytes())
                .map_err(|e| CliError::failure(format!("--out {}: {e}", p.display())))?;
        }
    }
    Ok(())
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::failure(e.to_string()))
}

/// `bench throughput`: every scene at every N and thread count, best of `repeat`.
fn throughput(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    out.md(
        "| scene | nodes | threads | bond-updates/s | vs 1 thread | one fragment labelling, ms |",
    );
    out.md("|---|---|---|---|---|---|");
    out.csv("scene,nodes,threads,bond_updates_per_s,speedup,labelling_ms\n");
    for &n in &a.nodes {
        for (name, cfg) in scenes(n) {
            let mut one = None;
            for &t in &a.threads {
                let (mut best, mut label) = (0.0f64, f64::INFINITY);
                for _ in 0..a.repeat.max(1) {
                    let (rate, l) = measure(&cfg, a.steps, t)?;
                    best = best.max(rate);
                    label = label.min(l);
                }
                let base = *one.get_or_insert(best);
                let ms = 1e3 * label;
                out.md(&format!(
                    "| {name} | {n} | {t} | {best:.3e} | {:.2} | {ms:.2} |",
                    best / base
                ));
                out.csv(&format!(
                    "\"{name}\",{n},{t},{best:.6e},{:.4},{ms:.4}\n",
                    best / base
                ));
            }
        }
    }
    Ok(())
}

/// `bench mesh`: mesh generation on one thread, both placements.
fn mesh(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    out.md(&format!(
        "| nodes | placement | wall s (best of {}) |",
        a.repeat
    ));
    out.md("|---|---|---|");
    out.csv("nodes,placement,wall_s\n");
    let pool = pool(1)?;
    for &n in &a.nodes {
        for placement in [
            sim_core::Placement::PoissonDisk,
            sim_core::Placement::Uniform,
        ] {
            let mut best = f64::INFINITY;
            for r in 0..a.repeat.max(1) {
                let t0 = Instant::now();
                let mesh = pool
                    .install(|| Mesh::generate(n, 1.0, placement, 0.5, r as u64 + 1))
                    .map_err(|e| CliError::bad_input(e.to_string()))?;
                best = best.min(t0.elapsed().as_secs_f64());
                drop(mesh);
            }
            out.md(&format!("| {n} | {placement:?} | {best:.3} |"));
            out.csv(&format!("{n},{placement:?},{best:.4}\n"));
        }
    }
    Ok(())
}

/// `bench scaling`: a whole run against N, with the fitted exponent.
fn scaling(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    out.md("| nodes | threads | steps | wall s | wall / (N steps) ns |");
    out.md("|---|---|---|---|---|");
    out.csv("nodes,threads,steps,wall_s,ns_per_node_step\n");
    let mut fits = Vec::new();
    for &t in &a.threads {
        let pool = pool(t)?;
        let mut points = Vec::new();
        for &n in &a.nodes {
            let cfg = RunConfig {
                max_time: 5.0,
                quiet_time: 1e5,
                ..impact_run(n, 1.2)
            };
            let mut best = f64::INFINITY;
            let mut steps = 0;
            for _ in 0..a.repeat.max(1) {
                let mut sim =
                    Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
                let t0 = Instant::now();
                let s = pool.install(|| sim.run(&mut [], &Default::default()));
                best = best.min(t0.elapsed().as_secs_f64());
                steps = s.steps;
            }
            let per = best / (n as f64 * steps as f64) * 1e9;
            out.md(&format!("| {n} | {t} | {steps} | {best:.3} | {per:.2} |"));
            out.csv(&format!("{n},{t},{steps},{best:.4},{per:.3}\n"));
            points.push(((n as f64).ln(), best.ln()));
        }
        if let Some(line) = fit_line(&points) {
            fits.push(format!(
                "threads {t}: wall ~ N^{:.2} (least squares on log-log)",
                line.slope
            ));
        }
    }
    out.md("");
    for f in fits {
        out.md(&f);
    }
    Ok(())
}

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
fn accuracy(a: &BenchArgs, out: &mut Report) -> Result<String, CliError> {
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

/// A stand-in for a viewer: asks for a frame every `every` steps (with or without fragment ids)
/// while `listening`, and reads the positions of each frame it gets.
struct BenchSink {
    every: u64,
    ids: bool,
    listening: bool,
    checksum: f64,
}

impl Sink for BenchSink {
    fn need(&mut self, step: u64, _time: f64) -> FrameNeed {
        FrameNeed {
            frame: self.listening && step.is_multiple_of(self.every),
            fragment_ids: self.listening && self.ids && step.is_multiple_of(self.every),
        }
    }
    fn frame(&mut self, frame: &Frame) {
        self.checksum += frame.positions.iter().map(|p| p[0]).sum::<f64>();
        if let Some(ids) = frame.fragment_ids {
            self.checksum += ids[ids.len() / 2] as f64;
        }
    }
    fn finish(&mut self, _last: &Frame, _summary: &RunSummary) {}
}

/// A sink as (every, fragment ids, listening), see [`BenchSink`].
type SinkSpec = Option<(u64, bool, bool)>;
/// One side of a `bench skips` comparison.
type Variant = (Skips, SinkSpec);

/// Wall time and steps of a run of `cfg` with the given skips and (optional) sink.
fn timed_run(cfg: &RunConfig, skips: Skips, sink: SinkSpec) -> Result<(f64, u64), CliError> {
    let mut sim = Simulation::new(cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    sim.set_skips(skips);
    let mut bench_sink = sink.map(|(every, ids, listening)| BenchSink {
        every,
        ids,
        listening,
        checksum: 0.0,
    });
    let mut sinks: Vec<&mut dyn Sink> = Vec::new();
    if let Some(s) = bench_sink.as_mut() {
        sinks.push(s);
    }
    let t0 = Instant::now();
    let s = sim.run(&mut sinks, &Default::default());
    Ok((t0.elapsed().as_secs_f64(), s.steps))
}

/// `bench skips`: for each skip, the same run with it and without it.
fn skips(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    let n = a.nodes.first().copied().unwrap_or(20_000);
    let impact = |e: f64, max_time: f64| RunConfig {
        max_time,
        ..impact_run(n, e)
    };
    let on = Skips::default();
    // A viewer at 30 frames/s on a run of ~600 steps/s asks for every 20th step.
    let viewer = |ids| Some((20, ids, true));
    let cases: Vec<(&str, &str, RunConfig, Variant, Variant)> =
        vec![
        (
            "broken bonds leave the force loop (no bond work for ballistic nodes)",
            "impact 1.2 E*, 10 R/c",
            impact(1.2, 10.0),
            (on, None),
            (Skips { drop_broken_bonds: false, ..on }, None),
        ),
        (
            "fragments relabelled only after breaks",
            "impact 1.2 E*, 10 R/c, frames with fragment ids every 20 steps",
            impact(1.2, 10.0),
            (on, viewer(true)),
            (Skips { relabel_only_after_breaks: false, ..on }, viewer(true)),
        ),
        (
            "no frame work without a listening sink",
            "impact 1.2 E*, 10 R/c, a sink that does not listen / one that wants every 20th step",
            impact(1.2, 10.0),
            (on, Some((20, true, false))),
            (on, viewer(true)),
        ),
        (
            "a sink gets only the fields it asked for",
            "impact 1.2 E*, 10 R/c, frames every 20 steps without / with fragment ids",
            impact(1.2, 10.0),
            (on, viewer(false)),
            (on, viewer(true)),
        ),
        (
            "early stop: every bond broken",
            "impact 100 E*, up to 5 R/c",
            impact(100.0, 5.0),
            (on, None),
            (Skips { early_stop: false, ..on }, None),
        ),
        (
            "early stop: nothing broke for quiet_time (6 R/c)",
            "pressure 0.2 P* (no bond breaks), up to 40 R/c",
            RunConfig {
                loading: Loading::pressure(0.2),
                ..impact(0.0, 40.0)
            },
            (on, None),
            (Skips { early_stop: false, ..on }, None),
        ),
    ];
    out.md(&format!(
        "N = {n}, one thread, best of {} interleaved runs each.\n",
        a.repeat.max(1)
    ));
    out.md("| skip | scene | wall s with it (steps) | wall s without it (steps) | speed-up |");
    out.md("|---|---|---|---|---|");
    out.csv("skip,scene,wall_with_s,steps_with,wall_without_s,steps_without,speedup\n");
    for (name, scene, cfg, with, without) in cases {
        // Interleaved, best of each: the load of a shared machine hits both alike.
        let (mut w1, mut s1, mut w0, mut s0) = (f64::INFINITY, 0, f64::INFINITY, 0);
        let one = pool(1)?;
        for _ in 0..a.repeat.max(1) {
            let (w, s) = one.install(|| timed_run(&cfg, with.0, with.1))?;
            (w1, s1) = if w < w1 { (w, s) } else { (w1, s1) };
            let (w, s) = one.install(|| timed_run(&cfg, without.0, without.1))?;
            (w0, s0) = if w < w0 { (w, s) } else { (w0, s0) };
        }
        out.md(&format!(
            "| {name} | {scene} | {w1:.2} ({s1}) | {w0:.2} ({s0}) | {:.2}x |",
            w0 / w1
        ));
        out.csv(&format!(
            "\"{name}\",\"{scene}\",{w1:.4},{s1},{w0:.4},{s0},{:.4}\n",
            w0 / w1
        ));
    }
    Ok(())
}

/// Impact at E0/E* = `energy_ratio` on `nodes` nodes, the defaults otherwise.
fn impact_run(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        loading: Loading::impact(energy_ratio),
        ..RunConfig::default()
    }
}

/// Best time of `f` over `repeat` rounds of `inner` calls, per call.
fn time_per_call(repeat: usize, inner: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t0.elapsed().as_secs_f64() / inner as f64);
    }
    best
}

/// `bench frames`: what one frame of the live stream costs, while the shell breaks up (impact
/// E0/E* = 1.0, once a tenth of the bonds has broken; ids and q16 changes against 20 steps
/// before, residuals against 20 and 40), on one thread.
fn frames(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    use crate::serve::positions::Positions;
    use crate::serve::protocol::{encode_frame, FrameData, IdsSection, PositionLayout};
    use crate::serve::snapshot::Ids;
    out.md("| nodes | fragments | part | ms per frame | bytes | MB/s |");
    out.md("|---|---|---|---|---|---|");
    out.csv("nodes,fragments,part,ms_per_frame,bytes\n");
    let pool = pool(1)?;
    for &n in &a.nodes {
        let cfg = impact_run(n, 1.0);
        pool.install(|| -> Result<(), CliError> {
            let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
            let tenth = sim.mesh().bonds.len() / 10;
            let t_max = cfg.max_time * cfg.natural_units().transit_time;
            while sim.broken_log().len() < tenth && sim.time() < t_max {
                sim.advance(false);
            }
            let x_before2 = sim.positions().to_vec();
            for _ in 0..20 {
                sim.advance(false);
            }
            let before = sim.fragment_ids().to_vec();
            let x_before = sim.positions().to_vec();
            for _ in 0..20 {
                sim.advance(false);
            }
            let ids = sim.fragment_ids().to_vec();
            let n_fragments = sim.fragments().len();
            let x = sim.positions().to_vec();
            let scalars = sim.last_scalars();
            let mut pos = Positions::default();
            let t_fill = time_per_call(a.repeat, 20, || pos.fill(&x, &[], None));
            // Each encoding runs once per snapshot (shared by the clients): fill + encode,
            // less the fill.
            // Fill with the sections `wanted` (against `before`) and take `layout`'s, less the
            // fill itself.
            // The buffer is reused, as the live sink reuses its buffers.
            let encode = |wanted: PositionLayout, before: Option<&Positions>, layout| {
                let mut bytes = 0;
                let mut p = Positions::default();
                let t = time_per_call(a.repeat, 20, || {
                    p.fill(&x, &[wanted], before);
                    bytes = p.section(layout).len();
                });
                ((t - t_fill).max(0.0), bytes)
            };
            let (t_f32, f32_bytes) = encode(PositionLayout::F32, None, PositionLayout::F32);
            let (t_q16, q16_bytes) = encode(PositionLayout::Q16, None, PositionLayout::Q16);
            // q16 changes against the frame 20 steps before, and residuals against it and the
            // one 20 steps before that (what the page gets once in step).
            let changes = PositionLayout::Q16Changes;
            let mut base2 = Positions::default();
            base2.fill(&x_before2, &[changes], None);
            let mut base = Positions::default();
            base.fill(&x_before, &[changes], Some(&base2));
            let (t_changes, changes_bytes) = encode(changes, Some(&base), changes);
            let (t_residuals, residual_bytes) =
                encode(changes, Some(&base), PositionLayout::Q16Residuals);
            let prev = Ids::next(None, &before).expect("first ids");
            let mut full = None;
            let t_full = time_per_call(a.repeat, 20, || {
                full = Ids::next(Some((&prev, &before)), &ids);
            });
            let full = full.unwrap_or_else(|| Ids::next(None, &ids).expect("ids"));
            let broken: Vec<u32> = sim
                .broken_log()
                .iter()
                .rev()
                .take(500)
                .map(|b| b.bond)
                .collect();
            let frame = |layout: PositionLayout, ids: IdsSection| {
                let data = FrameData {
                    step: sim.step_index(),
                    time: sim.time(),
                    scalars: &scalars,
                    n_nodes: n as u32,
                    positions: pos.section(layout),
                    layout,
                };
                encode_frame(&data, &broken, ids, false, false)
            };
            let mut sizes = (0, 0);
            let t_frame_f32 = time_per_call(a.repeat, 20, || {
                sizes.0 = frame(PositionLayout::F32, IdsSection::Full(&full.full)).len();
            });
            let t_frame_q16 = time_per_call(a.repeat, 20, || {
                sizes.1 = frame(PositionLayout::Q16, full.changes_or_full()).len();
            });
            let rows: [(&str, f64, usize); 8] = [
                (
                    "copy of the positions to f32 (simulation thread)",
                    t_fill,
                    12 * n,
                ),
                ("positions section, f32", t_f32, f32_bytes),
                ("positions section, q16", t_q16, q16_bytes),
                (
                    "positions section, q16 changes against 20 steps before (codes, changes, residuals; the changes built on first use)",
                    t_changes,
                    changes_bytes,
                ),
                (
                    "positions section, q16 residuals against 20 and 40 steps before (codes, changes, residuals: the page's frames)",
                    t_residuals,
                    residual_bytes,
                ),
                (
                    "fragment ids: full and delta sections",
                    t_full,
                    full.full.len() + full.delta.as_ref().map_or(0, |d| d.len()),
                ),
                ("frame message, f32 + full ids", t_frame_f32, sizes.0),
                (
                    "frame message, q16 + delta ids, full where smaller",
                    t_frame_q16,
                    sizes.1,
                ),
            ];
            for (part, t, bytes) in rows {
                let ms = 1e3 * t;
                out.md(&format!(
                    "| {n} | {n_fragments} | {part} | {ms:.3} | {bytes} | {:.0} |",
                    bytes as f64 / t / 1e6
                ));
                out.csv(&format!("{n},{n_fragments},\"{part}\",{ms:.5},{bytes}\n"));
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// The tables of a bench: printed as markdown as they are measured (a closed pipe is not an
/// error), and kept as markdown and CSV for `--out` and `--csv`.
#[derive(Default)]
struct Report {
    md: String,
    csv: String,
}

impl Report {
    fn md(&mut self, line: &str) {
        let _ = writeln!(std::io::stdout(), "{line}");
        self.md.push_str(line);
        self.md.push('\n');
    }
    fn csv(&mut self, text: &str) {
        self.csv.push_str(text);
    }
}
