//! The material model of the bonds: how they act (springs or beams), how their cross-sections
//! and thresholds are drawn from the tessellation. Each choice is documented in docs/model.md.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What a bond is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BondModel {
    /// A central spring: stretching only, breaks at its tensile strain threshold (the paper).
    #[default]
    Spring,
    /// An elastic 3D beam between nodes that carry an orientation: stretching, shear, bending
    /// and torsion (Timoshenko), breaking by (eps/eps_th)^2 + max(|theta_i|, |theta_j|)/theta_th
    /// >= 1.
    Beam,
}

/// How a bond's cross-section width w is taken from the tessellation (the area is h w, the
/// axial stiffness E h w / l).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CrossSection {
    /// The dual Voronoi edge: consistent with the Voronoi masses, so a radial load strains
    /// every bond alike.
    #[default]
    DualEdge,
    /// The same width for every bond (the mean dual edge): not consistent with the masses.
    Equal,
    /// From the two adjacent triangles, w = 2 (A_1 + A_2) / (3 l): equals the dual edge on a
    /// regular lattice, differs on a random one.
    Triangles,
}

/// How the breaking thresholds scatter from bond to bond.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ThresholdDistribution {
    /// eps_th uniform in eps_c [1 - s, 1 + s], s = `breaking_strain_spread` (0: all equal).
    #[default]
    Uniform,
    /// Weibull with shape m = `weibull_shape` and scale eps_c: P(eps_th < e) = 1 - exp(-(e /
    /// eps_c)^m).
    Weibull,
}

/// Where each beam's bending threshold theta_th comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BendingRule {
    /// One angle for every bond, `bending_threshold` (null: 2 eps_c), scaled by the bond's
    /// strength factor.
    #[default]
    Angle,
    /// theta_th = eps_th l / h per bond (eps_th the bond's breaking strain, l its rest
    /// length, h the thickness): a bond's end breaks in bending when the continuum's surface
    /// strain (h / 2) kappa reaches eps_th, so the rule is the same at every N.
    SurfaceStrain,
}
