//! The paper's figures from analysed datasets: Fig. 2 (F(m)), Fig. 4 (M_max/M_tot against the
//! load), Fig. 5 (log-log against |x - x_c| and the two collapses), and a finite-size figure.

use crate::analysis::critical::{branch_points, Side};
use crate::analysis::dataset::Dataset;
use crate::analysis::mass_distribution::collapse_points;
use crate::analysis::options::Options;
use crate::analysis::result::DatasetResult;
use crate::loads::analysed_like_impact;
use crate::svg::{render, Panel, Series, Style};

fn load_label(kind: &str) -> &'static str {
    if analysed_like_impact(kind) {
        "E0/E*"
    } else {
        "P0/P*"
    }
}

/// Axis label of a fragment quantity ("m_max" or "mbar").
fn quantity_label(q: &str) -> &'static str {
    if q == "m_max" {
        "M_max/M_tot"
    } else {
        "Mbar/M_tot"
    }
}

fn ones(ds: &Dataset) -> Vec<f64> {
    vec![1.0; ds.seeds.len()]
}

/// F(m) panels (Fig. 2): impact near E_c, pressure at the two loads in the ratio ~1.6.
pub fn fig2(pairs: &[(&Dataset, &DatasetResult)], opts: &Options) -> String {
    let mut panels = Vec::new();
    for (ds, r) in pairs {
        let w = ones(ds);
        let mut p = Panel {
            title: format!("F(m), {} (N = {})", ds.kind, ds.n_nodes),
            xlabel: "m / M_tot".into(),
            ylabel: "F(m)".into(),
            logx: true,
            logy: true,
            series: Vec::new(),
        };
        for (k, &li) in r.fm_loads.iter().enumerate() {
            let pts: Vec<(f64, f64)> = ds
                .mass_density(li, &w)
                .into_iter()
                .filter(|q| q.1 > 0.0)
                .map(|q| (q.0, q.1))
                .collect();
            p.series.push(Series::new(
                format!("{} = {}", load_label(&ds.kind), ds.loads[li]),
                pts,
                Style::LineMarkers,
                k,
            ));
            if let Some((t, _)) = r.tau.get(k) {
                let (a, b) = t.m_range;
                let line = vec![
                    (a, t.amplitude * a.powf(-t.tau)),
                    (b, t.amplitude * b.powf(-t.tau)),
                ];
                p.series.push(Series::new(
                    format!("fit tau = {:.2}", t.tau),
                    line,
                    Style::Dashed,
                    k + 4,
                ));
            }
        }
        let _ = opts;
        panels.push(p);
    }
    render(&panels, 2)
}

fn curve_series(r: &DatasetResult, q: &str, label: String, color: usize) -> Series {
    let c = &r.curves;
    let v = if q == "m_max" { &c.m_max } else { &c.mbar };
    Series::new(
        label,
        c.loads.iter().zip(v).map(|(x, m)| (*x, m.0)).collect(),
        Style::LineMarkers,
        color,
    )
    .with_err(v.iter().map(|m| m.1).collect())
}

/// M_max/M_tot and Mbar/M_tot against the load (Fig. 4), with x_c marked.
pub fn fig4(pairs: &[(&Dataset, &DatasetResult)]) -> String {
    let mut panels = Vec::new();
    for q in ["m_max", "mbar"] {
        for (ds, r) in pairs {
            let mut p = Panel {
                title: format!("{}, {} (N = {})", quantity_label(q), ds.kind, ds.n_nodes),
                xlabel: load_label(&ds.kind).into(),
                ylabel: quantity_label(q).into(),
                logx: false,
                logy: false,
                series: vec![curve_series(r, q, "mean +- s.e.".into(), 0)],
            };
            if let Some(xc) = &r.x_c {
                let v = if q == "m_max" {
                    &r.curves.m_max
                } else {
                    &r.curves.mbar
                };
                let top = v.iter().map(|m| m.0).fold(0.0, f64::max);
                p.series.push(Series::new(
                    format!("x_c = {:.3}", xc.value),
                    vec![(xc.value, 0.0), (xc.value, top)],
                    Style::Dashed,
                    1,
                ));
            }
            panels.push(p);
        }
    }
    render(&panels, pairs.len().max(1))
}

