//! How tau depends on the mass window of its fit: reads sweep files (a `reproduce` or `sweep`
//! output, with their `.masses.jsonl`), and at every broken load of every size fits
//! F(m) ~ m^-tau in windows fixed in node masses (the same for every N), with bootstrap errors
//! over the realizations. The report's own fit runs from 2 node masses up to Mbar, a window that
//! moves with N and the load; fixed windows tell a change of F(m)'s shape from a change of the
//! window.
//!
//! `cargo run --release -p shellfrag-study --example tau_mass_window -- KIND WINDOWS CSV...`
//! e.g. `impact 2-20,20-200,200-2000,2-2000 out/sweeps/impact_N*.csv` (windows in node masses
//! M_tot / N, as `lo-hi`). Prints one markdown table row per size and load whose mean
//! M_max/M_tot is below 0.95: M_max/M_tot, Mbar in node masses, then tau +- its error (bins, R^2)
//! per window.
use shellfrag_study::analysis::dataset::datasets;
use shellfrag_study::analysis::mass_distribution::fit_tau_between;
use shellfrag_study::analysis::Options;
use shellfrag_study::stats::{std_dev, SplitMix};
use shellfrag_study::sweep_file::read_runs;
use std::path::PathBuf;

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
    let paths: Vec<PathBuf> = a[3..].iter().map(PathBuf::from).collect();
    let runs = read_runs(&paths).unwrap_or_else(|e| panic!("{e}"));
    let opts = Options::default();
    let head: Vec<String> = windows
        .iter()
        .map(|(lo, hi)| format!("tau in {lo}-{hi}"))
        .collect();
    println!(
        "| N | load | realizations | M_max/M_tot | Mbar (node masses) | {} |",
        head.join(" | ")
    );
    println!("|---|---|---|---|---|{}", "---|".repeat(windows.len()));
    for ds in datasets(&runs.runs, &opts)
        .iter()
        .filter(|d| &d.kind == kind)
    {
        let n_seeds = ds.seeds.len();
        let ones = vec![1.0; n_seeds];
        let curves = ds.curves(&ones);
        let node = 1.0 / ds.n_nodes as f64;
        let mut rng = SplitMix(opts.seed);
        let resamples: Vec<Vec<f64>> = (0..opts.bootstrap)
            .map(|_| {
                let mut w = vec![0.0; n_seeds];
                for _ in 0..n_seeds {
                    w[rng.below(n_seeds)] += 1.0;
                }
                w
            })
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
