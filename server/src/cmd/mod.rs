//! The sub-commands other than `bench`: their options and how they map to the library calls.

pub mod analyze;
pub mod compare;
pub mod mesh;
pub mod reproduce;
pub mod run;
pub mod serve;
pub mod sweep;
pub mod variants;
