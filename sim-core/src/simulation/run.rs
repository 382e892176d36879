//! The run loop: steps until a stop rule fires, feeding the sinks the frames they ask for,
//! then a final diagnostic step and the summary.

use super::engine::Simulation;
use super::options::RunControl;
use crate::crack_events::EventCounts;
use crate::cracks::CrackStats;
use crate::events::{Frame, FrameNeed, Sink, Topology};
use crate::fragments::fragment_masses;
use crate::observables::FragmentStats;
use crate::speed_stats::TipSpeedStats;
use crate::summary::{AppliedLoad, EnergyLedger, RunSummary, StopReason, MODEL_VERSION};
use std::sync::atomic::Ordering;
use std::time::Instant;

impl Simulation {
    /// Runs to a stop with the given sinks; returns the summary.
    pub fn run(&mut self, sinks: &mut [&mut dyn Sink], control: &RunControl) -> RunSummary {
        self.run_with_progress(sinks, control, &mut |_| {})
    }

    /// As [`Simulation::run`], calling `progress` with the fraction of `max_time` done now and then.
    pub fn run_with_progress(
        &mut self,
        sinks: &mut [&mut dyn Sink],
        control: &RunControl,
        progress: &mut dyn FnMut(f64),
    ) -> RunSummary {
        let wall = Instant::now();
        self.start_sinks(sinks);
        let t_max = self.cfg.max_time * self.units.transit_time;
        let mut needs: Vec<FrameNeed> = vec![FrameNeed::NONE; sinks.len()];
        let reason = loop {
            let t_n = self.time();
            let mut need = FrameNeed::NONE;
            for (k, s) in sinks.iter_mut().enumerate() {
                needs[k] = s.need(self.step, t_n);
                need = need.merge(needs[k]);
            }
            self.advance(need.frame);
            if need.frame {
                self.emit_frame(sinks, &needs, need.fragment_ids, t_n);
            }
            if self.step.is_multiple_of(64) {
                progress((t_n / t_max).min(1.0));
            }
            if let Some(r) = self.stop_reason(control) {
                break r;
            }
        };
        // A final diagnostic step, so the last frame, the ledger and the labels agree.
        let t_n = self.time();
        if reason != StopReason::Diverged {
            self.advance(true);
        }
        self.refresh_fragment_scalars();
        let summary = self.summary(reason, wall.elapsed().as_secs_f64());
        let frame = self.frame(t_n, true);
        for s in sinks.iter_mut() {
            s.finish(&frame, &summary);
        }
        // Done means the whole run for a stop rule that ends it; a cancelled or diverged run
        // got as far as its time.
        let done = match reason {
            StopReason::Cancelled | StopReason::Diverged => (t_n / t_max).min(1.0),
            _ => 1.0,
        };
        progress(done);
        summary
    }

    fn start_sinks(&self, sinks: &mut [&mut dyn Sink]) {
        let topo = Topology {
            mesh: &self.model.mesh,
            mass: &self.model.mass,
            dt: self.dt,
            max_time: self.cfg.max_time * self.units.transit_time,
            transit_time: self.units.transit_time,
            plate_height: self.load.plate().map(|p| p.height),
        };
        for s in sinks.iter_mut() {
            s.start(&topo);
        }
    }

