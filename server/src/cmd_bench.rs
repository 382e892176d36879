//! `shellfrag bench`: throughput, scaling and run time against error.

use crate::CliError;

/// Options of this sub-command.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {}

pub fn main(_args: BenchArgs) -> Result<(), CliError> {
    Err(CliError::failure("not built yet"))
}
