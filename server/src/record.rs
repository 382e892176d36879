//! Rerun recordings (.rrd) of a run: the same content as the live stream.
//!
//! [`recorder_sink`] returns a [`Sink`] that writes a `.rrd` file while the simulation runs.
//! Layout of a recording (documented for users in docs/recordings.md):
//!
//! - timelines `step` (sequence: the step number) and `sim_time` (duration, simulated seconds);
//! - `shell`: the nodes as `Points3D` (positions per recorded frame, radii static, class ids when
//!   the fragments change) and the surface as `Mesh3D` (triangle indices static, vertex colours
//!   when the fragments change); the exact fragment ids as `fragment_id` (u32 per node, when they
//!   change); a static `AnnotationContext` with the class colours. The mesh has no vertex
//!   positions of its own: the blueprint maps `Mesh3D:vertex_positions` to `Points3D:positions`
//!   (a visualizer component mapping), so the positions, by far the largest part of a recording,
//!   are stored once. Without that blueprint the viewer shows the points only.
//! - `cracks/f000123`: `LineStrips3D`, the dual Voronoi edges (on the reference sphere) of the
//!   bonds that broke since the previous recorded frame, logged once at the frame they appear,
//!   under a new entity, so scrubbing the timeline shows the cracks nucleate, grow and merge;
//! - `plots/energy/{kinetic,elastic,work,dissipated,released}` and
//!   `plots/fragments/{broken_bonds,n_fragments,m_max_over_m_tot}`: `Scalars`, at the
//!   simulation's series sampling times (where it computes energies anyway) and at every
//!   recorded frame;
//! - a blueprint: the shell and the crack network in 3D side by side with the plots.
//!
//! Class ids are u16 in Rerun while fragment ids (the smallest node index of the fragment) go up
//! to N - 1, so the class id is derived from the fragment id: 0 for the largest fragment (by
//! mass, neutral grey), otherwise `1 + (hash(id) % 1023)` (see [`class_of`]), coloured by a
//! static 1024-entry palette. The annotation context never changes; only the per-node class
//! ids are re-logged when the labels change.

use sim_core::{RunConfig, Sink};
use std::path::Path;

/// Number of palette colours for the fragments that are not the largest one.
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
pub const PALETTE: u64 = 1023;

