//! `bench paper`: what a run of the crack-forming model costs, configs/paper-impact.json at
//! each N: CPU seconds, how much of the run comes after the break-up, and how many fragments
//! could sleep at its stop.

use super::args::BenchArgs;
use super::report::Report;
use super::setup::pool;
use crate::error::CliError;
use sim_core::{RunConfig, Simulation};
use std::time::Instant;

/// CPU time of this process (user + system) in seconds, from /proc/self/stat (in USER_HZ =
/// 100 ticks per second, as Linux reports it); NaN where it cannot be read.
fn process_cpu_s() -> f64 {
    let Ok(text) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which is in parentheses and may hold spaces): utime is
    // the 14th field of the line, stime the 15th.
    let Some(rest) = text.rfind(')').map(|i| &text[i + 1..]) else {
        return f64::NAN;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k).and_then(|f| f.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// The configuration of configs/paper-impact.json on `nodes` nodes.
fn paper_config(nodes: usize) -> Result<RunConfig, CliError> {
    let text = include_str!("../../../configs/paper-impact.json");
    let cfg = RunConfig::from_json(text).map_err(|e| CliError::failure(e.to_string()))?;
    Ok(RunConfig { nodes, ..cfg })
}

/// `bench paper`: one run per N and thread count (seed 1), to its stop.
pub fn paper(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    out.md("| nodes | threads | steps | stop (R/c) | 90 % of breaks by (R/c) | steps after it | wall s | CPU s | fragments | could sleep at the stop (fragments, bonds) |");
    out.md("|---|---|---|---|---|---|---|---|---|---|");
    out.csv("nodes,threads,steps,stop_r_over_c,t90_r_over_c,after_share,wall_s,cpu_s,fragments,qualifying_fragments,qualifying_bond_share\n");
    for &n in &a.nodes {
        for &t in &a.threads {
            let cfg = paper_config(n)?;
            let pool = pool(t)?;
            let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
            let (t0, c0) = (Instant::now(), process_cpu_s());
            let s = pool.install(|| sim.run(&mut [], &Default::default()));
            let (wall, cpu) = (t0.elapsed().as_secs_f64(), process_cpu_s() - c0);
            let tc = s.natural_units.transit_time;
            let log = sim.broken_log();
            let t90 = log.get(log.len() * 9 / 10).map_or(0.0, |b| b.time / tc);
            let after = ((s.sim_time_natural - t90) / s.sim_time_natural).max(0.0);
            let budgets = sim.fragment_budgets();
            let bonds: u64 = budgets.iter().map(|b| u64::from(b.bonds)).sum();
            let qualifying: Vec<_> = budgets
                .iter()
                .filter(|b| b.bonds > 0 && 2.0 * b.budget < b.breaking_energy)
                .collect();
            let q_bonds: u64 = qualifying.iter().map(|b| u64::from(b.bonds)).sum();
            let q_share = q_bonds as f64 / bonds.max(1) as f64;
            out.md(&format!(
                "| {n} | {t} | {} | {:.1} | {t90:.1} | {:.0} % | {wall:.1} | {cpu:.1} | {} | {}, {:.1} % |",
                s.steps,
                s.sim_time_natural,
                100.0 * after,
                s.n_fragments,
                qualifying.len(),
                100.0 * q_share
            ));
            out.csv(&format!(
                "{n},{t},{},{:.3},{t90:.3},{after:.4},{wall:.3},{cpu:.3},{},{},{q_share:.5}\n",
                s.steps,
                s.sim_time_natural,
                s.n_fragments,
                qualifying.len()
            ));
        }
    }
    Ok(())
}
