//! `shellfrag analyze`: merge shards, critical points, exponents, figures.

use crate::CliError;

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {}

pub fn main(_args: AnalyzeArgs) -> Result<(), CliError> {
    Err(CliError::failure("not built yet"))
}
