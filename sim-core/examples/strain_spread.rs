//! The bond-strain spread of a shell under a static pressure, for a given config (the
//! cross-section rules and pressure splits of docs/model-variants.md):
//! `cargo run --release -p sim-core --example strain_spread -- '{"nodes":10000,"cross_section":"equal"}'`
//! prints the mean strain against the membrane value P R / (2 E h), the standard deviation over
//! the mean, and the largest strain over the mean. The pressure is 1e-4 of eps_c's, the shell
//! critically damped, and the spread read after 60 R/c.
use sim_core::config::{Loading, RunConfig};
use sim_core::Simulation;

fn main() {
    let text = std::env::args().nth(1).unwrap_or_else(|| "{}".into());
    let mut cfg = RunConfig::from_json(&text).expect("config");
    let target = 1e-4;
    let p = 2.0 * cfg.young * cfg.thickness * target / cfg.radius;
    let split = match cfg.loading {
        Loading::Pressure { pressure_split, .. } => pressure_split,
        _ => Default::default(),
    };
    cfg.loading = Loading::Pressure {
        pressure: Some(p),
        pressure_ratio: None,
        pressure_split: split,
        vent: false,
        leak_speed: 0.0,
        escape_fraction: None,
    };
    cfg.damping = 1.0;
    cfg.rotational_damping = 1.0;
    let mut sim = Simulation::new(&cfg).expect("setup");
    let steps = (60.0 * cfg.natural_units().transit_time / sim.dt) as usize;
    for _ in 0..steps {
        sim.advance(false);
    }
    let x = sim.positions();
    let eps: Vec<f64> = sim
        .mesh()
        .bonds
        .iter()
        .zip(&sim.model.rest_length)
        .map(|(&[i, j], &l0)| {
            let (a, b) = (x[i as usize], x[j as usize]);
            let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            l / l0 - 1.0
        })
        .collect();
    let mean = eps.iter().sum::<f64>() / eps.len() as f64;
    let sd = (eps.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / eps.len() as f64).sqrt();
    let max = eps.iter().cloned().fold(f64::MIN, f64::max);
    println!(
        "mean/membrane {:.4}  sd/mean {:.4}  max/mean {:.3}",
        mean / target,
        sd / mean,
        max / mean
    );
}
