//! The parts of report.md a referee asks for: every exponent beside the paper's value with the
//! two-combined-standard-error check, both taus and both deltas, how the exponents move with
//! the fit window, the crack diagnostics and the CPU time per part.

use crate::analysis::dataset::Curves;
use crate::analysis::windows::{exponents_of, WINDOW_ENDS};
use crate::analysis::{Dataset, DatasetResult, Estimate};
use crate::analyze::AnalysisOutput;
use std::fmt::Write as _;

/// The paper's value and standard error of an exponent (Wittel et al., PRL 93, 035504, 2004).
pub fn paper(kind: &str, name: &str) -> Option<(f64, f64)> {
    match (kind, name) {
        ("impact", "alpha") => Some((0.66, 0.02)),
        ("impact", "beta") => Some((0.5, 0.02)),
        (_, "gamma_above" | "gamma_below") => Some((0.8, 0.02)),
        ("impact", "tau_collapse" | "tau_cutoff" | "tau") => Some((1.35, 0.03)),
        ("pressure", "tau_collapse" | "tau_cutoff" | "tau") => Some((1.55, 0.03)),
        (_, "delta" | "delta_per_fragment" | "delta_per_realization") => Some((1.6, 0.03)),
        _ => None,
    }
}

/// `yes`/`NO` for |value - paper| <= 2 sqrt(err^2 + paper_err^2), with the distance in
/// combined errors.
pub fn two_se_check(e: &Estimate, (p, pe): (f64, f64)) -> String {
    let combined = (e.err.powi(2) + pe.powi(2)).sqrt();
    if !(combined.is_finite() && e.value.is_finite()) {
        return "— (no error)".into();
    }
    let z = (e.value - p).abs() / combined;
    format!("{} ({z:.1} SE)", if z <= 2.0 { "yes" } else { "NO" })
}

fn pm(e: &Estimate) -> String {
    if e.err.is_finite() {
        format!("{:.3} ± {:.3}", e.value, e.err)
    } else {
        format!("{:.3} (no error)", e.value)
    }
}

/// The table of every exponent against the paper.
pub fn paper_table(s: &mut String, out: &AnalysisOutput) {
    let _ = writeln!(
        s,
        "| kind (N) | quantity | this run ± SE | paper ± SE | within 2 combined SE |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for d in &out.datasets {
        let mut rows = exponents_of(d);
        for sc in &d.scaling {
            let norm = serde_json::to_value(sc.fit.normalisation).unwrap_or_default();
            let norm = norm.as_str().unwrap_or("");
            rows.insert(format!("delta_{norm}"), sc.delta.clone());
        }
        for (name, e) in &rows {
            let Some(p) = paper(&d.kind, name) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {} ({}) | {name} | {} | {:.2} ± {:.2} | {} |",
                d.kind,
                d.n_nodes,
                pm(e),
                p.0,
                p.1,
                two_se_check(e, p)
            );
        }
        if let Some(diff) = &d.tau_difference {
            let _ = writeln!(
                s,
                "| {} ({}) | tau_collapse − tau_cutoff | {} | 0 | {} |",
                d.kind,
                d.n_nodes,
                pm(diff),
                two_se_check(diff, (0.0, 0.0))
            );
        }
    }
}

/// How each exponent moves with the upper end of the fit window.
pub fn window_table(s: &mut String, out: &AnalysisOutput) {
    let names = [
        "alpha",
        "beta",
        "gamma_above",
        "gamma_below",
        "tau_collapse",
        "tau_cutoff",
        "delta",
    ];
    let ends: Vec<String> = WINDOW_ENDS.iter().map(|t| format!("t ≤ {t}")).collect();
    let _ = writeln!(s, "| kind (N) | quantity | {} |", ends.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(ends.len()));
    for (d, rows) in out.datasets.iter().zip(&out.window_tables) {
        let cell = |e: Option<&Estimate>| e.map_or("—".to_string(), pm);
        let xc: Vec<String> = rows.iter().map(|r| cell(r.x_c.as_ref())).collect();
        let _ = writeln!(
            s,
            "| {} ({}) | x_c | {} |",
            d.kind,
            d.n_nodes,
            xc.join(" | ")
        );
        for name in names {
            let cells: Vec<String> = rows.iter().map(|r| cell(r.exponents.get(name))).collect();
            if cells.iter().all(|c| c == "—") {
                continue;
            }
            let _ = writeln!(
                s,
                "| {} ({}) | {name} | {} |",
                d.kind,
                d.n_nodes,
                cells.join(" | ")
            );
        }
    }
}

