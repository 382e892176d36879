//! Runs one simulation from a JSON config and writes its Figure 3 picture and its summary:
//! `cargo run --release -p shellfrag-files --example figure3 -- '{"nodes":10000}' out.svg`
//! (the summary goes to stdout as JSON; `shellfrag run` writes the same picture as figure3.svg).

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = sim_core::RunConfig::from_json(args.get(1).map_or("{}", |s| s)).expect("config");
    let out = args.get(2).cloned().unwrap_or_else(|| "figure3.svg".into());
    let mut sim = sim_core::Simulation::new(&cfg).expect("setup");
    let mut s = sim.run(&mut [], &Default::default());
    let svg = shellfrag_files::figure3::run_picture(&mut sim, &s);
    std::fs::write(&out, svg).expect("write the picture");
    s.fragment_masses.truncate(5);
    println!("{}", serde_json::to_string(&s).expect("serialisable"));
}
