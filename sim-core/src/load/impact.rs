//! Impact: every node starts with the same outward radial velocity v0 (E0 = M v0^2 / 2); no
//! force acts afterwards.

use super::traits::Load;
use crate::geometry::voronoi::V3;

/// Radial start velocity v0 (m/s).
#[derive(Clone, Copy, Debug)]
pub struct Impact {
    pub velocity: f64,
}

impl Impact {
    pub fn new(velocity: f64) -> Impact {
        Impact { velocity }
    }
}

impl Load for Impact {
    const ACTS: bool = false;

    fn initial_velocity(&self, p: V3) -> V3 {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let v0 = self.velocity;
        [v0 * p[0] / r, v0 * p[1] / r, v0 * p[2] / r]
    }

    #[inline(always)]
    fn force(&self, _i: usize, _x: &[V3], _v: &[V3]) -> V3 {
        [0.0; 3]
    }
}
