//! The model-variant study: each variant of the model (a set of config fields over a common
//! base) swept by impact and by pressure around its critical load, the crack diagnostics at
//! the critical point, the character of the M_max/M_tot fall, a quick tau, and the Figure 3
//! pictures of both loadings at their critical points.
//!
//! Sweeps go to OUT/{variant}-{kind}.csv through [`crate::sweep`], so an interrupted study
//! resumes where it stopped; the pictures are OUT/{variant}-{kind}.svg (one rerun of the first
//! seed at the load nearest the critical point); the report is OUT/report.md, and with
//! `report` also written into a document between two marker lines (the text around them is
//! kept: the prose that reads the numbers).

mod file;
mod measure;
mod report;

pub use file::{Variant, VariantFile};

use crate::error::StudyError;
use crate::loads::LoadKind;
use crate::sweep::{run_sweep, Shard, SweepSpec};
use measure::{measure, Measured};
use shellfrag_files::output::write_atomic;
use sim_core::{RunConfig, Simulation};
use std::path::{Path, PathBuf};

/// What the study runs and where.
#[derive(Clone, Debug)]
pub struct VariantSpec {
    pub file: VariantFile,
    /// Output directory.
    pub out: PathBuf,
    /// A document to write the report into, between `<!-- variants:begin -->` and
    /// `<!-- variants:end -->` (the pictures are copied next to it, into img/variants/).
    pub report: Option<PathBuf>,
    /// Runs executed at the same time; `None`: the number of cores.
    pub jobs: Option<usize>,
    /// Only these variants (all when empty).
    pub only: Vec<String>,
}

/// One sweep of the study: a variant under one loading.
struct Part<'a> {
    variant: &'a Variant,
    kind: LoadKind,
    loads: &'a [f64],
}

impl Part<'_> {
    fn stem(&self) -> String {
        format!("{}-{}", self.variant.name, self.kind.name())
    }
}

/// Runs the study's sweeps, measures them, draws the pictures and writes the report.
pub fn run_variants(spec: &VariantSpec) -> Result<(), StudyError> {
    let f = &spec.file;
    for name in &spec.only {
        if !f.variants.iter().any(|v| &v.name == name) {
            return Err(StudyError::Input(format!("--only: no variant `{name}`")));
        }
    }
    std::fs::create_dir_all(&spec.out).map_err(|e| StudyError::io(&spec.out, e))?;
    let mut parts = Vec::new();
    for v in f.variants.iter() {
        if !spec.only.is_empty() && !spec.only.contains(&v.name) {
            continue;
        }
        for (kind, loads) in [
            (LoadKind::Impact, &v.impact),
            (LoadKind::Pressure, &v.pressure),
        ] {
            if !loads.is_empty() {
                parts.push(Part {
                    variant: v,
                    kind,
                    loads,
                });
            }
        }
    }
    let mut results = Vec::new();
    for p in &parts {
        let csv = spec.out.join(format!("{}.csv", p.stem()));
        let base = f.config(p.variant)?;
        eprintln!(
            "variants: {} ({} loads x {} seeds)",
            p.stem(),
            p.loads.len(),
            f.realizations
        );
        run_sweep(&SweepSpec {
            base: base.clone(),
            kind: p.kind,
            loads: p.loads.to_vec(),
            raw: false,
            realizations: f.realizations,
            seed0: f.seed0,
            shard: Shard::ALL,
            out: csv.clone(),
            jobs: spec.jobs,
            refine: 0,
            refine_with: Vec::new(),
            quiet: true,
        })?;
        let m = measure(&csv)?;
        let picture = picture(&spec.out, p, &base, &m, f.seed0)?;
        results.push(report::Row {
            variant: p.variant,
            kind: p.kind,
            measured: m,
            picture,
        });
    }
    let text = report::markdown(f, &results);
    let path = spec.out.join("report.md");
    write_atomic(&path, text.as_bytes()).map_err(|e| StudyError::io(&path, e))?;
    if let Some(doc) = &spec.report {
        report::write_into(doc, f, &results, &spec.out)?;
    }
    Ok(())
}

/// The Figure 3 picture of the first seed at the load nearest the critical point (kept if
/// already drawn: a run is deterministic).
fn picture(
    out: &Path,
    p: &Part,
    base: &RunConfig,
    m: &Measured,
    seed: u64,
) -> Result<Option<String>, StudyError> {
    let Some(load) = m.critical_load() else {
        return Ok(None);
    };
    let name = format!("{}.svg", p.stem());
    let path = out.join(&name);
    let stamp = out.join(format!("{}.svg.load", p.stem()));
    let key = format!("{load} {seed}");
    if path.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == key) {
        return Ok(Some(name));
    }
    let cfg = crate::sweep::run_config(base, p.kind, false, load, seed)?;
    let mut sim = Simulation::new(&cfg).map_err(|e| StudyError::Input(e.to_string()))?;
    let summary = sim.run(&mut [], &Default::default());
    let svg = shellfrag_files::figure3::run_picture(&mut sim, &summary);
    write_atomic(&path, svg.as_bytes()).map_err(|e| StudyError::io(&path, e))?;
    write_atomic(&stamp, key.as_bytes()).map_err(|e| StudyError::io(&stamp, e))?;
    Ok(Some(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(variants: &str) -> String {
        format!(
            r#"{{"nodes": 200, "realizations": 2, "base": {{"max_time": 3}}, "variants": [{variants}]}}"#
        )
    }

    #[test]
    fn the_study_file_is_checked_before_anything_runs() {
        let ok = VariantFile::parse(&file(
            r#"{"name": "beams", "about": "x", "set": {"bond_model": "beam"}, "impact": [0.3]}"#,
        ))
        .unwrap();
        let cfg = ok.config(&ok.variants[0]).unwrap();
        assert_eq!((cfg.nodes, cfg.max_time), (200, 3.0));
        let err = |v: &str| VariantFile::parse(&file(v)).unwrap_err().to_string();
        assert!(err(r#"{"name": "a b", "about": ""}"#).contains("name `a b`"));
        assert!(
            err(r#"{"name": "a", "about": ""}, {"name": "a", "about": ""}"#).contains("unique")
        );
        assert!(err(r#"{"name": "a", "about": "", "impact": [0]}"#).contains("loads must be > 0"));
        let e = err(r#"{"name": "a", "about": "", "set": {"damping": -1}}"#);
        assert!(e.contains("variants[a]") && e.contains("damping"), "{e}");
        assert!(err(r#"{"name": "a", "about": "", "typo": 1}"#).contains("typo"));
    }
}
