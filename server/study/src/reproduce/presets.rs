//! The presets of `shellfrag reproduce`: which sweeps, at which sizes and loads, with which
//! settings, and how they are analysed.

use crate::loads::LoadKind;
use sim_core::{Loading, Placement, RunConfig};

/// Which preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetName {
    /// Small and fast (< 3 minutes on 2 cores): the qualitative facts, asserted (CI).
    Quick,
    /// The crack-forming model of configs/paper-impact.json at N = 10^4 and 2 x 10^4, large
    /// enough for exponents, with a finite-size check (hours on 2 cores: a beam run at
    /// N = 10^4 costs about 1 CPU minute, relaxed near 22 R/c, at 2 x 10^4 about 3), and
    /// N = 4 x 10^4 through shards.
    Paper,
}

/// The run configuration every sweep of a preset starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The defaults of RunConfig (central springs).
    Defaults,
    /// A committed config file (path from the repository's root, and its text, built in).
    File {
        path: &'static str,
        json: &'static str,
    },
}

impl Start {
    pub fn config(self) -> RunConfig {
        match self {
            Start::Defaults => RunConfig::default(),
            Start::File { path, json } => RunConfig::from_json(json)
                .unwrap_or_else(|e| panic!("{path} is built in and checked by the tests: {e}")),
        }
    }
}

impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Start::Defaults => {
                f.write_str("the default run configuration (README: Run configuration)")
            }
            Start::File { path, .. } => write!(f, "`{path}` (its load replaced by the swept one)"),
        }
    }
}

/// The crack-forming model: beams with cross-sections from the adjacent triangles
/// (docs/model-variants.md).
const PAPER_CONFIG: Start = Start::File {
    path: "configs/paper-impact.json",
    json: include_str!("../../../../configs/paper-impact.json"),
};

/// A change to the default run configuration, shown in the report as the `--set` override
/// it stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setting {
    Damping(f64),
    DtFraction(f64),
    /// Triangles with a broken edge stop carrying pressure (a loading without a pressure
    /// becomes a pressure loading whose value the sweep puts in).
    Vent(bool),
    Placement(Placement),
}

impl Setting {
    pub fn apply(self, cfg: &mut RunConfig) {
        match self {
            Setting::Damping(d) => cfg.damping = d,
            Setting::DtFraction(f) => cfg.dt_fraction = f,
            Setting::Placement(p) => cfg.placement = p,
            Setting::Vent(v) => match &mut cfg.loading {
                Loading::Pressure { vent, .. } => *vent = v,
                Loading::Impact { .. } | Loading::Plate { .. } => {
                    cfg.loading = Loading::Pressure {
                        pressure: None,
                        pressure_ratio: None,
                        pressure_split: Default::default(),
                        vent: v,
                        leak_speed: 0.0,
                        escape_fraction: None,
                    }
                }
            },
        }
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Setting::Damping(d) => write!(f, "damping={d}"),
            Setting::DtFraction(x) => write!(f, "dt_fraction={x}"),
            Setting::Vent(v) => write!(f, "loading.vent={v}"),
            Setting::Placement(Placement::Uniform) => write!(f, "placement=uniform"),
            Setting::Placement(Placement::PoissonDisk) => write!(f, "placement=poisson_disk"),
        }
    }
}

/// One sweep of a preset.
#[derive(Clone, Debug)]
pub struct PresetSweep {
    pub name: &'static str,
    pub kind: LoadKind,
    /// The load grid, `a:b:n` or `a,b,c` (as the report shows it).
    pub loads: &'static str,
    pub realizations: u64,
    pub nodes: usize,
    /// Loads added after the grid where M_max/M_tot drops most (`sweep --refine`).
    pub refine: usize,
    /// Changes on top of the preset's base.
    pub settings: Vec<Setting>,
}

impl PresetSweep {
    /// The base configuration of its runs: the preset's start, its settings, N, its own
    /// settings.
    pub fn base_config(&self, preset: &Preset) -> RunConfig {
        let mut cfg = preset.start.config();
        for s in &preset.base {
            s.apply(&mut cfg);
        }
        cfg.nodes = self.nodes;
        for s in &self.settings {
            s.apply(&mut cfg);
        }
        cfg
    }
}

/// A sensitivity sweep: what is changed, relative to which reference.
#[derive(Clone, Debug)]
pub struct Variant {
    pub label: &'static str,
    pub spec: PresetSweep,
}

#[derive(Clone, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub start: Start,
    /// Settings common to every sweep.
    pub base: Vec<Setting>,
    pub main: Vec<PresetSweep>,
    /// Sweeps too large for one invocation: run only through `reproduce --shard i/n` (each
    /// shard into its own file, on as many machines or sessions as there are shards); every
    /// invocation without `--shard` analyses the shards present and reports what is missing.
    pub sharded: Vec<PresetSweep>,
    pub variants: Vec<Variant>,
    pub bootstrap: usize,
    /// Fit windows in t = |x - x_c| / x_c above and (impact) below x_c.
    pub window_above: (f64, f64),
    pub window_below: (f64, f64),
}

