//! The network's own wave speeds (see `sim_core::wave_measure`): the P and S pulses' speeds,
//! the membrane's Lamé constants, Poisson ratio and Rayleigh speed in units of c, and the
//! breathing mode's check of lambda + mu, for the configurations given as JSON files (default:
//! the paper's beams and the spring model).
//!
//! `cargo run --release -p sim-core --example wave_speeds -- configs/paper-impact.json configs/springs.json`

use sim_core::wave_measure::measure;
use sim_core::RunConfig;

fn main() {
    let mut files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        files = vec![
            "configs/paper-impact.json".into(),
            "configs/springs.json".into(),
        ];
    }
    for f in files {
        let cfg = std::fs::read_to_string(&f)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<RunConfig>(&t).map_err(|e| e.to_string()));
        let m = cfg.map(|cfg| (cfg.nodes, measure(&cfg)));
        match m {
            Ok((n, Ok(m))) => println!(
                "{f}: N = {n}: c_L = {:.4} c, c_S = {:.4} c, c_R = {:.4} c, nu = {:.4}, lambda = {:.4} E h, mu = {:.4} E h; breathing period {:.4} R/c: lambda + mu = {:.4} E h (pulses: {:.4})",
                m.speeds.longitudinal, m.speeds.shear, m.speeds.rayleigh, m.speeds.poisson_ratio,
                m.lambda, m.mu, m.breathing_period, m.breathing_lambda_plus_mu, m.lambda + m.mu
            ),
            Ok((_, Err(e))) => println!("{f}: {e}"),
            Err(e) => println!("{f}: {e}"),
        }
    }
}
