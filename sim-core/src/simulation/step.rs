//! One time step as named stages:
//!
//! 1. `integrate`: the integrator evaluates the forces once (bonds, dashpots, load) and moves
//!    the nodes; bonds found past their threshold at x_n are reported, not yet removed.
//! 2. `collect`: the chunks' sums (work, dissipation, energies) of this evaluation.
//! 3. `fracture`: the reported bonds leave the network in bond order (a canonical order,
//!    whichever chunk found them), their energy is booked as released, the load hears of it.
//! 4. `account`: on diagnostic steps the scalars at t_n, the ledger's residual and, when its
//!    time has come, a series row.
//! 5. `damp`: with `fragment_damping`, the drag on each node's motion relative to its
//!    fragment's rigid motion ([`crate::dynamics::fragment_damping`]).
//! 6. `load`: the load's own state moves on by dt (a leaking gas's pressure falls).

use super::engine::Simulation;
use super::series::SeriesRow;
use crate::bond::{BeamForces, Network, SpringForces};
use crate::cracks::BrokenBond;
use crate::dynamics::{ForceField, State};
use crate::events::Scalars;
use crate::fragments::label_fragments_into;
use crate::integrator::Integrator;
use std::time::Instant;

/// What this step computes, decided before it runs.
#[derive(Clone, Copy, Debug)]
struct Plan {
    /// Time t_n of the step.
    t_n: f64,
    /// A series row is due.
    sample: bool,
    /// Energies are computed (a sink asked, a row is due, or it is the first step).
    diagnostics: bool,
}

/// The chunk sums of one force evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct StepSums {
    work: f64,
    dissipated: f64,
    kinetic: f64,
    rotational: f64,
    elastic: f64,
    radius_sum: f64,
    broken: usize,
    softened: usize,
}

impl Simulation {
    /// Advances one step. With `diagnostics`, energies at t_n are computed (a series row is
    /// computed anyway when its sample time has come). Returns the number of bonds broken in
    /// this step.
    pub fn advance(&mut self, diagnostics: bool) -> usize {
        if !self.started {
            self.start();
        }
        let plan = self.plan(diagnostics);
        self.integrate(plan);
        let sums = self.collect();
        self.fracture(&sums, plan.t_n);
        self.account(plan, &sums);
        self.ledger.add(sums.work, sums.dissipated);
        self.damp_fragments();
        self.load.elapse(self.dt);
        self.step += 1;
        sums.broken
    }

    /// Starts the integrator from the state at t_0.
    fn start(&mut self) {
        self.with_forces(|integrator, state, forces| integrator.start(state, forces));
        self.started = true;
    }

    /// Calls `f` with the integrator, the state and the network's forces (springs or beams).
    fn with_forces(
        &mut self,
        f: impl FnOnce(&mut dyn Integrator, &mut State, &mut dyn ForceField),
    ) {
        let cfg = &self.cfg;
        let model = &self.model;
        match &self.bonds {
            Network::Beams(bonds) => {
                let mut forces = BeamForces {
                    bonds,
                    load: &self.load,
                    mass: &model.mass,
                    inv_mass: &model.inv_mass,
                    sections: model.beams.as_ref().expect("a beam table has sections"),
                    outs: &mut self.outs,
                    damping: cfg.damping > 0.0 || cfg.rotational_damping > 0.0,
                    vector: self.vector_path,
                };
                f(&mut *self.integrator, &mut self.state, &mut forces);
            }
            Network::Springs(bonds) => {
                let data = model.bond_data(cfg.softening);
                let mut forces = SpringForces {
                    bonds,
                    data: &data,
                    load: &self.load,
                    mass: &model.mass,
                    inv_mass: &model.inv_mass,
                    outs: &mut self.outs,
                    vector: self.vector_path,
                    damping: cfg.damping > 0.0,
                };
                f(&mut *self.integrator, &mut self.state, &mut forces);
            }
        }
    }

    fn plan(&self, diagnostics: bool) -> Plan {
        let t_n = self.time();
        let sample = t_n >= self.next_sample;
        Plan {
            t_n,
            sample,
            diagnostics: diagnostics || sample || self.step == 0,
        }
    }

    fn integrate(&mut self, plan: Plan) {
        let t0 = Instant::now();
        self.with_forces(|integrator, state, forces| {
            integrator.step(state, forces, plan.diagnostics)
        });
        self.counters.kernel_s += t0.elapsed().as_secs_f64();
    }

