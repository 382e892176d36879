//! The plate throw: an intact shell's bounce against the quasi-static estimate, the energy
//! ledger with breaking, damping and friction, thread-count independence and the config's
//! errors. (A single node's Hertz bounce is tested in `load::plate`.)

mod common;

use common::{assert_refused, on_threads};
use sim_core::config::{BondModel, CrossSection, Loading, RunConfig};
use sim_core::{RunControl, Simulation};

/// The crack-forming beam model of configs/paper-plate.json (without its fragment damping,
/// with bond damping 0.1 and the default time step) at `nodes`, thrown at E0/E* = `energy_ratio`.
fn beam_throw(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        bond_model: BondModel::Beam,
        cross_section: CrossSection::Triangles,
        thickness: 0.02,
        poisson_ratio: 0.3,
        damping: 0.1,
        rotational_damping: 0.3,
        max_time: 30.0,
        loading: Loading::plate(energy_ratio),
        ..RunConfig::default()
    }
}

/// Height of the plate of `sim`'s configuration: `gap` R below the lowest node.
fn plate_height(sim: &Simulation) -> f64 {
    let gap = match sim.cfg.loading {
        Loading::Plate { gap, .. } => gap,
        _ => panic!("a plate throw"),
    };
    let lowest = sim
        .mesh()
        .positions
        .iter()
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min);
    lowest - gap * sim.cfg.radius
}

/// Reissner's quasi-static estimate of an intact thin shell's contact time on a rigid plane,
/// in R/c: half a period of the shell's mass on the linear point-load stiffness
/// k = 4 E h^2 / (R sqrt(3 (1 - nu^2))), t_c = pi sqrt(M / k) (docs/model.md, "Plate").
fn reissner_contact_time(cfg: &RunConfig) -> f64 {
    let u = cfg.natural_units();
    let nu = cfg.poisson_ratio;
    let k = 4.0 * cfg.young * cfg.thickness.powi(2) / (cfg.radius * (3.0 * (1.0 - nu * nu)).sqrt());
    std::f64::consts::PI * (u.total_mass / k).sqrt() / u.transit_time
}

#[test]
fn an_intact_shell_bounces_off_the_plate_in_the_estimated_time() {
    // The stiffest contact allowed, so that the shell's compliance, not the penalty's, is
    // measured (the default penalty adds its own: 47 R/c instead of 40 in this setup).
    let mut cfg = beam_throw(2000, 1e-4);
    if let Loading::Plate {
        contact_stiffness, ..
    } = &mut cfg.loading
    {
        *contact_stiffness = 100.0;
    }
    cfg.thickness = 0.05;
    cfg.damping = 0.0;
    cfg.rotational_damping = 0.0;
    let estimate = reissner_contact_time(&cfg);
    let mut sim = Simulation::new(&cfg).unwrap();
    let z_p = plate_height(&sim);
    let t_unit = cfg.natural_units().transit_time;
    let (mut t_in, mut t_out) = (None, None);
    while sim.time() < 3.0 * estimate * t_unit {
        sim.advance(false);
        let touching = sim.positions().iter().any(|p| p[2] < z_p);
        match (touching, t_in, t_out) {
            (true, None, _) => t_in = Some(sim.time()),
            (false, Some(_), None) => t_out = Some(sim.time()),
            (true, Some(_), Some(_)) => t_out = None,
            _ => {}
        }
        if t_out.is_some_and(|t| sim.time() > t + 0.5 * estimate * t_unit) {
            break;
        }
    }
    sim.advance(true);
    let contact = (t_out.expect("left the plate") - t_in.expect("touched the plate")) / t_unit;
    let s = sim.last_scalars();
    assert_eq!(sim.broken_log().len(), 0);
    // Measured 40.4 R/c against 32.0: the discrete shell is softer than Reissner's continuum
    // (docs/model.md, "Plate"); the tolerance is that 26 % and a margin, not a fit.
    let ratio = contact / estimate;
    assert!(
        (1.0..1.35).contains(&ratio),
        "contact {contact} R/c vs estimate {estimate}"
    );
    // Elastic: the kinetic energy comes back but for what the bounce left in vibrations.
    let e0 = 0.5 * cfg.natural_units().total_mass * cfg.impact_velocity().powi(2);
    let back = s.kinetic / e0;
    assert!((0.98..=1.0).contains(&back), "kinetic energy back: {back}");
    assert!(
        (s.kinetic + s.elastic + s.rotational - s.work - e0).abs() < 1e-3 * e0,
        "{s:?}"
    );
}

#[test]
fn a_breaking_throw_with_friction_closes_the_ledger_on_any_thread_count() {
    let mut cfg = beam_throw(2000, 3.0);
    cfg.max_time = 8.0;
    if let Loading::Plate { friction, .. } = &mut cfg.loading {
        *friction = 0.3;
    }
    let run = |threads: usize| {
        on_threads(threads, || {
            let mut sim = Simulation::new(&cfg).unwrap();
            let mut s = sim.run(&mut [], &RunControl::default());
            (s.wall_s, s.counters, s.threads) = (0.0, Default::default(), 0);
            (s, sim.positions().to_vec())
        })
    };
    let (s1, x1) = run(1);
    let (s2, x2) = run(2);
    assert!(
        s1.broken_bonds > 100,
        "only {} bonds broke",
        s1.broken_bonds
    );
    assert!(s1.energy.dissipated > 0.0);
    assert!(
        s1.energy.relative_residual < 1e-3,
        "residual {:e}",
        s1.energy.relative_residual
    );
    assert_eq!(s1, s2);
    assert!(x1.iter().zip(&x2).all(|(a, b)| a == b));
}

