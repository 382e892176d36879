//! `bench frames`: what one frame of the live stream costs.

use super::args::BenchArgs;
use super::report::Report;
use super::setup::{impact_run, pool, time_per_call};
use crate::error::CliError;
use shellfrag_wire::positions::Positions;
use shellfrag_wire::protocol::{encode_frame, FrameData, IdsSection, PositionLayout};
use shellfrag_wire::snapshot::Ids;
use sim_core::{RunConfig, Scalars, Simulation};

/// `bench frames`: what one frame of the live stream costs, while the shell breaks up (impact
/// E0/E* = 1.0, once a tenth of the bonds has broken; ids and q16 changes against 20 steps
/// before, residuals against 20 and 40), on one thread.
pub fn frames(a: &BenchArgs, out: &mut Report) -> Result<(), CliError> {
    out.md("| nodes | fragments | part | ms per frame | bytes | MB/s |");
    out.md("|---|---|---|---|---|---|");
    out.csv("nodes,fragments,part,ms_per_frame,bytes\n");
    let pool = pool(1)?;
    for &n in &a.nodes {
        let cfg = impact_run(n, 1.0);
        pool.install(|| -> Result<(), CliError> {
            let scene = BreakingShell::new(&cfg)?;
            let mut pos = Positions::default();
            let positions = scene.position_rows(a.repeat, &mut pos);
            let messages = scene.message_rows(a.repeat, &pos);
            for (part, t, bytes) in positions.into_iter().chain(messages) {
                let ms = 1e3 * t;
                let n_fragments = scene.n_fragments;
                out.md(&format!(
                    "| {n} | {n_fragments} | {part} | {ms:.3} | {bytes} | {:.0} |",
                    bytes as f64 / t / 1e6
                ));
                out.csv(&format!("{n},{n_fragments},\"{part}\",{ms:.5},{bytes}\n"));
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// One measured part of a frame: what, seconds per frame, bytes.
type Row = (&'static str, f64, usize);

/// A run once a tenth of its bonds has broken, with the state 20 and 40 steps before.
struct BreakingShell {
    n_nodes: usize,
    positions_40_before: Vec<[f64; 3]>,
    positions_20_before: Vec<[f64; 3]>,
    ids_20_before: Vec<u32>,
    positions: Vec<[f64; 3]>,
    ids: Vec<u32>,
    n_fragments: usize,
    scalars: Scalars,
    step: u64,
    time: f64,
    /// The last 500 bonds broken, newest first.
    broken: Vec<u32>,
}

impl BreakingShell {
    fn new(cfg: &RunConfig) -> Result<BreakingShell, CliError> {
        let mut sim = Simulation::new(cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
        let tenth = sim.mesh().bonds.len() / 10;
        let t_max = cfg.max_time * cfg.natural_units().transit_time;
        while sim.broken_log().len() < tenth && sim.time() < t_max {
            sim.advance(false);
        }
        let positions_40_before = sim.positions().to_vec();
        for _ in 0..20 {
            sim.advance(false);
        }
        let ids_20_before = sim.fragment_ids().to_vec();
        let positions_20_before = sim.positions().to_vec();
        for _ in 0..20 {
            sim.advance(false);
        }
        Ok(BreakingShell {
            n_nodes: cfg.nodes,
            positions_40_before,
            positions_20_before,
            ids_20_before,
            ids: sim.fragment_ids().to_vec(),
            n_fragments: sim.fragments().len(),
            positions: sim.positions().to_vec(),
            scalars: sim.last_scalars(),
            step: sim.step_index(),
            time: sim.time(),
            broken: sim
                .broken_log()
                .iter()
                .rev()
                .take(500)
                .map(|b| b.bond)
                .collect(),
        })
    }

    /// The copy of the positions into `pos` (left filled, without sections) and each positions
    /// section. Each encoding runs once per snapshot (shared by the clients): fill with the
    /// sections wanted and take one, less the fill itself; the buffer is reused, as the live
    /// sink reuses its buffers.
    fn position_rows(&self, repeat: usize, pos: &mut Positions) -> [Row; 5] {
        let x = &self.positions;
        let t_fill = time_per_call(repeat, 20, || pos.fill(x, &[], None));
        let encode = |wanted: PositionLayout, before: Option<&Positions>, layout| {
            let mut bytes = 0;
            let mut p = Positions::default();
            let t = time_per_call(repeat, 20, || {
                p.fill(x, &[wanted], before);
                bytes = p.section(layout).len();
            });
            ((t - t_fill).max(0.0), bytes)
        };
        let (t_f32, f32_bytes) = encode(PositionLayout::F32, None, PositionLayout::F32);
        let (t_q16, q16_bytes) = encode(PositionLayout::Q16, None, PositionLayout::Q16);
        // q16 changes against the frame 20 steps before, and residuals against it and the
        // one 20 steps before that (what the page gets once in step).
        let changes = PositionLayout::Q16Changes;
        let mut base2 = Positions::default();
        base2.fill(&self.positions_40_before, &[changes], None);
        let mut base = Positions::default();
        base.fill(&self.positions_20_before, &[changes], Some(&base2));
        let (t_changes, changes_bytes) = encode(changes, Some(&base), changes);
        let (t_residuals, residual_bytes) =
            encode(changes, Some(&base), PositionLayout::Q16Residuals);
        [
            (
                "copy of the positions to f32 (simulation thread)",
                t_fill,
                12 * self.n_nodes,
            ),
            ("positions section, f32", t_f32, f32_bytes),
            ("positions section, q16", t_q16, q16_bytes),
            (
                "positions section, q16 changes against 20 steps before (codes, changes, residuals; the changes built on first use)",
                t_changes,
                changes_bytes,
            ),
            (
                "positions section, q16 residuals against 20 and 40 steps before (codes, changes, residuals: the page's frames)",
                t_residuals,
                residual_bytes,
            ),
        ]
    }

    /// The fragment id sections and one client's frame message in the two forms, on the
    /// positions in `pos`.
    fn message_rows(&self, repeat: usize, pos: &Positions) -> [Row; 3] {
        let prev = Ids::next(None, &self.ids_20_before).expect("first ids");
        let mut full = None;
        let t_full = time_per_call(repeat, 20, || {
            full = Ids::next(Some((&prev, &self.ids_20_before)), &self.ids);
        });
        let full = full.unwrap_or_else(|| Ids::next(None, &self.ids).expect("ids"));
        let frame = |layout: PositionLayout, ids: IdsSection| {
            let data = FrameData {
                step: self.step,
                time: self.time,
                scalars: &self.scalars,
                n_nodes: self.n_nodes as u32,
                positions: pos.section(layout),
                layout,
            };
            encode_frame(&data, &self.broken, ids, false, false)
        };
        let mut sizes = (0, 0);
        let t_frame_f32 = time_per_call(repeat, 20, || {
            sizes.0 = frame(PositionLayout::F32, IdsSection::Full(&full.full)).len();
        });
        let t_frame_q16 = time_per_call(repeat, 20, || {
            sizes.1 = frame(PositionLayout::Q16, full.changes_or_full()).len();
        });
        [
            (
                "fragment ids: full and delta sections",
                t_full,
                full.full.len() + full.delta.as_ref().map_or(0, |d| d.len()),
            ),
            ("frame message, f32 + full ids", t_frame_f32, sizes.0),
            (
                "frame message, q16 + delta ids, full where smaller",
                t_frame_q16,
                sizes.1,
            ),
        ]
    }
}
