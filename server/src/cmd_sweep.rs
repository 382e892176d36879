//! `shellfrag sweep`: a grid of loads x realizations, sharded and resumable.

use crate::CliError;

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {}

pub fn main(_args: SweepArgs) -> Result<(), CliError> {
    Err(CliError::failure("not built yet"))
}
