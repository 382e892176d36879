//! The options of `shellfrag bench`.

use std::path::PathBuf;

/// Options of `shellfrag bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum, default_value_t = BenchWhat::Throughput)]
    pub what: BenchWhat,
    /// Node counts (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec![100_000usize])]
    pub nodes: Vec<usize>,
    /// Thread counts to compare (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
    pub threads: Vec<usize>,
    /// Time steps per measurement.
    #[arg(long, default_value_t = 400)]
    pub steps: usize,
    /// Repetitions; the best is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Write the table as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write WHAT.md, WHAT.csv (and WHAT.svg where there is a figure) into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum BenchWhat {
    /// Bond-updates per second of the time step, intact and fragmenting, impact and pressure.
    Throughput,
    /// Wall time of mesh generation (placement, Hilbert sort, triangulation, Voronoi), 1 thread.
    Mesh,
    /// Wall time of a whole run (impact at E0/E* = 1.2 over a fixed 5 R/c) against N, with the
    /// fitted exponent of wall ~ N^x (steps grow like sqrt N, work per step like N: expect 1.5).
    Scaling,
    /// What each skipped piece of work is worth: wall time of a run with the skip against the
    /// same run without it (broken bonds out of the force loop, labelling only after breaks,
    /// no frames without a listener, only the fields asked for, early stops).
    Skips,
    /// Cost of one live-stream frame at a fragmenting state: the simulation thread's copy of
    /// the positions, each wire encoding of positions and fragment ids, a whole frame message.
    Frames,
    /// Run time against error for the integrator (velocity Verlet, Gear) and the time step
    /// (dt_fraction 0.05 .. 0.4): breathing period against 2 pi R sqrt(rho/2E), energy error
    /// of smooth motion and of fragmenting runs, M_max/M_tot and the fragment count over seeds
    /// (mean, 95 % interval) against Gear at the smallest dt; with a figure (--out).
    Accuracy,
    /// What a run of the crack-forming model costs: configs/paper-impact.json (seed 1) at each
    /// N and thread count to its stop, with its CPU seconds, the share of the run after 90 %
    /// of the breaks, and the fragments (and their share of the bonds) whose energy budget is
    /// below half their least breaking energy at the stop, which could sleep.
    Paper,
}
