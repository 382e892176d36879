//! How F(m) and its exponent tau change with the time a run is stopped at: runs a config at
//! the given loads and seeds once each, rebuilds the fragments at every given time from the
//! run's log of broken bonds (a fragment at time t is a piece connected by the bonds intact at
//! t), and fits tau at each time with the analysis's own fit (`fit_tau`: from 2 node masses up
//! to Mbar, all seeds of a load together). It measures what a stop time does to tau, from one
//! run per seed instead of one run per stop time.
//!
//! `cargo run --release -p shellfrag-study --example tau_over_time -- CONFIG KIND LOADS SEEDS TIMES`
//! e.g. `configs/paper-pressure.json pressure 0.2,0.275 1,2,3,4 2,5,10,15,20,30` (times in R/c;
//! the load is put into the config as a sweep does: P0/P* or E0/E*, the base loading's other
//! fields kept). LOADS and TIMES take the sweep's forms (`a,b,c` or `a:b:n`). Prints one table
//! row per load and time.
use shellfrag_study::analysis::dataset::datasets;
use shellfrag_study::analysis::mass_distribution::fit_tau;
use shellfrag_study::analysis::Options;
use shellfrag_study::loads::{parse_loads, LoadKind};
use shellfrag_study::stop_time::fragments_over_time;
use shellfrag_study::sweep::run_config;
use shellfrag_study::sweep_file::SweepRun;
use sim_core::{RunConfig, Simulation};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 6 {
        eprintln!("usage: tau_over_time CONFIG KIND LOADS SEEDS TIMES (see the file's header)");
        std::process::exit(2);
    }
    let text = std::fs::read_to_string(&a[1]).expect("config file");
    let base = RunConfig::from_json(&text).expect("config");
    let kind: LoadKind = a[2].parse().expect("KIND");
    let (loads, times) = (
        parse_loads(&a[3]).expect("LOADS"),
        parse_loads(&a[5]).expect("TIMES"),
    );
    let seeds: Vec<u64> = a[4]
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .expect("SEEDS: a comma-separated list of integers")
        })
        .collect();
    let opts = Options::default();
    println!("| load | stop time (R/c) | runs | M_max/M_tot | fragments | tau | R^2 | decades |");
    println!("|---|---|---|---|---|---|---|---|");
    for &load in &loads {
        let runs: Vec<SweepRun> = seeds
            .iter()
            .flat_map(|&s| {
                let cfg = run_config(&base, kind, false, load, s).expect("config");
                let mut sim = Simulation::new(&cfg).expect("setup");
                let summary = sim.run(&mut [], &Default::default());
                eprintln!(
                    "load {load} seed {s}: {:?} at {:.1} R/c, {} broken, {:.0} s wall",
                    summary.stop_reason,
                    summary.sim_time_natural,
                    summary.broken_bonds,
                    summary.wall_s
                );
                fragments_over_time(&sim, &summary, kind.name(), s, &times)
            })
            .collect();
        let ds = datasets(&runs, &opts).remove(0);
        let weights = vec![1.0; ds.seeds.len()];
        let curves = ds.curves(&weights);
        for (i, &t) in ds.loads.iter().enumerate() {
            let fit = fit_tau(&ds, i, &weights, curves.mbar[i].0, &opts);
            let (tau, r2, decades) =
                fit.map_or((f64::NAN, f64::NAN, 0.0), |f| (f.tau, f.r2, f.decades));
            println!(
                "| {load} | {t} | {} | {:.3} | {:.0} | {tau:.3} | {r2:.3} | {decades:.2} |",
                curves.realizations[i], curves.m_max[i].0, curves.n_fragments[i].0
            );
        }
    }
}
