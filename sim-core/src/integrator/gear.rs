//! Gear's fifth-order predictor-corrector for x'' = a(x, x') (Gear 1971; the six-value
//! coefficients as tabulated by Allen and Tildesley, "Computer Simulation of Liquids", app. E),
//! the integrator the model's authors used.
//!
//! Every node carries the scaled values r_k = dt^k / k! d^k x / dt^k, k = 0 ..= 5. A step at t_n
//! starts from the values predicted for t_n: the kernel evaluates the acceleration a at the
//! predicted x_n, v_n (bonds break there, energies are measured there); the corrector adds
//! c_k delta, delta = dt^2 / 2 (a - a_predicted), to every value; the predictor (the Taylor
//! series, Pascal's triangle) then carries the corrected values to t_{n+1}. One force
//! evaluation per step, as for velocity Verlet. x and v stay unscaled in the simulation's
//! buffers (the kernel reads them); r2 ..= r5 live here.

use super::stepper::Integrator;
use crate::dynamics::{Evaluation, ForceField, NodeUpdate, State, CHUNK};
use crate::geometry::voronoi::V3;
use rayon::prelude::*;

/// No restart slot.
const NONE: u32 = u32::MAX;

/// Corrector coefficients c_0 ..= c_5 for a second-order equation. c_0 is 3/20 when the force
/// depends on positions only and 3/16 when it depends on velocities too (the dashpots).
fn coefficients(velocity_dependent: bool) -> [f64; 6] {
    let c0 = if velocity_dependent {
        3.0 / 16.0
    } else {
        3.0 / 20.0
    };
    [c0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0]
}

/// Gear's predictor-corrector as an [`Integrator`]: the higher derivatives live in a
/// [`GearState`] made at the start.
pub struct Gear {
    dt: f64,
    velocity_dependent: bool,
    state: Option<GearState>,
}

impl Gear {
    /// `velocity_dependent`: whether forces depend on velocities (dashpots), which sets c_0.
    pub fn new(dt: f64, velocity_dependent: bool) -> Gear {
        Gear {
            dt,
            velocity_dependent,
            state: None,
        }
    }

    fn evaluation(&self, dt: f64, diagnostics: bool) -> Evaluation {
        Evaluation {
            update: NodeUpdate::Acceleration,
            half: 0.0,
            dt,
            diagnostics,
        }
    }
}

impl Integrator for Gear {
    /// The derivatives at t_0, so that the first steps carry no start-up error (zero higher
    /// derivatives would leave an energy offset of order dt^2). With a_0 from one evaluation,
    /// the jerk and snap are central differences of the acceleration at t_0 +- dt along the
    /// Taylor trajectory (x_0 + s v_0 + s^2/2 a_0 + s^3/6 j, v_0 + s a_0 + s^2/2 j), evaluated
    /// twice: the second pass includes the jerk of the first. Errors: O(dt^2) in the jerk and
    /// snap, so O(dt^5) in the scaled values the predictor uses.
    fn start(&mut self, st: &mut State, forces: &mut dyn ForceField) {
        let e = self.evaluation(0.0, false);
        forces.evaluate(st, e);
        let (x0, v0, a0) = (st.x.clone(), st.v.clone(), st.v_work.clone());
        let n = x0.len();
        let h = self.dt;
        let mut jerk = vec![[0.0; 3]; n];
        let mut snap = vec![[0.0; 3]; n];
        let mut a_at = [vec![[0.0; 3]; n], vec![[0.0; 3]; n]];
        for _pass in 0..2 {
            for (k, s) in [h, -h].into_iter().enumerate() {
                for i in 0..n {
                    for d in 0..3 {
                        st.x[i][d] = x0[i][d]
                            + s * v0[i][d]
                            + s * s / 2.0 * a0[i][d]
                            + s * s * s / 6.0 * jerk[i][d];
                        st.v[i][d] = v0[i][d] + s * a0[i][d] + s * s / 2.0 * jerk[i][d];
                    }
                }
                forces.evaluate(st, e);
                a_at[k].copy_from_slice(&st.v_work);
            }
            for i in 0..n {
                for d in 0..3 {
                    let (ap, am) = (a_at[0][i][d], a_at[1][i][d]);
                    jerk[i][d] = (ap - am) / (2.0 * h);
                    snap[i][d] = (ap - 2.0 * a0[i][d] + am) / (h * h);
                }
            }
        }
        st.x.copy_from_slice(&x0);
        st.v.copy_from_slice(&v0);
        st.x_at_forces.copy_from_slice(&st.x);
        self.state = Some(GearState::new(
            &a0,
            &jerk,
            &snap,
            h,
            self.velocity_dependent,
        ));
    }

