//! When the fragment drag starts: at `fragment_damping_start`, or, for a plate throw with
//! `fragment_damping_after_contact` = w, not before the plate contact has ended for w as well,
//! so that the drag cannot shape a crush that is still going on.
//!
//! The contact counts as ended while the plate's total normal force is under
//! [`CONTACT_END_FRACTION`] of its peak so far. Not "no node below the plate": some node keeps
//! touching it long after the force has faded (in a throw at N = 10^4, E0/E* = 0.1, until
//! 178 R/c, where the force rule started the drag before 153). Once started the drag stays on.

use crate::geometry::voronoi::V3;
use crate::load::Plate;

/// The share of its peak under which the plate's force no longer counts as a contact.
pub const CONTACT_END_FRACTION: f64 = 0.01;

/// The start rule and what it has seen (all times in s).
#[derive(Clone, Debug)]
pub(super) struct DampingStart {
    /// `fragment_damping_start`.
    at: f64,
    /// With `after_contact`: the plate and the wait after the contact.
    after_contact: Option<(Plate, f64)>,
    /// The largest total normal force of the plate so far (N).
    peak_force: f64,
    /// The last step at whose end the plate's force counted as a contact.
    last_contact: Option<f64>,
    /// The step the drag started with.
    pub(super) started: Option<f64>,
}

impl DampingStart {
    /// From `fragment_damping_start` and, for a plate throw, the plate and the wait.
    pub(super) fn new(at: f64, after_contact: Option<(Plate, f64)>) -> DampingStart {
        DampingStart {
            at,
            after_contact,
            peak_force: 0.0,
            last_contact: None,
            started: None,
        }
    }

    /// Whether the drag acts after the step taken at `t` that left the nodes at `x`.
    pub(super) fn acts(&mut self, t: f64, x: &[V3]) -> bool {
        if self.started.is_some() {
            return true;
        }
        if let Some((plate, wait)) = &self.after_contact {
            let force: f64 = x.iter().map(|p| plate.normal_force(p[2])).sum();
            self.peak_force = self.peak_force.max(force);
            if force > 0.0 && force >= CONTACT_END_FRACTION * self.peak_force {
                self.last_contact = Some(t);
                return false;
            }
            match self.last_contact {
                Some(t_c) if t - t_c >= *wait => {}
                _ => return false,
            }
        }
        if t < self.at {
            return false;
        }
        self.started = Some(t);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate() -> Plate {
        Plate {
            velocity: 1.0,
            height: 0.0,
            stiffness: 1.0,
            friction: 0.0,
            slip_speed: 0.01,
        }
    }

    #[test]
    fn a_fixed_start_waits_for_its_time_only() {
        let mut s = DampingStart::new(2.0, None);
        assert!(!s.acts(1.0, &[[0.0, 0.0, -5.0]]));
        assert!(s.acts(2.0, &[]));
        assert_eq!(s.started, Some(2.0));
    }

    #[test]
    fn after_contact_waits_for_the_plate_force_to_fade() {
        let (above, below) = ([[0.0, 0.0, 1.0]], [[0.0, 0.0, -1.0]]);
        // One node 1 below the plate pushes with 1; 100 nodes 0.01 below with 100 * 1e-3.
        let dust = [[0.0, 0.0, -0.01]; 100];
        let mut s = DampingStart::new(1.0, Some((plate(), 0.5)));
        // No contact yet: the shell is still on its way.
        assert!(!s.acts(3.0, &above));
        assert!(!s.acts(4.0, &below));
        assert!(!s.acts(4.4, &above));
        // A tenth of the peak is still a contact; under 1 % is not.
        assert!(!s.acts(4.5, &dust));
        assert!(!s.acts(4.9, &dust[..5]));
        assert!(s.acts(5.0, &dust[..5]));
        // Latched: a later contact does not stop it.
        assert!(s.acts(6.0, &below));
        assert_eq!(s.started, Some(5.0));
        // The fixed start still holds when the contact ends earlier.
        let mut s = DampingStart::new(10.0, Some((plate(), 0.0)));
        assert!(!s.acts(1.0, &below));
        assert!(!s.acts(2.0, &above));
        assert!(s.acts(10.0, &above));
    }
}