/// Log-log against |x - x_c| / x_c (Fig. 5 a, b) and the collapses (Fig. 5 c, d).
pub fn fig5(pairs: &[(&Dataset, &DatasetResult)], opts: &Options) -> String {
    let mut panels = Vec::new();
    for (ds, r) in pairs {
        let Some(cf) = &r.critical else { continue };
        let mut p = Panel {
            title: format!("{} (N = {}): x_c = {:.4}", ds.kind, ds.n_nodes, cf.x_c),
            xlabel: "|x - x_c| / x_c".into(),
            ylabel: "M_max/M_tot, Mbar/M_tot".into(),
            logx: true,
            logy: true,
            series: Vec::new(),
        };
        let mm: Vec<f64> = r.curves.m_max.iter().map(|v| v.0).collect();
        let mb: Vec<f64> = r.curves.mbar.iter().map(|v| v.0).collect();
        for (color, b) in cf.branches.iter().enumerate() {
            let y = if b.quantity == "m_max" { &mm } else { &mb };
            let w = if b.side == Side::Above {
                opts.window_above
            } else {
                opts.window_below
            };
            let all = branch_points(&r.curves.loads, y, cf.x_c, b.side, (1e-9, f64::INFINITY));
            let name = match (b.quantity, b.side) {
                ("m_max", Side::Above) => "M_max above",
                ("m_max", Side::Below) => "M_max below",
                ("mbar", Side::Above) => "Mbar above",
                _ => "Mbar below",
            };
            p.series.push(Series::new(name, all, Style::Markers, color));
            let (a, bb) = (b.t_range.0.max(w.0), b.t_range.1);
            p.series.push(Series::new(
                String::new(),
                vec![
                    (a, b.amplitude * a.powf(b.slope)),
                    (bb, b.amplitude * bb.powf(b.slope)),
                ],
                Style::Line,
                color,
            ));
        }
        panels.push(p);
    }
    for (ds, r) in pairs {
        let Some((c, _)) = &r.collapse else { continue };
        let w = ones(ds);
        let mut p = Panel {
            title: format!(
                "collapse, {} (N = {}): delta = {:.2}",
                ds.kind, ds.n_nodes, c.delta
            ),
            xlabel: "m / Mbar".into(),
            ylabel: "F(m) Mbar^delta".into(),
            logx: true,
            logy: true,
            series: Vec::new(),
        };
        for (k, &load) in c.loads.iter().enumerate() {
            let li = ds.loads.iter().position(|&l| l == load).expect("load");
            let mbar = r.curves.mbar[li].0;
            p.series.push(Series::new(
                if k < 8 {
                    format!("{} = {load}", load_label(&ds.kind))
                } else {
                    String::new()
                },
                collapse_points(ds, li, &w, mbar, c.delta, opts),
                Style::LineMarkers,
                k,
            ));
        }
        panels.push(p);
    }
    render(&panels, 2)
}

/// M_max/M_tot and Mbar/M_tot against the load for every N (finite-size check).
pub fn fig_sizes(pairs: &[(&Dataset, &DatasetResult)], kind: &str) -> Option<String> {
    let sel: Vec<&(&Dataset, &DatasetResult)> = pairs.iter().filter(|p| p.0.kind == kind).collect();
    if sel.len() < 2 {
        return None;
    }
    let mut panels = Vec::new();
    for q in ["m_max", "mbar"] {
        let mut p = Panel {
            title: format!("{kind}: finite-size check"),
            xlabel: load_label(kind).into(),
            ylabel: quantity_label(q).into(),
            logx: false,
            logy: false,
            series: Vec::new(),
        };
        for (k, (ds, r)) in sel.iter().enumerate() {
            p.series
                .push(curve_series(r, q, format!("N = {}", ds.n_nodes), k));
        }
        panels.push(p);
    }
    Some(render(&panels, 2))
}
