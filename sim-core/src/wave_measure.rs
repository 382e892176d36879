//! Measuring a network's wave speeds on the sphere itself, by the time of flight of pulses.
//!
//! A ring of nodes around the equator starts with a velocity pulse, Gaussian in the arc
//! length s from the equator (width [`PULSE_BONDS`] mean bond lengths, 1e-4 c: strains far
//! below any threshold), along the meridians (a P pulse: u_theta, in-plane, along the
//! direction of travel) or along the parallels (an S pulse: u_phi). It splits into two halves
//! running to the poles. The mass-weighted mean velocity component in four thin bands from
//! s = max(0.2 R, 3 sigma), where the halves no longer overlap, to 0.8 R peaks when a half
//! passes; the slope of a straight line through (peak
//! time, s) is the speed, free of the pulse's start-up. The pulses are a few bond lengths wide,
//! so they run at the long-wave speed to well under a percent of lattice dispersion, and they
//! are short against R, so the shell's curvature (which couples a P wave to the radial motion
//! below the ring frequency, about c/R) does not slow them. Each band is read until the first
//! wave that could come back from a pole reaches it (at c for the P pulse, at the measured
//! c_L for the S pulse). The run is an undamped,
//! unloaded copy of the configuration on its own mesh, with its bonds and stiffness.
//!
//! The breathing mode is the check of the long-wave limit: its period T gives lambda + mu =
//! (pi R / (T c))^2 E h (omega^2 = 4 (lambda + mu) / (rho h R^2), no curvature change, so no
//! bending), which must equal c_L^2 - c_S^2 of the pulses.

use crate::config::{ConfigError, Loading, RunConfig};
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;
use crate::simulation::{SetupError, Simulation};
use crate::wave_speeds::WaveSpeeds;
use std::f64::consts::PI;
use std::sync::Arc;

/// The two in-plane waves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wave {
    Longitudinal,
    Shear,
}

/// One network's measurement (speeds in units of c, the period in R/c).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub speeds: WaveSpeeds,
    /// The 2D Lamé constants over E h, from c_L and c_S.
    pub lambda: f64,
    pub mu: f64,
    /// The breathing period and the lambda + mu it gives.
    pub breathing_period: f64,
    pub breathing_lambda_plus_mu: f64,
}

/// The pulse's width (its Gaussian's sigma) in mean bond lengths.
pub const PULSE_BONDS: f64 = 2.5;
/// The farthest band's distance from the equator (R).
const FARTHEST: f64 = 0.8;
/// The start speed (units of c): small enough to stay linear and break nothing.
const AMPLITUDE: f64 = 1e-4;

/// Measures `cfg`'s network (its mesh, bonds and stiffness; load, damping and thresholds are
/// replaced). Errors: a bad configuration, or a wave that cannot be read (field `nodes`).
pub fn measure(cfg: &RunConfig) -> Result<Measurement, SetupError> {
    let (mesh, cfg) = network(cfg)?;
    let c_l = pulse_speed(&mesh, &cfg, Wave::Longitudinal, 1.0)?;
    let c_s = pulse_speed(&mesh, &cfg, Wave::Shear, c_l)?;
    let (mu, lambda) = (c_s * c_s, c_l * c_l - 2.0 * c_s * c_s);
    let speeds = WaveSpeeds::from_lame(lambda, mu).ok_or_else(|| failed("an unstable membrane"))?;
    let t = breathing_period(&mesh, &cfg)?;
    Ok(Measurement {
        speeds,
        lambda,
        mu,
        breathing_period: t,
        breathing_lambda_plus_mu: (PI / t).powi(2),
    })
}

