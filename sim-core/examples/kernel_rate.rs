//! Time-step throughput of one scene, without the server crate (for quick A/B builds of the
//! kernel): `cargo run --release -p sim-core --example kernel_rate -- '{"nodes":100000}' 300 3`
//! prints intact bonds x steps per second (best of the repeats) on one thread. Optional: the
//! thread count, then `diag` for diagnostics (energies) at every step. It also prints the rate
//! per CPU second of the process (from /proc/self/stat, where available), which a busy machine
//! disturbs less than the wall-clock rate.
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
        let mut best_cpu = 0.0f64;
        for _ in 0..repeat {
            sim = sim_core::Simulation::with_mesh(mesh.clone(), &cfg).expect("setup");
            let t0 = Instant::now();
            let c0 = cpu_seconds();
            let mut bond_steps = 0u64;
            for _ in 0..steps {
                bond_steps += sim.intact_bonds() as u64;
                sim.advance(diag);
            }
            best = best.max(bond_steps as f64 / t0.elapsed().as_secs_f64());
            if let (Some(c0), Some(c1)) = (c0, cpu_seconds()) {
                best_cpu = best_cpu.max(bond_steps as f64 / (c1 - c0));
            }
        }
        let x = sim.positions();
        let check: f64 = x.iter().map(|p| p[0] + 2.0 * p[1] + 3.0 * p[2]).sum();
        println!("{best:.4e} bond-updates/s  {best_cpu:.4e} per CPU s  check {check:.17e}");
    });
}

/// User + system CPU time of this process (s), from /proc/self/stat (Linux; 100 ticks/s).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name's closing parenthesis; utime and stime are the 12th
    // and 13th of them.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
