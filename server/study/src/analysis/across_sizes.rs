//! The finite-size analysis of one kind over its sizes N, with bootstrap errors over each
//! size's realizations, and the two-population test at the loads with enough realizations.

use crate::analysis::bimodality::{bimodality, Bimodality};
use crate::analysis::bootstrap::estimate;
use crate::analysis::dataset::Curves;
use crate::analysis::dataset::Dataset;
use crate::analysis::finite_size::{
    fit_mass_collapse, fit_order_collapse, gamma_over_nu, local_slopes, peak_heights, plateau,
    size_distribution, slope_drift, MassCollapse, OrderCollapse, PeakHeight, SizeCurve,
    SizeDistribution,
};
use crate::analysis::options::Options;
use crate::analysis::pseudo_critical::{pseudo_critical, PseudoCritical};
use crate::analysis::result::{DatasetResult, Estimate};
use crate::stats::SplitMix;
use serde::Serialize;

/// Bootstrap rounds of the collapse fits (each is a grid search over three parameters).
const COLLAPSE_ROUNDS: usize = 30;
/// Bins of F(s) enter the collapse and the local slopes with at least this many fragments.
const MIN_BIN_COUNT: u64 = 10;
/// The local slopes' plateau is read between 2 node masses and this fraction of N.
const PLATEAU_TOP: f64 = 0.01;

/// What the sizes of one kind show together.
#[derive(Clone, Debug, Serialize)]
pub struct AcrossSizes {
    pub kind: String,
    pub sizes: Vec<usize>,
    /// M_max/M_tot = L^(-beta/nu) g((x - x_c) L^(1/nu)), L = sqrt(N).
    pub order_collapse: Option<OrderCollapse>,
    pub x_c: Option<Estimate>,
    pub nu: Option<Estimate>,
    pub beta_over_nu: Option<Estimate>,
    /// The peak of Mbar in node masses per size, and its growth exponent gamma/nu.
    pub peaks: Vec<PeakHeight>,
    pub gamma_over_nu: Option<Estimate>,
    /// F(s) of each size at its load next to its own x_c.
    pub distributions: Vec<SizeDistribution>,
    pub mass_collapse: Option<MassCollapse>,
    pub tau: Option<Estimate>,
    pub d: Option<Estimate>,
    pub local_slopes: Vec<LocalSlopes>,
    /// Each size's own transition point (x_half, x_peak, x_var) and width, and their drift
    /// x_p(L) = x_inf + a L^(-1/nu) and w(L) = b L^(-1/nu) with three or more sizes.
    pub pseudo_critical: PseudoCritical,
}

/// d ln F / d ln s of one size, its plateau (tau) and its drift per decade of s.
#[derive(Clone, Debug, Serialize)]
pub struct LocalSlopes {
    pub n_nodes: usize,
    pub load: f64,
    pub points: Vec<(f64, f64, f64)>,
    pub plateau_tau: Option<(f64, f64)>,
    pub drift_per_decade: Option<f64>,
}

/// M_max/M_tot (or Mbar/M_tot, `mbar`) of a size's averages `c`.
fn curve(n_nodes: usize, c: &Curves, mbar: bool) -> SizeCurve {
    let points = if mbar { &c.mbar } else { &c.m_max };
    SizeCurve {
        n_nodes,
        x: c.loads.clone(),
        y: points.iter().map(|p| p.0).collect(),
        err: points.iter().map(|p| p.1).collect(),
    }
}

/// The averages of each size under its bootstrap weights.
fn resampled_curves(sel: &[&(&Dataset, &DatasetResult)], w: &[Vec<f64>]) -> Vec<Curves> {
    sel.iter().zip(w).map(|(p, w)| p.0.curves(w)).collect()
}

/// The load index of `ds` next to its own critical point (`None` without one).
fn load_next_to_critical(ds: &Dataset, r: &DatasetResult) -> Option<usize> {
    let x_c = r.critical.as_ref().map(|c| c.x_c)?;
    (0..ds.loads.len()).min_by(|&a, &b| {
        (ds.loads[a] - x_c)
            .abs()
            .total_cmp(&(ds.loads[b] - x_c).abs())
    })
}

