//! `shellfrag bench`: throughput of the time step and of mesh generation.
//!
//! Bond-updates per second = (intact bonds, summed over the steps) / wall time of the whole
//! steps, breaking and labelling included. Figures are printed as a markdown table and written
//! as CSV; on a shared machine compare ratios measured in one run, not absolute numbers.

use crate::analysis::stats::{fit_line, mean_err};
use crate::output::write_atomic;
use crate::CliError;
use sim_core::config::{Loading, RunConfig};
use sim_core::geometry::Mesh;
use sim_core::observables::oscillation_period;
use sim_core::Simulation;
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
    /// Run time against error for the time step: breathing period against 2 pi R sqrt(rho/2E),
    /// energy residual, and M_max/M_tot and fragment count over seeds (mean, 95 % interval)
    /// against the smallest dt, for dt_fraction 0.05 .. 0.4.
    Accuracy,
}

/// The scenes measured by `bench throughput`.
fn scenes(nodes: usize) -> Vec<(&'static str, RunConfig)> {
    let base = RunConfig {
        nodes,
        ..RunConfig::default()
    };
    let impact = |e: f64| Loading::Impact {
        velocity: None,
        energy_ratio: Some(e),
    };
    let pressure = |p: f64| Loading::Pressure {
        pressure: None,
        pressure_ratio: Some(p),
        pressure_split: Default::default(),
        vent: false,
    };
    vec![
        (
            "impact, intact",
            RunConfig {
                loading: impact(0.1),
                ..base.clone()
            },
        ),
        (
            "impact, fragmenting",
            RunConfig {
                loading: impact(1.0),
                ..base.clone()
            },
        ),
        (
            "pressure, intact",
            RunConfig {
                loading: pressure(0.1),
                ..base.clone()
            },
        ),
        (
            "pressure + damping, fragmenting",
            RunConfig {
                loading: pressure(0.6),
                damping: 0.1,
                ..base
            },
        ),
    ]
}

/// Steps `steps` times after skipping to the interesting part; returns bond-updates per second.
fn measure(cfg: &RunConfig, steps: usize, threads: usize) -> Result<f64, CliError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::failure(e.to_string()))?;
    pool.install(|| {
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
        Ok(bond_steps as f64 / t0.elapsed().as_secs_f64())
    })
}

pub fn main(a: BenchArgs) -> Result<(), CliError> {
    let mut csv = String::new();
    match a.what {
        BenchWhat::Throughput => {
            println!("| scene | nodes | threads | bond-updates/s | vs 1 thread |");
            println!("|---|---|---|---|---|");
            csv.push_str("scene,nodes,threads,bond_updates_per_s,speedup\n");
            for &n in &a.nodes {
                for (name, cfg) in scenes(n) {
                    let mut one = None;
                    for &t in &a.threads {
                        let mut best = 0.0f64;
                        for _ in 0..a.repeat.max(1) {
                            best = best.max(measure(&cfg, a.steps, t)?);
                        }
                        let base = *one.get_or_insert(best);
                        println!("| {name} | {n} | {t} | {best:.3e} | {:.2} |", best / base);
                        csv.push_str(&format!("{name},{n},{t},{best:.6e},{:.4}\n", best / base));
                    }
                }
            }
        }
        BenchWhat::Scaling | BenchWhat::Accuracy => {}
        BenchWhat::Mesh => {
            println!("| nodes | placement | wall s (best of {}) |", a.repeat);
            println!("|---|---|---|");
            csv.push_str("nodes,placement,wall_s\n");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .map_err(|e| CliError::failure(e.to_string()))?;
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
                    println!("| {n} | {placement:?} | {best:.3} |");
                    csv.push_str(&format!("{n},{placement:?},{best:.4}\n"));
                }
            }
        }
    }
    if a.what == BenchWhat::Scaling {
        println!("| nodes | threads | steps | wall s | wall / (N steps) ns |");
        println!("|---|---|---|---|---|");
        csv.push_str("nodes,threads,steps,wall_s,ns_per_node_step\n");
        for &t in &a.threads {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| CliError::failure(e.to_string()))?;
            let mut points = Vec::new();
            for &n in &a.nodes {
                let cfg = RunConfig {
                    nodes: n,
                    loading: Loading::Impact {
                        velocity: None,
                        energy_ratio: Some(1.2),
                    },
                    max_time: 5.0,
                    quiet_time: 1e5,
                    ..RunConfig::default()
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
                println!("| {n} | {t} | {steps} | {best:.3} | {per:.2} |");
                csv.push_str(&format!("{n},{t},{steps},{best:.4},{per:.3}\n"));
                points.push(((n as f64).ln(), best.ln()));
            }
            if let Some(line) = fit_line(&points) {
                println!(
                    "threads {t}: wall ~ N^{:.2} (least squares on log-log)",
                    line.slope
                );
            }
        }
    }
    if a.what == BenchWhat::Accuracy {
        accuracy(&a, &mut csv)?;
    }
    if let Some(p) = &a.csv {
        write_atomic(p, csv.as_bytes())
            .map_err(|e| CliError::failure(format!("--csv {}: {e}", p.display())))?;
    }
    Ok(())
}

