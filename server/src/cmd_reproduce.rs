//! `shellfrag reproduce`: the paper's sweeps, analysis and report in one command.

use crate::CliError;

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {}

pub fn main(_args: ReproduceArgs) -> Result<(), CliError> {
    Err(CliError::failure("not built yet"))
}