    /// The frame of the step just done (time `t_n`), with fragment ids if `ids`.
    fn frame(&self, t_n: f64, ids: bool) -> Frame<'_> {
        Frame {
            step: self.step.saturating_sub(1),
            time: t_n,
            positions: &self.state.x_at_forces,
            velocities: &self.state.v,
            broken: &self.damage.log,
            fragment_ids: ids.then_some(&self.fragments.labels[..]),
            fragments_version: self.fragments.version,
            scalars: self.last,
        }
    }

    /// Hands the frame of the step just done to the sinks that asked for it.
    fn emit_frame(&mut self, sinks: &mut [&mut dyn Sink], needs: &[FrameNeed], ids: bool, t: f64) {
        let ts = Instant::now();
        if ids {
            self.refresh_fragment_scalars();
        }
        let frame = self.frame(t, ids);
        for (k, s) in sinks.iter_mut().enumerate() {
            if needs[k].frame {
                s.frame(&frame);
            }
        }
        self.counters.sinks_s += ts.elapsed().as_secs_f64();
    }

    /// Why the run should stop now, if it should (checked after a step).
    fn stop_reason(&mut self, control: &RunControl) -> Option<StopReason> {
        let units = self.units.clone();
        let t = self.time();
        if control.cancel.load(Ordering::Relaxed) {
            return Some(StopReason::Cancelled);
        }
        let residual = self.ledger.residual;
        if self.non_finite || !residual.is_finite() {
            return Some(StopReason::Diverged);
        }
        // Relative to the energy put in, with a floor of 1e-9 E* so that round-off of a run
        // with (almost) nothing imparted is not taken for a blow-up.
        let scale = self.imparted_energy().max(1e-9 * units.e_star);
        if self.step > 1 && residual.abs() > 0.05 * scale {
            return Some(StopReason::Diverged);
        }
        if self.damage.intact_count == 0 && self.skips.early_stop {
            return Some(StopReason::AllBondsBroken);
        }
        let quiet = t - self.damage.last_break_time >= self.cfg.quiet_time * units.transit_time;
        if quiet && self.skips.early_stop && self.fragments_at_rest(t) {
            return Some(StopReason::Relaxed);
        }
        if t >= self.cfg.max_time * units.transit_time {
            return Some(StopReason::TimeLimit);
        }
        None
    }

    /// With `relax_fraction` f: whether the fragments' internal kinetic energy has fallen
    /// below f times the energy put in (checked once per sample interval); without: true.
    fn fragments_at_rest(&mut self, t: f64) -> bool {
        let Some(f) = self.cfg.relax_fraction else {
            return true;
        };
        let due = self
            .relax_check
            .is_none_or(|(at, _)| t - at >= self.sample_interval);
        if due {
            let internal = self.internal_kinetic_energy();
            self.relax_check = Some((t, internal));
        }
        let internal = self.relax_check.map_or(f64::INFINITY, |c| c.1);
        internal < f * self.imparted_energy()
    }

    /// The summary of the run so far.
    pub fn summary(&mut self, reason: StopReason, wall_s: f64) -> RunSummary {
        self.relabel_if_needed();
        let units = self.units.clone();
        let masses: Vec<f64> = fragment_masses(&self.fragments.labels, &self.model.mass)
            .iter()
            .map(|f| f.1)
            .collect();
        let stats = FragmentStats::from_masses(&masses);
        let imparted = self.imparted_energy();
        let s = self.last;
        let failure = (reason == StopReason::Diverged).then(|| self.divergence_message());
        let v0 = self.cfg.impact_velocity();
        let p0 = self.cfg.pressure();
        let residual = self.ledger.residual;
        let internal_kinetic = self.internal_kinetic_energy();
        let events = self.crack_events();
        let mut cracks = CrackStats::new(
            &self.model.mesh,
            &self.damage.log,
            &self.fragments.labels,
            units.transit_time,
        );
        cracks.tip_speed = TipSpeedStats::of(
            events.iter().filter_map(|e| e.tip_speed),
            units.wave_speed,
            crate::wave_speeds::measured(&self.cfg),
        );
        RunSummary {
            model_version: MODEL_VERSION,
            config: self.cfg.clone(),
            n_nodes: self.model.mesh.n_nodes(),
            n_bonds: self.model.mesh.bonds.len(),
            n_triangles: self.model.mesh.triangles.len(),
            steps: self.step,
            sim_time: self.time(),
            sim_time_natural: self.time() / units.transit_time,
            dt: self.dt,
            dt_stable: self.model.dt_stable,
            wall_s,
            threads: rayon::current_num_threads(),
            stop_reason: reason,
            failure,
            broken_bonds: self.damage.log.len() as u64,
            n_fragments: stats.n_fragments,
            m_max_over_m_tot: stats.m_max_over_m_tot,
            mbar: stats.mbar,
            fragment_masses: masses,
            internal_kinetic,
            fragment_damping_started: self
                .cfg
                .fragment_damping_after_contact
                .and(self.damping_start.started)
                .map(|t| t / units.transit_time),
            cracks,
            events: EventCounts::of(&events),
            energy: EnergyLedger {
                kinetic: s.kinetic,
                rotational: s.rotational,
                elastic: s.elastic,
                work: s.work,
                dissipated: s.dissipated,
                released: s.released,
                initial: self.ledger.initial,
                imparted,
                residual,
                relative_residual: residual.abs() / imparted.max(1e-300),
            },
            load: AppliedLoad {
                velocity: v0,
                energy_ratio: (v0 / units.v_star).powi(2),
                pressure: p0,
                pressure_ratio: p0 / units.p_star,
                final_pressure_ratio: self.load.pressure().unwrap_or(0.0) / units.p_star,
                escape_time: self.escape_time.map(|t| t / units.transit_time),
            },
            natural_units: units,
            counters: self.counters,
            warnings: self.warnings.clone(),
        }
    }

    fn divergence_message(&self) -> String {
        format!(
            "diverged at step {} (t = {:.4e} s): {}; the time step dt = {:.3e} s is too large, try dt_fraction <= {:.3}",
            self.step,
            self.time(),
            if self.non_finite {
                "a position or velocity became non-finite"
            } else {
                "the energy residual exceeded 5 % of the imparted energy"
            },
            self.dt,
            (self.cfg.dt_fraction * 0.5).min(0.5)
        )
    }
}
