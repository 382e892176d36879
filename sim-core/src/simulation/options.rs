//! What a caller sets on a run besides its configuration: how to cancel it, and which work
//! the pipeline may skip.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How a caller stops a running [`Simulation::run`]: set `cancel` from any thread and the run
/// ends after the current step with [`crate::StopReason::Cancelled`].
#[derive(Clone, Default)]
pub struct RunControl {
    pub cancel: Arc<AtomicBool>,
}

/// Work the pipeline skips when a scene does not need it, all on by default. Switching one off
/// only costs time (results stay correct); `shellfrag bench skips` measures what each is worth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Skips {
    /// Broken bonds leave the force loop (off: they stay as force-free entries), so a node
    /// with no intact bond left does no bond work at all (it moves ballistically).
    pub drop_broken_bonds: bool,
    /// Fragments are relabelled only when bonds broke since the last labelling (off: at every
    /// diagnostic step and frame).
    pub relabel_only_after_breaks: bool,
    /// Stop once every bond is broken or none broke for `quiet_time` (off: run to `max_time`).
    pub early_stop: bool,
}

impl Default for Skips {
    fn default() -> Self {
        Skips {
            drop_broken_bonds: true,
            relabel_only_after_breaks: true,
            early_stop: true,
        }
    }
}
