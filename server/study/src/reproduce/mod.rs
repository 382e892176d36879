//! Reproducing the paper: the two sweeps of a preset (impact and pressure), their analysis,
//! a few sensitivity sweeps, and `OUT/report.md`.
//!
//! Sweeps go to OUT/sweeps/*.csv and are resumable: running the same preset again after an
//! interruption redoes only the missing runs. A preset's sharded sweeps (the paper's
//! N = 4 x 10^4) run only with `shard`, each shard into OUT/sweeps/NAME.shard-I-of-N.csv;
//! every other invocation analyses the shard files present and reports what is missing.

pub mod presets;
mod referee;
mod report;
mod sharded;

use crate::analysis::{Dataset, DatasetResult, Options};
use crate::analyze::{run_analysis, summary_text, AnalysisSpec};
use crate::error::StudyError;
use crate::loads::parse_loads;
use crate::sweep::{run_config, run_sweep, Shard, SweepSpec};
use presets::{preset, Preset, PresetName, PresetSweep};
use sharded::{failed_checks, shard_csv, sharded_files, sharded_parts, ShardedPart};
use shellfrag_files::output::write_atomic;
use sim_core::Simulation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to reproduce and where.
#[derive(Clone, Debug)]
pub struct ReproduceSpec {
    pub preset: PresetName,
    /// Output directory (report.md, analysis.json, figures/, sweeps/).
    pub out: PathBuf,
    /// Runs executed at the same time; `None`: the number of cores.
    pub jobs: Option<usize>,
    /// Run the sensitivity sweeps (N, damping, placement, dt, venting) too.
    pub variants: bool,
    /// Fail when a qualitative check fails (the report marks it either way).
    pub check: bool,
    /// Run only this shard of the preset's sharded sweeps (and nothing else).
    pub shard: Option<Shard>,
}

/// Runs one shard of every sharded sweep of the preset.
fn run_shard(
    p: &Preset,
    spec: &ReproduceSpec,
    shard: Shard,
    dir: &Path,
    jobs: usize,
) -> Result<(), StudyError> {
    if p.sharded.is_empty() {
        return Err(StudyError::Input(format!(
            "--shard: the preset `{}` has no sharded sweeps",
            p.name
        )));
    }
    for m in &p.sharded {
        eprintln!(
            "reproduce: shard {}/{} of {} ({} × {} realizations, N = {})",
            shard.index, shard.count, m.name, m.loads, m.realizations, m.nodes
        );
        let s = SweepSpec {
            shard,
            out: shard_csv(dir, m.name, shard),
            ..sweep_spec(p, m, dir, jobs)?
        };
        run_sweep(&s)?;
    }
    eprintln!(
        "reproduce: shard {}/{} done; `shellfrag reproduce --preset {} --out {}` analyses what is present",
        shard.index,
        shard.count,
        p.name,
        spec.out.display()
    );
    Ok(())
}

fn sweep_spec(
    p: &Preset,
    s: &PresetSweep,
    dir: &Path,
    jobs: usize,
) -> Result<SweepSpec, StudyError> {
    Ok(SweepSpec {
        base: s.base_config(p),
        kind: s.kind,
        loads: parse_loads(s.loads).map_err(StudyError::Input)?,
        raw: false,
        realizations: s.realizations,
        seed0: 1,
        shard: Shard::ALL,
        out: dir.join(format!("{}.csv", s.name)),
        jobs: Some(jobs),
        refine: s.refine,
        refine_with: Vec::new(),
        quiet: false,
    })
}

fn analysis_spec(p: &Preset, inputs: Vec<PathBuf>, out: PathBuf, bootstrap: usize) -> AnalysisSpec {
    AnalysisSpec {
        inputs,
        out,
        options: Options {
            window_above: p.window_above,
            window_below: p.window_below,
            bootstrap,
            ..Options::default()
        },
    }
}

