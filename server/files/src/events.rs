//! events.json: the story of a run's break-up, every crack event in the order it happened
//! ([`sim_core::crack_events`]: nucleations, growths, mergers, separations) and per crack its
//! length against time, for the page's event strip, the recording's event log and studies of
//! how cracks grow. `shellfrag run` and the server write the same file ([`run_events`]).

use serde::{Deserialize, Serialize};
use sim_core::crack_events::{CrackEvent, EventCounts, EventKind};
use sim_core::speed_stats::quantile;
use sim_core::wave_speeds::{measured, WaveSpeeds};
use sim_core::Simulation;

/// The file's content. Times in s, lengths in m, masses in kg (the config's units: natural
/// ones for a dimensionless config); `transit_time` and `wave_speed` convert them to R/c and c.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventsFile {
    /// The shell's radius R (m).
    pub radius: f64,
    /// R/c (s), with c = sqrt(E / rho).
    pub transit_time: f64,
    /// c = sqrt(E / rho) (m/s).
    pub wave_speed: f64,
    /// The network's own P, S and Rayleigh speeds in units of c, where its model was measured
    /// (`sim_core::wave_speeds`).
    #[serde(default)]
    pub wave_speeds: Option<WaveSpeeds>,
    pub counts: EventCounts,
    /// Every event, in the order it happened (a break's separation right after its crack
    /// event).
    pub events: Vec<CrackEvent>,
    /// Every crack, by id (the index of its nucleating break in the break log), ascending.
    pub cracks: Vec<CrackHistory>,
}

/// One crack's growth: its length after each of its events, until it merged into another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrackHistory {
    pub id: u32,
    /// The times of its events (s) and its length after each (m); a merger into this crack
    /// adds the absorbed crack's length at once.
    pub time: Vec<f64>,
    pub length: Vec<f64>,
    /// The crack this one merged into, if it did (its history ends there).
    pub merged_into: Option<u32>,
    /// The mean rate of its length's growth over its life, (last length - first length) /
    /// (last time - first time), in units of c (R per R/c); `None` for a crack of one break
    /// or one instant.
    pub growth_rate_over_c: Option<f64>,
    /// The median and the largest speed of its tips over its breaks (`tip_speed` of its
    /// events), in units of c; `None` without a measured tip.
    #[serde(default)]
    pub tip_speed_median_over_c: Option<f64>,
    #[serde(default)]
    pub tip_speed_max_over_c: Option<f64>,
}

/// The events file of `events` on a shell of `radius` with transit time R/c `transit_time` and
/// the network's wave speeds `wave_speeds`.
pub fn events_file(
    events: Vec<CrackEvent>,
    radius: f64,
    transit_time: f64,
    wave_speeds: Option<WaveSpeeds>,
) -> EventsFile {
    let wave_speed = radius / transit_time;
    EventsFile {
        radius,
        transit_time,
        wave_speed,
        wave_speeds,
        counts: EventCounts::of(&events),
        cracks: histories(&events, wave_speed),
        events,
    }
}

/// Per crack its length against time, from the crack events (separations leave lengths as
/// they are and are skipped).
fn histories(events: &[CrackEvent], wave_speed: f64) -> Vec<CrackHistory> {
    let mut cracks: Vec<CrackHistory> = Vec::new();
    // Per crack slot, its events' tip speeds (units of c).
    let mut speeds: Vec<Vec<f64>> = Vec::new();
    // Slot of a crack id in `cracks` (ids are break indices, so at most one per event).
    let mut slot = std::collections::HashMap::new();
    for e in events {
        if matches!(e.kind, EventKind::Separation { .. }) {
            continue;
        }
        if let EventKind::Merger { absorbed } = e.kind {
            if let Some(&k) = slot.get(&absorbed) {
                let c: &mut CrackHistory = &mut cracks[k];
                c.merged_into = Some(e.crack);
            }
        }
        let k = *slot.entry(e.crack).or_insert_with(|| {
            cracks.push(CrackHistory {
                id: e.crack,
                time: Vec::new(),
                length: Vec::new(),
                merged_into: None,
                growth_rate_over_c: None,
                tip_speed_median_over_c: None,
                tip_speed_max_over_c: None,
            });
            speeds.push(Vec::new());
            cracks.len() - 1
        });
        cracks[k].time.push(e.time);
        cracks[k].length.push(e.length);
        speeds[k].extend(e.tip_speed.map(|v| v / wave_speed));
    }
    for (c, s) in cracks.iter_mut().zip(&mut speeds) {
        s.sort_by(f64::total_cmp);
        if let Some(&max) = s.last() {
            c.tip_speed_median_over_c = Some(quantile(s, 0.5));
            c.tip_speed_max_over_c = Some(max);
        }
        let (n, t, l) = (c.time.len(), &c.time, &c.length);
        if n >= 2 && t[n - 1] > t[0] {
            c.growth_rate_over_c = Some((l[n - 1] - l[0]) / (t[n - 1] - t[0]) / wave_speed);
        }
    }
    cracks.sort_by_key(|c| c.id);
    cracks
}

