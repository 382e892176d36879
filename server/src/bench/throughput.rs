//! `bench throughput`: bond-updates per second of the time step, intact and fragmenting.

use super::args::BenchArgs;
use super::report::Report;
use super::setup::{impact_run, pool};
use crate::error::CliError;
use sim_core::config::{Loading, RunConfig};
use sim_core::fragments::{fragment_stats, label_fragments_into};
use sim_core::Simulation;
use std::time::Instant;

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

/// `bench throughput`: every scene at every N and thread count, best of `repeat`.
pub fn throughput(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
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
