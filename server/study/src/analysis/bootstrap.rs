//! The full analysis of a dataset: every fit on the data, then again on bootstrap resamples of
//! the realizations (seeds) for its error.

use crate::analysis::checks::checks;
use crate::analysis::critical::{critical_fit, Side};
use crate::analysis::dataset::Normalisation;
use crate::analysis::dataset::{Curves, Dataset};
use crate::analysis::mass_distribution::{fit_collapse, fit_tau, TauFit};
use crate::analysis::options::Options;
use crate::analysis::result::{DatasetResult, Estimate, ScalingEstimate};
use crate::analysis::scaling::{fit_cutoff, fit_scaling, CutoffFit, ScalingFit};
use crate::loads::analysed_like_impact;
use crate::stats::{std_dev, SplitMix};
use std::collections::BTreeMap;

/// A value with the standard deviation of its finite resampled values as its error.
pub fn estimate(value: f64, resampled: &[f64]) -> Estimate {
    Estimate {
        value,
        err: std_dev(resampled),
        n_boot: resampled.iter().filter(|x| x.is_finite()).count(),
    }
}

fn exponent_name(quantity: &str, side: Side) -> &'static str {
    match (quantity, side) {
        ("m_max", Side::Above) => "alpha",
        ("m_max", Side::Below) => "beta",
        ("mbar", Side::Above) => "gamma_above",
        _ => "gamma_below",
    }
}

/// Loads for F(m): impact the one nearest x_c; pressure the pair above x_c with ratio nearest 1.6.
fn fm_load_indices(ds: &Dataset, x_c: f64) -> Vec<usize> {
    let n = ds.loads.len();
    if analysed_like_impact(&ds.kind) {
        let nearest = (0..n).min_by(|&a, &b| {
            (ds.loads[a] - x_c)
                .abs()
                .total_cmp(&(ds.loads[b] - x_c).abs())
        });
        nearest.into_iter().collect()
    } else {
        let above: Vec<usize> = (0..n).filter(|&i| ds.loads[i] > x_c).collect();
        let mut best: Option<(usize, usize, f64)> = None;
        for &a in &above {
            for &b in &above {
                if b <= a {
                    continue;
                }
                let distance = (ds.loads[b] / ds.loads[a] / 1.6).ln().abs();
                if best.is_none_or(|x| distance < x.2 - 1e-12) {
                    best = Some((a, b, distance));
                }
            }
        }
        match best {
            Some((a, b, _)) => vec![a, b],
            None => above.into_iter().take(1).collect(),
        }
    }
}

/// Loads of the collapse: those above x_c inside the fit window.
fn collapse_indices(ds: &Dataset, x_c: f64, opts: &Options) -> Vec<usize> {
    (0..ds.loads.len())
        .filter(|&i| {
            let t = (ds.loads[i] - x_c) / x_c;
            t >= opts.window_above.0 && t <= opts.window_above.1
        })
        .collect()
}

fn mbar_at(curves: &Curves, load_index: usize) -> f64 {
    curves.mbar[load_index].0
}

/// The values fitted on each bootstrap resample (NaN where a fit failed).
struct Resampled {
    x_c: Vec<f64>,
    exponents: BTreeMap<&'static str, Vec<f64>>,
    /// One list per load of F(m).
    tau: Vec<Vec<f64>>,
    delta: Vec<f64>,
    /// Per normalisation: tau and delta of the joint collapse fit.
    scaling: [(Vec<f64>, Vec<f64>); 2],
    /// One list per load of F(m).
    tau_cutoff: Vec<Vec<f64>>,
    tau_difference: Vec<f64>,
}

const NORMALISATIONS: [Normalisation; 2] =
    [Normalisation::PerRealization, Normalisation::PerFragment];

/// The joint collapse fits, the cut-off fits and the tau difference with their errors.
struct MassEstimates {
    scaling: Vec<ScalingEstimate>,
    tau_cutoff: Vec<(CutoffFit, Estimate)>,
    tau_difference: Option<Estimate>,
}

