//! Analysis of sweeps: averages with error bars, critical points, exponents, the mass
//! distribution and its data collapse, with bootstrap errors over realizations. The method is
//! documented in docs/analysis.md.

pub mod figures;
pub mod transition;

use crate::stats::{fit_line, mean_err, std_dev, SplitMix};
use crate::sweep_file::Run;
use serde::Serialize;
use std::collections::{BTreeMap, HashSet};

/// Options of the analysis (defaults in docs/analysis.md).
#[derive(Clone, Debug, Serialize)]
pub struct Options {
    /// Fit window in the reduced distance t = |x - x_c| / x_c above x_c.
    pub window_above: (f64, f64),
    /// Same below x_c (impact only).
    pub window_below: (f64, f64),
    /// Logarithmic bins per decade of F(m).
    pub bins_per_decade: usize,
    /// Lower end of the tau fit and of the collapse, in mean node masses M_tot / N.
    pub m_lo_nodes: f64,
    /// Bootstrap resamples over realizations.
    pub bootstrap: usize,
    /// Seed of the bootstrap generator.
    pub seed: u64,
    /// Candidate critical points tried in the search interval.
    pub candidates: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            window_above: (0.02, 1.0),
            window_below: (0.02, 0.6),
            bins_per_decade: 5,
            m_lo_nodes: 2.0,
            bootstrap: 200,
            seed: 12345,
            candidates: 400,
        }
    }
}

/// Runs of one kind and size arranged as loads x seeds.
pub struct Dataset {
    pub kind: String,
    pub n_nodes: usize,
    pub loads: Vec<f64>,
    pub seeds: Vec<u64>,
    /// cell[load][seed] = index into runs.
    pub cell: Vec<Vec<Option<usize>>>,
    pub runs: Vec<Run>,
    pub diverged: usize,
    /// Log bin edges of F(m) (masses over M_tot).
    pub edges: Vec<f64>,
    /// Per run: bin counts of all fragments but the largest.
    pub counts: Vec<Vec<u64>>,
}

