//! `shellfrag run --export DIR`: the run's frames for ParaView and OVITO, written as it runs.
//!
//! In DIR: `shell_NNNNN.vtp` per frame (VTK XML PolyData, ASCII, [`vtp`]) with `shell.pvd`,
//! their time series (a ParaView collection), and `shell.xyz`, every frame in one extended
//! XYZ file ([`xyz`]). Each frame has the nodes' positions (m), velocities (m/s, the ones
//! fragments.json uses), fragment ids and masses (kg); the .vtp files also hold the bonds
//! broken so far as line cells. Frames come every `interval` of simulated time from t = 0,
//! plus the final state; times in the files are in R/c.

pub mod nodes;
pub mod vtp;
pub mod xyz;

use crate::cost::frame_interval;
use nodes::FrameNodes;
use sim_core::{schedule_after, Frame, FrameNeed, RunConfig, RunSummary, Sink, Topology};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The file names in the export directory.
pub const PVD_FILE: &str = "shell.pvd";
pub const XYZ_FILE: &str = "shell.xyz";

/// The .vtp file of frame `k`.
pub fn vtp_file(k: usize) -> String {
    format!("shell_{k:05}.vtp")
}

/// Writes the frames of a run into a directory (a [`Sink`]). A write that fails is kept
/// ([`Exporter::result`] returns it) and ends the export; the run goes on.
pub struct Exporter {
    dir: PathBuf,
    /// Frame interval and the next frame time (s).
    interval: f64,
    next_frame: f64,
    due: bool,
    transit_time: f64,
    mass: Vec<f64>,
    bonds: Vec<[u32; 2]>,
    xyz: Option<BufWriter<File>>,
    /// (time in R/c, file name) of every frame written.
    frames: Vec<(f64, String)>,
    last_step: Option<u64>,
    error: Option<String>,
}

impl Exporter {
    /// An exporter into `dir` (created if needed) with a frame every `interval` R/c (default:
    /// the run's frame interval, [`frame_interval`]). Errors name the option: `--export` for
    /// a directory that cannot be written, `--export-interval` for an interval that is not a
    /// positive number.
    pub fn create(dir: &Path, interval: Option<f64>, cfg: &RunConfig) -> Result<Exporter, String> {
        let units = cfg.natural_units();
        let interval = match interval {
            Some(t) if t.is_finite() && t > 0.0 => t * units.transit_time,
            Some(t) => {
                return Err(format!(
                    "--export-interval: must be a number > 0 (R/c), got {t}"
                ))
            }
            None => frame_interval(cfg),
        };
        let cannot = |e: std::io::Error| format!("--export {}: {e}", dir.display());
        std::fs::create_dir_all(dir).map_err(cannot)?;
        let xyz = File::create(dir.join(XYZ_FILE)).map_err(cannot)?;
        Ok(Exporter {
            dir: dir.to_path_buf(),
            interval,
            next_frame: 0.0,
            due: false,
            transit_time: units.transit_time,
            mass: Vec::new(),
            bonds: Vec::new(),
            xyz: Some(BufWriter::new(xyz)),
            frames: Vec::new(),
            last_step: None,
            error: None,
        })
    }

    /// The frames written: (time in R/c, .vtp file name).
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }

    /// The first write that failed, naming the file, if one did.
    pub fn result(&self) -> Result<(), String> {
        match &self.error {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    fn write_frame(&mut self, f: &Frame) -> Result<(), String> {
        let Some(ids) = f.fragment_ids else {
            return Err("a frame without fragment ids".into());
        };
        let k = self.frames.len();
        let name = vtp_file(k);
        let time = f.time / self.transit_time;
        let nodes = FrameNodes {
            positions: f.positions,
            velocities: f.velocities,
            fragment_ids: ids,
            mass: &self.mass,
        };
        let path = self.dir.join(&name);
        let written = File::create(&path).and_then(|file| {
            let mut w = BufWriter::new(file);
            vtp::write_frame(&mut w, time, &nodes, &self.bonds, f.broken)?;
            w.flush()
        });
        written.map_err(|e| format!("--export {}: {e}", path.display()))?;
        if let Some(w) = self.xyz.as_mut() {
            let header = xyz::FrameHeader {
                time,
                time_s: f.time,
                step: f.step,
            };
            xyz::write_frame(w, &header, &nodes)
                .map_err(|e| format!("--export {}: {e}", self.dir.join(XYZ_FILE).display()))?;
        }
        self.frames.push((time, name));
        self.last_step = Some(f.step);
        Ok(())
    }

    fn finish_series(&mut self) -> Result<(), String> {
        let path = self.dir.join(PVD_FILE);
        let mut text = Vec::new();
        vtp::write_collection(&mut text, &self.frames).map_err(|e| e.to_string())?;
        std::fs::write(&path, text).map_err(|e| format!("--export {}: {e}", path.display()))?;
        if let Some(mut w) = self.xyz.take() {
            w.flush()
                .map_err(|e| format!("--export {}: {e}", self.dir.join(XYZ_FILE).display()))?;
        }
        Ok(())
    }

    fn keep(&mut self, r: Result<(), String>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }
}

impl Sink for Exporter {
    fn need(&mut self, _step: u64, time: f64) -> FrameNeed {
        self.due = self.error.is_none() && time >= self.next_frame;
        FrameNeed {
            frame: self.due,
            fragment_ids: self.due,
        }
    }

    fn start(&mut self, topology: &Topology) {
        self.interval = self.interval.max(topology.dt);
        self.mass = topology.mass.to_vec();
        self.bonds = topology.mesh.bonds.clone();
    }

    fn frame(&mut self, f: &Frame) {
        if !self.due {
            return;
        }
        let r = self.write_frame(f);
        self.keep(r);
        self.next_frame = schedule_after(self.next_frame, self.interval, f.time);
    }

    fn finish(&mut self, last: &Frame, _summary: &RunSummary) {
        if self.error.is_none() && self.last_step != Some(last.step) {
            let r = self.write_frame(last);
            self.keep(r);
        }
        let r = self.finish_series();
        self.keep(r);
    }
}
