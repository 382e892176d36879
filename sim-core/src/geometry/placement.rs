//! Random points on a sphere.
//!
//! Two rules, both deterministic for a given seed:
//! - `Uniform`: independent uniform points (a Poisson process on the sphere). Arbitrarily short
//!   bonds are possible, so the stable time step can be very small.
//! - `PoissonDisk`: random sequential adsorption. Uniform candidates are drawn one after another
//!   and a candidate is kept only if no kept point lies within the chord distance
//!   `d_min = min_separation * sqrt(4 pi R^2 / N)`; drawing stops when N points are kept. With the
//!   default `min_separation = 0.5` the disks cover about 20 % of the sphere, far below the
//!   jamming coverage (about 55 %), so few candidates are rejected while the shortest bond is
//!   bounded from below.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rustc_hash::FxHashMap;
use std::f64::consts::PI;

/// How the points are placed.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    Default,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Random sequential adsorption with a minimum separation (the default).
    #[default]
    PoissonDisk,
    /// Pure uniform random points.
    Uniform,
}

/// Why no point set could be made.
#[derive(Debug, Clone, PartialEq)]
pub enum PlacementError {
    /// Random sequential adsorption gave up: the minimum separation is too large for N.
    TooDense { placed: usize, wanted: usize },
}

impl std::fmt::Display for PlacementError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlacementError::TooDense { placed, wanted } => write!(
                f,
                "min_separation: only {placed} of {wanted} points fit at this separation; use a smaller value"
            ),
        }
    }
}

/// A uniform random point on the sphere of radius `radius`.
fn uniform_point(rng: &mut Pcg64, radius: f64) -> [f64; 3] {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..2.0 * PI);
    let s = (1.0 - z * z).max(0.0).sqrt();
    [radius * s * phi.cos(), radius * s * phi.sin(), radius * z]
}

/// Places `n` points on the sphere of radius `radius`.
///
/// `min_separation` is in units of the mean spacing `sqrt(4 pi R^2 / n)` and is used only by
/// `PoissonDisk`.
pub fn place_points(
    n: usize,
    radius: f64,
    placement: Placement,
    min_separation: f64,
    seed: u64,
) -> Result<Vec<[f64; 3]>, PlacementError> {
    let mut rng = Pcg64::seed_from_u64(seed);
    match placement {
        Placement::Uniform => Ok((0..n).map(|_| uniform_point(&mut rng, radius)).collect()),
        Placement::PoissonDisk => {
            let d_min = min_separation * (4.0 * PI * radius * radius / n as f64).sqrt();
            if d_min <= 0.0 {
                return Ok((0..n).map(|_| uniform_point(&mut rng, radius)).collect());
            }
            adsorb(n, radius, d_min, &mut rng)
        }
    }
}

/// Random sequential adsorption with a hash grid of cell size 2 d_min: a disk of radius d_min
/// around a candidate touches at most 2 cells per axis, so 8 cells are searched.
fn adsorb(
    n: usize,
    radius: f64,
    d_min: f64,
    rng: &mut Pcg64,
) -> Result<Vec<[f64; 3]>, PlacementError> {
    let cell = 2.0 * d_min;
    let inv_cell = 1.0 / cell;
    let d2 = d_min * d_min;
    // Cell -> first point in it; `next` chains the points of a cell (no allocation per cell).
    let mut head: FxHashMap<u64, u32> = FxHashMap::default();
    head.reserve(n);
    let mut next: Vec<u32> = Vec::with_capacity(n);
    let key = |c: [i32; 3]| -> u64 {
        let m = |v: i32| (v as i64 + (1 << 20)) as u64 & 0x1f_ffff;
        m(c[0]) << 42 | m(c[1]) << 21 | m(c[2])
    };
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(n);
    let max_attempts = 100 * n as u64 + 1000;
    let mut attempts = 0u64;
    while points.len() < n {
        attempts += 1;
        if attempts > max_attempts {
            return Err(PlacementError::TooDense {
                placed: points.len(),
                wanted: n,
            });
        }
        let p = uniform_point(rng, radius);
        // The lower cell index of the 2x2x2 block that covers the disk around p.
        let mut lo = [0i32; 3];
        let mut home = [0i32; 3];
        for k in 0..3 {
            let u = p[k] * inv_cell;
            home[k] = u.floor() as i32;
            lo[k] = if u - u.floor() < 0.5 {
                home[k] - 1
            } else {
                home[k]
            };
        }
        let mut free = true;
        'search: for dx in 0..2 {
            for dy in 0..2 {
                for dz in 0..2 {
                    let mut j = head
                        .get(&key([lo[0] + dx, lo[1] + dy, lo[2] + dz]))
                        .copied()
                        .unwrap_or(u32::MAX);
                    while j != u32::MAX {
                        let q = points[j as usize];
                        let r2 =
                            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                        if r2 < d2 {
                            free = false;
                            break 'search;
                        }
                        j = next[j as usize];
                    }
                }
            }
        }
        if free {
            let id = points.len() as u32;
            let h = head.entry(key(home)).or_insert(u32::MAX);
            next.push(*h);
            *h = id;
            points.push(p);
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_disk_respects_the_minimum_separation() {
        let n = 3000;
        let pts = place_points(n, 2.0, Placement::PoissonDisk, 0.6, 7).unwrap();
        let d_min = 0.6 * (4.0 * PI * 4.0 / n as f64).sqrt();
        let mut closest = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                let d = (0..3)
                    .map(|k| (pts[i][k] - pts[j][k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                closest = closest.min(d);
            }
            let r = (0..3).map(|k| pts[i][k].powi(2)).sum::<f64>().sqrt();
            assert!((r - 2.0).abs() < 1e-12);
        }
        assert!(closest >= d_min, "closest pair {closest} < d_min {d_min}");
        assert!(
            closest < 1.2 * d_min,
            "the rule should be active, closest {closest}"
        );
    }

    #[test]
    fn same_seed_same_points() {
        let a = place_points(500, 1.0, Placement::PoissonDisk, 0.5, 3).unwrap();
        let b = place_points(500, 1.0, Placement::PoissonDisk, 0.5, 3).unwrap();
        let c = place_points(500, 1.0, Placement::PoissonDisk, 0.5, 4).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn too_dense_is_an_error() {
        let e = place_points(200, 1.0, Placement::PoissonDisk, 1.5, 1).unwrap_err();
        assert!(e.to_string().contains("min_separation"));
    }
}
