//! The story of a break-up, read from its log of broken bonds: every break is a nucleation (it
//! starts a new crack cluster), a growth (it extends one) or a merger (it joins two), with the
//! clusters of [`crate::cracks`] (broken bonds that share a triangle); and every break that
//! cuts the shell into one more piece is also a separation, with the masses of both sides.
//!
//! Clusters are followed forward with a union-find over the breaks. Separations are found
//! backward: starting from the final pieces and putting the broken bonds back in reverse
//! order, a bond that joins two pieces is one whose break separated them, and the two pieces
//! are the two sides right after that break.

use crate::crack_speeds::{midpoint, tip_speeds};
use crate::cracks::BrokenBond;
use crate::geometry::Mesh;
use serde::{Deserialize, Serialize};

/// What one event is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// A break with no broken neighbour: a new crack.
    Nucleation,
    /// A break next to one crack: it grows.
    Growth,
    /// A break next to two cracks: they merge into `crack`; `absorbed` is the younger one.
    Merger { absorbed: u32 },
    /// The break cut a piece off: the smaller side's mass and the larger side's (kg).
    Separation { mass: f64, rest: f64 },
}

/// One event of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrackEvent {
    #[serde(flatten)]
    pub kind: EventKind,
    /// The bond whose break it is, and when it broke (s, step).
    pub bond: u32,
    pub time: f64,
    pub step: u64,
    /// The crack the break belongs to afterwards: its id is the index in the log of the break
    /// that nucleated it (the older crack's id survives a merger).
    pub crack: u32,
    /// The bond's midpoint on the reference sphere (the mesh at rest, radius R).
    pub position: [f64; 3],
    /// The crack's length after the event: the rest lengths of the dual Voronoi edges of its
    /// broken bonds, summed (m).
    pub length: f64,
    /// The speed of the tip this break advanced (m/s; [`crate::crack_speeds`]): `None` for a
    /// nucleation, a separation and a break without a measurable tip.
    #[serde(default)]
    pub tip_speed: Option<f64>,
}

/// How many of each kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EventCounts {
    pub nucleations: u64,
    pub growths: u64,
    pub mergers: u64,
    pub separations: u64,
}

impl EventCounts {
    pub fn of(events: &[CrackEvent]) -> EventCounts {
        let mut c = EventCounts::default();
        for e in events {
            match e.kind {
                EventKind::Nucleation => c.nucleations += 1,
                EventKind::Growth => c.growths += 1,
                EventKind::Merger { .. } => c.mergers += 1,
                EventKind::Separation { .. } => c.separations += 1,
            }
        }
        c
    }
}

/// A union-find whose root is the smallest member.
struct Sets(Vec<u32>);

impl Sets {
    fn find(&mut self, mut a: u32) -> u32 {
        while self.0[a as usize] != a {
            let p = self.0[a as usize];
            self.0[a as usize] = self.0[p as usize];
            a = self.0[a as usize];
        }
        a
    }

    /// Joins the sets of a and b; returns the surviving root.
    fn join(&mut self, a: u32, b: u32) -> u32 {
        let (ra, rb) = (self.find(a), self.find(b));
        let (keep, gone) = (ra.min(rb), ra.max(rb));
        self.0[gone as usize] = keep;
        keep
    }
}

/// The events of the breaks in `log` (in order of breaking) on `mesh` with node masses
/// `mass`, in the order they happened (a break's separation right after its crack event).
pub fn crack_events(mesh: &Mesh, mass: &[f64], log: &[BrokenBond]) -> Vec<CrackEvent> {
    let separations = separations(mesh, mass, log);
    let speeds = tip_speeds(mesh, log);
    let mut first_on_triangle = vec![u32::MAX; mesh.triangles.len()];
    let mut cracks = Sets((0..log.len() as u32).collect());
    // The length of each crack, at its root.
    let mut length = vec![0.0; log.len()];
    let mut out = Vec::with_capacity(log.len() + separations.iter().flatten().count());
    for (k, b) in log.iter().enumerate() {
        let k = k as u32;
        let mut neighbours: Vec<u32> = Vec::with_capacity(2);
        for &t in &mesh.bond_triangles[b.bond as usize] {
            match first_on_triangle[t as usize] {
                u32::MAX => first_on_triangle[t as usize] = k,
                seen => {
                    let r = cracks.find(seen);
                    if !neighbours.contains(&r) {
                        neighbours.push(r);
                    }
                }
            }
        }
        let (kind, crack) = match neighbours[..] {
            [] => (EventKind::Nucleation, k),
            [one] => (EventKind::Growth, cracks.join(one, k)),
            [a, c, ..] => {
                let (older, younger) = (a.min(c), a.max(c));
                cracks.join(older, younger);
                length[older as usize] += length[younger as usize];
                let crack = cracks.join(older, k);
                (EventKind::Merger { absorbed: younger }, crack)
            }
        };
        length[crack as usize] += mesh.dual_lengths[b.bond as usize];
        let event = |kind, tip_speed| CrackEvent {
            kind,
            bond: b.bond,
            time: b.time,
            step: b.step,
            crack,
            position: midpoint(mesh, b.bond),
            length: length[crack as usize],
            tip_speed,
        };
        out.push(event(kind, speeds[k as usize]));
        if let Some(s) = separations[k as usize] {
            out.push(event(s, None));
        }
    }
    out
}

/// Per break, the separation it caused, if any (see the module doc).
fn separations(mesh: &Mesh, mass: &[f64], log: &[BrokenBond]) -> Vec<Option<EventKind>> {
    let n = mesh.n_nodes();
    let mut broken = vec![false; mesh.bonds.len()];
    for b in log {
        broken[b.bond as usize] = true;
    }
    let mut pieces = Sets((0..n as u32).collect());
    let mut piece_mass = mass.to_vec();
    /// Joins the pieces of a bond's two nodes; the masses of both if they were two.
    fn join(pieces: &mut Sets, piece_mass: &mut [f64], [i, j]: [u32; 2]) -> Option<(f64, f64)> {
        let (ri, rj) = (pieces.find(i), pieces.find(j));
        if ri == rj {
            return None;
        }
        let sides = (piece_mass[ri as usize], piece_mass[rj as usize]);
        let keep = pieces.join(ri, rj);
        piece_mass[keep as usize] = sides.0 + sides.1;
        Some(sides)
    }
    for (b, ends) in mesh.bonds.iter().enumerate() {
        if !broken[b] {
            join(&mut pieces, &mut piece_mass, *ends);
        }
    }
    let mut out = vec![None; log.len()];
    for (k, b) in log.iter().enumerate().rev() {
        if let Some((a, c)) = join(&mut pieces, &mut piece_mass, mesh.bonds[b.bond as usize]) {
            out[k] = Some(EventKind::Separation {
                mass: a.min(c),
                rest: a.max(c),
            });
        }
    }
    out
}

#[cfg(test)]
#[path = "crack_events_tests.rs"]
mod tests;
