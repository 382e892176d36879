//! Runs one simulation from a JSON config given on the command line and prints the summary.
//! `cargo run --release -p sim-core --example run_json -- '{"nodes": 20000}'`

fn main() {
    let text = std::env::args().nth(1).unwrap_or_else(|| "{}".into());
    let cfg = match sim_core::RunConfig::from_json(&text) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let mut sim = sim_core::Simulation::new(&cfg).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let mut s = sim.run(&mut [], &Default::default());
    s.fragment_masses.truncate(5);
    println!("{}", serde_json::to_string(&s).expect("serialisable"));
}
