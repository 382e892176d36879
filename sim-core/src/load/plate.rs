//! A throw at a rigid plate, as the eggs of the experiment were thrown at the ground: every node
//! starts with the same velocity v0 toward the plane z = z_p (normal +z) below the shell.
//!
//! A node i below the plane (penetration delta = z_p - z_i > 0) feels the penalty force
//! F_n = k delta^(3/2) along +z, Hertz's law for a smooth contact, with
//! k = f E h / sqrt(l) (l the mean bond length, f the config's `contact_stiffness`): the contact
//! of a node stands for that of a cap of radius ~ l, and E h / sqrt(l) makes the contact as stiff
//! as a bond (dF/d delta ~ E h) at delta ~ l / 2, so penetrations stay small (delta / l ~
//! (v0 / c)^0.8) without the contact setting the time step. The normal force is conservative
//! (potential 2/5 k delta^(5/2)); its work is booked by the kernel as the load's work, so the
//! ledger carries the contact energy while a node is in contact and returns it on release.
//!
//! Friction (optional, `friction` = mu): regularised Coulomb,
//! F_t = - mu F_n v_t / sqrt(|v_t|^2 + v_r^2), v_r = 0.01 max(v0, v*) (v* the impact's critical
//! speed), so that a node sliding faster than v_r feels mu F_n against its sliding and one at
//! rest a viscous force instead of a discontinuity. The viscous part is explicit: it stays
//! stable while mu (v0 / v_r) dt / t_n < 2, t_n a node's contact time, which mu <= 1 and
//! v_r = v0 / 100 keep for contacts longer than 50 steps (the shell's last hundreds). Its work
//! (negative) is in the ledger's work too.

use super::traits::Load;
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;

/// Regularisation speed of the friction, in units of max(v0, v*).
pub const FRICTION_REGULARISATION: f64 = 0.01;

/// The plate: a rigid plane z = `height` with normal +z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    /// Start speed toward the plate v0 (m/s).
    pub velocity: f64,
    /// Height z_p of the plane (m).
    pub height: f64,
    /// Penalty stiffness k of F = k delta^(3/2) (N / m^(3/2)).
    pub stiffness: f64,
    /// Coulomb friction coefficient mu.
    pub friction: f64,
    /// Regularisation speed v_r of the friction (m/s), > 0.
    pub slip_speed: f64,
}

impl Plate {
    /// The plane `gap` R below the lowest node of `mesh`, and the stiffness unit
    /// `young_thickness` (E h) / sqrt(mean bond length).
    pub fn below(mesh: &Mesh, young_thickness: f64, gap: f64) -> PlateBuilder {
        let lowest = mesh
            .positions
            .iter()
            .map(|p| p[2])
            .fold(f64::INFINITY, f64::min);
        PlateBuilder {
            height: lowest - gap * mesh.radius,
            unit_stiffness: young_thickness / mesh.mean_bond_length().sqrt(),
        }
    }

    /// The plate's normal force k delta^(3/2) on a node at height `z` (0 above the plane).
    #[inline(always)]
    pub fn normal_force(&self, z: f64) -> f64 {
        let delta = self.height - z;
        if delta <= 0.0 {
            return 0.0;
        }
        self.stiffness * delta * delta.sqrt()
    }

    /// The plate's force on a node at `x` moving at `v`.
    #[inline(always)]
    pub fn contact_force(&self, x: V3, v: V3) -> V3 {
        let f_n = self.normal_force(x[2]);
        if f_n == 0.0 {
            return [0.0; 3];
        }
        if self.friction == 0.0 {
            return [0.0, 0.0, f_n];
        }
        let slip = (v[0] * v[0] + v[1] * v[1] + self.slip_speed * self.slip_speed).sqrt();
        let s = -self.friction * f_n / slip;
        [s * v[0], s * v[1], f_n]
    }

    /// The normal force's potential energy 2/5 k delta^(5/2) at height `z` (J).
    pub fn contact_energy(&self, z: f64) -> f64 {
        let delta = (self.height - z).max(0.0);
        0.4 * self.stiffness * delta * delta * delta.sqrt()
    }
}

/// The geometry half of a [`Plate`]: where the plane is and the stiffness unit E h / sqrt(l).
#[derive(Clone, Copy, Debug)]
pub struct PlateBuilder {
    pub height: f64,
    pub unit_stiffness: f64,
}

impl PlateBuilder {
    /// The plate for start speed `velocity`, stiffness factor and friction mu; the friction's
    /// regularisation speed is [`FRICTION_REGULARISATION`] times max(v0, `v_star`).
    pub fn build(self, velocity: f64, stiffness_factor: f64, friction: f64, v_star: f64) -> Plate {
        let slip = FRICTION_REGULARISATION * velocity.max(v_star);
        Plate {
            velocity,
            height: self.height,
            stiffness: stiffness_factor * self.unit_stiffness,
            friction,
            slip_speed: slip,
        }
    }
}

impl Load for Plate {
    const ACTS: bool = true;

    fn initial_velocity(&self, _x_i: V3) -> V3 {
        [0.0, 0.0, -self.velocity]
    }

    fn centre_of_mass_velocity(&self) -> V3 {
        [0.0, 0.0, -self.velocity]
    }