/// Groups runs by (kind, N); diverged runs are left out (and counted).
pub fn datasets(runs: &[Run], opts: &Options) -> Vec<Dataset> {
    let mut groups: BTreeMap<(String, usize), Vec<Run>> = BTreeMap::new();
    for r in runs {
        groups
            .entry((r.kind.clone(), r.n_nodes))
            .or_default()
            .push(r.clone());
    }
    groups
        .into_iter()
        .map(|((kind, n_nodes), all)| {
            let diverged = all.iter().filter(|r| r.stop_reason == "diverged").count();
            let runs: Vec<Run> = all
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
            for (i, r) in runs.iter().enumerate() {
                let li = loads.iter().position(|&l| l == r.load).expect("load");
                let si = seeds.binary_search(&r.seed).expect("seed");
                cell[li][si] = Some(i);
            }
            // Bins from below the smallest node mass to M_tot.
            let m_min = runs
                .iter()
                .flat_map(|r| r.masses.iter().copied())
                .filter(|m| *m > 0.0)
                .fold(1.0f64, f64::min)
                .min(0.1 / n_nodes.max(1) as f64);
            let lo_dec = m_min.log10().floor();
            let nb = (-lo_dec * opts.bins_per_decade as f64).round().max(1.0) as usize;
            let edges: Vec<f64> = (0..=nb)
                .map(|k| 10f64.powf(lo_dec + k as f64 / opts.bins_per_decade as f64))
                .collect();
            let counts = runs
                .iter()
                .map(|r| {
                    let mut c = vec![0u64; nb];
                    for &m in r.masses.iter().skip(1) {
                        if m <= 0.0 {
                            continue;
                        }
                        let k = ((m.log10() - lo_dec) * opts.bins_per_decade as f64).floor();
                        let k = (k.max(0.0) as usize).min(nb - 1);
                        c[k] += 1;
                    }
                    c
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
        })
        .collect()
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
    /// Means over realizations with multiplicities `w` (one per seed).
    pub fn curves(&self, w: &[f64]) -> Curves {
        let mut c = Curves {
            loads: self.loads.clone(),
            realizations: Vec::new(),
            m_max: Vec::new(),
            mbar: Vec::new(),
            n_fragments: Vec::new(),
        };
        for row in &self.cell {
            let sel: Vec<(&Run, f64)> = row
                .iter()
                .zip(w)
                .filter_map(|(i, &wi)| i.map(|i| (&self.runs[i], wi)))
                .filter(|(_, wi)| *wi > 0.0)
                .collect();
            c.realizations.push(sel.iter().map(|s| s.1).sum());
            let get = |f: &dyn Fn(&Run) -> f64| {
                mean_err(&sel.iter().map(|(r, wi)| (f(r), *wi)).collect::<Vec<_>>())
            };
            c.m_max.push(get(&|r| r.m_max));
            c.mbar.push(get(&|r| r.mbar));
            c.n_fragments.push(get(&|r| r.n_fragments));
        }
        c
    }

    /// F(m) at load index `li` (density per unit mass over M_tot, per realization).
    pub fn fm(&self, li: usize, w: &[f64]) -> Vec<(f64, f64, u64)> {
        let nb = self.edges.len() - 1;
        let mut acc = vec![0.0; nb];
        let mut raw = vec![0u64; nb];
        let mut wsum = 0.0;
        for (si, i) in self.cell[li].iter().enumerate() {
            let (Some(i), wi) = (i, w[si]) else { continue };
            if wi <= 0.0 {
                continue;
            }
            wsum += wi;
            for k in 0..nb {
                acc[k] += wi * self.counts[*i][k] as f64;
                raw[k] += self.counts[*i][k];
            }
        }
        (0..nb)
            .map(|k| {
                let width = self.edges[k + 1] - self.edges[k];
                let centre = (self.edges[k] * self.edges[k + 1]).sqrt();
                let f = if wsum > 0.0 {
                    acc[k] / (width * wsum)
                } else {
                    0.0
                };
                (centre, f, raw[k])
            })
            .collect()
    }

    pub fn has_masses(&self) -> bool {
        self.runs.iter().any(|r| !r.masses.is_empty())
    }
}

/// Which side of x_c.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Above,
    Below,
}

/// Points (t, y) of one side within the window, t = |x - x_c| / x_c.
pub fn branch_points(
    loads: &[f64],
    y: &[f64],
    x_c: f64,
    side: Side,
    window: (f64, f64),
) -> Vec<(f64, f64)> {
    loads
        .iter()
        .zip(y)
        .filter_map(|(&x, &v)| {
            let t = match side {
                Side::Above => (x - x_c) / x_c,
                Side::Below => (x_c - x) / x_c,
            };
            (t >= window.0 && t <= window.1 && v > 0.0 && v.is_finite()).then_some((t, v))
        })
        .collect()
}

/// One power-law fit of a branch.
#[derive(Clone, Debug, Serialize)]
pub struct BranchFit {
    /// "m_max" or "mbar".
    pub quantity: &'static str,
    pub side: Side,
    /// The exponent with the paper's sign convention.
    pub exponent: f64,
    pub r2: f64,
    pub n_points: usize,
    /// Range of t actually used.
    pub t_range: (f64, f64),
    /// Amplitude: y = a t^slope.
    pub amplitude: f64,
    pub slope: f64,
}

fn fit_branch(
    quantity: &'static str,
    side: Side,
    loads: &[f64],
    y: &[f64],
    x_c: f64,
    window: (f64, f64),
) -> Option<BranchFit> {
    let pts = branch_points(loads, y, x_c, side, window);
    if pts.len() < 3 {
        return None;
    }
    let lp: Vec<(f64, f64)> = pts.iter().map(|p| (p.0.ln(), p.1.ln())).collect();
    let l = fit_line(&lp)?;
    // Sign conventions of the paper: m_max above ~ t^-alpha, below ~ t^beta, mbar ~ t^-gamma.
    let exponent = match (quantity, side) {
        ("m_max", Side::Below) => l.slope,
        _ => -l.slope,
    };
    let tmin = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let tmax = pts.iter().map(|p| p.0).fold(0.0, f64::max);
    Some(BranchFit {
        quantity,
        side,
        exponent,
        r2: l.r2,
        n_points: pts.len(),
        t_range: (tmin, tmax),
        amplitude: l.intercept.exp(),
        slope: l.slope,
    })
}

/// The critical point and the branch fits at it.
#[derive(Clone, Debug, Serialize)]
pub struct CriticalFit {
    pub x_c: f64,
    /// Mean R^2 of the branch fits at x_c (the quantity maximised).
    pub score: f64,
    /// The interval searched.
    pub search: (f64, f64),
    /// x_c is at an end of the interval (the optimum may lie outside).
    pub at_boundary: bool,
    pub branches: Vec<BranchFit>,
}

/// The branches used for a kind.
fn branch_list(kind: &str) -> Vec<(&'static str, Side)> {
    if kind == "impact" {
        vec![
            ("m_max", Side::Above),
            ("m_max", Side::Below),
            ("mbar", Side::Above),
            ("mbar", Side::Below),
        ]
    } else {
        vec![("m_max", Side::Above), ("mbar", Side::Above)]
    }
}

/// The interval in which x_c is searched: around the Mbar peak (impact, continuous) or in the
/// largest drop of M_max/M_tot (pressure, abrupt).
pub fn search_interval(kind: &str, c: &Curves) -> Option<(f64, f64)> {
    let n = c.loads.len();
    if n < 3 {
        return None;
    }
    if kind == "impact" {
        let p = (0..n)
            .filter(|&i| c.mbar[i].0.is_finite())
            .max_by(|&a, &b| c.mbar[a].0.total_cmp(&c.mbar[b].0))?;
        Some((c.loads[p.saturating_sub(1)], c.loads[(p + 1).min(n - 1)]))
    } else {
        let (j, _) = transition::largest_drop(c)?;
        Some((c.loads[j - 1], c.loads[j]))
    }
}

/// Varies x_c over the search interval and keeps the one where the branches are straightest on
/// log-log axes (largest mean R^2, each branch with at least 3 points in its window).
pub fn critical_fit(kind: &str, c: &Curves, opts: &Options) -> Option<CriticalFit> {
    let (lo, hi) = search_interval(kind, c)?;
    let mm: Vec<f64> = c.m_max.iter().map(|v| v.0).collect();
    let mb: Vec<f64> = c.mbar.iter().map(|v| v.0).collect();
    let branches = branch_list(kind);
    let nc = opts.candidates.max(2);
    let mut best: Option<CriticalFit> = None;
    for k in 0..nc {
        // Pressure: x_c strictly below the first load past the jump.
        let f = if kind == "impact" {
            k as f64 / (nc - 1) as f64
        } else {
            k as f64 / nc as f64
        };
        let x_c = lo + (hi - lo) * f;
        if x_c <= 0.0 {
            continue;
        }
        // Branches above x_c are required; one below that cannot be fitted (fewer than 3
        // points with fragments in its window) counts as R^2 = 0.
        let mut fits = Vec::new();
        let mut r2_sum = 0.0;
        let mut ok = true;
        for &(q, side) in &branches {
            let y = if q == "m_max" { &mm } else { &mb };
            let w = if side == Side::Above {
                opts.window_above
            } else {
                opts.window_below
            };
            match fit_branch(q, side, &c.loads, y, x_c, w) {
                Some(f) => {
                    r2_sum += f.r2;
                    fits.push(f);
                }
                None if side == Side::Below => {}
                None => ok = false,
            }
        }
        if !ok {
            continue;
        }
        let score = r2_sum / branches.len() as f64;
        if best.as_ref().is_none_or(|b| score > b.score) {
            best = Some(CriticalFit {
                x_c,
                score,
                search: (lo, hi),
                at_boundary: k == 0 || k == nc - 1,
                branches: fits,
            });
        }
    }
    best
}

/// A power-law fit of F(m).
#[derive(Clone, Debug, Serialize)]
pub struct TauFit {
    pub load: f64,
    pub tau: f64,
    pub r2: f64,
    pub n_bins: usize,
    /// Fit range in m / M_tot.
    pub m_range: (f64, f64),
    pub decades: f64,
    pub amplitude: f64,
}

/// Fits F(m) ~ m^-tau between m_lo and max(Mbar, 10 m_lo) on bins with counts.
pub fn fit_tau(ds: &Dataset, li: usize, w: &[f64], mbar: f64, opts: &Options) -> Option<TauFit> {
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    let m_hi = mbar.max(10.0 * m_lo);
    let fm = ds.fm(li, w);
    let pts: Vec<(f64, f64)> = fm
        .iter()
        .filter(|(m, f, c)| *m >= m_lo && *m <= m_hi && *f > 0.0 && *c > 0)
        .map(|(m, f, _)| (m.ln(), f.ln()))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let l = fit_line(&pts)?;
    let mmin = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min).exp();
    let mmax = pts
        .iter()
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .exp();
    Some(TauFit {
        load: ds.loads[li],
        tau: -l.slope,
        r2: l.r2,
        n_bins: pts.len(),
        m_range: (m_lo, m_hi),
        decades: (mmax / mmin).log10(),
        amplitude: l.intercept.exp(),
    })
}