/// `cfg`'s mesh and an undamped, unloaded copy of it (a vanishing impact whose velocities the
/// measurement replaces).
pub fn network(cfg: &RunConfig) -> Result<(Arc<Mesh>, RunConfig), SetupError> {
    let cfg = RunConfig {
        damping: 0.0,
        rotational_damping: 0.0,
        fragment_damping: 0.0,
        fragment_damping_start: 0.0,
        loading: Loading::impact(1e-12),
        ..cfg.clone()
    };
    cfg.validate().map_err(SetupError::Config)?;
    Ok((Arc::new(Simulation::mesh_of(&cfg)?), cfg))
}

fn failed(why: &str) -> SetupError {
    SetupError::Config(ConfigError {
        field: "nodes".into(),
        message: format!("the wave-speed measurement failed: {why}; use more nodes"),
    })
}

/// The unit vectors e_theta (south along the meridian) and e_phi at x, and x's arc distance
/// from the equator (positive north), on a sphere of radius r.
fn frame(x: V3, r: f64) -> (V3, V3, f64) {
    let rho = (x[0] * x[0] + x[1] * x[1]).sqrt().max(1e-300);
    let (cos_t, sin_t) = (x[2] / r, rho / r);
    let (cos_p, sin_p) = (x[0] / rho, x[1] / rho);
    let e_theta = [cos_t * cos_p, cos_t * sin_p, -sin_t];
    let e_phi = [-sin_p, cos_p, 0.0];
    (e_theta, e_phi, r * (x[2] / r).clamp(-1.0, 1.0).asin())
}

/// The speed of `wave` in units of c on `mesh` (with a configuration made by [`network`]);
/// `fastest`: the fastest wave that could come back from a pole (units of c: 1 for the P
/// pulse, whose speed is below c in these networks, and the measured c_L for the S pulse).
pub fn pulse_speed(
    mesh: &Arc<Mesh>,
    cfg: &RunConfig,
    wave: Wave,
    fastest: f64,
) -> Result<f64, SetupError> {
    let mut sim = Simulation::with_mesh(mesh.clone(), cfg)?;
    let (r, c) = (cfg.radius, cfg.natural_units().wave_speed);
    let l = mesh.mean_bond_length();
    let sigma = PULSE_BONDS * l;
    // Four bands from where the two halves no longer overlap (3 sigma) to `FARTHEST`.
    let first = (3.0 * sigma / r).max(0.2);
    if first > 0.6 * FARTHEST {
        return Err(failed("the pulse is too wide for the sphere"));
    }
    let band_at: Vec<f64> = (0..4)
        .map(|k| first + (FARTHEST - first) * k as f64 / 3.0)
        .collect();
    let direction = |x: V3| {
        let (e_theta, e_phi, _) = frame(x, r);
        if wave == Wave::Longitudinal {
            e_theta
        } else {
            e_phi
        }
    };
    sim.set_velocities(|x| {
        let s = frame(x, r).2;
        let a = AMPLITUDE * c * (-0.5 * (s / sigma).powi(2)).exp();
        direction(x).map(|e| e * a)
    });
    // Per band, its nodes with their mass and direction.
    let bands: Vec<Vec<(usize, f64, V3)>> = band_at
        .iter()
        .map(|&b| {
            let nodes = mesh.positions.iter().enumerate();
            nodes
                .filter(|(_, &x)| (frame(x, r).2.abs() - b * r).abs() < 0.5 * l)
                .map(|(i, &x)| (i, sim.model.mass[i], direction(x)))
                .collect()
        })
        .collect();
    if bands.iter().any(|b| b.len() < 8) {
        return Err(failed("too few nodes in a band"));
    }
    // A band is read until a wave at `fastest` from the pulse's far edge could return from a
    // pole.
    let until: Vec<f64> = band_at
        .iter()
        .map(|&b| (PI * r - b * r - 3.0 * sigma) / (fastest * c))
        .collect();
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); band_at.len()];
    while sim.time() < until[0] {
        sim.advance(false);
        // The velocities are v_{n-1/2}, half a step before the positions' time.
        let t = sim.time() - 0.5 * sim.dt();
        let v = sim.half_step_velocities();
        for (k, band) in bands.iter().enumerate().filter(|(k, _)| t < until[*k]) {
            let (mut sum, mut mass) = (0.0, 0.0);
            for &(i, m, e) in band {
                sum += m * (0..3).map(|d| v[i][d] * e[d]).sum::<f64>();
                mass += m;
            }
            series[k].push((t, sum / mass));
        }
    }
    let peaks: Vec<f64> = series.iter().map(|s| peak_time(s)).collect();
    fit_speed(&peaks, &band_at)
        .map(|v| v * r / c)
        .ok_or_else(|| failed("no pulse arrived"))
}

