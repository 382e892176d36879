//! Runs one simulation from a JSON config and writes its Figure 3 picture and its summary:
//! `cargo run --release -p sim-core --example figure3 -- '{"nodes":10000}' out.svg`
//! (the summary goes to stdout as JSON).
use sim_core::figure3::Figure3;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = sim_core::RunConfig::from_json(args.get(1).map_or("{}", |s| s)).expect("config");
    let out = args.get(2).cloned().unwrap_or_else(|| "figure3.svg".into());
    let mut sim = sim_core::Simulation::new(&cfg).expect("setup");
    let mut s = sim.run(&mut [], &Default::default());
    let broken: Vec<u32> = sim.broken_log().iter().map(|b| b.bond).collect();
    let labels = sim.fragment_ids().to_vec();
    let caption = format!(
        "{:?}: {} fragments, M_max/M_tot {:.3}, broken {:.3}, on boundaries {:.2}",
        cfg.loading,
        s.n_fragments,
        s.m_max_over_m_tot,
        s.cracks.broken_fraction,
        s.cracks.boundary_fraction
    );
    let svg = Figure3 {
        mesh: sim.mesh(),
        labels: &labels,
        broken: &broken,
        caption: &caption,
    }
    .svg();
    std::fs::write(&out, svg).expect("write the picture");
    s.fragment_masses.truncate(5);
    println!("{}", serde_json::to_string(&s).expect("serialisable"));
}
