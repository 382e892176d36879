//! A run's fragments as they were at earlier times, rebuilt from its log of broken bonds: a
//! fragment at time t is a piece connected by the bonds still intact at t. One run per seed
//! then shows what the stop time does to F(m) and tau (the `tau_over_time` example), instead
//! of one run per stop time.

use crate::sweep_file::{CrackColumns, SweepRun};
use sim_core::fragments::{fragment_masses, fragment_stats, label_fragments};
use sim_core::{RunSummary, Simulation};

/// The fragments of a finished run at each time in `times` (R/c) as sweep rows of kind `kind`
/// whose load is the time. A time past the run's stop gets its final fragments (it stopped
/// relaxed, or at max_time). Masses are relative to the total, from the Voronoi cell areas
/// (the mass of a node of a uniform shell).
pub fn fragments_over_time(
    sim: &Simulation,
    summary: &RunSummary,
    kind: &str,
    seed: u64,
    times: &[f64],
) -> Vec<SweepRun> {
    let tc = summary.natural_units.transit_time;
    let mesh = sim.mesh();
    let total: f64 = mesh.cell_areas.iter().sum();
    let mass: Vec<f64> = mesh.cell_areas.iter().map(|a| a / total).collect();
    let log = sim.broken_log();
    let mut per_root = Vec::new();
    times
        .iter()
        .map(|&t| {
            let mut intact = vec![true; mesh.bonds.len()];
            for b in log.iter().filter(|b| b.time <= t * tc) {
                intact[b.bond as usize] = false;
            }
            let labels = label_fragments(mass.len(), &mesh.bonds, &intact);
            let stats = fragment_stats(&labels, &mass, &mut per_root);
            SweepRun {
                kind: kind.into(),
                load: t,
                seed,
                n_nodes: mass.len(),
                m_max: stats.m_max_over_m_tot,
                mbar: stats.mbar,
                n_fragments: stats.n_fragments as f64,
                stop_reason: "relaxed".into(),
                damping: f64::NAN,
                cpu_s: f64::NAN,
                cracks: CrackColumns::MISSING,
                masses: fragment_masses(&labels, &mass)
                    .into_iter()
                    .map(|(_, m)| m)
                    .collect(),
                line: String::new(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::{Loading, RunConfig};

    /// At time 0 the shell is whole; past the stop the rebuilt fragments are the run's own,
    /// mass by mass; in between the fragment count only grows.
    #[test]
    fn rebuilt_fragments_end_as_the_runs_own() {
        let cfg = RunConfig {
            nodes: 600,
            max_time: 6.0,
            loading: Loading::impact(2.0),
            ..RunConfig::default()
        };
        let mut sim = Simulation::new(&cfg).unwrap();
        let summary = sim.run(&mut [], &Default::default());
        let rows = fragments_over_time(&sim, &summary, "impact", 1, &[0.0, 1.0, 2.0, 100.0]);
        assert_eq!(rows[0].n_fragments, 1.0);
        assert_eq!(rows[0].m_max, 1.0);
        assert!(rows
            .windows(2)
            .all(|w| w[0].n_fragments <= w[1].n_fragments));
        let own = sim.fragments();
        let total: f64 = own.iter().map(|f| f.1).sum();
        let last = &rows[3];
        assert!(own.len() > 20, "{} fragments", own.len());
        assert_eq!(last.masses.len(), own.len());
        for (a, b) in last.masses.iter().zip(&own) {
            assert!(
                (a - b.1 / total).abs() < 1e-12,
                "{a} against {}",
                b.1 / total
            );
        }
        assert_eq!(last.n_fragments, summary.n_fragments as f64);
    }
}