/// The time of a series' maximum, refined by the parabola through it and its neighbours.
fn peak_time(s: &[(f64, f64)]) -> f64 {
    let k = (0..s.len())
        .max_by(|&a, &b| s[a].1.total_cmp(&s[b].1))
        .unwrap_or(0);
    if k == 0 || k + 1 >= s.len() {
        return f64::NAN;
    }
    let (y0, y1, y2) = (s[k - 1].1, s[k].1, s[k + 1].1);
    let h = 0.5 * (s[k + 1].0 - s[k - 1].0);
    let curvature = y0 - 2.0 * y1 + y2;
    if curvature >= 0.0 {
        return s[k].0;
    }
    s[k].0 + 0.5 * h * (y0 - y2) / curvature
}

/// The least-squares slope of the bands' distances against their peak times (R/s); `None` if
/// a peak is missing or the pulse does not move outward.
fn fit_speed(peaks: &[f64], band_at: &[f64]) -> Option<f64> {
    if peaks.iter().any(|t| !t.is_finite()) {
        return None;
    }
    let n = peaks.len() as f64;
    let (mt, ms) = (
        peaks.iter().sum::<f64>() / n,
        band_at.iter().sum::<f64>() / n,
    );
    let (mut sts, mut stt) = (0.0, 0.0);
    for (t, s) in peaks.iter().zip(band_at) {
        sts += (t - mt) * (s - ms);
        stt += (t - mt) * (t - mt);
    }
    let slope = sts / stt;
    (slope > 0.0 && slope.is_finite()).then_some(slope)
}

/// The breathing period (units of R/c): the shell starts expanding uniformly at 1e-4 c, and
/// the period is twice the mean spacing of the first four zero crossings of the mass-weighted
/// mean radial displacement.
pub fn breathing_period(mesh: &Arc<Mesh>, cfg: &RunConfig) -> Result<f64, SetupError> {
    let mut sim = Simulation::with_mesh(mesh.clone(), cfg)?;
    let (r, units) = (cfg.radius, cfg.natural_units());
    sim.set_velocities(|x| x.map(|x| x / r * AMPLITUDE * units.wave_speed));
    let rest: Vec<(V3, V3)> = (mesh.positions.iter().zip(&sim.model.mass))
        .map(|(&x, &m)| (x, x.map(|x| x / r * m)))
        .collect();
    let mut crossings = Vec::new();
    let (mut t_prev, mut q_prev) = (0.0, 0.0);
    while crossings.len() < 4 && sim.time() < 40.0 * units.transit_time {
        sim.advance(false);
        let q: f64 = (sim.positions().iter().zip(&rest))
            .map(|(x, (x0, w))| (0..3).map(|k| w[k] * (x[k] - x0[k])).sum::<f64>())
            .sum();
        let t = sim.time();
        if t_prev > 0.0 && (q > 0.0) != (q_prev > 0.0) {
            crossings.push(t_prev + (t - t_prev) * q_prev / (q_prev - q));
        }
        (t_prev, q_prev) = (t, q);
    }
    if crossings.len() < 4 || !sim.broken_log().is_empty() {
        return Err(failed("the breathing mode did not oscillate"));
    }
    Ok(2.0 * (crossings[3] - crossings[0]) / 3.0 / units.transit_time)
}