    #[inline(always)]
    fn force(&self, i: usize, x: &[V3], v: &[V3]) -> V3 {
        self.contact_force(x[i], v[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate(friction: f64) -> Plate {
        Plate {
            velocity: 1.0,
            height: 0.0,
            stiffness: 1e4,
            friction,
            slip_speed: 0.01,
        }
    }

    /// A point of mass `m` dropped at `v0` on the plate from height `z0`, integrated by the
    /// simulation's kick-drift velocity Verlet with step `dt` until it is above z0 again;
    /// returns (velocity out, contact time, largest penetration).
    fn bounce(p: &Plate, m: f64, v0: V3, z0: f64, dt: f64) -> (V3, f64, f64) {
        let mut x = [0.0, 0.0, z0];
        let a0 = p.contact_force(x, v0);
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = v0[k] - a0[k] / m * 0.5 * dt;
        }
        let (mut t_in, mut t_out, mut depth) = (None, None, 0.0f64);
        for n in 0..10_000_000u64 {
            let f = p.contact_force(x, v);
            let t = n as f64 * dt;
            if f[2] > 0.0 && t_in.is_none() {
                t_in = Some(t);
            }
            if f[2] == 0.0 && t_in.is_some() && t_out.is_none() {
                t_out = Some(t);
            }
            depth = depth.max(p.height - x[2]);
            for k in 0..3 {
                v[k] += f[k] / m * dt;
                x[k] += v[k] * dt;
            }
            if x[2] > z0 {
                break;
            }
        }
        let tc = t_out.expect("left the plate") - t_in.expect("touched the plate");
        (v, tc, depth)
    }

    /// Hertz's contact time of a point mass m at v0 on the potential 2/5 k delta^(5/2): energy
    /// conservation gives delta_max = (5 m v0^2 / 4 k)^(2/5) and
    /// t_c = 2 int_0^dmax d delta / sqrt(v0^2 - 4 k delta^(5/2) / 5 m) = 2 I dmax / v0 with
    /// I = int_0^1 du / sqrt(1 - u^(5/2)) = (2/5) B(2/5, 1/2).
    fn hertz_contact_time(m: f64, k: f64, v0: f64) -> f64 {
        let dmax = (1.25 * m * v0 * v0 / k).powf(0.4);
        2.0 * HERTZ_INTEGRAL * dmax / v0
    }

    /// (2/5) B(2/5, 1/2) = 0.4 Gamma(0.4) Gamma(0.5) / Gamma(0.9), checked by quadrature below.
    const HERTZ_INTEGRAL: f64 = 1.471_6;

    #[test]
    fn hertz_integral_is_what_the_contact_time_uses() {
        // u = 1 - w^2 removes the endpoint singularity: du / sqrt(1 - u^2.5) = 2 w dw / sqrt(..).
        let n = 200_000;
        let mut sum = 0.0;
        for k in 0..n {
            let w = (k as f64 + 0.5) / n as f64;
            let u: f64 = 1.0 - w * w;
            sum += 2.0 * w / (1.0 - u.powf(2.5)).sqrt() / n as f64;
        }
        assert!((sum - HERTZ_INTEGRAL).abs() < 2e-4, "integral {sum}");
    }

    #[test]
    fn a_node_bounces_elastically_with_hertz_contact_time() {
        let p = plate(0.0);
        let (m, v0) = (1.0, 1.0);
        let tc_theory = hertz_contact_time(m, p.stiffness, v0);
        // 200 steps per contact time, the resolution a shell node's contact has at dt_fraction 0.1.
        let dt = tc_theory / 200.0;
        let (v, tc, depth) = bounce(&p, m, [0.0, 0.0, -v0], 0.0123, dt);
        // Velocity Verlet keeps the energy to O(dt^2) at the non-smooth entry: |e - 1| ~ 1e-4.
        let restitution = v[2] / v0;
        assert!(
            (restitution - 1.0).abs() < 1e-3,
            "restitution {restitution}"
        );
        assert!(
            (tc - tc_theory).abs() < 2.0 * dt,
            "contact time {tc} vs {tc_theory}"
        );
        let dmax = (1.25 * m * v0 * v0 / p.stiffness).powf(0.4);
        assert!(
            (depth - dmax).abs() < 1e-2 * dmax,
            "depth {depth} vs {dmax}"
        );
    }

    #[test]
    fn restitution_error_falls_with_the_step() {
        let p = plate(0.0);
        let tc = hertz_contact_time(1.0, p.stiffness, 1.0);
        let err = |steps: f64| {
            let (v, _, _) = bounce(&p, 1.0, [0.0, 0.0, -1.0], 0.0123, tc / steps);
            (v[2] - 1.0).abs()
        };
        let (coarse, fine) = (err(50.0), err(400.0));
        assert!(fine < coarse / 4.0, "coarse {coarse}, fine {fine}");
    }

    #[test]
    fn friction_slows_sliding_and_never_reverses_it() {
        let p = plate(0.5);
        let dt = hertz_contact_time(1.0, p.stiffness, 1.0) / 200.0;
        let (v, _, _) = bounce(&p, 1.0, [0.3, 0.0, -1.0], 0.0123, dt);
        // Full sliding loses mu times the normal impulse 2 m v0 = 1.0 > 0.3: the node sticks.
        assert!(
            v[0] >= 0.0 && v[0] < 0.01,
            "tangential speed after {}",
            v[0]
        );
        let (v, _, _) = bounce(&p, 1.0, [3.0, 0.0, -1.0], 0.0123, dt);
        // Sliding throughout: the tangential speed falls by mu * 2 v0 = 1.0.
        assert!((v[0] - 2.0).abs() < 0.01, "tangential speed after {}", v[0]);
    }

    #[test]
    fn no_force_above_the_plane_and_energy_is_the_force_integral() {
        let p = plate(0.0);
        assert_eq!(p.contact_force([0.0, 0.0, 1e-9], [0.0; 3]), [0.0; 3]);
        let (z, h) = (-0.01, 1e-7);
        let slope = (p.contact_energy(z - h) - p.contact_energy(z + h)) / (2.0 * h);
        let f = p.contact_force([0.0, 0.0, z], [0.0; 3])[2];
        assert!((slope - f).abs() < 1e-6 * f, "dU/d delta {slope} vs F {f}");
    }
}
