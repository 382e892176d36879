//! One frame's nodes as the export writers take them.

/// Positions (m), velocities (m/s), fragment ids and masses (kg), one entry per node.
pub struct FrameNodes<'a> {
    pub positions: &'a [[f64; 3]],
    pub velocities: &'a [[f64; 3]],
    pub fragment_ids: &'a [u32],
    pub mass: &'a [f64],
}

impl FrameNodes<'_> {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}
