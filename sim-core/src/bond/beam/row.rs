//! A beam's row of the bond table: its constants in the frame of its lower node -> higher node
//! and its damage. The vector path loads it as rows of f64s (its layout is checked there).

use super::sections::BeamSections;
use crate::bond::row::Row;

/// What the beam kernel reads of an entry beyond its [`Entry`](crate::bond::table::Entry) (which carries the axial part);
/// everything in the frame of the bond's lower node -> higher node, whichever node the entry
/// belongs to, so both entries of a bond between chunks compute the same numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct BeamEntry {
    /// Rest direction and rest normal of the bond (unit vectors, body frame of both nodes).
    pub axis: [f64; 3],
    pub normal: [f64; 3],
    /// (c1, c2) of bending about the normal and about the in-plane transverse axis (N m).
    pub bend_normal: [f64; 2],
    pub bend_transverse: [f64; 2],
    /// Torsion stiffness G J / l (N m).
    pub torsion: f64,
    /// Rest length (m).
    pub rest_length: f64,
    /// 1 / eps_th and 1 / theta_th of the breaking rule.
    pub inv_strain_threshold: f64,
    pub inv_bending_threshold: f64,
    /// Rotational dashpot (N m s).
    pub rotational_damping: f64,
    /// Damage D of the softening law (0: intact); the loads are (1 - D) times the elastic ones.
    pub damage: f64,
}

impl BeamEntry {
    /// The row of bond `bond` with rest length `l0`, breaking strain `eps_th` and bending
    /// threshold `theta_th`.
    pub fn new(sections: &BeamSections, bond: usize, l0: f64, eps_th: f64, theta_th: f64) -> Self {
        BeamEntry {
            axis: sections.axis[bond].to_array(),
            normal: sections.normal[bond].to_array(),
            bend_normal: sections.bend_normal[bond],
            bend_transverse: sections.bend_transverse[bond],
            torsion: sections.torsion[bond],
            rest_length: l0,
            inv_strain_threshold: 1.0 / eps_th,
            inv_bending_threshold: 1.0 / theta_th,
            rotational_damping: sections.rotational_damping[bond],
            damage: 0.0,
        }
    }
}

impl Row for BeamEntry {
    fn set_damage(&mut self, damage: f64) {
        self.damage = damage;
    }

    /// No bending, no torsion, no dashpot, a criterion that never fires.
    fn neutralized(&self) -> Self {
        BeamEntry {
            axis: self.axis,
            normal: self.normal,
            rest_length: self.rest_length,
            ..BeamEntry::default()
        }
    }
}