    /// Evaluates the acceleration at the predicted x_n, v_n; nodes of bonds that broke there
    /// restart with the force jump; then corrects x_n (into `x_at_forces`) and predicts t_{n+1}.
    fn step(&mut self, st: &mut State, forces: &mut dyn ForceField, diagnostics: bool) {
        forces.evaluate(st, self.evaluation(self.dt, diagnostics));
        let gear = self
            .state
            .as_mut()
            .expect("Gear::start runs before the first step");
        let a = &st.v_work;
        forces.broken_bond_accelerations(st, &mut |i, lost| gear.add_jump(i, a[i], lost));
        gear.correct_predict(&mut st.x, &mut st.v, &st.v_work, &mut st.x_at_forces);
    }
}

/// The higher derivatives r2 ..= r5 of every node.
pub struct GearState {
    higher: Vec<[V3; 4]>,
    /// Per node: its index in `restart_accel` if its force jumps in this step (a bond broke),
    /// else `NONE`; see [`GearState::add_jump`].
    restart: Vec<u32>,
    /// Those nodes with their acceleration as it was with the broken bonds still acting.
    restart_accel: Vec<(u32, V3)>,
    dt: f64,
    c: [f64; 6],
}

impl GearState {
    /// Starts from the derivatives at t_0: the acceleration `a0`, its rate (jerk) `j0` and the
    /// next one (snap) `s0`; the fifth derivative starts at zero.
    pub fn new(a0: &[V3], j0: &[V3], s0: &[V3], dt: f64, velocity_dependent: bool) -> GearState {
        let scale = [dt * dt / 2.0, dt * dt * dt / 6.0, dt * dt * dt * dt / 24.0];
        let sc = |v: &V3, k: usize| [scale[k] * v[0], scale[k] * v[1], scale[k] * v[2]];
        GearState {
            higher: a0
                .iter()
                .zip(j0)
                .zip(s0)
                .map(|((a, j), s)| [sc(a, 0), sc(j, 1), sc(s, 2), [0.0; 3]])
                .collect(),
            restart: vec![NONE; a0.len()],
            restart_accel: Vec::new(),
            dt,
            c: coefficients(velocity_dependent),
        }
    }

    /// Records that node `i` lost the acceleration `lost` in this step: a bond broke at t_n
    /// (`a_now`: its acceleration without that bond). A break is a jump of the force, which the
    /// predictor's smooth Taylor model cannot follow: without a restart the corrector would
    /// move the node by c_0 dt^2/2 times the jump, and the stale higher derivatives would keep
    /// the removed force alive for a few steps (both cost energy). Instead x_n and v_n are
    /// corrected with the force as it acted up to t_n, the second derivative starts afresh from
    /// the new force and the higher ones from zero.
    pub fn add_jump(&mut self, i: usize, a_now: V3, lost: V3) {
        let slot = if self.restart[i] == NONE {
            self.restart[i] = self.restart_accel.len() as u32;
            self.restart_accel.push((i as u32, a_now));
            self.restart_accel.len() - 1
        } else {
            self.restart[i] as usize
        };
        let a = &mut self.restart_accel[slot].1;
        for d in 0..3 {
            a[d] += lost[d];
        }
    }

