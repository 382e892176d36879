//! The recorder sink: logs a run to a Rerun recording as it runs (the layout: the crate's
//! documentation).

use crate::blueprint::{blueprint, scalar_path};
use crate::palette::{class_colour, class_of, PALETTE};
use crate::story::{log_story, Scene};
use crate::viewer_layout::send_blueprint;
use glam::DVec3;
use rerun::external::arrow::array::{ArrayRef, UInt32Array};
use rerun::{
    AnnotationContext, AnnotationInfo, ClassDescription, LineStrips3D, Mesh3D, Points3D,
    RecordingStream, Rgba32, Scalars, SeriesLines,
};
use serde::Serialize;
use sim_core::crack_events::crack_events;
use sim_core::{
    schedule_after, Frame, FrameNeed, Mesh, RunConfig, RunSummary, ScalarGroup,
    Scalars as RunScalars, Sink, Topology, PLATE_DRAWN_HALF_WIDTH,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Wall seconds the default playback takes for a run of `max_time`.
const PLAYBACK_SECONDS: f64 = 20.0;

const CRACK_COLOUR: Rgba32 = Rgba32::from_rgb(200, 30, 30);
const PLATE_COLOUR: Rgba32 = Rgba32::from_unmultiplied_rgba(120, 140, 170, 90);

/// Environment variable: when set, the recorder also writes the final state (positions as
/// written to the recording, fragment ids, class ids, recorded steps) to this JSON file. Used
/// by tests/recording to compare the recording with the run.
pub const FINAL_STATE_ENV: &str = "SHELLFRAG_RECORD_FINAL_STATE";

/// A point as the recording stores it (f32 per axis).
fn f32_point(p: [f64; 3]) -> [f32; 3] {
    DVec3::from_array(p).as_vec3().to_array()
}

pub struct Recorder {
    rec: Option<RecordingStream>,
    /// Recording frame interval and the next frame time (s).
    interval: f64,
    next_frame: f64,
    /// Scalar sampling interval (the simulation's series interval) and the next sample (s).
    sample_interval: f64,
    next_sample: f64,
    /// What the last `need` asked for.
    frame_due: bool,
    sample_due: bool,
    /// Copies of the topology needed later (the mesh for the crack events at the end).
    mesh: Option<Mesh>,
    mass: Vec<f64>,
    circumcentres: Vec<[f32; 3]>,
    bond_triangles: Vec<[u32; 2]>,
    /// Cursor into the broken-bond log.
    broken_cursor: usize,
    fragments_version: Option<u64>,
    frames: u64,
    recorded_steps: Vec<u64>,
    recorded_times: Vec<f64>,
    positions: Vec<[f32; 3]>,
    crack_radius: f32,
    /// Energies are logged times this: 1 / E* for a dimensionless run (plotted in E*), else 1
    /// (in J).
    energy_scale: f64,
    /// R/c (s), R (m) and the shell's mass (kg), for the story's units.
    transit_time: f64,
    radius: f64,
    total_mass: f64,
    /// Colour of each class id (the annotation context's).
    colours: Vec<Rgba32>,
    /// Wall time spent in this sink (start, frames, finish with the final flush).
    busy: std::time::Duration,
    error: Option<String>,
    final_state: Option<PathBuf>,
    path: PathBuf,
}

/// The class colours as the annotation context lists them.
fn class_descriptions() -> Vec<ClassDescription> {
    (0..=PALETTE)
        .map(|k| {
            let [r, g, b] = class_colour(k);
            ClassDescription::from(AnnotationInfo {
                id: k,
                label: (k == 0).then(|| "largest fragment".into()),
                color: Some(Rgba32::from_rgb(r, g, b)),
            })
        })
        .collect()
}

impl Recorder {
    pub fn create(path: &Path, cfg: &RunConfig) -> Result<Recorder, String> {
        let units = cfg.natural_units();
        let interval = cfg
            .record_interval
            .map(|s| s * units.transit_time)
            .unwrap_or(units.breathing_period / 10.0);
        let sample_interval = cfg
            .sample_interval
            .map(|s| s * units.transit_time)
            .unwrap_or(units.breathing_period / 50.0);
        let max_time = cfg.max_time * units.transit_time;
        let name = format!(
            "shellfrag N={} seed={} {}",
            cfg.nodes,
            cfg.seed,
            serde_json::to_string(&cfg.loading).unwrap_or_default()
        );
        let dimensionless = cfg.radius == 1.0 && cfg.young == 1.0 && cfg.density == 1.0;
        let (energy_scale, energy_unit) = match dimensionless && units.e_star > 0.0 {
            true => (1.0 / units.e_star, "E*"),
            false => (1.0, "J"),
        };
        let rec = rerun::RecordingStreamBuilder::new("shellfrag")
            .recording_name(name)
            .save(path)
            .map_err(|e| format!("cannot write the recording {}: {e}", path.display()))?;
        send_blueprint(&rec, &blueprint(max_time / PLAYBACK_SECONDS, energy_unit))?;
        Ok(Recorder {
            rec: Some(rec),
            interval,
            next_frame: 0.0,
            sample_interval,
            next_sample: 0.0,
            frame_due: false,
            sample_due: false,
            mesh: None,
            mass: Vec::new(),
            circumcentres: Vec::new(),
            bond_triangles: Vec::new(),
            broken_cursor: 0,
            fragments_version: None,
            frames: 0,
            recorded_steps: Vec::new(),
            recorded_times: Vec::new(),
            positions: Vec::new(),
            crack_radius: 0.0,
            energy_scale,
            transit_time: units.transit_time,
            radius: cfg.radius,
            total_mass: units.total_mass,
            colours: (0..=PALETTE)
                .map(|k| {
                    let [r, g, b] = class_colour(k);
                    Rgba32::from_rgb(r, g, b)
                })
                .collect(),
            busy: std::time::Duration::ZERO,
            error: None,
            final_state: std::env::var_os(FINAL_STATE_ENV).map(PathBuf::from),
            path: path.to_path_buf(),
        })
    }

    fn check(&mut self, r: Result<(), rerun::RecordingStreamError>) {
        if let Err(e) = r {
            if self.error.is_none() {
                tracing::warn!("recording: {e}");
                self.error = Some(e.to_string());
            }
        }
    }

    /// The class id of every node, and the id of the largest fragment.
    fn classes(&self, ids: &[u32]) -> (Vec<u16>, u32) {
        let mut mass = vec![0.0f64; ids.len()];
        for (i, &f) in ids.iter().enumerate() {
            mass[f as usize] += self.mass[i];
        }
        let mut largest = 0u32;
        for (f, &m) in mass.iter().enumerate() {
            if m > mass[largest as usize] {
                largest = f as u32;
            }
        }
        (ids.iter().map(|&f| class_of(f, largest)).collect(), largest)
    }

    /// Logs the full state of `f`: positions, fragment ids if they changed, new cracks.
    fn log_frame(&mut self, f: &Frame) {
        let Some(rec) = self.rec.clone() else { return };
        rec.set_time_sequence("step", f.step as i64);
        rec.set_duration_secs("sim_time", f.time);
        self.positions.clear();
        self.positions
            .extend(f.positions.iter().map(|p| f32_point(*p)));
        let mut nodes = Points3D::update_fields().with_positions(self.positions.iter().copied());
        let mut labels = None;
        if let Some(ids) = f.fragment_ids {
            if self.fragments_version != Some(f.fragments_version) {
                self.fragments_version = Some(f.fragments_version);
                let (classes, _) = self.classes(ids);
                // The mesh visualizer ignores class ids: colour its vertices explicitly.
                let colours = classes.iter().map(|&c| self.colours[c as usize]);
                let r = rec.log(
                    "shell",
                    &Mesh3D::update_fields().with_vertex_colors(colours),
                );
                self.check(r);
                nodes = nodes.with_class_ids(classes);
                labels = Some(Arc::new(UInt32Array::from(ids.to_vec())) as ArrayRef);
            }
        }
        let r = rec.log("shell", &nodes);
        self.check(r);
        if let Some(ids) = labels {
            let r = rec.log(
                "shell",
                &rerun::AnyValues::default().with_component_from_data("fragment_id", ids),
            );
            self.check(r);
        }
        // Cracks that appeared since the last recorded frame, under a new entity.
        if f.broken.len() > self.broken_cursor {
            let new = &f.broken[self.broken_cursor..];
            self.broken_cursor = f.broken.len();
            let strips: Vec<[[f32; 3]; 2]> = new
                .iter()
                .map(|b| {
                    let [t0, t1] = self.bond_triangles[b.bond as usize];
                    [
                        self.circumcentres[t0 as usize],
                        self.circumcentres[t1 as usize],
                    ]
                })
                .collect();
            let r = rec.log(
                format!("cracks/f{:06}", self.frames),
                &LineStrips3D::new(strips)
                    .with_radii([self.crack_radius])
                    .with_colors([CRACK_COLOUR]),
            );
            self.check(r);
        }
        self.frames += 1;
        self.recorded_steps.push(f.step);
        self.recorded_times.push(f.time);
    }

    fn log_scalars(&mut self, f: &Frame) {
        let Some(rec) = self.rec.clone() else { return };
        rec.set_time_sequence("step", f.step as i64);
        rec.set_duration_secs("sim_time", f.time);
        for (field, v) in RunScalars::FIELDS.iter().zip(f.scalars.values()) {
            let v = match field.group {
                ScalarGroup::Energy => v * self.energy_scale,
                _ => v,
            };
            let r = rec.log(scalar_path(field), &Scalars::single(v));
            self.check(r);
        }
    }
}

#[derive(Serialize)]
struct FinalState<'a> {
    step: u64,
    time: f64,
    frames: u64,
    recorded_steps: &'a [u64],
    positions: &'a [[f32; 3]],
    fragment_ids: &'a [u32],
    largest_fragment: u32,
    class_ids: &'a [u16],
    broken_bonds: usize,
    /// Wall seconds spent in the recorder (logging, encoding, writing).
    record_s: f64,
    file_bytes: u64,
}

