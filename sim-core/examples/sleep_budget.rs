//! What sleeping fragments could save: a run's fragments' energy budgets against the least
//! energy that could break one of their bonds (`sim_core::sleep`), sampled over time, and the
//! share of the bond work (intact bonds x steps) that sits in fragments that could sleep.
//! `cargo run --release -p sim-core --example sleep_budget -- CONFIG_JSON [EVERY_R_OVER_C] [SAFETY]`
//!
//! The run is done twice, bit-identically: once to its stop, then step by step to the same
//! step with the budgets taken every EVERY R/c (default 0.5). A fragment qualifies when
//! SAFETY (default 2) times its budget is below its least breaking energy; one that qualifies
//! stays counted as asleep from then on, and every later break inside it is reported (there
//! must be none). Prints one CSV row per sample, then the totals.

use sim_core::sleep::FragmentBudget;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = args.get(1).map_or_else(
        || "{}".to_string(),
        |a| std::fs::read_to_string(a).unwrap_or_else(|_| a.clone()),
    );
    let cfg = sim_core::RunConfig::from_json(&text).expect("config");
    let every: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let safety: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let mut first = sim_core::Simulation::new(&cfg).expect("setup");
    let s = first.run(&mut [], &Default::default());
    let tc = s.natural_units.transit_time;
    let log = first.broken_log().to_vec();
    let t_half = log.get(log.len() / 2).map_or(0.0, |b| b.time / tc);
    let t90 = log.get(log.len() * 9 / 10).map_or(0.0, |b| b.time / tc);
    println!(
        "# stop {:?} at {:.2} R/c after {} steps; {} broken (half by {t_half:.2} R/c, 90 % by {t90:.2}), {} fragments",
        s.stop_reason, s.sim_time_natural, s.steps, log.len(), s.n_fragments
    );
    let mut sim = sim_core::Simulation::new(&cfg).expect("setup");
    let stride = ((every * tc / sim.dt()).round() as u64).max(1);
    // Per node: the fragment it was in when that fragment first qualified (index into
    // `slept`, the times they qualified).
    let mut sleeper: Vec<Option<usize>> = vec![None; sim.mesh().n_nodes()];
    let mut slept: Vec<f64> = Vec::new();
    let (mut work, mut work_after, mut saved, mut saved_after) = (0.0, 0.0, 0.0, 0.0);
    println!("t,intact_bonds,fragments,qualifying,bonds_qualifying,bonds_asleep,largest_nodes,largest_ratio,largest_elastic_share,largest_spin_share");
    let mut step = 0;
    while step < s.steps {
        let n = stride.min(s.steps - step);
        for _ in 0..n {
            sim.advance(false);
        }
        step += n;
        let t = sim.time() / tc;
        let budgets = sim.fragment_budgets();
        let labels = sim.fragment_ids().to_vec();
        let qualifies = |b: &FragmentBudget| b.bonds > 0 && safety * b.budget < b.breaking_energy;
        let newly: Vec<u32> = budgets
            .iter()
            .filter(|b| qualifies(b) && sleeper[b.id as usize].is_none())
            .map(|b| b.id)
            .collect();
        for id in newly {
            for (i, &l) in labels.iter().enumerate() {
                if l == id {
                    sleeper[i] = Some(slept.len());
                }
            }
            slept.push(t);
        }
        let intact: u64 = budgets.iter().map(|b| b.bonds as u64).sum();
        let qualifying: Vec<&FragmentBudget> = budgets.iter().filter(|b| qualifies(b)).collect();
        let bonds_q: u64 = qualifying.iter().map(|b| b.bonds as u64).sum();
        let bonds_asleep: u64 = budgets
            .iter()
            .filter(|b| sleeper[b.id as usize].is_some())
            .map(|b| b.bonds as u64)
            .sum();
        let largest = budgets.iter().max_by_key(|b| b.nodes).expect("a fragment");
        println!(
            "{t:.3},{intact},{},{},{bonds_q},{bonds_asleep},{},{:.3e},{:.3},{:.3}",
            budgets.len(),
            qualifying.len(),
            largest.nodes,
            largest.budget / largest.breaking_energy,
            largest.elastic / largest.budget.max(f64::MIN_POSITIVE),
            largest.spin_release / largest.budget.max(f64::MIN_POSITIVE)
        );
        let dt = n as f64;
        work += intact as f64 * dt;
        saved += bonds_asleep as f64 * dt;
        if t > t90 {
            work_after += intact as f64 * dt;
            saved_after += bonds_asleep as f64 * dt;
        }
    }
    // Breaks inside a fragment after it qualified: the claim says there are none.
    let violations = sim
        .broken_log()
        .iter()
        .filter(|b| {
            let [i, j] = sim.mesh().bonds[b.bond as usize].map(|k| sleeper[k as usize]);
            matches!((i, j), (Some(a), Some(c)) if a == c && b.time / tc > slept[a])
        })
        .count();
    println!(
        "# {} fragments qualified; bond work asleep: {:.3} of the whole run, {:.3} of the part after 90 % of the breaks ({t90:.2} R/c); breaks in sleeping fragments: {violations}",
        slept.len(),
        saved / work.max(1.0),
        saved_after / work_after.max(1.0)
    );
}
