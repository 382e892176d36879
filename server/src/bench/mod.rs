//! `shellfrag bench`: throughput of the time step and of mesh generation, and what a run costs.
//!
//! Bond-updates per second = (intact bonds, summed over the steps) / wall time of the whole
//! steps, breaking and labelling included. Figures are printed as a markdown table and written
//! as CSV; on a shared machine compare ratios measured in one run, not absolute numbers.

mod accuracy;
mod args;
mod frames;
mod paper;
mod report;
mod scaling;
mod setup;
mod skips;
mod throughput;

use crate::error::CliError;
pub use args::{BenchArgs, BenchWhat};
use report::Report;
use shellfrag_files::output::write_atomic;

pub fn main(a: BenchArgs) -> Result<(), CliError> {
    let mut out = Report::default();
    let mut svg = None;
    match a.what {
        BenchWhat::Throughput => throughput::throughput(&a, &mut out)?,
        BenchWhat::Mesh => scaling::mesh(&a, &mut out)?,
        BenchWhat::Scaling => scaling::scaling(&a, &mut out)?,
        BenchWhat::Accuracy => svg = Some(accuracy::accuracy(&a, &mut out)?),
        BenchWhat::Skips => skips::skips(&a, &mut out)?,
        BenchWhat::Frames => frames::frames(&a, &mut out)?,
        BenchWhat::Paper => paper::paper(&a, &mut out)?,
    }
    if let Some(p) = &a.csv {
        write_atomic(p, out.csv_text.as_bytes())
            .map_err(|e| CliError::failure(format!("--csv {}: {e}", p.display())))?;
    }
    if let Some(dir) = &a.out {
        let name = format!("{:?}", a.what).to_lowercase();
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::failure(format!("--out {}: {e}", dir.display())))?;
        let mut files = vec![
            (format!("{name}.md"), out.markdown),
            (format!("{name}.csv"), out.csv_text),
        ];
        if let Some(svg) = svg {
            files.push((format!("{name}.svg"), svg));
        }
        for (f, text) in files {
            let p = dir.join(f);
            write_atomic(&p, text.as_bytes())
                .map_err(|e| CliError::failure(format!("--out {}: {e}", p.display())))?;
        }
    }
    Ok(())
}