/// CPU seconds recorded in the rows of every dataset.
fn cpu_s(results: &[(Dataset, DatasetResult)]) -> f64 {
    results.iter().fold(0.0, |a, (d, _)| a + d.cpu_s())
}

/// Runs the preset's sweeps, analyses them and writes the report.
pub fn reproduce(spec: &ReproduceSpec) -> Result<(), StudyError> {
    let p = preset(spec.preset);
    let t0 = Instant::now();
    let sweeps = spec.out.join("sweeps");
    std::fs::create_dir_all(&sweeps).map_err(|e| StudyError::io(&sweeps, e))?;
    let jobs = spec
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if let Some(shard) = spec.shard {
        return run_shard(&p, spec, shard, &sweeps, jobs);
    }
    let mut inputs = Vec::new();
    let mut refined = Vec::new();
    let (mut ran, mut skipped) = (0usize, 0usize);
    for m in &p.main {
        eprintln!(
            "reproduce: sweep {} ({} + {} refined × {} realizations, N = {})",
            m.name, m.loads, m.refine, m.realizations, m.nodes
        );
        let s = sweep_spec(&p, m, &sweeps, jobs)?;
        let o = run_sweep(&s)?;
        (ran, skipped) = (ran + o.ran, skipped + o.skipped);
        inputs.push(s.out);
        refined.push(o.refined);
    }
    let shard_files = sharded_files(&p, &sweeps)?;
    inputs.extend(shard_files.iter().flatten().cloned());
    let mut variant_inputs = Vec::new();
    if spec.variants {
        for v in &p.variants {
            eprintln!("reproduce: sensitivity sweep {} ({})", v.spec.name, v.label);
            let s = sweep_spec(&p, &v.spec, &sweeps, jobs)?;
            let o = run_sweep(&s)?;
            (ran, skipped) = (ran + o.ran, skipped + o.skipped);
            variant_inputs.push((v.clone(), s.out));
        }
    }
    let (out, results) = run_analysis(&analysis_spec(&p, inputs, spec.out.clone(), p.bootstrap))?;
    let sharded = sharded_parts(&p, shard_files, &results)?;
    // The analysed runs are the main sweeps' and the sharded ones'.
    let cpu_sharded = sharded.iter().fold(0.0, |a, s| a + s.cpu_s);
    let mut cpu_all = cpu_s(&results);
    let cpu_main = cpu_all - cpu_sharded;
    let mut variants = Vec::new();
    for (v, csv) in variant_inputs {
        let dir = spec.out.join("variants").join(v.spec.name);
        let (o, vr) = run_analysis(&analysis_spec(&p, vec![csv], dir, 50))?;
        cpu_all += cpu_s(&vr);
        variants.push((v, o));
    }
    let runs: usize = results
        .iter()
        .map(|(d, _)| d.runs.len() + d.diverged)
        .sum::<usize>()
        + variants.iter().map(|(_, o)| o.n_runs).sum::<usize>();
    let failed = failed_checks(&out, &sharded);
    let pictures = figure3_pictures(&p, &results, &sharded, &spec.out)?;
    // Everything this invocation did: its sweeps, the analysis and the Figure 3 runs.
    let wall = t0.elapsed().as_secs_f64();
    let text = report::report(
        &p,
        &out,
        (&results, &pictures),
        (&refined, &sharded),
        &variants,
        (wall, cpu_main, cpu_all, cpu_sharded),
        (runs, ran, skipped),
        jobs,
        &failed,
    );
    let rp = spec.out.join("report.md");
    write_atomic(&rp, text.as_bytes()).map_err(|e| StudyError::io(&rp, e))?;
    eprint!("{}", summary_text(&out));
    eprintln!("reproduce: wrote {} in {:.0} s", rp.display(), wall);
    if !failed.is_empty() && spec.check {
        return Err(StudyError::Failure(format!(
            "qualitative checks failed: {}",
            failed.join("; ")
        )));
    }
    Ok(())
}

