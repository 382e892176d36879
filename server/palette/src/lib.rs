//! The fragment colours, defined once for every picture of a run: the page's 3D view (whose
//! web/palette.js is generated from here, [`web`]), the recording's annotation context and the
//! Figure 3 picture. The largest fragment (by mass) is neutral grey; every other fragment gets
//! one of [`FRAGMENT_COLOURS`] by a hash of its id, so a fragment keeps its colour while its id
//! (its smallest node index) lives, and ids next to each other get unrelated colours.
//!
//! No dependencies: the physics tests and the recorder use it without pulling in anything.

pub mod colours;
pub mod web;

pub use colours::{colour_index, fragment_colour, hex, FRAGMENT_COLOURS, LARGEST_COLOUR};
