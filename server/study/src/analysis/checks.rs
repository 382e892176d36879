//! The qualitative facts of the paper as pass/fail checks on an analysed dataset.

use crate::analysis::dataset::{Curves, Dataset};
use crate::analysis::result::{Check, DatasetResult};
use crate::analysis::transition::Fall;
use crate::loads::analysed_like_impact;

/// The qualitative facts of the paper as pass/fail checks.
pub fn checks(ds: &Dataset, result: &DatasetResult) -> Vec<Check> {
    let curves = &result.curves;
    let fall = Fall::new(curves, &ds.m_max_table());
    let mut out = Vec::new();
    if analysed_like_impact(&result.kind) {
        out.push(mbar_peak_check(&result.kind, curves));
        out.push(Check {
            name: format!("{}: M_max/M_tot falls continuously", result.kind),
            passed: fall.continuous(),
            detail: fall.describe(),
        });
    } else {
        let intact = ds.runs.iter().filter(|r| r.m_max >= 0.9).count();
        let shattered = ds.runs.iter().filter(|r| r.m_max <= 0.1).count();
        out.push(Check {
            name: "pressure: M_max/M_tot jumps".into(),
            passed: intact > 0 && shattered > 0 && fall.abrupt(),
            detail: format!(
                "{intact} runs with M_max/M_tot >= 0.9, {shattered} with <= 0.1; {}",
                fall.describe()
            ),
        });
    }
    let tau = result.tau.first();
    out.push(Check {
        name: format!(
            "{}: F(m) is a power law over at least one decade",
            result.kind
        ),
        passed: tau.is_some_and(|(t, _)| t.decades >= 1.0 && t.r2 >= 0.9 && t.tau > 0.0),
        detail: match tau {
            Some((t, _)) => format!(
                "at load {}: tau = {:.3}, R^2 = {:.3} over {:.2} decades ({} bins)",
                t.load, t.tau, t.r2, t.decades, t.n_bins
            ),
            None => "no F(m) fit (no masses or no critical point)".into(),
        },
    });
    out
}

/// Impact (and plate): Mbar/M_tot peaks inside the load range, well above both ends.
fn mbar_peak_check(kind: &str, curves: &Curves) -> Check {
    let mbar = &curves.mbar;
    let n = curves.loads.len();
    let peak = (0..n).max_by(|&a, &b| mbar[a].0.total_cmp(&mbar[b].0));
    let (passed, detail) = match peak {
        Some(p) if n >= 3 => {
            let ends = mbar[0].0.max(mbar[n - 1].0);
            (
                p > 0 && p < n - 1 && mbar[p].0 > 1.5 * ends,
                format!(
                    "Mbar/M_tot peaks at load {} (index {p} of {n}) with {:.3e}; ends {:.3e}, {:.3e} (need an interior peak > 1.5x both ends)",
                    curves.loads[p], mbar[p].0, mbar[0].0, mbar[n - 1].0
                ),
            )
        }
        _ => (false, "fewer than 3 loads".into()),
    };
    Check {
        name: format!("{kind}: Mbar has an interior maximum"),
        passed,
        detail,
    }
}