/// events.json text of a simulation's breaks so far (`transit_time`: its R/c, in s).
pub fn run_events(sim: &Simulation, transit_time: f64) -> Vec<u8> {
    let waves = measured(&sim.cfg);
    let file = events_file(sim.crack_events(), sim.mesh().radius, transit_time, waves);
    serde_json::to_vec(&file).expect("events serialise")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(kind: EventKind, time: f64, crack: u32, length: f64) -> CrackEvent {
        CrackEvent {
            kind,
            bond: 0,
            time,
            step: 0,
            crack,
            position: [0.0, 0.0, 1.0],
            length,
            tip_speed: (kind == EventKind::Growth).then_some(0.2 * length),
        }
    }

    /// Two cracks grow and merge: the younger one's history ends at the merger, the older one
    /// goes on with both lengths; rates are in units of c (here c = 2 m/s).
    #[test]
    fn each_crack_has_its_length_against_time_until_it_merges() {
        let events = vec![
            event(EventKind::Nucleation, 0.0, 0, 0.1),
            event(EventKind::Nucleation, 1.0, 1, 0.1),
            event(EventKind::Growth, 2.0, 0, 0.3),
            event(EventKind::Growth, 3.0, 1, 0.2),
            event(EventKind::Merger { absorbed: 1 }, 4.0, 0, 0.6),
            event(
                EventKind::Separation {
                    mass: 1.0,
                    rest: 2.0,
                },
                4.0,
                0,
                0.6,
            ),
        ];
        let f = events_file(events, 1.0, 0.5, None);
        assert_eq!(f.wave_speed, 2.0);
        assert_eq!(f.counts.nucleations, 2);
        assert_eq!(f.counts.separations, 1);
        assert_eq!(f.events.len(), 6);
        let [a, b] = &f.cracks[..] else {
            panic!("{:?}", f.cracks)
        };
        assert_eq!((a.id, b.id), (0, 1));
        assert_eq!(a.time, [0.0, 2.0, 4.0]);
        assert_eq!(a.length, [0.1, 0.3, 0.6]);
        assert_eq!(a.merged_into, None);
        assert_eq!(b.time, [1.0, 3.0]);
        assert_eq!(b.merged_into, Some(0));
        assert!((a.growth_rate_over_c.unwrap() - 0.5 / 4.0 / 2.0).abs() < 1e-15);
        assert!((b.growth_rate_over_c.unwrap() - 0.1 / 2.0 / 2.0).abs() < 1e-15);
        // Tip speeds (here 0.2 length m/s on growths) in units of c = 2 m/s.
        assert_eq!(a.tip_speed_max_over_c, Some(0.2 * 0.3 / 2.0));
        assert_eq!(a.tip_speed_median_over_c, Some(0.2 * 0.3 / 2.0));
        assert_eq!(b.tip_speed_max_over_c, Some(0.2 * 0.2 / 2.0));
        let text = serde_json::to_string(&f).unwrap();
        let back: EventsFile = serde_json::from_str(&text).unwrap();
        assert_eq!(back, f);
    }

    #[test]
    fn a_crack_of_one_break_has_no_rate() {
        let f = events_file(
            vec![event(EventKind::Nucleation, 1.0, 3, 0.1)],
            1.0,
            1.0,
            None,
        );
        assert_eq!(f.cracks[0].growth_rate_over_c, None);
        assert_eq!(f.cracks[0].tip_speed_max_over_c, None);
        assert_eq!(f.cracks[0].length, [0.1]);
    }
}
