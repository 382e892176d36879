//! `shellfrag serve`: the REST API, the WebSocket stream and the static viewer page.

use crate::CliError;

/// Options of `shellfrag serve`.
#[derive(clap::Args, Debug, Default)]
pub struct ServeArgs {}

pub fn main(_args: ServeArgs) -> Result<(), CliError> {
    Err(CliError::failure("serve: not built yet"))
}
