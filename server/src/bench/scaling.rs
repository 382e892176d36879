//! `bench mesh` and `bench scaling`: mesh generation, and a whole run against N.

use super::args::BenchArgs;
use super::report::Report;
use super::setup::{impact_run, pool};
use crate::error::CliError;
use shellfrag_study::stats::fit_line;
use sim_core::config::RunConfig;
use sim_core::geometry::Mesh;
use sim_core::Simulation;
use std::time::Instant;

/// `bench mesh`: mesh generation on one thread, both placements.
pub fn mesh(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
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
pub fn scaling(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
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
