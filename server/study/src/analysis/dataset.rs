//! The runs of one kind and size as a table of loads x realizations, their averages against
//! the load and the fragment mass distribution F(m), each under bootstrap weights.

use crate::analysis::options::Options;
use crate::stats::mean_err;
use crate::sweep_file::SweepRun;
use serde::Serialize;
use std::collections::BTreeMap;

/// Runs of one kind and size arranged as loads x seeds.
pub struct Dataset {
    pub kind: String,
    pub n_nodes: usize,
    pub loads: Vec<f64>,
    pub seeds: Vec<u64>,
    /// cell[load][seed] = index into runs.
    pub cell: Vec<Vec<Option<usize>>>,
    pub runs: Vec<SweepRun>,
    pub diverged: usize,
    /// Log bin edges of F(m) (masses over M_tot).
    pub edges: Vec<f64>,
    /// Per run: bin counts of all fragments but the largest.
    pub counts: Vec<Vec<u64>>,
}

impl Dataset {
    /// M_max/M_tot of every run as `[load][seed]` (None: no run there).
    pub fn m_max_table(&self) -> Vec<Vec<Option<f64>>> {
        self.cell
            .iter()
            .map(|row| row.iter().map(|i| i.map(|i| self.runs[i].m_max)).collect())
            .collect()
    }
}

/// Groups runs by (kind, N); diverged runs are left out (and counted).
pub fn datasets(runs: &[SweepRun], opts: &Options) -> Vec<Dataset> {
    let mut groups: BTreeMap<(String, usize), Vec<SweepRun>> = BTreeMap::new();
    for run in runs {
        groups
            .entry((run.kind.clone(), run.n_nodes))
            .or_default()
            .push(run.clone());
    }
    groups
        .into_iter()
        .map(|((kind, n_nodes), all)| dataset(kind, n_nodes, all, opts))
        .collect()
}

/// The dataset of the runs `all` of one kind and size.
fn dataset(kind: String, n_nodes: usize, all: Vec<SweepRun>, opts: &Options) -> Dataset {
    let diverged = all.iter().filter(|r| r.stop_reason == "diverged").count();
    let runs: Vec<SweepRun> = all
        .into_iter()
        .filter(|r| r.stop_reason != "diverged" && r.m_max.is_finite())
        .collect();
    let mut loads: Vec<f64> = runs.iter().map(|r| r.load).collect();
    loads.sort_by(|a, b| a.total_cmp(b));
    loads.dedup();
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    let mut cell = vec![vec![None; seeds.len()]; loads.len()];
    for (run_index, run) in runs.iter().enumerate() {
        let load_index = loads.iter().position(|&l| l == run.load).expect("load");
        let seed_index = seeds.binary_search(&run.seed).expect("seed");
        cell[load_index][seed_index] = Some(run_index);
    }
    // Bins from below the smallest node mass to M_tot.
    let smallest_mass = runs
        .iter()
        .flat_map(|r| r.masses.iter().copied())
        .filter(|m| *m > 0.0)
        .fold(1.0f64, f64::min)
        .min(0.1 / n_nodes.max(1) as f64);
    let lowest_decade = smallest_mass.log10().floor();
    let per_decade = opts.bins_per_decade as f64;
    let n_bins = (-lowest_decade * per_decade).round().max(1.0) as usize;
    let edges: Vec<f64> = (0..=n_bins)
        .map(|k| 10f64.powf(lowest_decade + k as f64 / per_decade))
        .collect();
    let counts = runs
        .iter()
        .map(|run| {
            let mut count = vec![0u64; n_bins];
            for &m in run.masses.iter().skip(1) {
                if m <= 0.0 {
                    continue;
                }
                let bin = ((m.log10() - lowest_decade) * per_decade).floor();
                let bin = (bin.max(0.0) as usize).min(n_bins - 1);
                count[bin] += 1;
            }
            count
        })
        .collect();
    Dataset {
        kind,
        n_nodes,
        loads,
        seeds,
        cell,
        runs,
        diverged,
        edges,
        counts,
    }
}

/// How F(m) is normalised: per realization (the mean number of fragments per unit mass in one
/// run) or per fragment (a probability density: the histogram over the number of fragments).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Normalisation {
    PerRealization,
    PerFragment,
}

/// Weighted fragment counts per bin at one load (the largest fragment of each run left out).
pub struct Histogram {
    /// Counts weighted by the runs' multiplicities.
    pub counts: Vec<f64>,
    /// Counts of the distinct runs.
    pub raw: Vec<u64>,
    /// Sum of the runs' multiplicities.
    pub realizations: f64,
}