/// The quick preset's physics on the default springs: damping so that a damaged shell relaxes,
/// venting so that a broken pressure vessel stops being pushed apart. The time step stays at
/// dt_fraction 0.2 (the run default is 0.1): M_max/M_tot and Mbar do not move with dt (bench
/// accuracy), while the time budget would double.
const BASE: [Setting; 3] = [
    Setting::Damping(0.1),
    Setting::Vent(true),
    Setting::DtFraction(0.2),
];

fn spec(
    name: &'static str,
    kind: LoadKind,
    loads: &'static str,
    realizations: u64,
    nodes: usize,
    settings: &[Setting],
) -> PresetSweep {
    PresetSweep {
        name,
        kind,
        loads,
        realizations,
        nodes,
        refine: 0,
        settings: settings.to_vec(),
    }
}

/// A main sweep whose grid is refined by `refine` loads.
fn refined(s: PresetSweep, refine: usize) -> PresetSweep {
    PresetSweep { refine, ..s }
}

pub fn preset(p: PresetName) -> Preset {
    match p {
        PresetName::Quick => quick(),
        PresetName::Paper => paper(),
    }
}

fn quick() -> Preset {
    use LoadKind::{Impact, Pressure};
    Preset {
        name: "quick",
        start: Start::Defaults,
        base: BASE.to_vec(),
        main: vec![
            refined(
                spec(
                    "impact_N2000",
                    Impact,
                    "0.9,1.0,1.1,1.2,1.3,1.4,1.5,1.6,1.8,2.0,2.2,2.4,2.6",
                    6,
                    2000,
                    &[],
                ),
                3,
            ),
            refined(
                spec(
                    "pressure_N2000",
                    Pressure,
                    "0.40,0.44,0.46,0.48,0.50,0.52,0.55,0.60,0.65,0.70,0.80,0.90",
                    4,
                    2000,
                    &[],
                ),
                2,
            ),
        ],
        // Small enough for the CI to run both shards: it tests the path the paper preset's
        // N = 4 x 10^4 part takes.
        sharded: vec![spec("impact_N3000", Impact, "1.2,1.6,2.2", 2, 3000, &[])],
        variants: Vec::new(),
        bootstrap: 100,
        window_above: (0.02, 1.0),
        window_below: (0.02, 0.6),
    }
}

fn paper() -> Preset {
    use LoadKind::{Impact, Pressure};
    Preset {
        name: "paper",
        start: PAPER_CONFIG,
        base: Vec::new(),
        // The 2 x 10^4 impact grid starts at an intact shell (0.10) and is 0.01 E* apart
        // around its critical energy (E_c 0.154 in the first full run); it holds the loads the
        // first run's refinement added (0.15, 0.16), so it refines no further.
        main: vec![
            refined(
                spec("impact_N10000", Impact, "0.12:0.36:9", 4, 10_000, &[]),
                2,
            ),
            spec(
                "impact_N20000",
                Impact,
                "0.10,0.12,0.13,0.14,0.15,0.16,0.17,0.2,0.23,0.26,0.29,0.32",
                2,
                20_000,
                &[],
            ),
            refined(
                spec("pressure_N10000", Pressure, "0.10:0.30:9", 4, 10_000, &[]),
                2,
            ),
            refined(
                spec("pressure_N20000", Pressure, "0.10:0.30:9", 2, 20_000, &[]),
                2,
            ),
        ],
        // About 3 times the CPU of a 2 x 10^4 run each (the kernel's N^1.5).
        sharded: vec![
            spec(
                "impact_N40000",
                Impact,
                "0.10,0.12,0.13,0.14,0.15,0.16,0.18,0.22",
                2,
                40_000,
                &[],
            ),
            spec(
                "pressure_N40000",
                Pressure,
                "0.12,0.14,0.16,0.17,0.18,0.2,0.24",
                2,
                40_000,
                &[],
            ),
        ],
        variants: vec![
            Variant {
                label: "impact, reference (N = 5000)",
                spec: spec("v_impact_ref", Impact, "0.12:0.36:7", 2, 5000, &[]),
            },
            Variant {
                label: "impact, N = 5000, damping 0.3",
                spec: spec(
                    "v_impact_d03",
                    Impact,
                    "0.12:0.36:7",
                    2,
                    5000,
                    &[Setting::Damping(0.3)],
                ),
            },
            Variant {
                label: "pressure, reference (N = 5000, the paper's model: no venting)",
                spec: spec("v_pressure_ref", Pressure, "0.10:0.30:7", 2, 5000, &[]),
            },
            Variant {
                label: "pressure, N = 5000, venting",
                spec: spec(
                    "v_pressure_vent",
                    Pressure,
                    "0.10:0.30:7",
                    2,
                    5000,
                    &[Setting::Vent(true)],
                ),
            },
        ],
        bootstrap: 200,
        window_above: (0.02, 0.3),
        window_below: (0.02, 0.3),
    }
}
