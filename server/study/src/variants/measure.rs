//! What one sweep of the variant study shows: per load the means over seeds of M_max/M_tot
//! and of the crack diagnostics, the critical load, the character of the fall and a quick tau.

use crate::analysis::transition::Fall;
use crate::analysis::{analyze_dataset, datasets, Options};
use crate::error::StudyError;
use crate::sweep_file::{read_runs, SweepRun};
use std::path::Path;

/// Means over the seeds of one load.
#[derive(Clone, Debug)]
pub struct LoadMeans {
    pub load: f64,
    pub runs: usize,
    pub m_max: f64,
    pub broken_fraction: f64,
    pub boundary_fraction: f64,
    /// Time from the first break to half and to 90 % of the breaks (R/c).
    pub time_to_half: f64,
    pub time_to_90: f64,
    /// Share of the runs that stopped relaxed.
    pub relaxed: f64,
}

/// One sweep, measured.
#[derive(Clone, Debug)]
pub struct Measured {
    pub kind: String,
    pub loads: Vec<LoadMeans>,
    /// The critical load: the analysis's x_c, or (when its fit fails) the middle of the
    /// largest drop of the mean M_max/M_tot.
    pub x_c: Option<f64>,
    /// Whether x_c comes from the analysis's fit (else from the largest drop).
    pub x_c_fitted: bool,
    /// "abrupt", "continuous" or "neither", with the numbers behind it.
    pub character: &'static str,
    pub fall: String,
    /// tau of F(m) at the analysis's F(m) load, with its bootstrap error.
    pub tau: Option<(f64, f64, f64)>,
    /// CPU seconds of all runs.
    pub cpu_s: f64,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v.filter(|x| x.is_finite()) {
        s += x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

fn load_means(load: f64, runs: &[&SweepRun]) -> LoadMeans {
    let avg = |f: fn(&SweepRun) -> f64| mean(runs.iter().map(|r| f(r)));
    LoadMeans {
        load,
        runs: runs.len(),
        m_max: avg(|r| r.m_max),
        broken_fraction: avg(|r| r.cracks.broken_fraction),
        boundary_fraction: avg(|r| r.cracks.boundary_fraction),
        time_to_half: avg(|r| r.cracks.time_to_half),
        time_to_90: avg(|r| r.cracks.time_to_90),
        relaxed: avg(|r| f64::from(u8::from(r.stop_reason == "relaxed"))),
    }
}

/// Measures the sweep in `csv` (one kind, one N).
pub fn measure(csv: &Path) -> Result<Measured, StudyError> {
    let runs = read_runs(&[csv.to_path_buf()])
        .map_err(StudyError::Failure)?
        .runs;
    let opts = Options {
        bootstrap: 50,
        ..Options::default()
    };
    let ds = datasets(&runs, &opts)
        .into_iter()
        .next()
        .ok_or_else(|| StudyError::Input(format!("{}: no runs", csv.display())))?;
    let result = analyze_dataset(&ds, &opts);
    let loads: Vec<LoadMeans> = ds
        .loads
        .iter()
        .zip(&ds.cell)
        .map(|(&l, row)| {
            let at: Vec<&SweepRun> = row.iter().flatten().map(|&i| &ds.runs[i]).collect();
            load_means(l, &at)
        })
        .collect();
    let fall = Fall::new(&result.curves, &ds.m_max_table());
    let fitted = result
        .x_c
        .as_ref()
        .map(|e| e.value)
        .filter(|x| x.is_finite());
    let x_c = fitted.or_else(|| {
        let (lo, hi) = fall.step_loads;
        (lo.is_finite() && hi.is_finite()).then_some(0.5 * (lo + hi))
    });
    let character = if fall.abrupt() {
        "abrupt"
    } else if fall.continuous() {
        "continuous"
    } else {
        "neither"
    };
    let tau = result
        .tau
        .first()
        .map(|(fit, e)| (fit.tau, e.err, fit.load));
    Ok(Measured {
        kind: ds.kind.clone(),
        loads,
        x_c,
        x_c_fitted: fitted.is_some(),
        character,
        fall: fall.describe(),
        tau,
        cpu_s: ds
            .runs
            .iter()
            .map(|r| r.cpu_s)
            .filter(|x| x.is_finite())
            .sum(),
    })
}

impl Measured {
    /// The load whose runs stand for the critical point: impact the load nearest x_c, pressure
    /// the lowest load at or above it (just above the jump).
    pub fn critical_index(&self) -> Option<usize> {
        let x_c = self.x_c?;
        let n = self.loads.len();
        if self.kind == "pressure" {
            if let Some(i) = (0..n).find(|&i| self.loads[i].load >= x_c) {
                return Some(i);
            }
        }
        (0..n).min_by(|&a, &b| {
            (self.loads[a].load - x_c)
                .abs()
                .total_cmp(&(self.loads[b].load - x_c).abs())
        })
    }

    pub fn critical_load(&self) -> Option<f64> {
        self.critical_index().map(|i| self.loads[i].load)
    }

    /// The means at the critical load.
    pub fn at_critical(&self) -> Option<&LoadMeans> {
        self.critical_index().map(|i| &self.loads[i])
    }
}
