//! The story of a run in its recording: its crack events ([`sim_core::crack_events`], known
//! from the break log once the run has stopped), each logged at its own time on the timelines:
//!
//! - `events/nucleations/f000123` and `events/mergers/f000123`: `Points3D` on the reference
//!   sphere, grouped by the recorded frame in which their breaks are first seen and logged at
//!   that frame's time, like the cracks of `cracks/f000123`, so scrubbing shows them appear;
//! - `events/log`: a `TextLog` line per nucleation, merger and separation, at its time;
//! - `plots/cracks/count` (the cracks there are: nucleations less mergers) and
//!   `plots/cracks/length` (their total length, in R): `Scalars` at every break.

use rerun::{
    Points3D, RecordingStream, RecordingStreamError, Rgba32, Scalars, SeriesLines, TextLog,
};
use sim_core::crack_events::{CrackEvent, EventKind};
use std::collections::{BTreeMap, HashMap};

pub const NUCLEATION_COLOUR: Rgba32 = Rgba32::from_rgb(245, 158, 11);
pub const MERGER_COLOUR: Rgba32 = Rgba32::from_rgb(192, 38, 211);

/// The recording's entity of the crack count and of the total crack length.
pub const COUNT_PATH: &str = "plots/cracks/count";
pub const LENGTH_PATH: &str = "plots/cracks/length";

/// What the story needs of the run besides its events.
pub struct Scene<'a> {
    /// Step and time (s) of every recorded frame, in order.
    pub frames: &'a [(u64, f64)],
    /// R (m), R/c (s), the shell's mass (kg).
    pub radius: f64,
    pub transit_time: f64,
    pub total_mass: f64,
    /// The radius of a nucleation's point (a merger's is 1.5 times it).
    pub point_radius: f32,
}

/// Logs `events` (in the order they happened) to `rec`.
pub fn log_story(
    rec: &RecordingStream,
    events: &[CrackEvent],
    scene: &Scene,
) -> Result<(), RecordingStreamError> {
    for (path, label) in [
        (COUNT_PATH, "cracks"),
        (LENGTH_PATH, "total crack length (R)"),
    ] {
        rec.log_static(path, &SeriesLines::new().with_names([label]))?;
    }
    let at = |rec: &RecordingStream, step: u64, time: f64| {
        rec.set_time_sequence("step", step as i64);
        rec.set_duration_secs("sim_time", time);
    };
    // Points by (kind, recorded frame).
    let mut points: BTreeMap<(&str, usize), Vec<[f32; 3]>> = BTreeMap::new();
    let mut lengths: HashMap<u32, f64> = HashMap::new();
    let (mut count, mut total) = (0i64, 0.0f64);
    for e in events {
        at(rec, e.step, e.time);
        let t = e.time / scene.transit_time;
        let r = scene.radius;
        let line = match e.kind {
            EventKind::Nucleation => format!("t {t:.3} R/c: crack {} nucleates", e.crack),
            EventKind::Growth => String::new(),
            EventKind::Merger { absorbed } => format!(
                "t {t:.3} R/c: crack {absorbed} merges into crack {}, now {:.3} R long",
                e.crack,
                e.length / r
            ),
            EventKind::Separation { mass, .. } => format!(
                "t {t:.3} R/c: a piece of {:.4} M separates (crack {})",
                mass / scene.total_mass,
                e.crack
            ),
        };
        if !line.is_empty() {
            rec.log("events/log", &TextLog::new(line).with_level("INFO"))?;
        }
        let kind = match e.kind {
            EventKind::Nucleation => Some("nucleations"),
            EventKind::Merger { .. } => Some("mergers"),
            _ => None,
        };
        if let Some(kind) = kind {
            let frame = scene.frames.partition_point(|&(s, _)| s < e.step);
            let p = e.position.map(|c| c as f32);
            points.entry((kind, frame)).or_default().push(p);
        }
        if matches!(e.kind, EventKind::Separation { .. }) {
            continue;
        }
        // The crack count and total length after this break.
        let before = lengths.insert(e.crack, e.length).unwrap_or(0.0);
        total += e.length - before;
        match e.kind {
            EventKind::Nucleation => count += 1,
            EventKind::Merger { absorbed } => {
                count -= 1;
                total -= lengths.remove(&absorbed).unwrap_or(0.0);
            }
            _ => {}
        }
        rec.log(COUNT_PATH, &Scalars::single(count as f64))?;
        rec.log(LENGTH_PATH, &Scalars::single(total / r))?;
    }
    for ((kind, frame), list) in points {
        let Some(&(step, time)) = scene.frames.get(frame).or(scene.frames.last()) else {
            break;
        };
        at(rec, step, time);
        let (colour, radius) = match kind {
            "mergers" => (MERGER_COLOUR, 1.5 * scene.point_radius),
            _ => (NUCLEATION_COLOUR, scene.point_radius),
        };
        rec.log(
            format!("events/{kind}/f{frame:06}"),
            &Points3D::new(list)
                .with_radii([radius])
                .with_colors([colour]),
        )?;
    }
    Ok(())
}
