//! The energy ledger while a run goes: kinetic + elastic + dissipated + released - work -
//! initial = residual, the integration error. The load's work and the dashpots' dissipation
//! are summed per step as sum F . v_n dt (trapezoid rule in time); a broken bond's elastic
//! energy is booked as released when it breaks.

/// The running sums.
#[derive(Clone, Debug, Default)]
pub(super) struct Ledger {
    /// Sums of the per-step work and dissipation of the steps before this one.
    work_sum: f64,
    dissipated_sum: f64,
    /// The first step's, which the trapezoid rule counts half.
    first_work: f64,
    first_dissipated: f64,
    /// Elastic energy of the bonds broken so far (J).
    pub released: f64,
    /// Kinetic + elastic energy at t_0 (J).
    pub initial: f64,
    /// The balance at the last diagnostic step (J).
    pub residual: f64,
}

impl Ledger {
    /// Remembers the first step's work and dissipation (call at step 0).
    pub fn start(&mut self, work: f64, dissipated: f64) {
        self.first_work = work;
        self.first_dissipated = dissipated;
    }

    /// W(t_n) and D(t_n) with this step's work and dissipation (trapezoid rule:
    /// sum_{k<n} w_k + w_n / 2 - w_0 / 2).
    pub fn totals(&self, work: f64, dissipated: f64) -> (f64, f64) {
        (
            self.work_sum + 0.5 * (work - self.first_work),
            self.dissipated_sum + 0.5 * (dissipated - self.first_dissipated),
        )
    }

    /// Adds this step's work and dissipation to the sums (call once per step, after
    /// [`Ledger::totals`]).
    pub fn add(&mut self, work: f64, dissipated: f64) {
        self.work_sum += work;
        self.dissipated_sum += dissipated;
    }

    /// The energy put in up to work `w`: initial energy plus the load's work so far.
    pub fn imparted(&self, w: f64) -> f64 {
        self.initial + w.max(0.0)
    }
}
