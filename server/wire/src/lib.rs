//! The wire format of the live stream, byte for byte as docs/protocol.md specifies it, and the
//! state one published frame carries. Nothing here knows about sockets or HTTP: the server
//! (shellfrag-serve) sends these bytes, `shellfrag bench frames` times them.
//!
//! - [`protocol`]: the topology and frame messages (header, flags, sections).
//! - [`positions`]: the positions section in its layouts (f32, q16 codes, changes, residuals).
//! - [`snapshot`]: one published state of a run and the frame a client gets of it.

pub mod positions;
pub mod protocol;
pub mod snapshot;
