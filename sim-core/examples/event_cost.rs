//! The cost of a run's crack events against the run's own: runs a config (JSON on the command
//! line) on one thread, then times `Simulation::crack_events` (the median of 5) and prints both.
//! `cargo run --release -p sim-core --example event_cost -- "$(cat configs/paper-impact.json)"`

use std::time::Instant;

fn main() {
    let text = std::env::args().nth(1).unwrap_or_else(|| "{}".into());
    let cfg = sim_core::RunConfig::from_json(&text).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .expect("one thread");
    let mut sim = sim_core::Simulation::new(&cfg).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let s = sim.run(&mut [], &Default::default());
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t0 = Instant::now();
            let events = sim.crack_events();
            std::hint::black_box(events.len());
            t0.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let events = sim.crack_events().len();
    println!(
        "N {} steps {} broken {} events {events}: run {:.3} s on 1 thread, crack_events {:.2} ms \
         (median of 5) = {:.3} % of the run",
        s.n_nodes,
        s.steps,
        s.broken_bonds,
        s.wall_s,
        1e3 * times[2],
        100.0 * times[2] / s.wall_s
    );
}