/// The data collapse F(m) Mbar^delta against m / Mbar.
#[derive(Clone, Debug, Serialize)]
pub struct Collapse {
    pub delta: f64,
    /// Mean within-bin variance of log10(F Mbar^delta) at the optimum.
    pub spread: f64,
    pub loads: Vec<f64>,
}

/// Transformed points of the collapse for one load: (m / Mbar, F Mbar^delta).
pub fn collapse_points(
    ds: &Dataset,
    li: usize,
    w: &[f64],
    mbar: f64,
    delta: f64,
    opts: &Options,
) -> Vec<(f64, f64)> {
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    ds.fm(li, w)
        .into_iter()
        .filter(|(m, f, _)| *m >= m_lo && *f > 0.0)
        .map(|(m, f, _)| (m / mbar, f * mbar.powf(delta)))
        .collect()
}

/// Finds delta minimising the spread of the collapsed curves (bins of 0.25 in log10(m/Mbar)
/// holding points of at least two loads).
pub fn fit_collapse(
    ds: &Dataset,
    lis: &[usize],
    w: &[f64],
    mbars: &[f64],
    opts: &Options,
) -> Option<Collapse> {
    if lis.len() < 2 {
        return None;
    }
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    // (load slot, log10 m/Mbar, log10 F, log10 Mbar)
    let mut pts = Vec::new();
    for (slot, (&li, &mb)) in lis.iter().zip(mbars).enumerate() {
        if mb.is_nan() || mb <= 0.0 {
            continue;
        }
        for (m, f, _) in ds.fm(li, w) {
            if m >= m_lo && f > 0.0 {
                pts.push((slot, (m / mb).log10(), f.log10(), mb.log10()));
            }
        }
    }
    let spread_at = |delta: f64| -> Option<f64> {
        let mut bins: BTreeMap<i64, Vec<(usize, f64)>> = BTreeMap::new();
        for &(slot, u, lf, lmb) in &pts {
            bins.entry((u / 0.25).floor() as i64)
                .or_default()
                .push((slot, lf + delta * lmb));
        }
        let (mut acc, mut n) = (0.0, 0usize);
        for v in bins.values() {
            let slots: HashSet<usize> = v.iter().map(|p| p.0).collect();
            if slots.len() < 2 {
                continue;
            }
            let m = v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64;
            acc += v.iter().map(|p| (p.1 - m).powi(2)).sum::<f64>();
            n += v.len();
        }
        (n > 0).then(|| acc / n as f64)
    };
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=400 {
        let d = k as f64 * 0.01;
        if let Some(s) = spread_at(d) {
            if best.is_none_or(|b| s < b.1) {
                best = Some((d, s));
            }
        }
    }
    let (delta, spread) = best?;
    Some(Collapse {
        delta,
        spread,
        loads: lis.iter().map(|&i| ds.loads[i]).collect(),
    })
}