    /// Corrects the values predicted for t_n with the accelerations `a` found there, writes the
    /// corrected positions to `x_corrected`, and leaves the values predicted for t_{n+1} in
    /// `x`, `v` and the state. Node by node, in parallel: no order-dependent sums.
    pub fn correct_predict(
        &mut self,
        x: &mut [V3],
        v: &mut [V3],
        a: &[V3],
        x_corrected: &mut [V3],
    ) {
        let (dt, c) = (self.dt, self.c);
        let h = 0.5 * dt * dt;
        // Restarted nodes: correct with the force that acted up to t_n, then start the second
        // derivative from the new force and drop the higher ones.
        for &(i, a_with) in &self.restart_accel {
            let i = i as usize;
            let g = &mut self.higher[i];
            for d in 0..3 {
                let delta = h * a_with[d] - g[0][d];
                x[i][d] += c[0] * delta;
                v[i][d] += c[1] * delta / dt;
            }
            x_corrected[i] = x[i];
            *g = [[0.0; 3]; 4];
            for d in 0..3 {
                g[0][d] = h * a[i][d];
            }
        }
        let restart = &self.restart;
        x.par_chunks_mut(CHUNK)
            .zip(v.par_chunks_mut(CHUNK))
            .zip(a.par_chunks(CHUNK))
            .zip(x_corrected.par_chunks_mut(CHUNK))
            .zip(self.higher.par_chunks_mut(CHUNK))
            .zip(restart.par_chunks(CHUNK))
            .for_each(|(((((x, v), a), xc), g), restart)| {
                for i in 0..x.len() {
                    if restart[i] != NONE {
                        // Corrected above; r2 holds the new force, r3 ..= r5 are zero: predict.
                        for d in 0..3 {
                            let (r1, r2) = (v[i][d] * dt, g[i][0][d]);
                            x[i][d] += r1 + r2;
                            v[i][d] = (r1 + 2.0 * r2) / dt;
                        }
                        continue;
                    }
                    for d in 0..3 {
                        let delta = h * a[i][d] - g[i][0][d];
                        let r0 = x[i][d] + c[0] * delta;
                        let r1 = v[i][d] * dt + c[1] * delta;
                        let r2 = g[i][0][d] + delta;
                        let r3 = g[i][1][d] + c[3] * delta;
                        let r4 = g[i][2][d] + c[4] * delta;
                        let r5 = g[i][3][d] + c[5] * delta;
                        xc[i][d] = r0;
                        x[i][d] = r0 + r1 + r2 + r3 + r4 + r5;
                        v[i][d] = (r1 + 2.0 * r2 + 3.0 * r3 + 4.0 * r4 + 5.0 * r5) / dt;
                        g[i][0][d] = r2 + 3.0 * r3 + 6.0 * r4 + 10.0 * r5;
                        g[i][1][d] = r3 + 4.0 * r4 + 10.0 * r5;
                        g[i][2][d] = r4 + 5.0 * r5;
                        g[i][3][d] = r5;
                    }
                }
            });
        for &(i, _) in &self.restart_accel {
            self.restart[i as usize] = NONE;
        }
        self.restart_accel.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x'' = -w^2 x through the corrector alone: the global error of a fifth-order scheme falls
    /// by 2^5 or more when dt halves (velocity Verlet: by 2^2).
    #[test]
    fn harmonic_oscillator_converges_at_high_order() {
        let w = 1.0f64;
        let t_end = 10.0;
        let error = |dt: f64| {
            let steps = (t_end / dt).round() as usize;
            let (mut x, mut v) = (vec![[1.0, 0.0, 0.0]], vec![[0.0; 3]]);
            // x = cos(w t): a0 = -w^2, jerk 0, snap w^4.
            let z = [[0.0; 3]];
            let mut gear = GearState::new(
                &[[-w * w, 0.0, 0.0]],
                &z,
                &[[w.powi(4), 0.0, 0.0]],
                dt,
                false,
            );
            let mut xc = vec![[0.0; 3]];
            for _ in 0..=steps {
                let a = [[-w * w * x[0][0], 0.0, 0.0]];
                gear.correct_predict(&mut x, &mut v, &a, &mut xc);
            }
            // xc is the corrected value at t = steps * dt.
            (xc[0][0] - (w * steps as f64 * dt).cos()).abs()
        };
        let (e1, e2) = (error(0.02), error(0.01));
        assert!(e1 < 1e-6, "error at dt = 0.02: {e1:e}");
        assert!(
            e1 / e2 > 16.0,
            "order: error ratio {} at dt halved",
            e1 / e2
        );
    }
}