impl Sink for Recorder {
    fn need(&mut self, _step: u64, time: f64) -> FrameNeed {
        self.frame_due = time >= self.next_frame;
        self.sample_due = time >= self.next_sample;
        FrameNeed {
            frame: self.frame_due || self.sample_due,
            fragment_ids: self.frame_due,
        }
    }

    fn start(&mut self, topo: &Topology) {
        let t0 = std::time::Instant::now();
        self.log_static(topo);
        self.busy += t0.elapsed();
    }

    fn frame(&mut self, f: &Frame) {
        let t0 = std::time::Instant::now();
        self.log_any(f);
        self.busy += t0.elapsed();
    }

    fn finish(&mut self, last: &Frame, _summary: &RunSummary) {
        let t0 = std::time::Instant::now();
        self.log_scalars(last);
        self.log_frame(last);
        self.log_events(last);
        if let Some(rec) = self.rec.take() {
            if let Err(e) = rec.flush_blocking() {
                self.error.get_or_insert(e.to_string());
            }
            drop(rec);
        }
        if let Some(e) = &self.error {
            // A recording cut short (a full disk) must not pass for a whole one.
            let removed = std::fs::remove_file(&self.path).is_ok();
            tracing::warn!(
                "recording {}: {e}{}",
                self.path.display(),
                if removed {
                    "; the incomplete file was removed"
                } else {
                    ""
                }
            );
        }
        self.busy += t0.elapsed();
        if let (Some(path), Some(ids)) = (self.final_state.clone(), last.fragment_ids) {
            let (classes, largest) = self.classes(ids);
            let state = FinalState {
                step: last.step,
                time: last.time,
                frames: self.frames,
                recorded_steps: &self.recorded_steps,
                positions: &self.positions,
                fragment_ids: ids,
                largest_fragment: largest,
                class_ids: &classes,
                broken_bonds: last.broken.len(),
                record_s: self.busy.as_secs_f64(),
                file_bytes: std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0),
            };
            let text = serde_json::to_string(&state).expect("serialisable");
            if let Err(e) = std::fs::write(&path, text) {
                tracing::warn!("{FINAL_STATE_ENV}={}: {e}", path.display());
            }
        }
    }
}