/// The Figure 3 picture of seed 1 at the broken load nearest each dataset's x_c
/// ([`referee::critical_load`]), as
/// figures/figure3_KIND_N.svg (kept if already drawn for that load: a run is deterministic).
/// A sharded sweep gets one once all its runs are present.
fn figure3_pictures(
    p: &Preset,
    results: &[(Dataset, DatasetResult)],
    sharded: &[ShardedPart],
    out: &Path,
) -> Result<Vec<String>, StudyError> {
    let complete = sharded
        .iter()
        .filter(|s| s.runs >= s.expected)
        .map(|s| &s.sweep);
    let mut names = Vec::new();
    for (ds, r) in results {
        let (Some(x), Some(sweep)) = (
            &r.x_c,
            p.main
                .iter()
                .chain(complete.clone())
                .find(|m| m.kind.name() == ds.kind && m.nodes == ds.n_nodes),
        ) else {
            continue;
        };
        let Some(li) = referee::critical_load(&r.curves, x.value) else {
            continue;
        };
        let name = format!("figures/figure3_{}_{}.svg", ds.kind, ds.n_nodes);
        let (path, stamp) = (out.join(&name), out.join(format!("{name}.load")));
        let key = format!("{} 1", ds.loads[li]);
        if !(path.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == key)) {
            let cfg = run_config(&sweep.base_config(p), sweep.kind, false, ds.loads[li], 1)?;
            let mut sim = Simulation::new(&cfg).map_err(|e| StudyError::Input(e.to_string()))?;
            let summary = sim.run(&mut [], &Default::default());
            let svg = shellfrag_files::figure3::run_picture(&mut sim, &summary);
            write_atomic(&path, svg.as_bytes()).map_err(|e| StudyError::io(&path, e))?;
            write_atomic(&stamp, key.as_bytes()).map_err(|e| StudyError::io(&stamp, e))?;
        }
        names.push(name);
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::RunConfig;

    #[test]
    fn presets_parse() {
        for name in [PresetName::Quick, PresetName::Paper] {
            let p = preset(name);
            let sweeps = p.main.iter().chain(&p.sharded);
            for s in sweeps.chain(p.variants.iter().map(|v| &v.spec)) {
                let spec = sweep_spec(&p, s, Path::new("/tmp"), 1).unwrap();
                run_config(&spec.base, s.kind, false, 1.0, 1).unwrap();
            }
        }
    }

    /// The paper preset runs the committed crack-forming config (only N and the load change).
    #[test]
    fn the_paper_preset_starts_from_configs_paper_impact_json() {
        let p = preset(PresetName::Paper);
        let file = RunConfig::from_json(include_str!("../../../../configs/paper-impact.json"));
        for s in p.main.iter().chain(&p.sharded) {
            let cfg = s.base_config(&p);
            assert_eq!(cfg.bond_model, sim_core::config::BondModel::Beam);
            assert_eq!(
                RunConfig {
                    nodes: 10_000,
                    ..cfg
                },
                file.clone().unwrap()
            );
        }
    }

    #[test]
    fn settings_read_as_the_overrides_they_stand_for() {
        let p = preset(PresetName::Quick);
        let cfg = p.main[0].base_config(&p);
        assert_eq!((cfg.damping, cfg.dt_fraction, cfg.nodes), (0.1, 0.2, 2000));
        let text: Vec<String> = p.base.iter().map(|s| s.to_string()).collect();
        assert_eq!(
            text,
            ["damping=0.1", "loading.vent=true", "dt_fraction=0.2"]
        );
        // The same as the overrides on the defaults.
        let overrides: Vec<String> = text.iter().cloned().chain(["nodes=2000".into()]).collect();
        let value = shellfrag_files::config::config_value("{}", &overrides).unwrap();
        assert_eq!(shellfrag_files::config::config_shape(value).unwrap(), cfg);
    }
}