/// Class id of a node in fragment `fragment`, given the id of the largest fragment.
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
pub fn class_of(fragment: u32, largest: u32) -> u16 {
    if fragment == largest {
        0
    } else {
        let h = (fragment as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32;
        (1 + h % PALETTE) as u16
    }
}

/// Environment variable: when set, the recorder also writes the final state (positions as
/// written to the recording, fragment ids, class ids, recorded steps) to this JSON file. Used
/// by tests/recording to compare the recording with the run.
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
pub const FINAL_STATE_ENV: &str = "SHELLFRAG_RECORD_FINAL_STATE";

/// The Rerun recorder sink writing to `path`, with the frame interval of `cfg`.
#[cfg(feature = "rerun")]
pub fn recorder_sink(path: &Path, cfg: &RunConfig) -> Result<Box<dyn Sink>, String> {
    imp::Recorder::create(path, cfg).map(|r| Box::new(r) as Box<dyn Sink>)
}

/// The Rerun recorder sink (not available: built without the `rerun` feature).
#[cfg(not(feature = "rerun"))]
pub fn recorder_sink(_path: &Path, _cfg: &RunConfig) -> Result<Box<dyn Sink>, String> {
    Err("built without the rerun feature".into())
}

#[cfg(feature = "rerun")]
mod imp {
    use super::{class_of, FINAL_STATE_ENV, PALETTE};
    use rerun::blueprint::{
        Blueprint, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical, Visualizer,
        VisualizerComponentMapping,
    };
    use rerun::external::arrow::array::{ArrayRef, UInt32Array};
    use rerun::{
        AnnotationContext, AnnotationInfo, ClassDescription, LineStrips3D, Mesh3D, Points3D,
        RecordingStream, Rgba32, Scalars, SeriesLines,
    };
    use serde::Serialize;
    use sim_core::{Frame, FrameNeed, RunConfig, RunSummary, Sink, Topology};
    use std::path::{Path, PathBuf};
    use std::sync::Arc;

    /// The scalar series: entity path and the value taken from the frame.
    const SERIES: [(&str, &str); 8] = [
        ("plots/energy/kinetic", "kinetic"),
        ("plots/energy/elastic", "elastic"),
        ("plots/energy/work", "pressure work"),
        ("plots/energy/dissipated", "dissipated"),
        ("plots/energy/released", "released (broken bonds)"),
        ("plots/fragments/broken_bonds", "broken bonds"),
        ("plots/fragments/n_fragments", "fragments"),
        ("plots/fragments/m_max_over_m_tot", "M_max / M_tot"),
    ];

    /// Wall seconds the default playback takes for a run of `max_time`.
    const PLAYBACK_SECONDS: f64 = 20.0;

    const CRACK_COLOUR: Rgba32 = Rgba32::from_rgb(200, 30, 30);

    fn series_values(f: &Frame) -> [f64; 8] {
        let s = &f.scalars;
        [
            s.kinetic,
            s.elastic,
            s.work,
            s.dissipated,
            s.released,
            s.broken_bonds as f64,
            s.n_fragments as f64,
            s.m_max_over_m_tot,
        ]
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
        /// Copies of the topology needed later.
        mass: Vec<f64>,
        circumcentres: Vec<[f32; 3]>,
        bond_triangles: Vec<[u32; 2]>,
        /// Cursor into the broken-bond log.
        broken_cursor: usize,
        fragments_version: Option<u64>,
        frames: u64,
        recorded_steps: Vec<u64>,
        positions: Vec<[f32; 3]>,
        crack_radius: f32,
        /// Colour of each class id (the annotation context's).
        colours: Vec<Rgba32>,
        /// Wall time spent in this sink (start, frames, finish with the final flush).
        busy: std::time::Duration,
        error: Option<String>,
        final_state: Option<PathBuf>,
        path: PathBuf,
    }

    fn palette() -> Vec<ClassDescription> {
        let mut v = Vec::with_capacity(PALETTE as usize + 1);
        v.push(ClassDescription::from(AnnotationInfo {
            id: 0,
            label: Some("largest fragment".into()),
            color: Some(Rgba32::from_rgb(175, 175, 180)),
        }));
        // Hues by the golden angle, two alternating saturation/value levels.
        for k in 1..=PALETTE as u16 {
            let h = (k as f64 * 0.618_033_988_749_895).fract();
            let (s, val) = if k % 2 == 0 {
                (0.75, 0.95)
            } else {
                (0.55, 0.80)
            };
            let [r, g, b] = hsv(h, s, val);
            v.push(ClassDescription::from(AnnotationInfo {
                id: k,
                label: None,
                color: Some(Rgba32::from_rgb(r, g, b)),
            }));
        }
        v
    }

    fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
        let i = (h * 6.0).floor();
        let f = h * 6.0 - i;
        let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
        let (r, g, b) = match i as i64 % 6 {
            0 => (v, t, p),
            1 => (q, v, p),
            2 => (p, v, t),
            3 => (p, q, v),
            4 => (t, p, v),
            _ => (v, p, q),
        };
        [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
    }

    /// The viewer layout. The `shell` entity holds the nodes (`Points3D`) and the static
    /// triangles (`Mesh3D:triangle_indices`); the mesh visualizer takes its vertex positions
    /// and class ids from the points' components, so the positions are stored once.
    fn blueprint(playback_speed: f64) -> Blueprint {
        let mesh = Visualizer::new("Mesh3D").with_mappings([
            VisualizerComponentMapping::new_source_component(
                "Mesh3D:vertex_positions",
                "Points3D:positions",
            )
            .into(),
        ]);
        let shell = Spatial3DView::new("Shell (coloured by fragment)")
            .with_origin("/shell")
            .with_overrides("/shell", [Visualizer::new("Points3D"), mesh]);
        let cracks = Spatial3DView::new("Cracks (reference sphere)").with_origin("/cracks");
        let energy = TimeSeriesView::new("Energy (J)").with_origin("/plots/energy");
        let counts = TimeSeriesView::new("Broken bonds, fragments").with_contents([
            "/plots/fragments/broken_bonds",
            "/plots/fragments/n_fragments",
        ]);
        let largest = TimeSeriesView::new("M_max / M_tot")
            .with_contents(["/plots/fragments/m_max_over_m_tot"]);
        let plots = Vertical::new([energy.into(), counts.into(), largest.into()]);
        Blueprint::new(
            Horizontal::new([shell.into(), cracks.into(), plots.into()])
                .with_column_shares([2.0, 2.0, 1.5]),
        )
        .with_time_panel(
            TimePanel::new()
                .with_timeline("sim_time")
                .with_playback_speed(playback_speed),
        )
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
            let rec = rerun::RecordingStreamBuilder::new("shellfrag")
                .recording_name(name)
                .with_blueprint(blueprint(max_time / PLAYBACK_SECONDS))
                .save(path)
                .map_err(|e| format!("cannot write the recording {}: {e}", path.display()))?;
            Ok(Recorder {
                rec: Some(rec),
                interval,
                next_frame: 0.0,
                sample_interval,
                next_sample: 0.0,
                frame_due: false,
                sample_due: false,
                mass: Vec::new(),
                circumcentres: Vec::new(),
                bond_triangles: Vec::new(),
                broken_cursor: 0,
                fragments_version: None,
                frames: 0,
                recorded_steps: Vec::new(),
                positions: Vec::new(),
                crack_radius: 0.0,
                colours: palette()
                    .iter()
                    .map(|c| c.info.color.unwrap_or(Rgba32::WHITE))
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
                    eprintln!("warning: recording: {e}");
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
            self.positions.extend(
                f.positions
                    .iter()
                    .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]),
            );
            let mut nodes =
                Points3D::update_fields().with_positions(self.positions.iter().copied());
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
        }

        fn log_scalars(&mut self, f: &Frame) {
            let Some(rec) = self.rec.clone() else { return };
            rec.set_time_sequence("step", f.step as i64);
            rec.set_duration_secs("sim_time", f.time);
            for ((path, _), v) in SERIES.iter().zip(series_values(f)) {
                let r = rec.log(*path, &Scalars::single(v));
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
            if let Some(rec) = self.rec.take() {
                let r = rec.flush_blocking();
                if let Err(e) = r {
                    eprintln!("warning: recording: {e}");
                }
                drop(rec);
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
                    eprintln!("warning: {FINAL_STATE_ENV}={}: {e}", path.display());
                }
            }
        }
    }

    impl Recorder {
        fn log_static(&mut self, topo: &Topology) {
            let Some(rec) = self.rec.clone() else { return };
            let mesh = topo.mesh;
            self.interval = self.interval.max(topo.dt);
            self.sample_interval = self.sample_interval.max(topo.dt);
            self.mass = topo.mass.to_vec();
            self.circumcentres = mesh
                .circumcentres
                .iter()
                .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
                .collect();
            self.bond_triangles = mesh.bond_triangles.clone();
            let n = mesh.positions.len().max(1) as f64;
            let spacing = (4.0 * std::f64::consts::PI * mesh.radius * mesh.radius / n).sqrt();
            let r = rec.log_static("shell", &AnnotationContext::new(palette()));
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
            for (path, name) in SERIES {
                let r = rec.log_static(path, &SeriesLines::new().with_names([name]));
                self.check(r);
            }
        }

        fn log_any(&mut self, f: &Frame) {
            // Scalars at every frame this sink gets: the sample times, plus the recorded frames
            // (so every recorded frame has its scalars).
            self.log_scalars(f);
            if self.sample_due {
                while self.next_sample <= f.time {
                    self.next_sample += self.sample_interval;
                }
            }
            if self.frame_due {
                self.log_frame(f);
                while self.next_frame <= f.time {
                    self.next_frame += self.interval;
                }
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
}

#[cfg(all(test, feature = "rerun"))]
mod tests {
    use super::*;
    use sim_core::{RunControl, Simulation};

    #[test]
    fn class_ids_are_stable_and_the_largest_is_zero() {
        assert_eq!(class_of(7, 7), 0);
        for f in 0..10_000u32 {
            let c = class_of(f, u32::MAX);
            assert!((1..=PALETTE as u16).contains(&c));
            assert_eq!(c, class_of(f, u32::MAX));
        }
    }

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