/// A value with its bootstrap error.
#[derive(Clone, Debug, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub err: f64,
    /// Bootstrap resamples in which it could be computed.
    pub n_boot: usize,
}

fn estimate(value: f64, boots: &[f64]) -> Estimate {
    Estimate {
        value,
        err: std_dev(boots),
        n_boot: boots.iter().filter(|x| x.is_finite()).count(),
    }
}

/// A named qualitative check.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub name: String,
    pub passed: bool,
    pub detail: String,
}

/// Everything found for one dataset.
#[derive(Clone, Debug, Serialize)]
pub struct DatasetResult {
    pub kind: String,
    pub n_nodes: usize,
    pub n_runs: usize,
    pub n_seeds: usize,
    pub diverged: usize,
    pub time_limited: usize,
    pub damping: f64,
    pub curves: Curves,
    pub critical: Option<CriticalFit>,
    pub x_c: Option<Estimate>,
    /// Exponents by name (alpha, beta, gamma_above, gamma_below) with errors.
    pub exponents: BTreeMap<String, Estimate>,
    pub tau: Vec<(TauFit, Estimate)>,
    pub collapse: Option<(Collapse, Estimate)>,
    /// Loads used for the F(m) figure.
    pub fm_loads: Vec<usize>,
    pub checks: Vec<Check>,
}

