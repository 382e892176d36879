//! Which fragments can no longer break: each fragment's energy budget against the least energy
//! that could break one of its bonds.
//!
//! The claim (docs/model.md, "Fragments that can no longer break"): a fragment under no
//! external load, with brittle bonds, whose budget stays below the least breaking energy of
//! its intact bonds never breaks again. The budget is what its internal modes can ever hold:
//! internal kinetic plus elastic energy, plus the spin energy a change of shape could release
//! at its fixed angular momentum. [`budget`] computes both sides for every fragment; this is
//! the measurement the sleeping of such fragments rests on.

pub mod budget;

pub use budget::{fragment_budgets, FragmentBudget};
