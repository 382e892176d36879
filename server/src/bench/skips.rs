//! `bench skips`: what each skipped piece of work is worth.

use super::args::BenchArgs;
use super::report::Report;
use super::setup::{impact_run, pool};
use crate::error::CliError;
use sim_core::config::{Loading, RunConfig};
use sim_core::{Frame, FrameNeed, RunSummary, Simulation, Sink, Skips};
use std::time::Instant;

/// A stand-in for a viewer: asks for a frame every `every` steps (with or without fragment ids)
/// while `listening`, and reads the positions of each frame it gets.
struct BenchSink {
    every: u64,
    ids: bool,
    listening: bool,
    checksum: f64,
}

impl Sink for BenchSink {
    fn need(&mut self, step: u64, _time: f64) -> FrameNeed {
        FrameNeed {
            frame: self.listening && step.is_multiple_of(self.every),
            fragment_ids: self.listening && self.ids && step.is_multiple_of(self.every),
        }
    }
    fn frame(&mut self, frame: &Frame) {
        self.checksum += frame.positions.iter().map(|p| p[0]).sum::<f64>();
        if let Some(ids) = frame.fragment_ids {
            self.checksum += ids[ids.len() / 2] as f64;
        }
    }
    fn finish(&mut self, _last: &Frame, _summary: &RunSummary) {}
}

/// A sink as (every, fragment ids, listening), see [`BenchSink`].
type SinkSpec = Option<(u64, bool, bool)>;
/// One side of a `bench skips` comparison.
type Variant = (Skips, SinkSpec);

/// Wall time and steps of a run of `cfg` with the given skips and (optional) sink.
fn timed_run(cfg: &RunConfig, skips: Skips, sink: SinkSpec) -> Result<(f64, u64), CliError> {
    let mut sim = Simulation::new(cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    sim.set_skips(skips);
    let mut bench_sink = sink.map(|(every, ids, listening)| BenchSink {
        every,
        ids,
        listening,
        checksum: 0.0,
    });
    let mut sinks: Vec<&mut dyn Sink> = Vec::new();
    if let Some(s) = bench_sink.as_mut() {
        sinks.push(s);
    }
    let t0 = Instant::now();
    let s = sim.run(&mut sinks, &Default::default());
    Ok((t0.elapsed().as_secs_f64(), s.steps))
}

/// `bench skips`: for each skip, the same run with it and without it.
pub fn skips(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    let n = a.nodes.first().copied().unwrap_or(20_000);
    let impact = |e: f64, max_time: f64| RunConfig {
        max_time,
        ..impact_run(n, e)
    };
    let on = Skips::default();
    // A viewer at 30 frames/s on a run of ~600 steps/s asks for every 20th step.
    let viewer = |ids| Some((20, ids, true));
    let cases: Vec<(&str, &str, RunConfig, Variant, Variant)> =
        vec![
        (
            "broken bonds leave the force loop (no bond work for ballistic nodes)",
            "impact 1.2 E*, 10 R/c",
            impact(1.2, 10.0),
            (on, None),
            (Skips { drop_broken_bonds: false, ..on }, None),
        ),
        (
            "fragments relabelled only after breaks",
            "impact 1.2 E*, 10 R/c, frames with fragment ids every 20 steps",
            impact(1.2, 10.0),
            (on, viewer(true)),
            (Skips { relabel_only_after_breaks: false, ..on }, viewer(true)),
        ),
        (
            "no frame work without a listening sink",
            "impact 1.2 E*, 10 R/c, a sink that does not listen / one that wants every 20th step",
            impact(1.2, 10.0),
            (on, Some((20, true, false))),
            (on, viewer(true)),
        ),
        (
            "a sink gets only the fields it asked for",
            "impact 1.2 E*, 10 R/c, frames every 20 steps without / with fragment ids",
            impact(1.2, 10.0),
            (on, viewer(false)),
            (on, viewer(true)),
        ),
        (
            "early stop: every bond broken",
            "impact 100 E*, up to 5 R/c",
            impact(100.0, 5.0),
            (on, None),
            (Skips { early_stop: false, ..on }, None),
        ),
        (
            "early stop: nothing broke for quiet_time (6 R/c)",
            "pressure 0.2 P* (no bond breaks), up to 40 R/c",
            RunConfig {
                loading: Loading::pressure(0.2),
                ..impact(0.0, 40.0)
            },
            (on, None),
            (Skips { early_stop: false, ..on }, None),
        ),
    ];
    out.md(&format!(
        "N = {n}, one thread, best of {} interleaved runs each.\n",
        a.repeat.max(1)
    ));
    out.md("| skip | scene | wall s with it (steps) | wall s without it (steps) | speed-up |");
    out.md("|---|---|---|---|---|");
    out.csv("skip,scene,wall_with_s,steps_with,wall_without_s,steps_without,speedup\n");
    for (name, scene, cfg, with, without) in cases {
        // Interleaved, best of each: the load of a shared machine hits both alike.
        let (mut w1, mut s1, mut w0, mut s0) = (f64::INFINITY, 0, f64::INFINITY, 0);
        let one = pool(1)?;
        for _ in 0..a.repeat.max(1) {
            let (w, s) = one.install(|| timed_run(&cfg, with.0, with.1))?;
            (w1, s1) = if w < w1 { (w, s) } else { (w1, s1) };
            let (w, s) = one.install(|| timed_run(&cfg, without.0, without.1))?;
            (w0, s0) = if w < w0 { (w, s) } else { (w0, s0) };
        }
        out.md(&format!(
            "| {name} | {scene} | {w1:.2} ({s1}) | {w0:.2} ({s0}) | {:.2}x |",
            w0 / w1
        ));
        out.csv(&format!(
            "\"{name}\",\"{scene}\",{w1:.4},{s1},{w0:.4},{s0},{:.4}\n",
            w0 / w1
        ));
    }
    Ok(())
}