/// The fits of the mass distribution under one set of weights.
struct MassFits {
    scaling: Vec<Option<ScalingFit>>,
    cutoff: Vec<Option<CutoffFit>>,
}

impl MassFits {
    fn new(
        ds: &Dataset,
        opts: &Options,
        loads: &MassLoads,
        weights: &[f64],
        curves: &Curves,
    ) -> MassFits {
        if !loads.has_masses {
            return MassFits {
                scaling: vec![None, None],
                cutoff: vec![None; loads.fm.len()],
            };
        }
        let mbars: Vec<f64> = loads
            .collapse
            .iter()
            .map(|&li| mbar_at(curves, li))
            .collect();
        MassFits {
            scaling: NORMALISATIONS
                .iter()
                .map(|&n| fit_scaling(ds, loads.collapse, weights, &mbars, opts, n))
                .collect(),
            cutoff: loads
                .fm
                .iter()
                .map(|&li| fit_cutoff(ds, li, weights, opts))
                .collect(),
        }
    }

    /// The fits with their bootstrap errors.
    fn estimates(self, resampled: &Resampled) -> MassEstimates {
        let difference = self.tau_difference();
        let scaling = self
            .scaling
            .into_iter()
            .zip(&resampled.scaling)
            .filter_map(|(f, (taus, deltas))| {
                f.map(|fit| ScalingEstimate {
                    tau: estimate(fit.tau, taus),
                    delta: estimate(fit.delta, deltas),
                    fit,
                })
            })
            .collect();
        let tau_cutoff = self
            .cutoff
            .into_iter()
            .zip(&resampled.tau_cutoff)
            .filter_map(|(f, values)| f.map(|f| (estimate(f.tau, values), f)))
            .map(|(e, f)| (f, e))
            .collect();
        MassEstimates {
            scaling,
            tau_cutoff,
            tau_difference: difference
                .is_finite()
                .then(|| estimate(difference, &resampled.tau_difference)),
        }
    }

    /// Collapse tau (per fragment) minus the cut-off tau at the first load of F(m).
    fn tau_difference(&self) -> f64 {
        match (&self.scaling[1], self.cutoff.first()) {
            (Some(s), Some(Some(c))) => s.tau - c.tau,
            _ => f64::NAN,
        }
    }
}

/// The loads the mass distribution is fitted at.
struct MassLoads<'a> {
    /// Whether the runs have fragment masses at all.
    has_masses: bool,
    fm: &'a [usize],
    collapse: &'a [usize],
}

/// `rounds` resamples of the seeds (with replacement), each fitted as the data are.
fn resample(ds: &Dataset, opts: &Options, loads: &MassLoads, rounds: usize) -> Resampled {
    let n_seeds = ds.seeds.len();
    let mut rng = SplitMix(opts.seed ^ (ds.n_nodes as u64) ^ ds.kind.len() as u64);
    let mut out = Resampled {
        x_c: Vec::new(),
        exponents: BTreeMap::new(),
        tau: vec![Vec::new(); loads.fm.len()],
        delta: Vec::new(),
        scaling: Default::default(),
        tau_cutoff: vec![Vec::new(); loads.fm.len()],
        tau_difference: Vec::new(),
    };
    for _ in 0..rounds {
        let weights = rng.resample_weights(n_seeds);
        let curves = ds.curves(&weights);
        match critical_fit(&ds.kind, &curves, opts) {
            Some(fit) => {
                out.x_c.push(fit.x_c);
                for b in &fit.branches {
                    out.exponents
                        .entry(exponent_name(b.quantity, b.side))
                        .or_default()
                        .push(b.exponent);
                }
            }
            None => out.x_c.push(f64::NAN),
        }
        if loads.has_masses {
            for (k, &li) in loads.fm.iter().enumerate() {
                let tau = fit_tau(ds, li, &weights, mbar_at(&curves, li), opts);
                out.tau[k].push(tau.map_or(f64::NAN, |t| t.tau));
            }
            let mbars: Vec<f64> = loads
                .collapse
                .iter()
                .map(|&li| mbar_at(&curves, li))
                .collect();
            let collapse = fit_collapse(ds, loads.collapse, &weights, &mbars, opts);
            out.delta.push(collapse.map_or(f64::NAN, |c| c.delta));
        }
        let fits = MassFits::new(ds, opts, loads, &weights, &curves);
        for (k, f) in fits.scaling.iter().enumerate() {
            out.scaling[k]
                .0
                .push(f.as_ref().map_or(f64::NAN, |f| f.tau));
            out.scaling[k]
                .1
                .push(f.as_ref().map_or(f64::NAN, |f| f.delta));
        }
        for (k, f) in fits.cutoff.iter().enumerate() {
            out.tau_cutoff[k].push(f.as_ref().map_or(f64::NAN, |f| f.tau));
        }
        out.tau_difference.push(fits.tau_difference());
    }
    out
}