/// The plate of a plate throw: a translucent square of side 4 R in the plane z = `z`.
fn plate_quad(z: f64, radius: f64) -> Mesh3D {
    let h = (PLATE_DRAWN_HALF_WIDTH * radius) as f32;
    let z = z as f32;
    Mesh3D::new([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]])
        .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
        .with_albedo_factor(PLATE_COLOUR)
}

impl Recorder {
    fn log_static(&mut self, topo: &Topology) {
        let Some(rec) = self.rec.clone() else { return };
        let mesh = topo.mesh;
        self.interval = self.interval.max(topo.dt);
        self.sample_interval = self.sample_interval.max(topo.dt);
        self.mass = topo.mass.to_vec();
        self.mesh = Some(mesh.clone());
        self.circumcentres = mesh.circumcentres.iter().map(|c| f32_point(*c)).collect();
        self.bond_triangles = mesh.bond_triangles.clone();
        let n = mesh.positions.len().max(1) as f64;
        let spacing = (4.0 * std::f64::consts::PI * mesh.radius * mesh.radius / n).sqrt();
        let r = rec.log_static("shell", &AnnotationContext::new(class_descriptions()));
        self.check(r);
        let r = rec.log_static(
            "shell",
            &Mesh3D::update_fields().with_triangle_indices(mesh.triangles.iter().copied()),
        );
        self.check(r);
        let r = rec.log_static(
            "shell",
            &Points3D::update_fields().with_radii([(0.15 * spacing) as f32]),
        );
        self.check(r);
        self.crack_radius = (0.06 * spacing) as f32;
        if let Some(z) = topo.plate_height {
            let r = rec.log_static("shell/plate", &plate_quad(z, mesh.radius));
            self.check(r);
        }
        for field in &RunScalars::FIELDS {
            let r = rec.log_static(
                scalar_path(field),
                &SeriesLines::new().with_names([field.label]),
            );
            self.check(r);
        }
    }