impl Histogram {
    /// What F is divided by (besides the bin width) under `norm`.
    pub fn exposure(&self, norm: Normalisation) -> f64 {
        match norm {
            Normalisation::PerRealization => self.realizations,
            Normalisation::PerFragment => self.counts.iter().sum(),
        }
    }
}

/// Averages against the load: (mean, standard error) per load.
#[derive(Clone, Debug, Serialize)]
pub struct Curves {
    pub loads: Vec<f64>,
    pub realizations: Vec<f64>,
    pub m_max: Vec<(f64, f64)>,
    pub mbar: Vec<(f64, f64)>,
    pub n_fragments: Vec<(f64, f64)>,
}

impl Dataset {
    /// CPU seconds recorded in its rows (what the runs cost, whatever the machine's load);
    /// summed from 0.0, because an empty f64 sum is -0.0.
    pub fn cpu_s(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| r.cpu_s)
            .filter(|c| c.is_finite())
            .fold(0.0, |a, c| a + c)
    }

    /// Means over realizations with multiplicities `weights` (one per seed).
    pub fn curves(&self, weights: &[f64]) -> Curves {
        let mut curves = Curves {
            loads: self.loads.clone(),
            realizations: Vec::new(),
            m_max: Vec::new(),
            mbar: Vec::new(),
            n_fragments: Vec::new(),
        };
        for row in &self.cell {
            let weighted: Vec<(&SweepRun, f64)> = row
                .iter()
                .zip(weights)
                .filter_map(|(i, &weight)| i.map(|i| (&self.runs[i], weight)))
                .filter(|(_, weight)| *weight > 0.0)
                .collect();
            curves.realizations.push(weighted.iter().map(|s| s.1).sum());
            let mean_of = |value: &dyn Fn(&SweepRun) -> f64| {
                let values: Vec<(f64, f64)> = weighted
                    .iter()
                    .map(|(run, weight)| (value(run), *weight))
                    .collect();
                mean_err(&values)
            };
            curves.m_max.push(mean_of(&|r| r.m_max));
            curves.mbar.push(mean_of(&|r| r.mbar));
            curves.n_fragments.push(mean_of(&|r| r.n_fragments));
        }
        curves
    }

    /// The histogram of all fragments but each run's largest at load index `load_index`,
    /// each run counted with its multiplicity in `weights` (one per seed).
    pub fn histogram(&self, load_index: usize, weights: &[f64]) -> Histogram {
        let n_bins = self.edges.len() - 1;
        let mut h = Histogram {
            counts: vec![0.0; n_bins],
            raw: vec![0; n_bins],
            realizations: 0.0,
        };
        for (seed_index, run) in self.cell[load_index].iter().enumerate() {
            let (Some(run), weight) = (run, weights[seed_index]) else {
                continue;
            };
            if weight <= 0.0 {
                continue;
            }
            h.realizations += weight;
            for bin in 0..n_bins {
                h.counts[bin] += weight * self.counts[*run][bin] as f64;
                h.raw[bin] += self.counts[*run][bin];
            }
        }
        h
    }

    /// F(m) at load index `load_index` per realization (density per unit mass over M_tot):
    /// (bin centre, F, raw count) per bin.
    pub fn mass_density(&self, load_index: usize, weights: &[f64]) -> Vec<(f64, f64, u64)> {
        self.mass_density_as(load_index, weights, Normalisation::PerRealization)
    }

    /// F(m) under normalisation `norm`: (bin centre, F, raw count) per bin.
    pub fn mass_density_as(
        &self,
        load_index: usize,
        weights: &[f64],
        norm: Normalisation,
    ) -> Vec<(f64, f64, u64)> {
        let h = self.histogram(load_index, weights);
        let exposure = h.exposure(norm);
        (0..h.counts.len())
            .map(|bin| {
                let width = self.edges[bin + 1] - self.edges[bin];
                let centre = (self.edges[bin] * self.edges[bin + 1]).sqrt();
                let density = if exposure > 0.0 {
                    h.counts[bin] / (width * exposure)
                } else {
                    0.0
                };
                (centre, density, h.raw[bin])
            })
            .collect()
    }

    pub fn has_masses(&self) -> bool {
        self.runs.iter().any(|r| !r.masses.is_empty())
    }
}
