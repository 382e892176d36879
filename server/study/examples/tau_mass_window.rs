//! How tau depends on the mass window of its fit: reads sweep files (a `reproduce` or `sweep`
//! output, with their `.masses.jsonl`), and at every broken load of every size fits
//! F(m) ~ m^-tau in windows fixed in node masses (the same for every N), with bootstrap errors
//! over the realizations. The report's own fit runs from 2 node masses up to Mbar, a window that
//! moves with N and the load; fixed windows tell a change of F(m)'s shape from a change of the
//! window.
//!
//! `cargo run --release -p shellfrag-study --example tau_mass_window -- KIND WINDOWS [--figure
//! FILE.svg N:LOAD,...] CSV...` e.g. `impact 2-20,20-200,200-2000,2-2000 out/sweeps/impact_N*.csv`
//! (windows in node masses M_tot / N, as `lo-hi`). Prints one markdown table row per size and
//! load whose mean M_max/M_tot is below 0.95: M_max/M_tot, Mbar in node masses, then tau +- its
//! error (bins, R^2) per window. `--figure` also draws F(m) s^TAU_GUIDE against s = m in node
//! masses at the given sizes and loads: a power law of exponent 1.35 is a level line there, a
//! steeper (shallower) part falls (rises).
use shellfrag_study::analysis::dataset::datasets;
use shellfrag_study::analysis::mass_distribution::fit_tau_between;
use shellfrag_study::analysis::Dataset;
use shellfrag_study::analysis::Options;
use shellfrag_study::stats::{std_dev, SplitMix};
use shellfrag_study::svg::{render, Panel, Series, Style};
use shellfrag_study::sweep_file::read_runs;
use std::path::PathBuf;

/// The exponent the figure compensates with: the paper's impact tau.
const TAU_GUIDE: f64 = 1.35;

/// `N:LOAD,N:LOAD,...`
fn parse_at(spec: &str) -> Vec<(usize, f64)> {
    spec.split(',')
        .map(|p| {
            let (n, load) = p.split_once(':').expect("--figure: N:LOAD,...");
            (
                n.parse().expect("N: an integer"),
                load.parse().expect("LOAD: a number"),
            )
        })
        .collect()
}

/// The figure: one curve of F(m) s^TAU_GUIDE per (N, load), s in node masses, all seeds.
fn figure(sets: &[Dataset], at: &[(usize, f64)]) -> String {
    let mut panel = Panel {
        title: format!("F(m) s^{TAU_GUIDE}: level where tau = {TAU_GUIDE}"),
        xlabel: "s = m in node masses M_tot / N".into(),
        ylabel: format!("F(m) s^{TAU_GUIDE} (per realization)"),
        logx: true,
        logy: true,
        series: Vec::new(),
    };
    for (color, &(n, load)) in at.iter().enumerate() {
        let found = sets.iter().find_map(|d| {
            let i = d.loads.iter().position(|&x| (x - load).abs() < 1e-9)?;
            (d.n_nodes == n).then_some((d, i))
        });
        let Some((ds, i)) = found else {
            panic!("--figure: no runs at N = {n}, load {load}");
        };
        let ones = vec![1.0; ds.seeds.len()];
        let nodes = n as f64;
        let points: Vec<(f64, f64)> = ds
            .mass_density(i, &ones)
            .into_iter()
            .filter(|(m, f, _)| *f > 0.0 && m * nodes >= 1.0)
            .map(|(m, f, _)| {
                let s = m * nodes;
                // Per unit s: F / N.
                (s, f / nodes * s.powf(TAU_GUIDE))
            })
            .collect();
        panel.series.push(Series::new(
            format!("N = {n}, load {load}"),
            points,
            Style::LineMarkers,
            color,
        ));
    }
    render(&[panel], 1)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 4 {
        eprintln!("usage: tau_mass_window KIND WINDOWS CSV... (see the file's header)");
        std::process::exit(2);
    }
    let kind = &a[1];
    let windows: Vec<(f64, f64)> = a[2]
        .split(',')
        .map(|w| {
            let (lo, hi) = w.split_once('-').expect("WINDOWS: lo-hi,lo-hi,...");
            let (lo, hi) = (lo.parse().expect("a number"), hi.parse().expect("a number"));
            assert!(0.0 < lo && lo < hi, "WINDOWS: 0 < lo < hi, got {w}");
            (lo, hi)
        })
        .collect();
    let (figure_spec, first_csv) = if a[3] == "--figure" {
        assert!(a.len() > 6, "--figure FILE.svg N:LOAD,... then the CSVs");
        (Some((PathBuf::from(&a[4]), parse_at(&a[5]))), 6)
    } else {
        (None, 3)
    };
    let paths: Vec<PathBuf> = a[first_csv..].iter().map(PathBuf::from).collect();
    let runs = read_runs(&paths).unwrap_or_else(|e| panic!("{e}"));
    let opts = Options::default();
    let sets = datasets(&runs.runs, &opts);
    if let Some((file, at)) = &figure_spec {
        std::fs::write(file, figure(&sets, at)).expect("--figure: writing the file");
    }
    let head: Vec<String> = windows
        .iter()
        .map(|(lo, hi)| format!("tau in {lo}-{hi}"))
        .collect();
    println!(
        "| N | load | realizations | M_max/M_tot | Mbar (node masses) | {} |",
        head.join(" | ")
    );
    println!("|---|---|---|---|---|{}", "---|".repeat(windows.len()));
    for ds in sets.iter().filter(|d| &d.kind == kind) {
        let n_seeds = ds.seeds.len();
        let ones = vec![1.0; n_seeds];
        let curves = ds.curves(&ones);
        let node = 1.0 / ds.n_nodes as f64;
        let mut rng = SplitMix(opts.seed);
        let resamples: Vec<Vec<f64>> = (0..opts.bootstrap)
            .map(|_| rng.resample_weights(n_seeds))
            .collect();
        for (i, &load) in ds.loads.iter().enumerate() {
            if curves.m_max[i].0 >= 0.95 {
                continue;
            }
            let cells: Vec<String> = windows
                .iter()
                .map(|&(lo, hi)| {
                    let range = (lo * node, hi * node);
                    let Some(fit) = fit_tau_between(ds, i, &ones, range) else {
                        return "—".to_string();
                    };
                    let taus: Vec<f64> = resamples
                        .iter()
                        .map(|w| fit_tau_between(ds, i, w, range).map_or(f64::NAN, |f| f.tau))
                        .collect();
                    format!(
                        "{:.2} ± {:.2} ({}, {:.2})",
                        fit.tau,
                        std_dev(&taus),
                        fit.n_bins,
                        fit.r2
                    )
                })
                .collect();
            println!(
                "| {} | {load} | {} | {:.2} | {:.0} | {} |",
                ds.n_nodes,
                curves.realizations[i],
                curves.m_max[i].0,
                curves.mbar[i].0 / node,
                cells.join(" | ")
            );
        }
    }
}
