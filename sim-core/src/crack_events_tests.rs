use super::*;
use crate::cracks::tests::broken as log;
use crate::cracks::CrackStats;
use crate::fragments::label_fragments;
use crate::geometry::Placement;

fn mesh() -> Mesh {
    Mesh::generate(600, 1.0, Placement::PoissonDisk, 0.5, 4).unwrap()
}

fn kinds(events: &[CrackEvent]) -> Vec<EventKind> {
    events.iter().map(|e| e.kind).collect()
}

/// The bonds of node `i`, in order around it (consecutive ones share a triangle).
fn star(m: &Mesh, i: u32) -> Vec<u32> {
    let mut around: Vec<u32> = Vec::new();
    let bonds_of = |t: u32| -> Vec<u32> {
        (0..m.bonds.len() as u32)
            .filter(|&b| {
                m.bond_triangles[b as usize].contains(&t) && m.bonds[b as usize].contains(&i)
            })
            .collect()
    };
    let first = (0..m.bonds.len() as u32)
        .find(|&b| m.bonds[b as usize].contains(&i))
        .unwrap();
    around.push(first);
    loop {
        let last = *around.last().unwrap();
        let next = m.bond_triangles[last as usize]
            .iter()
            .flat_map(|&t| bonds_of(t))
            .find(|b| !around.contains(b));
        match next {
            Some(b) => around.push(b),
            None => return around,
        }
    }
}

#[test]
fn cutting_a_node_free_is_one_crack_that_grows_and_separates_it() {
    let m = mesh();
    let mass: Vec<f64> = (0..m.n_nodes()).map(|i| 1.0 + i as f64 * 1e-3).collect();
    let node = 100;
    let cut = star(&m, node);
    assert!(cut.len() >= 4, "{cut:?}");
    let events = crack_events(&m, &mass, &log(&cut));
    let mut want = vec![EventKind::Nucleation];
    want.extend(std::iter::repeat_n(EventKind::Growth, cut.len() - 1));
    let total: f64 = mass.iter().sum();
    want.push(EventKind::Separation {
        mass: mass[node as usize],
        rest: total - mass[node as usize],
    });
    let got = kinds(&events);
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(&want) {
        match (g, w) {
            (
                EventKind::Separation { mass: a, rest: b },
                EventKind::Separation { mass: c, rest: d },
            ) => {
                assert!(
                    (a - c).abs() < 1e-12 && (b - d).abs() < 1e-9,
                    "{g:?} vs {w:?}"
                )
            }
            _ => assert_eq!(g, w),
        }
    }
    // One crack throughout, the one the first break started, at the bonds' midpoints on R.
    assert!(events.iter().all(|e| e.crack == 0));
    let p = events[0].position;
    assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-12);
}

#[test]
fn two_cracks_joined_by_a_break_are_one_merger() {
    let m = mesh();
    // A bond x and one other bond on each of its two triangles, a and c: a and c are two
    // cracks until x joins them.
    let x = 500;
    let [t1, t2] = m.bond_triangles[x as usize];
    let other_on = |t: u32, not: &[u32]| {
        (0..m.bonds.len() as u32)
            .find(|&b| m.bond_triangles[b as usize].contains(&t) && !not.contains(&b))
            .unwrap()
    };
    let a = other_on(t1, &[x]);
    let c = other_on(t2, &[x, a]);
    let shared = m.bond_triangles[a as usize]
        .iter()
        .any(|t| m.bond_triangles[c as usize].contains(t));
    assert!(!shared, "a and c must not touch");
    let events = crack_events(&m, &vec![1.0; m.n_nodes()], &log(&[a, c, x]));
    assert_eq!(
        kinds(&events),
        [
            EventKind::Nucleation,
            EventKind::Nucleation,
            EventKind::Merger { absorbed: 1 }
        ]
    );
    assert_eq!(events[2].crack, 0, "the older crack's id survives");
    // The merged crack is as long as its three bonds' dual edges.
    let dual = |b: u32| m.dual_lengths[b as usize];
    assert!((events[1].length - dual(c)).abs() < 1e-15);
    assert!((events[2].length - (dual(a) + dual(c) + dual(x))).abs() < 1e-14);
}

#[test]
fn the_counts_agree_with_the_final_state() {
    let m = mesh();
    // A random-looking but fixed order of half the bonds.
    let bonds: Vec<u32> = (0..m.bonds.len() as u32)
        .map(|b| (b * 7919) % m.bonds.len() as u32)
        .take(m.bonds.len() / 2)
        .collect();
    let l = log(&bonds);
    let events = crack_events(&m, &vec![1.0; m.n_nodes()], &l);
    let c = EventCounts::of(&events);
    assert_eq!(c.nucleations + c.growths + c.mergers, l.len() as u64);
    let mut intact = vec![true; m.bonds.len()];
    for &b in &bonds {
        intact[b as usize] = false;
    }
    let labels = label_fragments(m.n_nodes(), &m.bonds, &intact);
    let fragments = {
        let mut ids = labels.clone();
        ids.sort_unstable();
        ids.dedup();
        ids.len() as u64
    };
    let stats = CrackStats::new(&m, &l, &labels, 1.0);
    // Every separation adds one piece, every nucleation one crack, every merger takes one.
    assert_eq!(c.separations, fragments - 1);
    assert_eq!(c.nucleations - c.mergers, stats.clusters);
    assert!(c.mergers > 0 && c.separations > 3, "{c:?}");
}
