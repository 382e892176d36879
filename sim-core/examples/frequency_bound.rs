//! How far the stable step's bound sits above the network's true largest frequency, and which
//! motion (translation or rotation) that frequency belongs to: power iteration on the
//! mass-weighted stiffness D^-1/2 K D^-1/2 (D = the node masses, and for beams their moments of
//! inertia), each product a force evaluation of the real kernel at a small displacement from
//! the rest state (no dashpot acts at rest velocities).
//! `cargo run --release -p sim-core --example frequency_bound -- CONFIG_JSON [ITERATIONS] [translation]`
//! With `translation` the iteration is held to the nodes' translations (rotations zeroed after
//! every product): the top of the translational block, what the step would be if rotation
//! did not limit it.

use glam::{DMat3, DQuat, DVec3};
use sim_core::bond::{BeamForces, ChunkOutput, Network, SpringForces};
use sim_core::dynamics::{Evaluation, ForceField, State, CHUNK};
use sim_core::load::{AnyLoad, Impact};
use sim_core::model::Model;

/// The network at rest, as the operator u -> D^-1/2 K D^-1/2 u on mass-weighted
/// displacements (3 per node, 6 for beams).
struct Stiffness<'a> {
    model: &'a Model,
    network: Network,
    load: AnyLoad,
    outs: Vec<ChunkOutput>,
    inertia: Option<Vec<f64>>,
    dof: usize,
    /// Size of the displacement the product is taken at (small: the forces are linear in it).
    scale: f64,
}

impl Stiffness<'_> {
    fn apply(&mut self, u: &[f64]) -> Vec<f64> {
        let (m, n, dof, scale) = (self.model, self.model.mesh.n_nodes(), self.dof, self.scale);
        let rest = &m.mesh.positions;
        let x: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let s = scale / m.mass[i].sqrt();
                [0, 1, 2].map(|c| rest[i][c] + s * u[dof * i + c])
            })
            .collect();
        let mut st = State::new(x, vec![[0.0; 3]; n], self.inertia.is_some());
        if let (Some(rot), Some(inertia)) = (st.rot.as_mut(), &self.inertia) {
            for i in 0..n {
                let theta = DVec3::from_slice(&u[dof * i + 3..dof * i + 6]);
                let q = DQuat::from_scaled_axis(theta * (scale / inertia[i].sqrt()));
                rot.q[i] = q;
                rot.m[i] = DMat3::from_quat(q);
            }
        }
        let unit_kick = Evaluation::unit_kick();
        let data = m.bond_data(0.0);
        match &self.network {
            Network::Springs(bonds) => SpringForces {
                bonds,
                data: &data,
                load: &self.load,
                mass: &m.mass,
                inv_mass: &m.inv_mass,
                outs: &mut self.outs,
                vector: true,
                damping: false,
            }
            .evaluate(&mut st, unit_kick),
            Network::Beams(bonds) => BeamForces {
                bonds,
                load: &self.load,
                mass: &m.mass,
                inv_mass: &m.inv_mass,
                sections: m.beams.as_ref().expect("beams"),
                outs: &mut self.outs,
                damping: false,
                vector: true,
            }
            .evaluate(&mut st, unit_kick),
        }
        // With v = 0 and a unit kick the new velocities are the accelerations F/m, tau/I.
        let mut out = vec![0.0; dof * n];
        for i in 0..n {
            for c in 0..3 {
                out[dof * i + c] = -st.v_work[i][c] * m.mass[i].sqrt() / scale;
            }
            if let (Some(rot), Some(inertia)) = (st.rot.as_ref(), &self.inertia) {
                for c in 0..3 {
                    out[dof * i + 3 + c] = -rot.w_work[i][c] * inertia[i].sqrt() / scale;
                }
            }
        }
        out
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = args.get(1).map_or_else(
        || "{}".to_string(),
        |a| std::fs::read_to_string(a).unwrap_or_else(|_| a.clone()),
    );
    let cfg = sim_core::RunConfig::from_json(&text).expect("config");
    let iterations: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(400);
    let translation_only = args.get(3).is_some_and(|a| a == "translation");
    let sim = sim_core::Simulation::new(&cfg).expect("setup");
    let model = &sim.model;
    let n = model.mesh.n_nodes();
    let thresholds = model
        .beams
        .as_ref()
        .map(|b| (b, &model.bending_threshold[..]));
    let inertia = model.beams.as_ref().map(|b| b.inertia.clone());
    let dof = if inertia.is_some() { 6 } else { 3 };
    let mut k = Stiffness {
        model,
        network: Network::new(n, CHUNK, &model.bond_data(0.0), thresholds),
        load: AnyLoad::Impact(Impact::new(0.0)),
        outs: vec![ChunkOutput::default(); n.div_ceil(CHUNK)],
        inertia,
        dof,
        scale: 1e-7 * cfg.radius,
    };
    let mut u: Vec<f64> = (0..dof * n)
        .map(|k| ((k * 7919 % 1000) as f64 / 1000.0) - 0.5)
        .collect();
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let mut lambda = 0.0;
    let mut history = Vec::new();
    for it in 0..iterations {
        let nu = norm(&u);
        u.iter_mut().for_each(|a| *a /= nu);
        if translation_only && dof == 6 {
            for i in 0..n {
                u[6 * i + 3..6 * i + 6].fill(0.0);
            }
        }
        let au = k.apply(&u);
        lambda = u.iter().zip(&au).map(|(a, b)| a * b).sum::<f64>();
        u = au;
        if (it + 1) % (iterations / 8).max(1) == 0 {
            history.push(format!("{}: {:.5e}", it + 1, lambda.max(0.0).sqrt()));
        }
    }
    let omega = lambda.max(0.0).sqrt();
    let nu = norm(&u);
    let rotational = if dof == 6 {
        (0..n)
            .map(|i| (3..6).map(|c| (u[6 * i + c] / nu).powi(2)).sum::<f64>())
            .sum::<f64>()
    } else {
        0.0
    };
    let zeta = cfg.damping.max(cfg.rotational_damping);
    println!("omega_max by power iteration (Rayleigh quotient, a lower bound): {omega:.6e} rad/s after {iterations} products ({})", history.join(", "));
    println!("omega_max bound (block Gershgorin) used for the step: {:.6e} rad/s, {:.3} times the power iteration's", model.omega_max, model.omega_max / omega);
    println!("share of the top mode in rotation: {rotational:.3}; damping factor of the step sqrt(1 + zeta^2) - zeta = {:.3} (zeta {zeta})", (1.0 + zeta * zeta).sqrt() - zeta);
}
