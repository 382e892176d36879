//! Loads: how energy enters the shell. Each load is one file behind the [`Load`] trait ([`traits`]), as a
//! LAMMPS fix is: its start velocities, the force it puts on a node during the run (the kernel
//! calls it once per node and step, and books its work), and what it does when a bond breaks.
//!
//! - [`impact::Impact`]: every node starts with the same outward radial velocity, no force after.
//! - [`pressure::Pressure`]: an internal pressure on the current surface, fixed or falling as a
//!   leaking gas escapes.
//! - [`plate::Plate`]: the whole shell thrown at a rigid plane (Hertz contact, optional friction).
//!
//! [`AnyLoad`] is the one place that lists them: the kernel is compiled once per load, so the
//! per-node call inlines (a load that acts on no node costs nothing).

pub mod impact;
pub mod plate;
pub mod pressure;
pub mod traits;

use crate::config::{Loading, RunConfig};
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;

pub use impact::Impact;
pub use plate::Plate;
pub use pressure::{enclosed_volume, Pressure, TriangleTable};
pub use traits::Load;

/// The loads a run can have (the configuration's `loading`). A run holds one, so the size of
/// its largest variant (the pressure's triangle table) does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyLoad {
    Impact(Impact),
    Pressure(Pressure),
    Plate(Plate),
}

impl AnyLoad {
    /// The load a configuration asks for; `breaking_strain` is per bond.
    pub fn new(cfg: &RunConfig, mesh: &Mesh, breaking_strain: &[f64]) -> AnyLoad {
        match cfg.loading {
            Loading::Impact { .. } => AnyLoad::Impact(Impact::new(cfg.impact_velocity())),
            Loading::Pressure {
                pressure_split,
                vent,
                leak_speed,
                escape_fraction,
                ..
            } => {
                let table = TriangleTable::new(mesh, pressure_split, breaking_strain);
                let escape_area = escape_fraction
                    .map_or(f64::INFINITY, |f| f * table.closed_area.iter().sum::<f64>());
                AnyLoad::Pressure(
                    Pressure::new(cfg.pressure(), table, vent)
                        .leaking(
                            leak_speed * cfg.natural_units().wave_speed,
                            enclosed_volume(mesh),
                        )
                        .escaping_at(escape_area),
                )
            }
            Loading::Plate {
                gap,
                contact_stiffness,
                friction,
                ..
            } => {
                let v0 = cfg.impact_velocity();
                let v_star = cfg.natural_units().v_star;
                AnyLoad::Plate(Plate::below(mesh, cfg.young * cfg.thickness, gap).build(
                    v0,
                    contact_stiffness,
                    friction,
                    v_star,
                ))
            }
        }
    }

    /// Whether the load's force depends on the velocities (friction).
    pub fn velocity_dependent(&self) -> bool {
        matches!(self, AnyLoad::Plate(p) if p.friction > 0.0)
    }

    /// Start velocities of every node, with the centre-of-mass velocity set to the load's (the
    /// discrete sum of m_i v_i need not be what the load means: for impact it is a relative
    /// 1e-5, left over from the mesh), so that the momentum is exactly M v_cm.
    pub fn initial_velocities(&self, x: &[V3], mass: &[f64]) -> Vec<V3> {
        let (mut v, v_cm): (Vec<V3>, V3) = match self {
            AnyLoad::Impact(l) => start_velocities(l, x),
            AnyLoad::Pressure(l) => start_velocities(l, x),
            AnyLoad::Plate(l) => start_velocities(l, x),
        };
        let total_mass: f64 = mass.iter().sum();
        let mut p = [0.0f64; 3];
        for (vi, m) in v.iter().zip(mass) {
            for k in 0..3 {
                p[k] += m * vi[k];
            }
        }
        for vi in v.iter_mut() {
            for k in 0..3 {
                vi[k] -= p[k] / total_mass - v_cm[k];
            }
        }
        v
    }

    /// Bond `bond` just broke.
    pub fn bond_broken(&mut self, bond: usize, mesh: &Mesh) {
        match self {
            AnyLoad::Impact(l) => l.bond_broken(bond, mesh),
            AnyLoad::Pressure(l) => l.bond_broken(bond, mesh),
            AnyLoad::Plate(l) => l.bond_broken(bond, mesh),
        }
    }

    /// Time `dt` has passed.
    pub fn elapse(&mut self, dt: f64) {
        match self {
            AnyLoad::Impact(l) => l.elapse(dt),
            AnyLoad::Pressure(l) => l.elapse(dt),
            AnyLoad::Plate(l) => l.elapse(dt),
        }
    }

    /// Whether an escaping gas has left the shell.
    pub fn gas_escaped(&self) -> bool {
        matches!(self, AnyLoad::Pressure(p) if p.escaped)
    }

    /// The pressure now, for a pressure loading.
    pub fn pressure(&self) -> Option<f64> {
        match self {
            AnyLoad::Pressure(p) => Some(p.pressure),
            _ => None,
        }
    }

    /// The plate, for a plate throw.
    pub fn plate(&self) -> Option<&Plate> {
        match self {
            AnyLoad::Plate(p) => Some(p),
            _ => None,
        }
    }
}

/// A load's start velocity of every node and its centre-of-mass velocity.
fn start_velocities<L: Load>(load: &L, x: &[V3]) -> (Vec<V3>, V3) {
    let v = x.iter().map(|&p| load.initial_velocity(p)).collect();
    (v, load.centre_of_mass_velocity())
}
