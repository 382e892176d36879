//! Configs at the edges of their ranges end, or are refused naming the field: no loop of the
//! run or of a schedule can stall.

use sim_core::config::{Loading, RunConfig};
use sim_core::{schedule_after, RunControl, Simulation, StopReason};
use std::time::{Duration, Instant};

#[test]
fn a_schedule_passes_any_time_whatever_its_interval() {
    // As the sinks always summed: 0, 0.1, 0.2, ...
    let mut next = 0.0;
    let mut sum = 0.0f64;
    for k in 0..30 {
        let t = k as f64 * 0.07;
        next = schedule_after(next, 0.1, t);
        while sum <= t {
            sum += 0.1;
        }
        assert_eq!(next.to_bits(), sum.to_bits(), "at t = {t}");
    }
    // Below the float spacing at t (and zero): the schedule jumps just past t.
    for interval in [0.0, 1e-300, 1e-17] {
        let n = schedule_after(0.5, interval, 1.0);
        assert!(n > 1.0 && n < 1.0 + 1e-12, "{interval}: {n}");
    }
}

#[test]
fn a_wave_speed_that_overflows_is_refused_naming_density() {
    let cfg = RunConfig {
        nodes: 100,
        young: 1e15,
        density: 1e-320,
        ..RunConfig::default()
    };
    let e = cfg.validate().unwrap_err();
    assert_eq!(e.field, "density");
    assert!(e.message.contains("young / density"), "{e}");
    // Numbers in messages are short: no 300-digit expansions.
    assert!(e.message.len() < 160, "{e}");
    let e = RunConfig {
        radius: 1e300,
        ..RunConfig::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.message, "must be in (0, 1000000000], got 1e300");
}

#[test]
fn a_time_step_too_small_to_advance_is_refused_at_setup() {
    let cfg = RunConfig {
        nodes: 50,
        dt_fraction: 1e-320,
        ..RunConfig::default()
    };
    match Simulation::new(&cfg) {
        Err(sim_core::simulation::SetupError::Config(e)) => assert_eq!(e.field, "dt_fraction"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("dt_fraction 1e-320 was accepted"),
    }
}

#[test]
fn a_sample_interval_below_the_step_samples_each_step_once_and_ends() {
    let cfg = RunConfig {
        nodes: 50,
        max_time: 0.5,
        sample_interval: Some(1e-300),
        loading: Loading::impact(0.0),
        ..RunConfig::default()
    };
    let t0 = Instant::now();
    let mut sim = Simulation::new(&cfg).unwrap();
    let s = sim.run(&mut [], &RunControl::default());
    assert!(t0.elapsed() < Duration::from_secs(20));
    assert_eq!(s.stop_reason, StopReason::TimeLimit);
    assert!(sim.series().len() as u64 <= s.steps + 1);
}

#[test]
fn a_cancelled_run_reports_how_far_it_got() {
    let cfg = RunConfig {
        nodes: 50,
        max_time: 1000.0,
        loading: Loading::impact(0.0),
        ..RunConfig::default()
    };
    let control = RunControl::default();
    control
        .cancel
        .store(true, std::sync::atomic::Ordering::Relaxed);
    let mut last = f64::NAN;
    let s = Simulation::new(&cfg)
        .unwrap()
        .run_with_progress(&mut [], &control, &mut |p| last = p);
    assert_eq!(s.stop_reason, StopReason::Cancelled);
    assert!(last < 0.01, "progress {last}");
}
