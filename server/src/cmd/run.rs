//! `shellfrag run`: one simulation, written as summary.json, series.csv, fragments.json,
//! events.json and figure3.svg.

use crate::error::CliError;
use indicatif::{ProgressBar, ProgressStyle};
use shellfrag_files::config::{load_product_config, read_config_file, Limits};
use shellfrag_files::cost::{CostLimits, RunCost};
use shellfrag_files::export::Exporter;
use shellfrag_files::figure3_strip::{check_times, run_strip};
use shellfrag_files::output::{write_atomic, RunFiles};
use sim_core::{RunConfig, RunControl, RunSummary, Simulation, Sink, StopReason};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Options of `shellfrag run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Run configuration (JSON). A field it leaves out gets the default of
    /// configs/paper-impact.json (docs/config.md); configs/springs.json is the paper's model.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a field: `--set nodes=20000`, `--set loading.pressure_ratio=1.5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory for summary.json, series.csv, fragments.json, events.json and
    /// figure3.svg.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the paper's Figure 3 picture of the final state (SVG) to this file.
    #[arg(long, value_name = "FILE.svg")]
    pub figure3: Option<PathBuf>,
    /// Also write Figure 3 at these times (R/c, ascending, e.g. `1,2,4,8`) as a strip of the
    /// front hemisphere's projections, the cracks born since the panel before in red, to
    /// DIR/figure3-at.svg.
    #[arg(
        long,
        value_name = "T,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub figure3_at: Option<Vec<f64>>,
    /// Also write a Rerun recording to this file.
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Also write the frames into this directory for ParaView (VTK PolyData shell_NNNNN.vtp
    /// with the time series shell.pvd) and OVITO (extended XYZ shell.xyz); docs/export.md.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Simulated time between exported frames, in R/c (default: the run's frame interval,
    /// `record_interval`, itself by default 1/10 of the breathing period).
    #[arg(
        long,
        value_name = "T",
        requires = "export",
        allow_hyphen_values = true
    )]
    pub export_interval: Option<f64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no summary line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even when the run's cost (time steps, series rows, recording bytes) exceeds the
    /// server's default limits (`serve --max-steps` ...).
    #[arg(long)]
    pub force: bool,
}

pub fn main(args: RunArgs) -> Result<(), CliError> {
    let text = read_config_file(args.config.as_deref())?;
    let cfg = load_product_config(&text, &args.set, &Limits::default())?;
    // Before any work: an --out that cannot be a directory is bad input, not a late failure.
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::bad_input(format!("--out {}: {e}", args.out.display())))?;
    if let Some(times) = &args.figure3_at {
        check_times(times).map_err(|e| CliError::bad_input(format!("--figure3-at: {e}")))?;
    }
    let mut exporter = match &args.export {
        Some(dir) => {
            Some(Exporter::create(dir, args.export_interval, &cfg).map_err(CliError::bad_input)?)
        }
        None => None,
    };
    if let Some(t) = args.threads {
        if t == 0 || t > 1024 {
            return Err(CliError::bad_input(format!(
                "--threads: must be in [1, 1024], got {t}"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .map_err(|e| CliError::failure(format!("thread pool: {e}")))?;
    }
    let mut sim = Simulation::new(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    for w in sim.warnings() {
        tracing::warn!("{w}");
    }
    let cost = RunCost::with_step(&cfg, sim.dt(), sim.mesh().n_nodes());
    if let Err(e) = cost.check(&cfg, &CostLimits::default()) {
        if !args.force {
            return Err(CliError::bad_input(format!(
                "{e}; pass --force to run it anyway"
            )));
        }
        tracing::warn!("{e}; running it as --force asks");
    }
    let summary = simulate(&mut sim, &cfg, &args, exporter.as_mut())?;
    write_results(&mut sim, &summary, &args)?;
    if let Some(e) = &exporter {
        e.result().map_err(CliError::failure)?;
    }
    if !args.quiet {
        eprintln!(
            "{:?} after {} steps ({:.3} R/c) in {:.2} s: {} bonds broken, {} fragments, M_max/M_tot = {:.4}",
            summary.stop_reason,
            summary.steps,
            summary.sim_time_natural,
            summary.wall_s,
            summary.broken_bonds,
            summary.n_fragments,
            summary.m_max_over_m_tot
        );
    }
    if summary.stop_reason == StopReason::Diverged {
        return Err(CliError::failure(
            summary.failure.unwrap_or_else(|| "diverged".into()),
        ));
    }
    Ok(())
}

/// Runs the simulation with the sinks the options ask for (recording, export) and a progress
/// bar on a terminal.
fn simulate(
    sim: &mut Simulation,
    cfg: &RunConfig,
    args: &RunArgs,
    exporter: Option<&mut Exporter>,
) -> Result<RunSummary, CliError> {
    let mut recorder = match &args.rrd {
        Some(path) => Some(
            shellfrag_record::recorder_sink(path, cfg)
                .map_err(|e| CliError::bad_input(format!("--rrd: {e}")))?,
        ),
        None => None,
    };
    let mut sinks: Vec<&mut dyn Sink> = Vec::new();
    if let Some(r) = recorder.as_mut() {
        sinks.push(r.as_mut());
    }
    if let Some(e) = exporter {
        sinks.push(e);
    }
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = show.then(|| {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% of max_time {msg}",
            )
            .expect("valid template"),
        );
        b
    });
    let control = RunControl::default();
    let summary = sim.run_with_progress(&mut sinks, &control, &mut |f| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(summary)
}

/// Writes summary.json, series.csv, fragments.json, events.json and figure3.svg into --out,
/// and the picture where --figure3 says.
fn write_results(
    sim: &mut Simulation,
    summary: &RunSummary,
    args: &RunArgs,
) -> Result<(), CliError> {
    let files =
        RunFiles::of(sim, summary).map_err(|e| CliError::failure(format!("summary.json: {e}")))?;
    files
        .write(&args.out)
        .map_err(|e| CliError::failure(format!("--out {}: {e}", args.out.display())))?;
    if let Some(path) = &args.figure3 {
        std::fs::write(path, &files.figure3)
            .map_err(|e| CliError::failure(format!("--figure3 {}: {e}", path.display())))?;
    }
    if let Some(times) = &args.figure3_at {
        let caption = format!("N = {}, seed {}", summary.n_nodes, summary.config.seed);
        let path = args.out.join("figure3-at.svg");
        write_atomic(&path, run_strip(sim, times, &caption).as_bytes())
            .map_err(|e| CliError::failure(format!("--figure3-at {}: {e}", path.display())))?;
    }
    Ok(())
}