fn exponent_name(q: &str, side: Side) -> &'static str {
    match (q, side) {
        ("m_max", Side::Above) => "alpha",
        ("m_max", Side::Below) => "beta",
        ("mbar", Side::Above) => "gamma_above",
        _ => "gamma_below",
    }
}

/// Loads for F(m): impact the one nearest x_c; pressure the pair above x_c with ratio nearest 1.6.
fn fm_load_indices(ds: &Dataset, x_c: f64) -> Vec<usize> {
    let n = ds.loads.len();
    if ds.kind == "impact" {
        let i = (0..n).min_by(|&a, &b| {
            (ds.loads[a] - x_c)
                .abs()
                .total_cmp(&(ds.loads[b] - x_c).abs())
        });
        i.into_iter().collect()
    } else {
        let above: Vec<usize> = (0..n).filter(|&i| ds.loads[i] > x_c).collect();
        let mut best: Option<(usize, usize, f64)> = None;
        for &a in &above {
            for &b in &above {
                if b <= a {
                    continue;
                }
                let d = (ds.loads[b] / ds.loads[a] / 1.6).ln().abs();
                if best.is_none_or(|x| d < x.2 - 1e-12) {
                    best = Some((a, b, d));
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

/// The full analysis of a dataset, with the bootstrap.
pub fn analyze_dataset(ds: &Dataset, opts: &Options) -> DatasetResult {
    let ns = ds.seeds.len();
    let ones = vec![1.0; ns];
    let curves = ds.curves(&ones);
    let critical = critical_fit(&ds.kind, &curves, opts);
    let has_masses = ds.has_masses();
    let mut result = DatasetResult {
        kind: ds.kind.clone(),
        n_nodes: ds.n_nodes,
        n_runs: ds.runs.len(),
        n_seeds: ns,
        diverged: ds.diverged,
        time_limited: ds
            .runs
            .iter()
            .filter(|r| r.stop_reason == "time_limit")
            .count(),
        damping: ds.runs.first().map_or(f64::NAN, |r| r.damping),
        curves: curves.clone(),
        critical: critical.clone(),
        x_c: None,
        exponents: BTreeMap::new(),
        tau: Vec::new(),
        collapse: None,
        fm_loads: Vec::new(),
        checks: Vec::new(),
    };
    let (fm_lis, col_lis) = match &critical {
        Some(c) => (
            fm_load_indices(ds, c.x_c),
            collapse_indices(ds, c.x_c, opts),
        ),
        None => (Vec::new(), Vec::new()),
    };
    result.fm_loads = fm_lis.clone();
    let mbar_of = |c: &Curves, li: usize| c.mbar[li].0;
    let taus: Vec<Option<TauFit>> = fm_lis
        .iter()
        .map(|&li| {
            has_masses
                .then(|| fit_tau(ds, li, &ones, mbar_of(&curves, li), opts))
                .flatten()
        })
        .collect();
    let col_mbars: Vec<f64> = col_lis.iter().map(|&li| mbar_of(&curves, li)).collect();
    let collapse = if has_masses {
        fit_collapse(ds, &col_lis, &ones, &col_mbars, opts)
    } else {
        None
    };
    // Bootstrap over realizations (seeds), same loads for F(m) and the collapse.
    let mut rng = SplitMix(opts.seed ^ (ds.n_nodes as u64) ^ ds.kind.len() as u64);
    let mut b_xc = Vec::new();
    let mut b_exp: BTreeMap<&'static str, Vec<f64>> = BTreeMap::new();
    let mut b_tau: Vec<Vec<f64>> = vec![Vec::new(); fm_lis.len()];
    let mut b_delta = Vec::new();
    if critical.is_some() && ns >= 2 {
        for _ in 0..opts.bootstrap {
            let mut w = vec![0.0; ns];
            for _ in 0..ns {
                w[rng.below(ns)] += 1.0;
            }
            let c = ds.curves(&w);
            match critical_fit(&ds.kind, &c, opts) {
                Some(cf) => {
                    b_xc.push(cf.x_c);
                    for b in &cf.branches {
                        b_exp
                            .entry(exponent_name(b.quantity, b.side))
                            .or_default()
                            .push(b.exponent);
                    }
                }
                None => b_xc.push(f64::NAN),
            }
            if has_masses {
                for (k, &li) in fm_lis.iter().enumerate() {
                    let t = fit_tau(ds, li, &w, mbar_of(&c, li), opts);
                    b_tau[k].push(t.map_or(f64::NAN, |t| t.tau));
                }
                let mbs: Vec<f64> = col_lis.iter().map(|&li| mbar_of(&c, li)).collect();
                b_delta
                    .push(fit_collapse(ds, &col_lis, &w, &mbs, opts).map_or(f64::NAN, |c| c.delta));
            }
        }
    }
    if let Some(c) = &critical {
        result.x_c = Some(estimate(c.x_c, &b_xc));
        for b in &c.branches {
            let name = exponent_name(b.quantity, b.side);
            result.exponents.insert(
                name.to_string(),
                estimate(b.exponent, b_exp.get(name).map_or(&[][..], |v| v)),
            );
        }
    }
    for (k, t) in taus.into_iter().enumerate() {
        if let Some(t) = t {
            let e = estimate(t.tau, &b_tau[k]);
            result.tau.push((t, e));
        }
    }
    if let Some(c) = collapse {
        let e = estimate(c.delta, &b_delta);
        result.collapse = Some((c, e));
    }
    result.checks = checks(ds, &result);
    result
}

/// The qualitative facts of the paper as pass/fail checks.
pub fn checks(ds: &Dataset, r: &DatasetResult) -> Vec<Check> {
    let c = &r.curves;
    let n = c.loads.len();
    let mut out = Vec::new();
    let run_m_max: Vec<f64> = ds.runs.iter().map(|r| r.m_max).collect();
    let fall = transition::Fall::new(c, &run_m_max);
    if r.kind == "impact" {
        let p = (0..n).max_by(|&a, &b| c.mbar[a].0.total_cmp(&c.mbar[b].0));
        let (passed, detail) = match p {
            Some(p) if n >= 3 => {
                let ends = c.mbar[0].0.max(c.mbar[n - 1].0);
                (
                    p > 0 && p < n - 1 && c.mbar[p].0 > 1.5 * ends,
                    format!(
                        "Mbar/M_tot peaks at load {} (index {p} of {n}) with {:.3e}; ends {:.3e}, {:.3e} (need an interior peak > 1.5x both ends)",
                        c.loads[p], c.mbar[p].0, c.mbar[0].0, c.mbar[n - 1].0
                    ),
                )
            }
            _ => (false, "fewer than 3 loads".into()),
        };
        out.push(Check {
            name: "impact: Mbar has an interior maximum".into(),
            passed,
            detail,
        });
        out.push(Check {
            name: "impact: M_max/M_tot falls continuously".into(),
            passed: fall.continuous(),
            detail: fall.describe(),
        });
    } else {
        let hi = ds.runs.iter().filter(|r| r.m_max >= 0.9).count();
        let lo = ds.runs.iter().filter(|r| r.m_max <= 0.1).count();
        out.push(Check {
            name: "pressure: M_max/M_tot jumps".into(),
            passed: hi > 0 && lo > 0 && fall.abrupt(),
            detail: format!(
                "{hi} runs with M_max/M_tot >= 0.9, {lo} with <= 0.1; {}",
                fall.describe()
            ),
        });
    }
    let t = r.tau.first();
    out.push(Check {
        name: format!("{}: F(m) is a power law over at least one decade", r.kind),
        passed: t.is_some_and(|(t, _)| t.decades >= 1.0 && t.r2 >= 0.9 && t.tau > 0.0),
        detail: match t {
            Some((t, _)) => format!(
                "at load {}: tau = {:.3}, R^2 = {:.3} over {:.2} decades ({} bins)",
                t.load, t.tau, t.r2, t.decades, t.n_bins
            ),
            None => "no F(m) fit (no masses or no critical point)".into(),
        },
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic_impact() -> Curves {
        // M_max/M_tot = 0.4 t^-0.7 above x_c = 1.5, Mbar = 0.01 |t|^-0.8 both sides.
        let loads: Vec<f64> = (0..25).map(|i| 1.0 + 0.04 * i as f64).collect();
        let xc = 1.5;
        let m_max = loads
            .iter()
            .map(|&x| {
                let t = ((x - xc) / xc).abs().max(1e-3);
                if x > xc {
                    (0.02 * t.powf(-0.7)).min(1.0)
                } else {
                    (1.5 * t.powf(0.5)).min(1.0)
                }
            })
            .map(|v| (v, 0.0))
            .collect();
        let mbar = loads
            .iter()
            .map(|&x| (0.001 * ((x - xc) / xc).abs().max(1e-3).powf(-0.8), 0.0))
            .collect();
        Curves {
            realizations: vec![1.0; loads.len()],
            n_fragments: vec![(0.0, 0.0); loads.len()],
            loads,
            m_max,
            mbar,
        }
    }

    #[test]
    fn critical_search_recovers_a_synthetic_power_law() {
        let c = synthetic_impact();
        let opts = Options {
            window_above: (0.02, 0.5),
            window_below: (0.02, 0.3),
            ..Options::default()
        };
        let f = critical_fit("impact", &c, &opts).unwrap();
        assert!((f.x_c - 1.5).abs() < 0.01, "x_c = {}", f.x_c);
        for b in &f.branches {
            let want = match (b.quantity, b.side) {
                ("m_max", Side::Above) => 0.7,
                ("m_max", Side::Below) => 0.5,
                _ => 0.8,
            };
            assert!(
                (b.exponent - want).abs() < 0.05,
                "{} {:?}: {}",
                b.quantity,
                b.side,
                b.exponent
            );
        }
    }

    #[test]
    fn branch_points_respect_window_and_side() {
        let p = branch_points(
            &[0.5, 0.9, 1.1, 2.0],
            &[1.0; 4],
            1.0,
            Side::Above,
            (0.05, 0.5),
        );
        assert_eq!(p.len(), 1);
        assert!((p[0].0 - 0.1).abs() < 1e-12);
        let q = branch_points(
            &[0.5, 0.9, 1.1, 2.0],
            &[1.0; 4],
            1.0,
            Side::Below,
            (0.05, 0.5),
        );
        assert_eq!(q.len(), 2);
    }
}
