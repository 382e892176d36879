//! The analysis and the report's tables on a synthetic impact sweep whose laws are the paper's:
//! M_max/M_tot = 0.05 t^-0.66 above x_c = 1.5 and 1.2 t^0.5 below, Mbar/M_tot = 5e-4 t^-0.8 on
//! both sides (5 % noise per run), fragment masses s^-1.35 exp(-s/s*) (node masses). The fits
//! must find them within their bootstrap errors, and the table must say so.

use super::*;
use crate::analysis::Options;
use crate::analyze::{run_analysis, AnalysisSpec};
use crate::stats::SplitMix;
use std::path::PathBuf;

const N: usize = 20_000;
const X_C: f64 = 1.5;
const TAU: f64 = 1.35;

fn uniform(rng: &mut SplitMix) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

fn gauss(rng: &mut SplitMix) -> f64 {
    let (u, v) = (uniform(rng), uniform(rng));
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// A mass s >= 1 from s^-TAU exp(-s/s_star).
fn draw(rng: &mut SplitMix, s_star: f64) -> f64 {
    loop {
        let s = uniform(rng).powf(-1.0 / (TAU - 1.0));
        if uniform(rng) < (-s / s_star).exp() {
            return s;
        }
    }
}

/// Writes the sweep (a CSV with the columns the analysis reads, and its masses file).
fn write_sweep(dir: &std::path::Path) -> PathBuf {
    let mut rng = SplitMix(2024);
    let mut csv = String::from("kind,load,seed,n_nodes,m_max_over_m_tot,mbar_over_m_tot,n_fragments,stop_reason,damping,cpu_s,broken_fraction,boundary_fraction,crack_clusters,time_to_half,time_to_90\n");
    let mut masses = String::new();
    for i in 0..25 {
        let load = crate::loads::round_load(1.0 + 0.05 * i as f64);
        let t = ((load - X_C) / X_C).abs();
        for seed in 1..=8u64 {
            let noise = (0.05 * gauss(&mut rng)).exp();
            let m_max = match load > X_C {
                true => 0.05 * t.powf(-0.66),
                false => 1.2 * t.powf(0.5),
            };
            let m_max = (m_max * noise).min(0.95);
            let mbar = (5e-4 * t.max(1e-3).powf(-0.8)).min(0.05) * (0.05 * gauss(&mut rng)).exp();
            // For TAU = 1.35, Mbar = M2/M1 is about (2 - TAU) s*.
            let s_star = mbar * N as f64 / (2.0 - TAU);
            let mut m: Vec<f64> = (0..800)
                .map(|_| draw(&mut rng, s_star) / N as f64)
                .collect();
            m.push(m_max);
            m.sort_by(|a, b| b.total_cmp(a));
            let _ = writeln!(
                csv,
                "impact,{load},{seed},{N},{m_max},{mbar},{},relaxed,0.1,2.5,0.2,0.7,30,1.0,3.0",
                m.len()
            );
            let line = serde_json::json!({"load": load, "seed": seed, "n_nodes": N, "masses": m});
            let _ = writeln!(masses, "{line}");
        }
    }
    let path = dir.join("impact.csv");
    std::fs::write(&path, csv).unwrap();
    std::fs::write(crate::sweep_file::masses_path(&path), masses).unwrap();
    path
}

#[test]
fn a_sweep_with_the_papers_laws_passes_the_papers_table() {
    let dir = std::env::temp_dir().join(format!("shellfrag-referee-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = write_sweep(&dir);
    let spec = AnalysisSpec {
        inputs: vec![csv],
        out: dir.join("analysis"),
        options: Options {
            bootstrap: 100,
            ..Options::default()
        },
    };
    let (out, results) = run_analysis(&spec).unwrap();
    // A CSV without a sweep record is analysed, with a warning.
    assert_eq!(out.warnings.len(), 1, "{:?}", out.warnings);
    let d = &out.datasets[0];
    let x_c = d.x_c.as_ref().unwrap();
    assert!(
        (x_c.value - X_C).abs() < 2.0 * x_c.err + 0.01,
        "x_c = {x_c:?}"
    );
    // The errors are those of 8 realizations with 5 % noise, not so large that any value passes.
    for (name, e) in &d.exponents {
        assert!(e.err > 0.0 && e.err < 0.1, "{name}: {e:?}");
    }
    let cutoff = &d.tau_cutoff[0].1;
    assert!(cutoff.err > 0.0 && cutoff.err < 0.05, "{cutoff:?}");
    let mut table = String::new();
    paper_table(&mut table, &out);
    eprintln!("{table}");
    for name in ["alpha", "beta", "gamma_above", "gamma_below", "tau_cutoff"] {
        let row = table
            .lines()
            .find(|l| l.contains(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row {name} in\n{table}"));
        assert!(row.contains("| yes ("), "{name}: {row}\n{table}");
    }
    let mut windows = String::new();
    window_table(&mut windows, &out);
    assert!(
        windows.contains("| t ≤ 0.1 | t ≤ 0.2 | t ≤ 0.3 | t ≤ 0.5 |"),
        "{windows}"
    );
    assert!(windows.contains("| impact (20000) | alpha |"), "{windows}");
    let mut cracks = String::new();
    crack_table(&mut cracks, &results);
    assert!(
        cracks.contains("| impact (20000) | 1.5 | 8 | 0.200 | 0.700 | 30.0 | 1.00 / 3.00 |"),
        "{cracks}"
    );
    let mut cpu = String::new();
    cpu_table(&mut cpu, &results);
    assert!(
        cpu.contains("| impact (20000) | 200 | 500 | 2.5 |"),
        "{cpu}"
    );
}