/// Means over the realizations at the broken load nearest x_c ([`critical_load`]) of the sweep
/// file's crack columns.
pub fn crack_table(s: &mut String, results: &[(Dataset, DatasetResult)]) {
    let _ = writeln!(s, "| kind (N) | broken load nearest x_c | runs | broken fraction | boundary fraction | crack clusters | time to half / 90 % of breaks (R/c) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (ds, r) in results {
        let Some(x) = &r.x_c else {
            continue;
        };
        let Some(li) = critical_load(&r.curves, x.value) else {
            continue;
        };
        let runs: Vec<_> = ds.cell[li].iter().flatten().map(|&i| &ds.runs[i]).collect();
        let mean = |f: &dyn Fn(&crate::sweep_file::SweepRun) -> f64| {
            let v: Vec<f64> = runs
                .iter()
                .map(|r| f(r))
                .filter(|v| v.is_finite())
                .collect();
            match v.len() {
                0 => f64::NAN,
                n => v.iter().sum::<f64>() / n as f64,
            }
        };
        let _ = writeln!(
            s,
            "| {} ({}) | {} | {} | {:.3} | {:.3} | {:.1} | {:.2} / {:.2} |",
            ds.kind,
            ds.n_nodes,
            ds.loads[li],
            runs.len(),
            mean(&|r| r.cracks.broken_fraction),
            mean(&|r| r.cracks.boundary_fraction),
            mean(&|r| r.cracks.clusters),
            mean(&|r| r.cracks.time_to_half),
            mean(&|r| r.cracks.time_to_90)
        );
    }
}

/// CPU time of the runs of each dataset.
pub fn cpu_table(s: &mut String, results: &[(Dataset, DatasetResult)]) {
    let _ = writeln!(s, "| kind (N) | runs | CPU time (s) | CPU per run (s) |");
    let _ = writeln!(s, "|---|---|---|---|");
    for (ds, _) in results {
        let cpu: Vec<f64> = ds
            .runs
            .iter()
            .map(|r| r.cpu_s)
            .filter(|c| c.is_finite())
            .collect();
        let total: f64 = cpu.iter().sum();
        let _ = writeln!(
            s,
            "| {} ({}) | {} | {:.0} | {:.1} |",
            ds.kind,
            ds.n_nodes,
            ds.runs.len(),
            total,
            total / cpu.len().max(1) as f64
        );
    }
}

/// Mean M_max/M_tot below which a load counts as broken for [`critical_load`].
const BROKEN: f64 = 0.9;

/// The load whose cracks and Figure 3 picture stand for the critical point x: the one of
/// `curves` nearest x where the mean M_max/M_tot is below 0.9. At a jump the load nearest x may
/// lie just below it, on an intact shell with nothing to show (N = 4 x 10^4 under pressure:
/// x_c = 0.139, intact at 0.14, shattered from 0.16).
pub fn critical_load(curves: &Curves, x: f64) -> Option<usize> {
    let loads = &curves.loads;
    (0..loads.len())
        .filter(|&i| curves.m_max[i].0 < BROKEN)
        .min_by(|&a, &b| (loads[a] - x).abs().total_cmp(&(loads[b] - x).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(value: f64, err: f64) -> Estimate {
        Estimate {
            value,
            err,
            n_boot: 10,
        }
    }

    #[test]
    fn the_two_se_check_uses_both_errors() {
        // 0.70 vs 0.66: distance 0.04, combined error sqrt(0.03^2 + 0.02^2) = 0.036.
        assert_eq!(two_se_check(&e(0.70, 0.03), (0.66, 0.02)), "yes (1.1 SE)");
        assert_eq!(two_se_check(&e(0.80, 0.03), (0.66, 0.02)), "NO (3.9 SE)");
        assert!(two_se_check(&e(0.8, f64::NAN), (0.66, 0.02)).starts_with("—"));
        assert_eq!(paper("impact", "alpha"), Some((0.66, 0.02)));
        assert_eq!(paper("pressure", "tau_cutoff"), Some((1.55, 0.03)));
    }

    #[test]
    fn the_critical_load_is_a_broken_one() {
        let curves = |m_max: [f64; 4]| Curves {
            loads: vec![0.12, 0.14, 0.16, 0.17],
            realizations: vec![2.0; 4],
            m_max: m_max.iter().map(|&m| (m, 0.0)).collect(),
            mbar: vec![(0.0, 0.0); 4],
            n_fragments: vec![(1.0, 0.0); 4],
        };
        // A jump between 0.14 and 0.16 with x_c fitted just below 0.14.
        assert_eq!(
            critical_load(&curves([1.0, 1.0, 0.05, 0.04]), 0.139),
            Some(2)
        );
        // A continuous fall: the nearest load, broken or partly broken.
        assert_eq!(critical_load(&curves([1.0, 0.6, 0.3, 0.2]), 0.139), Some(1));
        assert_eq!(critical_load(&curves([1.0; 4]), 0.139), None);
    }
}

#[cfg(test)]
#[path = "referee_tests.rs"]
mod synthetic;
