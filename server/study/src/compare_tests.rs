use super::*;
use crate::sweep_file::CrackColumns;

/// A synthetic run at `load` whose quantities are `base` plus noise of the generator.
fn run(load: f64, seed: u64, m_max: f64, rng: &mut SplitMix) -> SweepRun {
    let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    let m_max = m_max + 0.05 * u();
    let n_small = 40 + (10.0 * u()) as usize;
    let mut masses = vec![m_max];
    masses.extend((0..n_small).map(|k| 1e-4 * (1.0 + (k % 7) as f64 + u())));
    SweepRun {
        kind: "impact".into(),
        load,
        seed,
        n_nodes: 10_000,
        m_max,
        mbar: 0.01,
        n_fragments: masses.len() as f64,
        stop_reason: "relaxed".into(),
        damping: 0.05,
        cpu_s: 1.0,
        cracks: CrackColumns {
            broken_fraction: 0.1 + 0.01 * u(),
            boundary_fraction: 0.7 + 0.02 * u(),
            clusters: 20.0,
            time_to_half: 2.0,
            time_to_90: 5.0,
        },
        masses,
        line: String::new(),
    }
}

fn runs(load: f64, seeds: std::ops::Range<u64>, m_max: f64, gen: u64) -> Vec<SweepRun> {
    let mut rng = SplitMix(gen);
    seeds.map(|s| run(load, s, m_max, &mut rng)).collect()
}

#[test]
fn holm_steps_down_and_keeps_the_order() {
    let adjusted = holm(&[0.01, 0.04, 0.03, 0.5]);
    // Sorted: 0.01 x 4 = 0.04, 0.03 x 3 = 0.09, 0.04 x 2 = 0.08 -> 0.09 (monotone), 0.5.
    let want = [0.04, 0.09, 0.09, 0.5];
    for (a, w) in adjusted.iter().zip(want) {
        assert!((a - w).abs() < 1e-12, "{adjusted:?}");
    }
    assert_eq!(holm(&[0.6, 0.9]), vec![1.0, 1.0]);
}

#[test]
fn the_permutation_test_finds_a_shift_and_not_a_relabelling() {
    let mut rng = SplitMix(7);
    let same: Vec<Vec<f64>> = (0..32).map(|k| vec![(k * 37 % 11) as f64]).collect();
    let p_same = permutation_p(&same, 16, 2000, &mut rng);
    let shifted: Vec<Vec<f64>> = (0..32)
        .map(|k| vec![(k * 37 % 11) as f64 + if k < 16 { 0.0 } else { 20.0 }])
        .collect();
    let p_shift = permutation_p(&shifted, 16, 2000, &mut rng);
    assert!(p_same > 0.05, "{p_same}");
    assert!(p_shift < 0.001, "{p_shift}");
    // The smallest p a test of P relabellings can give is 1 / (1 + P).
    assert!((p_shift - 1.0 / 2001.0).abs() < 1e-12);
    assert!(permutation_p(&same, 0, 10, &mut rng).is_nan());
}

#[test]
fn two_sweeps_of_one_physics_agree_and_a_shifted_one_is_flagged() {
    let reference = [runs(0.165, 1..17, 0.6, 1), runs(0.2, 1..17, 0.25, 2)].concat();
    let same = [runs(0.165, 1..17, 0.6, 3), runs(0.2, 1..17, 0.25, 4)].concat();
    let checks = compare(&reference, &same, 2000, 1);
    assert_eq!(checks.len(), 10, "2 loads x 5 quantities");
    assert!(
        checks.iter().all(|c| c.p_holm >= 0.05),
        "{}",
        markdown(&checks, 0.05)
    );
    // M_max/M_tot 0.1 higher at one load (seven times a realization's spread of 0.014):
    // that check, and only it, differs.
    let shifted = [runs(0.165, 1..17, 0.7, 3), runs(0.2, 1..17, 0.25, 4)].concat();
    let checks = compare(&reference, &shifted, 2000, 1);
    let differs: Vec<&Check> = checks.iter().filter(|c| c.p_holm < 0.05).collect();
    assert!(
        differs.len() == 1 && differs[0].quantity == "M_max/M_tot" && differs[0].load == 0.165,
        "{}",
        markdown(&checks, 0.05)
    );
    // Loads only one side holds are not compared.
    assert_eq!(
        compare(&reference, &runs(0.3, 1..5, 0.1, 5), 10, 1).len(),
        0
    );
}

#[test]
fn a_different_mass_distribution_is_flagged() {
    let reference = runs(0.2, 1..17, 0.25, 2);
    let mut coarser = runs(0.2, 1..17, 0.25, 4);
    for r in &mut coarser {
        // The same count, every small fragment ten times heavier.
        for m in r.masses.iter_mut().skip(1) {
            *m *= 10.0;
        }
    }
    let checks = compare(&reference, &coarser, 2000, 1);
    let mass = checks
        .iter()
        .find(|c| c.quantity == "mass distribution")
        .unwrap();
    assert!(mass.p_holm < 0.05, "{}", markdown(&checks, 0.05));
}
