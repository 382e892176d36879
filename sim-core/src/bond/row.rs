//! The [`Row`] trait: what a bond model keeps per table entry beyond the axial
//! [`Entry`](crate::bond::table::Entry), and how the table's damage and bench operations reach it.

/// A bond model's per-entry constants and state, moved with its entry by the table.
pub trait Row: Copy + Send + Sync {
    /// The bond's damage became `damage` (softening law).
    fn set_damage(&mut self, _damage: f64) {}

    /// The row of a broken bond left in the loop as a force-free entry (bench only).
    fn neutralized(&self) -> Self {
        *self
    }
}

/// Springs keep nothing beyond the axial entry.
impl Row for () {}
