//! Fragment damping: a drag on each node's motion relative to the rigid motion of its fragment.
//!
//! Bond dashpots act on each bond's stretching rate, so a mode of frequency omega gets the
//! damping ratio zeta omega / omega_max: the fast waves a break sends out die within a few
//! periods, the slow flexural ringing of a large fragment hardly at all, and a ringing fragment
//! keeps breaking bonds now and then long after the break-up (docs/model-variants.md). This
//! drag acts on what is left of a node's velocity after its fragment's rigid motion
//! (translation and rotation about the centre of mass, [`crate::motion`]) is taken out,
//! whatever its frequency: du/dt = -gamma u, applied exactly after each step,
//! u <- u exp(-gamma dt), and the same for a beam node's spin relative to the fragment's
//! angular velocity. It conserves every fragment's momentum and angular momentum, leaves a
//! rigidly moving fragment alone, and removes exactly the kinetic energy it takes, which the
//! ledger books as dissipated. Before the first break the whole shell is one fragment, so its
//! radial expansion is damped too: the loads' critical values move (measured in
//! docs/model-variants.md).

use crate::dynamics::state::State;
use crate::geometry::voronoi::V3;
use crate::motion::{rigid_motions_dense, FragmentScratch, NodeMotion, RigidMotion};
use glam::DVec3;

/// The drag with rate `rate` (1/s) and its reused buffer.
pub struct FragmentDamping {
    rate: f64,
    /// The midpoints (x_n + x_{n+1}) / 2 of the last step, where v_{n+1/2} belongs.
    midpoints: Vec<V3>,
    /// The fragments' rigid motions and their buffers, reused from step to step.
    rigid: Vec<RigidMotion>,
    scratch: FragmentScratch,
}

impl FragmentDamping {
    pub fn new(rate: f64) -> FragmentDamping {
        FragmentDamping {
            rate,
            midpoints: Vec::new(),
            rigid: Vec::new(),
            scratch: FragmentScratch::default(),
        }
    }

    /// Applies one step's drag to the state after a velocity Verlet step (positions x_{n+1},
    /// x_n kept as the positions at the forces, velocities v_{n+1/2}), with the fragments of
    /// `labels`; `inertia` is the beams' nodal moment of inertia. Returns the kinetic energy
    /// removed (J).
    pub fn apply(
        &mut self,
        labels: &[u32],
        state: &mut State,
        mass: &[f64],
        inertia: Option<&[f64]>,
        dt: f64,
    ) -> f64 {
        let keep = (-self.rate * dt).exp();
        self.midpoints.clear();
        self.midpoints
            .extend(state.x.iter().zip(&state.x_at_forces).map(|(a, b)| {
                [
                    0.5 * (a[0] + b[0]),
                    0.5 * (a[1] + b[1]),
                    0.5 * (a[2] + b[2]),
                ]
            }));
        let spin = state.rot.as_ref().zip(inertia);
        rigid_motions_dense(
            labels,
            &NodeMotion {
                x: &self.midpoints,
                v: &state.v,
                mass,
                spin: spin.map(|(r, i)| (&r.w[..], i)),
            },
            &mut self.scratch,
            &mut self.rigid,
        );
        let (rigid, sc) = (&self.rigid, &self.scratch);
        let mut removed = 0.0;
        for (i, v) in state.v.iter_mut().enumerate() {
            let f = &rigid[sc.node_fragment(i)];
            let r = DVec3::from_array(self.midpoints[i]) - f.centre;
            let v_rigid = f.velocity + f.omega.cross(r);
            let old = DVec3::from_array(*v);
            let new = v_rigid + (old - v_rigid) * keep;
            removed += 0.5 * mass[i] * (old.length_squared() - new.length_squared());
            *v = new.to_array();
        }
        if let (Some(rot), Some(inertia)) = (state.rot.as_mut(), inertia) {
            for (i, w) in rot.w.iter_mut().enumerate() {
                let omega = rigid[sc.node_fragment(i)].omega;
                let new = omega + (*w - omega) * keep;
                removed += 0.5 * inertia[i] * (w.length_squared() - new.length_squared());
                *w = new;
            }
        }
        removed
    }
}