#[test]
fn the_throw_starts_with_the_whole_shell_at_v0_toward_the_plate() {
    let cfg = RunConfig {
        nodes: 500,
        loading: Loading::plate(0.5),
        ..RunConfig::default()
    };
    let v0 = cfg.impact_velocity();
    assert!((v0 - cfg.natural_units().v_star * 0.5f64.sqrt()).abs() < 1e-15);
    let sim = Simulation::new(&cfg).unwrap();
    // The first half kick has no contact (the gap): v_{-1/2} is v0 for every node.
    for v in sim.half_step_velocities() {
        assert!(v[0].abs() < 1e-15 && v[1].abs() < 1e-15, "{v:?}");
        assert!((v[2] + v0).abs() < 1e-12 * v0, "{v:?}");
    }
}

#[test]
fn bad_plate_fields_name_the_field_and_the_range() {
    let cases = [
        (
            r#"{"kind":"plate","energy_ratio":1,"gap":-1}"#,
            "loading.gap",
            "[0, 10]",
        ),
        (
            r#"{"kind":"plate","energy_ratio":1,"contact_stiffness":0}"#,
            "loading.contact_stiffness",
            "(0, 100]",
        ),
        (
            r#"{"kind":"plate","velocity":1,"friction":2}"#,
            "loading.friction",
            "[0, 1]",
        ),
        (
            r#"{"kind":"plate","velocity":-1}"#,
            "loading.velocity",
            "[0, 1000000000000]",
        ),
        (
            r#"{"kind":"plate","velocity":1,"energy_ratio":1}"#,
            "loading",
            "exactly one",
        ),
        (
            r#"{"kind":"plate","energy_ratio":1,"mu":1}"#,
            "loading",
            "unknown field",
        ),
    ];
    for (loading, field, range) in cases {
        assert_refused(&format!(r#"{{"loading":{loading}}}"#), field, range);
    }
    // The wait after the contact needs a plate, and a time in range.
    let wait = |w: &str, kind: &str| {
        format!(
            r#"{{"fragment_damping_after_contact":{w},"loading":{{"kind":"{kind}","energy_ratio":1}}}}"#
        )
    };
    let field = "fragment_damping_after_contact";
    assert_refused(&wait("1", "impact"), field, "\"plate\"");
    assert_refused(&wait("-1", "plate"), field, "[0, 100000]");
    assert!(RunConfig::from_json(&wait("0", "plate")).is_ok());
    assert!(RunConfig::from_json(&wait("null", "impact")).is_ok());
}

/// `fragment_damping_after_contact`: the drag waits until the plate's force has stayed under
/// 1 % of its peak for the wait (after a contact), so the run is the undamped one, bit for bit,
/// through the whole crush and up to that step; the drag acts after it.
#[test]
fn after_contact_the_drag_waits_for_the_contact_to_end() {
    let wait = 0.5;
    let cfg = RunConfig {
        dt_fraction: 0.4,
        max_time: 120.0,
        fragment_damping_after_contact: Some(wait),
        ..beam_throw(500, 1.0)
    };
    let mut free = Simulation::new(&cfg).unwrap();
    let mut damped = Simulation::new(&RunConfig {
        fragment_damping: 1.0,
        ..cfg.clone()
    })
    .unwrap();
    let (height, unit) = (plate_height(&free), cfg.natural_units().transit_time);
    // The plate's force in units of its stiffness: sum of delta^(3/2).
    let force = |sim: &Simulation| -> f64 {
        let depth = sim.positions().iter().map(|p| (height - p[2]).max(0.0));
        depth.map(|d| d * d.sqrt()).sum()
    };
    let (mut peak, mut last_contact) = (0.0f64, None);
    let started = loop {
        assert!(free.time() < cfg.max_time * unit, "the drag never started");
        let t = free.time();
        free.advance(false);
        damped.advance(false);
        assert_eq!(free.positions(), damped.positions(), "at {} R/c", t / unit);
        let f = force(&free);
        peak = peak.max(f);
        if f > 0.0 && f >= 0.01 * peak {
            last_contact = Some(t);
        }
        if let Some(s) = damped.fragment_damping_started() {
            break s;
        }
    };
    let last_contact = last_contact.expect("the shell reached the plate");
    assert!(
        last_contact > 1.0 * unit,
        "contact ended at {}",
        last_contact / unit
    );
    assert!(started - last_contact >= wait * unit);
    assert!(started - last_contact < wait * unit + 2.0 * free.dt());
    for _ in 0..20 {
        free.advance(false);
        damped.advance(false);
    }
    assert_ne!(free.positions(), damped.positions());
}