    /// The crack events of the run that ended with `last` ([`crate::story`]).
    fn log_events(&mut self, last: &Frame) {
        let (Some(rec), Some(mesh)) = (self.rec.clone(), self.mesh.as_ref()) else {
            return;
        };
        let events = crack_events(mesh, &self.mass, last.broken);
        let frames: Vec<(u64, f64)> = self
            .recorded_steps
            .iter()
            .copied()
            .zip(self.recorded_times.iter().copied())
            .collect();
        let scene = Scene {
            frames: &frames,
            radius: self.radius,
            transit_time: self.transit_time,
            total_mass: self.total_mass,
            point_radius: 2.5 * self.crack_radius,
        };
        let r = log_story(&rec, &events, &scene);
        self.check(r);
    }

    fn log_any(&mut self, f: &Frame) {
        // Scalars at every frame this sink gets: the sample times, plus the recorded frames
        // (so every recorded frame has its scalars).
        self.log_scalars(f);
        if self.sample_due {
            self.next_sample = schedule_after(self.next_sample, self.sample_interval, f.time);
        }
        if self.frame_due {
            self.log_frame(f);
            self.next_frame = schedule_after(self.next_frame, self.interval, f.time);
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if let Some(rec) = self.rec.take() {
            rec.flush_blocking().ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder_sink;
    use sim_core::{RunControl, Simulation};

    #[test]
    fn records_a_small_run_at_the_frame_interval() {
        let dir = std::env::temp_dir().join(format!("shellfrag-record-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.rrd");
        let cfg = sim_core::RunConfig {
            nodes: 300,
            max_time: 3.0,
            record_interval: Some(0.5),
            loading: sim_core::Loading::impact(0.5),
            ..Default::default()
        };
        let mut sink = recorder_sink(&path, &cfg).unwrap();
        let mut sim = Simulation::new(&cfg).unwrap();
        // Frames at t = 0, 0.5, ..., 2.5 (R/c = 1 here) ask for fragment ids, samples do not.
        let mut frames_with_ids = 0;
        let mut probe = Probe(&mut frames_with_ids, sink.as_mut());
        sim.run(&mut [&mut probe], &RunControl::default());
        drop(sink);
        assert!((6..=7).contains(&frames_with_ids), "{frames_with_ids}");
        let len = std::fs::metadata(&path).unwrap().len();
        assert!(len > 10_000, "{len} bytes");
        std::fs::remove_dir_all(&dir).ok();
        assert!(recorder_sink(&dir.join("missing/x.rrd"), &cfg).is_err());
    }

    /// Counts the frames the recorder asks fragment ids for, forwarding everything.
    struct Probe<'a>(&'a mut u32, &'a mut dyn Sink);

    impl Sink for Probe<'_> {
        fn need(&mut self, step: u64, time: f64) -> sim_core::FrameNeed {
            let n = self.1.need(step, time);
            *self.0 += n.fragment_ids as u32;
            n
        }
        fn start(&mut self, t: &sim_core::Topology) {
            self.1.start(t)
        }
        fn frame(&mut self, f: &sim_core::Frame) {
            self.1.frame(f)
        }
        fn finish(&mut self, f: &sim_core::Frame, s: &sim_core::RunSummary) {
            self.1.finish(f, s)
        }
    }
}
