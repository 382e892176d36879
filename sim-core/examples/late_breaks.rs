//! Where and when bonds break: the run's crack diagnostics, a histogram of break times (R/c),
//! for the breaks after a given time the sizes of the fragments their two nodes end in, and
//! when the fragments split (how late the break-up goes on).
//! `cargo run --release -p sim-core --example late_breaks -- CONFIG_JSON [AFTER_R_OVER_C]`
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = sim_core::RunConfig::from_json(args.get(1).map_or("{}", |s| s)).expect("config");
    let after: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let mut sim = sim_core::Simulation::new(&cfg).expect("setup");
    let s = sim.run(&mut [], &Default::default());
    let tc = s.natural_units.transit_time;
    let log = sim.broken_log().to_vec();
    let labels = sim.fragment_ids().to_vec();
    let mut size = vec![0usize; labels.len()];
    for &l in &labels {
        size[l as usize] += 1;
    }
    let mut hist = vec![0usize; (s.sim_time_natural.ceil() as usize).max(1) + 1];
    for b in &log {
        hist[(b.time / tc) as usize] += 1;
    }
    println!(
        "stop {:?} at {:.1} R/c, {} broken ({:.3} of the bonds, {:.2} on boundaries), M_max/M_tot {:.3}, {} fragments",
        s.stop_reason,
        s.sim_time_natural,
        log.len(),
        s.cracks.broken_fraction,
        s.cracks.boundary_fraction,
        s.m_max_over_m_tot,
        s.n_fragments
    );
    println!(
        "internal kinetic energy {:.2e} of the energy put in, dissipated {:.3}, residual {:.1e}",
        s.internal_kinetic / s.energy.imparted,
        s.energy.dissipated / s.energy.imparted,
        s.energy.relative_residual
    );
    println!("breaks per R/c: {hist:?}");
    let mut classes = std::collections::BTreeMap::new();
    for b in log.iter().filter(|b| b.time / tc > after) {
        let [i, j] = sim.mesh().bonds[b.bond as usize];
        let (si, sj) = (
            size[labels[i as usize] as usize],
            size[labels[j as usize] as usize],
        );
        let class = |n: usize| match n {
            1 => "1",
            2..=9 => "2-9",
            10..=99 => "10-99",
            100..=999 => "100-999",
            _ => "1000+",
        };
        let key = if labels[i as usize] == labels[j as usize] {
            format!("inside {}", class(si))
        } else {
            format!("between {} and {}", class(si.min(sj)), class(si.max(sj)))
        };
        *classes.entry(key).or_insert(0usize) += 1;
    }
    println!("breaks after {after} R/c by final fragment sizes: {classes:?}");
    print_splits(&sim.mesh().bonds, &log, &labels, tc);
}

/// When the fragments split: bonds are put back in reverse order of breaking (union-find from
/// the final fragments), and a bond that joins two pieces marks a split at its break time.
fn print_splits(bonds: &[[u32; 2]], log: &[sim_core::BrokenBond], labels: &[u32], tc: f64) {
    let mut parent: Vec<usize> = labels.iter().map(|&l| l as usize).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut splits = Vec::new();
    for b in log.iter().rev() {
        let [i, j] = bonds[b.bond as usize];
        let (ri, rj) = (root(&mut parent, i as usize), root(&mut parent, j as usize));
        if ri != rj {
            parent[ri.max(rj)] = ri.min(rj);
            splits.push(b.time / tc);
        }
    }
    splits.reverse();
    let count_after = |t: f64| splits.iter().filter(|&&s| s > t).count();
    println!(
        "{} splits; after 5/8/10/15/20 R/c: {} {} {} {} {}; last ten at {:.1?}",
        splits.len(),
        count_after(5.0),
        count_after(8.0),
        count_after(10.0),
        count_after(15.0),
        count_after(20.0),
        &splits[splits.len().saturating_sub(10)..]
    );
}
