//! Figures of the finite-size analysis: the collapse of M_max/M_tot, the peak of Mbar against
//! L, the collapse of F(s), the local slopes of F(s) for every N, the pseudo-critical loads and
//! the transition's width against L, and the histograms of M_max/M_tot where a load has enough
//! realizations.

use crate::analysis::across_sizes::AcrossSizes;
use crate::analysis::bimodality::Bimodality;
use crate::analysis::dataset::Dataset;
use crate::analysis::pseudo_critical::{SizePseudoCritical, POINT_KINDS};
use crate::analysis::result::DatasetResult;
use crate::analysis::result::Estimate;
use crate::svg::{render, Panel, Series, Style};

/// The panels of the finite-size scaling of one kind (`pairs`: the analysed datasets, among
/// them its sizes).
pub fn scaling_figure(a: &AcrossSizes, pairs: &[(&Dataset, &DatasetResult)]) -> String {
    let mut panels: Vec<Panel> = [order_panel(a, pairs), peak_panel(a), mass_panel(a)]
        .into_iter()
        .flatten()
        .collect();
    panels.push(slope_panel(a));
    panels.extend(shift_panel(a));
    panels.extend(width_panel(a));
    render(&panels, 2)
}

/// M_max/M_tot of every size against the scaled load.
fn order_panel(a: &AcrossSizes, pairs: &[(&Dataset, &DatasetResult)]) -> Option<Panel> {
    let c = a.order_collapse.as_ref()?;
    let mut p = Panel {
        title: format!(
            "{}: x_c = {:.4}, nu = {:.2}, beta/nu = {:.2}",
            a.kind, c.x_c, c.nu, c.beta_over_nu
        ),
        xlabel: "(x - x_c) L^(1/nu)".into(),
        ylabel: "L^(beta/nu) M_max/M_tot".into(),
        ..Panel::default()
    };
    let results = a.sizes.iter().filter_map(|&n| {
        pairs
            .iter()
            .find(|p| p.0.kind == a.kind && p.0.n_nodes == n)
            .map(|p| p.1)
    });
    for (k, r) in results.enumerate() {
        let l = (r.n_nodes as f64).sqrt();
        let curves = &r.curves;
        let f = l.powf(c.beta_over_nu);
        let keep: Vec<usize> = (0..curves.loads.len())
            .filter(|&i| curves.loads[i] >= c.load_range.0 && curves.loads[i] <= c.load_range.1)
            .collect();
        let points = keep
            .iter()
            .map(|&i| {
                (
                    (curves.loads[i] - c.x_c) * l.powf(1.0 / c.nu),
                    f * curves.m_max[i].0,
                )
            })
            .collect();
        let err = keep.iter().map(|&i| f * curves.m_max[i].1).collect();
        p.series.push(
            Series::new(format!("N = {}", r.n_nodes), points, Style::LineMarkers, k).with_err(err),
        );
    }
    Some(p)
}

/// The peak of Mbar against L, with the fitted power.
fn peak_panel(a: &AcrossSizes) -> Option<Panel> {
    if a.peaks.is_empty() {
        return None;
    }
    let mut p = Panel {
        title: match &a.gamma_over_nu {
            Some(g) => format!("peak of Mbar: gamma/nu = {:.2} +- {:.2}", g.value, g.err),
            None => "peak of Mbar".into(),
        },
        xlabel: "L = sqrt(N)".into(),
        ylabel: "max over loads of Mbar (node masses)".into(),
        logx: true,
        logy: true,
        series: Vec::new(),
    };
    let pts = a
        .peaks
        .iter()
        .map(|q| ((q.n_nodes as f64).sqrt(), q.mbar_nodes))
        .collect();
    let err = a.peaks.iter().map(|q| q.err).collect();
    p.series
        .push(Series::new("peak +- s.e.", pts, Style::Markers, 0).with_err(err));
    if let (Some(g), Some(first)) = (&a.gamma_over_nu, a.peaks.first()) {
        let l0 = (first.n_nodes as f64).sqrt();
        let line = a
            .peaks
            .iter()
            .map(|q| {
                let l = (q.n_nodes as f64).sqrt();
                (l, first.mbar_nodes * (l / l0).powf(g.value))
            })
            .collect();
        p.series
            .push(Series::new("L^(gamma/nu)", line, Style::Dashed, 1));
    }
    Some(p)
}

/// F(s) of every size at its E_c, collapsed.
fn mass_panel(a: &AcrossSizes) -> Option<Panel> {
    let m = a.mass_collapse.as_ref()?;
    let mut p = Panel {
        title: format!("F(s) at E_c(N): tau = {:.2}, D = {:.2}", m.tau, m.d),
        xlabel: "s / N^D (s in node masses)".into(),
        ylabel: "s^tau F(s)".into(),
        logx: true,
        logy: true,
        series: Vec::new(),
    };
    for (k, d) in a.distributions.iter().enumerate() {
        let scale = (d.n_nodes as f64).powf(m.d);
        let pts = d
            .points
            .iter()
            .map(|q| (q.0 / scale, q.1 * q.0.powf(m.tau)))
            .collect();
        p.series.push(Series::new(
            format!("N = {} at {}", d.n_nodes, d.load),
            pts,
            Style::LineMarkers,
            k,
        ));
    }
    Some(p)
}

/// The local slopes of F(s) of every size.
fn slope_panel(a: &AcrossSizes) -> Panel {
    let mut p = Panel {
        title: format!("{}: local slope of F(s) next to x_c", a.kind),
        xlabel: "s (node masses)".into(),
        ylabel: "d ln F / d ln s".into(),
        logx: true,
        logy: false,
        series: Vec::new(),
    };
    for (k, l) in a.local_slopes.iter().enumerate() {
        let pts = l.points.iter().map(|q| (q.0, q.1)).collect();
        let err = l.points.iter().map(|q| q.2).collect();
        p.series.push(
            Series::new(format!("N = {}", l.n_nodes), pts, Style::LineMarkers, k).with_err(err),
        );
    }
    p
}