    /// Stage 5, `damp`: with `fragment_damping`, the drag on the motion relative to each
    /// fragment's rigid motion, after the step (the energy it takes is booked as dissipated,
    /// and so is in the next diagnostic step's balance).
    fn damp_fragments(&mut self) {
        let t = self.time();
        let Some((drag, labels, labelled_at)) = self.fragment_damping.as_mut() else {
            return;
        };
        // (`time` is t_n of the step just taken: the drag starts with the first step at or
        // after the start.)
        if !self.damping_start.acts(t, &self.state.x) {
            return;
        }
        let t0 = Instant::now();
        let broken = self.damage.log.len();
        if broken != *labelled_at {
            label_fragments_into(
                labels,
                labels.len(),
                &self.model.mesh.bonds,
                &self.damage.intact,
            );
            *labelled_at = broken;
        }
        let inertia = self.model.beams.as_ref().map(|b| &b.inertia[..]);
        let removed = drag.apply(labels, &mut self.state, &self.model.mass, inertia, self.dt);
        self.ledger.add(0.0, removed);
        self.counters.fragment_damping_s += t0.elapsed().as_secs_f64();
    }

    fn collect(&mut self) -> StepSums {
        let mut s = StepSums::default();
        for out in &self.outs {
            s.work += out.work;
            s.dissipated += out.dissipated;
            s.kinetic += out.kinetic;
            s.rotational += out.rotational;
            s.elastic += out.elastic;
            s.radius_sum += out.radius_sum;
            self.non_finite |= out.non_finite;
            s.broken += out.broken.len();
            s.softened += out.softened.len();
        }
        s
    }

    /// Removes the bonds that broke in this step, in bond order (it fixes the order of the
    /// survivors in every chunk's list, and so the order in which later forces are summed),
    /// and records the damage of the bonds that softened.
    fn fracture(&mut self, sums: &StepSums, t_n: f64) {
        if sums.softened > 0 {
            self.soften();
        }
        if sums.broken == 0 {
            return;
        }
        let t0 = Instant::now();
        let mut broken = std::mem::take(&mut self.damage.scratch);
        broken.clear();
        for out in &self.outs {
            broken.extend_from_slice(&out.broken);
        }
        broken.sort_unstable_by_key(|b| b.0);
        for &(bond, energy) in &broken {
            self.break_bond(bond, t_n);
            self.ledger.released += energy;
        }
        self.damage.scratch = broken;
        self.fragments.dirty = true;
        self.damage.last_break_time = t_n;
        self.counters.breaking_s += t0.elapsed().as_secs_f64();
    }

    /// The softening law's damage growth of this step, in bond order, and its released energy.
    fn soften(&mut self) {
        let mut grown: Vec<(u32, f64, f64)> = Vec::new();
        for out in &self.outs {
            grown.extend_from_slice(&out.softened);
        }
        grown.sort_unstable_by_key(|g| g.0);
        for &(bond, damage, energy) in &grown {
            self.bonds.set_damage(bond, damage);
            self.ledger.released += energy;
        }
    }

    pub(super) fn break_bond(&mut self, bond: u32, t_n: f64) {
        let b = bond as usize;
        let d = &mut self.damage;
        if !d.intact[b] {
            return;
        }
        d.intact[b] = false;
        d.intact_count -= 1;
        if self.skips.drop_broken_bonds {
            self.bonds.remove(bond);
        } else {
            self.bonds.neutralize(bond);
        }
        self.load.bond_broken(b, &self.model.mesh);
        if self.escape_time.is_none() && self.load.gas_escaped() {
            self.escape_time = Some(t_n);
        }
        d.log.push(BrokenBond {
            bond,
            step: self.step,
            time: t_n,
        });
    }

    /// The scalars at t_n, the ledger's residual and the series row of a diagnostic step.
    fn account(&mut self, plan: Plan, s: &StepSums) {
        if self.step == 0 {
            self.ledger.start(s.work, s.dissipated);
        }
        if !plan.diagnostics {
            return;
        }
        self.counters.diagnostic_steps += 1;
        // The series rows carry fragment statistics; a frame relabels only if a sink asked
        // for fragment ids (a union-find over every bond costs more than a time step).
        if plan.sample || self.step == 0 {
            self.relabel_if_needed();
        }
        let (w, d) = self.ledger.totals(s.work, s.dissipated);
        if self.step == 0 {
            self.ledger.initial = s.kinetic + s.rotational + s.elastic;
        }
        let released = self.ledger.released;
        self.last = Scalars {
            kinetic: s.kinetic,
            elastic: s.elastic,
            work: w,
            dissipated: d,
            released,
            broken_bonds: self.damage.log.len() as u64,
            mean_radius: s.radius_sum / self.state.x.len() as f64,
            rotational: s.rotational,
            ..Scalars::default()
        };
        self.fragments.copy_scalars(&mut self.last);
        self.ledger.residual =
            s.kinetic + s.rotational + s.elastic + d + released - w - self.ledger.initial;
        if plan.sample {
            self.series.push(SeriesRow {
                t: plan.t_n,
                scalars: self.last,
                residual: self.ledger.residual,
                step: self.step,
            });
            self.next_sample =
                crate::events::schedule_after(self.next_sample, self.sample_interval, plan.t_n);
        }
    }
}
