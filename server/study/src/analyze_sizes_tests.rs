//! The whole analysis of a sweep with two sizes, made from known scaling forms: it finds
//! gamma/nu from the peaks of Mbar, tests the load with 60 realizations for two populations
//! (there are two) and draws the finite-size figures.

use crate::analysis::Options;
use crate::analyze::{run_analysis, AnalysisSpec};
use crate::stats::SplitMix;
use std::fmt::Write;

const X_C: f64 = 0.165;
const GAMMA_OVER_NU: f64 = 1.6;

/// A row per (load, seed) at two sizes; at load 0.165 of N = 10^4, 60 seeds of which a third
/// held (M_max/M_tot near 0.75) and the rest shattered (near 0.4).
fn sweep() -> String {
    let mut rng = SplitMix(99);
    let mut csv = String::from("kind,load,seed,n_nodes,m_max_over_m_tot,mbar_over_m_tot,n_fragments,stop_reason,damping,cpu_s,broken_fraction,boundary_fraction,crack_clusters,time_to_half,time_to_90\n");
    for n in [10_000usize, 40_000] {
        let l = (n as f64).sqrt();
        for k in 0..13 {
            let load = crate::loads::round_load(0.135 + 0.005 * k as f64);
            let u = (load - X_C) * l.powf(1.0 / 1.5);
            let seeds = if n == 10_000 && k == 6 { 60 } else { 8 };
            for seed in 1..=seeds {
                let noise = 0.02 * rng.normal();
                let m_max = if seeds == 60 {
                    (if seed % 3 == 0 { 0.75 } else { 0.4 }) + noise
                } else {
                    0.5 * (1.0 - (u / 0.5).tanh()) + noise
                };
                // Mbar in node masses peaks at x_c with a height growing as L^(gamma/nu).
                let peak = 2.0 * l.powf(GAMMA_OVER_NU) * (-(u * u)).exp();
                let mbar = peak * (1.0 + 0.02 * rng.normal()) / n as f64;
                let _ = writeln!(
                    csv,
                    "impact,{load},{seed},{n},{m_max},{mbar},50,relaxed,0.1,2.5,0.2,0.7,30,1.0,3.0"
                );
            }
        }
    }
    csv
}

#[test]
fn two_sizes_give_the_finite_size_analysis_and_its_figures() {
    let dir = std::env::temp_dir().join(format!("shellfrag-sizes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("impact.csv");
    std::fs::write(&input, sweep()).unwrap();
    let spec = AnalysisSpec {
        inputs: vec![input],
        out: dir.join("analysis"),
        options: Options {
            bootstrap: 40,
            ..Options::default()
        },
    };
    let (out, _) = run_analysis(&spec).unwrap();
    assert_eq!(out.across_sizes.len(), 1);
    let a = &out.across_sizes[0];
    assert_eq!(a.sizes, vec![10_000, 40_000]);
    let g = a.gamma_over_nu.as_ref().unwrap();
    // The peaks' 2 % noise over a factor 2 in L, and the load grid's sampling of the peak.
    assert!((g.value - GAMMA_OVER_NU).abs() < 0.1, "{g:?}");
    assert!(g.err > 0.0 && g.err < 0.1, "{g:?}");
    // Each size's own transition point; with two sizes no drift fit.
    let pc = &a.pseudo_critical;
    assert_eq!(pc.points.len(), 2, "{pc:?}");
    for p in &pc.points {
        let x_half = p.x_half.as_ref().unwrap();
        assert!(
            (x_half.value - X_C).abs() < 0.005 && x_half.err > 0.0,
            "{p:?}"
        );
    }
    assert!(pc.shift_fits.is_empty() && pc.width_fit.is_none(), "{pc:?}");
    assert_eq!(out.bimodality.len(), 1, "{:?}", out.bimodality);
    let b = &out.bimodality[0];
    assert_eq!((b.n_nodes, b.realizations), (10_000, 60));
    assert!(
        (b.upper.weight - 1.0 / 3.0).abs() < 0.05 && b.p_value < 0.05,
        "{b:?}"
    );
    for figure in ["finite_size_scaling_impact.svg", "m_max_histograms.svg"] {
        let svg = std::fs::read_to_string(dir.join("analysis/figures").join(figure)).unwrap();
        assert!(svg.contains("N = 40000") || svg.contains("LR"), "{figure}");
        assert!(out.figures.contains(&format!("figures/{figure}")));
    }
    let scaling =
        std::fs::read_to_string(dir.join("analysis/figures/finite_size_scaling_impact.svg"))
            .unwrap();
    assert!(scaling.contains("pseudo-critical loads") && scaling.contains("x_half"));
    let json = std::fs::read_to_string(dir.join("analysis/analysis.json")).unwrap();
    assert!(json.contains("\"across_sizes\"") && json.contains("\"bimodality\""));
    assert!(json.contains("\"pseudo_critical\"") && json.contains("\"x_half\""));
    let _ = std::fs::remove_dir_all(&dir);
}