/// The analysis over the sizes of `kind` in `pairs`; `None` with fewer than two sizes.
pub fn across_sizes(
    pairs: &[(&Dataset, &DatasetResult)],
    kind: &str,
    opts: &Options,
) -> Option<AcrossSizes> {
    let mut sel: Vec<&(&Dataset, &DatasetResult)> =
        pairs.iter().filter(|p| p.0.kind == kind).collect();
    sel.sort_by_key(|p| p.0.n_nodes);
    if sel.len() < 2 {
        return None;
    }
    let x_cs: Vec<f64> = sel
        .iter()
        .filter_map(|p| p.1.critical.as_ref().map(|c| c.x_c))
        .collect();
    let centre = x_cs.iter().sum::<f64>() / x_cs.len().max(1) as f64;
    let half = opts.window_above.1 * centre;
    let range = (centre - half, centre + half);
    // The averages over all realizations are each dataset's own curves.
    let base_curves: Vec<&Curves> = sel.iter().map(|p| &p.1.curves).collect();
    let sizes: Vec<usize> = sel.iter().map(|p| p.0.n_nodes).collect();
    let of = |curves: &[&Curves], mbar: bool| -> Vec<SizeCurve> {
        sizes
            .iter()
            .zip(curves)
            .map(|(&n, c)| curve(n, c, mbar))
            .collect()
    };
    let order = |curves: &[&Curves]| {
        (!x_cs.is_empty())
            .then(|| fit_order_collapse(&of(curves, false), range))
            .flatten()
    };
    let order_collapse = order(&base_curves);
    let peaks = peak_heights(&of(&base_curves, true));
    let base: Vec<Vec<f64>> = sel.iter().map(|p| vec![1.0; p.0.seeds.len()]).collect();
    let mass_loads: Vec<Option<usize>> = sel
        .iter()
        .map(|p| load_next_to_critical(p.0, p.1))
        .collect();
    let distributions_of = |w: &[Vec<f64>]| -> Vec<SizeDistribution> {
        sel.iter()
            .zip(&mass_loads)
            .zip(w)
            .filter_map(|((p, li), w)| {
                Some(size_distribution(
                    p.0,
                    (*li)?,
                    w,
                    (opts.m_lo_nodes, MIN_BIN_COUNT),
                ))
            })
            .collect()
    };
    let distributions = distributions_of(&base);
    let mass_collapse = fit_mass_collapse(&distributions);
    // The bootstrap: each size's realizations resampled independently.
    let mut rng = SplitMix(opts.seed ^ 0xF55);
    let (mut xs, mut nus, mut bs, mut taus, mut ds) = (vec![], vec![], vec![], vec![], vec![]);
    let mut gammas = vec![];
    for _ in 0..COLLAPSE_ROUNDS.min(opts.bootstrap) {
        let w: Vec<Vec<f64>> = sel
            .iter()
            .map(|p| rng.resample_weights(p.0.seeds.len()))
            .collect();
        let resampled = resampled_curves(&sel, &w);
        let curves: Vec<&Curves> = resampled.iter().collect();
        if order_collapse.is_some() {
            let c = order(&curves);
            xs.push(c.as_ref().map_or(f64::NAN, |c| c.x_c));
            nus.push(c.as_ref().map_or(f64::NAN, |c| c.nu));
            bs.push(c.as_ref().map_or(f64::NAN, |c| c.beta_over_nu));
        }
        gammas.push(gamma_over_nu(&peak_heights(&of(&curves, true))).map_or(f64::NAN, |g| g.0));
        if mass_collapse.is_some() {
            let m = fit_mass_collapse(&distributions_of(&w));
            taus.push(m.as_ref().map_or(f64::NAN, |m| m.tau));
            ds.push(m.as_ref().map_or(f64::NAN, |m| m.d));
        }
    }
    let local = distributions.iter().map(|d| slopes_of(d, opts)).collect();
    let size_curves: Vec<(&Dataset, &Curves)> = sel.iter().map(|p| (p.0, &p.1.curves)).collect();
    Some(AcrossSizes {
        kind: kind.to_string(),
        sizes,
        x_c: order_collapse.as_ref().map(|c| estimate(c.x_c, &xs)),
        nu: order_collapse.as_ref().map(|c| estimate(c.nu, &nus)),
        beta_over_nu: order_collapse
            .as_ref()
            .map(|c| estimate(c.beta_over_nu, &bs)),
        order_collapse,
        gamma_over_nu: gamma_over_nu(&peaks).map(|g| estimate(g.0, &gammas)),
        peaks,
        tau: mass_collapse.as_ref().map(|m| estimate(m.tau, &taus)),
        d: mass_collapse.as_ref().map(|m| estimate(m.d, &ds)),
        mass_collapse,
        distributions,
        local_slopes: local,
        pseudo_critical: pseudo_critical(&size_curves, opts.bootstrap, opts.seed),
    })
}

/// The local slopes of one size's F(s), their plateau and drift.
fn slopes_of(d: &SizeDistribution, opts: &Options) -> LocalSlopes {
    let points = local_slopes(d);
    let range = (opts.m_lo_nodes, PLATEAU_TOP * d.n_nodes as f64);
    LocalSlopes {
        n_nodes: d.n_nodes,
        load: d.load,
        plateau_tau: plateau(&points, range),
        drift_per_decade: slope_drift(&points, range),
        points,
    }
}

/// The two-population test at every load of `ds` with at least
/// [`crate::analysis::bimodality::MIN_REALIZATIONS`] runs.
pub fn bimodality_tests(ds: &Dataset, opts: &Options) -> Vec<Bimodality> {
    let table = ds.m_max_table();
    (0..ds.loads.len())
        .filter_map(|li| {
            let x: Vec<f64> = table[li].iter().flatten().copied().collect();
            bimodality(
                (&ds.kind, ds.n_nodes, ds.loads[li]),
                &x,
                opts.bootstrap,
                opts.seed,
                20,
            )
        })
        .collect()
}
