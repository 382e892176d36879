//! End-to-end test support: a harness that runs the real `shellfrag serve` on 127.0.0.1 with a
//! free port and a temporary data directory ([`server`]), a small blocking HTTP/1.1 client
//! ([`http`]) and a reference client of the stream protocol of docs/protocol.md that decodes
//! every message byte by byte ([`protocol`], [`client`]); the workspace's import graph from
//! its `use` lines ([`module_graph`]); the repository paths the documents name ([`doc_paths`]).

pub mod client;
pub mod doc_paths;
pub mod http;
pub mod module_graph;
pub mod protocol;
pub mod server;

pub use client::{watch, StreamLog};
pub use http::{request, Resp};
pub use server::{Server, TempDir};