/// L from the smallest to twice the largest size, evenly in ln L: where a fitted drift is drawn
/// (beyond the data, to show where it heads).
fn fit_range(points: &[SizePseudoCritical]) -> Vec<f64> {
    let (lo, hi) = match (points.first(), points.last()) {
        (Some(a), Some(b)) => (a.linear_size.ln(), (2.0 * b.linear_size).ln()),
        _ => return Vec::new(),
    };
    (0..=30)
        .map(|k| (lo + (hi - lo) * k as f64 / 30.0).exp())
        .collect()
}

/// The points of one quantity against L, with their errors.
fn against_l(
    points: &[SizePseudoCritical],
    get: impl Fn(&SizePseudoCritical) -> Option<&Estimate>,
) -> (Vec<(f64, f64)>, Vec<f64>) {
    points
        .iter()
        .filter_map(|p| get(p).map(|e| ((p.linear_size, e.value), e.err)))
        .unzip()
}

/// Each size's pseudo-critical loads against L, with x_inf + a L^(-1/nu) where fitted (the
/// legend is narrow: x_inf labels the points, 1/nu the fitted curve).
fn shift_panel(a: &AcrossSizes) -> Option<Panel> {
    let pc = &a.pseudo_critical;
    let mut p = Panel {
        title: format!("{}: pseudo-critical loads, x_inf + a L^(-1/nu)", a.kind),
        xlabel: "L = sqrt(N)".into(),
        ylabel: "x_p(L)".into(),
        ..Panel::default()
    };
    for (k, kind) in POINT_KINDS.into_iter().enumerate() {
        let name = kind.name();
        let (pts, err) = against_l(&pc.points, |s| s.point(kind));
        if pts.is_empty() {
            continue;
        }
        let fit = pc.shift_fits.iter().find(|f| f.point == kind);
        let label = match fit {
            Some(f) if !f.on_grid_edge => {
                format!("{name} x_inf {:.2}+-{:.2}", f.x_inf.value, f.x_inf.err)
            }
            _ => name.to_string(),
        };
        p.series
            .push(Series::new(label, pts, Style::Markers, k).with_err(err));
        if let Some(f) = fit {
            let curve = fit_range(&pc.points)
                .into_iter()
                .map(|l| {
                    (
                        l,
                        f.x_inf.value + f.amplitude.value * l.powf(-f.inverse_nu.value),
                    )
                })
                .collect();
            let label = match f.on_grid_edge {
                true => "1/nu at scan edge".to_string(),
                false => format!("1/nu {:.2} +- {:.2}", f.inverse_nu.value, f.inverse_nu.err),
            };
            p.series.push(Series::new(label, curve, Style::Dashed, k));
        }
    }
    (!p.series.is_empty()).then_some(p)
}

/// Each size's transition width against L, with b L^(-1/nu) where fitted.
fn width_panel(a: &AcrossSizes) -> Option<Panel> {
    let pc = &a.pseudo_critical;
    let (pts, err) = against_l(&pc.points, |s| s.width.as_ref());
    if pts.is_empty() {
        return None;
    }
    let mut p = Panel {
        title: match &pc.width_fit {
            Some(w) => format!(
                "width 0.75 -> 0.25: 1/nu = {:.2} +- {:.2}",
                w.inverse_nu.value, w.inverse_nu.err
            ),
            None => "width of the fall of M_max/M_tot from 0.75 to 0.25".into(),
        },
        xlabel: "L = sqrt(N)".into(),
        ylabel: "w(L) (load)".into(),
        logx: true,
        logy: true,
        series: vec![Series::new("w +- s.e.", pts, Style::Markers, 0).with_err(err)],
    };
    if let Some(w) = &pc.width_fit {
        let line = fit_range(&pc.points)
            .into_iter()
            .map(|l| (l, w.amplitude.value * l.powf(-w.inverse_nu.value)))
            .collect();
        p.series
            .push(Series::new("b L^(-1/nu)", line, Style::Dashed, 1));
    }
    Some(p)
}

/// One panel per tested load: the histogram of M_max/M_tot, and the test's verdict.
pub fn histogram_figure(tests: &[Bimodality]) -> Option<String> {
    if tests.is_empty() {
        return None;
    }
    let panels: Vec<Panel> = tests
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let bins = b.histogram.len() as f64;
            // A step outline: each bin's count across its width.
            let mut pts = Vec::new();
            for (i, &c) in b.histogram.iter().enumerate() {
                pts.push((i as f64 / bins, c as f64));
                pts.push(((i + 1) as f64 / bins, c as f64));
            }
            Panel {
                title: format!(
                    "{} N = {}, load {}: {} runs, LR {:.1}, p = {:.3}",
                    b.kind, b.n_nodes, b.load, b.realizations, b.likelihood_ratio, b.p_value
                ),
                xlabel: "M_max/M_tot".into(),
                ylabel: "realizations".into(),
                logx: false,
                logy: false,
                series: vec![Series::new(
                    format!(
                        "{:.0} % at {:.2}, {:.0} % at {:.2}",
                        100.0 * b.lower.weight,
                        b.lower.mean,
                        100.0 * b.upper.weight,
                        b.upper.mean
                    ),
                    pts,
                    Style::Line,
                    k,
                )],
            }
        })
        .collect();
    Some(render(&panels, 2))
}