/// Mean and half-width of the 95 % interval (1.96 standard errors) of `x`.
fn mean_ci(x: &[f64]) -> (f64, f64) {
    let weighted: Vec<(f64, f64)> = x.iter().map(|&v| (v, 1.0)).collect();
    let (m, se) = mean_err(&weighted);
    (m, 1.96 * se)
}

/// `bench accuracy`: one table row per dt_fraction.
fn accuracy(a: &BenchArgs, csv: &mut String) -> Result<(), CliError> {
    let n = a.nodes.first().copied().unwrap_or(5000);
    let seeds = a.repeat.max(2) as u64;
    println!("| dt_fraction | breathing period error | max residual / imparted | M_max/M_tot (95 %) | fragments (95 %) | wall s per run |");
    println!("|---|---|---|---|---|---|");
    csv.push_str("dt_fraction,period_error,residual,m_max_mean,m_max_ci,fragments_mean,fragments_ci,wall_s\n");
    for dtf in [0.05, 0.1, 0.2, 0.3, 0.4] {
        // Breathing period: tiny impact, no breaking, zero crossings of r - R.
        let cfg = RunConfig {
            nodes: n,
            dt_fraction: dtf,
            max_time: 20.0,
            quiet_time: 1e5,
            sample_interval: Some(0.01),
            loading: Loading::Impact {
                velocity: None,
                energy_ratio: Some(1e-6),
            },
            ..RunConfig::default()
        };
        let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
        sim.run(&mut [], &Default::default());
        let samples: Vec<(f64, f64)> = sim
            .series()
            .iter()
            .map(|r| (r.t, r.mean_radius - cfg.radius))
            .collect();
        let theory = cfg.natural_units().breathing_period;
        let period = oscillation_period(&samples).map_or(f64::NAN, |(p, _)| p);
        // Fragmentation statistics over seeds.
        let (mut m_max, mut frags, mut resid, mut wall) = (Vec::new(), Vec::new(), 0.0f64, 0.0);
        for seed in 1..=seeds {
            let c = RunConfig {
                nodes: n,
                seed,
                dt_fraction: dtf,
                max_time: 20.0,
                loading: Loading::Impact {
                    velocity: None,
                    energy_ratio: Some(1.0),
                },
                ..RunConfig::default()
            };
            let t0 = Instant::now();
            let s = Simulation::new(&c)
                .map_err(|e| CliError::bad_input(e.to_string()))?
                .run(&mut [], &Default::default());
            wall += t0.elapsed().as_secs_f64();
            m_max.push(s.m_max_over_m_tot);
            frags.push(s.n_fragments as f64);
            resid = resid.max(s.energy.relative_residual);
        }
        let (mm, mc) = mean_ci(&m_max);
        let (fm, fc) = mean_ci(&frags);
        let perr = (period - theory) / theory;
        let w = wall / seeds as f64;
        println!("| {dtf} | {perr:+.2e} | {resid:.2e} | {mm:.4} +- {mc:.4} | {fm:.0} +- {fc:.0} | {w:.2} |");
        csv.push_str(&format!(
            "{dtf},{perr:.4e},{resid:.4e},{mm:.6},{mc:.6},{fm:.2},{fc:.2},{w:.4}\n"
        ));
    }
    Ok(())
}