/// The full analysis of a dataset, with the bootstrap.
pub fn analyze_dataset(ds: &Dataset, opts: &Options) -> DatasetResult {
    let n_seeds = ds.seeds.len();
    let ones = vec![1.0; n_seeds];
    let curves = ds.curves(&ones);
    let critical = critical_fit(&ds.kind, &curves, opts);
    let (fm_loads, collapse_loads) = match &critical {
        Some(c) => (
            fm_load_indices(ds, c.x_c),
            collapse_indices(ds, c.x_c, opts),
        ),
        None => (Vec::new(), Vec::new()),
    };
    let loads = MassLoads {
        has_masses: ds.has_masses(),
        fm: &fm_loads,
        collapse: &collapse_loads,
    };
    let taus: Vec<Option<TauFit>> = fm_loads
        .iter()
        .map(|&li| {
            loads
                .has_masses
                .then(|| fit_tau(ds, li, &ones, mbar_at(&curves, li), opts))
                .flatten()
        })
        .collect();
    let collapse_mbars: Vec<f64> = collapse_loads
        .iter()
        .map(|&li| mbar_at(&curves, li))
        .collect();
    let collapse = match loads.has_masses {
        true => fit_collapse(ds, &collapse_loads, &ones, &collapse_mbars, opts),
        false => None,
    };
    // Bootstrap over realizations (seeds), same loads for F(m) and the collapse.
    let rounds = match critical.is_some() && n_seeds >= 2 {
        true => opts.bootstrap,
        false => 0,
    };
    let resampled = resample(ds, opts, &loads, rounds);
    let mass = MassFits::new(ds, opts, &loads, &ones, &curves).estimates(&resampled);
    let mut exponents = BTreeMap::new();
    if let Some(c) = &critical {
        for b in &c.branches {
            let name = exponent_name(b.quantity, b.side);
            let values = resampled.exponents.get(name).map_or(&[][..], |v| v);
            exponents.insert(name.to_string(), estimate(b.exponent, values));
        }
    }
    let tau = taus
        .into_iter()
        .zip(&resampled.tau)
        .filter_map(|(t, values)| t.map(|t| (estimate(t.tau, values), t)))
        .map(|(error, fit)| (fit, error))
        .collect();
    let mut result = DatasetResult {
        kind: ds.kind.clone(),
        n_nodes: ds.n_nodes,
        n_runs: ds.runs.len(),
        n_seeds,
        diverged: ds.diverged,
        time_limited: ds
            .runs
            .iter()
            .filter(|r| r.stop_reason == "time_limit")
            .count(),
        damping: ds.runs.first().map_or(f64::NAN, |r| r.damping),
        curves,
        x_c: critical.as_ref().map(|c| estimate(c.x_c, &resampled.x_c)),
        critical,
        exponents,
        tau,
        collapse: collapse.map(|c| {
            let error = estimate(c.delta, &resampled.delta);
            (c, error)
        }),
        scaling: mass.scaling,
        tau_cutoff: mass.tau_cutoff,
        tau_difference: mass.tau_difference,
        fm_loads,
        checks: Vec::new(),
    };
    result.checks = checks(ds, &result);
    result
}
