//! Time-step throughput of one scene, without the server crate (for quick A/B builds of the
//! kernel): `cargo run --release -p sim-core --example kernel_rate -- '{"nodes":100000}' 300 3`
//! prints intact bonds x steps per second (best of the repeats) on one thread. Optional: the
//! thread count, then `diag` for diagnostics (energies) at every step.
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = args.get(1).cloned().unwrap_or_else(|| "{}".into());
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(300);
    let repeat: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    // "diag" as the fifth argument: every step a diagnostic step (energies), as when frames
    // are streamed at every step.
    let diag = args.get(5).is_some_and(|s| s == "diag");
    let cfg = sim_core::RunConfig::from_json(&text).expect("config");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut sim = sim_core::Simulation::new(&cfg).expect("setup");
        let mesh = Arc::new(sim.mesh().clone());
        let mut best = 0.0f64;
        for _ in 0..repeat {
            sim = sim_core::Simulation::with_mesh(mesh.clone(), &cfg).expect("setup");
            let t0 = Instant::now();
            let mut bond_steps = 0u64;
            for _ in 0..steps {
                bond_steps += sim.intact_bonds() as u64;
                sim.advance(diag);
            }
            best = best.max(bond_steps as f64 / t0.elapsed().as_secs_f64());
        }
        let x = sim.positions();
        let check: f64 = x.iter().map(|p| p[0] + 2.0 * p[1] + 3.0 * p[2]).sum();
        println!("{best:.4e} bond-updates/s  check {check:.17e}");
    });
}
